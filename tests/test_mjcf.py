"""The URDF → MJCF converter: poses, inertias, limits, actuators, determinism."""
from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from screwdq.errors import InputError
from screwdq.models import load_robot
from screwdq.models.mjcf import mjcf_from_urdf, robot_mjcf
from screwdq.models.urdf_import import baxter_urdf
from screwdq.verify.mujoco_check import check_mujoco_robot

#: Every joint of Baxter's URDF off its two arm chains (the scene locks them at neutral).
BAXTER_LOCK = ("head_pan", "l_gripper_l_finger_joint", "l_gripper_r_finger_joint",
               "r_gripper_l_finger_joint", "r_gripper_r_finger_joint")


def baxter_mjcf(actuator: str = "position") -> str:
    return robot_mjcf(load_robot("baxter"), actuator)


def test_mujoco_poses_match_fk_and_pinocchio():
    for c in check_mujoco_robot(load_robot("baxter"), 100, seed=4):
        assert c.passed, (c.name, c.model, c.max_error)


def test_inertias_limits_and_actuators():
    full = pin.buildModelFromUrdf(baxter_urdf())
    red = pin.buildReducedModel(full, [full.getJointId(n) for n in BAXTER_LOCK], pin.neutral(full))
    for kind, n_act in (("position", 14), ("motor", 14), ("none", 0)):
        m = mujoco.MjModel.from_xml_string(baxter_mjcf(kind))
        assert m.nu == n_act and m.nq == 14
    m = mujoco.MjModel.from_xml_string(baxter_mjcf("motor"))
    # total moving mass = Pinocchio's (grippers lumped into the wrists)
    assert np.isclose(m.body_mass.sum(), sum(red.inertias[j].mass for j in range(1, red.njoints)))
    for j in range(1, red.njoints):
        jm = red.joints[j]
        mj = m.joint(red.names[j])
        assert np.allclose(mj.range, [red.lowerPositionLimit[jm.idx_q], red.upperPositionLimit[jm.idx_q]])
        assert np.isclose(m.actuator(red.names[j]).ctrlrange[1], red.effortLimit[jm.idx_v])
    # gravity: MuJoCo's bias force at rest equals Pinocchio's generalized gravity
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    q = rng.uniform(-0.5, 0.5, 14)
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    qp = pin.neutral(red)
    for j in range(1, red.njoints):
        qp[red.joints[j].idx_q] = q[m.joint(red.names[j]).qposadr[0]]
    g = pin.computeGeneralizedGravity(red, red.createData(), qp)
    for j in range(1, red.njoints):
        assert np.isclose(d.qfrc_bias[m.joint(red.names[j]).dofadr[0]], g[red.joints[j].idx_v], atol=1e-9)


def test_position_servo_holds_against_gravity():
    m = mujoco.MjModel.from_xml_string(baxter_mjcf("position"))
    d = mujoco.MjData(m)
    for _ in range(2000):
        mujoco.mj_step(m, d)
    assert np.abs(d.qpos).max() < 1e-6  # body gravcomp, like Baxter's gravity-compensated servos


def test_deterministic_and_bad_input():
    assert baxter_mjcf() == baxter_mjcf()
    with pytest.raises(InputError, match="unknown actuator"):
        mjcf_from_urdf(baxter_urdf(), actuator="hydraulic")
    with pytest.raises(InputError, match="not a joint or frame"):
        mjcf_from_urdf(baxter_urdf(), lock=("elbow_of_nobody",))
