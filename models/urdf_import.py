"""Screw tables from URDF, through Pinocchio's parser (SPEC §5, issue 2).

Any serial chain between two links is taken: the joints on the path from
``base`` down to ``tip`` (revolute, continuous or prismatic; fixed joints are
folded into the screws and the home pose).  Screws come from Pinocchio's
joint Jacobian at the neutral configuration, expressed in the ``base`` frame.
"""
from __future__ import annotations

import glob
import os
import site
import sys

import numpy as np

from screwdq.errors import InputError

from .screw_table import ScrewTable, make_joint, make_table


def example_robot_data_dir() -> str:
    """Folder of example-robot-data's ``robots/`` (the pip package ships it under cmeel.prefix)."""
    roots = list(dict.fromkeys(site.getsitepackages() + [site.getusersitepackages()] + sys.path))
    for root in roots:
        cand = os.path.join(root, "cmeel.prefix", "share", "example-robot-data", "robots")
        if os.path.isdir(cand):
            return cand
    try:  # older releases shipped a Python module
        import example_robot_data  # type: ignore

        return example_robot_data.getModelPath("baxter_description/urdf/baxter.urdf").rstrip("/")
    except Exception:  # pragma: no cover - depends on the installed release
        pass
    raise InputError("example-robot-data is not installed (pip install example-robot-data)")


def baxter_urdf() -> str:
    """Path of Baxter's URDF in example-robot-data."""
    path = os.path.join(example_robot_data_dir(), "baxter_description", "urdf", "baxter.urdf")
    if not os.path.isfile(path):
        raise InputError(f"Baxter URDF not found at {path}")
    return path


def check_urdf_tree(urdf_path: str) -> None:
    """InputError unless the URDF's joints form a tree (one parent per link, one root).

    Checked on the XML before Pinocchio sees it, so a closed loop is named as such.
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(urdf_path).getroot()
    except ET.ParseError as exc:
        raise InputError(f"malformed URDF {urdf_path}: {exc}") from None
    if root.tag != "robot":
        raise InputError(f"{urdf_path} is not a URDF (root element <{root.tag}>, expected <robot>)")
    links = [l.get("name") for l in root.findall("link")]
    if not links:
        raise InputError(f"URDF {urdf_path} defines no links")
    parents: dict[str, str] = {}
    for j in root.findall("joint"):
        p, c = j.find("parent"), j.find("child")
        if p is None or c is None:
            raise InputError(f"URDF {urdf_path}: joint {j.get('name')!r} lacks a parent or child")
        child = c.get("link")
        if child in parents:
            raise InputError(f"URDF {urdf_path} has a closed kinematic loop: link {child!r} has "
                             f"parents {parents[child]!r} and {p.get('link')!r}")
        parents[child] = p.get("link")
    roots = [l for l in links if l not in parents]
    if len(roots) != 1:
        what = "no root link (closed kinematic loop)" if not roots else f"several root links {roots}"
        raise InputError(f"URDF {urdf_path} is not a tree: {what}")


def load_pinocchio_model(urdf_path: str):
    """Parse a URDF with Pinocchio; a one-line InputError for every failure."""
    import pinocchio as pin

    if not os.path.isfile(urdf_path):
        raise InputError(f"URDF not found: {urdf_path}")
    check_urdf_tree(urdf_path)
    try:
        return pin.buildModelFromUrdf(urdf_path)
    except Exception as exc:  # pinocchio raises ValueError/RuntimeError with long texts
        msg = " ".join(str(exc).split())[:200]
        raise InputError(f"cannot parse URDF {urdf_path}: {msg}") from None


def frame_id(model, name: str, path: str = "") -> int:
    """Frame index of a link name; InputError if unknown (never Pinocchio's silent ``nframes``)."""
    if not model.existFrame(name):
        links = sorted({f.name for f in model.frames if str(f.type) == "BODY"})
        shown = ", ".join(links[:12]) + (", …" if len(links) > 12 else "")
        raise InputError(f"unknown link {name!r} in {os.path.basename(path) or 'URDF'} (links: {shown})")
    return model.getFrameId(name)


def chain_joints(model, base_fid: int, tip_fid: int, base: str, tip: str) -> list[int]:
    """Pinocchio joint indices from base to tip; InputError if not one downward serial path."""
    jb = model.frames[base_fid].parentJoint
    jt = model.frames[tip_fid].parentJoint
    sb = list(model.supports[jb])
    st = list(model.supports[jt])
    if st[: len(sb)] != sb:
        raise InputError(f"links {base!r} and {tip!r} are not on one serial path "
                         f"(base must be an ancestor of tip)")
    joints = st[len(sb):]
    if not joints:
        raise InputError(f"no moving joint between {base!r} and {tip!r}")
    return joints


def table_from_urdf(urdf_path: str, base: str, tip: str, name: str | None = None) -> ScrewTable:
    """Screw table of the chain ``base → tip`` of a URDF (A.51's ``ŝ_i0`` and ``x_ee0``).

    For each joint, the WORLD joint-Jacobian column at the neutral configuration
    is the Plücker line ``[v_o; ω] = [m; l]`` (revolute) or ``[l; 0]`` (prismatic);
    it is rotated into the base frame, and the joint origin is the stored point.
    """
    import pinocchio as pin

    model = load_pinocchio_model(urdf_path)
    bf = frame_id(model, base, urdf_path)
    tf = frame_id(model, tip, urdf_path)
    jids = chain_joints(model, bf, tf, base, tip)
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    pin.updateFramePlacements(model, data)
    oMb = data.oMf[bf]
    Rb, tb = oMb.rotation, oMb.translation
    joints = []
    for jid in jids:
        jm = model.joints[jid]
        jname = model.names[jid]
        if jm.nv != 1:
            raise InputError(f"joint {jname!r} ({jm.shortname()}) is not revolute, continuous or prismatic")
        J = pin.getJointJacobian(model, data, jid, pin.WORLD)[:, jm.idx_v]
        v, w = J[:3], J[3:]
        revolute = np.linalg.norm(w) > 1e-12
        axis = Rb.T @ (w if revolute else v)
        point = Rb.T @ (data.oMi[jid].translation - tb)
        if jm.nq == 2:
            kind, lo, hi = "continuous", None, None
        else:
            kind = "revolute" if revolute else "prismatic"
            lo = model.lowerPositionLimit[jm.idx_q]
            hi = model.upperPositionLimit[jm.idx_q]
            lo = None if not np.isfinite(lo) or abs(lo) >= 1e10 else lo
            hi = None if not np.isfinite(hi) or abs(hi) >= 1e10 else hi
        vel = model.velocityLimit[jm.idx_v]
        eff = model.effortLimit[jm.idx_v]
        joints.append(make_joint(jname, kind, axis, point, lo, hi,
                                 vel if 0 < vel < 1e10 else None, eff if 0 < eff < 1e10 else None))
    bMt = oMb.inverse() * data.oMf[tf]
    quat = pin.Quaternion(bMt.rotation).coeffs()  # [x, y, z, w]
    return make_table(name or f"{os.path.splitext(os.path.basename(urdf_path))[0]}_{base}_{tip}",
                      joints, bMt.translation, [quat[3], quat[0], quat[1], quat[2]],
                      base, tip, os.path.abspath(urdf_path))


def list_urdfs() -> list[str]:
    """Every URDF shipped by example-robot-data (for the 'any serial chain loads' checks)."""
    return sorted(glob.glob(os.path.join(example_robot_data_dir(), "*", "urdf", "*.urdf")))
