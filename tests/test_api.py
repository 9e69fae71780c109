"""The Python route to a robot file (screwdq/api.py; issue 24 item 14): the README's example runs,
robot-file arms and dual pairs load with both backends, ``erd:`` paths work, and the placed arm is
Pinocchio's arm moved by the file's placement."""
from __future__ import annotations

import os
import re

import numpy as np
import pinocchio as pin
import pytest

import screwdq
from screwdq import models
from screwdq.errors import InputError

from conftest import dq_to_se3

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PANDA_FILE = os.path.join(ROOT, "models", "robots", "dual_panda.yaml")


def readme_example() -> str:
    text = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    section = text.split("## Your robot in Python", 1)[1].split("\n## ", 1)[0]
    (code,) = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    return code


def test_the_readmes_python_example_runs(monkeypatch, capsys):
    monkeypatch.chdir(ROOT)                 # its paths are relative to the checkout
    exec(compile(readme_example(), "README.md: Your robot in Python", "exec"), {})
    out = capsys.readouterr().out
    assert "['right', 'left'] dual_panda_dual" in out


@pytest.mark.parametrize("backend", ["casadi", "python", "c"])
def test_a_robot_file_arm_is_pinocchios_arm_at_its_placement(backend):
    robot = models.load_robot(PANDA_FILE)
    spec = robot.spec.arm("left")
    arm = screwdq.load(PANDA_FILE, arm="left", backend=backend)
    full = pin.buildModelFromUrdf(spec.urdf)
    data = full.createData()
    rng = np.random.default_rng(4)
    P = pin.XYZQUATToSE3(np.r_[spec.placement[:3], spec.placement[4:], spec.placement[3]])
    base, tip = full.getFrameId(spec.base), full.getFrameId(spec.tip)
    idx = [full.joints[full.getJointId(j)].idx_q for j in arm.joint_names]
    for _ in range(5):
        q = rng.uniform(-1, 1, arm.n)
        qp = pin.neutral(full)
        qp[idx] = q
        pin.framesForwardKinematics(full, data, qp)
        ref = P * data.oMf[base].inverse() * data.oMf[tip]
        got = dq_to_se3(arm.fk(q))
        assert np.allclose(got.homogeneous, ref.homogeneous, atol=1e-10)


def test_dual_pairs_of_robot_files_by_path_and_name():
    by_name, by_path = screwdq.load_dual("dual_panda"), screwdq.load_dual(PANDA_FILE, backend="python")
    q = np.linspace(-0.5, 0.5, by_name.n)
    assert by_name.name == by_path.name == "dual_panda_dual"
    assert np.allclose(by_name.relative_pose(q), by_path.relative_pose(q), atol=0)
    # relative pose x_r* x_t from the two arms' own poses (SE3 algebra of Pinocchio)
    right, left = screwdq.load(PANDA_FILE, arm="right"), screwdq.load(PANDA_FILE, arm="left")
    Mr, Mt = dq_to_se3(right.fk(q[:7])), dq_to_se3(left.fk(q[7:]))
    assert np.allclose(dq_to_se3(by_path.relative_pose(q)).homogeneous, (Mr.inverse() * Mt).homogeneous, atol=1e-10)


def test_erd_paths_load():
    a = screwdq.load("erd:panda_description/urdf/panda.urdf", base="panda_link0", tip="panda_hand_tcp")
    b = screwdq.load(os.path.join(models.robot_file.example_robot_data_dir(), "panda_description", "urdf",
                                  "panda.urdf"), base="panda_link0", tip="panda_hand_tcp")
    q = np.linspace(-1, 1, a.n)
    assert np.allclose(a.fk(q), b.fk(q), atol=0)


@pytest.mark.parametrize("call,match", [
    (lambda: screwdq.load(PANDA_FILE), "arms right, left: name one with arm="),
    (lambda: screwdq.load(PANDA_FILE, arm="middle"), "no arm named 'middle'"),
    (lambda: screwdq.load("test_chain", arm="a"), "arm= applies to robot files"),
    (lambda: screwdq.load(PANDA_FILE, base="x", tip="y", arm="right"), "its arms name their base and tip"),
    (lambda: screwdq.load("test_chain", backend="fortran"), "unknown backend"),
])
def test_wrong_calls_are_one_line_input_errors(call, match):
    with pytest.raises(InputError, match=match):
        call()


def test_a_dual_pair_of_one_chain_twice_is_refused(tmp_path):
    """Two arms that are the same chain (URDF, links, placement) are no dual pair (issue 24 item 12)."""
    f = tmp_path / "r.yaml"
    f.write_text("name: r\nurdf: erd:panda_description/urdf/panda.urdf\narms:\n"
                 "  - {name: a, base: panda_link0, tip: panda_hand_tcp}\n"
                 "  - {name: b, base: panda_link0, tip: panda_hand_tcp}\n"
                 "dual: {reference: a, tool: b}\n")
    with pytest.raises(InputError, match="same chain"):
        models.load_robot(str(f))
