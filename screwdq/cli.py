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


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="screwdq", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    v = sub.add_parser("verify", help="check kinematics against Pinocchio, finite differences and the thesis tables")
    v.add_argument("--model", help="built-in model or screw-table YAML (default: all built-in chains)")
    v.add_argument("--samples", type=int, default=1000, help="configurations per check (default 1000)")
    v.add_argument("--json", metavar="FILE", help="write the machine-readable report here")
    v.set_defaults(func=_cmd_verify)

    m = sub.add_parser("model", help="screw table (YAML) of a serial chain of a URDF")
    m.add_argument("--urdf", required=True, metavar="FILE")
    m.add_argument("--base", required=True, metavar="LINK")
    m.add_argument("--tip", required=True, metavar="LINK")
    m.add_argument("--name", help="model name (default from the file and links)")
    m.add_argument("--out", metavar="FILE", help="write the YAML here instead of stdout")
    m.set_defaults(func=_cmd_model)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        print(f"screwdq: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
