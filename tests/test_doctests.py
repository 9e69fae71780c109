"""Every docstring example of the symbolic layer runs (Modern-Robotics style worked examples)."""
import doctest
import importlib
import pkgutil

import pytest

import screwdq.models
import screwdq.symbolic
from screwdq.symbolic._types import show

MODULES = sorted(
    {f"screwdq.symbolic.{m.name}" for m in pkgutil.iter_modules(screwdq.symbolic.__path__)}
    | {f"screwdq.models.{m.name}" for m in pkgutil.iter_modules(screwdq.models.__path__)}
)


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, extraglobs={"show": show}, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert res.failed == 0


def test_every_symbolic_function_has_an_example():
    """Each public function of the symbolic layer cites an equation or carries a doctest."""
    missing = []
    for name in MODULES:
        if not name.startswith("screwdq.symbolic."):
            continue
        mod = importlib.import_module(name)
        for attr, obj in vars(mod).items():
            if attr.startswith("_") or not callable(obj) or getattr(obj, "__module__", None) != name:
                continue
            if isinstance(obj, type):
                continue
            if ">>>" not in (obj.__doc__ or ""):
                missing.append(f"{name}.{attr}")
    assert not missing, f"functions without a worked example: {missing}"
