"""Pinocchio ``SE3`` ↔ pose UDQ ``[r; ½ t r]`` (A.34, A.35), by Eigen's quaternion product.

The model layer reads robots through Pinocchio (:mod:`screwdq.models.urdf_import`);
these two conversions connect its rigid-body types with our dual quaternions for
every layer above (MuJoCo scenes, experiments, checks).  They use Pinocchio's
own quaternion algebra, not :mod:`screwdq.symbolic`, so a check built on them
compares against an independent implementation.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin


def se3_to_dq(M: "pin.SE3") -> np.ndarray:
    """UDQ ``[r; ½ t r]`` of a Pinocchio SE3, using Eigen's quaternion product.

    >>> se3_to_dq(pin.SE3(np.eye(3), np.array([0.0, 0.0, 2.0]))).tolist()
    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    """
    r = pin.Quaternion(M.rotation)
    r.normalize()
    t = pin.Quaternion(0.0, *M.translation)
    d = t * r
    rc = r.coeffs()  # [x, y, z, w]
    dc = d.coeffs()
    return np.r_[rc[3], rc[:3], 0.5 * dc[3], 0.5 * dc[:3]]


def dq_to_se3(x) -> "pin.SE3":
    """SE3 of a UDQ ``[r; d]`` with ``t = 2 d r*`` evaluated by Eigen's quaternion product.

    >>> dq_to_se3([1, 0, 0, 0, 0, 0, 0, 1]).translation.tolist()
    [0.0, 0.0, 2.0]
    """
    x = np.asarray(x, dtype=float)
    r = pin.Quaternion(x[0], x[1], x[2], x[3])
    d = pin.Quaternion(x[4], x[5], x[6], x[7])
    t = (d * r.conjugate()).coeffs()[:3] * 2.0
    rn = pin.Quaternion(r)
    rn.normalize()
    return pin.SE3(rn.matrix(), t)
