"""Resolved-acceleration control steps of one chain (thesis §4.3), as CasADi Functions.

:func:`control_functions` returns ``[(name, casadi.Function)]`` for a
:class:`~screwdq.models.chain_model.ChainModel`, its constants folded, for a code
generator to pick up.  All of them are SX graphs with CSE on:

One ``rac_<law>_step`` per law of the ``rac`` family of :mod:`screwdq.models.laws`
(a new law there is a new step here); the built-in two:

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
import numpy as np

from screwdq.errors import InputError
from screwdq.symbolic import chain as sc
from screwdq.symbolic import laws as sl
from screwdq.symbolic import exact as E
from screwdq.symbolic.domain import InputCheck, check_inputs

from . import laws
from .dynamics import DynamicsModel, dynamics as default_dynamics

DQ_GAINS = laws.get("rac", "dq").gain_names
CONVENTIONAL_GAINS = laws.get("rac", "conventional").gain_names

#: Default gains of every ``rac`` law (Table 4.1's, with a small damping and posture gains of
#: our choosing), as the laws' gain records.
TABLE_4_1 = {law.name: law.gains for law in laws.laws("rac")}


def _chain(model):
    S = E.dm(model.table.exact_screws())
    return S, model.table.types, E.dm(model.table.exact_home_dq())


def rac_step_expressions(model, dyn: DynamicsModel, controller: str, q, dq, x_d, xi_d, xid_d, gains, q_rest,
                         as_printed: bool = False):
    """The SX outputs ``(tau, ddq, a_cmd, e, w_e)`` of one control step (see module doc).

    ``controller`` names a ``rac`` law (:mod:`screwdq.models.laws`); the law gives
    the task Jacobian, J̇ q̇ and the commanded acceleration, this adds (4.6) and
    (4.7).  ``as_printed=True`` builds the law as printed in the thesis where it
    differs (the conventional law's (4.45) with ω_d where ω̇_d belongs) — only to
    demonstrate erratum E3.
    """
    law = laws.get("rac", controller)
    step = law.step
    if as_printed:
        if law.as_printed is None:
            raise InputError(f"rac law {controller!r} has no as-printed form")
        step = law.as_printed
    S, types, home = _chain(model)
    k = model.specialised_kinematics(q)           # the chain's one pass (x, J), as its fk_jacobian
    x_c, J = k["x"], k["J"]
    Jdq = sc.velocity_product(J, dq)              # J̇ q̇ of (4.41) on the same columns
    xi_c = ca.mtimes(J, dq)
    g = law.gains_of(gains)
    task = step(laws.RACContext(S, tuple(types), home, q, dq, x_c, J, Jdq, xi_c, x_d, xi_d, xid_d), g)
    ddq0 = sl.posture_acceleration(q, dq, q_rest, g.k_p, g.k_d)
    ddq = sl.joint_acceleration(task.J, task.bias, task.a_cmd, g.mu, ddq0)
    H, h = dyn.expressions(q, dq)
    tau = sl.computed_torque(H, h, ddq)
    return tau, ddq, task.a_cmd, task.e, task.w_e


def rac_step_function(model, controller: str = "dq", dyn: DynamicsModel | None = None,
                      as_printed: bool = False) -> ca.Function:
    """``rac_<controller>_step`` as a casadi.Function (see module doc); ``controller`` names a ``rac`` law."""
    law = laws.get("rac", controller)
    dyn = dyn or default_dynamics(model)
    n = model.n
    q, dq, q_rest = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("q_rest", n)
    x_d, xi_d, xid_d = ca.SX.sym("x_d", 8), ca.SX.sym("xi_d", 6), ca.SX.sym("xid_d", 6)
    gains = ca.SX.sym("gains", len(law.gains))
    outs = rac_step_expressions(model, dyn, controller, q, dq, x_d, xi_d, xid_d, gains, q_rest, as_printed)
    return ca.Function(law.function_name, [q, dq, x_d, xi_d, xid_d, gains, q_rest], list(outs),
                       list(laws.RAC.inputs), list(laws.RAC.outputs), {"cse": True})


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


#: Domains of the laws' inputs (:mod:`screwdq.symbolic.domain`): the error ``x_d x_c*`` (A.72)
#: and the quaternion error need non-zero rotations; the generated C returns status 1 for a
#: zero one, :func:`evaluate_law` raises InputError.
LAW_CHECKS = {
    "rac_dq_acceleration": (InputCheck("x_d", "nonzero", 0, 4), InputCheck("x_c", "nonzero", 0, 4)),
    "rac_conventional_acceleration": (InputCheck("r_d", "nonzero", 0, 4), InputCheck("r_c", "nonzero", 0, 4)),
}


def evaluate_law(name: str, *args) -> np.ndarray:
    """Evaluate one law of :func:`law_functions` on numbers, :data:`LAW_CHECKS` first."""
    fns = dict(law_functions())
    if name not in fns:
        raise InputError(f"unknown law function {name!r} (known: {', '.join(fns)})")
    f = fns[name]
    if len(args) != f.n_in():
        raise InputError(f"{name} takes {f.n_in()} inputs, got {len(args)}")
    check_inputs(LAW_CHECKS.get(name, ()), f.name_in(), args, name)
    return np.array(f(*args)).reshape(-1)


def control_functions(model, dyn: DynamicsModel | None = None) -> list[tuple[str, ca.Function]]:
    """Every chapter-4 function of a chain model: ``[(name, casadi.Function)]`` for code generation."""
    dyn = dyn or default_dynamics(model)
    out = [(name, f) for name, f in dyn.functions.items() if name != "coriolis"]
    out += law_functions()
    out += [(law.function_name, rac_step_function(model, law.name, dyn)) for law in laws.laws("rac")]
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
    "q_rest": "posture of the null-space term (rad)",
    **laws.RAC.meanings,          # gains, a_cmd, e, w_e of the rac_<law>_step functions
    "p_d": "desired position (m)", "v_d": "desired point velocity (m/s)", "a_d": "desired acceleration (m/s^2)",
    "r_d": "desired orientation quaternion [w, x, y, z]", "w_d": "desired angular velocity (rad/s)",
    "wd_d": "desired angular acceleration (rad/s^2) (E3)", "p_c": "current position (m)",
    "v_c": "current point velocity (m/s)", "r_c": "current orientation quaternion", "w_c": "current angular velocity",
}


def function_meanings(name: str) -> dict:
    """Argument meanings of one function of :func:`control_functions`: :data:`MEANINGS`, and for a
    ``rac_<law>_step`` the law's own overrides (:attr:`screwdq.models.laws.Law.meanings`)."""
    for law in laws.laws("rac"):
        if law.function_name == name and law.meanings:
            return {**MEANINGS, **law.meanings}
    return MEANINGS
