"""Shared test helpers: random unit dual quaternions built with Pinocchio (an outside reference)."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import strategies as st

from screwdq.models.se3 import dq_to_se3, se3_to_dq  # noqa: F401  (re-exported)


def random_se3(rng: np.random.Generator, scale: float = 1.0) -> "pin.SE3":
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    R = pin.Quaternion(q[0], q[1], q[2], q[3]).matrix()
    return pin.SE3(R, rng.normal(scale=scale, size=3))


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


seeds = st.integers(min_value=0, max_value=2**32 - 1)


def as_np(x) -> np.ndarray:
    return np.array(x, dtype=float).reshape(-1)
