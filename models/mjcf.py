"""URDF → MJCF for MuJoCo (SPEC §5): kinematic tree and URDF inertias, primitive geometry.

MuJoCo cannot read Baxter's DAE meshes, so the converter works from Pinocchio's
parsed model instead of the URDF text: every moving joint becomes a body placed
by ``jointPlacements`` (fixed joints, and joints listed in ``lock``, are folded
in by ``buildReducedModel``, their inertias lumped into the parent body), with
the URDF inertia of its subtree segment, a hinge or slide joint with the URDF
limits, capsules between joint origins for looks (no collisions), and a site
at every requested frame (e.g. the hand frames) so simulated poses can be
compared with Pinocchio and our FK.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from screwdq.errors import InputError

from .urdf_import import load_pinocchio_model

#: Position-servo model for the kinematic experiments (E12): kp [N·m/rad], kv [N·m·s/rad]
#: per joint group of Baxter, with joint damping and armature (rotor inertia) in the MJCF.
#: Chosen so each joint settles in ~0.1–0.2 s (a compliant, lagging servo like Baxter's SEAs).
BAXTER_SERVO = {"s0": (800, 40), "s1": (1200, 60), "e0": (600, 30), "e1": (600, 30),
                "w0": (200, 8), "w1": (200, 8), "w2": (100, 4)}
BAXTER_ARMATURE = 0.05
BAXTER_DAMPING = 0.5
BAXTER_LOCK = ("head_pan", "l_gripper_l_finger_joint", "l_gripper_r_finger_joint",
               "r_gripper_l_finger_joint", "r_gripper_r_finger_joint")
BAXTER_SITES = ("right_hand_link", "left_hand_link")


def _fmt(v) -> str:
    return " ".join(f"{float(x):.12g}" for x in np.ravel(v))


def _quat_wxyz(R) -> np.ndarray:
    import pinocchio as pin

    c = pin.Quaternion(R).coeffs()
    return np.r_[c[3], c[:3]]


def _axis(jm) -> tuple[str, np.ndarray]:
    name = jm.shortname()
    if name.startswith("JointModelR") or name.startswith("JointModelP"):
        kind = "hinge" if name.startswith("JointModelR") else "slide"
        tail = name[len("JointModelRUB"):] if "RUB" in name else name[len("JointModelR"):]
        if tail in ("X", "Y", "Z"):
            return kind, np.eye(3)["XYZ".index(tail)]
        return kind, np.asarray(jm.extract().axis).reshape(3)
    raise InputError(f"joint type {name} cannot be converted to MJCF")


def mjcf_from_urdf(urdf_path: str, lock=(), sites=(), actuator: str = "position",
                   servo=None, armature: float = 0.0, damping: float = 0.0,
                   model_name: str = "robot", timestep: float = 0.001,
                   gravity_compensation: bool | None = None) -> str:
    """MJCF text of a URDF (fixed base).  ``actuator``: ``position``, ``motor`` or ``none``.

    ``servo`` maps a joint-name suffix to ``(kp, kv)`` for position actuators.
    Torque (motor) actuators get the URDF effort limits as control range.
    ``gravity_compensation`` (default: on for position servos, off for torque
    control, where the law's G term must do it) sets MuJoCo's body ``gravcomp``,
    as Baxter's own servos compensate gravity.
    """
    import pinocchio as pin

    if actuator not in ("position", "motor", "none"):
        raise InputError(f"unknown actuator kind {actuator!r} (position, motor or none)")
    if gravity_compensation is None:
        gravity_compensation = actuator == "position"
    full = load_pinocchio_model(urdf_path)
    for name in list(lock) + list(sites):
        if not (full.existJointName(name) or full.existFrame(name)):
            raise InputError(f"{name!r} is not a joint or frame of {urdf_path}")
    lock_ids = [full.getJointId(n) for n in lock]
    model = pin.buildReducedModel(full, lock_ids, pin.neutral(full)) if lock_ids else full

    root = ET.Element("mujoco", model=model_name)
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    ET.SubElement(root, "option", timestep=f"{timestep:g}", integrator="implicitfast")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", rgba="0.75 0.2 0.2 1")
    ET.SubElement(default, "joint", armature=f"{armature:g}", damping=f"{damping:g}")
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", pos="0 0 3", dir="0 0 -1")
    ET.SubElement(world, "geom", name="floor", type="plane", size="3 3 0.1", pos="0 0 -0.9",
                  rgba="0.8 0.8 0.8 1", contype="1", conaffinity="1")
    bodies = {0: world}
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(model.parents[j], []).append(j)
    actuated = []
    for j in range(1, model.njoints):
        parent = bodies[model.parents[j]]
        M = model.jointPlacements[j]
        name = model.names[j]
        body = ET.SubElement(parent, "body", name=name, pos=_fmt(M.translation),
                             quat=_fmt(_quat_wxyz(M.rotation)))
        if gravity_compensation:
            body.set("gravcomp", "1")
        I = model.inertias[j]
        c = I.inertia
        mass = max(float(I.mass), 1e-6)
        ET.SubElement(body, "inertial", pos=_fmt(I.lever), mass=f"{mass:.12g}",
                      fullinertia=_fmt([c[0, 0], c[1, 1], c[2, 2], c[0, 1], c[0, 2], c[1, 2]]))
        jm = model.joints[j]
        kind, axis = _axis(jm)
        attrs = {"name": name, "type": kind, "axis": _fmt(axis)}
        lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
        if jm.nq == 1 and np.isfinite(lo) and np.isfinite(hi) and hi - lo < 1e6:
            attrs["range"] = _fmt([lo, hi])
        ET.SubElement(body, "joint", **attrs)
        for k in children.get(j, []):
            t = model.jointPlacements[k].translation
            if np.linalg.norm(t) > 1e-6:
                ET.SubElement(body, "geom", type="capsule", size="0.035", fromto=_fmt(np.r_[0, 0, 0, t]))
        ET.SubElement(body, "geom", type="sphere", size="0.045")
        bodies[j] = body
        actuated.append((name, jm, lo, hi))
    for fname in sites:
        f = full.frames[full.getFrameId(fname)]
        # the frame's placement relative to its (reduced-model) parent joint
        jname = full.names[f.parentJoint]
        oMf = None
        data_full = full.createData()
        q0 = pin.neutral(full)
        pin.framesForwardKinematics(full, data_full, q0)
        oMf = data_full.oMf[full.getFrameId(fname)]
        while not model.existJointName(jname):
            jname = full.names[full.parents[full.getJointId(jname)]]
        jid_r = model.getJointId(jname)
        data_r = model.createData()
        pin.forwardKinematics(model, data_r, pin.neutral(model))
        jMf = data_r.oMi[jid_r].inverse() * oMf
        ET.SubElement(bodies[jid_r], "site", name=fname, pos=_fmt(jMf.translation),
                      quat=_fmt(_quat_wxyz(jMf.rotation)), size="0.02")
    if actuator != "none":
        act = ET.SubElement(root, "actuator")
        for name, jm, lo, hi in actuated:
            if actuator == "position":
                kp, kv = _servo_gains(name, servo)
                attrs = {"name": name, "joint": name, "kp": f"{kp:g}", "kv": f"{kv:g}"}
                if np.isfinite(lo) and np.isfinite(hi):
                    attrs["ctrlrange"] = _fmt([lo, hi])
                ET.SubElement(act, "position", **attrs)
            else:
                eff = model.effortLimit[jm.idx_v]
                attrs = {"name": name, "joint": name}
                if 0 < eff < 1e10:
                    attrs["ctrlrange"] = _fmt([-eff, eff])
                ET.SubElement(act, "motor", **attrs)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _servo_gains(joint: str, servo) -> tuple[float, float]:
    if not servo:
        return 100.0, 10.0
    for suffix, gains in servo.items():
        if joint.endswith(suffix):
            return gains
    return 100.0, 10.0


def baxter_servo(lag: float = 1.0) -> dict:
    """Servo gains with the lag ``τ = kv/kp`` scaled by ``lag`` (kp divided, kv kept)."""
    if not lag > 0:
        raise InputError(f"servo lag factor must be positive, got {lag}")
    return {k: (kp / lag, kv) for k, (kp, kv) in BAXTER_SERVO.items()}


def baxter_mjcf(actuator: str = "position", servo_lag: float = 1.0) -> str:
    """Both Baxter arms (grippers and head locked), URDF inertias, hand-frame sites.

    ``servo_lag`` scales the position servos' lag (1 = :data:`BAXTER_SERVO`).  The
    position-servo variant has rotor armature and joint damping (servo hardware);
    the torque variant is the URDF's rigid-body model alone (no armature, no
    damping), so a controller with the URDF dynamics has an exact plant.
    """
    from .urdf_import import baxter_urdf

    servo = actuator == "position"
    return mjcf_from_urdf(baxter_urdf(), BAXTER_LOCK, BAXTER_SITES, actuator, baxter_servo(servo_lag),
                          BAXTER_ARMATURE if servo else 0.0, BAXTER_DAMPING if servo else 0.0,
                          model_name=f"baxter_{actuator}")
