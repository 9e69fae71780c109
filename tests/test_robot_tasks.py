"""The optional ``tasks:`` key of robot files (models/robot_tasks.py): parsing, strict one-line
errors naming the key, Baxter's thesis set-up moved into its robot file, the servo table."""
from __future__ import annotations

import os

import mujoco
import pytest
import yaml

from screwdq import models
from screwdq.cli import main
from screwdq.errors import InputError
from screwdq.models.mjcf import robot_mjcf

PANDAS = os.path.join(os.path.dirname(models.__file__), "robots", "dual_panda.yaml")


def with_tasks(tmp_path, tasks, name="tasks.yaml"):
    d = yaml.safe_load(open(PANDAS))
    d["urdf"] = "erd:panda_description/urdf/panda.urdf"
    for a in d["arms"]:
        a.pop("urdf", None)
    d["tasks"] = tasks
    p = tmp_path / name
    p.write_text(yaml.safe_dump(d))
    return str(p)


def test_baxter_file_holds_the_thesis_setup():
    t = models.load_robot("baxter").spec.tasks
    # the numbers of the thesis experiments on Baxter (§2.4.3, §4.4, §5.3) and its hand-tuned servos
    assert t.cts_midpoint == (0.75, 0.0, 0.25) and t.cts_hand_gap == 0.30 and t.cts_translation == 0.20
    assert t.rac_start == (0.75, -0.50, 0.20) and t.rac_radius == 0.25
    assert t.planner_centre == (0.65, 0.0, 0.40)
    assert t.arm_posture("right") == (0.3, -0.55, 0.0, 1.2, 0.0, 0.9, 0.0)
    assert t.servo_table()["s1"] == (1200, 60)
    assert models.load_robot("dual_panda").spec.tasks is None     # everything derived


def test_good_tasks_key_parses(tmp_path):
    t = models.load_robot(with_tasks(tmp_path, {"posture": {"left": [0, 0.1, 0, -1.5, 0, 1.6, 0.7]},
                                                "planner": {"centre": [0.5, 0, 0.5]},
                                                "rac": {"radius": 0.2}})).spec.tasks
    assert t.arm_posture("left")[3] == -1.5 and t.arm_posture("right") is None
    assert t.planner_centre == (0.5, 0.0, 0.5) and t.rac_radius == 0.2 and t.rac_start is None


@pytest.mark.parametrize("tasks,words", [
    ({"rac": {"radius": "far"}}, "tasks.rac.radius"),
    ({"rac": {"radius": -0.1}}, "tasks.rac.radius"),
    ({"rac": {"start": [0.5, 0.1]}}, "tasks.rac.start"),
    ({"cts": {"midpoint": [0.5, 0, True]}}, "tasks.cts.midpoint[2]"),
    ({"cts": {"gap": 0.3}}, "unknown key(s) gap"),
    ({"planner": {"centre": [0.5, 0, float("nan")]}}, "tasks.planner.centre[2]"),
    ({"servo": {"joint1": [100]}}, "tasks.servo.joint1"),
    ({"servo": {"joint1": [100, 0]}}, "tasks.servo.joint1[1] (kv)"),
    ({"posture": {"middle": [0] * 7}}, "'middle' is not an arm"),
    ({"posture": "up"}, "tasks.posture must be a mapping"),
    ({"colour": "red"}, "unknown key(s) colour"),
    ("everything", "tasks must be a mapping"),
])
def test_bad_tasks_key_is_one_line_naming_it(tmp_path, tasks, words):
    with pytest.raises(InputError) as e:
        models.load_robot(with_tasks(tmp_path, tasks))
    assert words in str(e.value) and "\n" not in str(e.value)


def test_cli_run_with_a_bad_task_key_exits_2_nothing_written(tmp_path, capsys):
    path = with_tasks(tmp_path, {"rac": {"radius": "far"}})
    out = tmp_path / "out"
    assert main(["run", "rac-screw", "--model", path, "--duration", "0.1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "tasks.rac.radius" in err[0]
    assert not out.exists()


def test_posture_of_the_wrong_length_is_named(tmp_path):
    from screwdq.runtime import experiments

    path = with_tasks(tmp_path, {"posture": {"right": [0.1, 0.2]}})
    with pytest.raises(InputError, match="tasks.posture.right has 2 values, the arm has 7 joints"):
        experiments.run("rac-screw", "dq", 0.1, None, model=path, progress=False)


def test_servo_table_sets_the_scene_gains_and_must_cover_every_joint(tmp_path):
    table = {f"joint{k}": [100.0 * k, 5.0 * k] for k in range(1, 8)}
    m = mujoco.MjModel.from_xml_string(robot_mjcf(models.load_robot(with_tasks(tmp_path, {"servo": table}))))
    a = m.actuator("left_panda_joint3")                 # MuJoCo's position actuator: gain kp, bias -kv
    assert a.gainprm[0] == 300.0 and a.biasprm[2] == -15.0
    del table["joint5"]
    with pytest.raises(InputError, match="no gains for joint.s. right_panda_joint5, left_panda_joint5"):
        robot_mjcf(models.load_robot(with_tasks(tmp_path, {"servo": table}, "t2.yaml")))
