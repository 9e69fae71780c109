"""A serial chain built from a screw table and the symbolic chain functions.

:class:`ChainModel` pairs the constant :class:`~screwdq.models.screw_table.ScrewTable`
(like Pinocchio's ``Model``) with CasADi ``Function`` objects of
:mod:`screwdq.symbolic.chain` in which the table's constants are folded
(the *specialised* graphs).  It evaluates them numerically; the same graphs are
what the code generator emits.
"""
from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from screwdq.errors import InputError
from screwdq.symbolic import chain as sc

from .screw_table import ScrewTable

#: Code-generation constants within this distance of 0 or ±1 are rounded to it
#: (:meth:`ChainModel.graphs`): the residue of expressing the screws in another
#: frame (and of the URDF composition) is ~1e-16 where the exact value is 0 or
#: ±1; rounding it lets the folded zeros vanish from the graph.  Genuine model
#: constants are larger (Baxter's URDF writes π/2 as 1.57079632679: its 4.9e-12
#: residues stay).
SNAP_TOL = 1e-14

#: The chain functions every model exports (name → inputs, outputs).
FUNCTIONS = {
    "fk": (("q",), ("x",)),
    "jacobian": (("q",), ("J",)),
    "conventional_jacobian": (("q",), ("J",)),
    "jacobian_dot": (("q", "dq"), ("Jdot",)),
    "fk_jacobian": (("q",), ("x", "J")),
}


def snap_constants(a, tol: float = SNAP_TOL) -> np.ndarray:
    """Round entries within ``tol`` of 0, 1 or −1 to it (exact zeros fold away in SX).

    >>> snap_constants([1e-17, 0.5, -0.999999999999999, 1 + 1e-15, 4.9e-12]).tolist()
    [0.0, 0.5, -1.0, 1.0, 4.9e-12]
    """
    a = np.array(a, dtype=float)
    for v in (0.0, 1.0, -1.0):
        a[np.abs(a - v) < tol] = v
    return a + 0.0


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
    measured from the home configuration.
    """

    def __init__(self, table: ScrewTable, backend: str = "casadi"):
        if backend not in ("casadi", "c"):
            raise InputError(f"unknown backend {backend!r} (expected 'casadi' or 'c')")
        self.table = table
        self.backend = backend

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

    # -- symbolic graphs (specialised: constants folded) ----------------------
    @cached_property
    def symbols(self) -> dict:
        """SX symbols ``q`` and ``dq`` and the specialised output expressions."""
        q = ca.SX.sym("q", self.n)
        dq = ca.SX.sym("dq", self.n)
        S = ca.DM(self.table.screws)
        home = ca.DM(self.table.home)
        types = self.table.types
        return {
            "q": q, "dq": dq,
            "fk": sc.forward_kinematics(S, types, home, q),
            "jacobian": sc.screw_jacobian(S, types, q),
            "conventional_jacobian": sc.conventional_jacobian(S, types, home, q),
            "jacobian_dot": sc.jacobian_dot(S, types, q, dq),
        }

    @cached_property
    def functions(self) -> dict[str, ca.Function]:
        s = self.symbols
        q, dq = s["q"], s["dq"]
        opts = {"cse": True}
        return {
            "fk": ca.Function("fk", [q], [s["fk"]], ["q"], ["x"], opts),
            "jacobian": ca.Function("jacobian", [q], [s["jacobian"]], ["q"], ["J"], opts),
            "conventional_jacobian": ca.Function("conventional_jacobian", [q],
                                                 [s["conventional_jacobian"]], ["q"], ["J"], opts),
            "jacobian_dot": ca.Function("jacobian_dot", [q, dq], [s["jacobian_dot"]],
                                        ["q", "dq"], ["Jdot"], opts),
        }

    # -- graphs for code generation ------------------------------------------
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

    def _specialised(self, snap):
        cache = self.__dict__.setdefault("_spec_cache", {})
        if snap in cache:
            return cache[snap]
        q = ca.SX.sym("q", self.n)
        dq = ca.SX.sym("dq", self.n)
        types = self.table.types
        S = ca.DM(self.table.screws)
        home = ca.DM(self.table.home)
        best = None
        for name, F in (("base", None), ("home", home)):
            if F is None:
                Sf, hf = S, home
            else:
                Sf, hf = sc.express_in_frame(S, home, F)
            Sf = ca.DM(snap_constants(Sf, snap) if snap > 0 else np.array(Sf))
            hf = ca.DM(snap_constants(hf, snap) if snap > 0 else np.array(hf))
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
        try:
            a = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{self.name}: {what} must be numbers") from None
        if a.ndim != 1 or a.shape[0] != self.n:
            raise InputError(f"{self.name}: {what} must have {self.n} entries, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise InputError(f"{self.name}: {what} contains NaN or Inf")
        return a

    def check_limits(self, q, tol: float = 0.0) -> np.ndarray:
        """Like :meth:`check_q`, and InputError when a joint leaves its position limits."""
        a = self.check_q(q)
        bad = np.flatnonzero((a < self.lower - tol) | (a > self.upper + tol))
        if bad.size:
            i = int(bad[0])
            raise InputError(f"{self.name}: joint {self.joint_names[i]!r} at {a[i]:.6g} is outside "
                             f"its limits [{self.lower[i]:.6g}, {self.upper[i]:.6g}]")
        return a

    @cached_property
    def clib(self):
        """The generated C of this model (specialised), compiled on first use (backend ``c``)."""
        from screwdq.runtime.clib import load_model_library  # runtime sits above models

        return load_model_library(self)

    def _eval(self, name, *args):
        if self.backend == "c":
            return self.clib.call(name, *args)
        return [np.array(v) for v in self.functions[name](*args)] if name == "fk_jacobian" \
            else [np.array(self.functions[name](*args))]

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
