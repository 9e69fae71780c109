"""A URDF's numbers, exactly: joint origins, axes and link inertials from the file's decimal strings.

Pinocchio parses and checks the URDF (:mod:`~screwdq.models.urdf_import`) and is the
reference the results are verified against; the constants that reach generated C are
computed here instead, in the 50-digit arithmetic of :mod:`screwdq.symbolic.exact`, from
the ``xyz``/``rpy``/``axis``/``mass``/``inertia`` attributes as the file writes them: a
joint frame is ``T(xyz) R(rpy)`` (``R = Rz(y) Ry(p) Rx(r)``) in its parent link's frame,
the child link's frame is the joint frame at q = 0, a link's inertial frame is
``T(xyz) R(rpy)`` in the link's frame.  A pose is ``(R, p)`` (3×3, 3 exact numbers).
"""
from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from screwdq.errors import InputError
from screwdq.symbolic import exact as E

from .input_file import MAX_URDF_BYTES, read_input

#: Joint types that move (one degree of freedom).
MOVING = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    origin: tuple        #: (R, p) of the joint frame in the parent link's frame, exact
    axis: np.ndarray     #: unit axis in the joint frame, exact (fixed joints: x)


@dataclass(frozen=True)
class UrdfInertial:
    mass: object         #: exact
    origin: tuple        #: (R, p) of the inertial frame in the link frame
    inertia: np.ndarray  #: 3×3 about the COM in the inertial frame, exact


@dataclass(frozen=True)
class UrdfTree:
    path: str
    joints: dict         #: name → UrdfJoint
    parent_joint: dict   #: child link → UrdfJoint
    inertials: dict      #: link → UrdfInertial
    links: tuple

    def children(self, link: str) -> list:
        return [j for j in self.joints.values() if j.parent == link]


def identity():
    return (E.eye(3), E.zeros(3))


def compose(a, b):
    """``a b`` of two poses ``(R, p)``: ``(R_a R_b, p_a + R_a p_b)``."""
    return (E.matmul(a[0], b[0]), a[1] + E.matvec(a[0], b[1]))


def inverse(a):
    Rt = a[0].T.copy()
    return (Rt, -E.matvec(Rt, a[1]))


def _numbers(text, count, what, path):
    parts = (text or "").split()
    if len(parts) != count:
        raise InputError(f"URDF {path}: {what} needs {count} numbers, got {text!r}")
    try:
        return E.arr(parts)
    except (ValueError, TypeError):
        raise InputError(f"URDF {path}: {what} is not numbers: {text!r}") from None


def _origin(el, what, path):
    o = el.find("origin") if el is not None else None
    if o is None:
        return identity()
    xyz = _numbers(o.get("xyz", "0 0 0"), 3, f"{what} origin xyz", path)
    r, p, y = _numbers(o.get("rpy", "0 0 0"), 3, f"{what} origin rpy", path)
    return (E.rpy(r, p, y), xyz)


_CACHE: dict = {}


def read_tree(path: str) -> UrdfTree:
    """The exact joint and inertial data of a URDF (cached per file and modification time)."""
    key = (os.path.abspath(path), os.stat(path).st_mtime_ns)
    if key in _CACHE:
        return _CACHE[key]
    try:
        root = ET.fromstring(read_input(path, "URDF", MAX_URDF_BYTES))   # regular file, bounded
    except (ET.ParseError, OSError) as exc:
        raise InputError(f"cannot read URDF {path}: {exc}") from None
    joints, parent_joint, inertials = {}, {}, {}
    for j in root.findall("joint"):
        name = j.get("name", "")
        kind = j.get("type", "")
        what = f"joint {name!r}"
        par, chi = j.find("parent"), j.find("child")
        if par is None or chi is None:
            raise InputError(f"URDF {path}: {what} needs <parent> and <child>")
        ax = j.find("axis")
        axis = _numbers(ax.get("xyz", "1 0 0") if ax is not None else "1 0 0", 3, f"{what} axis", path)
        if kind in MOVING:
            n = E.norm(axis)
            if n == 0:
                raise InputError(f"URDF {path}: {what} has a zero axis")
            axis = np.array([a / n for a in axis], dtype=object)
        uj = UrdfJoint(name, kind, par.get("link", ""), chi.get("link", ""), _origin(j, what, path), axis)
        joints[name] = uj
        parent_joint[uj.child] = uj
    links = []
    for link in root.findall("link"):
        lname = link.get("name", "")
        links.append(lname)
        inert = link.find("inertial")
        if inert is None:
            continue
        what = f"link {lname!r} inertial"
        m = inert.find("mass")
        i = inert.find("inertia")
        try:
            mass = E.num(m.get("value", "0")) if m is not None else E.ZERO
            vals = {k: E.num(i.get(k, "0")) if i is not None else E.ZERO
                    for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        except (TypeError, ValueError) as exc:   # NaN, Inf, not a number: one line naming the link
            raise InputError(f"URDF {path}: link {lname!r}: <inertial> needs finite numbers ({exc})") from None
        I = np.array([[vals["ixx"], vals["ixy"], vals["ixz"]],
                      [vals["ixy"], vals["iyy"], vals["iyz"]],
                      [vals["ixz"], vals["iyz"], vals["izz"]]], dtype=object)
        inertials[lname] = UrdfInertial(mass, _origin(inert, what, path), I)
    tree = UrdfTree(path, joints, parent_joint, inertials, tuple(links))
    _CACHE[key] = tree
    return tree


def path_joints(tree: UrdfTree, base: str, tip: str) -> list:
    """The joints (fixed ones included) from link ``base`` down to link ``tip``, in order."""
    out = []
    link = tip
    while link != base:
        j = tree.parent_joint.get(link)
        if j is None:
            raise InputError(f"URDF {tree.path}: link {tip!r} is not below {base!r}")
        out.append(j)
        link = j.parent
    return out[::-1]


@dataclass(frozen=True)
class ExactFrames:
    """The chain ``base → tip`` in its joint frames (exact): for each moving joint the
    pose of its frame in the previous moving joint's frame (the first in the base link's
    frame), its axis there, its type; the tip's pose in the last joint frame."""

    names: tuple
    types: tuple          #: URDF types (revolute, continuous, prismatic)
    placements: tuple     #: (R, p) per joint
    axes: tuple
    tip: tuple            #: (R, p)


def chain_frames(path: str, base: str, tip: str) -> ExactFrames:
    tree = read_tree(path)
    T = identity()
    names, types, placements, axes = [], [], [], []
    for j in path_joints(tree, base, tip):
        T = compose(T, j.origin)
        if j.type in MOVING:
            names.append(j.name)
            types.append(j.type)
            placements.append(T)
            axes.append(j.axis)
            T = identity()
        elif j.type != "fixed":
            raise InputError(f"joint {j.name!r} ({j.type}) is not revolute, continuous or prismatic")
    return ExactFrames(tuple(names), tuple(types), tuple(placements), tuple(axes), T)


def home_frames(frames: ExactFrames, base=None):
    """Joint frames and tip at q = 0 in the base frame (``base`` pose first, default identity)."""
    T = base if base is not None else identity()
    out = []
    for P in frames.placements:
        T = compose(T, P)
        out.append(T)
    return out, compose(T, frames.tip)


def lumped_inertias(path: str, base: str, names) -> list:
    """Per chain joint the link it moves rigidly (its child link, fixed descendants and
    sub-trees behind joints off the chain, locked at 0) as ``(mass, com (3), I about the
    COM (3×3))`` in the base link's frame at q = 0, exact (mass-weighted COM, parallel axes)."""
    tree = read_tree(path)
    chain = set(names)
    fr = chain_frames_by_names(tree, base, names)
    out = []
    for k, name in enumerate(names):
        j = tree.joints[name]
        bodies = []                                  # (link, pose in base)
        stack = [(j.child, fr[k])]
        while stack:
            link, T = stack.pop()
            bodies.append((link, T))
            for c in tree.children(link):
                if c.name in chain:
                    continue
                stack.append((c.child, compose(T, c.origin)))
        m = E.ZERO
        mc = E.zeros(3)
        parts = []
        for link, T in bodies:
            ine = tree.inertials.get(link)
            if ine is None or ine.mass == 0:
                continue
            F = compose(T, ine.origin)
            c = F[1]
            Ib = E.matmul(E.matmul(F[0], ine.inertia), F[0].T)
            parts.append((ine.mass, c, Ib))
            m = m + ine.mass
            mc = mc + c * ine.mass
        if m == 0:
            out.append((E.ZERO, E.zeros(3), E.zeros(3, 3)))
            continue
        com = np.array([v / m for v in mc], dtype=object)
        I = E.zeros(3, 3)
        for mi, c, Ib in parts:                      # parallel axes to the common COM
            d = c - com
            dd = E.dot(d, d)
            I = I + Ib + (E.eye(3) * dd - np.outer(d, d)) * mi
        out.append((m, com, I))
    return out


def chain_frames_by_names(tree: UrdfTree, base: str, names) -> list:
    """Home pose in the base link's frame of each named joint's frame (its child link at q = 0)."""
    out = []
    for name in names:
        j = tree.joints.get(name)
        if j is None:
            raise InputError(f"joint {name!r} not in {tree.path}")
        T = identity()
        for pj in path_joints(tree, base, j.child):
            T = compose(T, pj.origin)
        out.append(T)
    return out
