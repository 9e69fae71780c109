"""`screwdq bench` builds against the pin wheel and prints every row (timings are not asserted)."""
from __future__ import annotations

import json
import subprocess
import sys

def test_bench_quick(tmp_path):
    out = tmp_path / "bench.json"
    p = subprocess.run([sys.executable, "-m", "screwdq.cli", "bench", "--quick", "--json", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-2000:]
    rows = json.loads(out.read_text())
    names = {r["name"] for r in rows}
    assert {"fk", "fk_jacobian", "jacobian_dot", "cts_step"} <= names
    for r in rows:
        assert r["ours_ns"] > 0 and r["pinocchio_ns"] > 0 and r["ratio"] > 0
