"""Sanitisers and valgrind on the generated C (issue 10).

* A C test program (screwdq.verify.c_harness) linking every generated library calls every
  function through the plain ``_eval`` API and the CasADi-convention API with caller-owned
  work arrays of exactly the manifest sizes; built with ``-fsanitize=address,undefined``
  it must run clean (also, with ``-m slow``, under ``-fsanitize=float-divide-by-zero``:
  no division by zero is evaluated even in the unused side of a guarded branch).
* ``valgrind --error-exitcode=1`` on the same program (plain build, ``-m slow``) and on each generated
  ``example.c`` built with the ``Makefile`` of its folder — in a temporary copy, never in
  the repository.  Skipped when valgrind is not installed.
"""
from __future__ import annotations

import os
import shutil
import subprocess

import pytest

from screwdq import codegen
from screwdq.verify.c_harness import harness_inputs, harness_source

GEN = codegen.default_out()
SAN = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"]
# -O0: the generated files are large (an -O1 ASan build of one takes ~20 s, -O0 ~3 s)
CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-g", "-O0"]


def _gcc():
    cc = shutil.which("gcc") or shutil.which("cc")
    if not cc:
        pytest.skip("no C compiler")
    return cc


@pytest.fixture(scope="module")
def harness_dir(tmp_path_factory):
    """Sources of every generated library plus the harness, in a temporary folder."""
    d = tmp_path_factory.mktemp("harness")
    libs, sources = [], []
    for name in codegen.TARGETS:
        man, inputs, files = harness_inputs(name)
        for fname in (f"{man['prefix']}.c", f"{man['prefix']}.h", f"{man['prefix']}_casadi.h"):
            (d / fname).write_bytes(files[fname])
        sources.append(f"{man['prefix']}.c")
        libs.append((man, inputs))
    (d / "harness.c").write_text(harness_source(libs))
    return d, sources


def _build(d, sources, out, extra):
    cmd = [_gcc(), *CFLAGS, *extra, "harness.c", *sources, "-o", out, "-lm"]
    p = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-3000:]
    return os.path.join(d, out)


def test_harness_clean_under_asan_ubsan(harness_dir):
    d, sources = harness_dir
    exe = _build(d, sources, "harness_san", SAN)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:halt_on_error=1",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    p = subprocess.run([exe], capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, (p.stdout + p.stderr)[-4000:]
    assert p.stdout.startswith("ok "), p.stdout
    assert "runtime error" not in p.stderr and "AddressSanitizer" not in p.stderr, p.stderr[-4000:]


@pytest.mark.slow
def test_harness_clean_under_float_divide_by_zero_check(harness_dir):
    """No division by zero is even evaluated (guarded branches keep the unused side finite)."""
    d, sources = harness_dir
    exe = _build(d, sources, "harness_fdiv", ["-fsanitize=float-divide-by-zero",
                                              "-fno-sanitize-recover=all"])
    p = subprocess.run([exe], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, (p.stdout + p.stderr)[-4000:]


def _valgrind():
    vg = shutil.which("valgrind")
    if not vg:
        pytest.skip("valgrind not installed")
    return vg


@pytest.mark.slow
def test_harness_clean_under_valgrind(harness_dir):
    vg = _valgrind()
    d, sources = harness_dir
    exe = _build(d, sources, "harness_plain", [])
    p = subprocess.run([vg, "--error-exitcode=1", "--leak-check=full", "--errors-for-leak-kinds=all",
                        "--quiet", exe], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, (p.stdout + p.stderr)[-4000:]


EXAMPLES = sorted(n for n in os.listdir(GEN) if os.path.exists(os.path.join(GEN, n, "example.c"))) \
    if os.path.isdir(GEN) else []


@pytest.mark.parametrize("model", EXAMPLES)
def test_example_program_clean_under_valgrind(model, tmp_path):
    vg = _valgrind()
    if not shutil.which("make"):
        pytest.skip("make not installed")
    src = os.path.join(GEN, model)
    work = tmp_path / model
    shutil.copytree(src, work)
    before = set(os.listdir(src))
    p = subprocess.run(["make", "CFLAGS=-std=c99 -Wall -Wextra -Werror -pedantic -O0 -g"], cwd=work,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-3000:]
    exe = next(str(work / f) for f in os.listdir(work) if f.endswith("_example"))
    import json

    n = json.loads((work / "manifest.json").read_text())["n"]
    args = [f"{0.1 * (i + 1):g}" for i in range(n)]
    p = subprocess.run([vg, "--error-exitcode=1", "--leak-check=full", "--quiet", exe, *args],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.startswith("x = ["), p.stdout
    # bad arguments: usage / not-a-number, status 2, still clean
    for bad in ([], ["abc"] * n):
        p = subprocess.run([vg, "--error-exitcode=1", "--quiet", exe, *bad], capture_output=True, text=True)
        assert p.returncode == 2, p.stderr
    assert set(os.listdir(src)) == before  # nothing built in the repository
