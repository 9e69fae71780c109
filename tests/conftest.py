"""Shared test helpers: random unit dual quaternions built with Pinocchio (an outside reference)."""
from __future__ import annotations

import os
import shutil
import tempfile

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import settings
from hypothesis import strategies as st

from screwdq.models.se3 import dq_to_se3, se3_to_dq  # noqa: F401  (re-exported)


def random_se3(rng: np.random.Generator, scale: float = 1.0) -> "pin.SE3":
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    R = pin.Quaternion(q[0], q[1], q[2], q[3]).matrix()
    return pin.SE3(R, rng.normal(scale=scale, size=3))


# Hypothesis: CI replays the same cases on every run (``derandomize``: examples drawn from a
# seed fixed per test, no example database), so a red CI run is one anybody can reproduce; a
# failure found anywhere is kept in its test as an explicit ``@example``.  Locally the default
# profile keeps exploring new cases on every run (and remembers failures in .hypothesis/).
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "dev"))

#: Environment variables pointed at this session's temporary folder (see pytest_configure).
CACHE_VARIABLES = ("SCREWDQ_CACHE", "XDG_CACHE_HOME", "MPLCONFIGDIR")


def pytest_configure(config):
    """Tests never write into ~/.cache: compiled C (``SCREWDQ_CACHE``), matplotlib's caches and
    anything else honouring XDG_CACHE_HOME go to a temporary folder of this session, set before
    collection (modules import matplotlib) and inherited by subprocesses; removed at the end."""
    root = tempfile.mkdtemp(prefix="screwdq-test-cache-")
    config._screwdq_cache = (root, {k: os.environ.get(k) for k in CACHE_VARIABLES})
    for k, sub in zip(CACHE_VARIABLES, ("screwdq", "xdg", "matplotlib")):
        os.environ[k] = os.path.join(root, sub)


def pytest_unconfigure(config):
    root, old = getattr(config, "_screwdq_cache", (None, {}))
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v
    if root:
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


seeds = st.integers(min_value=0, max_value=2**32 - 1)


def as_np(x) -> np.ndarray:
    return np.array(x, dtype=float).reshape(-1)
