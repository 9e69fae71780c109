"""Check the import contracts of pyproject.toml (``[tool.importlinter]``) on the package as it installs.

The repository maps its top-level folders into ``screwdq.*`` (``[tool.setuptools]
package-dir``: ``symbolic/`` is ``screwdq.symbolic``, …).  The editable install
resolves them with an import hook, but grimp, import-linter's graph builder,
finds the modules by walking the folder of ``screwdq`` — ``screwdq/`` alone —
so in the source tree it would not see a single subpackage.  This script lays the
package out as the wheel does (every package of ``[tool.setuptools] packages``,
its ``.py`` files copied from its ``package-dir`` folder) in a temporary folder
and runs ``lint-imports`` there, first on the search path.  Extra arguments go
to ``lint-imports`` (e.g. ``--verbose``).  Exit status: that of ``lint-imports``; 2 with one
line when ``lint-imports`` is not installed.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PYPROJECT = os.path.join(ROOT, "pyproject.toml")


class Unlisted(Exception):
    """A package folder that ``[tool.setuptools] packages`` does not list (the wheel would miss it)."""


def package_folders() -> dict[str, str]:
    """``{package: source folder}`` of every package the wheel contains."""
    with open(PYPROJECT, "rb") as fh:
        st = tomllib.load(fh)["tool"]["setuptools"]
    folders = st.get("package-dir", {})
    return {pkg: os.path.join(ROOT, folders.get(pkg, pkg.replace(".", os.sep))) for pkg in st["packages"]}


def package_tree(dest: str) -> list[str]:
    """Copy every package's modules into ``dest/<dotted path>/``; returns the module paths copied.

    Raises :class:`Unlisted` for a sub-folder with an ``__init__.py`` that is not a listed
    package: neither the wheel nor this check would see its modules.
    """
    packages = package_folders()
    listed = {os.path.realpath(src) for src in packages.values()}
    copied = []
    for pkg, src in packages.items():
        dst = os.path.join(dest, *pkg.split("."))
        os.makedirs(dst, exist_ok=True)
        for name in sorted(os.listdir(src)):
            path = os.path.join(src, name)
            if name.endswith(".py") and os.path.isfile(path):
                shutil.copy2(path, os.path.join(dst, name))
                copied.append(os.path.join(dst, name))
            elif os.path.isfile(os.path.join(path, "__init__.py")) and os.path.realpath(path) not in listed:
                raise Unlisted(f"{os.path.relpath(path, ROOT)}/ is a package but not in [tool.setuptools] "
                               f"packages of pyproject.toml (add \"{pkg}.{name}\" and its package-dir)")
    return copied


def main(argv: list[str]) -> int:
    exe = shutil.which("lint-imports")
    if exe is None:
        print("lint-imports: not found on PATH (it comes with import-linter: pip install -e \".[dev]\")",
              file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="screwdq-lint-imports-") as tree:
        try:
            n = len(package_tree(tree))
        except Unlisted as exc:
            print(f"lint-imports: {exc}", file=sys.stderr)
            return 1
        print(f"lint-imports on {n} modules laid out as installed ({tree})", flush=True)
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([tree] + [p for p in [env.get("PYTHONPATH")] if p])
        return subprocess.run([exe, "--config", PYPROJECT, "--no-cache", *argv], cwd=tree, env=env).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
