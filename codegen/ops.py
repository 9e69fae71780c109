"""Operation counts of a CasADi SX Function, read from its instruction list (SPEC §7).

Classes: ``mul`` (×, ÷, x², 2·x, 1/x), ``add`` (+, −, unary −), ``trig`` (sin,
cos, tan, asin, acos, atan, atan2), ``sqrt``, ``other`` (comparisons, branches,
fabs, exp, pow, …).  Inputs, outputs and constants are not operations.  The
Function should be built with ``cse=True`` so that every shared subexpression
is counted once; each counted instruction is one statement of the emitted C.
"""
from __future__ import annotations

import casadi as ca

KINDS = ("mul", "add", "trig", "sqrt", "other")

_NAMES = {getattr(ca, k): k[3:] for k in dir(ca) if k.startswith("OP_")}
_KIND = {}
for _op in ("MUL", "DIV", "SQ", "TWICE", "INV"):
    _KIND[getattr(ca, "OP_" + _op)] = "mul"
for _op in ("ADD", "SUB", "NEG"):
    _KIND[getattr(ca, "OP_" + _op)] = "add"
for _op in ("SIN", "COS", "TAN", "ASIN", "ACOS", "ATAN", "ATAN2"):
    _KIND[getattr(ca, "OP_" + _op)] = "trig"
_KIND[ca.OP_SQRT] = "sqrt"
_SKIP = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}


def count_ops(f: ca.Function, detail: bool = False) -> dict:
    """``{mul, add, trig, sqrt, other}`` of an SX Function (and ``ops`` per opcode if ``detail``).

    >>> x = ca.SX.sym("x", 2)
    >>> f = ca.Function("f", [x], [ca.sin(x[0]) * x[1] + x[0] / x[1] - ca.sqrt(x[1])], {"cse": True})
    >>> count_ops(f)
    {'mul': 2, 'add': 2, 'trig': 1, 'sqrt': 1, 'other': 0}
    """
    if not f.is_a("SXFunction"):
        raise TypeError(f"{f.name()}: operation counts need an SX Function, got {f.class_name()}")
    counts = dict.fromkeys(KINDS, 0)
    ops: dict[str, int] = {}
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op in _SKIP:
            continue
        counts[_KIND.get(op, "other")] += 1
        if detail:
            name = _NAMES.get(op, str(op)).lower()
            ops[name] = ops.get(name, 0) + 1
    if detail:
        counts["ops"] = dict(sorted(ops.items()))
    return counts


# -- Table 2.1 of the thesis (DQwScrew rows, §A.5) ------------------------------------
def thesis_fk(n: int) -> dict:
    """Thesis FK cost (Table 2.1, §A.5.2): n screw exponentials and n−1 DQ products."""
    return {"mul": 61 * n - 48, "add": 43 * n - 40, "trig": 2 * n}


def thesis_jacobian(n: int) -> dict:
    """Thesis screw-Jacobian cost including FK (Table 2.1, §A.5.2)."""
    return {"mul": 157 * n - 144, "add": 123 * n - 120, "trig": 2 * n}
