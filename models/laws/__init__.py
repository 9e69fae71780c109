"""Control laws: one file per law, one registry (thesis §2.4, §4.3).

A :class:`Law` is a controller: its name (what ``screwdq run --controller``
takes and what its generated C function is named after), its default gains (a
NamedTuple whose fields give the order of the ``gains`` input), the symbolic
step, the thesis equations it implements, and what its outputs mean.  Every
law belongs to a :class:`Family`, which fixes the signature of the step:

``cts``
    a dual-arm kinematic step (chapter 2), generated as
    ``cts_step_<law>(q, stick_r, stick_t, x_abs_d, x_rel_d, gains) → (J, xi, x_abs, x_rel)``;
    ``law.step(terms, x_abs_d, x_rel_d, gains) → (J, ξ)`` with ``terms`` the
    :class:`~screwdq.symbolic.cts.CTSTerms` of the arm pair.  Built by
    :attr:`screwdq.models.dual_arm.DualArmModel.control_functions`.
``rac``
    a single-chain resolved-acceleration step (chapter 4), generated as
    ``rac_<law>_step(q, dq, x_d, xi_d, xid_d, gains, q_rest) → (tau, ddq, a_cmd, e, w_e)``;
    ``law.step(ctx, gains) → RACTask`` with ``ctx`` a :class:`RACContext`;
    :func:`screwdq.models.control.rac_step_function` adds the joint
    accelerations (4.6) and the torques (4.7).  Its gains end with ``mu``
    (damping of the pseudo-inverse), ``k_p``, ``k_d`` (null-space posture gains).

A new law is a new module in this folder that calls :func:`register`; the
dual-arm and chain control functions, ``screwdq generate`` and ``screwdq run
--controller`` pick it up.  Built-in laws come first, in a fixed order (the
first of a family is the default controller); other modules are loaded in
name order.

>>> names("cts")
('dq', 'dq_as_printed', 'conventional')
>>> law = get("rac", "dq")
>>> law.function_name, law.gains._fields
('rac_dq_step', ('lambda_p', 'lambda_v', 'mu', 'k_p', 'k_d'))
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field
from typing import Any, Callable, NamedTuple

from screwdq.errors import InputError


@dataclass(frozen=True)
class Family:
    """The signature shared by the laws of one kind: inputs, outputs, what they mean."""

    name: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    pattern: str                     #: C/CasADi function name, ``pattern.format(law_name)``
    meanings: dict = field(default_factory=dict)   #: input/output name → meaning (generated headers)


CTS = Family(
    "cts", ("q", "stick_r", "stick_t", "x_abs_d", "x_rel_d", "gains"), ("J", "xi", "x_abs", "x_rel"),
    "cts_step_{}",
    {"x_abs_d": "desired absolute pose, UDQ in the base frame",
     "x_rel_d": "desired relative pose, UDQ in the reference-tip frame",
     "gains": "[lambda_abs_o, lambda_abs_p, lambda_rel_o, lambda_rel_p] (Table 2.5)",
     "J": "task Jacobian 12xn: [absolute; relative] rows",
     "xi": "task twist command 12: [absolute; relative]",
     "x_abs": "current absolute pose (2.23-2.27)", "x_rel": "current relative pose (2.17)"})

RAC = Family(
    "rac", ("q", "dq", "x_d", "xi_d", "xid_d", "gains", "q_rest"), ("tau", "ddq", "a_cmd", "e", "w_e"),
    "rac_{}_step",
    {"gains": "DQ: [lambda_P, lambda_V, mu, k_p, k_d]; conventional: [lambda_Pp, lambda_Vp, lambda_Po, "
              "lambda_Vo, mu, k_p, k_d]",
     "a_cmd": "commanded acceleration: DQ spatial [dw; dv_o] (4.39); conventional classical [alpha; a_ee]",
     "e": "pose error: DQ 2 ln x_e = [theta l; theta m + d l]; conventional [quaternion vector error; p_e]",
     "w_e": "velocity error: DQ error twist (4.36); conventional [w_e; dp_e]"})

FAMILIES = {f.name: f for f in (CTS, RAC)}


class RACContext(NamedTuple):
    """What a ``rac`` law's step receives: the chain and its state, all SX (base frame)."""

    screws: Any        #: joint screws at home, 6×n (A.51)
    types: tuple       #: joint types
    home: Any          #: home pose x_ee0 (A.51)
    q: Any             #: joint positions (n)
    dq: Any            #: joint velocities (n)
    x_c: Any           #: current EE pose (A.51)
    J: Any             #: screw Jacobian 6×n (A.56), twists [ω; v_o]
    Jdot_dq: Any       #: J̇ q̇ (4.41)
    xi_c: Any          #: current twist J q̇
    x_d: Any           #: desired pose
    xi_d: Any          #: desired twist [ω; v_o]
    xid_d: Any         #: desired twist derivative


class RACTask(NamedTuple):
    """What a ``rac`` law's step returns: the task it resolves and its commanded acceleration."""

    J: Any             #: task Jacobian 6×n in the coordinates of ``a_cmd``
    bias: Any          #: J̇ q̇ in the same coordinates (4.6)
    a_cmd: Any         #: commanded task acceleration
    e: Any             #: pose error (6)
    w_e: Any           #: velocity error (6)


@dataclass(frozen=True)
class Law:
    """One controller: name, family, default gains, the symbolic step, equations, meanings.

    ``gains`` is a NamedTuple instance: its values are the defaults (thesis
    tables), its fields name the entries of the ``gains`` input in order.
    ``meanings`` overrides the family's input/output meanings in generated
    headers.  ``as_printed``: the step exactly as printed in the thesis where it
    differs (kept to measure an erratum; not generated).  ``error_dynamics``:
    ``gains → (Λ_P, Λ_V)``, the 6-diagonals of the closed loop the law is designed
    for, ``ẇ_e + Λ_V w_e + Λ_P e = 0`` (``rac`` laws; checked by verify).
    """

    name: str
    family: Family
    gains: tuple
    step: Callable
    doc: str
    equations: tuple[str, ...] = ()
    meanings: dict = field(default_factory=dict)
    as_printed: Callable | None = None
    error_dynamics: Callable | None = None

    @property
    def function_name(self) -> str:
        """Name of the generated function (``cts_step_dq``, ``rac_dq_step``, …)."""
        return self.family.pattern.format(self.name)

    @property
    def gain_names(self) -> tuple[str, ...]:
        return tuple(self.gains._fields)

    def gains_of(self, values) -> tuple:
        """``values`` (a vector: list, array or CasADi column) as this law's gain record."""
        return type(self.gains)(*(values[i] for i in range(len(self.gains))))

    def io_meanings(self) -> dict:
        """Meanings of the step's inputs and outputs: the family's, then this law's overrides."""
        return {**self.family.meanings, **self.meanings}


_REGISTRY: dict[str, dict[str, Law]] = {f: {} for f in FAMILIES}


def register(law: Law) -> Law:
    """Add a law to its family (ValueError for a duplicate name or malformed gains)."""
    if law.family.name not in FAMILIES or FAMILIES[law.family.name] is not law.family:
        raise ValueError(f"law {law.name!r}: unknown family {law.family!r}")
    if not law.name.isidentifier():
        raise ValueError(f"law name {law.name!r} must be an identifier (it names a C function)")
    if law.name in _REGISTRY[law.family.name]:
        raise ValueError(f"{law.family.name} law {law.name!r} is registered twice")
    if not (isinstance(law.gains, tuple) and hasattr(law.gains, "_fields")):
        raise ValueError(f"law {law.name!r}: gains must be a NamedTuple of default values")
    if law.family is RAC and law.gains._fields[-3:] != ("mu", "k_p", "k_d"):
        raise ValueError(f"rac law {law.name!r}: gains must end with mu, k_p, k_d")
    _REGISTRY[law.family.name][law.name] = law
    return law


def _family(family: str) -> dict[str, Law]:
    if family not in _REGISTRY:
        raise InputError(f"unknown control-law family {family!r} (expected one of {', '.join(FAMILIES)})")
    return _REGISTRY[family]


def laws(family: str) -> tuple[Law, ...]:
    """The laws of a family in registration order (the first is the default controller)."""
    return tuple(_family(family).values())


def names(family: str) -> tuple[str, ...]:
    """The controller names of a family, default first."""
    return tuple(_family(family))


def get(family: str, name: str) -> Law:
    """One law; InputError naming the known ones for an unknown name."""
    reg = _family(family)
    if name not in reg:
        raise InputError(f"unknown {family} controller {name!r} (expected one of {', '.join(reg)})")
    return reg[name]


#: Built-in law modules, in the order their laws are offered (defaults first).
BUILTIN = ("cts_dq", "cts_conventional", "rac_dq", "rac_conventional")


def _load() -> None:
    for mod in BUILTIN:
        importlib.import_module(f"{__name__}.{mod}")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name not in BUILTIN and not info.name.startswith("_"):
            importlib.import_module(f"{__name__}.{info.name}")


_load()

__all__ = ["BUILTIN", "CTS", "FAMILIES", "Family", "Law", "RAC", "RACContext", "RACTask", "get", "laws",
           "names", "register"]
