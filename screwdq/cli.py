"""The ``screwdq`` command line (SPEC §11).  Exit status: 0 success, 1 a check failed, 2 bad input."""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

from screwdq.errors import InputError


def _cmd_verify(args) -> int:
    from screwdq.verify.run import DEFAULT_MODELS, main

    if args.samples < 1:
        raise InputError(f"--samples must be at least 1, got {args.samples}")
    names = [args.model] if args.model else list(DEFAULT_MODELS)
    return main(names, args.samples, args.json)


def _cmd_model(args) -> int:
    from screwdq.models.urdf_import import table_from_urdf

    table = table_from_urdf(args.urdf, args.base, args.tip, name=args.name)
    text = table.to_yaml()
    if args.out:
        folder = os.path.dirname(os.path.abspath(args.out))
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=".yaml")
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, args.out)
        print(f"wrote {args.out} ({table.n} joints, {table.base} → {table.tip})")
    else:
        sys.stdout.write(text)
    return 0


def _cmd_generate(args) -> int:
    from screwdq import codegen

    status = codegen.generate([args.model] if args.model else None, args.out, check=args.check)
    if args.check and status:
        print("generated code is stale: run `screwdq generate`", file=sys.stderr)
    return status


def format_counts(records: list[dict]) -> str:
    """The ``screwdq count`` table: generic chains beside Table 2.1, then every model."""
    from screwdq.codegen import thesis_fk, thesis_jacobian

    by = {(r["model"], r["function"], r["mode"]): r for r in records}

    def cell(r):
        return f"{r['mul']:>5} {r['add']:>5} {r['trig']:>3}"

    def th(c):
        return f"{c['mul']:>5} {c['add']:>5} {c['trig']:>3}"

    hdr = "  mul   add trig"
    lines = ["Generic all-revolute chains (screws and home pose are run-time inputs) vs thesis "
             "Table 2.1 (DQwScrew).",
             "'x0 = 1': the thesis' scope (n exponentials, n-1 products; A.5.2 leaves out the "
             "product with the home pose x0);",
             "'with x0': the generated generic functions, home pose a run-time input (one DQ "
             "product more).",
             "",
             f"{'':>3} | {'FK, x0 = 1':^16}| {'FK, with x0':^16}| {'thesis FK':^16}|"
             f" {'FK+J, x0 = 1':^16}| {'FK+J, with x0':^16}| {'thesis FK+J':^16}",
             f"{'n':>3} |" + (f" {hdr} |" * 6).rstrip("|")]
    ok = True
    ns = sorted({r["n"] for r in records if r["model"].startswith("generic_n")})
    for n in ns:
        m = f"generic_n{n}"
        a, b = by[(m, "fk", "generic_home_identity")], by[(m, "fk", "generic")]
        c, d = by[(m, "fk_jacobian", "generic_home_identity")], by[(m, "fk_jacobian", "generic")]
        tf, tj = thesis_fk(n), thesis_jacobian(n)
        ok &= a["mul"] <= tf["mul"] and c["mul"] <= tj["mul"] and a["add"] <= tf["add"] \
            and c["add"] <= tj["add"]
        lines.append(f"{n:>3} | {cell(a)} | {cell(b)} | {th(tf)} | {cell(c)} | {cell(d)} | {th(tj)}")
    if ns:
        lines.append(f"thesis scope (x0 = 1): FK and FK+J at or below Table 2.1 for every n: "
                     f"{'yes' if ok else 'NO'}")
    lines += ["", f"{'model':<14} {'mode':<12} {'function':<32} {'n':>2} {'mul':>5} {'add':>5} "
                  f"{'trig':>4} {'sqrt':>4} {'other':>5}"]
    for r in records:
        if r["model"].startswith("generic_n"):
            continue
        lines.append(f"{r['model']:<14} {r['mode']:<12} {r['function']:<32} {r['n']:>2} {r['mul']:>5} "
                     f"{r['add']:>5} {r['trig']:>4} {r['sqrt']:>4} {r['other']:>5}")
    for side in ("baxter_right", "baxter_left"):
        r = by.get((side, "fk_jacobian", "specialised"))
        if r:
            lines.append(f"{side} specialised FK+J: {r['mul']} mults (target <= 400; thesis generic "
                         f"n = 7: {thesis_jacobian(7)['mul']})")
    for r in records:
        if r["function"] == "rnea" and r["n"]:
            n = r["n"]
            lines.append(f"{r['model']} RNEA: {r['mul']} mults, {r['add']} adds (Featherstone 93n-69 = "
                         f"{93 * n - 69}, 81n-66 = {81 * n - 66})")
    return "\n".join(lines)


def _cmd_count(args) -> int:
    import json

    from screwdq import codegen

    recs = codegen.count_records(10)
    if args.json:
        print(json.dumps(recs, indent=1))
    else:
        print(format_counts(recs))
    return 0


def _cmd_run(args) -> int:
    from screwdq.runtime import experiments

    out = args.out or os.path.join("out", args.experiment + (f"-{args.controller}" if args.controller else ""))
    experiments.get(args.experiment)           # an unknown name is reported first
    check_output(out, "output folder", True)
    options = {}
    if args.servo_lag is not None:
        options["servo_lag"] = args.servo_lag
    if args.noise is not None:
        options["noise"] = args.noise
    if args.position_only:
        options["position_only"] = True
    if args.mismatch:
        options["mismatch"] = True
    m = experiments.run(args.experiment, args.controller, args.duration, out, **options)
    print(f"{args.experiment} → {out}/metrics.json")
    runs = m.get("runs")
    if isinstance(runs, dict) and "controller" not in m.get("runs", {}):
        for label, r in runs.items():
            if isinstance(r, dict):
                keys = [k for k in r if isinstance(r[k], float) and (k.endswith("_rms") or "final" in k)]
                print(f"  {label}: " + ", ".join(f"{k} {r[k]:.3g}" for k in keys[:8]))
    elif "controller" in m:
        keys = [k for k in m if isinstance(m[k], float) and k.endswith(("_rms", "_max"))]
        print("  " + ", ".join(f"{k} {m[k]:.3g}" for k in keys))
    return 0


def _cmd_bench(args) -> int:
    from screwdq.verify.bench import format_table, run_bench
    from screwdq.verify.run import write_json_atomic

    res = run_bench(quick=args.quick, say=lambda m: print(f"· {m}", file=sys.stderr))
    print(format_table(res))
    if args.json:
        write_json_atomic(args.json, [{k: r[k] for k in ("name", "ours_ns", "pinocchio_ns", "ratio")}
                                      | {k: v for k, v in r.items()
                                         if k not in ("name", "ours_ns", "pinocchio_ns", "ratio")}
                                      for r in res["rows"]])
    return 0


def _cmd_report(args) -> int:
    from screwdq.verify.report import report

    return report(args.out, quick=args.quick)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="screwdq", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    v = sub.add_parser("verify", help="check kinematics against Pinocchio, finite differences and the thesis tables")
    v.add_argument("--model", help="built-in model or screw-table YAML (default: all built-in chains)")
    v.add_argument("--samples", type=int, default=1000, help="configurations per check (default 1000)")
    v.add_argument("--json", metavar="FILE", help="write the machine-readable report here")
    v.set_defaults(func=_cmd_verify)

    g = sub.add_parser("generate", help="write the generated C (per model: .c, .h, manifest, build files)")
    g.add_argument("--model", help="one target: a built-in model or a screw-table YAML (default: every built-in model)")
    g.add_argument("--out", metavar="DIR", help="output folder (default: generated/ of the source tree)")
    g.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 when the files on disk differ from a fresh generation")
    g.set_defaults(func=_cmd_generate)

    c = sub.add_parser("count", help="operation counts of the generated functions beside Table 2.1")
    c.add_argument("--json", action="store_true", help="print a JSON list of records instead")
    c.set_defaults(func=_cmd_count)

    r = sub.add_parser("run", help="run an experiment in MuJoCo (writes DIR/metrics.json and PNG plots)")
    r.add_argument("experiment", metavar="EXPERIMENT")
    r.add_argument("--controller", help="dq or conventional (default: the experiment's first)")
    r.add_argument("--duration", type=float, metavar="S", help="task duration in seconds")
    r.add_argument("--out", metavar="DIR", help="output folder (default out/EXPERIMENT-CONTROLLER)")
    r.add_argument("--servo-lag", type=float, metavar="X", help="scale the simulated servo lag (CTS runs)")
    r.add_argument("--noise", type=float, metavar="RAD", help="encoder noise std on the joint readings")
    r.add_argument("--position-only", action="store_true", help="thumb-index: the position-only relative task")
    r.add_argument("--mismatch", action="store_true",
                   help="rac-screw: plant masses/inertias ±10 %% and damping unknown to the controller")
    r.set_defaults(func=_cmd_run)

    b = sub.add_parser("bench", help="time the generated C against Pinocchio's C++ (one process, one run)")
    b.add_argument("--json", metavar="FILE", help="write records {name, ours_ns, pinocchio_ns, ratio}")
    b.add_argument("--quick", action="store_true", help="fewer repeats")
    b.set_defaults(func=_cmd_bench)

    rp = sub.add_parser("report", help="verify, count, bench and every experiment into one HTML page")
    rp.add_argument("--out", default="report", metavar="DIR", help="output folder (default ./report)")
    rp.add_argument("--quick", action="store_true", help="shortest durations, fewer samples")
    rp.set_defaults(func=_cmd_report)

    m = sub.add_parser("model", help="screw table (YAML) of a serial chain of a URDF")
    m.add_argument("--urdf", required=True, metavar="FILE")
    m.add_argument("--base", required=True, metavar="LINK")
    m.add_argument("--tip", required=True, metavar="LINK")
    m.add_argument("--name", help="model name (default from the file and links)")
    m.add_argument("--out", metavar="FILE", help="write the YAML here instead of stdout")
    m.set_defaults(func=_cmd_model)
    return p


#: Output locations each command takes: (argument, is a folder).  Checked before any work.
OUTPUTS = {"verify": [("json", False)], "generate": [("out", True)], "run": [("out", True)],
           "bench": [("json", False)], "model": [("out", False)], "report": [("out", True)]}


def check_output(path: str, what: str, folder: bool) -> None:
    """InputError (exit 2, before any work) when ``path`` cannot be written as a file/folder."""
    target = os.path.abspath(path)
    if folder and os.path.exists(target) and not os.path.isdir(target):
        raise InputError(f"{what} {path} exists and is not a folder")
    if not folder and os.path.isdir(target):
        raise InputError(f"{what} {path} is a folder, not a file")
    p = target if folder else os.path.dirname(target)
    while not os.path.exists(p):
        p = os.path.dirname(p)
    if not os.path.isdir(p):
        raise InputError(f"{what} {path}: {p} is not a folder")
    if not os.access(p, os.W_OK):
        raise InputError(f"{what} {path}: folder {p} is not writable")


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        for name, folder in OUTPUTS.get(args.command, []):
            if getattr(args, name, None):
                check_output(getattr(args, name), f"--{name}", folder)
        return args.func(args)
    except InputError as exc:
        print(f"screwdq: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
