"""Resolved-acceleration control steps of one chain (thesis §4.3), as CasADi Functions.

:func:`control_functions` returns ``[(name, casadi.Function)]`` for a
:class:`~screwdq.models.chain_model.ChainModel`, its constants folded, for a code
generator to pick up.  All of them are SX graphs with CSE on:

``rac_dq_step(q, dq, x_d, xi_d, xid_d, gains, q_rest) → (tau, ddq, a_cmd, e, w_e)``
    DQ law (4.39) on the screw Jacobian, joint accelerations (4.6) with J̇ from
    (4.41), torques (4.7).  ``gains = [λ_P, λ_V, μ, k_p, k_d]`` (μ: damping of
    the pseudo-inverse; k_p, k_d: null-space posture gains towards ``q_rest``).
    ``e = 2 ln x_e`` (6), ``w_e`` the error twist (4.36).
``rac_conventional_step(q, dq, x_d, xi_d, xid_d, gains, q_rest) → (tau, ddq, a_cmd, e, w_e)``
    Quaternion-feedback law (4.44)–(4.45) on the conventional (KDL-style)
    Jacobian ``[ω; v_ee]``, J̇_c q̇ by (A.79)–(A.80); the set-point is converted
    to positions, point velocity and classical acceleration (A.79)–(A.80).
    ``gains = [λ_Pp, λ_Vp, λ_Po, λ_Vo, μ, k_p, k_d]``; ``a_cmd`` is classical
    ``[α; a_ee]``; ``e = [v_e; p_e]`` (quaternion vector error, position error),
    ``w_e = [ω_e; ṗ_e]``.
``rac_dq_acceleration``, ``rac_conventional_acceleration``
    the laws alone (robot-agnostic inputs, see :mod:`screwdq.symbolic.laws`).
``rnea``, ``mass_matrix``, ``bias``, ``gravity``
    the dynamics of :mod:`screwdq.models.dynamics`.

Set-points ``x_d`` (8), ``xi_d`` = ``[ω; v_o]`` (6), ``xid_d`` its derivative (6)
are in the base frame, as :func:`~screwdq.symbolic.trajectory.screw_setpoint` gives.
"""
from __future__ import annotations

import casadi as ca

from screwdq.symbolic import chain as sc
from screwdq.symbolic import laws as sl
from screwdq.symbolic.dual_quaternion import dq_translation
from screwdq.symbolic.screw import dq_log, error_dq

from .dynamics import DynamicsModel, dynamics as default_dynamics

DQ_GAINS = ("lambda_p", "lambda_v", "mu", "k_p", "k_d")
CONVENTIONAL_GAINS = ("lambda_pp", "lambda_vp", "lambda_po", "lambda_vo", "mu", "k_p", "k_d")

#: Table 4.1's gains, with a small damping and posture gains of our choosing.
TABLE_4_1 = {"dq": (190.0, 6.0, 1e-3, 10.0, 5.0),
             "conventional": (270.0, 7.5, 270.0, 7.5, 1e-3, 10.0, 5.0)}


def _chain(model):
    S = ca.DM(model.table.screws)
    return S, model.table.types, ca.DM(model.table.home)


def rac_step_expressions(model, dyn: DynamicsModel, controller: str, q, dq, x_d, xi_d, xid_d, gains, q_rest,
                         printed_e3: bool = False):
    """The SX outputs ``(tau, ddq, a_cmd, e, w_e)`` of one control step (see module doc).

    ``printed_e3=True`` builds the conventional law as printed in (4.45), with ω_d
    where ω̇_d belongs — only to demonstrate erratum E3.
    """
    S, types, home = _chain(model)
    x_c = sc.kinematics(S, types, home, q)["x"]   # the one pass whose screws J and J̇ share (CSE)
    J = sc.screw_jacobian(S, types, q)
    Jdq = ca.mtimes(sc.jacobian_dot(S, types, q, dq), dq)
    xi_c = ca.mtimes(J, dq)
    if controller == "dq":
        lam_p, lam_v, mu, kp, kd = (gains[i] for i in range(5))
        a = sl.dq_rac_acceleration(x_d, xi_d, xid_d, x_c, xi_c, lam_p, lam_v)
        x_e = error_dq(x_d, x_c)
        e = 2 * dq_log(x_e)
        w_e = sl.error_twist(x_e, xi_d, xi_c)
        Jt, r = J, Jdq
    elif controller == "conventional":
        lpp, lvp, lpo, lvo, mu, kp, kd = (gains[i] for i in range(7))
        sp = sl.classical_setpoint(x_d, xi_d, xid_d)
        p_d, r_d, v_d, w_d, acc_d, wd_d = sp[0:3], sp[3:7], sp[7:10], sp[10:13], sp[13:16], sp[16:19]
        p_c = dq_translation(x_c)
        vel_c = sl.point_velocity(xi_c, p_c)
        a = sl.conventional_rac_acceleration(p_d, v_d, acc_d, r_d, w_d, w_d if printed_e3 else wd_d,
                                             p_c, vel_c[3:6], x_c[0:4],
                                             vel_c[0:3], lpp, lvp, lpo, lvo)
        e = ca.vertcat(sl.quaternion_error(r_d, x_c[0:4]), p_d - p_c)
        w_e = ca.vertcat(w_d - vel_c[0:3], v_d - vel_c[3:6])
        Jt = sc.conventional_jacobian(S, types, home, q)
        r = sl.spatial_to_classical_acceleration(Jdq, xi_c, p_c)    # J̇_c q̇ (A.79, A.80)
    else:
        raise ValueError(f"unknown controller {controller!r} (expected 'dq' or 'conventional')")
    ddq0 = sl.posture_acceleration(q, dq, q_rest, kp, kd)
    ddq = sl.joint_acceleration(Jt, r, a, mu, ddq0)
    H, h = dyn.expressions(q, dq)
    tau = sl.computed_torque(H, h, ddq)
    return tau, ddq, a, e, w_e


def rac_step_function(model, controller: str = "dq", dyn: DynamicsModel | None = None,
                      printed_e3: bool = False) -> ca.Function:
    """``rac_<controller>_step`` as a casadi.Function (see module doc)."""
    dyn = dyn or default_dynamics(model)
    n = model.n
    q, dq, q_rest = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("q_rest", n)
    x_d, xi_d, xid_d = ca.SX.sym("x_d", 8), ca.SX.sym("xi_d", 6), ca.SX.sym("xid_d", 6)
    ng = len(DQ_GAINS) if controller == "dq" else len(CONVENTIONAL_GAINS)
    gains = ca.SX.sym("gains", ng)
    outs = rac_step_expressions(model, dyn, controller, q, dq, x_d, xi_d, xid_d, gains, q_rest, printed_e3)
    return ca.Function(f"rac_{controller}_step", [q, dq, x_d, xi_d, xid_d, gains, q_rest], list(outs),
                       ["q", "dq", "x_d", "xi_d", "xid_d", "gains", "q_rest"],
                       ["tau", "ddq", "a_cmd", "e", "w_e"], {"cse": True})


def law_functions() -> list[tuple[str, ca.Function]]:
    """The two acceleration laws alone, robot-agnostic."""
    x_d, xi_d, xid_d = ca.SX.sym("x_d", 8), ca.SX.sym("xi_d", 6), ca.SX.sym("xid_d", 6)
    x_c, xi_c = ca.SX.sym("x_c", 8), ca.SX.sym("xi_c", 6)
    lam = ca.SX.sym("lam", 2)
    f_dq = ca.Function("rac_dq_acceleration", [x_d, xi_d, xid_d, x_c, xi_c, lam],
                       [sl.dq_rac_acceleration(x_d, xi_d, xid_d, x_c, xi_c, lam[0], lam[1])],
                       ["x_d", "xi_d", "xid_d", "x_c", "xi_c", "lam"], ["a_cmd"], {"cse": True})
    v = {k: ca.SX.sym(k, m) for k, m in (("p_d", 3), ("v_d", 3), ("a_d", 3), ("r_d", 4), ("w_d", 3),
                                         ("wd_d", 3), ("p_c", 3), ("v_c", 3), ("r_c", 4), ("w_c", 3))}
    g = ca.SX.sym("lam", 4)
    a = sl.conventional_rac_acceleration(*v.values(), g[0], g[1], g[2], g[3])
    f_conv = ca.Function("rac_conventional_acceleration", [*v.values(), g], [a], [*v.keys(), "lam"],
                         ["a_cmd"], {"cse": True})
    return [("rac_dq_acceleration", f_dq), ("rac_conventional_acceleration", f_conv)]


def control_functions(model, dyn: DynamicsModel | None = None) -> list[tuple[str, ca.Function]]:
    """Every chapter-4 function of a chain model: ``[(name, casadi.Function)]`` for code generation."""
    dyn = dyn or default_dynamics(model)
    out = [(name, f) for name, f in dyn.functions.items() if name != "coriolis"]
    out += law_functions()
    out += [(f"rac_{c}_step", rac_step_function(model, c, dyn)) for c in ("dq", "conventional")]
    return out


#: Argument meanings of :func:`control_functions` (for generated headers; SI units).
MEANINGS = {
    "q": "joint positions (rad or m), model joint order, from the home configuration",
    "dq": "joint velocities (rad/s or m/s)", "ddq": "joint accelerations (rad/s^2 or m/s^2)",
    "tau": "joint torques/forces (N m or N), tau = H ddq + C dq + G (4.7)",
    "H": "joint-space inertia matrix n x n (kg m^2), column-major", "h": "bias C dq + G (N m)",
    "G": "gravity torques (N m)",
    "x_d": "desired pose UDQ in the base frame", "xi_d": "desired twist [w; v_o] (rad/s; m/s), base frame",
    "xid_d": "desired twist derivative [dw; dv_o], base frame", "x_c": "current pose UDQ",
    "xi_c": "current twist [w; v_o]", "lam": "gains (see models/control.py)",
    "gains": "DQ: [lambda_P, lambda_V, mu, k_p, k_d]; conventional: [lambda_Pp, lambda_Vp, lambda_Po, "
             "lambda_Vo, mu, k_p, k_d]",
    "q_rest": "posture of the null-space term (rad)",
    "a_cmd": "commanded acceleration: DQ spatial [dw; dv_o] (4.39); conventional classical [alpha; a_ee]",
    "e": "pose error: DQ 2 ln x_e = [theta l; theta m + d l]; conventional [quaternion vector error; p_e]",
    "w_e": "velocity error: DQ error twist (4.36); conventional [w_e; dp_e]",
    "p_d": "desired position (m)", "v_d": "desired point velocity (m/s)", "a_d": "desired acceleration (m/s^2)",
    "r_d": "desired orientation quaternion [w, x, y, z]", "w_d": "desired angular velocity (rad/s)",
    "wd_d": "desired angular acceleration (rad/s^2) (E3)", "p_c": "current position (m)",
    "v_c": "current point velocity (m/s)", "r_c": "current orientation quaternion", "w_c": "current angular velocity",
}
