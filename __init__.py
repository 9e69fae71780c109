"""This folder is the source tree of the package ``screwdq``; this file is not part of it.

Installed (``pip install -e .``), ``screwdq`` is the folder ``screwdq/`` and its subpackages
come from the folders here (``symbolic/`` is ``screwdq.symbolic``, …; ``pyproject.toml``).
Python run from the folder *above* a clone named ``screwdq`` finds this folder first, as a
package named ``screwdq`` (the editable install's import hook comes after it), and without
this file it would be an empty namespace package: ``import screwdq`` would then fail on
``__version__``.  This file gives that package the installed layout: the root modules from
``screwdq/``, the subpackages from the folders here.
"""
import os as _os

_HERE = _os.path.dirname(_os.path.abspath(__file__))
__path__ = [_os.path.join(_HERE, "screwdq"), _HERE]
_INIT = _os.path.join(_HERE, "screwdq", "__init__.py")
with open(_INIT, encoding="utf-8") as _fh:
    exec(compile(_fh.read(), _INIT, "exec"))  # the package's own __init__, in this module
