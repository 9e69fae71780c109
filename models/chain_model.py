"""A serial chain built from a screw table and the symbolic chain functions.

:class:`ChainModel` pairs the constant :class:`~screwdq.models.screw_table.ScrewTable`
(like Pinocchio's ``Model``) with CasADi ``Function`` objects of
:mod:`screwdq.symbolic.chain` in which the table's constants are folded
(the *specialised* graphs).  It evaluates them numerically; the same graphs are
what the code generator emits.  An *evaluator* may replace the CasADi VM: any
callable ``evaluator(function, *inputs) → [output arrays]`` over the same
function names, e.g. the compiled generated C (:func:`screwdq.codegen.clib.c_chain`,
or ``screwdq.load(name, backend="c")``).
"""
from __future__ import annotations

from typing import Callable

import casadi as ca
import numpy as np

from screwdq.errors import InputError
from screwdq.symbolic import chain as sc

from .screw_table import ScrewTable

#: Specialised graphs round constants within this of 0/±1 (:func:`screwdq.symbolic.chain.snap`).
SNAP_TOL = sc.SNAP_TOL

#: The chain functions every model exports (name → inputs, outputs).
FUNCTIONS = {
    "fk": (("q",), ("x",)),
    "jacobian": (("q",), ("J",)),
    "conventional_jacobian": (("q",), ("J",)),
    "jacobian_dot": (("q", "dq"), ("Jdot",)),
    "fk_jacobian": (("q",), ("x", "J")),
}


def check_vector(x, n: int, owner: str, what: str = "q", detail: str = "") -> np.ndarray:
    """``x`` as a float (n,) array, or a one-line InputError ``owner: what …`` (not numbers,
    a wrong length — ``detail`` says what the n entries are — or NaN/Inf).

    >>> check_vector([0, 1], 2, "arm").tolist()
    [0.0, 1.0]
    >>> check_vector([0, 1], 3, "arm", "dq", " (2 + 1)")
    Traceback (most recent call last):
    ...
    screwdq.errors.InputError: arm: dq must have 3 entries (2 + 1), got shape (2,)
    """
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{owner}: {what} must be numbers") from None
    if a.ndim != 1 or a.shape[0] != n:
        raise InputError(f"{owner}: {what} must have {n} entries{detail}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{owner}: {what} contains NaN or Inf")
    return a


def chain_outputs(S, types, home, q, dq, frame=None) -> dict:
    """The expressions of :data:`FUNCTIONS` for one set of chain inputs (SX or DM)."""
    return {
        "fk": [sc.forward_kinematics(S, types, home, q, frame)],
        "jacobian": [sc.screw_jacobian(S, types, q, frame)],
        "conventional_jacobian": [sc.conventional_jacobian(S, types, home, q, frame)],
        "jacobian_dot": [sc.jacobian_dot(S, types, q, dq, frame)],
        "fk_jacobian": list(sc.fk_jacobian(S, types, home, q, frame)),
    }


class ChainModel:
    """Forward kinematics and Jacobians of one serial chain (SPEC §11).

    ``fk(q)`` → (8,) UDQ ``[r; d]``; ``jacobian(q)`` → (6, n) screw Jacobian,
    twist ``[ω; v_o]``; ``conventional_jacobian(q)`` → (6, n), ``[ω; v_ee]``;
    ``jacobian_dot(q, dq)`` → (6, n).  ``q`` in rad (revolute) or m (prismatic),
    measured from the home configuration.  Numbers come from the specialised
    Functions (:meth:`graphs`), or from ``evaluator(function, *inputs)`` when given.
    """

    def __init__(self, table: ScrewTable, evaluator: Callable | None = None):
        if evaluator is not None and not callable(evaluator):
            raise InputError(f"evaluator must be callable(function, *inputs), got {type(evaluator).__name__}")
        self.table = table
        self.evaluator = evaluator

    # -- constant data --------------------------------------------------------
    @property
    def name(self) -> str:
        return self.table.name

    @property
    def n(self) -> int:
        return self.table.n

    @property
    def joint_names(self) -> list[str]:
        return self.table.joint_names

    @property
    def lower(self) -> np.ndarray:
        return self.table.lower

    @property
    def upper(self) -> np.ndarray:
        return self.table.upper

    def __repr__(self) -> str:
        return f"ChainModel({self.name!r}, n={self.n}, base={self.table.base!r}, tip={self.table.tip!r})"

    # -- symbolic graphs: what is evaluated and what codegen emits ------------
    @property
    def functions(self) -> dict[str, ca.Function]:
        """The specialised Functions of :data:`FUNCTIONS` (= ``graphs("specialised")``)."""
        return self.graphs("specialised")

    def graphs(self, mode: str = "specialised", snap: float = SNAP_TOL) -> dict:
        """``{function: casadi.Function}`` of :data:`FUNCTIONS` for code generation (CSE on).

        ``generic``: screws (6×n) and home pose (8) are run-time inputs ``S``,
        ``x0`` after ``q`` (and ``dq``): the thesis' cost model, only n and the
        joint types are fixed.  ``specialised``: this table's constants folded,
        expressed in whichever of the base frame and the home end-effector frame
        needs fewer operations (:func:`~screwdq.symbolic.chain.express_in_frame`),
        constants within ``snap`` of 0/±1 rounded (:data:`SNAP_TOL`).
        """
        if mode == "generic":
            return generic_functions(self.types_key, self.n)
        if mode != "specialised":
            raise InputError(f"unknown code-generation mode {mode!r} (expected 'generic' or 'specialised')")
        return self._specialised(float(snap))[1]

    @property
    def types_key(self) -> tuple:
        return tuple(self.table.types)

    def specialised_frame(self, snap: float = SNAP_TOL) -> str:
        """``base`` or ``home``: the frame the specialised graphs fold the screws in."""
        return self._specialised(float(snap))[0]

    def specialised_screws(self, snap: float = SNAP_TOL) -> tuple:
        """``(S, x0, F)`` as the specialised graphs fold them: screws and home pose seen from
        the frame ``F`` (``None``: the base; else the home pose), constants snapped."""
        return self._in_frame(self.specialised_frame(snap), float(snap))

    def _in_frame(self, frame: str, snap: float) -> tuple:
        S, home = ca.DM(self.table.screws), ca.DM(self.table.home)
        F = None if frame == "base" else home
        if F is not None:
            S, home = sc.express_in_frame(S, home, F)
        return sc.snap(ca.DM(S), snap), sc.snap(ca.DM(home), snap), F

    def _specialised(self, snap):
        cache = self.__dict__.setdefault("_spec_cache", {})
        if snap in cache:
            return cache[snap]
        q = ca.SX.sym("q", self.n)
        dq = ca.SX.sym("dq", self.n)
        types = self.table.types
        best = None
        for name in ("base", "home"):
            Sf, hf, F = self._in_frame(name, snap)
            outs = chain_outputs(Sf, types, hf, q, dq, F)
            fns = _functions(outs, q, dq, None, None)
            cost = fns["fk_jacobian"].n_instructions() + fns["jacobian_dot"].n_instructions()
            if best is None or cost < best[0]:
                best = (cost, name, fns)
        cache[snap] = (best[1], best[2])
        return cache[snap]

    # -- numeric evaluation ----------------------------------------------------
    def check_q(self, q, what: str = "q") -> np.ndarray:
        """Return ``q`` as a float (n,) array; InputError for a wrong length or NaN/Inf."""
        return check_vector(q, self.n, self.name, what)

    def check_limits(self, q, tol: float = 0.0) -> np.ndarray:
        """Like :meth:`check_q`, and InputError when a joint leaves its position limits."""
        a = self.check_q(q)
        bad = np.flatnonzero((a < self.lower - tol) | (a > self.upper + tol))
        if bad.size:
            i = int(bad[0])
            raise InputError(f"{self.name}: joint {self.joint_names[i]!r} at {a[i]:.6g} is outside "
                             f"its limits [{self.lower[i]:.6g}, {self.upper[i]:.6g}]")
        return a

    def _eval(self, name, *args) -> list[np.ndarray]:
        if self.evaluator is not None:
            return self.evaluator(name, *args)
        return [np.array(v) for v in self.functions[name].call([ca.DM(a) for a in args])]

    def fk(self, q) -> np.ndarray:
        """End-effector pose UDQ (A.51), shape (8,)."""
        return self._eval("fk", self.check_q(q))[0].reshape(8)

    def jacobian(self, q) -> np.ndarray:
        """Screw Jacobian (A.55), shape (6, n), rows ``[ω; v_o]``."""
        return self._eval("jacobian", self.check_q(q))[0].reshape(6, self.n)

    def conventional_jacobian(self, q) -> np.ndarray:
        """Conventional Jacobian (A.68), shape (6, n), rows ``[ω; v_ee]``."""
        return self._eval("conventional_jacobian", self.check_q(q))[0].reshape(6, self.n)

    def jacobian_dot(self, q, dq) -> np.ndarray:
        """Time derivative of the screw Jacobian (4.41), shape (6, n)."""
        return self._eval("jacobian_dot", self.check_q(q), self.check_q(dq, "dq"))[0].reshape(6, self.n)


def _functions(outs: dict, q, dq, S, home) -> dict[str, ca.Function]:
    """CasADi Functions (CSE on) from :func:`chain_outputs`; generic ones take ``S``, ``x0`` too."""
    fns = {}
    for name, (ins, outn) in FUNCTIONS.items():
        syms = {"q": q, "dq": dq}
        args = [syms[k] for k in ins]
        names = list(ins)
        if S is not None:
            args += [S, home]
            names += ["S", "x0"]
        fns[name] = ca.Function(name, args, outs[name], names, list(outn), {"cse": True})
    return fns


_GENERIC: dict = {}


def generic_functions(types: tuple, n: int) -> dict[str, ca.Function]:
    """Generic chain Functions for joint types ``types``: screws and home pose are inputs."""
    key = tuple(types)
    if len(key) != n:
        raise InputError(f"{n} joints but {len(key)} joint types")
    if key not in _GENERIC:
        q = ca.SX.sym("q", n)
        dq = ca.SX.sym("dq", n)
        S = ca.SX.sym("S", 6, n)
        home = ca.SX.sym("x0", 8)
        _GENERIC[key] = _functions(chain_outputs(S, list(key), home, q, dq), q, dq, S, home)
    return _GENERIC[key]
