"""screwdq.models — robots built from the symbolic math.

``load(name_or_path, base=None, tip=None)`` returns a :class:`ChainModel` for a
built-in name (``baxter_right``, ``baxter_left``), a screw-table YAML file, or
a URDF file with ``base`` and ``tip`` links.  ``dual_arm(ref, tool, sticks=None)``
returns a :class:`DualArmModel` (cooperative task space, thesis chapter 2) of two
chains sharing a base; ``load_dual(name)`` a built-in one (``baxter_dual``).
"""
from __future__ import annotations

import os
from functools import lru_cache

from screwdq.errors import InputError

from .chain_model import ChainModel
from .dual_arm import DualArmModel, dual_arm
from .screw_table import ScrewTable, read_table
from .urdf_import import baxter_urdf, table_from_urdf

_DATA = os.path.join(os.path.dirname(__file__), "data")


def _data(name):
    return lambda: os.path.join(_DATA, name)


#: Built-in chains: name → (URDF getter, base link, tip link).
BUILTIN = {
    "baxter_right": (baxter_urdf, "base", "right_hand_link"),
    "baxter_left": (baxter_urdf, "base", "left_hand_link"),
    # A small chain of our own with every joint type and non-trivial fixed joints.
    "test_chain": (_data("test_chain.urdf"), "base_link", "tool"),
}

#: Built-in dual arms: name → (reference chain, tool chain).  ``test_dual`` pairs
#: the test chain (prismatic joint) as reference with Baxter's left arm as tool.
BUILTIN_DUAL = {
    "baxter_dual": ("baxter_right", "baxter_left"),
    "test_dual": ("test_chain", "baxter_left"),
}

__all__ = ["BUILTIN", "BUILTIN_DUAL", "ChainModel", "DualArmModel", "ScrewTable", "builtin_table",
           "dual_arm", "load", "load_dual", "load_table"]


@lru_cache(maxsize=None)
def builtin_table(name: str) -> ScrewTable:
    """Screw table of a built-in model, derived from its URDF."""
    if name not in BUILTIN:
        raise InputError(f"unknown model {name!r} (built-in: {', '.join(BUILTIN)})")
    urdf, base, tip = BUILTIN[name]
    return table_from_urdf(urdf(), base, tip, name=name)


def load_table(name_or_path: str, base: str | None = None, tip: str | None = None) -> ScrewTable:
    """Screw table from a built-in name, a ``.yaml``/``.yml`` table or a ``.urdf``."""
    name_or_path = str(name_or_path)
    low = name_or_path.lower()
    if low.endswith(".urdf"):
        if not base or not tip:
            raise InputError(f"loading {name_or_path} needs base and tip links")
        return table_from_urdf(name_or_path, base, tip)
    if low.endswith((".yaml", ".yml")):
        if base or tip:
            raise InputError("base/tip apply to URDF files, not to screw tables")
        return read_table(name_or_path)
    if name_or_path in BUILTIN:
        if base or tip:
            raise InputError(f"{name_or_path} is built in; base/tip apply to URDF files")
        return builtin_table(name_or_path)
    if os.path.exists(name_or_path):
        raise InputError(f"{name_or_path}: expected a .urdf or .yaml file")
    raise InputError(f"unknown model {name_or_path!r} (built-in: {', '.join(BUILTIN)}; or a .urdf/.yaml path)")


def load(name_or_path, base: str | None = None, tip: str | None = None,
         backend: str = "casadi") -> ChainModel:
    """A :class:`ChainModel` from a built-in name, a screw-table YAML, or a URDF + base/tip.

    ``backend="c"`` evaluates through the generated C (compiled on first use).
    """
    return ChainModel(load_table(name_or_path, base, tip), backend=backend)


def load_dual(name: str, sticks=None) -> DualArmModel:
    """A built-in :class:`DualArmModel` (``baxter_dual``: ref = right arm, tool = left arm)."""
    if name not in BUILTIN_DUAL:
        raise InputError(f"unknown dual-arm model {name!r} (built-in: {', '.join(BUILTIN_DUAL)})")
    ref, tool = BUILTIN_DUAL[name]
    return dual_arm(ref, tool, sticks, name=name)
