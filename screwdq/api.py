"""The user-facing loaders: a robot evaluated by CasADi or by its generated C.

``load`` and ``load_dual`` are :func:`screwdq.models.load` and
:func:`screwdq.models.load_dual` with a ``backend``: ``"casadi"`` (or ``"python"``: in this
process, no compiler) evaluates the specialised CasADi Functions, ``"c"`` the same Functions
as generated C
(:mod:`screwdq.codegen.clib`: compiled on first use into ``~/.cache/screwdq`` or
``$SCREWDQ_CACHE``).  Both give the same model classes; the C backend only
injects the compiled library as the model's evaluator.  This module sits above
``models`` and ``codegen`` because the model layer must not import code generation.
"""
from __future__ import annotations

from screwdq import models
from screwdq.codegen.clib import c_chain, c_dual
from screwdq.errors import InputError
from screwdq.models import ChainModel, DualArmModel

#: Evaluators a loaded model can use (``"python"`` is another name of ``"casadi"``).
BACKENDS = ("casadi", "python", "c")

__all__ = ["BACKENDS", "load", "load_dual"]


def _check_backend(backend: str) -> None:
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r} (expected one of {', '.join(BACKENDS)})")


def load(name_or_path, base: str | None = None, tip: str | None = None,
         backend: str = "casadi", arm: str | None = None) -> ChainModel:
    """A :class:`~screwdq.models.ChainModel`: a built-in name, a screw-table YAML, a URDF +
    ``base``/``tip`` (``erd:<path>`` inside example-robot-data), or ``arm`` of a robot file
    (its path or a shipped robot's name).

    ``backend="c"``: evaluated through the generated C of its specialised functions.
    """
    _check_backend(backend)
    model = models.load(name_or_path, base, tip, arm=arm)
    return c_chain(model) if backend == "c" else model


def load_dual(name: str, sticks=None, backend: str = "casadi") -> DualArmModel:
    """A :class:`~screwdq.models.DualArmModel`: a built-in dual arm or the ``dual:`` pair of a
    robot file (path or shipped robot's name); ``backend="c"``: CTS functions and both chains
    evaluated through the generated C."""
    _check_backend(backend)
    dual = models.load_dual(name, sticks)
    return c_dual(dual) if backend == "c" else dual
