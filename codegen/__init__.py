"""screwdq.codegen — symbolic functions → embeddable C with exact operation counts (SPEC §7).

* :func:`library_files` turns any list of named SX Functions (:class:`Entry` or
  ``(name, casadi.Function, doc)`` tuples) into the files of one C library;
* :data:`TARGETS` lists what ``screwdq generate`` writes to ``generated/<name>/``:
  every built-in chain model (FK, screw and conventional Jacobian, J̇, FK+J, each
  *specialised* and *generic*).  Later layers add their own functions with
  :func:`register_functions` (more functions for an existing target) or
  :func:`register_target` (a new library, e.g. a dual arm);
* :func:`count_ops` reads the operation counts from the SX instruction list.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Callable

from screwdq.errors import InputError

from .emit import Entry, c_identifier, library_files, stale_files, write_atomic
from .ops import KINDS, count_ops, thesis_fk, thesis_jacobian

__all__ = ["Entry", "KINDS", "TARGETS", "Target", "count_ops", "count_records", "default_out",
           "generate", "library_files", "register_functions", "register_target", "target_files",
           "thesis_fk", "thesis_jacobian"]


@dataclass
class Target:
    """One generated library: ``build()`` → ``(entries, manifest_extra, notes, example_c)``."""

    name: str
    build: Callable


TARGETS: dict[str, Target] = {}
_EXTRA: dict[str, list[Callable]] = {}


def register_target(name: str, build: Callable) -> None:
    """Add a library to ``screwdq generate``; ``build()`` returns
    ``(entries, manifest_extra: dict, notes: str, example_c: str | None)``."""
    TARGETS[name] = Target(name, build)


def register_functions(target: str, factory: Callable) -> None:
    """Add functions to an existing target: ``factory()`` returns a list of entries."""
    _EXTRA.setdefault(target, []).append(factory)


def _chain_target(name: str, source: str | None = None) -> Callable:
    def build():
        from screwdq import models

        from .chains import chain_entries, example_source

        m = models.load(source or name)
        prefix = f"sdq_{c_identifier(name)}"
        t = m.table
        extra = {"model": name, "n": m.n, "joint_names": m.joint_names, "joint_types": t.types,
                 "base": t.base, "tip": t.tip, "source_hash": t.digest(),
                 "specialised_frame": m.specialised_frame()}
        notes = (f"Model {name}: {m.n} joints ({', '.join(m.joint_names)}), base link {t.base}, "
                 f"tip link {t.tip}.\nScrew-table SHA-256: {t.digest()}.\n"
                 "Specialised functions fold this model's constants (axes expressed in the "
                 f"{m.specialised_frame()} frame,\nconstants within 1e-14 of 0 or +-1 rounded); "
                 "FN_generic take the screws S and home pose x0 at run time.")
        return chain_entries(m), extra, notes, example_source(prefix, m)
    return build


def _dual_target(name: str) -> Callable:
    def build():
        from screwdq import models

        d = models.load_dual(name)
        extra = {"model": name, "n": d.n, "joint_names": d.joint_names,
                 "reference": d.ref.name, "tool": d.tool.name,
                 "source_hash": d.ref.table.digest() + ":" + d.tool.table.digest()}
        notes = (f"Dual arm {name}: reference {d.ref.name} ({d.n_ref} joints), tool {d.tool.name} "
                 f"({d.n_tool} joints); q = [q_ref; q_tool].\nCooperative task space of thesis "
                 "chapter 2 at the virtual-stick tips (sticks are inputs), and the whole CTS control "
                 "steps (DQ and conventional).")
        from screwdq.symbolic.trajectory import SETPOINT_MEANINGS, setpoint_functions

        sp = [(k, f, f"screw-task set-point, {'linear (2.38)' if 'linear' in k else 'cubic (4.42-4.43)'} "
                     "profile: pose, twist, twist rate", SETPOINT_MEANINGS)
              for k, f in setpoint_functions().items()]
        return d.codegen_entries() + sp, extra, notes, None
    return build


def _hand_target(name: str) -> Callable:
    def build():
        from screwdq.models.ar10 import PARAMS_FILE, hand_functions

        entries = [(k, f, f"AR10 hand: {k.replace('_', ' ')} (thesis chapter 3, models/ar10/ar10.yaml)")
                   for k, f in hand_functions()]
        with open(PARAMS_FILE, "rb") as fh:
            import hashlib
            digest = hashlib.sha256(fh.read()).hexdigest()
        notes = ("AR10 hand (index finger with the crossed four-bar, thumb with skew axes) and the hand on "
                 "Baxter's right wrist;\ndimensions from models/ar10/ar10.yaml (SHA-256 " + digest + ").")
        return entries, {"model": name, "source_hash": digest}, notes, None
    return build


def _control_entries(name: str) -> Callable:
    def factory():
        from screwdq import models
        from screwdq.models.control import MEANINGS, control_functions

        from screwdq.symbolic.trajectory import SETPOINT_MEANINGS, setpoint_functions

        m = models.load(name)
        out = [Entry(k, f, f"{k.replace('_', ' ')}: dynamics / resolved-acceleration control of {name} "
                           "(thesis chapter 4; models/control.py)", MEANINGS, mode="specialised", n=m.n)
               for k, f in control_functions(m)]
        out += [Entry(k, f, f"screw-task set-point, {'linear (2.38)' if 'linear' in k else 'cubic (4.42-4.43)'} "
                            "profile: pose, twist, twist rate", SETPOINT_MEANINGS, mode="specialised", n=m.n)
                for k, f in setpoint_functions().items()]
        return out
    return factory


def _register_builtin():
    from screwdq.models import BUILTIN, BUILTIN_DUAL

    for name in BUILTIN:
        register_target(name, _chain_target(name))
        register_functions(name, _control_entries(name))
    for name in BUILTIN_DUAL:
        if name == "baxter_dual":
            register_target(name, _dual_target(name))
    register_target("ar10", _hand_target("ar10"))


_register_builtin()


def default_out() -> str:
    """``generated/`` at the top of the source tree (beside ``codegen/``)."""
    return os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "generated")


def _resolve(name: str) -> Target:
    """A registered target; a screw-table ``.yaml`` path becomes a chain target of its name."""
    if name in TARGETS:
        return TARGETS[name]
    if str(name).lower().endswith((".yaml", ".yml")):
        from screwdq import models

        table = models.load_table(name)
        return Target(table.name, _chain_target(table.name, name))
    raise InputError(f"unknown code-generation target {name!r} (known: {', '.join(TARGETS)}; "
                     "or a screw-table .yaml)")


def target_files(name: str) -> dict[str, bytes]:
    """The files of one target (a registered name or a screw-table YAML path), in memory."""
    target = _resolve(name)
    name = target.name
    entries, extra, notes, example = target.build()
    entries = list(entries)
    for factory in _EXTRA.get(name, []):
        entries += list(factory())
    return library_files(name, entries, notes=notes, manifest_extra=extra, example=example)


def generate(names=None, out: str | None = None, check: bool = False, say=print) -> int:
    """Write (or with ``check``, compare) ``out/<name>/`` for each target.

    Returns 0, or 1 when ``check`` finds a stale or missing file (nothing is written then).
    """
    out = out or default_out()
    names = list(names) if names else list(TARGETS)
    targets = [(n, _resolve(n).name) for n in names]  # bad names fail before any write
    status = 0
    for n, tname in targets:
        files = target_files(n)
        folder = os.path.join(out, c_identifier(tname))
        if check:
            bad = stale_files(folder, files)
            if bad:
                status = 1
                say(f"{folder}: stale: {', '.join(bad)}")
            else:
                say(f"{folder}: up to date ({len(files)} files)")
            continue
        for fname, data in sorted(files.items()):
            write_atomic(os.path.join(folder, fname), data)
        say(f"wrote {folder} ({len(files)} files)")
    return status


def count_records(max_n: int = 10, models=None) -> list[dict]:
    """Records ``{model, function, mode, n, mul, add, trig, sqrt, other}`` for ``screwdq count``.

    Generic all-revolute chains ``generic_n1`` … (FK, FK + screw Jacobian, and the
    thesis' scope of the same: home pose the identity, i.e. ``δ_1⋯δ_n``), then every
    function of every built-in model in both modes.
    """
    import casadi as ca

    from screwdq import models as M
    from screwdq.symbolic import chain as sc

    from .chains import MODES, generic_chain_functions

    recs = []

    def rec(model, function, mode, n, f):
        c = count_ops(f)
        recs.append({"model": model, "function": function, "mode": mode, "n": n,
                     **{k: c[k] for k in KINDS}})

    for n in range(1, max_n + 1):
        fns = generic_chain_functions(n)
        rec(f"generic_n{n}", "fk", "generic", n, fns["fk"])
        rec(f"generic_n{n}", "fk_jacobian", "generic", n, fns["fk_jacobian"])
        # Thesis scope (§A.5.2): n exponentials and n−1 products, no home-pose product.
        q = ca.SX.sym("q", n)
        S = ca.SX.sym("S", 6, n)
        types = ["revolute"] * n
        fk1 = sc.forward_kinematics(S, types, sc.IDENTITY, q)
        rec(f"generic_n{n}", "fk", "generic_home_identity", n,
            ca.Function("fk", [q, S], [fk1], {"cse": True}))
        rec(f"generic_n{n}", "fk_jacobian", "generic_home_identity", n,
            ca.Function("fk_jacobian", [q, S], list(sc.fk_jacobian(S, types, sc.IDENTITY, q)),
                        {"cse": True}))
    for name in (models or list(M.BUILTIN)):
        m = M.load(name)
        for mode in MODES:
            for fname, f in m.graphs(mode).items():
                rec(name, fname, mode, m.n, f)
    if models is None:  # every other generated function (dynamics, control, dual arm, hand): manifests
        import json

        seen = {(r["model"], r["function"]) for r in recs}
        for name in TARGETS:
            path = os.path.join(default_out(), c_identifier(name), "manifest.json")
            if not os.path.isfile(path):
                continue
            with open(path) as fh:
                man = json.load(fh)
            for r in man["functions"]:
                if (name, r["function"]) in seen:
                    continue
                recs.append({"model": name, "function": r["function"], "mode": r.get("mode") or "specialised",
                             "n": r.get("n") or man.get("n") or 0, **{k: r["counts"][k] for k in KINDS}})
    return recs
