"""Run the generated C from Python: compile once into a cache folder, call it with ctypes.

The library is built from the bytes :mod:`screwdq.codegen` produces (for a
built-in model the same bytes as ``generated/<model>/``), with the flags of the
generated Makefile (:data:`screwdq.codegen.emit.CFLAGS`) plus ``-shared -fPIC``,
into ``$SCREWDQ_CACHE`` or ``$XDG_CACHE_HOME/screwdq`` (default
``~/.cache/screwdq``; the system temp folder if that is not writable), one
sub-folder per SHA-256 of the sources.  Nothing is written inside the repository.

:func:`c_chain` gives a :class:`~screwdq.models.ChainModel` that evaluates
through its generated C: the model layer takes the compiled library as its
evaluator (:class:`CLibrary` is callable as ``lib(function, *inputs)``).
"""
from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shutil
import subprocess
import tempfile

import numpy as np

from screwdq import models
from screwdq.errors import InputError
from screwdq.models import ChainModel, DualArmModel

from . import TARGETS, Target, build_library, library_files, target_files
from . import _dual_library as dual_library
from .chains import chain_entries
from .emit import CFLAGS, STATUS


def cache_root() -> str:
    """The cache folder for compiled libraries (created if needed)."""
    env = os.environ.get("SCREWDQ_CACHE")
    candidates = [env] if env else []
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    candidates += [os.path.join(base, "screwdq"), os.path.join(tempfile.gettempdir(), "screwdq-cache")]
    for c in candidates:
        try:
            os.makedirs(c, exist_ok=True)
            if os.access(c, os.W_OK):
                return c
        except OSError:
            continue
    raise RuntimeError("no writable cache folder for compiled C (set SCREWDQ_CACHE)")


def compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc:
        raise RuntimeError("no C compiler found (install gcc or set CC)")
    return cc


def build_shared(files: dict[str, bytes], prefix: str) -> str:
    """Compile ``<prefix>.c`` of ``files`` into a cached shared library; return its path."""
    digest = hashlib.sha256(b"".join(k.encode() + b"\0" + files[k] for k in sorted(files))
                            + CFLAGS.encode()).hexdigest()[:20]
    folder = os.path.join(cache_root(), f"{prefix}-{digest}")
    so = os.path.join(folder, f"lib{prefix}.so")
    if os.path.exists(so):
        return so
    os.makedirs(folder, exist_ok=True)
    work = tempfile.mkdtemp(dir=folder, prefix=".build-")
    try:
        for name in (f"{prefix}.c", f"{prefix}.h"):
            with open(os.path.join(work, name), "wb") as fh:
                fh.write(files[name])
        out = os.path.join(work, f"lib{prefix}.so")
        cmd = [compiler(), *CFLAGS.split(), "-shared", "-fPIC", f"{prefix}.c", "-o", out, "-lm"]
        p = subprocess.run(cmd, cwd=work, capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"compiling {prefix}.c failed:\n{p.stderr[-4000:]}")
        os.replace(out, so)
        for name in (f"{prefix}.c", f"{prefix}.h"):
            os.replace(os.path.join(work, name), os.path.join(folder, name))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return so


class CLibrary:
    """A compiled generated library; ``call(function, *inputs)`` (or ``lib(function, *inputs)``)
    → list of output arrays."""

    def __init__(self, files: dict[str, bytes]):
        self.manifest = json.loads(files["manifest.json"])
        self.prefix = self.manifest["prefix"]
        self.path = build_shared(files, self.prefix)
        self.lib = ctypes.CDLL(self.path)
        self.functions = {r["function"]: r for r in self.manifest["functions"]}
        self._fn = {}

    def _get(self, name):
        if name not in self._fn:
            if name not in self.functions:
                raise InputError(f"{self.prefix}: no generated function {name!r}")
            f = getattr(self.lib, f"{self.prefix}_{name}_eval")
            rec = self.functions[name]
            f.argtypes = [ctypes.POINTER(ctypes.c_double)] * (len(rec["inputs"]) + len(rec["outputs"]))
            f.restype = ctypes.c_int
            self._fn[name] = (f, rec)
        return self._fn[name]

    def call(self, name: str, *inputs) -> list[np.ndarray]:
        """Evaluate ``name`` (inputs as arrays, matrices column-major like CasADi)."""
        f, rec = self._get(name)
        if len(inputs) != len(rec["inputs"]):
            raise InputError(f"{name} takes {len(rec['inputs'])} inputs, got {len(inputs)}")
        ins = []
        for a, spec in zip(inputs, rec["inputs"]):
            r, c = spec["shape"]
            try:
                v = np.asarray(a, dtype=float)
            except (TypeError, ValueError):
                raise InputError(f"{name}: input {spec['name']} must be numbers") from None
            if v.size != r * c:
                raise InputError(f"{name}: input {spec['name']} must have {r * c} entries, got {v.size}")
            ins.append(np.ascontiguousarray(v.reshape(-1, order="F")))
        outs = [np.zeros(s["shape"][0] * s["shape"][1]) for s in rec["outputs"]]
        ptr = ctypes.POINTER(ctypes.c_double)
        status = f(*[x.ctypes.data_as(ptr) for x in ins + outs])
        if status != 0:
            raise InputError(f"{self.prefix}_{name}: {STATUS.get(status, f'status {status}')}")
        return [o.reshape(s["shape"][0], s["shape"][1], order="F") for o, s in zip(outs, rec["outputs"])]

    __call__ = call


_LIBS: dict = {}


def load_model_library(model: ChainModel) -> CLibrary:
    """The generated C library of a :class:`~screwdq.models.ChainModel` (built on first use)."""
    key = (model.table.digest(), model.name)
    if key not in _LIBS:
        if model.name in TARGETS and model.name in models.BUILTIN \
                and models.builtin_table(model.name).digest() == model.table.digest():
            files = target_files(model.name)  # the bytes of generated/<model>/
        else:
            files = library_files(model.name, chain_entries(model),
                                  manifest_extra={"source_hash": model.table.digest()})
        _LIBS[key] = CLibrary(files)
    return _LIBS[key]


def load_target_library(name: str) -> CLibrary:
    """The library of a code-generation target (``screwdq generate`` name)."""
    if name not in _LIBS:
        _LIBS[name] = CLibrary(target_files(name))
    return _LIBS[name]


def load_dual_library(dual: DualArmModel) -> CLibrary:
    """The generated C library of a :class:`~screwdq.models.DualArmModel` (built on first use).

    The bytes ``screwdq generate`` writes for a dual arm of this name and these chains
    (for a built-in one those of ``generated/<name>/``); sticks are inputs, not part of it.
    """
    key = (dual.ref.table.digest() + ":" + dual.tool.table.digest(), dual.name)
    if key not in _LIBS:
        _LIBS[key] = CLibrary(build_library(Target(dual.name, lambda: dual_library(dual))))
    return _LIBS[key]


def c_chain(model: ChainModel) -> ChainModel:
    """The same chain evaluated through its generated C (specialised functions, compiled on first use)."""
    return ChainModel(model.table, evaluator=load_model_library(model))


def c_dual(dual: DualArmModel) -> DualArmModel:
    """The same dual arm (and sticks) evaluated through its generated C: CTS functions and both chains."""
    return DualArmModel(c_chain(dual.ref), c_chain(dual.tool), dual.sticks, dual.name,
                        evaluator=load_dual_library(dual))


class CFunctions:
    """A ``{name: callable}`` view of a library, shaped like a dict of CasADi Functions.

    Each callable returns one array for a single output, a tuple for several —
    so code written against ``casadi.Function`` objects runs on the generated C.
    """

    def __init__(self, lib: CLibrary):
        self.lib = lib

    def __contains__(self, name) -> bool:
        return name in self.lib.functions

    def __iter__(self):
        return iter(self.lib.functions)

    def __getitem__(self, name):
        if name not in self.lib.functions:
            raise KeyError(name)

        def call(*inputs):
            outs = self.lib.call(name, *inputs)
            return outs[0] if len(outs) == 1 else tuple(outs)
        return call
