"""Batch and fast single-sample evaluation (issue 17 part 2), and the library loaded back into
CasADi: every number against Pinocchio (chains), Pinocchio SE3 products and finite differences
(dual arm) or the CasADi Function itself (``casadi.external``)."""
from __future__ import annotations

import shutil
import threading

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import screwdq
from screwdq import models
from screwdq.errors import InputError
from screwdq.models.se3 import dq_to_se3, se3_to_dq
from screwdq.verify.pinocchio_ref import PinocchioChain, pose_error

needs_cc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
BACKENDS = ("casadi", pytest.param("c", marks=needs_cc))


def _batch(m, rng, N):
    lo = np.where(np.isfinite(m.lower), m.lower, -np.pi)
    hi = np.where(np.isfinite(m.upper), m.upper, np.pi)
    return rng.uniform(lo, hi, (N, m.n)), rng.normal(size=(N, m.n))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", ["baxter_right", "test_chain"])
def test_chain_batch_matches_pinocchio(backend, name):
    m = screwdq.load(name, backend=backend)
    ref = PinocchioChain(m.table)
    Q, dQ = _batch(m, np.random.default_rng(7), 40)
    X, J = m.fk_jacobian(Q)
    X1, J1, Jc, Jd = m.fk(Q), m.jacobian(Q), m.conventional_jacobian(Q), m.jacobian_dot(Q, dQ)
    assert X.shape == X1.shape == (40, 8) and J.shape == J1.shape == Jc.shape == Jd.shape == (40, 6, m.n)
    for i in range(40):
        x, Jw, Jl, Jdw = ref.evaluate(Q[i], dQ[i])
        assert pose_error(X[i], x) < 1e-10 and pose_error(X1[i], x) < 1e-10
        assert np.abs(J[i] - Jw).max() < 1e-10 and np.abs(J1[i] - Jw).max() < 1e-10
        assert np.abs(Jc[i] - Jl).max() < 1e-10 and np.abs(Jd[i] - Jdw).max() < 1e-10
    assert m.fk(np.zeros((0, m.n))).shape == (0, 8)


@needs_cc
def test_c_batch_is_one_call_and_names_a_bad_row():
    m = screwdq.load("baxter_right", backend="c")
    lib = m.evaluator
    calls = []
    batch = lib.batch

    def counting(name, *inputs):
        calls.append(name)
        return batch(name, *inputs)

    lib.batch = counting
    try:
        Q, _ = _batch(m, np.random.default_rng(1), 500)
        m.fk_jacobian(Q)
        assert calls == ["fk_jacobian"]                  # one C call for 500 samples
    finally:
        del lib.batch
    Q[123, 4] = np.nan
    with pytest.raises(InputError, match="row 123"):
        m.fk(Q)
    with pytest.raises(InputError, match="row 7"):      # the C's own status, past the Python check
        lib.batch("fk", np.r_[np.zeros((7, 7)), [[np.inf] * 7]])
    with pytest.raises(InputError, match="dq"):
        m.jacobian_dot(Q[:3], np.zeros((2, 7)))


@needs_cc
def test_c_batch_split_over_threads(monkeypatch):
    """Chunks of a batch run in parallel threads: results as Pinocchio's, the first bad row named."""
    from screwdq.codegen import clib

    monkeypatch.setattr(clib, "BATCH_CHUNK", 16)
    monkeypatch.setattr(clib, "batch_threads", lambda n: max(1, min(3, n // 16)))
    m = screwdq.load("baxter_right", backend="c")
    ref = PinocchioChain(m.table)
    Q, _ = _batch(m, np.random.default_rng(3), 100)
    X, J = m.fk_jacobian(Q)
    for i in range(0, 100, 7):
        x, Jw, _, _ = ref.evaluate(Q[i], np.zeros(7))
        assert pose_error(X[i], x) < 1e-10 and np.abs(J[i] - Jw).max() < 1e-10
    Q[[90, 40]] = np.nan                       # in the third and the first chunk
    with pytest.raises(InputError, match="row 40"):
        m.evaluator.batch("fk", Q)


@needs_cc
def test_fast_single_call_inputs_and_threads():
    """Lists, integer and non-contiguous inputs give the same pose; NaN is refused; threads
    sharing one model get their own results."""
    m, ref = screwdq.load("baxter_right", backend="c"), PinocchioChain(models.load("baxter_right").table)
    rng = np.random.default_rng(2)
    Q, _ = _batch(m, rng, 64)
    F = np.asfortranarray(Q)
    for i in range(5):
        x = ref.evaluate(Q[i], np.zeros(7))[0]
        for q in (Q[i], list(Q[i]), F[i], Q[i].reshape(7, 1)[:, 0]):
            assert pose_error(m.fk(q), x) < 1e-10
        x2, J = m.fk_jacobian(F[i])
        assert pose_error(x2, x) < 1e-10 and J.shape == (6, 7)
    assert pose_error(m.fk([0, 0, 0, 0, 0, 0, 0]), ref.evaluate(np.zeros(7), np.zeros(7))[0]) < 1e-10
    with pytest.raises(InputError, match="NaN"):
        m.fk([0, 0, np.nan, 0, 0, 0, 0])
    expected = [ref.evaluate(q, np.zeros(7))[0] for q in Q]
    bad = []

    def worker(k):
        for _ in range(200):
            i = (k * 7 + _) % len(Q)
            if pose_error(m.fk(Q[i]), expected[i]) > 1e-10:
                bad.append(i)
    threads = [threading.Thread(target=worker, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not bad


def _relative_pose_pinocchio(d, q):
    """x_r* x_t of the two EEs from Pinocchio's SE3 (sticks: identity)."""
    ref_r, ref_t = PinocchioChain(d.ref.table), PinocchioChain(d.tool.table)
    Mr = dq_to_se3(ref_r.evaluate(q[:d.n_ref], np.zeros(d.n_ref))[0])
    Mt = dq_to_se3(ref_t.evaluate(q[d.n_ref:], np.zeros(d.n_tool))[0])
    return se3_to_dq(Mr.inverse() * Mt)


@pytest.mark.parametrize("backend", BACKENDS)
def test_dual_arm_batch(backend):
    d = screwdq.load_dual("baxter_dual", backend=backend)
    rng = np.random.default_rng(5)
    Q = rng.uniform(-1.2, 1.2, (12, d.n))
    R = d.relative_pose(Q)
    assert R.shape == (12, 8)
    for i in range(12):
        assert pose_error(R[i], _relative_pose_pinocchio(d, Q[i])) < 1e-10
    xr, xt = d.ee_poses(Q)
    assert xr.shape == xt.shape == (12, 8)
    assert pose_error(xr[3], PinocchioChain(d.ref.table).evaluate(Q[3, :7], np.zeros(7))[0]) < 1e-10
    # relative Jacobian: the twist 2 ẋ x* of the relative pose (A.53), by central differences
    Jr = d.relative_jacobian(Q)
    assert Jr.shape == (12, 6, d.n)
    from screwdq.symbolic.dual_quaternion import dq_conj, dq_mul

    h = 1e-6
    for i in (0, 5):
        for j in range(d.n):
            e = np.zeros(d.n)
            e[j] = h
            xdot = (d.relative_pose(Q[i] + e) - d.relative_pose(Q[i] - e)) / (2 * h)
            tw = 2 * np.array(dq_mul(xdot, dq_conj(R[i]))).ravel()
            assert np.abs(np.r_[tw[1:4], tw[5:8]] - Jr[i][:, j]).max() < 1e-7
    for f in ("absolute_pose", "absolute_jacobian", "conventional_relative_jacobian"):
        B = getattr(d, f)(Q)
        assert B.shape[0] == 12
    with pytest.raises(InputError, match="14 entries"):
        d.relative_pose(np.zeros((3, 13)))


@needs_cc
@pytest.mark.parametrize("function", ["fk", "fk_jacobian", "jacobian_dot"])
def test_generated_library_loads_back_into_casadi(function):
    """casadi.external on the library's CasADi-integer entry points equals the CasADi Function,
    also inside an MX graph (what an optimal-control problem would build)."""
    m = screwdq.load("baxter_right", backend="c")
    ext = m.evaluator.casadi_function(function)
    f = models.load("baxter_right").functions[function]
    assert ext.n_in() == f.n_in() and ext.n_out() == f.n_out()
    assert [ext.size_out(i) for i in range(ext.n_out())] == [f.size_out(i) for i in range(f.n_out())]
    rng = np.random.default_rng(9)
    for _ in range(5):
        args = [rng.uniform(-2, 2, 7) for _ in range(f.n_in())]
        for a, b in zip(ext.call(args), f.call(args)):
            assert np.abs(np.array(a) - np.array(b)).max() < 1e-13
    q = ca.MX.sym("q", 7)
    ins = [q] + [ca.DM.ones(7)] * (f.n_in() - 1)
    g = ca.Function("g", [q], [ca.sumsqr(ext.call(ins)[0])])
    q0 = rng.uniform(-1, 1, 7)
    ref = float(ca.sumsqr(f.call([q0] + [np.ones(7)] * (f.n_in() - 1))[0]))
    assert abs(float(g(q0)) - ref) < 1e-12
