"""The matrix baseline (issue 15) is a correct kinematics: FK, WORLD / LOCAL_WORLD_ALIGNED Jacobians
and J̇ against Pinocchio on Baxter, the test chain (prismatic joint, unaligned axis) and a placed
Panda; its op counts are what `screwdq count` reports as mode ``matrix``."""
from __future__ import annotations

import numpy as np
import pytest

from screwdq import models
from screwdq.codegen.matrix_baseline import matrix_functions
from screwdq.models.se3 import se3_to_dq
from screwdq.verify.pinocchio_ref import PinocchioChain, pose_error

import pinocchio as pin


def _tables():
    return [models.builtin_table("baxter_right"), models.builtin_table("test_chain"),
            models.load_robot("dual_panda").table("left"), models.load_robot("pr2").table("right")]


@pytest.mark.parametrize("table", _tables(), ids=lambda t: t.name)
def test_matrix_baseline_matches_pinocchio(table):
    f = matrix_functions(table)
    ref = PinocchioChain(table)
    rng = np.random.default_rng(0)
    lo, hi = np.maximum(table.lower, -np.pi), np.minimum(table.upper, np.pi)
    for _ in range(30):
        q = rng.uniform(lo, hi)
        dq = rng.normal(size=table.n)
        x, Jw, Jl, Jd = ref.evaluate(q, dq)
        R, p = (np.array(v) for v in f["fk"](q))
        assert pose_error(se3_to_dq(pin.SE3(R.reshape(3, 3, order="F"), p.reshape(3))), x) < 1e-12
        R2, p2, J = (np.array(v) for v in f["fk_jacobian"](q))
        assert np.max(np.abs(J - Jw)) < 1e-12 and np.max(np.abs(R2 - R)) == 0
        assert np.max(np.abs(np.array(f["lwa_jacobian"](q)) - Jl)) < 1e-12
        assert np.max(np.abs(np.array(f["jacobian_dot"](q, dq)) - Jd)) < 1e-11
