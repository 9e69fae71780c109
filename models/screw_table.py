"""Screw tables: the constant description of a serial chain (SPEC §2, §11).

A screw table is what (A.51) needs and nothing more: per joint a name, a type
(revolute, continuous or prismatic), a unit axis ``l`` and a point ``p`` on it,
in the base frame at the home configuration (all joints zero), optional limits,
and the home end-effector pose.  Stored as YAML::

    name: my_arm
    base: base_link
    tip: tool0
    joints:
      - {name: j1, type: revolute, axis: [0, 0, 1], point: [0, 0, 0.1],
         lower: -3.0, upper: 3.0, velocity: 2.0}
      - {name: j2, type: prismatic, axis: [1, 0, 0], point: [0, 0, 0.3]}
    home: {position: [0.5, 0, 0.3], quaternion_wxyz: [1, 0, 0, 0]}

An optional ``inertias`` list (one ``{mass, com, inertia}`` per joint, base frame
at home) and ``gravity`` vector give the dynamics (:mod:`screwdq.models.inertia`);
without them the dynamics are read from the ``source`` URDF.

Axes are normalised on load (erratum E8); a zero or non-finite axis, point or
pose is an :class:`~screwdq.errors.InputError`.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field

import numpy as np
import yaml

from screwdq.errors import InputError

JOINT_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class Joint:
    """One joint of a screw table (base frame, home configuration)."""

    name: str
    type: str
    axis: tuple[float, float, float]
    point: tuple[float, float, float]
    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf
    effort: float = math.inf

    @property
    def screw_type(self) -> str:
        """``revolute`` or ``prismatic`` as (A.52) sees it (continuous is revolute)."""
        return "prismatic" if self.type == "prismatic" else "revolute"

    @property
    def moment(self) -> np.ndarray:
        """Plücker moment ``m = p × l`` (A.17)."""
        return np.cross(self.point, self.axis)


@dataclass(frozen=True)
class ScrewTable:
    """Joint screws and home pose of a serial chain — constant, like Pinocchio's ``Model``."""

    name: str
    joints: tuple[Joint, ...]
    home_position: tuple[float, float, float]
    home_quaternion_wxyz: tuple[float, float, float, float]
    base: str = "base"
    tip: str = "tip"
    source: str = ""
    extra: dict = field(default_factory=dict, compare=False)

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def types(self) -> list[str]:
        """Screw types for :mod:`screwdq.symbolic.chain` (``revolute``/``prismatic``)."""
        return [j.screw_type for j in self.joints]

    @property
    def screws(self) -> np.ndarray:
        """6×n matrix of home joint screws ``[l_i; m_i]`` (A.51)."""
        return np.array([np.r_[j.axis, j.moment] for j in self.joints]).reshape(-1, 6).T

    @property
    def home(self) -> np.ndarray:
        """Home pose UDQ ``x_ee0 = r + ε ½ t r`` (A.34) as an 8-vector."""
        w, x, y, z = self.home_quaternion_wxyz
        tx, ty, tz = self.home_position
        # ½ t r for the pure quaternion t = (0, tx, ty, tz): plain Hamilton product.
        d = 0.5 * np.array([-(tx * x + ty * y + tz * z),
                            tx * w + ty * z - tz * y,
                            ty * w + tz * x - tx * z,
                            tz * w + tx * y - ty * x])
        return np.r_[w, x, y, z, d]

    @property
    def lower(self) -> np.ndarray:
        return np.array([j.lower for j in self.joints], dtype=float)

    @property
    def upper(self) -> np.ndarray:
        return np.array([j.upper for j in self.joints], dtype=float)

    @property
    def velocity_limits(self) -> np.ndarray:
        return np.array([j.velocity for j in self.joints], dtype=float)

    def to_dict(self) -> dict:
        def num(v):
            return None if not math.isfinite(v) else float(v)

        joints = []
        for j in self.joints:
            d = {"name": j.name, "type": j.type,
                 "axis": [float(v) for v in j.axis], "point": [float(v) for v in j.point]}
            for key in ("lower", "upper", "velocity", "effort"):
                if num(getattr(j, key)) is not None:
                    d[key] = num(getattr(j, key))
            joints.append(d)
        return {"name": self.name, "base": self.base, "tip": self.tip,
                "source": self.source, "joints": joints,
                "home": {"position": [float(v) for v in self.home_position],
                         "quaternion_wxyz": [float(v) for v in self.home_quaternion_wxyz]}} \
            | (self.extra["dynamics"].to_dict() if "dynamics" in self.extra else {})

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None, width=100)

    def digest(self) -> str:
        """SHA-256 of the canonical JSON of the table (for manifests and caches)."""
        blob = json.dumps(self.to_dict() | {"source": ""}, sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()


def _vector(value, length, what) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be {length} numbers, got {value!r}") from None
    if v.shape != (length,):
        raise InputError(f"{what} must have {length} entries, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{what} contains NaN or Inf: {v.tolist()}")
    return v


def _unit(value, length, what) -> np.ndarray:
    v = _vector(value, length, what)
    n = np.linalg.norm(v)
    if n < 1e-9:
        raise InputError(f"{what} is zero (norm {n:.3g}); it must be a direction")
    return v / n


def make_joint(name, type_, axis, point, lower=None, upper=None, velocity=None,
               effort=None) -> Joint:
    """Validate and normalise one joint (axis normalised on load, E8)."""
    name = str(name)
    if type_ not in JOINT_TYPES:
        raise InputError(f"joint {name!r}: unknown type {type_!r} (expected one of {', '.join(JOINT_TYPES)})")
    a = _unit(axis, 3, f"joint {name!r} axis")
    p = _vector(point, 3, f"joint {name!r} point")

    def lim(v, default, what):
        if v is None:
            return default
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise InputError(f"joint {name!r}: {what} must be a number, got {v!r}") from None
        if math.isnan(v):
            raise InputError(f"joint {name!r}: {what} is NaN")
        return v

    lo = lim(lower, -math.inf, "lower limit")
    hi = lim(upper, math.inf, "upper limit")
    if type_ == "continuous":
        lo, hi = -math.inf, math.inf
    if lo > hi:
        raise InputError(f"joint {name!r}: lower limit {lo} above upper limit {hi}")
    return Joint(name, type_, tuple(a), tuple(p), lo, hi,
                 lim(velocity, math.inf, "velocity limit"), lim(effort, math.inf, "effort limit"))


def make_table(name, joints, home_position, home_quaternion_wxyz, base="base", tip="tip",
               source="") -> ScrewTable:
    """Validate and build a :class:`ScrewTable` (quaternion normalised, sign w ≥ 0)."""
    joints = tuple(joints)
    if not joints:
        raise InputError(f"model {name!r} has no joints")
    names = [j.name for j in joints]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise InputError(f"model {name!r}: duplicate joint names {sorted(dup)}")
    t = _vector(home_position, 3, "home position")
    qh = _unit(home_quaternion_wxyz, 4, "home quaternion_wxyz")
    if qh[0] < 0:
        qh = -qh
    return ScrewTable(str(name), joints, tuple(t), tuple(qh), str(base), str(tip), str(source))


def table_from_dict(data, source="") -> ScrewTable:
    """Build a screw table from the YAML structure documented in this module."""
    if not isinstance(data, dict):
        raise InputError(f"screw table {source or ''} must be a mapping with 'joints' and 'home'".replace("  ", " "))
    missing = [k for k in ("joints", "home") if k not in data]
    if missing:
        raise InputError(f"screw table {source}: missing key(s) {missing}")
    if not isinstance(data["joints"], list):
        raise InputError(f"screw table {source}: 'joints' must be a list")
    joints = []
    for k, jd in enumerate(data["joints"]):
        if not isinstance(jd, dict):
            raise InputError(f"screw table {source}: joint #{k} must be a mapping")
        for key in ("type", "axis", "point"):
            if key not in jd:
                raise InputError(f"screw table {source}: joint #{k} ({jd.get('name', '?')}) lacks {key!r}")
        joints.append(make_joint(jd.get("name", f"joint{k}"), jd["type"], jd["axis"], jd["point"],
                                 jd.get("lower"), jd.get("upper"), jd.get("velocity"),
                                 jd.get("effort")))
    home = data["home"]
    if not isinstance(home, dict) or "position" not in home or "quaternion_wxyz" not in home:
        raise InputError(f"screw table {source}: 'home' needs 'position' and 'quaternion_wxyz'")
    name = data.get("name") or (os.path.splitext(os.path.basename(source))[0] if source else "chain")
    table = make_table(name, joints, home["position"], home["quaternion_wxyz"],
                       data.get("base", "base"), data.get("tip", "tip"), data.get("source", source))
    if "inertias" in data:  # optional dynamics section (models/inertia.py)
        from .inertia import dynamics_from_dict

        table.extra["dynamics"] = dynamics_from_dict(data, len(joints), source)
    return table


def read_table(path: str) -> ScrewTable:
    """Read a screw-table YAML file."""
    try:
        with open(path, encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
    except OSError as exc:
        raise InputError(f"cannot read screw table {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise InputError(f"screw table {path} is not UTF-8 text (expected YAML)") from None
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        where = f" (line {line + 1})" if line is not None else ""
        raise InputError(f"malformed YAML in {path}{where}") from None
    return table_from_dict(data, source=path)
