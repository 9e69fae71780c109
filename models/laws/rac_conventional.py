"""Conventional resolved-acceleration law: quaternion feedback (4.44)–(4.45) on the KDL-style Jacobian.

Position and orientation loops are decoupled: ``a_p = a_d + λ_Vp ṗ_e + λ_Pp p_e``
and ``α = ω̇_d + λ_Vo ω_e + λ_Po v_e`` with ``v_e`` the vector part of
``q_d q_c*`` (:func:`~screwdq.symbolic.laws.conventional_rac_acceleration`); the
set-point is converted to positions, point velocity and classical acceleration
(A.79)–(A.80), and J̇_c q̇ likewise.  As printed, (4.45) has ω_d where ω̇_d
belongs (E3): :attr:`Law.as_printed` builds that form, to measure the erratum.
Gains: Table 4.1's 270 / 7.5 for both loops; μ, k_p, k_d ours.
"""
from __future__ import annotations

from functools import partial
from typing import NamedTuple

import casadi as ca
import numpy as np

from screwdq.symbolic import laws as sl
from screwdq.symbolic.dual_quaternion import dq_translation

from . import RAC, Law, RACTask, register


class ConventionalRACGains(NamedTuple):
    """Gains of ``rac_conventional_step``, in the order of its ``gains`` input."""

    lambda_pp: float   #: position stiffness λ_Pp (4.44)
    lambda_vp: float   #: position damping λ_Vp (4.44)
    lambda_po: float   #: orientation stiffness λ_Po (4.45)
    lambda_vo: float   #: orientation damping λ_Vo (4.45)
    mu: float          #: damping of the pseudo-inverse (4.6)
    k_p: float         #: null-space posture stiffness towards q_rest
    k_d: float         #: null-space posture damping


def step(ctx, g, as_printed: bool = False) -> RACTask:
    """The quaternion-feedback law on the conventional Jacobian ``[ω; v_ee]`` (classical accelerations)."""
    sp = sl.classical_setpoint(ctx.x_d, ctx.xi_d, ctx.xid_d)
    p_d, r_d, v_d, w_d, acc_d, wd_d = sp[0:3], sp[3:7], sp[7:10], sp[10:13], sp[13:16], sp[16:19]
    x_c = ctx.x_c
    p_c = dq_translation(x_c)
    vel_c = sl.point_velocity(ctx.xi_c, p_c)
    a = sl.conventional_rac_acceleration(p_d, v_d, acc_d, r_d, w_d, w_d if as_printed else wd_d,
                                         p_c, vel_c[3:6], x_c[0:4],
                                         vel_c[0:3], g.lambda_pp, g.lambda_vp, g.lambda_po, g.lambda_vo)
    e = ca.vertcat(sl.quaternion_error(r_d, x_c[0:4]), p_d - p_c)
    w_e = ca.vertcat(w_d - vel_c[0:3], v_d - vel_c[3:6])
    # conventional Jacobian (A.67-A.68): each screw column's twist seen at the EE point
    J = ca.horzcat(*[sl.point_velocity(ctx.J[:, i], p_c) for i in range(ctx.J.shape[1])])
    bias = sl.spatial_to_classical_acceleration(ctx.Jdot_dq, ctx.xi_c, p_c)    # J̇_c q̇ (A.79, A.80)
    return RACTask(J, bias, a, e, w_e)


def error_dynamics(g):
    """The two PD loops of (4.44)–(4.45): orientation rows first, then position."""
    return (np.r_[np.full(3, g.lambda_po), np.full(3, g.lambda_pp)],
            np.r_[np.full(3, g.lambda_vo), np.full(3, g.lambda_vp)])


register(Law("conventional", RAC, ConventionalRACGains(270.0, 7.5, 270.0, 7.5, 1e-3, 10.0, 5.0), step,
             "conventional resolved-acceleration step: quaternion feedback (4.44)-(4.45) with the "
             "derivative of w_d (E3), (A.79)-(A.80), (4.6), (4.7)",
             ("(4.44)", "(4.45)", "E3", "(A.79)-(A.80)", "(4.6)", "(4.7)"),
             as_printed=partial(step, as_printed=True), error_dynamics=error_dynamics))
