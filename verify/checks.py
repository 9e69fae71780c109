"""The record every verification check produces, and the sampling of configurations."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np


@dataclass
class Check:
    """One verification check: the worst error seen against a reference and a tolerance."""

    name: str
    model: str
    reference: str
    samples: int
    max_error: float
    tolerance: float
    note: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return math.isfinite(self.max_error) and self.max_error <= self.tolerance

    def to_dict(self) -> dict:
        d = asdict(self)
        d["passed"] = self.passed
        return d


def sample_configurations(table, count: int, seed: int = 0) -> np.ndarray:
    """Joint configurations for a check: uniform within the limits, plus hard cases.

    Rows: limit corners (every joint at a limit), configurations with random
    joints at 0 or at a limit (near-singular: aligned axes on Baxter's
    elbow/wrist), exact zero, and the rest uniform.  Unbounded revolute joints
    use [−π, π], unbounded prismatic ones [−0.5, 0.5] m.  ``count`` rows in all.
    """
    rng = np.random.default_rng(seed)
    n = table.n
    lo = table.lower.copy()
    hi = table.upper.copy()
    for i, j in enumerate(table.joints):
        span = np.pi if j.screw_type == "revolute" else 0.5
        lo[i] = lo[i] if np.isfinite(lo[i]) else -span
        hi[i] = hi[i] if np.isfinite(hi[i]) else span
    rows = [np.zeros(n)]
    n_corner = min(max(count // 8, 1), 2 ** n)
    for k in range(n_corner):
        bits = (np.arange(n) + k) % 2 if k < 2 else rng.integers(0, 2, n)
        rows.append(np.where(bits == 1, hi, lo))
    n_special = max(count // 8, 1)
    for _ in range(n_special):
        q = rng.uniform(lo, hi)
        pick = rng.random(n) < 0.5
        choice = rng.integers(0, 3, n)
        special = np.select([choice == 0, choice == 1], [np.clip(0.0, lo, hi), lo], hi)
        rows.append(np.where(pick, special, q))
    while len(rows) < count:
        rows.append(rng.uniform(lo, hi))
    return np.array(rows[:count])
