"""The thesis' claims of chapters 2–5 (and its cost table, Table 2.1), each with a verdict
computed from one run's data: the verification checks and findings, the operation counts and
the experiments' metrics.

:func:`thesis_claims` returns one :class:`Claim` per claim: the thesis' figure, ours, a
verdict — *reproduced*, *not reproduced* (no clear effect, or a different size), *contradicted*
(the opposite holds, or the printed formula is wrong), *not checked* (its data is missing from
this run, e.g. a duration ``--quick`` skips) — and a one-line reason naming the numbers.
Thresholds are stated with each claim; :data:`ERRATA` lists the thesis' errata E1–E14 as this
project states them (``docs/errata.md`` says the same at length).
"""
from __future__ import annotations

import math
from typing import NamedTuple

from screwdq.codegen.ops import thesis_fk, thesis_jacobian

#: The thesis' errata, one line each (``docs/errata.md`` has the details; the report marks
#: each confirmed or refuted with the run's evidence).
ERRATA = {
    "E1": "Table 2.4 prints the same EE position for both arms",
    "E2": "factor two in ln between (A.73) and (4.39)",
    "E3": "(4.45) uses ω_d where ω̇_d is meant",
    "E4": "(3.15)/(3.16) cross-term signs; arm block should be [L_r; M_r]",
    "E5": "Algorithm 1 lines 9, 10, 12 use total instead of current displacement",
    "E6": "(2.28)/(2.33) mean angular velocity is exact only for a fixed relative axis",
    "E7": "θ = 2 arccos(s) loses precision near θ = 0",
    "E8": "Table 2.3 axes rounded (norms off by ~1e-6)",
    "E9": "absolute pose: the thesis' tip mid-point is DQ Robotics' x2 (x2* x1)^½ (decoupled log) when the "
          "relative scalar is ≥ 0 (else its pow turns the long way); the screw mid-point is a third convention",
    "E10": "(2.14) lists velocity before angular velocity",
    "E11": "(2.35) lives in the base frame; the relative error must be rotated",
    "E12": "λ = 250 at 100 Hz: a pure integrator is unstable for λΔt > 2",
    "E13": "§A.5.2 says 2 trigonometric operations where Table 2.1 says 2n",
    "E14": "§5.3.1 BOC had the absolute pose 10 cm off the foam centre",
}

VERDICTS = ("reproduced", "not reproduced", "contradicted", "not checked")
#: Relative margin for "better": a controller is better on a metric when its value is below
#: (1 − MARGIN) times the other's.
MARGIN = 0.05
#: Oscillation index (``*_oscillation`` of the CTS metrics: total variation of the error norm
#: over twice its peak, minus 1) above which a run counts as oscillating.
OSCILLATION = 0.5


class Claim(NamedTuple):
    """One thesis claim and its verdict on this run."""

    key: str        # anchor id of the row, e.g. "claim-cost-fk"
    chapter: str    # where the thesis makes it
    claim: str
    thesis: str     # the thesis' figure
    ours: str       # ours, from this run
    verdict: str    # one of VERDICTS
    reason: str     # one line, with the numbers
    evidence: str   # anchor of the evidence in the page ("#ev-…")


def _mm(v) -> str:
    return f"{1e3 * v:.3g} mm"


def _rad(v) -> str:
    return f"{v:.3g} rad"


def _better(a: list, b: list) -> str:
    """``"a"`` when every a_i < (1−MARGIN) b_i, ``"b"`` when every b_i < (1−MARGIN) a_i, else ``"mixed"``.

    >>> _better([1.0, 2.0], [2.0, 3.0]), _better([2.0], [1.0]), _better([1.0, 3.0], [2.0, 2.0])
    ('a', 'b', 'mixed')
    """
    if a and all(x < (1 - MARGIN) * y for x, y in zip(a, b)):
        return "a"
    if b and all(y < (1 - MARGIN) * x for x, y in zip(a, b)):
        return "b"
    return "mixed"


def _checks(verify, prefix: str) -> list:
    return [c for c in (verify or {}).get("checks", []) if c["name"].startswith(prefix)]


def _finding(verify, erratum: str):
    return next((f for f in (verify or {}).get("findings", []) if f.get("erratum") == erratum), None)


def _unchecked(key, chapter, claim, thesis, evidence, why) -> Claim:
    return Claim(key, chapter, claim, thesis, "—", "not checked", why, evidence)


# -- Table 2.1 -----------------------------------------------------------------------------
def _count(count, model, function, mode):
    return next((r for r in count or [] if r["model"] == model and r["function"] == function
                 and r["mode"] == mode), None)


def recorded_chain(exps) -> str | None:
    """The chain library (``<model>_<arm>``) of the experiments' robot arm, as their metrics record
    it (``model`` and ``arm``), or None."""
    for m in (exps or {}).values():
        runs = [m] + list((m.get("runs") or {}).values()) if isinstance(m, dict) else []
        for r in runs:
            if isinstance(r, dict) and r.get("model") and r.get("arm"):
                return f"{r['model']}_{r['arm']}"
    return None


def _cost_claim(count, function, formula, key, claim, thesis, chain=None) -> Claim:
    chapter = "Table 2.1"
    rows = [(n, _count(count, f"generic_n{n}", function, "generic_home_identity"), formula(n)) for n in range(1, 11)]
    if any(r is None for _, r, _ in rows):
        return _unchecked(key, chapter, claim, thesis, "#ev-cost", "no operation counts in this run")
    r7 = rows[6][1]
    over = [n for n, r, t in rows if r["mul"] > t["mul"] or r["add"] > t["add"]]
    trig_ok = all(r["trig"] == 2 * n for n, r, _ in rows)
    spec = _count(count, chain, function, "specialised")
    ours = f"n = 7: {r7['mul']} ×, {r7['add']} +, {r7['trig']} trig" + (
        f"; {chain} specialised {spec['mul']} ×, {spec['add']} +" if spec else "")
    t7 = formula(7)
    if not over and trig_ok:
        return Claim(key, chapter, claim, thesis, ours, "reproduced",
                     f"generic chains at or below the formula for n = 1–10 (n = 7: {r7['mul']} vs {t7['mul']} ×) "
                     "and 2n trig", "#ev-cost")
    return Claim(key, chapter, claim, thesis, ours, "not reproduced",
                 f"above the formula for n = {', '.join(map(str, over)) or '—'}"
                 + ("" if trig_ok else "; trig count is not 2n"), "#ev-cost")


def _product_claim() -> Claim:
    """The cost of one DQ product, counted from the symbolic product itself."""
    import casadi as ca

    from screwdq.codegen.ops import count_ops
    from screwdq.symbolic.dual_quaternion import dq_mul

    a, b = ca.SX.sym("a", 8), ca.SX.sym("b", 8)
    c = count_ops(ca.Function("p", [a, b], [dq_mul(a, b)], {"cse": True}))
    ours = f"{c['mul']} ×, {c['add']} +"
    ok = c["mul"] <= 48 and c["add"] <= 40
    return Claim("claim-cost-product", "Table 2.1", "one DQ product (transform product) costs 48 ×, 40 +",
                 "48 ×, 40 + (HTM: 36 ×, 27 +)", ours, "reproduced" if ok else "not reproduced",
                 f"our symbolic product counts {ours} (CSE on)", "#ev-cost")


def _htm_claims(count, chain=None) -> list[Claim]:
    out = []
    for fn, claim, thesis, dq_fewer in (
            ("fk", "FK: the DQ screw method needs fewer operations than the matrix (HTM) method",
             "61n−48 × vs 70n−64 × (HTMwDH)", True),
            ("fk_jacobian", "Jacobian: the matrix (HTM) method needs fewer × and + than the DQ screw method "
             "(its trig count is higher)", "text of §2.3 (Table 2.1)", False)):
        key = f"claim-htm-{fn}"
        dq, mx = _count(count, chain, fn, "specialised"), _count(count, chain, fn, "matrix")
        if dq is None or mx is None:
            out.append(_unchecked(key, "Table 2.1", claim, thesis, "#ev-cost",
                                  f"no specialised or matrix-baseline counts for {chain or 'the experiments’ arm'}"))
            continue
        a, b = dq["mul"] + dq["add"], mx["mul"] + mx["add"]
        ours = f"{chain}: DQ {dq['mul']} × + {dq['add']} + = {a}; matrix {mx['mul']} × + {mx['add']} + = {b}"
        res = _better([a], [b])
        verdict = ("not reproduced" if res == "mixed" else
                   "reproduced" if (res == "a") == dq_fewer else "contradicted")
        out.append(Claim(key, "Table 2.1", claim, thesis, ours, verdict,
                         f"specialised DQ {a} vs Pinocchio-structured matrix baseline {b} arithmetic operations"
                         + (f" (within {MARGIN:.0%}: about equal)" if res == "mixed" else ""), "#ev-cost"))
    return out


# -- chapter 2 formulas and tables --------------------------------------------------------------
def _check_claim(verify, key, chapter, claim, thesis, prefixes, evidence="#ev-verify") -> Claim:
    cs = [c for p in prefixes for c in _checks(verify, p)]
    if not cs:
        return _unchecked(key, chapter, claim, thesis, evidence, "no such verification check in this run")
    bad = [c for c in cs if not c["passed"]]
    worst = max(c["max_error"] for c in cs)
    ours = f"{len(cs) - len(bad)} of {len(cs)} checks pass, max error {worst:.1e}"
    if bad:
        return Claim(key, chapter, claim, thesis, ours, "not reproduced",
                     "failed: " + "; ".join(f"{c['model']}: {c['name']}" for c in bad[:3]), evidence)
    return Claim(key, chapter, claim, thesis, ours, "reproduced",
                 f"{cs[0]['reference']}: within tolerance on {cs[0]['samples']} samples", evidence)


def _erratum_claim(verify, key, chapter, claim, thesis, erratum, checks_prefix) -> Claim:
    f = _finding(verify, erratum)
    if f is None:
        return _unchecked(key, chapter, claim, thesis, "#ev-verify", f"no {erratum} finding in this run")
    cs = _checks(verify, checks_prefix)
    ours = (f"corrected form passes {sum(c['passed'] for c in cs)} of {len(cs)} checks" if cs else "—")
    if f["status"].startswith("confirmed"):
        return Claim(key, chapter, claim, thesis, ours, "contradicted",
                     f"{erratum}: {f['evidence'][:160]}", f"#erratum-{erratum}")
    return Claim(key, chapter, claim, thesis, ours, "reproduced", f"{erratum} refuted: {f['evidence'][:160]}",
                 f"#erratum-{erratum}")


def _table_2_4(verify) -> Claim:
    key, chapter = "claim-table-2-4", "Table 2.4"
    claim = "EE poses of both arms at q = 0"
    thesis = "both at (0.7975, 0.9925, 0.3210) m; quaternions (0.6533, ±0.2706, 0.6533, ∓0.2706)"
    q = _checks(verify, "Table 2.4 quaternion")
    f = _finding(verify, "E1")
    if not q or f is None:
        return _unchecked(key, chapter, claim, thesis, "#ev-verify", "no Table 2.4 check in this run")
    ours = f"quaternions {'match' if all(c['passed'] for c in q) else 'differ'}; {f['evidence'][:90]}"
    if f["status"].startswith("confirmed") and all(c["passed"] for c in q):
        return Claim(key, chapter, claim, thesis, ours, "contradicted",
                     "the quaternions match; the right arm's position has y = −0.9925, not +0.9925 (E1)",
                     "#erratum-E1")
    return Claim(key, chapter, claim, thesis, ours, "reproduced" if all(c["passed"] for c in q) else "not reproduced",
                 "quaternions and positions as printed", "#ev-verify")


# -- chapter 2 experiments --------------------------------------------------------------------
CTS_TASKS = {"cts-abs-translation": "absolute translation 0.20 m", "cts-rel-rotation": "relative rotation 40°"}


def _cts_runs(exps, task):
    """{duration: {controller: metrics}} of one task."""
    out = {}
    for k, m in (exps or {}).items():
        parts = k.split("/")
        if len(parts) == 3 and parts[0] == task and parts[2].endswith("s") and isinstance(m, dict):
            try:
                T = float(parts[2][:-1])
            except ValueError:
                continue
            out.setdefault(T, {})[parts[1]] = m
    return {T: r for T, r in sorted(out.items(), reverse=True) if "dq" in r and "conventional" in r}


def _cts_compare(exps, task, space, durations, key, claim, thesis, figs, dq_better: bool) -> Claim:
    chapter = f"§2.4.4, Table 2.6 ({CTS_TASKS[task]}; Figs {figs})"
    runs = {T: r for T, r in _cts_runs(exps, task).items() if durations is None or T in durations}
    ev = f"#ev-{task}"
    if not runs:
        want = "any duration" if durations is None else " and ".join(f"{T:g} s" for T in durations)
        return _unchecked(key, chapter, claim, thesis, ev, f"needs DQ and conventional runs at {want} "
                          "(the full report runs 8, 4.5 and 1.5 s)")
    a, b, parts = [], [], []
    for T, r in runs.items():
        for kind, fmt in (("position_m", _mm), ("orientation_rad", _rad)):
            k = f"{space}_{kind}_rms"
            a.append(r["dq"][k])
            b.append(r["conventional"][k])
            parts.append(f"{T:g} s {kind.split('_')[0]}: DQ {fmt(r['dq'][k])} vs conv. {fmt(r['conventional'][k])}")
    res = _better(a, b)
    want, opposite = ("a", "b") if dq_better else ("b", "a")
    verdict = "reproduced" if res == want else "contradicted" if res == opposite else "not reproduced"
    who = {"a": "DQ lower", "b": "conventional lower", "mixed": "no controller lower on every metric"}[res]
    return Claim(key, chapter, claim, thesis, "; ".join(parts), verdict,
                 f"RMS {space} errors, {who} (margin {MARGIN:.0%})", ev)


def _cts_oscillation(exps, task, spaces, key, claim, thesis, figs) -> Claim:
    chapter = f"§2.4.4, Table 2.6 ({CTS_TASKS[task]}; Figs {figs})"
    r = _cts_runs(exps, task).get(1.5)
    ev = f"#ev-{task}"
    if r is None:
        return _unchecked(key, chapter, claim, thesis, ev, "needs the 1.5 s runs of both controllers")
    keys = [f"{s}_{k}_oscillation" for s in spaces for k in ("position_m", "orientation_rad")]
    if not all(k in r["dq"] and k in r["conventional"] for k in keys):
        return _unchecked(key, chapter, claim, thesis, ev, "the runs have no oscillation index")
    od, oc = max(r["dq"][k] for k in keys), max(r["conventional"][k] for k in keys)
    ours = f"oscillation index at 1.5 s (0: one rise and fall): DQ {od:.2f}, conventional {oc:.2f}"
    if oc > OSCILLATION >= od:
        v, why = "reproduced", "the conventional run oscillates, the DQ run does not"
    elif od > OSCILLATION >= oc:
        v, why = "contradicted", "the DQ run oscillates, the conventional one does not"
    elif od > OSCILLATION and oc > OSCILLATION:
        v, why = "not reproduced", "both runs oscillate"
    else:
        v, why = "not reproduced", ("neither run oscillates in simulation (no compliant joints; "
                                    "`--servo-lag`/`--noise` perturb it)")
    return Claim(key, chapter, claim, thesis, ours, v, f"{why} (threshold {OSCILLATION})", ev)


# -- chapter 3 ----------------------------------------------------------------------------------
def _finger(exps) -> list[Claim]:
    m = (exps or {}).get("finger-ik")
    ch, ev = "§3.3, Table 3.1 (Fig. 3.3)", "#ev-finger-ik"
    c1 = ("final fingertip error under 1 mm for λ = 0.5 and 1; λ = 0.1 converges slowest",
          "λ 0.1: (−1.37, −3.90) mm; 0.5: (−0.20, −0.37); 1: (−0.60, −0.71)")
    c2 = ("λ = 1 oscillates (the fingertip trajectory, Fig. 3.3)", "some oscillation for λ = 1, none for 0.5")
    if not isinstance(m, dict) or not all(k in m.get("table_3_1", {}) for k in ("0.1", "0.5", "1")):
        return [_unchecked("claim-table-3-1", ch, *c1, ev, "no finger-ik run"),
                _unchecked("claim-finger-oscillation", ch, *c2, ev, "no finger-ik run")]
    t = m["table_3_1"]
    err = {k: math.hypot(t[k]["x_error_mm"], t[k]["y_error_mm"]) for k in ("0.1", "0.5", "1")}
    ours = "; ".join(f"λ {k}: ({t[k]['x_error_mm']:.3g}, {t[k]['y_error_mm']:.3g}) mm" for k in ("0.1", "0.5", "1"))
    small = err["0.5"] < 1 and err["1"] < 1
    slow = t["0.1"]["time_to_1mm_s"] >= max(t["0.5"]["time_to_1mm_s"], t["1"]["time_to_1mm_s"])
    out = [Claim("claim-table-3-1", ch, *c1, ours, "reproduced" if small and slow else "not reproduced",
                 f"|error| λ 0.5: {err['0.5']:.3g} mm, λ 1: {err['1']:.3g} mm; time to 1 mm "
                 + ", ".join(f"λ {k}: {t[k]['time_to_1mm_s']:.3g} s" for k in ("0.1", "0.5", "1"))
                 + f" ({m.get('duration_s', 0):g} s run)", ev)]
    if "norm_rises" not in t["1"]:
        out.append(_unchecked("claim-finger-oscillation", ch, *c2, ev, "the run has no norm_rises metric"))
    else:
        r1, r5 = t["1"]["norm_rises"], t["0.5"]["norm_rises"]
        v = "reproduced" if r1 > 0 and r5 == 0 else "contradicted" if r5 > 0 and r1 == 0 else "not reproduced"
        out.append(Claim("claim-finger-oscillation", ch, *c2,
                         f"steps where the screw-error norm grows: λ 1: {r1}, λ 0.5: {r5}", v,
                         "λ = 1 converges without overshoot on the exact model" if r1 == 0 else
                         f"λ = 1 error grows on {r1} steps", ev))
    return out


def _thumb(exps) -> list[Claim]:
    ch, ev = "§3.3, Table 3.2 (Figs 3.4–3.5)", "#ev-thumb-index"
    m, p = (exps or {}).get("thumb-index"), (exps or {}).get("thumb-index/position-only")
    c1 = ("the 6-D relative pose task leaves a residual (4 dof for a 6-D task)",
          "x ≈ −5.5 mm, y ≈ −0.2 mm at λ = 0.6, 2 Hz")
    c2 = ("a position-only relative task removes the residual", "suggested (§3.3)")
    c3 = ("λ = 0.6 suits relative pose control best (of 0.5, 0.6, 0.8)", "λ = 0.6 (Fig. 3.4)")
    if not isinstance(m, dict) or "2Hz" not in m.get("table_3_2", {}):
        return [_unchecked(k, ch, *c, ev, "no thumb-index run") for k, c in
                (("claim-table-3-2", c1), ("claim-position-only", c2), ("claim-thumb-gain", c3))]
    t = m["table_3_2"]["2Hz"]
    out = []
    res = {k: (math.sqrt(r["x_error_mm"] ** 2 + r["y_error_mm"] ** 2 + r["z_error_mm"] ** 2),
               r["rotation_error_deg"]) for k, r in t.items()}
    ours = "; ".join(f"λ {k}: ({r['x_error_mm']:.3g}, {r['y_error_mm']:.3g}, {r['z_error_mm']:.3g}) mm, "
                     f"{r['rotation_error_deg']:.3g}°" for k, r in t.items())
    left = all(pe > 1 or rot > 1 for pe, rot in res.values())
    out.append(Claim("claim-table-3-2", ch, *c1, ours, "reproduced" if left else "not reproduced",
                     f"final errors above 1 mm or 1° for every gain after {m.get('duration_s', 0):g} s"
                     if left else "a gain reaches the target within 1 mm and 1°", ev))
    if isinstance(p, dict) and "2Hz" in p.get("table_3_2", {}):
        tp = p["table_3_2"]["2Hz"]
        pe = {k: math.sqrt(r["x_error_mm"] ** 2 + r["y_error_mm"] ** 2 + r["z_error_mm"] ** 2) for k, r in tp.items()}
        ok = all(v < 1 for v in pe.values())
        out.append(Claim("claim-position-only", ch, *c2, "final position error " + ", ".join(
            f"λ {k}: {v:.3g} mm" for k, v in pe.items()), "reproduced" if ok else "not reproduced",
            f"position-only task (target turned {p.get('target_rotation_offset_deg', 0):g}°): "
            + ("every gain within 1 mm" if ok else "a gain ends more than 1 mm off"), ev))
    else:
        out.append(_unchecked("claim-position-only", ch, *c2, ev, "no position-only run"))
    norms = {k: r["screw_error_norm"] for k, r in t.items()}
    best = min(norms, key=norms.get)
    spread = (max(norms.values()) - min(norms.values())) / max(max(norms.values()), 1e-300)
    v = ("not reproduced" if spread < 0.01 else "reproduced" if best == "0.6" else "contradicted")
    out.append(Claim("claim-thumb-gain", ch, *c3, "final screw-error norm " + ", ".join(
        f"λ {k}: {n:.3g}" for k, n in norms.items()), v,
        "the gains end within 1 % of each other (slider speed limits the motion)" if spread < 0.01
        else f"smallest final error at λ = {best}", ev))
    return out


# -- chapter 4 ----------------------------------------------------------------------------------
def _rac(exps) -> list[Claim]:
    ch, ev = "§4.4 (Figs 4.4–4.8)", "#ev-rac"
    dq, cv = (exps or {}).get("rac-screw/dq"), (exps or {}).get("rac-screw/conventional")
    claims = (("claim-rac-position", "DQ and conventional RAC track the position identically", "identical (Fig. 4.7)"),
              ("claim-rac-orientation", "the DQ law tracks the orientation better", "better (Fig. 4.6)"),
              ("claim-rac-torque", "the conventional law's commanded torques oscillate more", "higher oscillations "
               "(Fig. 4.8)"))
    if not (isinstance(dq, dict) and isinstance(cv, dict)):
        return [_unchecked(k, ch, c, t, ev, "no rac-screw runs of both laws") for k, c, t in claims]
    out = []
    a, b = dq["position_m_rms"], cv["position_m_rms"]
    out.append(Claim(claims[0][0], ch, claims[0][1], claims[0][2], f"RMS DQ {_mm(a)}, conventional {_mm(b)}",
                     "reproduced" if abs(a - b) < 1e-4 else "not reproduced",
                     f"difference {_mm(abs(a - b))} (identical: below 0.1 mm)", ev))
    a, b = dq["orientation_rad_rms"], cv["orientation_rad_rms"]
    res = _better([a], [b])
    out.append(Claim(claims[1][0], ch, claims[1][1], claims[1][2], f"RMS DQ {_rad(a)}, conventional {_rad(b)}",
                     {"a": "reproduced", "b": "contradicted"}.get(res, "not reproduced"),
                     {"a": "DQ lower", "b": "conventional lower"}.get(res, "within 5 %") + f" ({a / b:.2f}×)", ev))
    a, b = dq["torque_rate_rms"], cv["torque_rate_rms"]
    res = _better([a], [b])
    out.append(Claim(claims[2][0], ch, claims[2][1], claims[2][2],
                     f"RMS torque rate DQ {a:.4g}, conventional {b:.4g} N m/s",
                     {"a": "reproduced", "b": "contradicted"}.get(res, "not reproduced"),
                     {"a": "the conventional torques vary faster", "b": "the DQ torques vary faster"}.get(
                         res, "the torque rates agree within 5 % (same dynamics compensation)"), ev))
    return out


# -- chapter 5 ----------------------------------------------------------------------------------
def _planner(exps) -> list[Claim]:
    E = exps or {}
    run = {k.split("/")[0]: m for k, m in E.items() if isinstance(m, dict)
           and k.split("/")[0] in ("foam-bc", "foam-boc", "rope-u", "rope-s")}
    out = []
    ch = "§5.3.1 (Figs 5.7–5.10)"
    c = ("foam bending (BC, BOC): maximum tracking error ≈ 7 mm and 0.02 rad", "≈ 7 mm, 0.02 rad")
    if "foam-bc" in run and "foam-boc" in run:
        f = [run["foam-bc"], run["foam-boc"]]
        pos = max(m[f"{s}_position_m_max"] for m in f for s in ("abs", "rel"))
        rot = max(m[f"{s}_orientation_rad_max"] for m in f for s in ("abs", "rel"))
        ok = pos <= 1.5 * 7e-3 and rot <= 1.5 * 0.02
        out.append(Claim("claim-foam-error", ch, *c, f"max {_mm(pos)}, {_rad(rot)}", "reproduced" if ok else
                         "not reproduced", f"{'within' if ok else 'outside'} 1.5× the thesis' maxima (BC and BOC, "
                         "absolute and relative task space)", "#ev-foam"))
        bends = [(m.get("planned_bend_deg"), m.get("achieved_end_tangent_angle_deg")) for m in f]
        if all(p is not None and a is not None for p, a in bends):
            ok = all(abs(a - p) < 10 for p, a in bends)
            out.append(Claim("claim-foam-bend", ch, "the foam deforms as planned (relative rotation 80°, controlled)",
                             "80°, controlled deformation", "end tangents turn " + ", ".join(
                                 f"{a:.3g}°" for _, a in bends), "reproduced" if ok else "not reproduced",
                             "within 10° of the planned 80° in both runs" if ok else "a run misses the bend by > 10°",
                             "#ev-foam"))
        else:
            out.append(_unchecked("claim-foam-bend", ch, "the foam deforms as planned (relative rotation 80°, "
                                  "controlled)", "80°", "#ev-foam", "no bend metrics"))
    else:
        out.append(_unchecked("claim-foam-error", ch, *c, "#ev-foam", "no foam-bc and foam-boc runs"))
        out.append(_unchecked("claim-foam-bend", ch, "the foam deforms as planned (relative rotation 80°, "
                              "controlled)", "80°", "#ev-foam", "no foam runs"))
    ch = "§5.3.2 (Figs 5.11–5.14)"
    c = ("rope U shape: significant relative error ≈ 2.5 cm", "≈ 2.5 cm (measurement errors, compliant joints)")
    if "rope-u" in run:
        e = run["rope-u"]["rel_position_m_max"]
        ok = 1.25e-2 <= e <= 5e-2
        out.append(Claim("claim-rope-u", ch, *c, f"max relative position error {_mm(e)}",
                         "reproduced" if ok else "not reproduced",
                         "within a factor 2 of 2.5 cm" if ok else
                         "the simulated rope has neither the thesis' measurement errors nor Baxter's compliant joints",
                         "#ev-rope"))
    else:
        out.append(_unchecked("claim-rope-u", ch, *c, "#ev-rope", "no rope-u run"))
    c = ("rope U and S shapes: the trajectory profile is stable", "stable for both")
    if "rope-u" in run and "rope-s" in run:
        worst = max(run[k][f"{s}_position_m_max"] for k in ("rope-u", "rope-s") for s in ("abs", "rel"))
        ok = worst < 2e-2
        out.append(Claim("claim-rope-stable", ch, *c, f"max tracking error {_mm(worst)} (U and S)",
                         "reproduced" if ok else "not reproduced",
                         "bounded below 2 cm in both runs" if ok else "an error exceeds 2 cm", "#ev-rope"))
    else:
        out.append(_unchecked("claim-rope-stable", ch, *c, "#ev-rope", "no rope-u and rope-s runs"))
    return out


def thesis_claims(verify=None, count=None, exps=None) -> list[Claim]:
    """Every claim with its verdict, from the results of ``screwdq verify`` (dict), ``screwdq
    count`` (records) and the experiments (``{run: metrics}``); ``None``: that stage did not run."""
    chain = recorded_chain(exps)
    out = [_cost_claim(count, "fk", thesis_fk, "claim-cost-fk", "FK cost of the DQ screw method",
                       "61n−48 ×, 43n−40 +, 2n trig", chain),
           _cost_claim(count, "fk_jacobian", thesis_jacobian, "claim-cost-jacobian",
                       "Jacobian (with FK) cost of the DQ screw method", "157n−144 ×, 123n−120 +, 2n trig", chain),
           _product_claim()]
    out += _htm_claims(count, chain)
    out += [_check_claim(verify, "claim-table-2-3", "Table 2.3", "Baxter's joint screws (axes, points) at home",
                         "14 axes and points", ["Table 2.3"]),
            _table_2_4(verify),
            _check_claim(verify, "claim-relative-jacobian", "§2.2, (2.19)–(2.20)",
                         "the relative Jacobian with the wrench transformation is the relative pose's derivative",
                         "(2.20)", ["relative_jacobian vs finite differences", "relative_jacobian (2.20) vs pinocchio"]),
            _erratum_claim(verify, "claim-absolute-jacobian", "§2.2, (2.28)–(2.33)",
                           "(2.33) is the absolute Jacobian", "(2.33), mean angular velocity", "E6",
                           "absolute_jacobian exact")]
    for task, figs in (("cts-abs-translation", ("2.14–2.15", "2.12–2.13", "2.9, 2.11")),
                       ("cts-rel-rotation", ("2.25–2.26", "2.23–2.24", "2.19–2.22"))):
        t = task.split("-", 1)[1]
        out.append(_cts_compare(exps, task, "rel", None, f"claim-{t}-rel", "DQ controller better in the relative "
                                "task space (position and orientation)", "consistently better", figs[0], True))
        out.append(_cts_compare(exps, task, "abs", None if t == "abs-translation" else (8.0, 4.5),
                                f"claim-{t}-abs", "conventional controller slightly better in the absolute task space"
                                + ("" if t == "abs-translation" else " (8 and 4.5 s)"), "slightly better",
                                figs[1], False))
        out.append(_cts_oscillation(exps, task, ("rel",) if t == "abs-translation" else ("abs", "rel"),
                                    f"claim-{t}-oscillation", "at 1.5 s the conventional controller oscillates, the DQ "
                                    "one does not", "oscillations (conventional only)", figs[2]))
    out += _finger(exps)
    out += _thumb(exps)
    out.append(_check_claim(verify, "claim-finger-jacobian", "§3.2, (3.2)–(3.5)",
                            "the coupled index-finger Jacobian (3.5) and the four-bar coupling (3.2)",
                            "(3.2)–(3.5)", ["index coupled Jacobian (3.5)", "four-bar coupling (3.2)"]))
    out.append(_erratum_claim(verify, "claim-hand-arm-jacobian", "§3.4, (3.15)–(3.16)",
                              "(3.15)/(3.16) are the hand–arm absolute Jacobian", "(3.16)", "E4",
                              "hand–arm absolute Jacobian (E4-corrected)"))
    out.append(_check_claim(verify, "claim-closed-loop", "§4.3, (4.39)–(4.40)",
                            "the DQ RAC law gives the exponentially converging closed loop (4.40)", "(4.40)",
                            ["closed loop obeys (4.40)", "closed loop of rac_dq_step"]))
    out += _rac(exps)
    out += _planner(exps)
    return out
