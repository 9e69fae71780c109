"""AR10-like hand (thesis chapter 3): index finger with a crossed four-bar DIP, and a thumb.

The dimensions live in one documented file, ``ar10.yaml`` beside this module
(lengths in mm there, SI here).  :func:`load_params` reads it;
:func:`geometry` places every mechanism point in the hand frame Σ0 at the home
(straight) configuration; :class:`Hand` holds the screw tables of the index
(3 revolute joints, the DIP coupled to the PIP) and of the thumb (2 revolute
joints on skew axes), and CasADi functions built from
:mod:`screwdq.symbolic.hand` with the constants folded in.  The MJCF scenes
(the hand alone, the hand on Baxter's right wrist) are in
:mod:`screwdq.models.ar10.mjcf`.

Coordinates: ``beta_i = [β1, β2]`` are the index MCP and PIP displacements
from home (rad), β3 follows from the four-bar; ``beta_t = [t1, t2]`` are the
thumb's; ``s_i``, ``s_t`` the slider lengths (m).  The joint displacement
of a triangle joint is ``β = θ(s) − gamma0`` by (3.1).
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
import yaml

from screwdq import models
from screwdq.errors import InputError
from screwdq.symbolic import exact as E
from screwdq.symbolic import hand as sh
from screwdq.symbolic.chain import forward_kinematics, screw_jacobian
from screwdq.symbolic.cts import absolute_pose
from screwdq.symbolic.dual_quaternion import dq_from_rotation_translation, dq_mul

from ..screw_table import ScrewTable, make_joint, make_table

PARAMS_FILE = os.path.join(os.path.dirname(__file__), "ar10.yaml")
MM = 1e-3
DEG = np.pi / 180
#: the same unit factors, exact (the hand's constants are computed exactly and rounded once)
MM_X = E.ONE / 1000
DEG_X = E.MP.pi / 180


def _num(d, key, what):
    if key not in d:
        raise InputError(f"AR10 parameters: {what} lacks {key!r}")
    v = np.asarray(d[key], dtype=float)
    if not np.all(np.isfinite(v)):
        raise InputError(f"AR10 parameters: {what}.{key} is not finite")
    return v


def _x(value, factor):
    """``value × factor`` exact (the file's decimal times an exact unit), rounded once."""
    return float(E.num(float(value)) * factor)


def _xv(values, factor):
    return E.arr([float(v) for v in np.ravel(values)]) * factor


def _triangle(d, what):
    t = {"b": _x(_num(d, "b", what), MM_X), "c": _x(_num(d, "c", what), MM_X),
         "gamma0": _x(_num(d, "gamma0", what), DEG_X), "eps_b": _x(_num(d, "eps_b", what), DEG_X),
         "slider_range": tuple(_x(v, MM_X) for v in _num(d, "slider_range", what))}
    lo, hi = t["slider_range"]
    if t["b"] <= 0 or t["c"] <= 0:
        raise InputError(f"AR10 parameters: {what} needs b, c > 0")
    if not (abs(t["b"] - t["c"]) < lo < hi < t["b"] + t["c"]):
        raise InputError(f"AR10 parameters: {what} slider range {lo / MM:g}–{hi / MM:g} mm must lie "
                         f"inside (|b−c|, b+c)")
    if not 0 < t["gamma0"] < np.pi:
        raise InputError(f"AR10 parameters: {what}.gamma0 must be in (0°, 180°)")
    return t


def load_params(path: str | None = None) -> dict:
    """The hand's dimensions in SI units (m, rad, kg) from the YAML file (default ``ar10.yaml``)."""
    path = path or PARAMS_FILE
    try:
        with open(path, encoding="utf-8") as fh:
            raw = yaml.safe_load(fh)
    except OSError as exc:
        raise InputError(f"cannot read AR10 parameters {path}: {exc.strerror}") from None
    ix, th, mj, mount = raw["index"], raw["thumb"], raw["mjcf"], raw["mount"]
    fb = ix["four_bar"]
    P = {
        "name": raw.get("name", "ar10"),
        "index": {
            "proximal_length": _x(ix["proximal_length"], MM_X),
            "distal_length": _x(ix["distal_length"], MM_X),
            "mcp": _triangle(ix["mcp_triangle"], "index.mcp_triangle"),
            "pip": _triangle(ix["pip_triangle"], "index.pip_triangle"),
            "four_bar": {k: _x(fb[k], MM_X) for k in "pqgh"} | {"phi0": _x(fb["phi0"], DEG_X)},
        },
        "thumb": {
            "base_point": _xv(_num(th, "base_point", "thumb"), MM_X),
            "axis1": _xv(_num(th, "axis1", "thumb"), E.ONE),
            "proximal_direction": _xv(_num(th, "proximal_direction", "thumb"), E.ONE),
            "proximal_length": _x(th["proximal_length"], MM_X),
            "axis2": _xv(_num(th, "axis2", "thumb"), E.ONE),
            "distal_length": _x(th["distal_length"], MM_X),
            "t1": _triangle(th["t1_triangle"], "thumb.t1_triangle"),
            "t2": _triangle(th["t2_triangle"], "thumb.t2_triangle"),
        },
        "mjcf": dict(mj) | {"masses": {k: float(v) * 1e-3 for k, v in mj["masses"].items()}},
        "mount": {"parent_site": mount["parent_site"],
                  # the robot file (shipped name or path) and arm the hand is mounted on
                  "robot": str(mount.get("robot", "")), "arm": str(mount.get("arm", "")),
                  "position": E.to_float(_xv(_num(mount, "position", "mount"), MM_X)),
                  "quaternion_wxyz": _xv(_num(mount, "quaternion_wxyz", "mount"), E.ONE)},
    }
    for k in ("axis1", "axis2", "proximal_direction"):
        if E.norm(P["thumb"][k]) < 1e-9:
            raise InputError(f"AR10 parameters: thumb.{k} is zero")
        P["thumb"][k] = E.normalized(P["thumb"][k])          # exact (object arrays)
    q = P["mount"]["quaternion_wxyz"]
    if E.norm(q) < 1e-9:
        raise InputError("AR10 parameters: mount.quaternion_wxyz is zero")
    P["mount"]["quaternion_wxyz"] = E.to_float(E.normalized(q))
    return P


def _frame(z, x_hint):
    """Joint frame with z along ``z`` and x along the part of ``x_hint`` normal to it (exact)."""
    z = E.normalized(E.arr(z))
    x = E.arr(x_hint) - z * E.dot(x_hint, z)
    x = E.normalized(x)
    return np.column_stack([x, E.cross(z, x), z])


def _circle_intersections(c1, r1, c2, r2):
    d = E.norm(c2 - c1)
    a = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
    hgt = E.sqrt(max(r1 * r1 - a * a, E.ZERO))
    u = (c2 - c1) / d
    n = np.array([-u[1], u[0]], dtype=object)
    m = c1 + u * a
    return m + n * hgt, m - n * hgt


def _segments_cross(a, b, c, d):
    def o(p, q, r):
        v = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
        return (v > 0) - (v < 0)
    return o(a, b, c) != o(a, b, d) and o(c, d, a) != o(c, d, b)


def _planar(radius, angle):
    return np.array([E.cos(angle), E.sin(angle), E.ZERO], dtype=object) * radius


def geometry(P: dict, exact: bool = False) -> dict:
    """Mechanism points and joint frames in the hand frame Σ0 at home (all β = 0).

    Joint frames ``R`` have z along the joint axis and x along the child link's
    home direction.  The four-bar point J is placed by intersecting the circles
    ``|FJ| = h`` and ``|KJ| = q`` and keeping the crossed assembly (rod KJ
    crossing HF) — plain geometry, independent of (3.2).  Computed in exact arithmetic
    (:mod:`screwdq.symbolic.exact`); floats (nearest doubles) unless ``exact``.
    """
    ix, th = P["index"], P["thumb"]
    fb = {k: E.num(v) for k, v in ix["four_bar"].items()}
    G: dict = {}
    I3 = E.eye(3)
    C = E.zeros(3)
    H = E.arr([ix["proximal_length"], 0, 0])
    F = H + E.arr([fb["p"], 0, 0])
    tip = F + E.arr([ix["distal_length"], 0, 0])
    G["index"] = {"C": C, "H": H, "F": F, "tip": tip, "R": I3}
    for key, O in (("mcp", C), ("pip", H)):
        t = {k: E.num(v) for k, v in ix[key].items() if k != "slider_range"}
        G["index"][key] = {"B": O + _planar(t["b"], t["eps_b"]),
                           "D": O + _planar(t["c"], t["eps_b"] + t["gamma0"]),
                           "O": O, "R": I3}
    K = H + _planar(fb["g"], -fb["phi0"])
    cands = _circle_intersections(F[:2], fb["h"], K[:2], fb["q"])
    crossed = [c for c in cands if _segments_cross(H[:2], F[:2], K[:2], c)]
    if len(crossed) != 1:
        raise InputError("AR10 parameters: the four-bar has no unique crossed assembly at home")
    J = np.r_[crossed[0], np.array([E.ZERO], dtype=object)]
    G["index"]["K"], G["index"]["J"] = K, J
    # thumb
    P1 = E.arr(th["base_point"])
    d1 = E.arr(th["proximal_direction"])
    P2 = P1 + d1 * E.num(th["proximal_length"])
    R1 = _frame(th["axis1"], d1)
    R2 = _frame(th["axis2"], d1)
    G["thumb"] = {"P1": P1, "P2": P2, "R1": R1, "R2": R2, "tip": P2 + d1 * E.num(th["distal_length"])}
    for key, O, R in (("t1", P1, R1), ("t2", P2, R2)):
        t = {k: E.num(v) for k, v in th[key].items() if k != "slider_range"}
        G["thumb"][key] = {"B": O + E.matvec(R, _planar(t["b"], t["eps_b"])),
                           "D": O + E.matvec(R, _planar(t["c"], t["eps_b"] + t["gamma0"])),
                           "O": O, "R": R}
    if exact:
        return G

    def floats(v):
        return {k: floats(x) for k, x in v.items()} if isinstance(v, dict) else E.to_float(v)
    return floats(G)


def _quat_wxyz(R) -> np.ndarray:
    """Unit quaternion ``[w, x, y, z]`` (w ≥ 0) of a rotation matrix, for the MuJoCo scene."""
    return E.to_float(E.quat(E.arr(np.asarray(R, dtype=float))))


@dataclass(frozen=True)
class Triangle:
    """A lead-screw triangle (3.1): side lengths, home angle, slider range (SI)."""

    b: float
    c: float
    gamma0: float
    slider_range: tuple[float, float]

    def beta_range(self) -> tuple[float, float]:
        lo, hi = (float(sh.slider_to_angle(s, self.b, self.c)) - self.gamma0 for s in self.slider_range)
        return lo, hi


class Hand:
    """Index finger (coupled) and thumb of the AR10-like hand; numeric and SX functions.

    >>> hand = Hand()
    >>> show(hand.index_fk([0, 0])[4:8] * 2)            # home: index tip 93 mm along x
    [0, 0.093, 0, 0]
    """

    def __init__(self, params: dict | None = None):
        self.params = params or load_params()
        self.geo = geometry(self.params)
        self._exact_geo = geometry(self.params, exact=True)
        ix, th = self.params["index"], self.params["thumb"]
        self.triangles = {k: Triangle(t["b"], t["c"], t["gamma0"], t["slider_range"])
                          for k, t in (("index_1", ix["mcp"]), ("index_2", ix["pip"]),
                                       ("thumb_1", th["t1"]), ("thumb_2", th["t2"]))}
        self.four_bar = dict(ix["four_bar"])

    # -- screw tables -------------------------------------------------------------
    @cached_property
    def index_table(self) -> ScrewTable:
        g = self._exact_geo["index"]
        (l1, h1), (l2, h2) = (self.triangles[k].beta_range() for k in ("index_1", "index_2"))
        b3 = [float(self.coupled(0.0, b)[2]) for b in (l2, h2)]
        joints = [make_joint("index_j1", "revolute", [0, 0, 1], g["C"], l1, h1),
                  make_joint("index_j2", "revolute", [0, 0, 1], g["H"], l2, h2),
                  make_joint("index_j3", "revolute", [0, 0, 1], g["F"], min(b3), max(b3))]
        return make_table("ar10_index", joints, g["tip"], [1, 0, 0, 0], base="hand", tip="index_tip",
                          source=PARAMS_FILE)

    @cached_property
    def thumb_table(self) -> ScrewTable:
        g = self._exact_geo["thumb"]
        (l1, h1), (l2, h2) = (self.triangles[k].beta_range() for k in ("thumb_1", "thumb_2"))
        joints = [make_joint("thumb_j1", "revolute", g["R1"][:, 2], g["P1"], l1, h1),
                  make_joint("thumb_j2", "revolute", g["R2"][:, 2], g["P2"], l2, h2)]
        return make_table("ar10_thumb", joints, g["tip"], E.quat(g["R2"]), base="hand",
                          tip="thumb_tip", source=PARAMS_FILE)

    # -- symbolic building blocks (constants folded) -------------------------------------
    def coupled(self, beta1, beta2):
        fb = self.four_bar
        return sh.coupled_angles(beta1, beta2, fb["phi0"], fb["p"], fb["q"], fb["g"], fb["h"])

    def ratio(self, beta2):
        fb = self.four_bar
        return sh.coupling_ratio_at(beta2, fb["phi0"], fb["p"], fb["q"], fb["g"], fb["h"])

    def slider_to_beta(self, key, s):
        t = self.triangles[key]
        return sh.slider_to_angle(s, t.b, t.c) - t.gamma0

    def beta_to_slider(self, key, beta):
        t = self.triangles[key]
        return sh.angle_to_slider(ca.DM(t.gamma0) + beta if not isinstance(beta, (ca.SX, ca.MX))
                                  else t.gamma0 + beta, t.b, t.c)

    def _rates(self, keys, s):
        return ca.vertcat(*[sh.slider_angle_rate(s[k], self.triangles[key].b, self.triangles[key].c)
                            for k, key in enumerate(keys)])

    def index_fk_sym(self, beta):
        T = self.index_table
        fb = self.four_bar
        return sh.coupled_finger_fk(E.dm(T.exact_screws()), E.dm(T.exact_home_dq()), beta[0], beta[1], fb["phi0"],
                                    fb["p"], fb["q"], fb["g"], fb["h"])

    def index_jacobian_sym(self, beta):
        fb = self.four_bar
        return sh.coupled_finger_jacobian(E.dm(self.index_table.exact_screws()), beta[0], beta[1], fb["phi0"],
                                          fb["p"], fb["q"], fb["g"], fb["h"])

    def thumb_fk_sym(self, beta):
        T = self.thumb_table
        return forward_kinematics(E.dm(T.exact_screws()), T.types, E.dm(T.exact_home_dq()), beta)

    def thumb_jacobian_sym(self, beta):
        T = self.thumb_table
        return screw_jacobian(E.dm(T.exact_screws()), T.types, beta)

    # -- CasADi functions for the code generator ------------------------------------
    @cached_property
    def functions(self) -> dict[str, ca.Function]:
        """Specialised CasADi functions of the hand (SX graphs, CSE on), by name."""
        bi, bt = ca.SX.sym("beta_i", 2), ca.SX.sym("beta_t", 2)
        si, st = ca.SX.sym("s_i", 2), ca.SX.sym("s_t", 2)
        phi = ca.SX.sym("phi")
        opts = {"cse": True}
        fb = self.four_bar
        xi, Ji = self.index_fk_sym(bi), self.index_jacobian_sym(bi)
        xt, Jt = self.thumb_fk_sym(bt), self.thumb_jacobian_sym(bt)
        bi_s = ca.vertcat(self.slider_to_beta("index_1", si[0]), self.slider_to_beta("index_2", si[1]))
        bt_s = ca.vertcat(self.slider_to_beta("thumb_1", st[0]), self.slider_to_beta("thumb_2", st[1]))
        Ji_s = sh.slider_jacobian(ca.substitute(Ji, bi, bi_s), self._rates(["index_1", "index_2"], si))
        Jt_s = sh.slider_jacobian(ca.substitute(Jt, bt, bt_s), self._rates(["thumb_1", "thumb_2"], st))
        Jrel = sh.index_thumb_relative_jacobian(Ji, Jt, xi)
        xrel = sh.relative_pose(xi, xt)
        F = {
            "hand_coupling": ca.Function("hand_coupling", [phi],
                                         [sh.four_bar_coupling(phi, fb["p"], fb["q"], fb["g"], fb["h"])],
                                         ["phi"], ["theta3"], opts),
            "hand_coupled_angles": ca.Function("hand_coupled_angles", [bi], [self.coupled(bi[0], bi[1])],
                                               ["beta_i"], ["beta"], opts),
            "hand_coupling_ratio": ca.Function("hand_coupling_ratio", [bi], [self.ratio(bi[1])],
                                               ["beta_i"], ["f"], opts),
            "hand_index_sliders_to_joints": ca.Function("hand_index_sliders_to_joints", [si], [bi_s],
                                                        ["s_i"], ["beta_i"], opts),
            "hand_index_joints_to_sliders": ca.Function(
                "hand_index_joints_to_sliders", [bi],
                [ca.vertcat(self.beta_to_slider("index_1", bi[0]), self.beta_to_slider("index_2", bi[1]))],
                ["beta_i"], ["s_i"], opts),
            "hand_thumb_sliders_to_joints": ca.Function("hand_thumb_sliders_to_joints", [st], [bt_s],
                                                        ["s_t"], ["beta_t"], opts),
            "hand_thumb_joints_to_sliders": ca.Function(
                "hand_thumb_joints_to_sliders", [bt],
                [ca.vertcat(self.beta_to_slider("thumb_1", bt[0]), self.beta_to_slider("thumb_2", bt[1]))],
                ["beta_t"], ["s_t"], opts),
            "hand_index_fk": ca.Function("hand_index_fk", [bi], [xi], ["beta_i"], ["x"], opts),
            "hand_index_jacobian": ca.Function("hand_index_jacobian", [bi], [Ji], ["beta_i"], ["J"], opts),
            "hand_index_fk_sliders": ca.Function("hand_index_fk_sliders", [si], [ca.substitute(xi, bi, bi_s)],
                                                 ["s_i"], ["x"], opts),
            "hand_index_jacobian_sliders": ca.Function("hand_index_jacobian_sliders", [si], [Ji_s],
                                                       ["s_i"], ["J"], opts),
            "hand_thumb_fk": ca.Function("hand_thumb_fk", [bt], [xt], ["beta_t"], ["x"], opts),
            "hand_thumb_jacobian": ca.Function("hand_thumb_jacobian", [bt], [Jt], ["beta_t"], ["J"], opts),
            "hand_thumb_fk_sliders": ca.Function("hand_thumb_fk_sliders", [st], [ca.substitute(xt, bt, bt_s)],
                                                 ["s_t"], ["x"], opts),
            "hand_thumb_jacobian_sliders": ca.Function("hand_thumb_jacobian_sliders", [st], [Jt_s],
                                                       ["s_t"], ["J"], opts),
            "hand_relative_pose": ca.Function("hand_relative_pose", [bi, bt], [xrel],
                                              ["beta_i", "beta_t"], ["x_rel"], opts),
            "hand_relative_jacobian": ca.Function("hand_relative_jacobian", [bi, bt], [Jrel],
                                                  ["beta_i", "beta_t"], ["J_rel"], opts),
            "hand_relative_position": ca.Function("hand_relative_position", [bi, bt],
                                                  [sh.relative_position(xi, xt)],
                                                  ["beta_i", "beta_t"], ["p_rel"], opts),
            "hand_relative_position_jacobian": ca.Function(
                "hand_relative_position_jacobian", [bi, bt], [sh.relative_position_jacobian(Jrel, xrel)],
                ["beta_i", "beta_t"], ["J_pos"], opts),
        }
        return F

    # -- numeric conveniences ----------------------------------------------------------
    def _call(self, name, *args):
        return np.array(self.functions[name](*[np.asarray(a, float) for a in args]))

    def index_fk(self, beta_i) -> np.ndarray:
        return self._call("hand_index_fk", beta_i).reshape(8)

    def index_jacobian(self, beta_i) -> np.ndarray:
        return self._call("hand_index_jacobian", beta_i)

    def thumb_fk(self, beta_t) -> np.ndarray:
        return self._call("hand_thumb_fk", beta_t).reshape(8)

    def thumb_jacobian(self, beta_t) -> np.ndarray:
        return self._call("hand_thumb_jacobian", beta_t)

    def sliders_to_joints(self, s_i, s_t):
        return (self._call("hand_index_sliders_to_joints", s_i).ravel(),
                self._call("hand_thumb_sliders_to_joints", s_t).ravel())

    def joints_to_sliders(self, beta_i, beta_t):
        return (self._call("hand_index_joints_to_sliders", beta_i).ravel(),
                self._call("hand_thumb_joints_to_sliders", beta_t).ravel())

    def slider_ranges(self) -> dict[str, tuple[float, float]]:
        return {k: t.slider_range for k, t in self.triangles.items()}

    def beta_ranges(self) -> dict[str, tuple[float, float]]:
        return {k: t.beta_range() for k, t in self.triangles.items()}


class HandArm:
    """The hand on Baxter's right wrist (Fig. 3.7): poses and Jacobians in Baxter's base frame.

    ``q = [q_r (arm, 7), β_i (2), β_t (2)]``; the hand frame Σ0 sits at
    ``x_arm(q_r) x_bh`` with ``x_bh`` the mount pose of ``ar10.yaml``.
    """

    def __init__(self, hand: Hand | None = None, arm: str | None = None):
        self.hand = hand or Hand()
        if arm is None:            # the hand file's mount: robot file and arm
            m = self.hand.params["mount"]
            if not (m["robot"] and m["arm"]):
                raise InputError("the hand file's mount names no robot and arm (mount.robot, mount.arm)")
            arm = models.load_robot(m["robot"]).spec.chain_name(m["arm"])
        self.arm = models.load(arm)
        m = self.hand.params["mount"]
        if m["parent_site"] != self.arm.table.tip:
            raise InputError(f"hand mount site {m['parent_site']!r} is not the tip of {arm}")
        self.x_bh = np.array(dq_from_rotation_translation(m["quaternion_wxyz"], m["position"])).ravel()
        self.n = self.arm.n + 4

    @cached_property
    def symbols(self) -> dict:
        T = self.arm.table
        qr = ca.SX.sym("q_r", T.n)
        bi, bt = ca.SX.sym("beta_i", 2), ca.SX.sym("beta_t", 2)
        k = self.arm.specialised_kinematics(qr)     # the arm's one pass, as its fk_jacobian
        x_arm, J_arm = k["x"], k["J"]
        x_h = dq_mul(x_arm, ca.DM(self.x_bh))
        xi = dq_mul(x_h, self.hand.index_fk_sym(bi))
        xt = dq_mul(x_h, self.hand.thumb_fk_sym(bt))
        Ji = sh.to_base_screws(x_h, self.hand.index_jacobian_sym(bi))
        Jt = sh.to_base_screws(x_h, self.hand.thumb_jacobian_sym(bt))
        return {"q": ca.vertcat(qr, bi, bt), "x_index": xi, "x_thumb": xt,
                "x_abs": absolute_pose(xi, xt),
                "J_abs": sh.hand_arm_absolute_jacobian(J_arm, Ji, Jt, xi, xt),
                "J_abs_fingers_as_printed": sh.hand_arm_absolute_jacobian(J_arm, Ji, Jt, xi, xt,
                                                                          fingers_as_printed=True),
                "J_abs_as_printed": sh.hand_arm_absolute_jacobian_as_printed(J_arm, Ji, Jt, xi, xt)}

    @cached_property
    def functions(self) -> dict[str, ca.Function]:
        s = self.symbols
        opts = {"cse": True}
        out = {}
        for key in ("x_index", "x_thumb", "x_abs", "J_abs", "J_abs_fingers_as_printed", "J_abs_as_printed"):
            name = f"hand_arm_{key}"
            out[name] = ca.Function(name, [s["q"]], [s[key]], ["q"], [key], opts)
        return out

    def __call__(self, name, q) -> np.ndarray:
        return np.array(self.functions[f"hand_arm_{name}"](np.asarray(q, float)))


def hand_functions(params: dict | None = None) -> list[tuple[str, ca.Function]]:
    """``(name, casadi.Function)`` for every hand function, for the code generator.

    >>> names = [n for n, _ in hand_functions()]
    >>> "hand_index_jacobian" in names and "hand_relative_jacobian" in names
    True
    """
    hand = Hand(params)
    return sorted(hand.functions.items()) + sorted(HandArm(hand).functions.items())


__all__ = ["Hand", "HandArm", "PARAMS_FILE", "Triangle", "geometry", "hand_functions", "load_params"]
