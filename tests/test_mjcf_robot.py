"""MJCF robot input (models/mjcf_robot.py): chains read through MuJoCo's compiler, checked against
MuJoCo's own mj_kinematics and mj_jac at random qpos (defaults, degrees, euler/axisangle/xyaxes/
zaxis, ref, include, site tips, a shared torso hinge), the generated C against MuJoCo, the shipped
dual Panda MJCF against the URDF one, and bad robot files."""
from __future__ import annotations

import os

import mujoco
import numpy as np
import pytest
import yaml

from screwdq import models
from screwdq.errors import InputError
from screwdq.verify.cts import check_dual_arm
from screwdq.verify.mjcf_check import check_mjcf_robot

from conftest import dq_to_se3

DATA = os.path.join(os.path.dirname(__file__), "data")
XML = os.path.join(DATA, "mjcf_torso_arms.xml")


def robot_file(tmp_path, **over):
    data = {"name": "torso_arms", "mjcf": XML,
            "arms": [{"name": "r", "base": "world", "tip": "r_tip"},
                     {"name": "l", "base": "world", "tip": "l_tip"}],
            "dual": {"reference": "r", "tool": "l"}}
    data.update(over)
    p = tmp_path / "robot.yaml"
    p.write_text(yaml.safe_dump(data))
    return str(p)


def mujoco_site(m, d, names, q, site):
    """Site pose and [jacr; jacp] in MuJoCo with the named joints' qpos = q, the rest at qpos0."""
    d.qpos[:] = m.qpos0
    for n, v in zip(names, q):
        d.qpos[m.joint(n).qposadr[0]] = v
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    s = m.site(site).id
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jp, jr, d.site_xpos[s], m.site_bodyid[s])
    dofs = [m.joint(n).dofadr[0] for n in names]
    return d.site_xmat[s].reshape(3, 3).copy(), d.site_xpos[s].copy(), np.vstack([jr[:, dofs], jp[:, dofs]])


def test_mjcf_arms_follow_mujoco_at_random_qpos(tmp_path):
    robot = models.load_robot(robot_file(tmp_path))
    r, l = robot.chains["r"], robot.chains["l"]
    assert r.joint_names == ["waist", "r_pitch", "r_roll", "r_elbow"]      # two joints in one body
    assert l.joint_names == ["waist", "l_lift", "l_elbow"]
    assert robot.table("l").joints[1].type == "prismatic"
    assert np.allclose(robot.table("r").lower[:2], np.deg2rad([-90, -120]))    # degrees → rad
    m = mujoco.MjModel.from_xml_path(XML)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    for arm, site in ((r, "r_tip"), (l, "l_tip")):
        for q in [np.zeros(arm.n), m.qpos0[[m.joint(n).qposadr[0] for n in arm.joint_names]]] + \
                 [rng.uniform(-1.2, 1.2, arm.n) for _ in range(20)]:
            R, p, J = mujoco_site(m, d, arm.joint_names, q, site)
            M = dq_to_se3(arm.fk(q))
            assert np.abs(M.rotation - R).max() < 1e-12 and np.abs(M.translation - p).max() < 1e-12
            assert np.abs(arm.conventional_jacobian(q) - J).max() < 1e-12


def test_mjcf_shared_torso_dual_against_mujoco(tmp_path):
    d = models.load_robot(robot_file(tmp_path)).dual
    assert (d.n_shared, d.n) == (1, 6)
    assert d.joint_names == ["waist", "r_pitch", "r_roll", "r_elbow", "l_lift", "l_elbow"]
    checks, _ = check_dual_arm(d, samples=24, seed=1)
    assert all(c.passed for c in checks), [(c.name, c.max_error) for c in checks if not c.passed]
    assert any("MuJoCo" in c.name for c in checks)


def test_generated_c_against_mujoco(tmp_path):
    checks = check_mjcf_robot(models.load_robot(robot_file(tmp_path)), samples=30)
    assert len(checks) == 4 and all(c.passed for c in checks), [(c.name, c.max_error) for c in checks]


def test_body_tip_and_body_base(tmp_path):
    robot = models.load_robot(robot_file(tmp_path, arms=[{"name": "r", "base": "torso", "tip": "r_hand"},
                                                         {"name": "l", "base": "torso", "tip": "l_upper"}]))
    arm = robot.chains["r"]
    assert arm.joint_names == ["r_pitch", "r_roll", "r_elbow"] and robot.n_shared == 0
    m = mujoco.MjModel.from_xml_path(XML)
    d = mujoco.MjData(m)
    q = np.array([0.3, -0.4, 0.5])
    d.qpos[:] = m.qpos0
    for n, v in zip(arm.joint_names, q):
        d.qpos[m.joint(n).qposadr[0]] = v
    mujoco.mj_kinematics(m, d)
    M = dq_to_se3(arm.fk(q))     # common frame = MJCF world, the base where the torso is at qpos0
    assert np.abs(M.translation - d.xpos[m.body("r_hand").id]).max() < 1e-12


def test_shipped_dual_panda_mjcf_matches_the_urdf():
    a, b = models.load_robot("dual_panda_mjcf").dual, models.load_robot("dual_panda").dual
    q = np.random.default_rng(0).uniform(-1, 1, (10, 14))
    assert np.abs(a.relative_pose(q) - b.relative_pose(q)).max() < 1e-9      # 12-digit numbers in the file
    assert np.abs(a.absolute_jacobian(q) - b.absolute_jacobian(q)).max() < 1e-9


@pytest.mark.parametrize("over, words", [
    ({"arms": [{"name": "r", "base": "l_upper", "tip": "r_tip"}, {"name": "l", "base": "world", "tip": "l_tip"}]},
     ["not below base", "arm r"]),
    ({"arms": [{"name": "r", "base": "world", "tip": "nowhere"}, {"name": "l", "base": "world", "tip": "l_tip"}]},
     ["neither a body nor a site", "nowhere"]),
    ({"urdf": "x.urdf"}, ["both urdf and mjcf"]),
    ({"arms": [{"name": "r", "base": "world", "tip": "r_tip", "urdf": "x.urdf", "mjcf": XML},
               {"name": "l", "base": "world", "tip": "l_tip"}]}, ["both urdf and mjcf", "arms[0]"]),
    ({"arms": [{"name": "r", "base": "world", "tip": "r_tip", "placement": {"position": [0, 0, 1]}},
               {"name": "l", "base": "world", "tip": "l_tip"}]}, ["placement", "world"]),
])
def test_bad_mjcf_robot_files(tmp_path, over, words):
    path = robot_file(tmp_path, **over)
    with pytest.raises(InputError) as exc:
        robot = models.load_robot(path)
        [robot.table(a.name) for a in robot.spec.arms]
    msg = str(exc.value)
    assert "\n" not in msg and path in msg
    for w in words:
        assert w in msg


def test_ball_joint_on_the_path_is_a_one_line_error(tmp_path):
    text = open(XML).read().replace('<joint name="l_lift" type="slide" axis="0 0 1" range="-0.1 0.2"/>',
                                    '<joint name="l_lift" type="ball"/>')
    (tmp_path / "ball.xml").write_text(text)
    import shutil
    shutil.copy(os.path.join(DATA, "mjcf_torso_arms_right.xml"), tmp_path)
    path = robot_file(tmp_path, mjcf="ball.xml")
    with pytest.raises(InputError) as exc:
        models.load_robot(path).table("l")
    msg = str(exc.value)
    assert "\n" not in msg and "ball joint" in msg and "l_lift" in msg and path in msg
