"""Pinocchio as the outside reference for a screw table's chain.

Maps our joint vector (n entries, home = 0) to Pinocchio's configuration
(continuous joints as cos/sin, every other joint at neutral) and returns the
frame pose, the WORLD / LOCAL_WORLD_ALIGNED Jacobians and the WORLD Jacobian
time variation, all re-expressed in the chain's base frame and with the
angular rows first, so they compare directly with ours.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from screwdq.errors import InputError
from screwdq.models.placement import placement_se3
from screwdq.models.screw_table import ScrewTable
from screwdq.models.se3 import se3_to_dq
from screwdq.models.urdf_import import frame_id, load_pinocchio_model


def pose_error(x, y) -> float:
    """Distance between two UDQs up to the sign ambiguity ``x ≡ −x``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    return float(min(np.max(np.abs(x - y)), np.max(np.abs(x + y))))


def _swap(J: np.ndarray) -> np.ndarray:
    """Pinocchio's ``[linear; angular]`` rows to our ``[angular; linear]``."""
    return np.vstack([J[3:], J[:3]])


class PinocchioChain:
    """Pinocchio evaluation of the chain ``table.base → table.tip`` of ``table.source``."""

    def __init__(self, table: ScrewTable):
        if not table.source or not table.source.lower().endswith(".urdf"):
            raise InputError(f"{table.name}: no URDF source to compare against")
        self.table = table
        self.model = load_pinocchio_model(table.source)
        self.data = self.model.createData()
        self.base = frame_id(self.model, table.base, table.source)
        self.tip = frame_id(self.model, table.tip, table.source)
        self._joints = []
        for j in table.joints:
            if not self.model.existJointName(j.name):
                raise InputError(f"{table.name}: joint {j.name!r} not in {table.source}")
            jm = self.model.joints[self.model.getJointId(j.name)]
            self._joints.append((jm.idx_q, jm.nq, jm.idx_v))
        q0 = pin.neutral(self.model)
        pin.framesForwardKinematics(self.model, self.data, q0)
        oMb = self.data.oMf[self.base]
        # the common frame of a placed (robot-file) arm: base link at table.placement
        self.bMo = placement_se3(table.placement) * oMb.inverse()
        R = self.bMo.rotation
        self._rot6 = np.block([[R, np.zeros((3, 3))], [np.zeros((3, 3)), R]])
        self._act = self.bMo.toActionMatrix()

    def configuration(self, q, dq=None):
        qp = pin.neutral(self.model)
        vp = np.zeros(self.model.nv)
        for k, (iq, nq, iv) in enumerate(self._joints):
            if nq == 2:
                qp[iq], qp[iq + 1] = np.cos(q[k]), np.sin(q[k])
            else:
                qp[iq] = q[k]
            if dq is not None:
                vp[iv] = dq[k]
        return qp, vp

    def _cols(self):
        return [iv for (_, _, iv) in self._joints]

    def evaluate(self, q, dq):
        """Pose UDQ, screw Jacobian, conventional Jacobian, J̇ — ours' conventions."""
        m, d = self.model, self.data
        qp, vp = self.configuration(q, dq)
        pin.computeJointJacobians(m, d, qp)
        pin.framesForwardKinematics(m, d, qp)
        pin.computeJointJacobiansTimeVariation(m, d, qp, vp)
        cols = self._cols()
        pose = se3_to_dq(self.bMo * d.oMf[self.tip])
        nv = m.nv  # a one-DOF model gets 1-D arrays for its 6x1 Jacobians: reshape to (6, nv)
        Jw = np.reshape(pin.getFrameJacobian(m, d, self.tip, pin.WORLD), (6, nv))[:, cols]
        Jl = np.reshape(pin.getFrameJacobian(m, d, self.tip, pin.LOCAL_WORLD_ALIGNED), (6, nv))[:, cols]
        Jd = np.reshape(pin.getFrameJacobianTimeVariation(m, d, self.tip, pin.WORLD), (6, nv))[:, cols]
        return (pose, _swap(self._act @ Jw), _swap(self._rot6 @ Jl), _swap(self._act @ Jd))
