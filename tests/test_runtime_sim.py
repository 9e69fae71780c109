"""The MuJoCo scene wrapper and experiment outputs."""
from __future__ import annotations

import json

import numpy as np
import pytest

import screwdq.models as M
from screwdq.errors import InputError
from screwdq.models.mjcf import robot_mjcf
from screwdq.models.se3 import dq_to_se3
from screwdq.runtime.output import write_metrics
from screwdq.runtime.sim import Scene

def baxter_mjcf(actuator: str) -> str:
    return robot_mjcf(M.load_robot("baxter"), actuator)


ARMS = {"right": M.load("baxter_right").joint_names, "left": M.load("baxter_left").joint_names}


def test_fixed_rate_and_servo_tracking():
    s = Scene(baxter_mjcf("position"), ARMS, rate=100)
    assert s.substeps == 10 and np.isclose(s.dt, 0.01)
    assert s.position_servo("right")
    q0 = np.r_[0, -0.5, 0, 1, 0, 0.5, 0]
    s.set_state("right", q0)
    target = q0 + 0.2
    for _ in range(200):
        s.command("right", target)
        s.step()
    assert np.abs(s.q("right") - target).max() < 1e-3
    assert np.isclose(s.time, 2.0)
    # the site pose is the hand frame: equals our FK
    R, p = s.site_pose("right_hand_link")
    x = M.load("baxter_right").fk(s.q("right"))
    X = dq_to_se3(x)
    assert np.allclose(X.rotation, R, atol=1e-9) and np.allclose(X.translation, p, atol=1e-9)


def test_torque_scene_and_bad_input():
    s = Scene(baxter_mjcf("motor"), ARMS, rate=200)
    assert s.substeps == 5 and not s.position_servo("left")
    with pytest.raises(InputError, match="not in the MuJoCo scene"):
        Scene(baxter_mjcf("motor"), {"x": ["elbow"]})
    with pytest.raises(InputError, match="MuJoCo rejected"):
        Scene("<mujoco><worldbody><body/></mujoco>", {})


def test_metrics_refuse_nan(tmp_path):
    p = write_metrics(str(tmp_path), {"a": 1.0, "b": [np.float64(2.0)], "c": {"d": np.arange(3)}})
    assert json.load(open(p))["c"]["d"] == [0, 1, 2]
    with pytest.raises(ValueError, match=r"metrics.c.d\[1\]"):
        write_metrics(str(tmp_path / "x"), {"c": {"d": [1.0, float("nan")]}})
