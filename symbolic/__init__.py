"""screwdq.symbolic — the math: DQ algebra, screw chains, laws; knows no robot."""
