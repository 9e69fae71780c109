"""Fuzzing the generated C against the CasADi evaluation of the same Functions (issue 10).

For every function of every code-generation target (``screwdq.codegen.TARGETS``,
read from each library's manifest) this feeds random and adversarial inputs —
joint angles at and within 1e-15…1e-6 of 0, ±π, 2π and 1e3·2π, joint angles on
the quarter-turn grid (their sums give identity and half-turn poses), subnormals,
±1e6, desired poses equal to / a half turn from the current one (identity and
half-turn screw errors), exact and near half turns of the relative pose — to the
generated C through its ``<prefix>_<fn>_eval`` wrapper and to the CasADi Function
the C was generated from, and checks

* status 0 and every output finite for finite input (never NaN);
* the C equals CasADi within ``atol + rtol |ref|``, ``atol`` scaled by the input
  magnitude (large angles lose ``|q| eps`` in sin/cos);
* an input outside its declared domain (the manifest's ``input_checks``: a zero or
  non-unit set-point line or pose, a zero DQ into a control law), the random ones and
  :func:`domain_cases` built for it: status 1 and the outputs untouched;
* NaN/±Inf in any input entry: status 1 and the outputs untouched (the documented
  behaviour of the wrappers, ``generated/*/<prefix>.h``).

Findings (issue 10; fixed in the symbolic layer, the C regenerated): ``dq_log`` took
``2/s_p`` with a subnormal ``s_p`` (NaN for a degenerate primary part: every CTS power
and screw error), the exact absolute Jacobian divided ``0/0`` for a degenerate reference
quaternion, and the screw-task set-points divided by ``t_f`` (NaN at ``t_f = 0``, overflow
of ``1/t_f³`` for ``t_f ≲ 1e-103``).  The C agrees with CasADi bit for bit on every
case (same operations, same libm).  Hand functions are fuzzed inside the model's slider
range: outside it (3.1)/(3.2) have no real solution and the C reports status 2.

``fuzz_target(name, n_random, seed)`` returns a :class:`FuzzReport`; the tests
(``tests/test_fuzz_generated.py``) run a bounded fuzz by default and a long one with
``-m slow`` (or ``SCREWDQ_FUZZ_N``).
"""
from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from screwdq import codegen, models
from screwdq.codegen import _EXTRA  # registered extra functions (register_functions)
from screwdq.codegen import Entry
from screwdq.codegen.clib import load_target_library
from screwdq.models.ar10 import Hand

TWO_PI = 2 * math.pi
#: Angle bases and offsets of the adversarial set.
ANGLE_BASES = (0.0, math.pi, -math.pi, TWO_PI, -TWO_PI, 1e3 * TWO_PI, -1e3 * TWO_PI, math.pi / 2)
OFFSETS = (0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6, -1e-6)
SPECIAL = (5e-324, -5e-324, 1e-310, -1e-310, 1e6, -1e6)
SENTINEL = 12345.678
EPS = np.finfo(float).eps


# -- the functions -----------------------------------------------------------------
def target_functions(name: str) -> dict[str, ca.Function]:
    """``{function name: casadi.Function}`` of a target, the same graphs the C is emitted from."""
    entries = list(codegen.TARGETS[name].build()[0])
    for factory in _EXTRA.get(name, []):
        entries += list(factory())
    return {Entry.of(e).name: Entry.of(e).function for e in entries}


def raw_call(lib, name: str, inputs) -> tuple[int, list[np.ndarray]]:
    """Call ``<prefix>_<name>_eval`` without raising: ``(status, outputs)``.

    Outputs are prefilled with :data:`SENTINEL` so "untouched" can be checked.
    """
    f, rec = lib._get(name)
    ins = [np.ascontiguousarray(np.asarray(a, dtype=float).reshape(-1, order="F")) for a in inputs]
    for a, spec in zip(ins, rec["inputs"]):
        assert a.size == spec["shape"][0] * spec["shape"][1], (name, spec["name"])
    outs = [np.full(s["shape"][0] * s["shape"][1], SENTINEL) for s in rec["outputs"]]
    ptr = ctypes.POINTER(ctypes.c_double)
    status = f(*[x.ctypes.data_as(ptr) for x in ins + outs])
    return int(status), outs


def casadi_eval_many(f: ca.Function, cases: list[list[np.ndarray]]) -> list[list[np.ndarray]]:
    """Evaluate ``f`` on many input tuples at once (``Function.map``); outputs flattened (F order)."""
    if not cases:
        return []
    N = len(cases)
    fm = f.map(N)
    args = []
    for i in range(f.n_in()):
        r, c = f.size1_in(i), f.size2_in(i)
        args.append(np.hstack([np.asarray(cs[i], dtype=float).reshape(r, c, order="F") for cs in cases]))
    res = fm(*args)
    if f.n_out() == 1:
        res = [res]
    outs = []
    for k in range(N):
        row = []
        for j in range(f.n_out()):
            r, c = f.size1_out(j), f.size2_out(j)
            block = np.array(res[j])[:, k * c:(k + 1) * c]
            row.append(block.reshape(-1, order="F"))
        outs.append(row)
    return outs


# -- inputs ------------------------------------------------------------------------
def _unit_quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _qconj(a):
    return np.array([a[0], -a[1], -a[2], -a[3]])


def pose(r, t):
    """Unit DQ ``r + ε ½ t r`` (numpy, independent of the symbolic layer)."""
    return np.concatenate([r, 0.5 * _qmul(np.concatenate([[0.0], t]), r)])


def dq_mul_np(a, b):
    return np.concatenate([_qmul(a[:4], b[:4]), _qmul(a[:4], b[4:]) + _qmul(a[4:], b[:4])])


def dq_conj_np(a):
    return np.concatenate([_qconj(a[:4]), _qconj(a[4:])])


def rot(angle, axis):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])


def random_pose(rng, scale=1.0):
    return pose(_unit_quat(rng), rng.normal(scale=scale, size=3))


def adversarial_poses(rng) -> list[np.ndarray]:
    """Unit DQs at the branch points of ln/screw parameters, plus a few non-unit ones."""
    out = [pose(np.array([1.0, 0, 0, 0]), np.zeros(3)),          # identity
           -pose(np.array([1.0, 0, 0, 0]), np.zeros(3)),         # −identity (s_p = −1)
           pose(np.array([1.0, 0, 0, 0]), np.array([0.3, -0.2, 0.1])),  # pure translation
           pose(np.array([0.0, 0, 0, 1]), np.zeros(3)),          # exact half turn about z
           pose(np.array([0.0, 1, 0, 0]), np.array([0.1, 0.2, 0.3])),
           pose(rot(math.pi, [1, 1, 1]), np.array([0.0, 0.5, 0]))]
    for off in OFFSETS[1:]:
        ax = rng.normal(size=3)
        out.append(pose(rot(off, ax), rng.normal(size=3)))                 # near identity
        out.append(pose(rot(math.pi + off, ax), rng.normal(size=3)))       # near half turn
        out.append(pose(rot(TWO_PI + off, ax), rng.normal(size=3)))        # near −identity
    out += [np.zeros(8), np.full(8, 1e6), np.full(8, 5e-324), rng.normal(size=8)]  # not unit
    return out


def angle_vectors(rng, n: int, k: int) -> list[np.ndarray]:
    """``k`` adversarial joint-angle vectors of length ``n``."""
    out = [np.zeros(n), np.full(n, math.pi), np.full(n, -math.pi), np.full(n, TWO_PI),
           np.full(n, 1e3 * TWO_PI), np.full(n, 1e6), np.full(n, -1e6), np.full(n, 5e-324),
           np.full(n, 1e-310)]
    for b in ANGLE_BASES:
        for o in OFFSETS:
            out.append(np.full(n, b + o))
    # the fixed set in a random order after the first few, so that a short run (k small)
    # still reaches every base and offset across the functions of a target
    head, tail = out[:3], out[3:]
    out = head + [tail[j] for j in rng.permutation(len(tail))]
    while len(out) < k:
        kind = rng.integers(5)
        if kind == 0:    # every entry near a base, mixed bases
            v = rng.choice(ANGLE_BASES, n) + rng.choice(OFFSETS, n)
        elif kind == 1:  # quarter-turn grid: sums give identity / half turns
            v = rng.integers(-4, 5, n) * (math.pi / 2) + rng.choice(OFFSETS, n) * (rng.random(n) < 0.5)
        elif kind == 2:  # alternating a, −a (cancelling rotations on parallel axes)
            a = rng.choice(ANGLE_BASES) + rng.normal() * rng.choice([0, 1])
            v = np.array([a if i % 2 == 0 else -a for i in range(n)])
        elif kind == 3:  # specials mixed with ordinary angles
            v = rng.uniform(-math.pi, math.pi, n)
            mask = rng.random(n) < 0.4
            v[mask] = rng.choice(SPECIAL, mask.sum())
        else:            # ordinary random, wide range
            v = rng.uniform(-4 * math.pi, 4 * math.pi, n)
        out.append(np.asarray(v, float))
    return out


def random_vectors(rng, n: int, k: int, scale=1.0) -> list[np.ndarray]:
    out = [np.zeros(n), np.full(n, 1e6), np.full(n, -1e6), np.full(n, 5e-324)]
    while len(out) < k:
        out.append(rng.normal(scale=scale, size=n) * 10.0 ** rng.integers(-3, 2))
    return out


@dataclass
class Context:
    """What the input generators know about a target (model screws, poses for set-points)."""

    name: str
    rng: np.random.Generator
    S: np.ndarray | None = None        # model screws 6×n (chain targets)
    x0: np.ndarray | None = None       # model home pose
    dual: object = None                # DualArmModel of a dual-arm target
    hand_ranges: dict = field(default_factory=dict)


def make_context(name: str, rng, functions=None) -> Context:
    """``functions``: the target's function names (default its library manifest's); a target
    with hand functions (``hand_*``) gets the hand's input ranges."""
    ctx = Context(name, rng)
    if functions is None:
        functions = [f["function"] for f in load_target_library(name).manifest["functions"]]
    if name in models.BUILTIN:
        m = models.load(name)
        ctx.S = np.array(m.table.screws, dtype=float)
        ctx.x0 = np.array(m.table.home, dtype=float).reshape(-1)
    if name in models.BUILTIN_DUAL:
        ctx.dual = models.load_dual(name)
    if any(str(f).startswith("hand_") for f in functions):
        ctx.hand_ranges = hand_domain()
    return ctx


def hand_domain() -> dict[str, list[tuple[float, float]]]:
    """Per-entry ranges of the hand inputs: the model's slider ranges and the joint ranges
    they give (models/ar10/ar10.yaml).  Outside them (3.1)/(3.2) have no real solution
    (the triangle or the four-bar cannot close): documented in symbolic/hand.py."""
    h = Hand()
    br, sr = h.beta_ranges(), h.slider_ranges()
    phi0 = float(h.four_bar["phi0"])
    i2 = br["index_2"]
    return {"beta_i": [br["index_1"], br["index_2"]], "beta_t": [br["thumb_1"], br["thumb_2"]],
            "s_i": [sr["index_1"], sr["index_2"]], "s_t": [sr["thumb_1"], sr["thumb_2"]],
            "phi": [(phi0 + i2[0], phi0 + i2[1])]}


def _in_range(rng, ranges, i):
    """A vector inside per-entry ranges: the ends, within 1e-15…1e-6 of them, or uniform."""
    out = []
    for lo, hi in ranges:
        kind = (i + rng.integers(3)) % 4
        off = abs(float(rng.choice(OFFSETS))) * max(1.0, abs(lo), abs(hi))
        out.append(lo + off if kind == 0 else hi - off if kind == 1 else
                   float(rng.choice([lo, hi])) if kind == 2 else rng.uniform(lo, hi))
    return np.array(out)


def _screws(ctx: Context, n: int) -> list[np.ndarray]:
    rng = ctx.rng
    out = []
    if ctx.S is not None and ctx.S.shape == (6, n):
        out.append(ctx.S)
    for scale in (1.0, 1e3):
        S = np.zeros((6, n))
        for j in range(n):
            l = rng.normal(size=3)
            l /= np.linalg.norm(l)
            S[:3, j] = l
            S[3:, j] = np.cross(rng.normal(scale=scale, size=3), l)
        out.append(S)
    S = np.zeros((6, n))
    S[2, :] = 1.0          # all axes parallel (z) through the origin: sums of angles matter
    out.append(S)
    return out


def cases_for(ctx: Context, rec: dict, f: ca.Function, k: int) -> list[tuple[str, list[np.ndarray]]]:
    """``k`` (or a few more) labelled input tuples for one manifest function record."""
    rng = ctx.rng
    ins = rec["inputs"]
    names = [a["name"] for a in ins]
    shapes = [tuple(a["shape"]) for a in ins]
    poses = adversarial_poses(rng)
    cases: list[tuple[str, list[np.ndarray]]] = []
    angles = {}
    for nm, (r, c) in zip(names, shapes):
        size = r * c
        if nm in ("q", "q_rest", "beta_i", "beta_t", "phi"):
            angles[nm] = angle_vectors(rng, size, k)
        elif nm in ("s_i", "s_t"):
            angles[nm] = random_vectors(rng, size, k, scale=0.02)
    hr = ctx.hand_ranges
    for i in range(k):
        tup, label = [], []
        for nm, (r, c) in zip(names, shapes):
            size = r * c
            if nm in hr:
                v = _in_range(rng, hr[nm], i)
            elif hr and nm == "q" and size == 11:   # hand on the arm: q = [q_arm(7), β_i, β_t]
                v = np.concatenate([angles[nm][i % len(angles[nm])][:7], _in_range(rng, hr["beta_i"], i),
                                    _in_range(rng, hr["beta_t"], i + 1)])
            elif nm in angles:
                v = angles[nm][i % len(angles[nm])]
            elif nm in ("dq", "ddq"):
                v = random_vectors(rng, size, 5)[i % 5] if i < 20 else rng.normal(size=size) * 10.0 ** rng.integers(-3, 3)
            elif nm in ("S", "screws"):    # joint screws (chains; the planner's virtual mechanism)
                sc = _screws(ctx, c)
                v = sc[i % len(sc)] if i % 3 else rng.normal(size=(r, c))
            elif size == 8:   # a pose (x0, sticks, set-points, frame)
                if nm == "x0" and ctx.x0 is not None and i % 2 == 0:
                    v = ctx.x0
                else:
                    v = poses[rng.integers(len(poses))] if rng.random() < 0.6 else random_pose(rng)
            elif size == 4 and nm.startswith("r_"):   # a rotation quaternion
                v = poses[rng.integers(len(poses))][:4] if rng.random() < 0.6 else _unit_quat(rng)
            elif nm in ("gains", "lam"):
                v = rng.uniform(0, 300, size) if i % 5 else np.full(size, 250.0)
            elif nm in ("line", "abs_line"):
                l = rng.normal(size=3)
                l /= np.linalg.norm(l)
                v = np.concatenate([l, np.cross(rng.normal(size=3), l)])
            elif nm in ("theta_f",):
                v = np.array([rng.choice([0.0, math.pi, TWO_PI, 1e3 * TWO_PI, 1e-15, rng.normal() * 3])])
            elif nm == "d_f":
                v = np.array([rng.choice([0.0, 1e-15, 0.2, -1e3, rng.normal()])])
            elif nm == "t_f":
                v = np.array([rng.choice([1e-3, 1.5, 8.0, 1e3, 0.0, -1.0, 5e-324, 1e-300, 1e-100])])
            elif nm == "t":
                v = None  # after t_f
            else:
                v = rng.normal(size=size)
            if v is not None and np.size(v) != size:   # a name used with another shape
                v = rng.normal(size=size)
            tup.append(None if v is None else np.asarray(v, float).reshape(-1, order="F"))
            label.append(nm)
        if "t" in names:
            tf = float(tup[names.index("t_f")][0]) if "t_f" in names else 1.0
            tup[names.index("t")] = np.array([rng.choice([0.0, tf, tf / 2, -1.0, 2 * tf, tf * (1 - 1e-15),
                                                         rng.uniform(0, max(tf, 0.0))])])
        cases.append((f"random#{i}", tup))
    cases += _structured_cases(ctx, names, shapes, f)
    return cases


def _structured_cases(ctx: Context, names, shapes, f):
    """Set-points at / a half turn from the current pose; relative pose an exact half turn."""
    out = []
    d = ctx.dual
    if d is None or names[:3] != ["q", "stick_r", "stick_t"]:
        return out
    rng = ctx.rng
    fns = d.functions
    ident = pose(np.array([1.0, 0, 0, 0]), np.zeros(3))
    for i in range(12):
        q = angle_vectors(rng, d.n, 40)[rng.integers(40)] if i % 2 else rng.uniform(-3, 3, d.n)
        q_r, q_t = q[:d.n_ref], q[d.n_ref:]
        x_r_ee = np.array(d.ref.functions["fk"](q_r)).reshape(-1)
        x_t_ee = np.array(d.tool.functions["fk"](q_t)).reshape(-1)
        stick_r = ident if i % 3 == 0 else random_pose(rng, 0.1)
        x_r = dq_mul_np(x_r_ee, stick_r)
        # stick_t so that the relative pose is the identity, an exact or a near half turn.
        H = [ident, pose(rot(math.pi, rng.normal(size=3)), rng.normal(size=3) * 0.1),
             pose(rot(math.pi - 1e-12, [0, 0, 1]), np.zeros(3)), pose(rot(math.pi + 1e-9, [1, 0, 0]), np.zeros(3)),
             pose(np.array([0.0, 0, 1, 0]), np.zeros(3))][i % 5]
        stick_t = dq_mul_np(dq_mul_np(dq_conj_np(x_t_ee), x_r), H)
        base = [q, stick_r, stick_t]
        if len(names) == 3:
            out.append((f"relative-pose#{i}", base))
            continue
        if names[3:5] == ["x_abs_d", "x_rel_d"]:
            cur = [np.array(fns[k](q, stick_r, stick_t)).reshape(-1) for k in ("absolute_pose", "relative_pose")]
            for j, (label, E) in enumerate((("identity-error", ident),
                                            ("half-turn-error", pose(rot(math.pi, rng.normal(size=3)), np.zeros(3))),
                                            ("half-turn-error-z", pose(np.array([0.0, 0, 0, 1]), rng.normal(size=3))),
                                            ("tiny-error", pose(rot(1e-13, rng.normal(size=3)), rng.normal(size=3) * 1e-13)))):
                xd = [dq_mul_np(E, c) for c in cur]
                gains = np.array([250.0, 250, 1.0, 1.0])
                out.append((f"{label}#{i}", base + xd + [gains]))
    return out


# -- input domains (manifest ``input_checks``) ---------------------------------------------
def check_holds(chk: dict, value) -> bool:
    """One manifest input check on numbers, written with numpy norms (not the emitted loop)."""
    v = np.asarray(value, dtype=float).reshape(-1, order="F")[chk["start"]:chk["start"] + chk["width"]]
    tol = chk["tol"]
    with np.errstate(over="ignore", invalid="ignore"):
        if chk["kind"] == "nonzero":
            return bool(np.linalg.norm(v) >= tol)
        h = len(v) // 2
        a, b = v[:h], v[h:]
        return bool(abs(np.linalg.norm(a) ** 2 - 1) <= tol
                    and abs(float(a @ b)) <= tol * max(1.0, float(np.linalg.norm(b))))


def in_domain(rec: dict, inputs) -> bool:
    """Whether every input check of a manifest function record holds for ``inputs``."""
    names = [a["name"] for a in rec["inputs"]]
    return all(check_holds(c, inputs[names.index(c["input"])]) for c in rec.get("input_checks", ()))


def domain_cases(rec: dict, cases) -> list[tuple[str, list[np.ndarray]]]:
    """Inputs just inside and clearly outside each declared domain, from the first valid case:
    zero, doubled, a dual part with a component along the primary (``l·m ≠ 0``, ``r·d ≠ 0``),
    and the input rescaled by 1 ± 1e-9 (still inside: status 0)."""
    checks = rec.get("input_checks", ())
    base = next((c for _, c in cases if in_domain(rec, c)), None)
    if not checks or base is None:
        return []
    names = [a["name"] for a in rec["inputs"]]
    out = []
    for chk in checks:
        i = names.index(chk["input"])
        lo, hi = chk["start"], chk["start"] + chk["width"]
        variants = {"zero": lambda v: v * 0.0, "doubled": lambda v: v * 2.0,
                    "tiny": lambda v: v * 1e-9, "inside": lambda v: v * (1 + 1e-9)}
        if chk["kind"] != "nonzero":
            h = chk["width"] // 2
            variants["not-orthogonal"] = lambda v: np.concatenate([v[:h], v[h:] + 0.5 * v[:h]])
        for label, fn in variants.items():
            inputs = [np.array(a, float) for a in base]
            v = inputs[i].copy()
            v[lo:hi] = fn(v[lo:hi])
            inputs[i] = v
            out.append((f"domain-{chk['input']}-{label}", inputs))
    return out


# -- checks ------------------------------------------------------------------------
@dataclass
class FuzzReport:
    target: str
    cases: int = 0
    functions: int = 0
    nan_checks: int = 0
    domain_checks: int = 0
    failures: list = field(default_factory=list)
    max_rel_err: dict = field(default_factory=dict)

    def fail(self, fn, label, what, inputs):
        if len(self.failures) < 200:
            self.failures.append({"function": fn, "case": label, "problem": what,
                                  "inputs": [np.asarray(a).tolist() for a in inputs]})

    def summary(self) -> str:
        lines = [f"{self.target}: {self.functions} functions, {self.cases} cases, {self.nan_checks} "
                 f"non-finite-input checks, {self.domain_checks} out-of-domain inputs, "
                 f"{len(self.failures)} failures"]
        for fl in self.failures[:10]:
            lines.append(f"  {fl['function']} [{fl['case']}]: {fl['problem']}")
        return "\n".join(lines)


def tolerance(inputs, ref) -> tuple[float, float]:
    """``(atol, rtol)`` for comparing the C to CasADi: angles of size |q| cost |q| eps in sin/cos."""
    mag = max([1.0] + [float(np.max(np.abs(a))) for a in inputs if np.size(a)])
    rmag = max(1.0, float(np.max(np.abs(ref)))) if np.size(ref) else 1.0
    return 1e-12 * rmag + 64 * EPS * mag * rmag, 1e-9


def fuzz_target(name: str, n_random: int = 60, seed: int = 0, nan_checks: bool = True,
                functions=None) -> FuzzReport:
    """Fuzz every function of one target; ``n_random`` random cases each, plus the structured ones."""
    rng = np.random.default_rng(seed)
    lib = load_target_library(name)
    fns = target_functions(name)
    ctx = make_context(name, rng, list(fns))
    rep = FuzzReport(name)
    for rec in lib.manifest["functions"]:
        fn = rec["function"]
        if functions is not None and fn not in functions:
            continue
        if fn not in fns:
            rep.fail(fn, "-", "in the manifest but not in the target's build()", [])
            continue
        f = fns[fn]
        rep.functions += 1
        cases = cases_for(ctx, rec, f, n_random)
        cases += domain_cases(rec, cases)
        refs = casadi_eval_many(f, [c for _, c in cases])
        worst = 0.0
        for (label, inputs), ref in zip(cases, refs):
            rep.cases += 1
            status, outs = raw_call(lib, fn, inputs)
            if not in_domain(rec, inputs):   # an input outside the declared domain: status 1, untouched
                rep.domain_checks += 1
                if status != 1:
                    rep.fail(fn, label, f"status {status} for an input outside the domain "
                                        f"(input_checks), expected 1", inputs)
                elif not all(np.all(o == SENTINEL) for o in outs):
                    rep.fail(fn, label, "outputs written despite status 1 (input domain)", inputs)
                continue
            if status != 0:
                bad = [rec["outputs"][j]["name"] for j, o in enumerate(outs) if not np.all(np.isfinite(o))]
                rep.fail(fn, label, f"status {status} for finite input (non-finite: {bad})", inputs)
                continue
            for j, (o, r) in enumerate(zip(outs, ref)):
                if not np.all(np.isfinite(r)):
                    rep.fail(fn, label, f"CasADi output {rec['outputs'][j]['name']} not finite", inputs)
                    continue
                atol, rtol = tolerance(inputs, r)
                err = np.abs(o - r)
                if np.any(err > atol + rtol * np.abs(r)):
                    k = int(np.argmax(err - rtol * np.abs(r)))
                    rep.fail(fn, label, f"output {rec['outputs'][j]['name']}[{k}]: C {o[k]!r} vs CasADi "
                                        f"{r[k]!r} (atol {atol:.3g})", inputs)
                worst = max(worst, float(np.max(err / (atol + rtol * np.abs(r)))))
        rep.max_rel_err[fn] = worst
        if nan_checks:
            _nan_checks(rep, lib, rec, cases[0][1] if cases else None, rng)
    return rep


def _nan_checks(rep: FuzzReport, lib, rec, good, rng):
    """NaN / ±Inf in each input (first, last and a random entry): status 1, outputs untouched."""
    fn = rec["function"]
    for i, spec in enumerate(rec["inputs"]):
        size = spec["shape"][0] * spec["shape"][1]
        for bad in (math.nan, math.inf, -math.inf):
            for pos in sorted({0, size - 1, int(rng.integers(size))}):
                inputs = [np.array(a, float) for a in good]
                inputs[i] = inputs[i].copy()
                inputs[i][pos] = bad
                status, outs = raw_call(lib, fn, inputs)
                rep.nan_checks += 1
                if status != 1:
                    rep.fail(fn, f"{spec['name']}[{pos}]={bad}", f"status {status}, expected 1", inputs)
                elif not all(np.all(o == SENTINEL) for o in outs):
                    rep.fail(fn, f"{spec['name']}[{pos}]={bad}", "outputs written despite status 1", inputs)
