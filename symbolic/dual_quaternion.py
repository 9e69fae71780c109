"""Dual-quaternion algebra, thesis appendix A.4.

A dual quaternion is the 8-vector ``[primary(4), dual(4)]`` (A.23), each
quaternion scalar first.  A dual vector (line, twist, screw) is the 6-vector
``[real(3); dual(3)]``, e.g. a Plücker line ``ŝ = l + ε m`` is ``[l; m]`` and a
twist ``ω + ε v_o`` is ``[ω; v_o]`` (angular first).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ._types import column, cross, dot
from .quaternion import quat_conj, quat_mul, quat_to_rotation_matrix

#: The identity dual quaternion ``1 + ε 0`` (no rotation, no translation), read-only;
#: ``IDENTITY.copy()`` for a writable one.
IDENTITY = np.array([1.0, 0, 0, 0, 0, 0, 0, 0])
IDENTITY.flags.writeable = False


def dq_mul(x1, x2):
    """Dual-quaternion product (A.25): ``x1 x2 = r1 r2 + ε (r1 d2 + d1 r2)``.

    Three quaternion products and one sum: 48 mults, 40 adds (thesis §A.5.1).

    >>> show(dq_mul([1, 0, 0, 0, 0, 1, 0, 0], [1, 0, 0, 0, 0, 0, 1, 0]))
    [1, 0, 0, 0, 0, 1, 1, 0]
    """
    x1 = column(x1, 8, "dual quaternion")
    x2 = column(x2, 8, "dual quaternion")
    r1, d1 = x1[0:4], x1[4:8]
    r2, d2 = x2[0:4], x2[4:8]
    return ca.vertcat(quat_mul(r1, r2), quat_mul(r1, d2) + quat_mul(d1, r2))


def dq_conj(x):
    """Classical quaternion conjugate (A.26): ``x* = r* + ε d*`` (used for lines).

    >>> show(dq_conj([1, 2, 3, 4, 5, 6, 7, 8]))
    [1, -2, -3, -4, 5, -6, -7, -8]
    """
    x = column(x, 8, "dual quaternion")
    return ca.vertcat(quat_conj(x[0:4]), quat_conj(x[4:8]))


def dq_dual_conj(x):
    """Dual conjugate (A.27): ``x̄ = r − ε d``.

    >>> show(dq_dual_conj([1, 2, 3, 4, 5, 6, 7, 8]))
    [1, 2, 3, 4, -5, -6, -7, -8]
    """
    x = column(x, 8, "dual quaternion")
    return ca.vertcat(x[0:4], -x[4:8])


def dq_combined_conj(x):
    """Combined conjugate (A.28): ``x̄* = r* − ε d*`` (used for points).

    >>> show(dq_combined_conj([1, 2, 3, 4, 5, 6, 7, 8]))
    [1, -2, -3, -4, -5, 6, 7, 8]
    """
    x = column(x, 8, "dual quaternion")
    return ca.vertcat(quat_conj(x[0:4]), -quat_conj(x[4:8]))


def dq_norm(x):
    """Dual norm (A.29–A.30) as the dual number ``[real, dual]``.

    ``‖x‖ = sqrt(x x*) = |r| + ε (r·d)/|r|`` (the square root of the dual number
    ``|r|² + ε 2 r·d`` by (A.16)).

    >>> show(dq_norm([2, 0, 0, 0, 1, 0, 0, 0]))
    [2, 1]
    """
    x = column(x, 8, "dual quaternion")
    r, d = x[0:4], x[4:8]
    nr = ca.sqrt(dot(r, r))
    return ca.vertcat(nr, dot(r, d) / nr)


def dq_unit_residual(x):
    """Unit-DQ constraints (A.32, A.33) as residuals ``[|r|² − 1, r·d]``; zero iff unit.

    >>> show(dq_unit_residual([1, 0, 0, 0, 0, 0.5, 0, 0]))
    [0, 0]
    """
    x = column(x, 8, "dual quaternion")
    r, d = x[0:4], x[4:8]
    return ca.vertcat(dot(r, r) - 1, dot(r, d))


def dq_normalize(x):
    """Project a dual quaternion onto the unit manifold: ``x ‖x‖⁻¹`` (A.29, A.15).

    With ``n = |r|``: ``r' = r/n`` and ``d' = d/n − r (r·d)/n³``, so (A.32)
    and (A.33) hold exactly (up to rounding).

    >>> show(dq_normalize([2, 0, 0, 0, 0.2, 1, 0, 0]))
    [1, 0, 0, 0, 0, 0.5, 0, 0]
    """
    x = column(x, 8, "dual quaternion")
    r, d = x[0:4], x[4:8]
    inv = 1 / ca.sqrt(dot(r, r))
    rn = r * inv
    dn = d * inv
    return ca.vertcat(rn, dn - rn * dot(rn, dn))


def dq_from_rotation_translation(r, t):
    """Pose UDQ (A.34): ``x = r + ε ½ t r`` — translate by ``t``, rotate by ``r``.

    >>> show(dq_from_rotation_translation([1, 0, 0, 0], [2, 0, 0]))
    [1, 0, 0, 0, 0, 1, 0, 0]
    """
    r = column(r, 4, "quaternion")
    t = column(t, 3, "translation")
    return ca.vertcat(r, quat_mul(ca.vertcat(0, t / 2), r))


def dq_translation(x):
    """Translation of a pose UDQ (A.35, A.70): ``t = 2 d r*`` (vector part).

    Written out: ``t = 2 (s_r v_d − s_d v_r + v_r × v_d)``.

    >>> show(dq_translation([1, 0, 0, 0, 0, 1, 0, 0]))
    [2, 0, 0]
    """
    x = column(x, 8, "dual quaternion")
    sr, vr = x[0], x[1:4]
    sd, vd = x[4], x[5:8]
    return 2 * (sr * vd - sd * vr + cross(vr, vd))


def dq_rotation(x):
    """Rotation quaternion (primary part) of a pose UDQ (A.34).

    >>> show(dq_rotation([1, 0, 0, 0, 0, 1, 0, 0]))
    [1, 0, 0, 0]
    """
    return column(x, 8, "dual quaternion")[0:4]


def point_transform(x, p):
    """Point transform (A.48–A.49): ``1 + ε p_b = x (1 + ε p_a) x̄*``; returns ``p_b``.

    For a unit ``x = r + ε ½ t r`` the product equals ``p_b = r p_a r* + t``,
    which is what is evaluated (a rotation and a translation).

    >>> show(point_transform([1, 0, 0, 0, 0, 1, 0, 0], [0, 1, 0]))
    [2, 1, 0]
    """
    x = column(x, 8, "dual quaternion")
    p = column(p, 3, "point")
    R = quat_to_rotation_matrix(x[0:4])
    return ca.mtimes(R, p) + dq_translation(x)


def adjoint(x, s):
    """Adjoint / line transform (A.50, 4.30): ``Ad_x(ŝ) = x ŝ x*``.

    ``ŝ = a + ε b`` is a dual vector ``[a; b]`` (a Plücker line or a twist).  For a
    unit ``x = r + ε ½ t r`` the product equals ``a' = R a``,
    ``b' = R b + t × a'`` (R the rotation matrix of r), which is evaluated.

    >>> x = dq_from_rotation_translation([1, 0, 0, 0], [0, 1, 0])
    >>> show(adjoint(x, [0, 0, 1, 0, 0, 0]))   # z axis moved to pass through y = 1
    [0, 0, 1, 1, 0, 0]
    """
    x = column(x, 8, "dual quaternion")
    return line_transform_rt(quat_to_rotation_matrix(x[0:4]), dq_translation(x), s)


def line_transform_rt(R, t, s):
    """The adjoint (A.50) of the pose with rotation matrix ``R`` and translation ``t``.

    ``[a; b] ↦ [R a; R b + t × R a]`` — what :func:`adjoint` evaluates, for callers
    that already hold ``R`` and ``t`` (the chain recursion of
    :func:`~screwdq.symbolic.chain.kinematics`).

    >>> show(line_transform_rt(ca.DM.eye(3), [0, 1, 0], [0, 0, 1, 0, 0, 0]))
    [0, 0, 1, 1, 0, 0]
    """
    s = column(s, 6, "dual vector")
    t = column(t, 3, "translation")
    R = ca.DM(R) if not isinstance(R, (ca.SX, ca.MX, ca.DM)) else R
    a = ca.mtimes(R, s[0:3])
    b = ca.mtimes(R, s[3:6]) + cross(t, a)
    return ca.vertcat(a, b)


line_transform = adjoint  # (A.50) is the adjoint applied to a Plücker line.


def dual_cross(w, s):
    """Dual cross product ``vec(ŵ ŝ)`` of (4.38, 4.41): ``a × c + ε (a × d + b × c)``.

    For ``ŵ = a + ε b`` and ``ŝ = c + ε d`` (6-vectors, real part first); this is
    the vector part of the DQ product of two pure dual vectors (the motion cross
    product of Featherstone with angular part first).

    >>> show(dual_cross([0, 0, 1, 0, 0, 0], [1, 0, 0, 0, 0, 0]))
    [0, 1, 0, 0, 0, 0]
    """
    w = column(w, 6, "dual vector")
    s = column(s, 6, "dual vector")
    a, b = w[0:3], w[3:6]
    c, d = s[0:3], s[3:6]
    return ca.vertcat(cross(a, c), cross(a, d) + cross(b, c))


def dual_vector_to_dq(s):
    """Embed a dual vector ``[a; b]`` as the pure dual quaternion ``[0, a, 0, b]``.

    >>> show(dual_vector_to_dq([1, 2, 3, 4, 5, 6]))
    [0, 1, 2, 3, 0, 4, 5, 6]
    """
    s = column(s, 6, "dual vector")
    return ca.vertcat(0, s[0:3], 0, s[3:6])


def dq_vector_part(x):
    """The dual vector ``[v_r; v_d]`` of a dual quaternion (drops both scalars).

    >>> show(dq_vector_part([1, 2, 3, 4, 5, 6, 7, 8]))
    [2, 3, 4, 6, 7, 8]
    """
    x = column(x, 8, "dual quaternion")
    return ca.vertcat(x[1:4], x[5:8])
