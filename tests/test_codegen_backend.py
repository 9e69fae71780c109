"""The generated C run from Python (``screwdq.load(..., backend="c")``) against CasADi and Pinocchio;
chain rewrites."""
from __future__ import annotations

import os
import shutil

import casadi as ca
import numpy as np
import pytest

import screwdq
from screwdq import models
from screwdq.errors import InputError
from screwdq.models.chain_model import chain_outputs
from screwdq.symbolic import chain as sc
from screwdq.verify.pinocchio_ref import PinocchioChain, pose_error

MODELS = ("baxter_right", "baxter_left", "test_chain")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
needs_cc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")


def configurations(m, rng, k=60):
    """Random q in the limits, plus q with exact 0 and ±π entries and the limits themselves."""
    lo = np.where(np.isfinite(m.lower), m.lower, -np.pi)
    hi = np.where(np.isfinite(m.upper), m.upper, np.pi)
    Q = [rng.uniform(lo, hi) for _ in range(k)]
    Q += [np.zeros(m.n), np.full(m.n, np.pi), np.full(m.n, -np.pi), lo, hi]
    mixed = rng.uniform(-np.pi, np.pi, m.n)
    mixed[::2] = 0.0
    mixed[1::3] = np.pi
    Q.append(mixed)
    return Q


@needs_cc
@pytest.mark.parametrize("name", MODELS)
def test_c_backend_equals_casadi_and_pinocchio(name):
    mc = screwdq.load(name, backend="c")
    m = models.load(name)
    ref = PinocchioChain(m.table)
    rng = np.random.default_rng(11)
    worst = dict.fromkeys(("casadi", "pinocchio"), 0.0)
    for q in configurations(m, rng):
        dq = rng.normal(0, 1, m.n)
        c = [mc.fk(q), mc.jacobian(q), mc.conventional_jacobian(q), mc.jacobian_dot(q, dq)]
        for v in c:
            assert np.all(np.isfinite(v))
        p = [m.fk(q), m.jacobian(q), m.conventional_jacobian(q), m.jacobian_dot(q, dq)]
        worst["casadi"] = max(worst["casadi"], *[float(np.max(np.abs(a - b))) for a, b in zip(c, p)])
        x, Jw, Jl, Jd = ref.evaluate(q, dq)
        worst["pinocchio"] = max(worst["pinocchio"], pose_error(c[0], x), float(np.max(np.abs(c[1] - Jw))),
                                 float(np.max(np.abs(c[2] - Jl))), float(np.max(np.abs(c[3] - Jd))))
    assert worst["casadi"] < 1e-12, worst
    assert worst["pinocchio"] < 1e-10, worst


@needs_cc
def test_c_backend_generic_functions_and_cache_location():
    m = screwdq.load("baxter_left", backend="c")
    lib = m.evaluator
    assert not os.path.abspath(lib.path).startswith(ROOT)  # the build lives in the cache, not the repo
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, dq = rng.uniform(-2, 2, 7), rng.normal(size=7)
        gen = m.graphs("generic")
        x, J = lib.call("fk_jacobian_generic", q, m.table.screws, m.table.home)
        xg, Jg = (np.array(v) for v in gen["fk_jacobian"](q, m.table.screws, m.table.home))
        assert np.abs(x.ravel() - xg.ravel()).max() < 1e-12
        assert np.abs(J - Jg).max() < 1e-12
        Jd = lib.call("jacobian_dot_generic", q, dq, m.table.screws, m.table.home)[0]
        assert np.abs(Jd - np.array(gen["jacobian_dot"](q, dq, m.table.screws, m.table.home))).max() < 1e-12
        xs, Js = lib.call("fk_jacobian", q)
        assert np.abs(xs.ravel() - m.fk(q)).max() < 1e-12 and np.abs(Js - m.jacobian(q)).max() < 1e-12
        # the specialised model folds the URDF's right angles snapped within STRUCTURE_TOL
        # (moves it by ~1e-11); the generic one takes the table's screws as they are
        assert np.abs(xs - x).max() < 1e-10 and np.abs(Js - J).max() < 1e-10
        assert np.abs(Jd - m.jacobian_dot(q, dq)).max() < 1e-10


@needs_cc
def test_c_backend_rejects_bad_input():
    m = screwdq.load("test_chain", backend="c")
    with pytest.raises(InputError):
        m.fk([0.0, 0.0, np.nan, 0.0])
    with pytest.raises(InputError):
        m.fk([0.0, 0.0])
    with pytest.raises(InputError):
        m.evaluator.call("fk", [0.0, 0.0, np.inf, 0.0])  # the C wrapper's status 1
    with pytest.raises(InputError):
        screwdq.load("test_chain", backend="fortran")
    with pytest.raises(InputError, match="screwdq.load"):
        models.load("test_chain", backend="c")  # the model layer does not compile C


@needs_cc
def test_c_backend_for_a_screw_table_file(tmp_path):
    """A model that is not built in is generated in memory and compiled on first use."""
    d = models.builtin_table("test_chain").to_dict()
    d["name"] = "my-arm"
    import yaml

    p = tmp_path / "arm.yaml"
    p.write_text(yaml.safe_dump(d))
    mc, m = screwdq.load(str(p), backend="c"), models.load(str(p))
    q = np.array([0.3, 0.05, -1.0, np.pi])
    assert np.abs(mc.fk(q) - m.fk(q)).max() < 1e-13
    assert np.abs(mc.jacobian_dot(q, q) - m.jacobian_dot(q, q)).max() < 1e-12


@needs_cc
def test_c_backend_dual_arm():
    """``screwdq.load_dual(..., backend="c")``: CTS poses, Jacobians and control steps from the C."""
    stick = np.array([1.0, 0, 0, 0, 0, 0, 0, 0.075])            # 0.15 m along the EE z axis
    dc = screwdq.load_dual("baxter_dual", sticks=(stick, stick), backend="c")
    d = models.load_dual("baxter_dual", sticks=(stick, stick))
    assert dc.ref.evaluator is not None and dc.evaluator is not None and d.evaluator is None
    rng = np.random.default_rng(4)
    g = [250.0, 250.0, 250.0, 250.0]
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, d.n)
        for f in ("relative_pose", "absolute_pose", "relative_jacobian", "absolute_jacobian",
                  "conventional_relative_jacobian"):
            assert np.abs(getattr(dc, f)(q) - getattr(d, f)(q)).max() < 1e-12, f
        for a, b in zip(dc.ee_poses(q), d.ee_poses(q)):
            assert np.abs(a - b).max() < 1e-13
        xa, xr = d.absolute_pose(np.zeros(d.n)), d.relative_pose(np.zeros(d.n))
        for a, b in zip(dc.control_step("dq", q, xa, xr, g), d.control_step("dq", q, xa, xr, g)):
            assert np.abs(a - b).max() < 1e-9 * max(1.0, np.abs(b).max())
    with pytest.raises(InputError):
        dc.relative_pose(np.zeros(13))


# -- the chain rewrites used for fewer operations keep the math -------------------------
@pytest.mark.parametrize("name", MODELS)
def test_frame_and_rt_forms_equal_the_plain_chain(name):
    m = models.load(name)
    S, home, types = ca.DM(m.table.screws), ca.DM(m.table.home), m.table.types
    rng = np.random.default_rng(5)
    Sf, hf = sc.express_in_frame(S, home, home)
    for _ in range(10):
        q, dq = rng.uniform(-3, 3, m.n), rng.normal(size=m.n)
        base = {k: [np.array(v) for v in vs] for k, vs in chain_outputs(S, types, home, q, dq).items()}
        framed = {k: [np.array(v) for v in vs] for k, vs in chain_outputs(Sf, types, hf, q, dq, home).items()}
        dqfk = np.array(sc.dq_mul(sc.partial_displacements(S, types, q)[-1], home))
        for k in base:
            for a, b in zip(base[k], framed[k]):
                assert np.abs(a - b).max() < 1e-13, k
        assert np.abs(base["fk_jacobian"][0] - dqfk).max() < 1e-14
        assert np.abs(base["fk"][0] - dqfk).max() < 1e-14
        k = sc.kinematics(S, types, home, q)
        assert np.abs(np.array(k["p"]).ravel() - np.array(sc.dq_translation(dqfk)).ravel()).max() < 1e-14


def test_joint_displacement_rt_matches_the_dq():
    rng = np.random.default_rng(2)
    for jt in ("revolute", "prismatic"):
        for _ in range(20):
            l = rng.normal(size=3)
            l /= np.linalg.norm(l)
            mm = np.cross(rng.normal(size=3), l)
            qi = rng.uniform(-4, 4)
            d = sc.joint_displacement(l, mm, jt, qi)
            r, t = sc.joint_displacement_rt(l, mm, jt, qi)
            assert np.abs(np.array(r).ravel() - np.array(d[0:4]).ravel()).max() < 1e-15
            assert np.abs(np.array(t).ravel() - np.array(sc.dq_translation(d)).ravel()).max() < 1e-14


def test_specialised_graphs_fold_the_sparsest_frame():
    m = models.load("baxter_right")
    assert m.specialised_frame() == "home"
    from screwdq.codegen import count_ops

    spec = count_ops(m.graphs("specialised")["fk_jacobian"])
    gen = count_ops(m.graphs("generic")["fk_jacobian"])
    assert spec["mul"] < gen["mul"]
    with pytest.raises(InputError):
        m.graphs("bogus")
