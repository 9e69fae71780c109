"""Screw trajectories (2.38), (4.42)–(4.43): boundary conditions, poses vs Pinocchio exp6, rates vs FD."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from conftest import as_np, dq_to_se3, random_se3, se3_to_dq
from screwdq.symbolic.trajectory import cubic_profile, linear_profile, screw_setpoint


def test_cubic_boundary_conditions():
    t = ca.SX.sym("t")
    p = cubic_profile(0.7, -0.2, t, 4.0, theta_i=0.1, d_i=0.3, dtheta_i=0.05, dd_i=-0.1)
    f = ca.Function("f", [t], [p])
    start, end = as_np(f(0.0)), as_np(f(4.0 - 1e-12))
    assert np.allclose(start[:4], [0.1, 0.3, 0.05, -0.1])
    assert np.allclose(end[:4], [0.7, -0.2, 0, 0], atol=1e-9)
    # velocity and acceleration are the derivatives of the position (CasADi AD as reference)
    dp = ca.Function("dp", [t], [ca.jacobian(p[0:2], t), ca.jacobian(p[2:4], t)])
    for tt in np.linspace(0.1, 3.9, 7):
        v, a = dp(tt)
        out = as_np(f(tt))
        assert np.allclose(as_np(v), out[2:4]) and np.allclose(as_np(a), out[4:6])
    assert np.allclose(as_np(f(5.0)), [0.7, -0.2, 0, 0, 0, 0])


def test_linear_profile():
    for t, expect in ((0.0, [0, 0]), (2.0, [0.25, 0.05]), (8.0, [1.0, 0.2]), (9.0, [1.0, 0.2])):
        assert np.allclose(as_np(linear_profile(1.0, 0.2, t, 8.0))[:2], expect)


def test_setpoint_pose_and_rates_against_pinocchio():
    rng = np.random.default_rng(3)
    F, X0 = random_se3(rng), random_se3(rng)
    l = rng.normal(size=3)
    l /= np.linalg.norm(l)
    line_F = np.r_[l, np.cross(rng.normal(size=3), l)]
    t = ca.SX.sym("t")
    sp = screw_setpoint(line_F, se3_to_dq(F), se3_to_dq(X0), cubic_profile(0.9, 0.15, t, 3.0))
    f = ca.Function("f", [t], [sp])
    # the line in the reference frame, by Pinocchio's SE3 action
    mo = F.act(pin.Motion(line_F[3:], line_F[:3]))
    lb, mb = mo.angular, mo.linear
    h = 1e-6
    for tt in (0.0, 0.7, 1.5, 2.9):
        out = as_np(f(tt))
        prof = as_np(cubic_profile(0.9, 0.15, tt, 3.0))
        th, d = prof[0], prof[1]
        M = pin.exp6(pin.Motion(th * mb + d * lb, th * lb)) * X0
        x = out[:8]
        y = se3_to_dq(M)
        assert min(np.abs(x - y).max(), np.abs(x + y).max()) < 1e-12
        if tt > 0:
            Mp, Mm = dq_to_se3(as_np(f(tt + h))[:8]), dq_to_se3(as_np(f(tt - h))[:8])
            nu = pin.log6(Mp * Mm.inverse()).vector / (2 * h)
            assert np.allclose(out[8:14], np.r_[nu[3:], nu[:3]], atol=1e-8)
            acc = (as_np(f(tt + h))[8:14] - as_np(f(tt - h))[8:14]) / (2 * h)
            assert np.allclose(out[14:20], acc, atol=1e-6)
