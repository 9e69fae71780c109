"""Serial-chain kinematics from joint screws, thesis §A.5 and (4.41).

A chain is described by its joint screws at the home configuration in the base
frame, a 6×n matrix whose column i is ``ŝ_i0 = [l_i; m_i]`` with
``m_i = p_i × l_i`` (A.17), the joint types (``"revolute"`` or
``"prismatic"``; a continuous joint is revolute), and the home end-effector
pose ``x_ee0`` (8-vector).  The screws and home pose may be SX symbols (the
thesis' generic cost model) or numbers (a given robot, folded into the graph).

Twists are ``[ω; v_o]`` (A.53): ``v_o`` is the velocity of the body point at the
base origin.  The conventional twist is ``[ω; v_ee]`` (A.67) — angular first
here too; KDL and Pinocchio's LOCAL_WORLD_ALIGNED order it ``[v_ee; ω]``.
"""
from __future__ import annotations

from typing import Sequence

import casadi as ca

from ._types import column, cross
from .dual_quaternion import adjoint, dq_mul, dq_translation, dual_cross
from .screw import exp_screw

REVOLUTE = "revolute"
PRISMATIC = "prismatic"
JOINT_TYPES = (REVOLUTE, PRISMATIC)

IDENTITY = [1, 0, 0, 0, 0, 0, 0, 0]


def _screw(screws, i):
    return screws[0:3, i], screws[3:6, i]


def _check(screws, types, q=None):
    n = len(types)
    if screws.shape != (6, n):
        raise ValueError(f"screws must be 6×{n} for {n} joint types, got {screws.shape}")
    for t in types:
        if t not in JOINT_TYPES:
            raise ValueError(f"unknown joint type {t!r} (expected one of {JOINT_TYPES})")
    if q is not None:
        return column(q, n, "q")
    return None


def joint_displacement(screw_l, screw_m, joint_type: str, qi):
    """Displacement of one joint (A.51, A.52): ``δ_i = exp(θ̂_i/2 ŝ_i0)``.

    Revolute: ``θ̂ = Δθ``; prismatic: ``θ̂ = ε Δd``.

    >>> show(joint_displacement([0, 0, 1], [0, 0, 0], "revolute", ca.pi))
    [0, 0, 0, 1, 0, 0, 0, 0]
    >>> show(joint_displacement([1, 0, 0], [0, 0, 0], "prismatic", 0.4))
    [1, 0, 0, 0, 0, 0.2, 0, 0]
    """
    if joint_type == REVOLUTE:
        return exp_screw(qi, 0, screw_l, screw_m)
    if joint_type == PRISMATIC:
        return exp_screw(0, qi, screw_l, screw_m)
    raise ValueError(f"unknown joint type {joint_type!r} (expected one of {JOINT_TYPES})")


def partial_displacements(screws, types: Sequence[str], q):
    """The products ``δ_T(i) = δ_1 δ_2 ⋯ δ_i`` for i = 0…n (A.57), ``δ_T(0)`` = identity.

    >>> S = ca.DM([[0], [0], [1], [0], [0], [0]])
    >>> show(partial_displacements(S, ["revolute"], [ca.pi])[1])
    [0, 0, 0, 1, 0, 0, 0, 0]
    """
    screws = ca.DM(screws) if not isinstance(screws, (ca.SX, ca.MX, ca.DM)) else screws
    q = _check(screws, types, q)
    out = [ca.DM(IDENTITY) if isinstance(q, ca.DM) else type(q)(ca.DM(IDENTITY))]
    for i, t in enumerate(types):
        l, m = _screw(screws, i)
        delta = joint_displacement(l, m, t, q[i])
        out.append(delta if i == 0 else dq_mul(out[-1], delta))
    return out


def forward_kinematics(screws, types: Sequence[str], home, q):
    """End-effector pose (A.51): ``x_ee = δ_1 δ_2 ⋯ δ_n x_ee0``.

    >>> S = ca.DM([[0], [0], [1], [0], [0], [0]])          # one revolute joint on z
    >>> home = [1, 0, 0, 0, 0, 0.5, 0, 0]                  # EE 1 m along x
    >>> show(forward_kinematics(S, ["revolute"], home, [ca.pi / 2]))
    [0.707107, 0, 0, 0.707107, 0, 0.353553, 0.353553, 0]
    """
    home = column(home, 8, "home pose")
    return dq_mul(partial_displacements(screws, types, q)[-1], home)


def joint_screws(screws, types: Sequence[str], q):
    """Current joint screws (A.56): ``ŝ_i = δ_T(i−1) ŝ_i0 δ_T(i−1)*`` as a 6×n matrix.

    ``ŝ_1`` is constant (§A.5.2).

    >>> S = ca.DM([[0, 0], [0, 0], [1, 1], [0, 0], [0, -1], [0, 0]])  # z axes at 0 and x = 1
    >>> show(joint_screws(S, ["revolute"] * 2, [ca.pi / 2, 0])[:, 1].T)
    [0, 0, 1, 1, 0, 0]
    """
    screws = ca.DM(screws) if not isinstance(screws, (ca.SX, ca.MX, ca.DM)) else screws
    parts = partial_displacements(screws, types, q)
    cols = [screws[:, 0]]
    for i in range(1, len(types)):
        cols.append(adjoint(parts[i], screws[:, i]))
    return ca.horzcat(*cols)


def screw_jacobian(screws, types: Sequence[str], q):
    """Screw Jacobian (A.55, A.58): column i is ``ŝ_i`` (revolute) or ``[0; l_i]`` (prismatic).

    Maps ``q̇`` to the spatial twist ``[ω; v_o]`` of the end-effector in the base frame.

    >>> S = ca.DM([[0, 1], [0, 0], [1, 0], [0, 0], [0, 0], [0, 0]])
    >>> show(screw_jacobian(S, ["revolute", "prismatic"], [0, 0]))
    [[0, 0], 
     [0, 0], 
     [1, 0], 
     [0, 1], 
     [0, 0], 
     [0, 0]]
    """
    cur = joint_screws(screws, types, q)
    cols = []
    for i, t in enumerate(types):
        s = cur[:, i]
        cols.append(s if t == REVOLUTE else ca.vertcat(ca.DM.zeros(3), s[0:3]))
    return ca.horzcat(*cols)


def conventional_jacobian(screws, types: Sequence[str], home, q):
    """Conventional Jacobian (A.67, A.68): ``[ω; v_ee]`` with ``v_ee = v_o + ω × p_ee``.

    Column i: ``[l_i; (p_i − p_ee) × l_i]`` (revolute), ``[0; l_i]`` (prismatic),
    ``p_ee = 2 q_t q_r*`` (A.70).  Rows swapped, this is KDL's / Pinocchio's
    LOCAL_WORLD_ALIGNED Jacobian.

    >>> S = ca.DM([[0], [0], [1], [0], [0], [0]])
    >>> show(conventional_jacobian(S, ["revolute"], [1, 0, 0, 0, 0, 0.5, 0, 0], [0]))
    [0, 0, 1, 0, 1, 0]
    """
    J = screw_jacobian(screws, types, q)
    p_ee = dq_translation(forward_kinematics(screws, types, home, q))
    cols = []
    for i in range(len(types)):
        w = J[0:3, i]
        cols.append(ca.vertcat(w, J[3:6, i] + cross(w, p_ee)))
    return ca.horzcat(*cols)


def jacobian_dot(screws, types: Sequence[str], q, dq):
    """Time derivative of the screw Jacobian (4.41): ``ṡ_i = vec(ω̂_{i−1} ŝ_i)``.

    ``ω̂_{i−1} = Σ_{j<i} J_j q̇_j`` is the twist of the link carrying joint i's
    axis; ``vec`` is the dual cross product (:func:`dual_cross`).

    >>> S = ca.DM([[0, 0], [0, 0], [1, 1], [0, 0], [0, -1], [0, 0]])
    >>> show(jacobian_dot(S, ["revolute"] * 2, [0, 0], [1, 0])[:, 1].T)
    [0, 0, 0, 1, 0, 0]
    """
    J = screw_jacobian(screws, types, q)
    dq = column(dq, len(types), "dq")
    cols = [ca.DM.zeros(6) if isinstance(J, ca.DM) else type(J).zeros(6)]
    twist = J[:, 0] * dq[0]
    for i in range(1, len(types)):
        cols.append(dual_cross(twist, J[:, i]))
        twist = twist + J[:, i] * dq[i]
    return ca.horzcat(*cols)
