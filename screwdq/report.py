"""``screwdq report``: verify, count, bench and every experiment, in one HTML (and Markdown) page.

Stages run in order under a progress bar; a stage that fails is shown as
failed with its error and the others still run.  ``--quick`` runs the shortest
durations and fewer samples.  The page lists the op-count table beside Table
2.1, the verification table, every erratum of SPEC §4 marked confirmed or
refuted with its evidence, the experiment metrics beside the thesis' claims,
the bench table, and the plots (PNG files beside the page).
"""
from __future__ import annotations

import html
import math
import os
import sys
import time
import traceback

from screwdq.atomic import atomic_folder, write_atomic
from screwdq.codegen import count_records
from screwdq.codegen.ops import format_counts
from screwdq.runtime import experiments
from screwdq.verify.bench import format_table, run_bench
from screwdq.verify.run import DEFAULT_MODELS, run_verify, write_json_atomic

#: What the thesis claims, per experiment (shown beside the measured metrics).
THESIS_CLAIMS = {
    "cts": "DQ (screw) controller better in the relative task space; the conventional one "
           "oscillates at 1.5 s (Figs 2.8–2.15).",
    "finger-ik": "Table 3.1: final fingertip error falls with λ (0.1, 0.5, 1); λ = 1 oscillates (Fig. 3.3).",
    "thumb-index": "Table 3.2: a residual remains (4 dof for a 6-D task); position-only removes it.",
    "rac": "DQ resolved-acceleration control tracks better and oscillates less than the conventional law "
           "(Figs 4.4–4.8).",
    "planner": "Foam: max ≈ 7 mm / 0.02 rad tracking error; rope U: ≈ 2.5 cm relative error (§5.3).",
}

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


class Stage:
    def __init__(self, name, fn):
        self.name, self.fn = name, fn
        self.ok, self.result, self.error, self.seconds = None, None, "", 0.0


def _bar(done, total, label, stream=sys.stderr, width=30):
    frac = done / max(total, 1)
    stream.write(f"\r[{'#' * int(width * frac):<{width}}] {done}/{total} {label[:50]:<50}")
    stream.flush()


def _stage_verify(quick):
    return run_verify(DEFAULT_MODELS, 200 if quick else 1000)


def _stage_count(quick):
    return count_records()


def _stage_bench(quick):
    return run_bench(quick=quick, say=lambda m: None)


def _stage_experiments(out, quick):
    res = {}
    durations = (1.5,) if quick else (8.0, 4.5, 1.5)
    for name in ("cts-abs-translation", "cts-rel-rotation"):
        for c in ("dq", "conventional"):
            for T in durations:
                key = f"{name}/{c}/{T:g}s"
                res[key] = experiments.run(name, c, T, os.path.join(out, "experiments", name, c, f"{T:g}s"),
                                           progress=False)
    hand_T = 5.0 if quick else 20.0
    res["finger-ik"] = experiments.run("finger-ik", None, hand_T, os.path.join(out, "experiments", "finger-ik"))
    res["thumb-index"] = experiments.run("thumb-index", None, hand_T,
                                         os.path.join(out, "experiments", "thumb-index"))
    res["thumb-index/position-only"] = experiments.run(
        "thumb-index", None, hand_T, os.path.join(out, "experiments", "thumb-index-position-only"),
        position_only=True)
    for name in sorted(experiments.EXPERIMENTS):
        if name.startswith(("cts-", "finger-", "thumb-")):
            continue
        exp = experiments.get(name)
        for c in exp.controllers:
            T = None if exp.default_duration is None else (min(exp.default_duration, 6.0) if quick
                                                            else exp.default_duration)
            res[f"{name}/{c}"] = experiments.run(name, c, T, os.path.join(out, "experiments", name, c))
    return res


def _errata(verify, count, exps) -> dict:
    """Each erratum: status and evidence, from the stages' results where they measure it."""
    out = {k: {"status": "not checked", "evidence": ""} for k in ERRATA}
    if verify:
        for f in verify.get("findings", []):
            e = f.get("erratum")
            if e in out and out[e]["status"] in ("not checked",):
                out[e] = {"status": f["status"], "evidence": f["evidence"]}
    th = 1e-8
    s, n = math.cos(th / 2), math.sin(th / 2)
    rel_acos = abs(2 * math.acos(s) - th) / th
    rel_atan = abs(2 * math.atan2(n, s) - th) / th
    out["E7"] = {"status": "confirmed",
                 "evidence": f"at θ = 1e-8, 2 arccos(cos θ/2) has relative error {rel_acos:.2g}, "
                             f"2 atan2(sin, cos) {rel_atan:.2g}; screw parameters and ln use atan2 and "
                             "guarded branches (finite at θ = 0, 1e-12, π in the generated C: tests)"}
    out["E2"] = {"status": "confirmed",
                 "evidence": "ln x = ½ θ̂ ŝ (exp(ln x) = x); the laws use 2 ln x_e = θ l + ε(θ m + d l), "
                             "checked against Pinocchio log6 (tests/test_algebra.py)"}
    out["E10"] = {"status": "confirmed",
                  "evidence": "(2.14) orders [v; ω]; every twist here is [ω; v] (README conventions)"}
    if count:
        r = next((c for c in count if c["model"] == "baxter_right" and c["function"] == "fk"
                  and c["mode"] == "specialised"), None)
        if r:
            out["E13"] = {"status": "confirmed",
                          "evidence": f"the generated FK of the 7-joint arm has {r['trig']} trig operations "
                                      f"(sin and cos of each half angle: 2n), not 2"}
    out["E12"] = {"status": "confirmed",
                  "evidence": "e_{k+1} = (1 − λΔt) e_k diverges for λΔt = 2.5 (λ = 250, Δt = 0.01); the CTS "
                              "runs send q + Δt q̇ to position servos with lag τ = kv/kp ≈ 0.05 s, "
                              "effective gain λΔt/τ ≈ 50 /s (runtime/cts_experiment.py)"}
    if verify:
        e3 = [f for f in verify.get("findings", []) if f.get("erratum") == "E3"]
        if e3:
            out["E3"] = {"status": e3[0]["status"], "evidence": e3[0]["evidence"]}
    if exps:
        e5 = {k: m for k, m in exps.items() if isinstance(m, dict)
              and "e5_half_way_vm_position_difference_m" in m}
        if e5:
            parts = [f"{k.split('/')[0]}: {1e2 * m['e5_half_way_vm_position_difference_m']:.1f} cm, "
                     f"{m['e5_half_way_vm_rotation_difference_rad']:.3f} rad" for k, m in e5.items()]
            out["E5"] = {"status": "confirmed",
                         "evidence": "printed lines 9, 10, 12 (total displacement) put the mechanism at its "
                                     "end state from t = 0; half-way difference to the corrected plan: "
                                     + "; ".join(parts)}
        bc = next((m for k, m in exps.items() if k.startswith("foam-bc") and isinstance(m, dict)), None)
        boc = next((m for k, m in exps.items() if k.startswith("foam-boc") and isinstance(m, dict)), None)
        if bc and boc:
            out["E14"] = {"status": "confirmed (text vs Fig. 5.6)",
                          "evidence": "both runs reproduced: absolute frame at the foam centre (BC) and 10 cm "
                                      f"off (BOC); max relative position error BC "
                                      f"{1e3 * bc.get('rel_position_m_max', float('nan')):.1f} mm, BOC "
                                      f"{1e3 * boc.get('rel_position_m_max', float('nan')):.1f} mm"}
    return out


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def _images(folder, root):
    imgs = []
    for dp, _, files in os.walk(folder):
        for f in sorted(files):
            if f.endswith(".png"):
                imgs.append(os.path.relpath(os.path.join(dp, f), root))
    return sorted(imgs)


def _html(stages, errata, out) -> str:
    S = {s.name: s for s in stages}
    h = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>screwdq report</title>",
         "<style>body{font-family:sans-serif;margin:2em;max-width:1300px}table{border-collapse:collapse;"
         "margin:1em 0}td,th{border:1px solid #ccc;padding:2px 6px;font-size:13px}.fail{color:#b00}"
         ".ok{color:#070}img{max-width:640px;margin:4px;border:1px solid #ddd}pre{font-size:12px}</style>",
         "</head><body><h1>screwdq report</h1>",
         f"<p>Generated {time.strftime('%Y-%m-%d %H:%M:%S')}.</p><h2>Stages</h2><table>"
         "<tr><th>stage</th><th>result</th><th>seconds</th></tr>"]
    for s in stages:
        cls = "ok" if s.ok else "fail"
        h.append(f"<tr><td>{s.name}</td><td class='{cls}'>{'ok' if s.ok else 'FAILED'}</td>"
                 f"<td>{s.seconds:.1f}</td></tr>")
    h.append("</table>")
    for s in stages:
        if not s.ok:
            h.append(f"<h3 class='fail'>{s.name} failed</h3><pre>{html.escape(s.error[-3000:])}</pre>")
    if S["count"].ok:
        h.append("<h2>Operation counts vs Table 2.1</h2><pre>" + html.escape(format_counts(S["count"].result))
                 + "</pre>")
    if S["verify"].ok:
        v = S["verify"].result
        h.append(f"<h2>Verification</h2><p>{sum(c['passed'] for c in v['checks'])} of {len(v['checks'])} "
                 f"checks passed ({v['samples']} samples per check).</p><table><tr><th>model</th><th>check</th>"
                 "<th>reference</th><th>max error</th><th>tolerance</th><th>result</th></tr>")
        for c in v["checks"]:
            cls = "ok" if c["passed"] else "fail"
            h.append(f"<tr><td>{c['model']}</td><td>{html.escape(c['name'])}</td><td>{html.escape(c['reference'])}"
                     f"</td><td>{c['max_error']:.2e}</td><td>{c['tolerance']:.0e}</td>"
                     f"<td class='{cls}'>{'pass' if c['passed'] else 'FAIL'}</td></tr>")
        h.append("</table>")
    h.append("<h2>Errata (SPEC §4)</h2><table><tr><th></th><th>claim</th><th>status</th><th>evidence</th></tr>")
    for k, text in ERRATA.items():
        e = errata[k]
        h.append(f"<tr><td>{k}</td><td>{html.escape(text)}</td><td>{html.escape(e['status'])}</td>"
                 f"<td>{html.escape(e['evidence'])}</td></tr>")
    h.append("</table>")
    if S["experiments"].ok:
        h.append("<h2>Experiments</h2>")
        for key, claim in THESIS_CLAIMS.items():
            h.append(f"<p><b>Thesis ({key}):</b> {html.escape(claim)}</p>")
        h.append("<table><tr><th>run</th><th>metric</th><th>value</th></tr>")
        for run, m in S["experiments"].result.items():
            flat = {k: v for k, v in (m.items() if isinstance(m, dict) else []) if isinstance(v, (int, float))
                    and not isinstance(v, bool)}
            for k, v in flat.items():
                if k.endswith(("_rms", "_max", "_median", "fallbacks")) or "error" in k:
                    h.append(f"<tr><td>{html.escape(run)}</td><td>{html.escape(k)}</td><td>{_fmt(v)}</td></tr>")
        h.append("</table>")
    if S["bench"].ok:
        h.append("<h2>Bench: generated C vs Pinocchio C++</h2><pre>" + html.escape(format_table(S["bench"].result))
                 + "</pre>")
    imgs = _images(os.path.join(out, "experiments"), out)
    if imgs:
        h.append("<h2>Plots</h2>")
        for im in imgs:
            h.append(f"<figure style='display:inline-block'><img src='{html.escape(im)}' alt='{html.escape(im)}'>"
                     f"<figcaption>{html.escape(im)}</figcaption></figure>")
    h.append("<script>window.addEventListener('load',function(){var im=document.images,ok=0;"
             "for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0)ok++;}"
             "document.title='screwdq report: images '+ok+'/'+im.length;});</script></body></html>")
    return "\n".join(h)


def _markdown(stages, errata) -> str:
    S = {s.name: s for s in stages}
    md = ["# screwdq report", "", "| stage | result | seconds |", "|---|---|---|"]
    md += [f"| {s.name} | {'ok' if s.ok else 'FAILED'} | {s.seconds:.1f} |" for s in stages]
    md += ["", "## Errata", "", "| | status | evidence |", "|---|---|---|"]
    md += [f"| {k} | {errata[k]['status']} | {errata[k]['evidence']} |" for k in ERRATA]
    if S["bench"].ok:
        md += ["", "## Bench", "", "```", format_table(S["bench"].result), "```"]
    return "\n".join(md) + "\n"


def report(out: str = "report", quick: bool = False, progress: bool = True) -> int:
    """Run every stage into ``out``; returns 0 when every stage passed, 1 otherwise."""
    final = os.path.abspath(out)
    # the page appears complete or not at all; an existing folder is replaced only if it is a report
    with atomic_folder(final, "report folder", marker="report.json") as work:
        stages = [Stage("verify", lambda: _stage_verify(quick)), Stage("count", lambda: _stage_count(quick)),
                  Stage("bench", lambda: _stage_bench(quick)),
                  Stage("experiments", lambda: _stage_experiments(work, quick))]
        for k, s in enumerate(stages):
            if progress:
                _bar(k, len(stages), f"running {s.name}")
            t0 = time.perf_counter()
            try:
                s.result = s.fn()
                s.ok = not (s.name == "verify" and not s.result["passed"])
                if not s.ok:
                    s.error = "verification checks failed: " + ", ".join(
                        f"{c['model']}: {c['name']}" for c in s.result["checks"] if not c["passed"])
            except Exception:  # a failed stage is reported, the rest still run
                s.ok, s.error = False, traceback.format_exc()
            s.seconds = time.perf_counter() - t0
        if progress:
            _bar(len(stages), len(stages), "writing the page")
            sys.stderr.write("\n")
        S = {s.name: s for s in stages}
        errata = _errata(S["verify"].result if S["verify"].ok else None,
                         S["count"].result if S["count"].ok else None,
                         S["experiments"].result if S["experiments"].ok else None)
        write_atomic(os.path.join(work, "index.html"), _html(stages, errata, work))
        write_atomic(os.path.join(work, "report.md"), _markdown(stages, errata))
        write_json_atomic(os.path.join(work, "report.json"),
                          {"stages": {s.name: {"ok": s.ok, "seconds": s.seconds, "error": s.error} for s in stages},
                           "errata": errata,
                           "bench": S["bench"].result["rows"] if S["bench"].ok else None,
                           "experiments": S["experiments"].result if S["experiments"].ok else None})
    for s in stages:
        print(f"{s.name:<12} {'ok' if s.ok else 'FAILED'}  {s.seconds:6.1f} s")
    print(f"wrote {os.path.join(final, 'index.html')}")
    return 0 if all(s.ok for s in stages) else 1
