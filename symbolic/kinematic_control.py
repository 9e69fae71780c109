"""Kinematic (resolved-rate) pose control laws, thesis (A.73), (2.36)–(2.37) and §2.4.

Both laws return a 6-vector twist command ``[angular; linear]`` that a damped
pseudo-inverse (or the OSQP redundancy solve) turns into joint velocities:

* the screw law (A.73) ``ξ = λ 2 ln(x_d x_c*)``, paired with screw Jacobians
  (twists ``[ω; v_o]``);
* the conventional law (2.36) ``ξ_KDL = λ (θ_e l_e + ε p_e)``, orientation from
  ``q_e = q_d q_c*`` (2.37) and ``p_e = p_d − p_c``, paired with conventional
  Jacobians (twists ``[ω; v_point]``).

Gains are diagonal as in Table 2.5: ``λ_o`` on the angular part, ``λ_p`` on the
linear part (the DQ law uses one λ for both in the thesis).
"""
from __future__ import annotations

from typing import NamedTuple

import casadi as ca

from ._types import as_casadi, column
from .cts import error_twist_to_base
from .dual_quaternion import dq_translation
from .screw import screw_error


def _diag(e, gain_o, gain_p):
    return ca.vertcat(as_casadi(gain_o) * e[0:3], as_casadi(gain_p) * e[3:6])


def screw_law(x_d, x_c, gain_o, gain_p=None):
    """Screw-error law (A.73): ``ξ = λ (θ_e l_e + ε (θ_e m_e + d_e l_e))`` with ``x_e = x_d x_c*``.

    ``2 ln x_e`` (E2) with the two-equilibria sign rule; gains ``λ_o`` (real part)
    and ``λ_p`` (dual part, default ``λ_o``).

    >>> x_d = [1, 0, 0, 0, 0, 0, 0, 0.05]                   # 10 cm up
    >>> show(screw_law(x_d, [1, 0, 0, 0, 0, 0, 0, 0], 2.0))
    [0, 0, 0, 0, 0, 0.2]
    """
    gain_p = gain_o if gain_p is None else gain_p
    return _diag(screw_error(x_d, x_c), gain_o, gain_p)


def conventional_pose_error(x_d, x_c):
    """Conventional pose error (2.36)–(2.37): ``[θ_e l_e; p_e]``, ``q_e = q_d q_c*``, ``p_e = p_d − p_c``.

    The orientation part is the angle-axis of ``q_e`` (sign rule: θ_e ≤ π); the
    position part is the difference of the frame origins — decoupled, unlike (A.73).

    >>> x_c = [0, 0, 0, 1, 0, 0, 0, 0]                      # 180° about z at the origin
    >>> x_d = [0, 0, 0, 1, 0, 0.5, 0, 0]                    # same, 1 m along y
    >>> show(conventional_pose_error(x_d, x_c))
    [0, 0, 0, 0, 1, 0]
    """
    x_d = column(x_d, 8, "desired pose")
    x_c = column(x_c, 8, "current pose")
    q_only = lambda x: ca.vertcat(x[0:4], ca.DM.zeros(4))  # noqa: E731
    angle_axis = screw_error(q_only(x_d), q_only(x_c))[0:3]
    return ca.vertcat(angle_axis, dq_translation(x_d) - dq_translation(x_c))


def conventional_law(x_d, x_c, gain_o, gain_p):
    """Conventional law (2.36): ``ξ_KDL = [λ_o θ_e l_e; λ_p p_e]``.

    >>> show(conventional_law([0, 0, 0, 1, 0, 0.5, 0, 0], [0, 0, 0, 1, 0, 0, 0, 0], 3, 2))
    [0, 0, 0, 0, 2, 0]
    """
    return _diag(conventional_pose_error(x_d, x_c), gain_o, gain_p)


class CTSGains(NamedTuple):
    """Gains of a CTS control step (Table 2.5), in the order of the ``gains`` input.

    ``λ_o`` multiplies the angular (real) part of an error twist, ``λ_p`` the
    linear (dual) part; the thesis' DQ law uses one λ for all four.
    """

    lambda_abs_o: float      #: absolute task, orientation
    lambda_abs_p: float      #: absolute task, position
    lambda_rel_o: float      #: relative task, orientation
    lambda_rel_p: float      #: relative task, position


def cts_dq_command(cts_terms, x_abs_d, x_rel_d, gains, *, as_printed: bool = False):
    """DQ CTS command of §2.4 (Table 2.5 row 1): ``J = [J_abs (2.33); J_rel (2.20)]``,
    ``ξ = [λ 2 ln(x_abs,d x_abs*); λ 2 ln(x_rel,d x_rel*)]`` (A.73).

    ``cts_terms`` is the :class:`~screwdq.symbolic.cts.CTSTerms` of
    :func:`~screwdq.symbolic.cts.dual_arm_cts`; ``gains`` a 4-vector in the
    order of :class:`CTSGains`.  ``J_abs`` is the exact absolute Jacobian (E6);
    ``as_printed=True`` uses (2.33) as printed.  The absolute error lives in the
    base frame, the relative one in the reference-tip frame — the frames of the
    two Jacobians.  Returns ``(J, ξ)``.

    >>> from screwdq.symbolic.cts import dual_arm_cts
    >>> S = ca.DM([[0, 0], [0, 0], [1, 1], [0, 0], [0, -1], [0, 0]])
    >>> home = [1, 0, 0, 0, 0, 1, 0, 0]
    >>> c = dual_arm_cts(S, ["revolute"] * 2, home, S, ["revolute"] * 2, home, [0, 0], [0, 0])
    >>> J, xi = cts_dq_command(c, c.absolute_pose, c.relative_pose, CTSGains(1, 1, 1, 1))
    >>> J.shape
    (12, 4)
    >>> show(xi)                                               # at the set-point: no command
    [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    """
    g = column(gains, 4, "gains")
    J_abs = cts_terms.absolute_jacobian_as_printed if as_printed else cts_terms.absolute_jacobian
    xi_abs = screw_law(x_abs_d, cts_terms.absolute_pose, g[0], g[1])
    xi_rel = screw_law(x_rel_d, cts_terms.relative_pose, g[2], g[3])
    return ca.vertcat(J_abs, cts_terms.relative_jacobian), ca.vertcat(xi_abs, xi_rel)


def cts_conventional_command(cts_terms, x_abs_d, x_rel_d, gains):
    """Conventional CTS command of §2.4.3.1 (Table 2.5 row 2): ``J = [J_abs^KDL (2.34); J_rel^KDL (2.35)]``,
    ``ξ = [ξ_KDL,abs; R_r ξ_KDL,rel]`` (2.36) — the relative error, defined in the
    reference-tip frame, rotated to the base frame where (2.35) lives (E11, A.50).

    >>> from screwdq.symbolic.cts import dual_arm_cts
    >>> S = ca.DM([[0, 0], [0, 0], [1, 1], [0, 0], [0, -1], [0, 0]])
    >>> home = [1, 0, 0, 0, 0, 1, 0, 0]
    >>> c = dual_arm_cts(S, ["revolute"] * 2, home, S, ["revolute"] * 2, home, [0, 0], [0, 0])
    >>> J, xi = cts_conventional_command(c, c.absolute_pose, c.relative_pose, CTSGains(1, 1, 1, 1))
    >>> J.shape
    (12, 4)
    """
    g = column(gains, 4, "gains")
    xi_abs = conventional_law(x_abs_d, cts_terms.absolute_pose, g[0], g[1])
    xi_rel = conventional_law(x_rel_d, cts_terms.relative_pose, g[2], g[3])
    J = ca.vertcat(cts_terms.conventional_absolute_jacobian, cts_terms.conventional_relative_jacobian)
    return J, ca.vertcat(xi_abs, error_twist_to_base(cts_terms.x_r, xi_rel))
