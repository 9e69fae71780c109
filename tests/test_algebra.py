"""DQ algebra: properties against outside references (Pinocchio SE3/Motion, rotation matrices).

Pinocchio's ``SE3.act``, ``Motion.cross`` and ``log6`` are independent
implementations of the adjoint, the motion cross product and the SE(3) log.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import as_np, dq_to_se3, random_se3, se3_to_dq, seeds
from screwdq.symbolic import dual_quaternion as dq
from screwdq.symbolic import quaternion as qt
from screwdq.symbolic import screw as sc


def rand_dq(seed, scale=1.0):
    return se3_to_dq(random_se3(np.random.default_rng(seed), scale))


def rand_general(seed):
    return np.random.default_rng(seed).normal(size=8)


@given(seeds, seeds)
def test_quaternion_product_matches_eigen(a, b):
    p, q = rand_dq(a)[:4], rand_dq(b)[:4]
    ref = (pin.Quaternion(*p) * pin.Quaternion(*q)).coeffs()
    assert np.allclose(as_np(qt.quat_mul(p, q)), np.r_[ref[3], ref[:3]], atol=1e-14)


@given(seeds, seeds)
def test_dq_product_is_pose_composition(a, b):
    M1, M2 = random_se3(np.random.default_rng(a)), random_se3(np.random.default_rng(b))
    x = as_np(dq.dq_mul(se3_to_dq(M1), se3_to_dq(M2)))
    y = se3_to_dq(M1 * M2)
    assert min(np.abs(x - y).max(), np.abs(x + y).max()) < 1e-13


@given(seeds, seeds)
def test_conjugates_of_products(a, b):
    """(x1x2)* = x2* x1* and for the combined conjugate; the dual conjugate does not reverse."""
    x1, x2 = rand_general(a), rand_general(b)
    p = dq.dq_mul(x1, x2)
    assert np.allclose(as_np(dq.dq_conj(p)), as_np(dq.dq_mul(dq.dq_conj(x2), dq.dq_conj(x1))))
    assert np.allclose(as_np(dq.dq_combined_conj(p)),
                       as_np(dq.dq_mul(dq.dq_combined_conj(x2), dq.dq_combined_conj(x1))))
    assert np.allclose(as_np(dq.dq_dual_conj(p)),
                       as_np(dq.dq_mul(dq.dq_dual_conj(x1), dq.dq_dual_conj(x2))))
    for f in (dq.dq_conj, dq.dq_dual_conj, dq.dq_combined_conj):
        assert np.allclose(as_np(f(f(x1))), x1)


@given(seeds, seeds)
def test_unit_constraints(a, b):
    x1, x2 = rand_dq(a, 3.0), rand_dq(b, 3.0)
    assert np.abs(as_np(dq.dq_unit_residual(x1))).max() < 1e-14
    assert np.abs(as_np(dq.dq_unit_residual(dq.dq_mul(x1, x2)))).max() < 1e-13
    n = as_np(dq.dq_norm(dq.dq_mul(x1, dq.dq_conj(x1))))
    assert np.allclose(n, [1, 0], atol=1e-13)
    y = rand_general(a)
    assert np.abs(as_np(dq.dq_unit_residual(dq.dq_normalize(y)))).max() < 1e-14
    assert not np.allclose(as_np(dq.dq_unit_residual(y)), 0)


@given(seeds)
def test_rotation_translation_round_trip(a):
    M = random_se3(np.random.default_rng(a), 2.0)
    r = pin.Quaternion(M.rotation).coeffs()
    x = dq.dq_from_rotation_translation(np.r_[r[3], r[:3]], M.translation)
    assert np.allclose(as_np(dq.dq_translation(x)), M.translation, atol=1e-14)
    R = np.array(qt.quat_to_rotation_matrix(dq.dq_rotation(x)))
    assert np.allclose(R, M.rotation, atol=1e-14)


@given(seeds)
def test_point_transform_against_se3(a):
    rng = np.random.default_rng(a)
    M = random_se3(rng)
    p = rng.normal(size=3)
    x = se3_to_dq(M)
    assert np.allclose(as_np(dq.point_transform(x, p)), M.act(p), atol=1e-14)
    # (A.49) literally: x (1 + ε p) x̄*
    P = dq.dq_mul(dq.dq_mul(x, np.r_[1, 0, 0, 0, 0, p]), dq.dq_combined_conj(x))
    assert np.allclose(as_np(P), np.r_[1, 0, 0, 0, 0, M.act(p)], atol=1e-13)
    assert np.allclose(as_np(qt.quat_rotate(x[:4], p)), M.rotation @ p, atol=1e-14)


@given(seeds)
def test_adjoint_against_pinocchio_and_products(a):
    rng = np.random.default_rng(a)
    M = random_se3(rng)
    x = se3_to_dq(M)
    w, v = rng.normal(size=3), rng.normal(size=3)
    ref = M.act(pin.Motion(v, w))
    out = as_np(dq.adjoint(x, np.r_[w, v]))
    assert np.allclose(out, np.r_[ref.angular, ref.linear], atol=1e-13)
    # (A.50) literally: x ŝ x*
    S = dq.dq_mul(dq.dq_mul(x, dq.dual_vector_to_dq(np.r_[w, v])), dq.dq_conj(x))
    assert np.allclose(as_np(dq.dq_vector_part(S)), out, atol=1e-13)
    assert abs(as_np(S)[0]) < 1e-13 and abs(as_np(S)[4]) < 1e-13


@given(seeds)
def test_dual_cross_is_motion_cross(a):
    rng = np.random.default_rng(a)
    m1, m2 = pin.Motion(rng.normal(size=6)), pin.Motion(rng.normal(size=6))
    ref = m1.cross(m2)
    out = as_np(dq.dual_cross(np.r_[m1.angular, m1.linear], np.r_[m2.angular, m2.linear]))
    assert np.allclose(out, np.r_[ref.angular, ref.linear], atol=1e-13)


@given(seeds)
@settings(max_examples=200)
def test_log_against_pinocchio_log6(a):
    M = random_se3(np.random.default_rng(a), 2.0)
    x = se3_to_dq(M)
    x = x if x[0] >= 0 else -x
    nu = pin.log6(M)
    assert np.allclose(2 * as_np(sc.dq_log(x)), np.r_[nu.angular, nu.linear], atol=1e-11)


@given(seeds)
@settings(max_examples=200)
def test_exp_log_round_trip(a):
    x = rand_dq(a, 2.0)
    x = x if x[0] >= 0 else -x
    assert np.allclose(as_np(sc.dq_exp(sc.dq_log(x))), x, atol=1e-13)


@given(st.floats(-np.pi + 1e-6, np.pi - 1e-6), st.floats(-3, 3), seeds)
def test_screw_parameters_round_trip(theta, d, a):
    rng = np.random.default_rng(a)
    l = rng.normal(size=3)
    l /= np.linalg.norm(l)
    m = np.cross(rng.normal(size=3), l)
    x = sc.exp_screw(theta, d, l, m)
    p = as_np(sc.screw_parameters(x))
    back = as_np(sc.exp_screw(p[0], p[1], p[2:5], p[5:8]))
    assert np.allclose(back, as_np(x), atol=1e-9)
    # ln agrees with the screw parameters: ln x = ½ (θ l + ε (θ m + d l))
    th, dd, ll, mm = p[0], p[1], p[2:5], p[5:8]
    if abs(theta) > 1e-6:
        assert np.allclose(as_np(sc.dq_log(x)), 0.5 * np.r_[th * ll, th * mm + dd * ll], atol=1e-8)
        assert np.isclose(th, abs(theta), atol=1e-9)


def _finite(v):
    return np.all(np.isfinite(as_np(v)))


def test_exact_zero_and_half_turn_cases():
    """E7: θ = 0 exactly, within 1e-12 of it, and θ = π: finite and right (SX graph too)."""
    ident = np.r_[1.0, 0, 0, 0, 0, 0, 0, 0]
    trans = np.r_[1.0, 0, 0, 0, 0, 0.1, -0.2, 0.3]         # t = (0.2, −0.4, 0.6)
    half = as_np(sc.exp_screw(np.pi, 0.4, [0, 1, 0], [0.3, 0, 0]))
    tiny = as_np(sc.exp_screw(1e-12, 0.5, [1, 0, 0], [0, 0.2, 0]))
    p = as_np(sc.screw_parameters(ident))
    assert np.allclose(p, [0, 0, 0, 0, 1, 0, 0, 0])
    p = as_np(sc.screw_parameters(trans))
    assert np.isclose(p[0], 0) and np.isclose(p[1], np.sqrt(0.56))
    assert np.allclose(p[2:5], np.array([0.2, -0.4, 0.6]) / np.sqrt(0.56)) and np.allclose(p[5:], 0)
    p = as_np(sc.screw_parameters(half))
    assert np.allclose(p, [np.pi, 0.4, 0, 1, 0, 0.3, 0, 0], atol=1e-12)
    assert np.allclose(as_np(sc.dq_log(ident)), 0)
    assert np.allclose(as_np(sc.dq_log(trans)), [0, 0, 0, 0.1, -0.2, 0.3])
    assert np.allclose(2 * as_np(sc.dq_log(half)), [0, np.pi, 0, 0.3 * np.pi, 0.4, 0], atol=1e-12)
    assert np.allclose(2 * as_np(sc.dq_log(tiny)), [1e-12, 0, 0, 0.5, 2e-13, 0], rtol=0, atol=1e-15)
    # The same through an SX graph (what code generation emits), with θ as an input.
    th = ca.SX.sym("th")
    xs = sc.exp_screw(th, 0.3, [0, 0, 1], [0.1, 0, 0])
    f = ca.Function("f", [th], [sc.screw_parameters(xs), sc.dq_log(xs), sc.dq_exp(sc.dq_log(xs))])
    for value in (0.0, 1e-300, 1e-15, 1e-12, np.pi, -np.pi, 2 * np.pi - 1e-9):
        outs = f(value)
        assert all(_finite(o) for o in outs), value
    assert np.allclose(as_np(f(0.0)[2]), as_np(sc.exp_screw(0.0, 0.3, [0, 0, 1], [0.1, 0, 0])))
    assert np.allclose(as_np(f(np.pi)[2]), as_np(sc.exp_screw(np.pi, 0.3, [0, 0, 1], [0.1, 0, 0])))
    # exp of an exactly zero / tiny dual vector
    assert np.allclose(as_np(sc.dq_exp(np.zeros(6))), ident)
    w = ca.SX.sym("w", 6)
    g = ca.Function("g", [w], [sc.dq_exp(w)])
    assert _finite(g(np.zeros(6))) and _finite(g(np.r_[1e-200, 0, 0, 1, 0, 0]))


def test_screw_error_two_equilibria():
    """x and −x give the same error; θ_e ≤ π; A.74 norm."""
    rng = np.random.default_rng(5)
    for _ in range(50):
        xd, xc = se3_to_dq(random_se3(rng)), se3_to_dq(random_se3(rng))
        e1 = as_np(sc.screw_error(xd, xc))
        e2 = as_np(sc.screw_error(-xd, xc))
        assert np.allclose(e1, e2, atol=1e-12)
        assert np.linalg.norm(e1[:3]) <= np.pi + 1e-12
        Md, Mc = dq_to_se3(xd), dq_to_se3(xc)
        nu = pin.log6(Md * Mc.inverse())
        assert np.allclose(e1, np.r_[nu.angular, nu.linear], atol=1e-10)
        assert np.isclose(float(sc.screw_error_norm(e1)),
                          np.linalg.norm(nu.angular) + np.linalg.norm(nu.linear))
