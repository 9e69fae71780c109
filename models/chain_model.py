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


class ChainModel:
    """Forward kinematics and Jacobians of one serial chain (SPEC §11).

    ``fk(q)`` → (8,) UDQ ``[r; d]``; ``jacobian(q)`` → (6, n) screw Jacobian,
    twist ``[ω; v_o]``; ``conventional_jacobian(q)`` → (6, n), ``[ω; v_ee]``;
    ``jacobian_dot(q, dq)`` → (6, n).  ``q`` in rad (revolute) or m (prismatic),
    measured from the home configuration.
    """

    def __init__(self, table: ScrewTable):
        self.table = table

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

    def fk(self, q) -> np.ndarray:
        """End-effector pose UDQ (A.51), shape (8,)."""
        return np.array(self.functions["fk"](self.check_q(q))).reshape(8)

    def jacobian(self, q) -> np.ndarray:
        """Screw Jacobian (A.55), shape (6, n), rows ``[ω; v_o]``."""
        return np.array(self.functions["jacobian"](self.check_q(q)))

    def conventional_jacobian(self, q) -> np.ndarray:
        """Conventional Jacobian (A.68), shape (6, n), rows ``[ω; v_ee]``."""
        return np.array(self.functions["conventional_jacobian"](self.check_q(q)))

    def jacobian_dot(self, q, dq) -> np.ndarray:
        """Time derivative of the screw Jacobian (4.41), shape (6, n)."""
        return np.array(self.functions["jacobian_dot"](self.check_q(q), self.check_q(dq, "dq")))
