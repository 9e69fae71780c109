"""Link inertias of a chain, from the URDF's numbers (exact), Pinocchio the reference.

For chain joint i the *link* is every body it moves rigidly: its child link, the
links hanging from it by fixed joints (Pinocchio's URDF parser lumps those into
the joint's body), and every sub-tree behind a joint that is not in the chain
(e.g. Baxter's gripper fingers), locked at neutral — but nothing behind chain
joint i+1.  Each link's mass, centre of mass and rotational inertia about the
COM are summed and expressed at the home configuration in the chain's base frame,
which is what :func:`screwdq.symbolic.dynamics.rnea` takes.  Gravity is Pinocchio's
``model.gravity`` rotated into the base frame.

In a screw-table YAML file the same data is an optional section::

    gravity: [0, 0, -9.81]
    inertias:
      - {mass: 5.7, com: [x, y, z], inertia: [xx, yy, zz, xy, xz, yz]}   # one per joint

(base frame, home configuration, inertia about the COM).
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field

import numpy as np

from screwdq.errors import InputError
from screwdq.symbolic import exact as E

from .physical import check_body, check_urdf_inertials, inertia_matrix
from .screw_table import _number, check_keys
from .screw_table import _vector as _finite  # one validator for every numeric field
from .urdf_exact import lumped_inertias, read_tree
from .urdf_import import frame_id, load_pinocchio_model, urdf_root

#: Keys of one entry of a screw table's ``inertias`` list.
INERTIA_KEYS = ("mass", "com", "inertia")


@dataclass(frozen=True)
class LinkInertia:
    """Mass (kg), COM (m) and rotational inertia about the COM (kg m²: xx, yy, zz, xy, xz, yz)."""

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float]
    #: ``(mass, com (3), inertia (3×3))`` exact (:mod:`screwdq.symbolic.exact`); the floats are
    #: their nearest doubles
    exact: tuple = field(default=None, compare=False, repr=False)

    def exact_parts(self) -> tuple:
        """``(m, c, J)`` exact: the stored exact numbers, else the floats read as decimals."""
        if self.exact is not None:
            return self.exact
        xx, yy, zz, xy, xz, yz = E.arr(list(self.inertia))
        J = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], dtype=object)
        return (E.num(float(self.mass)), E.arr(list(self.com)), J)

    def exact_vector(self) -> np.ndarray:
        """The 10-vector of :attr:`vector`, exact."""
        m, c, J = self.exact_parts()
        return np.r_[np.array([m], dtype=object), c,
                     np.array([J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]], dtype=object)]

    @property
    def vector(self) -> np.ndarray:
        """The 10-vector of :func:`screwdq.symbolic.dynamics.link_inertia`."""
        return np.r_[self.mass, self.com, self.inertia]

    @property
    def matrix(self) -> np.ndarray:
        xx, yy, zz, xy, xz, yz = self.inertia
        return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


@dataclass(frozen=True)
class ChainDynamics:
    """Per-joint link inertias and gravity, base frame at the home configuration."""

    inertias: tuple[LinkInertia, ...]
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)

    @property
    def n(self) -> int:
        return len(self.inertias)

    @property
    def matrix(self) -> np.ndarray:
        """10×n matrix, column i the link-inertia vector of joint i."""
        return np.array([li.vector for li in self.inertias]).T

    def exact_matrix(self) -> np.ndarray:
        """:attr:`matrix` in exact numbers (object array)."""
        return np.array([li.exact_vector() for li in self.inertias], dtype=object).T

    def to_dict(self) -> dict:
        return {"gravity": [float(v) for v in self.gravity],
                "inertias": [{"mass": float(li.mass), "com": [float(v) for v in li.com],
                              "inertia": [float(v) for v in li.inertia]} for li in self.inertias]}

    def digest(self) -> str:
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()

    def scaled(self, factors) -> "ChainDynamics":
        """Copy with link i's mass and rotational inertia multiplied by ``factors[i]`` (COM kept)."""
        f = np.broadcast_to(np.asarray(factors, dtype=float), (self.n,))
        links = []
        for li, k in zip(self.inertias, f):
            m, c, J = li.exact_parts()
            ek = E.num(float(k))
            links.append(exact_link(m * ek, c, J * ek))
        return ChainDynamics(tuple(links), self.gravity)


def make_link_inertia(mass, com, inertia, what: str = "link") -> LinkInertia:
    """Validate one link: finite, mass > 0 (or a massless link: all zero), inertia 6 numbers."""
    m = _number(mass, f"{what} mass")
    if m < 0:
        raise InputError(f"{what} mass is negative ({m})")
    c = _finite(com, 3, f"{what} com")
    J = _finite(inertia, 6, f"{what} inertia")
    check_body(m, inertia_matrix(*J), what)          # a body: PSD, triangle inequality
    xx, yy, zz, xy, xz, yz = E.arr(J.tolist())
    return exact_link(E.num(m), E.arr(c.tolist()),
                      np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], dtype=object))


def exact_link(m, c, J) -> LinkInertia:
    """A :class:`LinkInertia` from exact mass, COM and 3×3 inertia (floats rounded once)."""
    J = np.asarray(J, dtype=object)
    six = [J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]]
    return LinkInertia(float(m), tuple(float(v) + 0.0 for v in E.to_float(c)),
                       tuple(float(v) + 0.0 for v in E.to_float(np.array(six, dtype=object))),
                       exact=(m, np.asarray(c, dtype=object), J))


def dynamics_from_dict(data: dict, n: int, source: str = "") -> ChainDynamics:
    """Parse the optional ``gravity``/``inertias`` section of a screw table."""
    where = f"screw table {source}" if source else "screw table"
    inert = data.get("inertias")
    if not isinstance(inert, list) or len(inert) != n:
        raise InputError(f"{where}: 'inertias' must list one link per joint ({n})")
    links = []
    try:
        for k, d in enumerate(inert):
            check_keys(d, INERTIA_KEYS, f"inertia #{k}", INERTIA_KEYS)
            links.append(make_link_inertia(d["mass"], d["com"], d["inertia"], f"inertia #{k}"))
        g = _finite(data.get("gravity", [0.0, 0.0, -9.81]), 3, "gravity")
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    return ChainDynamics(tuple(links), tuple(g))


def dynamics_from_urdf(urdf_path: str, base: str, joint_names) -> ChainDynamics:
    """Link inertias of the chain whose joints are ``joint_names`` (base → tip order), exact
    from the URDF's numbers (:func:`~screwdq.models.urdf_exact.lumped_inertias`); Pinocchio
    checks the file and its joint names, and gives the gravity (``model.gravity`` turned into
    the base frame, which is −9.81 z for every URDF Pinocchio reads)."""
    model = load_pinocchio_model(urdf_path)
    frame_id(model, base, urdf_path)
    for name in joint_names:
        if not model.existJointName(name):
            raise InputError(f"joint {name!r} not in {urdf_path}")
    moved = {j for n in joint_names for j in model.subtrees[model.getJointId(n)]}   # bodies the joints move
    check_urdf_inertials(urdf_path, [f.name for f in model.frames if str(f.type) == "BODY" and f.parentJoint in moved],
                         urdf_root(urdf_path))
    links = [exact_link(m, c, J) for m, c, J in lumped_inertias(urdf_path, base, list(joint_names))]
    # gravity in the base link's frame at q = 0: the base's rotation in the URDF root frame
    Rb = _base_rotation(urdf_path, base)
    g = E.matvec(Rb.T, E.arr([float(v) for v in model.gravity.linear]))
    return ChainDynamics(tuple(links), tuple(float(v) + 0.0 for v in E.to_float(g)))


def _base_rotation(urdf_path: str, base: str):
    tree = read_tree(urdf_path)
    R = E.eye(3)
    link = base
    chain = []
    while link in tree.parent_joint:
        j = tree.parent_joint[link]
        chain.append(j)
        link = j.parent
    for j in reversed(chain):
        R = E.matmul(R, j.origin[0])
    return R
