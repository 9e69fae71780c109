"""``screwdq verify``: every check of every stage, a readable summary and a JSON report."""
from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time

from screwdq import models

from .checks import Check
from .cts import check_dual_arm
from .kinematics import check_against_pinocchio, check_finite_differences
from .mujoco_check import check_mujoco_baxter
from .thesis_tables import check_table_2_3, check_table_2_4

#: Single chains, then the dual arms (names in ``models.BUILTIN_DUAL``: the CTS checks).
DEFAULT_MODELS = ("baxter_right", "baxter_left", "test_chain", "baxter_dual", "test_dual", "ar10")
#: Models that are not chains: the AR10 hand (chapter 3 checks).
HANDS = ("ar10",)


def run_verify(model_names=DEFAULT_MODELS, samples: int = 1000, seed: int = 0, progress=None) -> dict:
    """Run the checks; returns ``{"checks": [...], "findings": [...], "passed": bool}``."""
    say = progress or (lambda msg: None)
    checks: list[Check] = []
    findings: list[dict] = []
    t0 = time.perf_counter()
    # bad names fail before any work
    chains = [models.load(name) for name in model_names
              if name not in models.BUILTIN_DUAL and name not in HANDS]
    duals = [models.load_dual(name) for name in model_names if name in models.BUILTIN_DUAL]
    for m in chains:
        say(f"{m.name}: kinematics vs Pinocchio ({samples} configurations)")
        checks += check_against_pinocchio(m, samples, seed)
        say(f"{m.name}: Jacobians vs finite differences")
        checks += check_finite_differences(m, samples, seed)
    if any(m.name.startswith("baxter_") for m in chains):
        say("thesis Tables 2.3 and 2.4")
        t23 = check_table_2_3()
        checks += t23
        t24, e1 = check_table_2_4()
        checks += t24
        findings.append(e1)
        dev = max(c.extra.get("axis_norm_deviation", 0.0) for c in t23)
        findings.append({"erratum": "E8", "status": "confirmed" if dev > 1e-8 else "refuted",
                         "evidence": f"Table 2.3 axis norms deviate from 1 by up to {dev:.2g}; after "
                                     f"normalising, axes agree with the URDF to "
                                     f"{max(c.max_error for c in t23 if c.name.endswith('axes')):.2g}"})
    from .dynamics import check_dynamics
    from .rac import check_rac

    for m in chains:
        if m.table.source.lower().endswith(".urdf"):
            say(f"{m.name}: dynamics (RNEA, CRBA, gravity, nle) vs Pinocchio ({samples} samples)")
            checks += check_dynamics(m, samples, seed)
    arms = [m for m in chains if m.name == "baxter_right"]
    if arms:
        say("resolved-acceleration laws: sympy identities, closed loop (4.40), E3")
        c, f = check_rac(arms)
        checks += c
        findings += f
    if any(m.name in ("baxter_right", "baxter_left") for m in chains):
        say(f"MuJoCo Baxter scene vs generated C and Pinocchio ({samples} configurations)")
        checks += check_mujoco_baxter(samples, seed)
    for d in duals:
        say(f"{d.name}: cooperative task space vs Pinocchio and finite differences ({samples} samples)")
        c, f = check_dual_arm(d, samples, seed)
        checks += c
        findings += f
    if "ar10" in model_names:
        from .hand import check_hand, e4_finding

        say(f"ar10 hand: four-bar vs MuJoCo closure, Jacobians vs finite differences ({samples} samples), sympy")
        checks += check_hand(samples, seed)
        findings.append(e4_finding(min(samples, 200), seed))
    return {"checks": [c.to_dict() for c in checks], "findings": findings,
            "passed": all(c.passed for c in checks), "seconds": time.perf_counter() - t0,
            "samples": samples}


def format_summary(report: dict) -> str:
    """A readable table: one line per check, then the errata findings."""
    w = max([46] + [len(c["name"]) for c in report["checks"]])
    lines = [f"{'model':<13} {'check':<{w}} {'max error':>10} {'tol':>8}  result"]
    for c in report["checks"]:
        err = c["max_error"]
        lines.append(f"{c['model']:<13} {c['name']:<{w}} {err:>10.2e} {c['tolerance']:>8.0e}  "
                     f"{'pass' if c['passed'] else 'FAIL'}")
    for f in report["findings"]:
        where = f" ({f['model']})" if f.get("model") else ""
        lines.append(f"{f['erratum']}{where}: {f['status']} — {f['evidence']}")
        for row in f.get("gap_table", []):
            lines.append(f"    θ_rel = {row['theta_deg']:>5g}°: (2.33) − exact, angular rows "
                         f"{row['max_gap_angular']:.3e} (bound ½tan(θ/4) = "
                         f"{row['bound_half_tan_theta_over_4']:.3e}), linear rows "
                         f"{row['max_gap_linear']:.3e}; exact vs FD {row['exact_vs_fd']:.1e}")
    n_fail = sum(not c["passed"] for c in report["checks"])
    lines.append(f"{len(report['checks']) - n_fail} passed, {n_fail} failed "
                 f"({report['samples']} samples per check, {report['seconds']:.1f} s)")
    return "\n".join(lines)


def write_json_atomic(path: str, obj) -> None:
    """Write JSON to a temporary file beside ``path`` and move it into place."""
    def clean(v):
        if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):  # numpy arrays and scalars
            v = v.tolist()
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v

    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=".json")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(clean(obj), fh, indent=2)
            fh.write("\n")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def main(model_names, samples, json_path=None) -> int:
    report = run_verify(model_names, samples, progress=lambda m: print(f"· {m}", file=sys.stderr))
    print(format_summary(report))
    if json_path:
        write_json_atomic(json_path, report)
    return 0 if report["passed"] else 1
