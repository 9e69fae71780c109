"""Chapter-4 control laws: identities (4.33)–(4.38), closed loop (4.40), (A.79)–(A.82), (4.6), (4.7)."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from screwdq import models as M
from screwdq.models.control import CONVENTIONAL_GAINS, DQ_GAINS, TABLE_4_1, control_functions, rac_step_function
from screwdq.models.dynamics import dynamics
from screwdq.symbolic import laws as sl
from screwdq.symbolic.dual_quaternion import dq_mul, dual_cross
from screwdq.symbolic.screw import dq_exp
from screwdq.verify.pinocchio_ref import PinocchioChain
from screwdq.errors import InputError
from screwdq.verify.rac import (check_closed_loop, check_closed_loop_robot, check_identities,
                                check_law_matches_identities)

from screwdq.symbolic.dual_quaternion import dq_translation


def as_np(x) -> np.ndarray:
    return np.array(x, dtype=float).reshape(-1)


def test_exact_identities_and_the_433_finding():
    checks, findings = check_identities()
    bad = [c.name for c in checks if not c.passed]
    assert not bad, bad
    assert findings[0]["erratum"] == "(4.33)" and findings[0]["status"] == "confirmed"


def test_our_law_matches_the_exact_expressions():
    c = check_law_matches_identities(samples=10)
    assert c.passed, c


def test_closed_loop_obeys_4_40():
    c = check_closed_loop(duration=2.0)
    assert c.passed, c
    assert c.extra["final_error"] < 1e-2 * c.extra["initial_error"]


def test_closed_loop_check_catches_a_law_without_the_vec_term():
    def wrong(x_d, xi_d, xid_d, x_c, xi_c, lp, lv):
        from screwdq.symbolic.screw import error_dq

        x_e = error_dq(x_d, x_c)
        return sl.dq_rac_acceleration(x_d, xi_d, xid_d, x_c, xi_c, lp, lv) - \
            dual_cross(xi_c, sl.adjoint_conj(x_e, xi_d))

    c = check_closed_loop(duration=1.0, law=wrong)
    assert not c.passed and c.max_error > 1e-4


def _random_unit(rng):
    return as_np(dq_exp(rng.normal(size=6) * 0.5))


def test_two_equilibria_sign_rule():
    rng = np.random.default_rng(0)
    x_d, x_c = _random_unit(rng), _random_unit(rng)
    xi_d, xid_d, xi_c = rng.normal(size=(3, 6))
    a1 = as_np(sl.dq_rac_acceleration(x_d, xi_d, xid_d, x_c, xi_c, 190, 6))
    a2 = as_np(sl.dq_rac_acceleration(-x_d, xi_d, xid_d, x_c, xi_c, 190, 6))
    assert np.allclose(a1, a2, atol=1e-12)
    assert np.allclose(as_np(sl.quaternion_error(x_d[:4], x_c[:4])),
                       as_np(sl.quaternion_error(-x_d[:4], x_c[:4])), atol=1e-15)


def test_feedforward_on_perfect_tracking_E3():
    """On the trajectory both laws return the desired acceleration: α = ω̇_d, not ω_d (E3)."""
    rng = np.random.default_rng(1)
    x = _random_unit(rng)
    xi, xid = rng.normal(size=(2, 6))
    assert np.allclose(as_np(sl.dq_rac_acceleration(x, xi, xid, x, xi, 190, 6)), xid, atol=1e-12)
    sp_ = as_np(sl.classical_setpoint(x, xi, xid))
    p, r, v, w, a, wd = sp_[0:3], sp_[3:7], sp_[7:10], sp_[10:13], sp_[13:16], sp_[16:19]
    out = as_np(sl.conventional_rac_acceleration(p, v, a, r, w, wd, p, v, r, w, 270, 7.5, 270, 7.5))
    assert np.allclose(out, np.r_[wd, a], atol=1e-12)
    assert not np.allclose(out[:3], w)


def test_spatial_classical_acceleration_vs_pinocchio():
    """(A.79)–(A.82): our spatial EE acceleration J q̈ + J̇ q̇, converted, vs Pinocchio's classical one."""
    m = M.load("baxter_right")
    ref = PinocchioChain(m.table)
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.uniform(m.lower, m.upper)
        dq, ddq = rng.normal(size=(2, 7))
        J, Jd = m.jacobian(q), m.jacobian_dot(q, dq)
        a_s = J @ ddq + Jd @ dq
        xi = J @ dq
        p = as_np(dq_translation(m.fk(q)))
        a_c = as_np(sl.spatial_to_classical_acceleration(a_s, xi, p))
        qp, vp = ref.configuration(q, dq)
        _, ap = ref.configuration(q, ddq)
        pin.forwardKinematics(ref.model, ref.data, qp, vp, ap)
        pin.updateFramePlacements(ref.model, ref.data)
        acc = pin.getFrameClassicalAcceleration(ref.model, ref.data, ref.tip, pin.LOCAL_WORLD_ALIGNED)
        assert np.allclose(a_c, np.r_[acc.angular, acc.linear], atol=1e-9)
        spatial = pin.getFrameAcceleration(ref.model, ref.data, ref.tip, pin.WORLD)
        assert np.allclose(a_s, np.r_[spatial.angular, spatial.linear], atol=1e-9)
        back = as_np(sl.classical_to_spatial_acceleration(a_c, xi, p))
        assert np.allclose(back, a_s, atol=1e-12)


def test_damped_pinv_against_numpy_and_at_a_singularity():
    rng = np.random.default_rng(4)
    J = rng.normal(size=(6, 7))
    ref = J.T @ np.linalg.inv(J @ J.T + 0.01 * np.eye(6))
    assert np.allclose(np.array(sl.damped_pinv(J, 0.1)), ref, atol=1e-12)
    Js = J.copy()
    Js[5] = Js[4]                                  # rank 5
    out = np.array(sl.damped_pinv(Js, 1e-3))
    assert np.all(np.isfinite(out))


def _setpoint(rng):
    return _random_unit(rng), rng.normal(size=6) * 0.3, rng.normal(size=6)


@pytest.mark.parametrize("controller", ["dq", "conventional"])
def test_step_realises_the_commanded_acceleration_and_torque(controller):
    """(4.6): J q̈ + J̇ q̇ = a_cmd (μ → 0; the posture term stays in the null space); (4.7): τ = rnea."""
    m = M.load("baxter_right")
    f = rac_step_function(m, controller)
    d = dynamics(m)
    rng = np.random.default_rng(5)
    gains = list(TABLE_4_1[controller])
    gains[-3] = 1e-7                              # μ
    for _ in range(5):
        q = rng.uniform(m.lower, m.upper) * 0.5
        dq = rng.normal(size=7) * 0.5
        x_d, xi_d, xid_d = _setpoint(rng)
        x_d = dq_mul(x_d, m.fk(q))
        tau, ddq, a, e, w_e = (as_np(v) for v in f(q, dq, x_d, xi_d, xid_d, gains, np.zeros(7)))
        if controller == "dq":
            J, r = m.jacobian(q), m.jacobian_dot(q, dq) @ dq
        else:
            J = m.conventional_jacobian(q)
            xi = m.jacobian(q) @ dq
            p = as_np(dq_translation(m.fk(q)))
            r = as_np(sl.spatial_to_classical_acceleration(m.jacobian_dot(q, dq) @ dq, xi, p))
        assert np.allclose(J @ ddq + r, a, atol=1e-6 * max(1, np.max(np.abs(a))))
        assert np.allclose(tau, d.rnea(q, dq, ddq), atol=1e-9)


def test_registry_lists_sx_functions_for_codegen():
    m = M.load("baxter_right")
    fns = dict(control_functions(m))
    assert {"rnea", "mass_matrix", "bias", "gravity", "rac_dq_acceleration", "rac_conventional_acceleration",
            "rac_dq_step", "rac_conventional_step"} <= set(fns)
    for name, f in fns.items():
        assert f.is_a("SXFunction"), name
        args = [np.full(f.size_in(k), 0.1) for k in range(f.n_in())]
        assert all(np.all(np.isfinite(np.array(v))) for v in f.call(args)), name
    assert fns["rac_dq_step"].size_in("gains") == (len(DQ_GAINS), 1)
    assert fns["rac_conventional_step"].size_in("gains") == (len(CONVENTIONAL_GAINS), 1)


def test_step_is_finite_at_a_singularity():
    """Baxter at q = 0 has aligned wrist/forearm axes; the damped inverse keeps τ finite."""
    m = M.load("baxter_left")
    f = rac_step_function(m, "dq")
    out = f(np.zeros(7), np.zeros(7), m.fk(np.zeros(7)), np.zeros(6), np.zeros(6),
            list(TABLE_4_1["dq"]), np.zeros(7))
    assert all(np.all(np.isfinite(np.array(v))) for v in out)


@pytest.mark.parametrize("controller", ["dq", "conventional"])
def test_step_on_pinocchio_arm_closes_the_designed_loop(controller):
    """Law + (4.6) + (4.7) on Pinocchio's ABA: the task error obeys (4.40) / the PD loops of (4.44)–(4.45)."""
    c = check_closed_loop_robot(M.load("baxter_left"), controller, duration=0.3)
    assert c.passed, c


def test_e3_printed_law_breaks_the_orientation_loop():
    from screwdq.verify.rac import check_e3

    good, finding = check_e3(M.load("baxter_right"), duration=0.3)
    assert good.passed and finding["status"] == "confirmed", finding


def test_closed_loop_robot_needs_six_joints():
    with pytest.raises(InputError, match="n ≥ 6"):
        check_closed_loop_robot(M.load("test_chain"))


# -- the control-law registry (models/laws/) ---------------------------------------------

def test_registry_built_in_laws_and_defaults():
    from screwdq.models import laws

    assert laws.names("cts") == ("dq", "dq_as_printed", "conventional")
    assert laws.names("rac") == ("dq", "conventional")
    assert tuple(laws.get("cts", "dq").gains) == (250.0, 250.0, 250.0, 250.0)            # Table 2.5
    assert laws.get("cts", "conventional").gains._asdict() == {
        "lambda_abs_o": 300.0, "lambda_abs_p": 300.0, "lambda_rel_o": 500.0, "lambda_rel_p": 100.0}
    assert laws.get("rac", "dq").gains[:2] == (190.0, 6.0)                                # Table 4.1
    assert laws.get("rac", "conventional").gains[:4] == (270.0, 7.5, 270.0, 7.5)
    assert DQ_GAINS == laws.get("rac", "dq").gains._fields and TABLE_4_1["dq"] == laws.get("rac", "dq").gains
    with pytest.raises(InputError) as e:
        laws.get("cts", "dq_exact")
    assert "\n" not in str(e.value) and "dq_as_printed" in str(e.value)
    with pytest.raises(InputError):
        laws.laws("pid")


def test_registry_rejects_malformed_laws():
    from screwdq.models import laws
    from screwdq.symbolic.kinematic_control import CTSGains

    dq = laws.get("cts", "dq")
    with pytest.raises(ValueError, match="twice"):
        laws.register(laws.Law("dq", laws.CTS, dq.gains, dq.step, "again"))
    with pytest.raises(ValueError, match="NamedTuple"):
        laws.register(laws.Law("plain", laws.CTS, (1.0, 1.0, 1.0, 1.0), dq.step, "tuple gains"))
    with pytest.raises(ValueError, match="mu, k_p, k_d"):
        laws.register(laws.Law("nomu", laws.RAC, CTSGains(1, 1, 1, 1), dq.step, "no damping"))
    with pytest.raises(ValueError, match="identifier"):
        laws.register(laws.Law("a-b", laws.CTS, dq.gains, dq.step, "bad name"))
    assert laws.names("cts") == ("dq", "dq_as_printed", "conventional")


_NEW_LAW = '''
"""A test law: the DQ CTS law with every gain doubled."""
from screwdq.symbolic.kinematic_control import CTSGains, cts_dq_command

from screwdq.models.laws import CTS, Law, register

register(Law("dq_double", CTS, CTSGains(1.0, 2.0, 3.0, 4.0),
             lambda terms, x_abs_d, x_rel_d, g: cts_dq_command(terms, x_abs_d, x_rel_d, 2 * g),
             "test: DQ CTS step with doubled gains", ("(A.73)",)))
'''

_PROBE = '''
import json, sys
import numpy as np
import screwdq.models.laws as L
L.__path__.append(sys.argv[1])
L._load()                                       # as at import: every module of the folder
from screwdq import models
from screwdq.runtime import experiments
d = models.load_dual("baxter_dual")
q = np.linspace(-0.5, 0.5, 14)
xa, xr = d.absolute_pose(q), d.relative_pose(q)
xa2 = d.absolute_pose(q + 0.01)
g = np.array([1.0, 2.0, 3.0, 4.0])
J1, xi1, _, _ = d.control_step("dq_double", q, xa2, xr, g)
J2, xi2, _, _ = d.control_step("dq", q, xa2, xr, 2 * g)
print(json.dumps({"cts": L.names("cts"),
                  "entries": [e[0] for e in d.codegen_entries()],
                  "run": experiments.get("cts-abs-translation").controllers,
                  "dJ": float(np.max(np.abs(J1 - J2))), "dxi": float(np.max(np.abs(xi1 - xi2))),
                  "xi": float(np.max(np.abs(xi1)))}))
'''


def test_a_new_law_is_one_file(tmp_path):
    """A module dropped beside the built-in laws is picked up by the dual-arm model (its control
    functions and code-generation entries) and by ``screwdq run --controller``."""
    import json
    import subprocess
    import sys

    (tmp_path / "cts_dq_double.py").write_text(_NEW_LAW)
    out = subprocess.run([sys.executable, "-c", _PROBE, str(tmp_path)], capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["cts"] == ["dq", "dq_as_printed", "conventional", "dq_double"]
    assert "cts_step_dq_double" in r["entries"] and "dq_double" in r["run"]
    # the new step equals the built-in DQ step with doubled gains
    assert r["xi"] > 1e-3 and r["dJ"] == 0.0 and r["dxi"] < 1e-12
