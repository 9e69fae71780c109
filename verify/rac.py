"""Chapter-4 identities (4.33)–(4.38) in exact arithmetic, and the closed loop (4.40) numerically.

The sympy side is independent of :mod:`screwdq.symbolic`: dual quaternions are pairs
of ``sympy.algebras.quaternion.Quaternion``, motions are screw motions
``x(t) = exp(θ(t)/2 ŝ) x0`` about lines with rational unit axes (A.38) with
θ(t), d(t) arbitrary functions, starting from rational unit DQs.  After
differentiation, ``cos(θ/2)``, ``sin(θ/2)`` become symbols C, S and each residual is
reduced modulo ``C² + S² − 1``: an exact zero, not a small number.

The numerical check integrates the ideal end-effector model ``ẋ_c = ½ ξ_c x_c``,
``ξ̇_c = a_cmd`` (4.39) along a cubic screw trajectory (4.42) and differentiates
the logged error twist: ``ω̇_e + λ_V ω_e + 2 λ_P ln x_e`` must vanish (4.40).
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import sympy as sp
from sympy.algebras.quaternion import Quaternion as Qn

from screwdq.errors import InputError
from screwdq.models import laws
from screwdq.models.control import rac_step_function
from screwdq.symbolic.dual_quaternion import IDENTITY, dq_conj, dq_mul, dq_normalize
from screwdq.symbolic.laws import dq_rac_acceleration, error_twist, error_twist_rate
from screwdq.symbolic.screw import dq_exp, dq_log, error_dq
from screwdq.symbolic.trajectory import cubic_profile, screw_setpoint

from .checks import Check
from .dynamics import PinocchioDynamics

# -- exact dual quaternions ------------------------------------------------------


class _DQ:
    def __init__(self, r, d):
        self.r, self.d = r, d

    def __mul__(self, o):
        return _DQ(self.r * o.r, self.r * o.d + self.d * o.r).map(sp.expand)

    def __add__(self, o):
        return _DQ(self.r + o.r, self.d + o.d)

    def __sub__(self, o):
        return _DQ(self.r - o.r, self.d - o.d)

    def scale(self, k):
        return _DQ(self.r * k, self.d * k)

    def conj(self):
        return _DQ(_qconj(self.r), _qconj(self.d))

    def map(self, f):
        return _DQ(_qmap(self.r, f), _qmap(self.d, f))

    def comps(self):
        return [self.r.a, self.r.b, self.r.c, self.r.d, self.d.a, self.d.b, self.d.c, self.d.d]


def _qconj(q):
    return Qn(q.a, -q.b, -q.c, -q.d)


def _qmap(q, f):
    return Qn(f(q.a), f(q.b), f(q.c), f(q.d))


def _pure(w, v):
    """Dual vector ``w + ε v`` as a pure DQ."""
    return _DQ(Qn(0, *w), Qn(0, *v))


def _vec(x):
    """The 6 vector components of a DQ (drops both scalars: the ``vec`` of (4.38))."""
    c = x.comps()
    return [c[1], c[2], c[3], c[5], c[6], c[7]]


class _Motion:
    """Symbols of one screw motion ``exp(θ(t)/2 ŝ)`` (A.38) and its time derivative rule.

    ``C, S = cos(θ/2), sin(θ/2)``; ``w, a = θ̇, θ̈``; ``d, v, j = d, ḋ, d̈`` (distance).
    """

    def __init__(self, tag, l, p):
        self.C, self.S, self.w, self.a, self.d, self.v, self.j = sp.symbols(
            f"C{tag} S{tag} w{tag} a{tag} d{tag} v{tag} j{tag}", real=True)
        self.l = sp.Matrix(l)
        self.m = sp.Matrix(p).cross(self.l)
        C, S, d = self.C, self.S, self.d
        self.x = _DQ(Qn(C, *(S * self.l)), Qn(-d / 2 * S, *(d / 2 * C * self.l + S * self.m)))

    def rates(self):
        """``{symbol: d symbol/dt}``."""
        return {self.C: -self.S * self.w / 2, self.S: self.C * self.w / 2, self.w: self.a,
                self.d: self.v, self.v: self.j, self.a: 0, self.j: 0}

    def twist(self):
        """Base-frame twist of the motion about its fixed line: ``θ̇ ŝ + ε ḋ l``."""
        return _pure(list(self.w * self.l), list(self.w * self.m + self.v * self.l))


def _ddt(e, rates):
    """Total time derivative of a polynomial in the motion symbols (chain rule)."""
    e = sp.sympify(e)
    return sp.expand(sum((sp.diff(e, s) * r for s, r in rates.items() if r != 0), sp.S.Zero))


def _unit_dq(r, t):
    r = Qn(*r)
    return _DQ(r, Qn(0, *t) * r * sp.Rational(1, 2))


def _is_zero(exprs, motions) -> bool:
    """True if every polynomial vanishes given ``C² + S² = 1`` for each motion."""
    for e in exprs:
        e = sp.expand(e)
        for mo in motions:
            if e == 0:
                break
            e = sp.expand(sp.rem(e, mo.S ** 2 + mo.C ** 2 - 1, mo.S))
        if e != 0:
            return False
    return True


def check_identities() -> tuple[list[Check], list[dict]]:
    """Exact checks of (4.32)–(4.38), a negative control, and a finding on the printed (4.33)."""
    R = sp.Rational
    md = _Motion("d", [R(2, 7), R(3, 7), R(6, 7)], [R(1, 2), R(-1, 3), R(1, 5)])
    mc = _Motion("c", [R(1, 3), R(2, 3), R(-2, 3)], [R(-1, 4), R(2, 5), R(1, 3)])
    rates = {**md.rates(), **mc.rates()}
    D = lambda x: x.map(lambda e: _ddt(e, rates))
    mot = (md, mc)
    x_d = md.x * _unit_dq([R(1, 2), R(1, 2), R(1, 2), R(1, 2)], [R(1, 10), R(-2, 10), R(3, 10)])
    x_c = mc.x * _unit_dq([R(2, 3), R(1, 3), R(2, 3), 0], [R(-1, 5), R(1, 7), R(2, 9)])
    w_d, w_c = md.twist(), mc.twist()
    half = R(1, 2)
    res = {}
    res["(4.33) ẋ = ½ ξ x (base-frame twist)"] = _is_zero((D(x_d) - (w_d * x_d).scale(half)).comps(), mot)
    printed_433 = _is_zero((D(x_d) - (x_d * w_d).scale(half)).comps(), mot)
    body = x_d.conj() * w_d * x_d
    res["(4.33) ẋ = ½ x ξ_body, ξ_body = x* ξ x"] = _is_zero((D(x_d) - (x_d * body).scale(half)).comps(), mot)
    res["(4.34) d(x*)/dt = −½ x* ξ"] = _is_zero((D(x_d.conj()) + (x_d.conj() * w_d).scale(half)).comps(), mot)
    x_e = x_d * x_c.conj()
    res["(4.32) ẋ_e = ẋ_d x_c* + x_d ẋ_c*"] = _is_zero(
        (D(x_e) - D(x_d) * x_c.conj() - x_d * D(x_c.conj())).comps(), mot)
    W = x_e.conj() * w_d * x_e                       # Ad_{x_e*} ξ_d
    w_e = W - w_c                                    # (4.36)
    res["(4.35)–(4.36) ẋ_e = ½ x_e ω_e, ω_e = Ad_{x_e*} ξ_d − ξ_c"] = _is_zero(
        (D(x_e) - (x_e * w_e).scale(half)).comps(), mot)
    res["(4.36) ω_e is a pure dual vector"] = _is_zero([w_e.r.a, w_e.d.a], mot)
    lhs = _vec(D(w_e))
    rhs = _vec(x_e.conj() * D(w_d) * x_e - D(w_c))
    cross_term = _vec(w_c * W)
    res["(4.37)–(4.38) ω̇_e = Ad_{x_e*} ξ̇_d − ξ̇_c + vec(ξ_c Ad_{x_e*} ξ_d)"] = _is_zero(
        [a - b - c for a, b, c in zip(lhs, rhs, cross_term)], mot)
    # negative control: the cross term with the wrong sign must not vanish
    wrong = _is_zero([a - b + c for a, b, c in zip(lhs, rhs, cross_term)], mot)
    checks = [Check(f"identity {k}", "symbolic", "sympy, exact (reduced mod cos² + sin² = 1)", 1,
                    0.0 if ok else float("inf"), 0.0) for k, ok in res.items()]
    checks.append(Check("identity check rejects (4.38) with the cross term's sign flipped", "symbolic",
                        "negative control", 1, 0.0 if not wrong else float("inf"), 0.0))
    findings = [{"erratum": "(4.33)", "status": "confirmed" if not printed_433 else "refuted",
                 "evidence": ("as printed, ẋ = ½ x ω̂ holds for the body-frame twist x* ω̂ x only; with the "
                              "base-frame twist used by (4.34)–(4.36) it is ẋ = ½ ω̂ x (both checked exactly)"
                              if not printed_433 else "ẋ = ½ x ω̂ held for the base-frame twist")}]
    return checks, findings


def check_law_matches_identities(samples: int = 20, seed: int = 0) -> Check:
    """Our CasADi (4.36), (4.38), (4.39) against the exact expressions above at random numeric points."""
    R = sp.Rational
    md = _Motion("d", [R(2, 7), R(3, 7), R(6, 7)], [R(1, 2), R(-1, 3), R(1, 5)])
    mc = _Motion("c", [R(1, 3), R(2, 3), R(-2, 3)], [R(-1, 4), R(2, 5), R(1, 3)])
    rates = {**md.rates(), **mc.rates()}
    D = lambda x: x.map(lambda e: _ddt(e, rates))
    x_d = md.x * _unit_dq([R(1, 2), R(1, 2), R(1, 2), R(1, 2)], [R(1, 10), R(-2, 10), R(3, 10)])
    x_c = mc.x * _unit_dq([R(2, 3), R(1, 3), R(2, 3), 0], [R(-1, 5), R(1, 7), R(2, 9)])
    w_d, w_c = md.twist(), mc.twist()
    x_e = x_d * x_c.conj()
    W = x_e.conj() * w_d * x_e
    w_e = W - w_c
    syms = [md.C, md.S, md.w, md.a, md.d, md.v, md.j, mc.C, mc.S, mc.w, mc.a, mc.d, mc.v, mc.j]
    vals = sp.lambdify(syms, [x_d.comps(), x_c.comps(), _vec(w_d), _vec(w_c), _vec(D(w_d)), _vec(D(w_c)),
                              _vec(w_e), _vec(D(w_e))], "numpy")
    rng = np.random.default_rng(seed)
    err = 0.0
    for _ in range(samples):
        th = rng.uniform(-3, 3, 2)
        other = rng.normal(size=(2, 5))
        args = []
        for k in range(2):
            args += [np.cos(th[k] / 2), np.sin(th[k] / 2), *other[k]]
        xd, xc, wd, wc, wdd, wcd, we, wed = (np.array(v, dtype=float) for v in vals(*args))
        xe = np.array(dq_mul(xd, dq_conj(xc))).ravel()
        err = max(err, float(np.max(np.abs(np.array(error_twist(xe, wd, wc)).ravel() - we))))
        err = max(err, float(np.max(np.abs(np.array(error_twist_rate(xe, wd, wdd, wc, wcd)).ravel() - wed))))
        # (4.38) with ξ̇_c = a_cmd of (4.39) gives (4.40): check with our law's output
        a = np.array(dq_rac_acceleration(xd, wd, wdd, xc, wc, 190.0, 6.0)).ravel()
        xs = np.array(error_dq(xd, xc)).ravel()
        lhs = np.array(error_twist_rate(xs, wd, wdd, wc, a)).ravel()
        pd = 2 * 190.0 * np.array(dq_log(xs)).ravel()
        res = lhs + 6.0 * np.array(error_twist(xs, wd, wc)).ravel() + pd
        err = max(err, float(np.max(np.abs(res))) / max(1.0, float(np.max(np.abs(pd)))))
    return Check("(4.36), (4.38), (4.39)→(4.40): our law vs the exact expressions", "symbolic",
                 "sympy expressions evaluated in float", samples, err, 1e-12)


# -- (4.40) on the ideal model ------------------------------------------------------


def check_closed_loop(lam_p: float = 190.0, lam_v: float = 6.0, duration: float = 3.0,
                      dt: float = 1e-3, law=None) -> Check:
    """Integrate ``ẋ_c = ½ ξ_c x_c``, ``ξ̇_c = a_cmd`` (4.39) from an initial error and test (4.40).

    The set-point is a cubic screw rotation (4.42) about a skew line with some
    translation, still moving when the run ends (the profile's end is a jump in
    ξ̇_d that RK4 and the differences should not straddle); RK4 with step ``dt``; ``ω̇_e`` by five-point differences of the logged
    ``ω_e``.  Max residual of ``ω̇_e + λ_V ω_e + 2 λ_P ln x_e`` relative to ``2 λ_P |ln x_e|``.
    ``law`` replaces :func:`~screwdq.symbolic.laws.dq_rac_acceleration` (negative controls).
    """
    tt = ca.SX.sym("t")
    x_c, xi_c = ca.SX.sym("x", 8), ca.SX.sym("xi", 6)
    line = ca.DM([0.0, 0.6, 0.8, 0.3, 0.4, -0.3])              # l ⊥ m, |l| = 1
    x0 = ca.DM([1, 0, 0, 0, 0, 0.2, -0.1, 0.3])
    sp_ = screw_setpoint(line, ca.DM(IDENTITY), x0, cubic_profile(np.pi / 2, 0.2, tt, 1.5 * duration))
    x_d, xi_d, xid_d = sp_[0:8], sp_[8:14], sp_[14:20]
    a = (law or dq_rac_acceleration)(x_d, xi_d, xid_d, x_c, xi_c, lam_p, lam_v)
    x_e = error_dq(x_d, x_c)
    f_rhs = ca.Function("rhs", [tt, x_c, xi_c], [0.5 * dq_mul(ca.vertcat(0, xi_c[0:3], 0, xi_c[3:6]), x_c), a])
    f_err = ca.Function("err", [tt, x_c, xi_c], [error_twist(x_e, xi_d, xi_c), 2 * dq_log(x_e)])
    # initial state: 0.3 rad and 5 cm off the set-point, moving
    x = np.array(dq_mul(dq_exp([0.1, -0.05, 0.1, 0.02, 0.01, -0.02]), x0)).ravel()
    xi = np.array([0.2, -0.1, 0.05, 0.0, 0.05, 0.02])
    steps = int(round(duration / dt))
    W, E, T = [], [], []
    for k in range(steps + 1):
        t = k * dt
        we, e = f_err(t, x, xi)
        W.append(np.array(we).ravel())
        E.append(np.array(e).ravel())
        T.append(t)
        if k == steps:
            break
        def f(tk, xk, xik):
            dx, dxi = f_rhs(tk, xk, xik)
            return np.array(dx).ravel(), np.array(dxi).ravel()
        k1 = f(t, x, xi)
        k2 = f(t + dt / 2, x + dt / 2 * k1[0], xi + dt / 2 * k1[1])
        k3 = f(t + dt / 2, x + dt / 2 * k2[0], xi + dt / 2 * k2[1])
        k4 = f(t + dt, x + dt * k3[0], xi + dt * k3[1])
        x = x + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        xi = xi + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        x = np.array(dq_normalize(x)).ravel()
    W, E = np.array(W), np.array(E)
    wdot = (W[:-4] - 8 * W[1:-3] + 8 * W[3:-1] - W[4:]) / (12 * dt)     # five-point, O(dt⁴)
    resid = wdot + lam_v * W[2:-2] + lam_p * E[2:-2]
    scale = np.max(np.abs(lam_p * E))
    rel = float(np.max(np.abs(resid)) / scale)
    final = float(np.max(np.abs(E[-1])))
    return Check("closed loop obeys (4.40) on the ideal model", "ideal EE", "RK4 + five-point differences",
                 len(T), rel, 1e-7, f"relative to max |2 λ_P ln x_e| = {scale:.3g}; dt = {dt:g}",
                 {"final_error": final, "initial_error": float(np.max(np.abs(E[0])))})


def check_rac(models=()) -> tuple[list[Check], list[dict]]:
    """Every chapter-4 law check: exact identities, our law vs them, the closed loop (4.40) on the
    ideal model, and (for each chain model given, n ≥ 6) both control steps on Pinocchio's arm."""
    checks, findings = check_identities()
    checks.append(check_law_matches_identities())
    checks.append(check_closed_loop())
    for m in models:
        checks.append(check_closed_loop_robot(m, "dq"))
        good, finding = check_e3(m, duration=1.0)
        checks.append(good)
        findings.append(finding)
    return checks, findings


def check_closed_loop_robot(model, controller: str = "dq", duration: float = 1.0, dt: float = 1e-3,
                            seed: int = 0, as_printed: bool = False) -> Check:
    """The whole step — law, (4.6) with J̇ (4.41), (4.7) with our H, C q̇ + G — on Pinocchio's arm.

    Plant: Pinocchio's ``aba`` on the reduced model (independent of our dynamics),
    RK4 at ``dt``.  With μ → 0 and the posture term in the null space the task error
    must obey ``ẇ_e + Λ_V w_e + Λ_P e = 0``, the law's designed error dynamics
    (:attr:`screwdq.models.laws.Law.error_dynamics`: (4.40) for the DQ law, the two PD
    loops of (4.44)–(4.45) for the conventional one).  Residual relative to ``|Λ_P e|``.
    ``as_printed=True`` runs the law as printed where it differs (E3).
    """
    if model.n < 6:
        raise InputError(f"{model.name}: the closed-loop check needs n ≥ 6 joints for a 6-D task, got {model.n}")
    law = laws.get("rac", controller)
    if law.error_dynamics is None:
        raise InputError(f"rac law {controller!r} declares no closed-loop error dynamics to check")
    step = rac_step_function(model, controller, as_printed=as_printed)
    ref = PinocchioDynamics(model.table)
    gains = law.gains._replace(mu=1e-8)                        # μ → 0: exact inverse on the task
    n = model.n
    rng = np.random.default_rng(seed)
    # a well-conditioned start (μ → 0 is exact only away from singularities): the best of 100
    lo, hi = np.maximum(model.lower, -np.pi), np.minimum(model.upper, np.pi)   # continuous joints: one turn
    cands = [rng.uniform(lo, hi) * 0.7 for _ in range(100)]
    q = max(cands, key=lambda c: np.linalg.svd(model.jacobian(c), compute_uv=False)[-1])
    q_rest = q.copy()
    dq = rng.normal(size=n) * 0.1
    x0 = np.array(model.fk(q)).ravel()
    tt = ca.SX.sym("t")
    line = ca.DM([0.0, 0.0, 1.0, 0.1, -0.2, 0.0])              # vertical line near the arm
    off = dq_exp([0.02, -0.01, 0.03, 0.01, 0.005, -0.004])      # initial error: ~0.07 rad, ~2 cm
    sp_ = screw_setpoint(line, ca.DM(IDENTITY), dq_mul(off, x0),
                         cubic_profile(0.5, 0.05, tt, 2 * duration))   # still moving at the end
    f_sp = ca.Function("sp", [tt], [sp_])

    def accel(t, q, dq):
        s = np.array(f_sp(t)).ravel()
        tau, _, _, e, w_e = step(q, dq, s[0:8], s[8:14], s[14:20], gains, q_rest)
        qp, vp = ref._q(q), ref._v(dq)
        a = pin.aba(ref.model, ref.data, qp, vp, ref._v(np.array(tau).ravel()))[ref.cols]
        return a, np.array(e).ravel(), np.array(w_e).ravel()

    steps = int(round(duration / dt))
    E, W = [], []
    for k in range(steps + 1):
        t = k * dt
        a1, e, w = accel(t, q, dq)
        E.append(e)
        W.append(w)
        if k == steps:
            break
        a2, _, _ = accel(t + dt / 2, q + dt / 2 * dq, dq + dt / 2 * a1)
        a3, _, _ = accel(t + dt / 2, q + dt / 2 * (dq + dt / 2 * a1), dq + dt / 2 * a2)
        a4, _, _ = accel(t + dt, q + dt * (dq + dt / 2 * a2), dq + dt * a3)
        q = q + dt * (dq + dt / 6 * (a1 + a2 + a3))
        dq = dq + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    E, W = np.array(E), np.array(W)
    lp, lv = law.error_dynamics(gains)
    wdot = (W[:-4] - 8 * W[1:-3] + 8 * W[3:-1] - W[4:]) / (12 * dt)
    resid = wdot + lv * W[2:-2] + lp * E[2:-2]
    scale = float(np.max(np.abs(lp * E)))
    return Check(f"closed loop of rac_{controller}_step on Pinocchio's arm", model.name,
                 "pinocchio aba plant, RK4 + five-point differences", steps + 1,
                 float(np.max(np.abs(resid))) / scale, 1e-6,
                 f"residual of ẇ_e + Λ_V w_e + Λ_P e relative to max |Λ_P e| = {scale:.3g}; dt = {dt:g}",
                 {"initial_error": float(np.max(np.abs(E[0]))), "final_error": float(np.max(np.abs(E[-1])))})


def check_e3(model, duration: float = 0.5) -> tuple[Check, dict]:
    """Erratum E3: (4.45) as printed (ω_d for ω̇_d) breaks the designed orientation loop; with ω̇_d it holds."""
    good = check_closed_loop_robot(model, "conventional", duration)
    bad = check_closed_loop_robot(model, "conventional", duration, as_printed=True)
    finding = {"erratum": "E3", "model": model.name,
               "status": "confirmed" if (good.passed and not bad.passed) else "not confirmed",
               "evidence": (f"closed-loop residual of the conventional step on Pinocchio's arm: "
                            f"{good.max_error:.1e} with ω̇_d, {bad.max_error:.1e} with the printed ω_d "
                            f"(relative to |Λ_P e|)")}
    return good, finding
