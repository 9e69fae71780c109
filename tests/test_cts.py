"""Dual-arm cooperative task space (thesis ch. 2): poses, Jacobians, virtual sticks, baseline, bad input.

References are written here independently: Pinocchio SE3 algebra (log6/exp6,
log3/exp3, action matrices) on poses converted with ``dq_to_se3``, and central
finite differences of our poses through ``pin.log6``.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import screwdq.models as M
from screwdq.errors import InputError
from screwdq.symbolic import cts
from screwdq.symbolic.chain import screw_jacobian

from conftest import as_np, dq_to_se3, random_se3, se3_to_dq
from screwdq.symbolic.dual_quaternion import dq_mul

IDENT = np.array([1.0, 0, 0, 0, 0, 0, 0, 0])
H = 1e-6
FD_TOL = 1e-7


@pytest.fixture(scope="module")
def baxter():
    return M.load_dual("baxter_dual")


@pytest.fixture(scope="module")
def prismatic_dual():
    """test_chain (revolute, prismatic, continuous, revolute) as *both* arms, one shifted by a stick."""
    return M.dual_arm("test_chain", "test_chain", name="test_chain×2")


def random_q(model, rng):
    lo = np.where(np.isfinite(model.lower), model.lower, -np.pi)
    hi = np.where(np.isfinite(model.upper), model.upper, np.pi)
    return rng.uniform(lo, hi)


def random_stick(rng, length=0.3):
    return se3_to_dq(random_se3(rng, scale=length))


def fd_twist(pose, q, h=H):
    """Columns log6(X(q+h eᵢ) X(q−h eᵢ)⁻¹)/(2h), angular first."""
    cols = []
    for i in range(q.size):
        e = np.zeros(q.size)
        e[i] = h
        nu = pin.log6(dq_to_se3(pose(q + e)) * dq_to_se3(pose(q - e)).inverse()).vector / (2 * h)
        cols.append(np.r_[nu[3:], nu[:3]])
    return np.array(cols).T


# -- poses ------------------------------------------------------------------------

def test_relative_pose_is_x_r_conj_x_t(baxter, rng):
    for _ in range(5):
        q = random_q(baxter, rng)
        s = (random_stick(rng), random_stick(rng))
        x_r = dq_to_se3(baxter.ref.fk(q[:7])) * dq_to_se3(s[0])
        x_t = dq_to_se3(baxter.tool.fk(q[7:])) * dq_to_se3(s[1])
        ref = x_r.inverse() * x_t
        got = dq_to_se3(baxter.relative_pose(q, sticks=s))
        assert np.allclose(got.homogeneous, ref.homogeneous, atol=1e-12)


def test_zero_length_sticks_are_the_end_effectors(baxter, rng):
    q = random_q(baxter, rng)
    x_r, x_t = baxter.tip_poses(q)
    assert np.allclose(x_r, baxter.ref.fk(q[:7]), atol=1e-15)
    assert np.allclose(x_t, baxter.tool.fk(q[7:]), atol=1e-15)
    assert np.allclose(baxter.relative_pose(q), baxter.relative_pose(q, sticks=(IDENT, IDENT)))
    # and the conventional Jacobians are the arms' own at the EEs (2.34, 2.35)
    Jr = baxter.ref.conventional_jacobian(q[:7])
    Jt = baxter.tool.conventional_jacobian(q[7:])
    assert np.allclose(baxter.conventional_relative_jacobian(q), np.hstack([-Jr, Jt]), atol=1e-14)
    assert np.allclose(baxter.conventional_absolute_jacobian(q), np.hstack([Jr, Jt]) / 2, atol=1e-14)


def test_absolute_pose_thesis_convention(baxter, rng):
    """Mid-point of the tips; orientation R_r exp(½ log(R_rel)) (2.23–2.27)."""
    for _ in range(10):
        q = random_q(baxter, rng)
        s = (random_stick(rng), random_stick(rng))
        Mr, Mt = (dq_to_se3(x) for x in baxter.tip_poses(q, sticks=s))
        R = Mr.rotation @ pin.exp3(0.5 * pin.log3(Mr.rotation.T @ Mt.rotation))
        got = dq_to_se3(baxter.absolute_pose(q, sticks=s))
        assert np.allclose(got.translation, (Mr.translation + Mt.translation) / 2, atol=1e-12)
        assert np.allclose(got.rotation, R, atol=1e-10)


def test_absolute_pose_conventions_agree_in_orientation_not_position(baxter, rng):
    gaps = []
    for _ in range(20):
        q = random_q(baxter, rng)
        s = (random_stick(rng), random_stick(rng))
        a = dq_to_se3(baxter.absolute_pose(q, "thesis", sticks=s))
        b = dq_to_se3(baxter.absolute_pose(q, "screw", sticks=s))
        assert np.allclose(a.rotation, b.rotation, atol=1e-12)
        Mr, Mt = (dq_to_se3(x) for x in baxter.tip_poses(q, sticks=s))
        ref = Mr * pin.exp6(0.5 * pin.log6(Mr.inverse() * Mt))
        assert np.allclose(b.homogeneous, ref.homogeneous, atol=1e-10)
        gaps.append(np.linalg.norm(a.translation - b.translation))
    assert max(gaps) > 1e-2          # E9: the positions differ
    # At Baxter's home, no sticks: the screw mid-point is 0.41 m off the arithmetic one.
    a = dq_to_se3(baxter.absolute_pose(np.zeros(14), sticks=(IDENT, IDENT)))
    b = dq_to_se3(baxter.absolute_pose(np.zeros(14), "screw", sticks=(IDENT, IDENT)))
    assert np.allclose(a.translation, [0.797462, 0, 0.320976], atol=1e-6)
    assert 0.4 < np.linalg.norm(a.translation - b.translation) < 0.42


def test_conventions_agree_when_relative_axis_passes_through_reference_tip(baxter, rng):
    """ρ = 0 (tips meeting, then the tool tip turned): both mid-points coincide (E9)."""
    q = random_q(baxter, rng)
    x_abs = baxter.absolute_pose(q, sticks=(IDENT, IDENT))
    s_r, s_t = baxter.sticks_to_frame(q, x_abs)
    turn = se3_to_dq(pin.SE3(pin.exp3(np.array([0.7, 0.0, 0.0])), np.zeros(3)))   # 40° about x
    s_t = as_np(dq_mul(s_t, turn))
    a = baxter.absolute_pose(q, "thesis", sticks=(s_r, s_t))
    b = baxter.absolute_pose(q, "screw", sticks=(s_r, s_t))
    assert np.allclose(dq_to_se3(a).homogeneous, dq_to_se3(b).homogeneous, atol=1e-12)


# DQ Robotics' absolute pose, written here from its definitions (E9): the cooperative dual task
# space's absolute_pose is x_2 (x_2* x_1)^½ (x_2 the reference), pow(x, a) = exp(a log x) with
# the decoupled log ½ θ n + ε ½ t (θ = 2 acos(s) ∈ [0, 2π], t = 2 d r*), exp(p + ε d) = r + ε d r.

def _q(a, b):
    return np.r_[a[0] * b[0] - a[1:] @ b[1:], a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:])]


def _dq(x, y):
    return np.r_[_q(x[:4], y[:4]), _q(x[:4], y[4:]) + _q(x[4:], y[:4])]


def _dqrobotics_pow(x, a):
    r, d = x[:4], x[4:]
    theta = 2 * np.arccos(np.clip(r[0], -1, 1))
    n = r[1:] / np.sin(theta / 2) if np.sin(theta / 2) > 0 else np.array([0.0, 0, 1])
    t = 2 * _q(d, r * [1, -1, -1, -1])[1:]
    p, dd = a * 0.5 * theta * n, a * 0.5 * t          # a · log x
    phi = np.linalg.norm(p)
    rr = np.r_[np.cos(phi), np.sin(phi) / phi * p if phi > 0 else np.zeros(3)]
    return np.r_[rr, _q(np.r_[0.0, dd], rr)]


def _dqrobotics_absolute_pose(x_ref, x_tool, normalise=True):
    rel = _dq(x_ref * [1, -1, -1, -1, 1, -1, -1, -1], x_tool)
    if normalise and rel[0] < 0:
        rel = -rel
    return _dq(x_ref, _dqrobotics_pow(rel, 0.5))


def test_dqrobotics_reference_closed_form():
    """The reference above: half of 90° about z at (0.2, 0, 0) is 45° at the mid-point (0.1, 0, 0)."""
    x_t = se3_to_dq(pin.SE3(pin.exp3(np.array([0, 0, np.pi / 2])), np.array([0.2, 0, 0])))
    got = dq_to_se3(_dqrobotics_absolute_pose(IDENT, x_t))
    assert np.allclose(got.rotation, pin.exp3(np.array([0, 0, np.pi / 4])), atol=1e-15)
    assert np.allclose(got.translation, [0.1, 0, 0], atol=1e-15)
    # −x_t is the same frame; unnormalised, θ = 2 acos(−cos 45°) = 270° about −z (the long way
    # round), half of it 135° about −z: 180° away from the 45° about +z above
    got = dq_to_se3(_dqrobotics_absolute_pose(IDENT, -x_t, normalise=False))
    assert np.allclose(got.rotation, pin.exp3(np.array([0, 0, -3 * np.pi / 4])), atol=1e-15)
    assert np.allclose(got.translation, [0.1, 0, 0], atol=1e-15)


@pytest.mark.parametrize("which", ["baxter", "prismatic_dual"])
def test_thesis_absolute_pose_is_dqrobotics_with_normalised_relative_pose(which, baxter, prismatic_dual, rng):
    """E9: the thesis convention (2.23)–(2.27) = DQ Robotics' x_r (x_r* x_t)^½ (decoupled log), sign-normalised."""
    model = {"baxter": baxter, "prismatic_dual": prismatic_dual}[which]
    worst = 0.0
    for k in range(40):
        q = random_q(model, rng)
        s = (IDENT, IDENT) if k < 5 else (random_stick(rng), random_stick(rng))
        x_r, x_t = model.tip_poses(q, sticks=s)
        ours = model.absolute_pose(q, sticks=s)
        for sign in (1, -1):          # x_t and −x_t: one frame; the normalised relative pose is the same
            worst = max(worst, np.max(np.abs(_dqrobotics_absolute_pose(x_r, sign * x_t) - ours)))
    assert worst < 1e-12


def test_dqrobotics_without_normalisation_turns_the_long_way(baxter, rng):
    """E9: with a negative relative scalar DQ Robotics' pow takes θ ∈ (π, 2π): a frame half a turn off ours."""
    for _ in range(10):
        q = random_q(baxter, rng)
        s = (random_stick(rng), random_stick(rng))
        x_r, x_t = baxter.tip_poses(q, sticks=s)
        rel = _dq(x_r * [1, -1, -1, -1, 1, -1, -1, -1], x_t)
        if rel[0] > 0:
            x_t, rel = -x_t, -rel                     # the same frame, relative scalar < 0
        theta = 2 * np.arccos(rel[0])                 # the angle DQ Robotics' log takes
        assert np.pi < theta < 2 * np.pi
        ours = dq_to_se3(baxter.absolute_pose(q, sticks=s))
        theirs = dq_to_se3(_dqrobotics_absolute_pose(x_r, x_t, normalise=False))
        assert np.allclose(theirs.translation, ours.translation, atol=1e-12)   # decoupled: mid-point
        turn = pin.log3(ours.rotation.T @ theirs.rotation)
        assert abs(np.linalg.norm(turn) - np.pi) < 1e-6                       # half a turn apart
        # about the relative axis (expressed in the absolute frame it is the same axis)
        l_rel = pin.log3(dq_to_se3(rel).rotation)
        assert abs(abs(turn @ l_rel) / (np.linalg.norm(turn) * np.linalg.norm(l_rel)) - 1) < 1e-6
        # ours does not depend on the sign of x_t
        assert np.allclose(dq_to_se3(baxter.absolute_pose(q, sticks=(s[0], -s[1]))).homogeneous,
                           ours.homogeneous, atol=1e-12)


# -- virtual sticks, Algorithms 2–4 ------------------------------------------------

def test_algorithm_4_inverts_the_absolute_pose(rng):
    for _ in range(10):
        x_r, x_t = se3_to_dq(random_se3(rng)), se3_to_dq(random_se3(rng))
        x_rel = as_np(cts.relative_pose(x_r, x_t))
        x_abs = as_np(cts.absolute_pose(x_r, x_t))
        ee = as_np(cts.ref_tool_from_absolute_relative(x_abs, x_rel))
        for got, ref in ((ee[:8], x_r), (ee[8:], x_t)):
            assert np.allclose(dq_to_se3(got).homogeneous, dq_to_se3(ref).homogeneous, atol=1e-12)
        # Algorithm 2 = the thesis absolute pose seen from the reference frame
        rabs = as_np(cts.absolute_pose_in_reference_frame(x_rel))
        ref = dq_to_se3(x_r).inverse() * dq_to_se3(x_abs)
        assert np.allclose(dq_to_se3(rabs).homogeneous, ref.homogeneous, atol=1e-12)


def test_algorithm_3_sticks_meet_at_the_absolute_pose(baxter, rng):
    q = random_q(baxter, rng)
    x_r, x_t = baxter.ee_poses(q)
    x_rel = as_np(cts.relative_pose(x_r, x_t))
    x_abs = se3_to_dq(random_se3(rng))                 # any desired absolute pose
    s_r, s_t = baxter.sticks_from_absolute_relative(x_abs, x_rel)
    # the sticks only depend on the relative pose: tips meet wherever the EEs are
    rel_tips = baxter.relative_pose(q, sticks=(s_r, s_t))
    assert np.allclose(dq_to_se3(rel_tips).homogeneous, np.eye(4), atol=1e-12)
    # and the absolute pose of the tips is the thesis absolute pose of the EEs
    abs_tips = baxter.absolute_pose(q, sticks=(s_r, s_t))
    abs_ee = baxter.absolute_pose(q, sticks=(IDENT, IDENT))
    assert np.allclose(dq_to_se3(abs_tips).homogeneous, dq_to_se3(abs_ee).homogeneous, atol=1e-12)


def test_sticks_change_at_run_time_without_rebuilding(baxter, rng):
    arm = M.load_dual("baxter_dual")
    q = random_q(arm, rng)
    f = arm.functions["relative_jacobian"]
    J0 = arm.relative_jacobian(q)
    s = (random_stick(rng), random_stick(rng))
    arm.set_sticks(*s)
    assert arm.functions["relative_jacobian"] is f
    J1 = arm.relative_jacobian(q)
    assert not np.allclose(J0, J1)
    assert np.allclose(arm.relative_jacobian(q, sticks=(IDENT, IDENT)), J0)   # per-call override
    assert np.allclose(arm.sticks[0], s[0]) and np.allclose(arm.sticks[1], s[1])
    arm.set_sticks(stick_t=IDENT)                       # one stick at a time
    assert np.allclose(arm.sticks[0], s[0]) and np.allclose(arm.sticks[1], IDENT)
    # sticks via the constructor, as a dict
    arm2 = M.dual_arm("baxter_right", "baxter_left", sticks={"ref": s[0], "tool": s[1]})
    assert np.allclose(arm2.relative_jacobian(q), J1)


def test_stick_to_point_reaches_the_point(baxter, rng):
    q = random_q(baxter, rng)
    x_r, _ = baxter.ee_poses(q)
    p = np.array([0.7, 0.1, 0.3])
    s = as_np(cts.stick_to_point(x_r, p))
    tip = dq_to_se3(as_np(cts.stick_tip_pose(x_r, s)))
    assert np.allclose(tip.translation, p, atol=1e-14)
    assert np.allclose(tip.rotation, dq_to_se3(x_r).rotation, atol=1e-14)


# -- Jacobians ---------------------------------------------------------------------

@pytest.mark.parametrize("which", ["baxter", "prismatic_dual", "mixed"])
def test_jacobians_vs_finite_differences(which, baxter, prismatic_dual, rng):
    model = {"baxter": baxter, "prismatic_dual": prismatic_dual,
             "mixed": M.dual_arm("baxter_right", "test_chain")}[which]
    for k in range(4):
        q = random_q(model, rng)
        s = (IDENT, IDENT) if k == 0 else (random_stick(rng), random_stick(rng))
        Jrel = model.relative_jacobian(q, sticks=s)
        assert np.max(np.abs(Jrel - fd_twist(lambda x: model.relative_pose(x, sticks=s), q))) < FD_TOL
        fd_abs = fd_twist(lambda x: model.absolute_pose(x, sticks=s), q)
        assert np.max(np.abs(model.absolute_jacobian(q, sticks=s) - fd_abs)) < FD_TOL
        # the tip mid-point: linear rows of (2.34) exactly
        mid = lambda x: dq_to_se3(model.absolute_pose(x, sticks=s)).translation
        dmid = np.array([(mid(q + H * e) - mid(q - H * e)) / (2 * H) for e in np.eye(model.n)]).T
        assert np.max(np.abs(model.conventional_absolute_jacobian(q, sticks=s)[3:] - dmid)) < FD_TOL


def test_prismatic_columns(prismatic_dual, rng):
    """(2.20): a prismatic column is ∓[0; ʳl]; (2.33): [0; l/2] for both arms."""
    m = prismatic_dual
    q = random_q(m, rng)
    s = (random_stick(rng), random_stick(rng))
    tr = m.ref.table
    i = tr.types.index("prismatic")
    J_r = as_np(screw_jacobian(ca.DM(tr.screws), tr.types, q[:4])[:, i])     # [0; l] in base
    Mr = dq_to_se3(m.tip_poses(q, sticks=s)[0])
    l_r = Mr.rotation.T @ J_r[3:]
    Jrel = m.relative_jacobian(q, sticks=s)
    assert np.allclose(Jrel[:, i], np.r_[0, 0, 0, -l_r], atol=1e-14)
    J_t = as_np(screw_jacobian(ca.DM(tr.screws), tr.types, q[4:])[:, i])
    l_t = Mr.rotation.T @ J_t[3:]
    assert np.allclose(Jrel[:, 4 + i], np.r_[0, 0, 0, l_t], atol=1e-14)
    for as_printed in (False, True):
        Ja = m.absolute_jacobian(q, as_printed=as_printed, sticks=s)
        assert np.allclose(Ja[:, i], np.r_[0, 0, 0, J_r[3:] / 2], atol=1e-14)
        assert np.allclose(Ja[:, 4 + i], np.r_[0, 0, 0, J_t[3:] / 2], atol=1e-14)


def test_relative_jacobian_from_single_arm_jacobians_and_adjoint(baxter, rng):
    for _ in range(5):
        q = random_q(baxter, rng)
        s = (random_stick(rng), random_stick(rng))
        Jr, Jt = baxter.ref.jacobian(q[:7]), baxter.tool.jacobian(q[7:])
        Mr = dq_to_se3(baxter.tip_poses(q, sticks=s)[0])
        A = Mr.inverse().toActionMatrix()
        sw = lambda J: np.vstack([J[3:], J[:3]])
        ref = sw(A @ sw(np.hstack([-Jr, Jt])))
        assert np.allclose(baxter.relative_jacobian(q, sticks=s), ref, atol=1e-12)


def test_printed_absolute_jacobian_gap(baxter, rng):
    """(2.33) = exact when the tips do not rotate relative to each other; gap ≤ ½ tan(θ/4) otherwise."""
    q = random_q(baxter, rng)
    x_abs = baxter.absolute_pose(q, sticks=(IDENT, IDENT))
    s = baxter.sticks_to_frame(q, x_abs)
    assert np.allclose(baxter.absolute_jacobian(q, as_printed=True, sticks=s),
                       baxter.absolute_jacobian(q, sticks=s), atol=1e-14)
    for theta in (0.3, 1.0, 2.5):
        turn = se3_to_dq(pin.SE3(pin.exp3(theta * np.array([0.0, 0.6, 0.8])), np.zeros(3)))
        st = se3_to_dq(dq_to_se3(s[1]) * dq_to_se3(turn))
        gap = baxter.absolute_jacobian(q, as_printed=True, sticks=(s[0], st)) - baxter.absolute_jacobian(
            q, sticks=(s[0], st))
        assert 1e-3 < np.max(np.abs(gap[:3])) <= 0.5 * np.tan(theta / 4) + 1e-12


def test_exact_angular_velocity_closed_form(rng):
    """ω_abs = ½(ω_r + ω_t) + ½ g × (ω_r − ω_t), g = tan(θ/4) l, against FD of q_r q_rel^½."""
    for _ in range(10):
        Mr, Mt = random_se3(rng), random_se3(rng)
        wr, wt = rng.normal(size=3), rng.normal(size=3)
        h = 1e-6
        def R_abs(t):
            Rr = pin.exp3(wr * t) @ Mr.rotation
            Rt = pin.exp3(wt * t) @ Mt.rotation
            return Rr @ pin.exp3(0.5 * pin.log3(Rr.T @ Rt))
        w_fd = pin.log3(R_abs(h) @ R_abs(-h).T) / (2 * h)
        # our closed form through absolute_jacobian: one revolute joint per arm, axes along wr, wt
        Sr = np.r_[wr / np.linalg.norm(wr), 0, 0, 0].reshape(6, 1)
        St = np.r_[wt / np.linalg.norm(wt), 0, 0, 0].reshape(6, 1)
        J = np.array(cts.absolute_jacobian(ca.DM(Sr), ["revolute"], ca.DM(St), ["revolute"],
                                           se3_to_dq(Mr), se3_to_dq(Mt)))
        w = J[:3, 0] * np.linalg.norm(wr) + J[:3, 1] * np.linalg.norm(wt)
        if np.linalg.norm(pin.log3(Mr.rotation.T @ Mt.rotation)) < np.pi - 1e-3:
            assert np.allclose(w, w_fd, atol=1e-7)


def test_conventional_relative_jacobian_needs_the_frame_change(baxter, rng):
    """E11: (2.35) gives base-frame differences; rotating it by R_rᵀ is not (2.20) (no WTM term)."""
    q = random_q(baxter, rng)
    s = (random_stick(rng), random_stick(rng))
    Mr = dq_to_se3(baxter.tip_poses(q, sticks=s)[0])
    Jc = baxter.conventional_relative_jacobian(q, sticks=s)
    Jrel = baxter.relative_jacobian(q, sticks=s)
    assert np.allclose(Mr.rotation.T @ Jc[:3], Jrel[:3], atol=1e-13)
    e = rng.normal(size=6)
    eb = baxter.error_twist_to_base(q, e, sticks=s)
    assert np.allclose(eb, np.r_[Mr.rotation @ e[:3], Mr.rotation @ e[3:]], atol=1e-14)


# -- symbolic graphs -------------------------------------------------------------------

def test_functions_are_sx_graphs_with_stick_inputs(baxter, rng):
    f = baxter.functions["absolute_jacobian"]
    assert f.name_in() == ["q", "stick_r", "stick_t"] and f.size_out(0) == (6, 14)
    assert isinstance(baxter.symbols.cts.relative_jacobian, ca.SX)
    # generic mode: screws and home as SX symbols build too
    S = ca.SX.sym("S", 6, 2)
    home = ca.SX.sym("home", 8)
    qs = ca.SX.sym("q", 2)
    out = cts.dual_arm_cts(S, ["revolute", "prismatic"], home, S, ["revolute", "revolute"], home,
                           qs, qs)
    assert isinstance(out, cts.CTSTerms) and all(isinstance(v, ca.SX) for v in out)


# -- bad input -------------------------------------------------------------------------

def _one_line(exc):
    msg = str(exc.value)
    assert "\n" not in msg and msg
    return msg


def test_wrong_q_length(baxter):
    with pytest.raises(InputError) as e:
        baxter.relative_jacobian(np.zeros(13))
    assert "14" in _one_line(e)
    for bad in (np.zeros((2, 7)), [np.nan] * 14, "abc"):
        with pytest.raises(InputError) as e:
            baxter.absolute_pose(bad)
        _one_line(e)


def test_bad_sticks_and_options(baxter):
    with pytest.raises(InputError) as e:
        baxter.set_sticks(np.r_[2.0, 0, 0, 0, 0, 0, 0, 0])
    assert "unit" in _one_line(e)
    with pytest.raises(InputError) as e:
        baxter.relative_pose(np.zeros(14), sticks=(IDENT, IDENT[:7]))
    _one_line(e)
    with pytest.raises(InputError) as e:
        baxter.absolute_pose(np.zeros(14), convention="dqrobotics")   # E9: not a convention of ours
    assert "convention" in _one_line(e)
    with pytest.raises(InputError) as e:
        M.dual_arm("baxter_right", "baxter_left", sticks=IDENT)
    _one_line(e)
    with pytest.raises(InputError) as e:
        M.load_dual("nope")
    assert "baxter_dual" in _one_line(e)
    with pytest.raises(InputError):
        M.dual_arm("nope", "baxter_left")


# -- verification wiring -----------------------------------------------------------------

def test_verify_runs_the_dual_checks():
    from screwdq.verify.run import DEFAULT_MODELS, run_verify

    assert "baxter" in DEFAULT_MODELS        # the built-in robot file: its arms and its dual pair
    rep = run_verify(["baxter_dual"], samples=20)
    assert rep["passed"], [c for c in rep["checks"] if not c["passed"]]
    sampled = [c for c in rep["checks"] if not c["name"].startswith("joint_names")]   # that one: the list
    assert all(c["samples"] >= 20 for c in sampled)
    names = {c["name"] for c in rep["checks"]}
    assert "joint_names: each joint once" in names
    assert "relative_jacobian vs finite differences" in names
    assert {f["erratum"] for f in rep["findings"]} >= {"E6", "E9", "E11"}
    table = next(f for f in rep["findings"] if f["erratum"] == "E6")["gap_table"]
    assert table[0]["theta_deg"] == 0 and table[0]["max_gap_angular"] < 1e-12
    assert table[-1]["max_gap_angular"] > 0.3


def test_finite_at_zero_and_half_turn_and_sign_invariant(baxter, rng):
    """No NaN/Inf at θ_rel = 0, 1e-13, π (E7-style edges); a stick and its negative (same pose) agree
    (but at exactly π, where the half rotation has two answers)."""
    q = random_q(baxter, rng)
    x_abs = baxter.absolute_pose(q, sticks=(IDENT, IDENT))
    s_r, s_t = baxter.sticks_to_frame(q, x_abs)
    for ang in (0.0, 1e-13, 1e-8, np.pi - 1e-9, np.pi):
        turn = np.r_[np.cos(ang / 2), 0, 0, np.sin(ang / 2), 0, 0, 0, 0]
        st = as_np(dq_mul(s_t, turn))
        for key, f in baxter.functions.items():
            a = np.array(f(q, s_r, st))
            b = np.array(f(q, s_r, -st))
            assert np.all(np.isfinite(a)), (key, ang)
            if key in ("relative_pose", "x_t"):
                assert np.allclose(a, -b, atol=1e-15)
            elif ang == np.pi and key in ("absolute_pose", "absolute_pose_screw", "absolute_jacobian"):
                continue    # exactly half a turn: two half-way frames, the quaternion sign picks one
            elif key.startswith("absolute_pose"):
                assert min(np.max(np.abs(a - b)), np.max(np.abs(a + b))) < 1e-12
            else:
                assert np.allclose(a, b, atol=1e-12), (key, ang)


def test_codegen_entries_are_named_sx_functions(baxter):
    entries = baxter.codegen_entries()
    names = [e[0] for e in entries]
    assert len(set(names)) == len(names) == 13   # 10 CTS outputs + 3 whole control steps
    for name, f, doc, meaning in entries:
        assert f.is_a("SXFunction") and f.name_in()[:3] == ["q", "stick_r", "stick_t"]
        assert doc and set(meaning) >= {"q", "stick_r", "stick_t"}
