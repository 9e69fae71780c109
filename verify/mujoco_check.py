"""MuJoCo's body poses = Pinocchio = our generated-C FK, on the converted Baxter MJCF (SPEC §8, issue 5)."""
from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from screwdq import models
from screwdq.models.mjcf import baxter_mjcf

from .checks import Check, sample_configurations
from .pinocchio_ref import PinocchioChain, pose_error, se3_to_dq

TOL = 1e-10


def check_mujoco_baxter(samples: int = 1000, seed: int = 0) -> list[Check]:
    """Hand-site poses in MuJoCo (``mj_kinematics``) vs our FK and vs Pinocchio, both arms at once."""
    mj = mujoco.MjModel.from_xml_string(baxter_mjcf("position"))
    data = mujoco.MjData(mj)
    out = []
    arms = [models.load("baxter_right", backend="c"), models.load("baxter_left", backend="c")]
    Qs = [sample_configurations(a.table, samples, seed + k) for k, a in enumerate(arms)]
    refs = [PinocchioChain(a.table) for a in arms]
    adr = [[mj.joint(n).qposadr[0] for n in a.joint_names] for a in arms]
    sites = [mj.site(a.table.tip).id for a in arms]
    e_ours = [0.0, 0.0]
    e_pin = [0.0, 0.0]
    for s in range(samples):
        for k in range(2):
            data.qpos[adr[k]] = Qs[k][s]
        mujoco.mj_kinematics(mj, data)
        for k, arm in enumerate(arms):
            sid = sites[k]
            x_mj = se3_to_dq(pin.SE3(data.site_xmat[sid].reshape(3, 3).copy(), data.site_xpos[sid].copy()))
            e_ours[k] = max(e_ours[k], pose_error(x_mj, arm.fk(Qs[k][s])))
            x_pin = refs[k].evaluate(Qs[k][s], np.zeros(arm.n))[0]
            e_pin[k] = max(e_pin[k], pose_error(x_mj, x_pin))
    for k, arm in enumerate(arms):
        out.append(Check("MuJoCo site pose vs generated-C fk", arm.name, "MuJoCo mj_kinematics (converted MJCF)",
                         samples, e_ours[k], TOL))
        out.append(Check("MuJoCo site pose vs pinocchio", arm.name, "MuJoCo vs pinocchio oMf",
                         samples, e_pin[k], TOL))
    return out
