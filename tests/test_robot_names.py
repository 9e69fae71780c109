"""Robots are data: no robot name in the library layers (runtime/ codegen/ verify/ symbolic/),
by the AST scan of .ci/robot_names.py (docstrings and thesis citations are prose, allowed)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, ".ci", "robot_names.py")


def _scan(tree):
    return subprocess.run([sys.executable, SCRIPT, "--all"], cwd=tree, capture_output=True, text=True)


def test_no_robot_names_in_the_library_layers():
    p = _scan(ROOT)
    assert p.returncode == 0, p.stdout[-3000:]
    assert p.stdout.strip().endswith("0 robot names in code (runtime, codegen, verify, symbolic); want 0")


def test_a_robot_name_in_code_is_found(tmp_path):
    """The same layers plus one module that branches on a robot by name: the scan fails on it, and a
    docstring or a thesis citation naming the robot does not count."""
    for layer in ("runtime", "codegen", "verify", "symbolic"):
        shutil.copytree(os.path.join(ROOT, layer), tmp_path / layer,
                        ignore=shutil.ignore_patterns("__pycache__", "templates", "bench_src"))
    (tmp_path / "runtime" / "_probe.py").write_text(
        '"""Runs on Baxter (a docstring)."""\nNOTE = "as on Baxter in thesis Fig. 4.4"\n'
        'def gains(robot):\n    return 2 if robot == "dual_panda" else 1\n')
    p = _scan(tmp_path)
    assert p.returncode == 1
    hits = [line for line in p.stdout.splitlines() if line.startswith("runtime/_probe.py:") and "'" in line]
    assert hits == ["runtime/_probe.py:4: 'dual_panda'"], p.stdout
