"""MuJoCo side of the runtime: a robot's scene, joint maps, fixed-rate stepping (E12).

The control loop runs at ``rate`` Hz over MuJoCo's finer physics step: each cycle
reads the arms' joint positions and velocities, hands them to the controller,
and applies its command for ``substeps`` physics steps.  Commands are joint
positions (position servos, kinematic experiments) or joint torques (torque
actuators, chapter 4).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from screwdq.errors import InputError


@dataclass
class ArmIndex:
    """Where one chain's joints live in MuJoCo's arrays."""

    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray


class Scene:
    """A MuJoCo model + data with named arms (chains) and fixed-rate control stepping."""

    def __init__(self, xml: str, arms: dict[str, list[str]], rate: float = 100.0):
        try:
            self.model = mujoco.MjModel.from_xml_string(xml)
        except ValueError as exc:
            raise InputError(f"MuJoCo rejected the scene: {' '.join(str(exc).split())[:200]}") from None
        self.data = mujoco.MjData(self.model)
        if rate <= 0:
            raise InputError(f"control rate must be positive, got {rate}")
        dt = self.model.opt.timestep
        self.substeps = max(1, int(round(1.0 / (rate * dt))))
        self.rate = 1.0 / (self.substeps * dt)
        self.arms = {}
        for name, joints in arms.items():
            qpos, qvel, ctrl = [], [], []
            for j in joints:
                jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j)
                if jid < 0:
                    raise InputError(f"joint {j!r} is not in the MuJoCo scene")
                qpos.append(self.model.jnt_qposadr[jid])
                qvel.append(self.model.jnt_dofadr[jid])
                aid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, j)
                if aid < 0:       # an actuator of another name driving the joint (an MJCF's own)
                    on = np.flatnonzero((self.model.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT)
                                        & (self.model.actuator_trnid[:, 0] == jid))
                    aid = int(on[0]) if on.size == 1 else -1
                ctrl.append(aid)
            self.arms[name] = ArmIndex(np.array(qpos), np.array(qvel), np.array(ctrl))

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.substeps * self.model.opt.timestep

    @property
    def time(self) -> float:
        return float(self.data.time)

    def q(self, arm: str) -> np.ndarray:
        return self.data.qpos[self.arms[arm].qpos].copy()

    def dq(self, arm: str) -> np.ndarray:
        return self.data.qvel[self.arms[arm].qvel].copy()

    def set_state(self, arm: str, q, dq=None) -> None:
        """Teleport an arm (initial conditions), with its servo command at the same q."""
        idx = self.arms[arm]
        self.data.qpos[idx.qpos] = q
        self.data.qvel[idx.qvel] = 0.0 if dq is None else dq
        if self.position_servo(arm):
            self.data.ctrl[idx.ctrl] = q
        mujoco.mj_forward(self.model, self.data)

    def position_servo(self, arm: str) -> bool:
        """True when the arm's actuators are position servos (affine bias: kp (u − q) − kv q̇)."""
        idx = self.arms[arm].ctrl
        return bool(np.all(idx >= 0) and np.all(
            self.model.actuator_biastype[idx] == mujoco.mjtBias.mjBIAS_AFFINE))

    def servo_time_constants(self, arm: str) -> np.ndarray:
        """``τ = kv/kp`` [s] of an arm's position servos, read from the scene's actuators
        (MuJoCo's position actuator: gain ``kp``, bias ``[0, −kp, −kv]``)."""
        if not self.position_servo(arm):
            raise InputError(f"arm {arm!r} has no position servos")
        idx = self.arms[arm].ctrl
        return -self.model.actuator_biasprm[idx, 2] / self.model.actuator_gainprm[idx, 0]

    def command(self, arm: str, values) -> None:
        """Set an arm's actuator commands (joint positions or torques, per the scene)."""
        idx = self.arms[arm]
        if np.any(idx.ctrl < 0):
            raise InputError(f"arm {arm!r} has joints without actuators")
        v = np.asarray(values, dtype=float)
        rng = self.model.actuator_ctrlrange[idx.ctrl]
        limited = self.model.actuator_ctrllimited[idx.ctrl].astype(bool)
        v = np.where(limited, np.clip(v, rng[:, 0], rng[:, 1]), v)
        self.data.ctrl[idx.ctrl] = v

    def step(self) -> None:
        """Advance one control period."""
        for _ in range(self.substeps):
            mujoco.mj_step(self.model, self.data)
        if not np.all(np.isfinite(self.data.qpos)):
            raise RuntimeError(f"simulation diverged at t = {self.time:.3f} s")

    def site_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)
        if sid < 0:
            raise InputError(f"site {name!r} is not in the MuJoCo scene")
        return self.data.site_xmat[sid].reshape(3, 3).copy(), self.data.site_xpos[sid].copy()
