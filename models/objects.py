"""Deformable objects held by the two hands of a dual arm, for the chapter-5 experiments (thesis §5.3).

Scene builders that add an object to a robot's MJCF (:func:`screwdq.models.mjcf.robot_mjcf`,
position servos) by editing its XML tree.  Everything is computed from the poses of the two
hand sites (``sites``: the reference and tool arms' tip sites, e.g. Baxter's
``right_hand_link`` / ``left_hand_link``; base = MuJoCo world) at the initial configuration,
so the same inputs give byte-identical XML; the hand bodies are the bodies carrying the sites.

* **Foam** (§5.3.1): a ``flexcomp`` grid, ``dim="3"``, ``dof="full"`` (one body
  with three slide joints per node), linear elasticity (``<elasticity young
  poisson damping>``) spanning the two hand sites.  The nodes of the first
  ``grip`` node layers at each end are held by the grippers with ``connect``
  equality constraints (node body ↔ the hand bodies, Baxter's ``right_w2`` / ``left_w2``).  MuJoCo
  computes the hand-side anchor of a connect from ``qpos0`` (arms straight), so
  :attr:`ObjectScene.anchors` lists the anchors in the hand-body frame for the
  initial configuration; the runtime writes them into ``eq_data[3:6]``.
  MuJoCo 4 no longer integrates flex elasticity under ``implicit``/
  ``implicitfast``, so the foam scene uses ``integrator="discrete"`` (MuJoCo 4's
  discrete-time implicit integrator; also implicit in the servos' kv).
* **Rope** (§5.3.2): a chain of capsules with ball joints (MuJoCo 4 removed
  ``<composite>`` and does not bundle the cable plugin), root on a free joint;
  the first segment is welded to the reference hand body, the last to the tool's
  (``relpose`` = the initial grasp).  Vertical posts (static capsules) at the
  hinges the rope is to be wound around.  The rope carries ``gravcomp="1"``:
  the task is planar, as if the rope lay on a frictionless table.

Neither object collides with the robot (the robot's geoms are collision-free);
the rope collides with the posts only.

>>> import numpy as np
>>> from screwdq.models import load_robot
>>> from screwdq.models.mjcf import robot_mjcf
>>> held = HeldBy(robot_mjcf(load_robot("baxter")), ("right_hand_link", "left_hand_link"))
>>> R = np.column_stack([[1, 0, 0], [0, 0, -1], [0, 1, 0]])
>>> L = np.column_stack([[1, 0, 0], [0, 0, 1], [0, -1, 0]])
>>> s = foam_scene(held, (R, [0.75, -0.2, 0.25]), (L, [0.75, 0.2, 0.25]), count=(5, 2, 2))
>>> len(s.anchors), s.nodes.shape
(16, (20, 3))
>>> s.xml == foam_scene(held, (R, [0.75, -0.2, 0.25]), (L, [0.75, 0.2, 0.25]), count=(5, 2, 2)).xml
True
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from screwdq.errors import InputError


class HeldBy(NamedTuple):
    """The robot holding an object: its MJCF (position servos) and the two hand sites
    (reference arm's, tool arm's)."""

    xml: str
    sites: tuple


@dataclass
class ObjectScene:
    """An MJCF scene with an object, and what the runtime needs to hold and observe it.

    ``anchors``: ``(equality name, anchor in the hand-body frame)`` for connect
    constraints to be set at the initial configuration; ``nodes``: the object's
    node positions at the start (base frame, N×3); ``node_bodies``: MuJoCo body
    names of the nodes (foam) or segments (rope), in order along the object;
    ``info``: the parameters used.
    """

    xml: str
    anchors: list = field(default_factory=list)
    nodes: np.ndarray = None
    node_bodies: list = field(default_factory=list)
    info: dict = field(default_factory=dict)


def _f(v) -> str:
    return " ".join(f"{float(x):.12g}" for x in np.ravel(v))


def _quat_wxyz(R) -> np.ndarray:
    R = np.asarray(R, float)
    w = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2
    y = np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2
    z = np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2
    x = np.copysign(x, R[2, 1] - R[1, 2])
    y = np.copysign(y, R[0, 2] - R[2, 0])
    z = np.copysign(z, R[1, 0] - R[0, 1])
    q = np.array([w, x, y, z])
    return q / np.linalg.norm(q)


def _rot_from_quat(q) -> np.ndarray:
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _pose(hand, what):
    try:
        R, p = hand
        R = np.asarray(R, float).reshape(3, 3)
        p = np.asarray(p, float).reshape(3)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a pair (3×3 rotation, 3-vector position)") from None
    if not (np.all(np.isfinite(R)) and np.all(np.isfinite(p))):
        raise InputError(f"{what} contains NaN or Inf")
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-6:
        raise InputError(f"{what}: the rotation is not orthonormal")
    return R, p


def _hand_body_poses(root, hands) -> list:
    """``[(body name, (R, p))]``: the world poses of the bodies carrying the hand sites, from the
    hand-site poses (site offset read from the XML)."""
    out = []
    for site, (R, p) in hands:
        body = next((b for b in root.iter("body") if b.find(f"site[@name='{site}']") is not None), None)
        if body is None:
            raise InputError(f"the robot's MJCF has no body with the hand site {site!r}")
        body_name = body.get("name")
        s = body.find(f"site[@name='{site}']")
        ps = np.array([float(v) for v in s.get("pos").split()])
        Rs = _rot_from_quat([float(v) for v in s.get("quat", "1 0 0 0").split()])
        Rb = R @ Rs.T
        out.append((body_name, (Rb, p - Rb @ ps)))
    return out


def _base_tree(held: HeldBy, integrator: str):
    try:
        xml, sites = held
        site_r, site_t = sites
    except (TypeError, ValueError):
        raise InputError("the holding robot must be a HeldBy(xml, (reference site, tool site))") from None
    root = ET.fromstring(xml)
    root.find("option").set("integrator", integrator)
    # the arms' joint damping/armature move from <default> onto the arm joints, so that
    # the object's joints (flex nodes may have none) do not inherit them
    dj = root.find("default").find("joint")
    for j in root.find("worldbody").iter("joint"):
        for k in ("armature", "damping"):
            if k not in j.attrib and k in dj.attrib:
                j.set(k, dj.get(k))
    for k in ("armature", "damping"):
        dj.attrib.pop(k, None)
    return root


def _finish(root) -> str:
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def beam_frame(p_r, p_t, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Rotation with x along ``p_t − p_r`` (the object's axis), z as close to ``up`` as possible.

    >>> beam_frame([0, 0, 0], [0, 1, 0]).round(6).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    x = np.asarray(p_t, float) - np.asarray(p_r, float)
    n = np.linalg.norm(x)
    if n < 1e-6:
        raise InputError("the two hands are at the same place: no object axis")
    x = x / n
    z = np.asarray(up, float) - np.dot(up, x) * x
    z = z / np.linalg.norm(z)
    return np.column_stack([x, np.cross(z, x), z])


def foam_scene(held: HeldBy, hand_r, hand_t, width: float = 0.05, thickness: float = 0.05,
               count=(9, 3, 3), young: float = 1.0e5, poisson: float = 0.3, damping: float = 0.002,
               mass: float = 0.05, grip: int = 2) -> ObjectScene:
    """A robot (``held``: its MJCF and hand sites) holding a foam beam between its hand sites (§5.3.1).

    ``hand_r``, ``hand_t``: ``(R, p)`` of the reference / tool hand sites (base frame)
    at the initial configuration; the beam spans ``p_r → p_t`` (its length), is
    ``width`` deep along the beam frame's y and ``thickness`` high along z
    (:func:`beam_frame`); ``count`` nodes along (axis, y, z); ``young`` [Pa],
    ``poisson``, ``damping`` (MuJoCo's flex elasticity); ``grip`` node layers at
    each end are held by the grippers.
    """
    R_r, p_r = _pose(hand_r, "right hand pose")
    R_t, p_t = _pose(hand_t, "left hand pose")
    nx, ny, nz = (int(c) for c in count)
    if nx < 2 * grip + 1 or ny < 2 or nz < 2 or grip < 1:
        raise InputError(f"foam count {count} too small for grip = {grip} layers at each end")
    if not (young > 0 and 0 <= poisson < 0.5 and mass > 0 and width > 0 and thickness > 0):
        raise InputError("foam: young, mass and sizes must be positive and 0 ≤ poisson < 0.5")
    root = _base_tree(held, "discrete")
    hands = _hand_body_poses(root, [(held.sites[0], (R_r, p_r)), (held.sites[1], (R_t, p_t))])
    length = float(np.linalg.norm(p_t - p_r))
    F = beam_frame(p_r, p_t)
    centre = (p_r + p_t) / 2
    spacing = np.array([length / (nx - 1), width / (ny - 1), thickness / (nz - 1)])
    world = root.find("worldbody")
    fc = ET.SubElement(world, "flexcomp", name="foam", type="grid", count=f"{nx} {ny} {nz}",
                       spacing=_f(spacing), pos=_f(centre), quat=_f(_quat_wxyz(F)), dim="3",
                       radius="0.002", mass=f"{mass:g}", dof="full", rgba="0.95 0.8 0.3 1")
    ET.SubElement(fc, "elasticity", young=f"{young:g}", poisson=f"{poisson:g}", damping=f"{damping:g}")
    ET.SubElement(fc, "contact", contype="0", conaffinity="0", selfcollide="none")
    ET.SubElement(fc, "edge", equality="false")
    nodes, names = [], []
    for ix in range(nx):
        for iy in range(ny):
            for iz in range(nz):
                local = (np.array([ix, iy, iz]) - (np.array([nx, ny, nz]) - 1) / 2) * spacing
                nodes.append(centre + F @ local)
                names.append(f"foam_{(ix * ny + iy) * nz + iz}")
    nodes = np.array(nodes)
    eq = root.find("equality")
    if eq is None:
        eq = ET.SubElement(root, "equality")
    anchors = []
    for side, (body, (Rb, pb)), layers in (("r", hands[0], range(grip)), ("t", hands[1], range(nx - grip, nx))):
        for ix in layers:
            for k in range(ny * nz):
                i = ix * ny * nz + k
                name = f"grip_{side}_{i}"
                ET.SubElement(eq, "connect", name=name, body1=names[i], body2=body, anchor="0 0 0",
                              solref="0.005 1")
                anchors.append((name, Rb.T @ (nodes[i] - pb)))
    info = {"object": "foam", "length_m": length, "width_m": width, "thickness_m": thickness,
            "count": [nx, ny, nz], "young_pa": young, "poisson": poisson, "damping": damping,
            "mass_kg": mass, "grip_layers": grip, "integrator": "discrete"}
    return ObjectScene(_finish(root), anchors, nodes, names, info)


def foam_centreline(node_xyz, count) -> np.ndarray:
    """Centre line of the foam: the mean of each cross-section layer of nodes, (nx, 3).

    >>> foam_centreline(np.arange(24.0).reshape(8, 3), (2, 2, 2)).tolist()
    [[4.5, 5.5, 6.5], [16.5, 17.5, 18.5]]
    """
    nx, ny, nz = count
    return np.asarray(node_xyz, float).reshape(nx, ny * nz, 3).mean(axis=1)


def rope_scene(held: HeldBy, hand_r, hand_t, posts=(), segments: int = 30, radius: float = 0.006,
               mass: float = 0.05, damping: float = 0.002, post_radius: float = 0.012,
               post_height: float = 0.3, post_axis=(0.0, 0.0, 1.0), friction: float = 0.2) -> ObjectScene:
    """A robot (``held``) holding a rope (capsule chain, ball joints) between its hand sites, with posts (§5.3.2).

    The rope runs straight from the right hand site to the left one (its
    length), ``segments`` capsules of ``radius``; ``posts`` are base-frame
    points on the post axes (capsules of ``post_radius``, ``post_height`` long
    along ``post_axis`` — vertical by default — centred there).  The first and
    last segments are welded to the hand bodies in their initial relative pose.
    """
    R_r, p_r = _pose(hand_r, "right hand pose")
    R_t, p_t = _pose(hand_t, "left hand pose")
    if segments < 3 or not (radius > 0 and mass > 0):
        raise InputError("rope: need ≥ 3 segments, positive radius and mass")
    root = _base_tree(held, "implicitfast")
    hands = _hand_body_poses(root, [(held.sites[0], (R_r, p_r)), (held.sites[1], (R_t, p_t))])
    length = float(np.linalg.norm(p_t - p_r))
    F = beam_frame(p_r, p_t)
    seg = length / segments
    world = root.find("worldbody")
    parent = ET.SubElement(world, "body", name="rope_0", pos=_f(p_r), quat=_f(_quat_wxyz(F)),
                           gravcomp="1")
    ET.SubElement(parent, "freejoint", name="rope_root")
    m_seg = mass / segments
    names = []
    body = parent
    for i in range(segments):
        if i > 0:
            body = ET.SubElement(parent, "body", name=f"rope_{i}", pos=f"{seg:.12g} 0 0", gravcomp="1")
            ET.SubElement(body, "joint", name=f"rope_j{i}", type="ball", damping=f"{damping:g}",
                          armature="1e-5")
        # the robot MJCF compiles with inertiafromgeom="false": explicit rod inertia
        ET.SubElement(body, "inertial", pos=f"{seg / 2:.12g} 0 0", mass=f"{m_seg:.12g}",
                      diaginertia=_f([m_seg * radius ** 2 / 2] + [m_seg * (3 * radius ** 2 + seg ** 2) / 12] * 2))
        ET.SubElement(body, "geom", type="capsule", size=f"{radius:g}",
                      fromto=f"0 0 0 {seg:.12g} 0 0", mass=f"{m_seg:.12g}", contype="2",
                      conaffinity="4", friction=f"{friction:g} 0.005 0.0001", rgba="0.2 0.4 0.9 1",
                      condim="3")
        names.append(f"rope_{i}")
        parent = body
    pa = np.asarray(post_axis, float).reshape(3)
    pa = pa / np.linalg.norm(pa) * post_height / 2
    for k, c in enumerate(posts):
        c = np.asarray(c, float).reshape(3)
        if not np.all(np.isfinite(c)):
            raise InputError(f"rope post {k} is not a finite point")
        ET.SubElement(world, "geom", name=f"post_{k}", type="capsule", size=f"{post_radius:g}",
                      fromto=_f(np.r_[c - pa, c + pa]),
                      contype="4", conaffinity="2", friction=f"{friction:g} 0.005 0.0001",
                      rgba="0.3 0.3 0.3 1")
    eq = root.find("equality")
    if eq is None:
        eq = ET.SubElement(root, "equality")
    for name, (body_name, (Rb, pb)), seg_index in (("grip_r", hands[0], 0), ("grip_t", hands[1], segments - 1)):
        ps = p_r + F[:, 0] * seg * seg_index                 # segment origin, frame F
        Rrel = F.T @ Rb
        prel = F.T @ (pb - ps)
        ET.SubElement(eq, "weld", name=name, body1=f"rope_{seg_index}", body2=body_name,
                      relpose=_f(np.r_[prel, _quat_wxyz(Rrel)]), solref="0.005 1")
    nodes = np.array([p_r + F[:, 0] * seg * i for i in range(segments + 1)])
    info = {"object": "rope", "length_m": length, "segments": segments, "radius_m": radius,
            "mass_kg": mass, "joint_damping": damping, "post_radius_m": post_radius,
            "posts": [list(map(float, np.ravel(c))) for c in posts], "post_axis": list(map(float, pa)),
            "friction": friction,
            "integrator": "implicitfast", "gravcomp": True}
    return ObjectScene(_finish(root), [], nodes, names, info)
