"""A chain in the URDF's own joint frames, the way Pinocchio stores it (matrix baseline, local form).

:func:`local_frames` gives, for the chain ``base → tip`` of a screw table's URDF, every
joint's constant placement in its parent joint's frame (what Pinocchio's ``jointPlacements``
hold for the model with every joint off the chain locked at neutral), the joint axis in its
own frame, and the tip frame's placement in the last joint's frame — exact numbers from
the file's decimals (:mod:`~screwdq.models.urdf_exact`).  The first
placement is expressed in the table's frame (base link, or the robot's common frame of
a placed arm), so :mod:`screwdq.symbolic.matrix_kinematics` gives the same pose and
Jacobians as the screw table.
"""
from __future__ import annotations

from dataclasses import dataclass

import dataclasses

from screwdq.errors import InputError
from screwdq.symbolic import exact as E

from .placement import exact_placement
from .screw_table import ScrewTable
from .urdf_exact import chain_frames


@dataclass(frozen=True)
class LocalFrames:
    """Constant data of the matrix-form chain: placements ``(R, p)``, axes, types, tip placement."""

    placements: tuple
    axes: tuple
    types: tuple
    tip: tuple


def local_frames(table: ScrewTable) -> LocalFrames:
    """The chain of ``table`` in its URDF's joint frames, exact numbers (object arrays).

    The table's own exact frames (a table read from a URDF, moved by its placement), else
    the frames read again from its URDF ``source`` (:func:`~screwdq.models.urdf_exact.chain_frames`)
    with the table's placement composed on the first.
    """
    frames = table.frames
    if frames is None:
        if not table.source.lower().endswith(".urdf"):
            raise InputError(f"{table.name}: the matrix baseline needs the URDF the table came from")
        try:
            frames = chain_frames(table.source, table.base, table.tip)
        except (InputError, OSError) as exc:
            raise InputError(f"{table.name}: {exc}") from None
        R, t = exact_placement(table.placement)
        first = (E.matmul(R, frames.placements[0][0]), E.matvec(R, frames.placements[0][1]) + t)
        frames = dataclasses.replace(frames, placements=(first,) + tuple(frames.placements[1:]))
    if list(frames.names) != table.joint_names:
        raise InputError(f"{table.name}: joints {table.joint_names} are not the URDF chain {list(frames.names)}")
    return LocalFrames(tuple(frames.placements), tuple(frames.axes), tuple(table.types), frames.tip)
