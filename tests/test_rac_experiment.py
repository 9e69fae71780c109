"""Chapter-4 torque-control run (short): it tracks the screw motion, checked in MuJoCo itself."""
from __future__ import annotations

import json
import os

import numpy as np
import pinocchio as pin
import pytest

from screwdq.errors import InputError
from screwdq.runtime import rac_experiment as rx
from screwdq.models.se3 import dq_to_se3


def test_dq_tracks_on_the_exact_plant(tmp_path):
    seen = {}
    orig = rx.Scene.step

    def step(self):
        orig(self)
        seen["hand"] = self.site_pose("right_hand_link")
    rx.Scene.step = step
    try:
        m = rx.run("dq", 3.0, out=str(tmp_path), model="baxter")
    finally:
        rx.Scene.step = orig
    assert m["position_m_max"] < 1e-3 and m["orientation_rad_max"] < 1e-2
    # independent check: the hand in MuJoCo ends where Pinocchio's exp6 of the screw puts it
    robot, arm = rx.rac_robot("baxter")
    task = rx.rac_task(robot, arm, robot.chains[arm])
    x0, line, c = task.x0, task.line, task.centre
    # the thesis set-up (§4.4): the hand starts at (0.75, -0.50, 0.20) m, the line 0.25 m from it
    assert np.allclose(dq_to_se3(x0).translation, [0.75, -0.50, 0.20], atol=1e-9)
    M0 = dq_to_se3(x0)
    screw = pin.Motion(rx.ANGLE * line[3:], rx.ANGLE * line[:3])
    Mf = pin.exp6(screw) * M0
    R, p = seen["hand"]
    assert np.linalg.norm(p - Mf.translation) < 1e-3
    assert np.linalg.norm(pin.log3(R @ Mf.rotation.T)) < 1e-2
    assert abs(np.linalg.norm((p - c)[:2]) - 0.25) < 1e-3      # still 0.25 m from the line
    data = json.load(open(os.path.join(tmp_path, "metrics.json")))
    assert data["torque_saturated_cycles"] == 0
    for name in ("pose_error.png", "twist_error.png", "error_norms.png", "path.png", "torques.png"):
        assert os.path.getsize(os.path.join(tmp_path, name)) > 1000


def test_conventional_on_mismatched_plant_and_bad_input():
    m = rx.run("conventional", 2.0, mismatch=True, model="baxter")
    assert m["mismatch"] and m["position_m_max"] < 0.02
    with pytest.raises(InputError, match="unknown controller"):
        rx.run("pid")
    with pytest.raises(InputError, match="duration"):
        rx.run("dq", 0.0)
