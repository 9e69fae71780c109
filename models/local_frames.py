"""A chain in the URDF's own joint frames, the way Pinocchio stores it (for the matrix baseline).

:func:`local_frames` reads, for the chain ``base → tip`` of a screw table's URDF, every
joint's constant placement in its parent joint's frame (Pinocchio's ``jointPlacements``
of the model with every joint off the chain locked at neutral), the joint axis in its
own frame, and the tip frame's placement in the last joint's frame.  The first
placement is expressed in the table's frame (base link, or the robot's common frame of
a placed arm), so :mod:`screwdq.symbolic.matrix_kinematics` gives the same pose and
Jacobians as the screw table.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from screwdq.errors import InputError

from .placement import placement_se3
from .screw_table import ScrewTable
from .urdf_import import frame_id, load_pinocchio_model


@dataclass(frozen=True)
class LocalFrames:
    """Constant data of the matrix-form chain: placements ``(R, p)``, axes, types, tip placement."""

    placements: tuple
    axes: tuple
    types: tuple
    tip: tuple


def local_frames(table: ScrewTable) -> LocalFrames:
    """The chain of ``table`` (from its URDF ``source``) in Pinocchio's joint frames."""
    if not table.source.lower().endswith(".urdf"):
        raise InputError(f"{table.name}: the matrix baseline needs the URDF the table came from")
    full = load_pinocchio_model(table.source)
    keep = set(table.joint_names)
    missing = keep - set(full.names)
    if missing:
        raise InputError(f"{table.name}: joints {sorted(missing)} are not in {table.source}")
    lock = [j for j in range(1, full.njoints) if full.names[j] not in keep]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    base = frame_id(model, table.base, table.source)
    tip = frame_id(model, table.tip, table.source)
    cMo = placement_se3(table.placement) * data.oMf[base].inverse()
    placements, axes = [], []
    for k, name in enumerate(table.joint_names):
        jid = model.getJointId(name)
        M = model.jointPlacements[jid]
        if k == 0:
            M = cMo * M
        placements.append((np.array(M.rotation), np.array(M.translation)))
        # the joint axis in its own frame: the base-frame axis of the table turned back by the
        # joint frame's home orientation (no parsing of joint-model names)
        R_home = (cMo * data.oMi[jid]).rotation
        axes.append(R_home.T @ np.asarray(table.joints[k].axis))
    f = model.frames[tip]
    if model.names[f.parentJoint] != table.joint_names[-1]:
        raise InputError(f"{table.name}: tip {table.tip!r} is not carried by the last chain joint")
    return LocalFrames(tuple(placements), tuple(axes), tuple(table.types),
                       (np.array(f.placement.rotation), np.array(f.placement.translation)))
