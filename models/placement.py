"""Placing a chain in a robot's common frame: the ``placement`` of a robot-file arm.

A robot file (:mod:`screwdq.models.robot_file`) puts each arm's base link at a pose
``P`` in the robot's common frame (the world of its MuJoCo scene: z up, gravity
−9.81 m/s² along −z).  :func:`place_table` re-expresses a screw table in that
frame — every joint line ``l + ε (p × l)`` moved by ``P`` (axis ``R l``, point
``R p + t``), the home pose composed as ``P x_ee0`` — so every function generated
from the table (FK, Jacobians, dynamics, the dual-arm task space) lives in the
common frame, and two arms with different bases form one cooperative task space.
The constants are computed in exact arithmetic (:mod:`screwdq.symbolic.exact`) from the
robot file's decimals and the table's exact values, rounded once; Pinocchio's ``SE3`` is
only the reference (``screwdq verify`` checks against Pinocchio's own placed model).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from screwdq.errors import InputError
from screwdq.symbolic import exact as E

from .inertia import ChainDynamics, LinkInertia, exact_link
from .screw_table import IDENTITY_PLACEMENT, ScrewTable, make_joint, make_table


def placement_se3(placement) -> "pin.SE3":
    """SE3 of a placement ``(x, y, z, w, qx, qy, qz)`` (quaternion normalised).

    >>> placement_se3((0, -0.35, 0, 1, 0, 0, 0)).translation.tolist()
    [0.0, -0.35, 0.0]
    """
    p = np.asarray(placement, dtype=float).reshape(7)
    q = p[3:] / np.linalg.norm(p[3:])
    return pin.XYZQUATToSE3(np.r_[p[:3], q[1:], q[0]])


def se3_placement(M: "pin.SE3") -> tuple:
    """``(x, y, z, w, qx, qy, qz)`` of an SE3, quaternion sign with ``w ≥ 0``.

    >>> se3_placement(pin.SE3.Identity())
    (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    """
    c = pin.Quaternion(M.rotation).coeffs()       # [x, y, z, w]
    q = np.r_[c[3], c[:3]]
    if q[0] < 0:
        q = -q
    return tuple(float(v) + 0.0 for v in np.r_[M.translation, q])


class Placement(tuple):
    """A placement ``(x, y, z, w, qx, qy, qz)`` of floats (nearest doubles) that also carries
    ``exact = (position, unit quaternion)`` in exact numbers (the decimals as given)."""

    exact: tuple

    def __new__(cls, values, exact):
        obj = super().__new__(cls, values)
        obj.exact = exact
        return obj


def exact_placement(placement) -> tuple:
    """``(R, t)`` of a placement, exact (a :class:`Placement`'s own numbers, else its floats
    read as decimals and the quaternion normalised exactly)."""
    if isinstance(placement, Placement):
        t, q = placement.exact
    else:
        p = [float(v) for v in placement]
        t, q = E.arr(p[:3]), E.normalized(E.arr(p[3:]))
    return (E.rot(q), t)


def _from_pose(R, t) -> Placement:
    q = E.quat(R)
    return Placement(tuple(float(v) + 0.0 for v in E.to_float(np.r_[t, q])), (t, q))


def make_placement(position=(0.0, 0.0, 0.0), quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
                   what: str = "placement") -> tuple:
    """Validate a placement given as position (m) and unit quaternion ``[w, x, y, z]``.

    >>> make_placement([0, 0.35, 0], [2, 0, 0, 0])
    (0.0, 0.35, 0.0, 1.0, 0.0, 0.0, 0.0)
    """
    try:
        t = np.asarray(position, dtype=float).reshape(-1)
        q = np.asarray(quaternion_wxyz, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):   # OverflowError: an int beyond any float
        raise InputError(f"{what}: position and quaternion_wxyz must be numbers") from None
    if t.shape != (3,) or q.shape != (4,):
        raise InputError(f"{what}: position needs 3 numbers and quaternion_wxyz 4, "
                         f"got {t.size} and {q.size}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise InputError(f"{what} contains NaN or Inf")
    if np.max(np.abs(t)) > 1e6:
        raise InputError(f"{what}: position {t.tolist()} is beyond 1e6 m")
    nq = float(np.linalg.norm(q))
    if not 1e-9 < nq < 1e150:
        raise InputError(f"{what}: quaternion_wxyz {q.tolist()} is not a rotation (norm {nq:.3g})")
    et = E.arr(t.tolist())
    eq = E.normalized(E.arr(q.tolist()))
    if eq[0] < 0:
        eq = -eq
    return Placement(tuple(float(v) + 0.0 for v in E.to_float(np.r_[et, eq])), (et, eq))


def place_table(table: ScrewTable, placement, name: str | None = None) -> ScrewTable:
    """The table with its base link placed at ``placement`` in the common frame.

    Joint lines move rigidly (axis ``R l``, point ``R p + t``), the home pose
    becomes ``P x_ee0``, and ``placement`` composes with the table's own.  Limits,
    names and types are kept.

    >>> from screwdq.models.screw_table import make_joint, make_table
    >>> t = make_table("one", [make_joint("j", "revolute", [0, 0, 1], [0.1, 0, 0])],
    ...                [0.2, 0, 0], [1, 0, 0, 0])
    >>> p = place_table(t, make_placement([0, 1, 0], [0, 0, 0, 1]))   # half turn about z
    >>> [round(float(v), 12) + 0 for v in p.joints[0].point], [round(float(v), 12) + 0 for v in p.home_position]
    ([-0.1, 1.0, 0.0], [-0.2, 1.0, 0.0])
    """
    if tuple(placement) == IDENTITY_PLACEMENT and name is None:
        return table
    R, t = exact_placement(placement)
    joints = []
    for j in table.joints:
        a, p = j.exact
        joints.append(make_joint(j.name, j.type, E.matvec(R, a), E.matvec(R, p) + t,
                                 None if j.type == "continuous" else j.lower,
                                 None if j.type == "continuous" else j.upper,
                                 j.velocity if np.isfinite(j.velocity) else None,
                                 j.effort if np.isfinite(j.effort) else None))
    ht, hq = table.exact_home
    placed = make_table(name or table.name, joints, E.matvec(R, ht) + t, E.qmul(E.quat(R), hq),
                        table.base, table.tip, table.source)
    Rt, tt = exact_placement(table.placement)
    total = _from_pose(E.matmul(R, Rt), E.matvec(R, tt) + t)
    frames = table.frames
    if frames is not None:                         # the first joint frame moves with the base
        first = (E.matmul(R, frames.placements[0][0]), E.matvec(R, frames.placements[0][1]) + t)
        frames = dataclasses.replace(frames, placements=(first,) + tuple(frames.placements[1:]))
    new = dataclasses.replace(placed, placement=total, frames=frames)
    new.extra.update({k: v for k, v in table.extra.items() if not k.startswith("_")})
    return new


def place_dynamics(dyn, placement):
    """Link inertias of a chain moved from its base-link frame into the common frame.

    Each link's COM moves with ``P``, its rotational inertia about the COM turns
    as ``R J Rᵀ`` (Pinocchio's ``SE3.act`` on an ``Inertia``); gravity is the
    common frame's, ``−|g| z`` (the common frame is the scene's world, z up).

    >>> d = ChainDynamics((LinkInertia(2.0, (0.1, 0, 0), (1, 2, 3, 0, 0, 0)),))
    >>> p = place_dynamics(d, make_placement([0, 0, 1], [0.5**0.5, 0, 0, 0.5**0.5]))  # 90° about z
    >>> [round(v, 12) + 0 for v in p.inertias[0].com], [round(v, 12) + 0 for v in p.inertias[0].inertia[:3]]
    ([0.0, 0.1, 1.0], [2.0, 1.0, 3.0])
    """
    R, t = exact_placement(placement)
    links = []
    for li in dyn.inertias:
        m, c, J = li.exact_parts()
        links.append(exact_link(m, E.matvec(R, c) + t, E.matmul(E.matmul(R, J), R.T)))
    g = E.norm(E.arr(list(dyn.gravity)))
    return ChainDynamics(tuple(links), (0.0, 0.0, -float(g) if g else 0.0))
