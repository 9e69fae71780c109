"""Matrix-form kinematics: the baseline a user would otherwise generate (Pinocchio's algorithms in SX).

Not a formula of the thesis: the comparison for its cost claims.  A chain is given the
way Pinocchio stores it — per joint a constant placement ``M_i = (R_i, p_i)`` of the
joint frame in its parent's (``jointPlacements``), the joint axis ``a_i`` in its own
frame, the joint type — and the constant placement of the tip frame in the last joint's
frame.  Forward kinematics is the product ``T = M_1 J_1(q_1) M_2 J_2(q_2) ⋯ M_n J_n(q_n)
M_tip`` of homogeneous transforms (rotation matrix, translation), as in
``pinocchio::forwardKinematics``; the Jacobians are assembled from the joint frames as
in ``computeJointJacobians`` / ``getFrameJacobian``; J̇ as in
``computeJointJacobiansTimeVariation``.  Twists are in this project's order
``[ω; v]``: WORLD ``v = v_o`` (the body point at the base origin), LOCAL_WORLD_ALIGNED
``v = v_tip``.  Constants are folded by CasADi (zeros and ones vanish).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ._types import column, cross

REVOLUTE = "revolute"
PRISMATIC = "prismatic"


def _skew(a):
    return ca.vertcat(ca.horzcat(0, -a[2], a[1]), ca.horzcat(a[2], 0, -a[0]), ca.horzcat(-a[1], a[0], 0))


def axis_rotation(a, q):
    """Rodrigues' rotation ``R = c I + s [a]× + (1 − c) a aᵀ`` about the unit axis ``a`` by ``q``.

    >>> show(axis_rotation([0, 0, 1], ca.pi / 2))
    [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    """
    a = column(a, 3, "axis")
    c, s = ca.cos(q), ca.sin(q)
    if isinstance(a, ca.DM):
        v = np.array(a).reshape(3)
        k = int(np.argmax(np.abs(v)))
        if abs(abs(v[k]) - 1.0) < 1e-15 and np.sum(np.abs(v)) - abs(v[k]) < 1e-15:
            # an axis of the joint frame (Pinocchio's RX/RY/RZ): the rotation's exact entries
            s = s * float(np.sign(v[k]))
            i, j = (k + 1) % 3, (k + 2) % 3
            rows = [[None] * 3 for _ in range(3)]
            rows[k][k], rows[k][i], rows[k][j], rows[i][k], rows[j][k] = 1, 0, 0, 0, 0
            rows[i][i], rows[j][j], rows[i][j], rows[j][i] = c, c, -s, s
            return ca.vertcat(*[ca.horzcat(*r) for r in rows])
    return c * ca.DM.eye(3) + s * _skew(a) + (1 - c) * (a @ a.T)


def joint_motion(a, joint_type: str, q):
    """The joint's own transform ``J(q) = (R, p)``: rotation about ``a`` (revolute) or ``a q`` (prismatic).

    >>> R, p = joint_motion([1, 0, 0], "prismatic", 0.5)
    >>> show(p)
    [0.5, 0, 0]
    """
    a = column(a, 3, "axis")
    if joint_type == PRISMATIC:
        return ca.DM.eye(3), a * q
    if joint_type != REVOLUTE:
        raise ValueError(f"unknown joint type {joint_type!r}")
    return axis_rotation(a, q), ca.DM.zeros(3)


def compose(A, B):
    """Homogeneous product ``(R_a, p_a)(R_b, p_b) = (R_a R_b, R_a p_b + p_a)``.

    >>> R, p = compose((ca.DM.eye(3), ca.DM([1, 0, 0])), (ca.DM.eye(3), ca.DM([0, 2, 0])))
    >>> show(p)
    [1, 2, 0]
    """
    (Ra, pa), (Rb, pb) = A, B
    return Ra @ Rb, Ra @ pb + pa


def joint_frames(placements, axes, types, q):
    """World (base) frames ``(R_i, p_i)`` of every joint after its motion, as ``forwardKinematics``.

    >>> fr = joint_frames([(ca.DM.eye(3), ca.DM([0, 0, 1]))], [[0, 0, 1]], ["revolute"], [0.0])
    >>> show(fr[0][1])
    [0, 0, 1]
    """
    T = None
    out = []
    for i, (M, a, t) in enumerate(zip(placements, axes, types)):
        T = M if T is None else compose(T, M)
        T = compose(T, joint_motion(a, t, q[i]))
        out.append(T)
    return out


def matrix_fk(placements, axes, types, tip, q):
    """Tip frame ``(R, p)`` in the base frame: ``M_1 J_1 ⋯ M_n J_n M_tip``.

    >>> R, p = matrix_fk([(ca.DM.eye(3), ca.DM.zeros(3))], [[0, 0, 1]], ["revolute"],
    ...                  (ca.DM.eye(3), ca.DM([1, 0, 0])), [ca.pi / 2])
    >>> show(p)
    [0, 1, 0]
    """
    frames = joint_frames(placements, axes, types, q)
    return compose(frames[-1], tip)


def _columns(frames, axes, types, p_ref):
    cols = []
    for (R, p), a, t in zip(frames, axes, types):
        u = R @ column(a, 3, "axis")
        if t == PRISMATIC:
            cols.append(ca.vertcat(ca.DM.zeros(3), u))
        elif p_ref is None:      # WORLD: velocity of the body point at the base origin
            cols.append(ca.vertcat(u, cross(p, u)))
        else:                    # LOCAL_WORLD_ALIGNED: velocity of the tip point
            cols.append(ca.vertcat(u, cross(u, p_ref - p)))
    return ca.horzcat(*cols)


def matrix_fk_world_jacobian(placements, axes, types, tip, q):
    """Tip frame and the WORLD Jacobian ``[ω; v_o]`` (6×n), as ``computeJointJacobians``.

    >>> R, p, J = matrix_fk_world_jacobian([(ca.DM.eye(3), ca.DM([1, 0, 0]))], [[0, 0, 1]],
    ...                                    ["revolute"], (ca.DM.eye(3), ca.DM.zeros(3)), [0.0])
    >>> show(J.T)
    [0, 0, 1, 0, -1, 0]
    """
    frames = joint_frames(placements, axes, types, q)
    R, p = compose(frames[-1], tip)
    return R, p, _columns(frames, axes, types, None)


def matrix_lwa_jacobian(placements, axes, types, tip, q):
    """The LOCAL_WORLD_ALIGNED Jacobian ``[ω; v_tip]`` (6×n) at the tip.

    >>> J = matrix_lwa_jacobian([(ca.DM.eye(3), ca.DM.zeros(3))], [[0, 0, 1]], ["revolute"],
    ...                         (ca.DM.eye(3), ca.DM([1, 0, 0])), [0.0])
    >>> show(J.T)
    [0, 0, 1, 0, 1, 0]
    """
    frames = joint_frames(placements, axes, types, q)
    _, p = compose(frames[-1], tip)
    return _columns(frames, axes, types, p)


def matrix_world_jacobian_dot(placements, axes, types, tip, q, dq):
    """Time derivative of the WORLD Jacobian: column i = ``[V_i ×] S_i`` with ``V_i = Σ_{k<i} S_k q̇_k``.

    (the spatial motion cross product ``[ω; v] × [ω_i; v_i] = [ω × ω_i; ω × v_i + v × ω_i]``,
    as ``computeJointJacobiansTimeVariation``).

    >>> Jd = matrix_world_jacobian_dot([(ca.DM.eye(3), ca.DM.zeros(3))] * 2, [[0, 0, 1]] * 2,
    ...                                ["revolute"] * 2, (ca.DM.eye(3), ca.DM.zeros(3)), [0.0, 0.0], [1.0, 1.0])
    >>> show(Jd.T)
    [[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]]
    """
    frames = joint_frames(placements, axes, types, q)
    J = _columns(frames, axes, types, None)
    cols = []
    V = None
    for i in range(J.shape[1]):
        S = J[:, i]
        if V is None:
            cols.append(ca.DM.zeros(6) if isinstance(S, ca.DM) else ca.SX.zeros(6))
        else:
            w, v = V[0:3], V[3:6]
            cols.append(ca.vertcat(cross(w, S[0:3]), cross(w, S[3:6]) + cross(v, S[0:3])))
        V = S * dq[i] if V is None else V + S * dq[i]
    return ca.horzcat(*cols)
