"""The library header ``sdq_<model>.h`` (codegen/emit.py ``header_source``): an embedder's
program that includes only it gets the documented ``FN_eval`` API, the joint count, names and
limits of the model (exact doubles, ±inf as ``HUGE_VAL``) and the status enum; CasADi's calling
convention is in ``sdq_<model>_casadi.h`` only."""
from __future__ import annotations

import math
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest

from screwdq import codegen, models
from screwdq.codegen.emit import JointConstants, library_files
from screwdq.errors import InputError
from screwdq.verify.pinocchio_ref import PinocchioChain, pose_error

CC = shutil.which("gcc")
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O1"]
needs_cc = pytest.mark.skipif(CC is None, reason="no gcc")

PROGRAM = r"""
#include <stdio.h>
#include "@P@.h"

/* Names the CasADi header declares: if @P@.h declared them too, these would conflict. */
static int @P@_fk_work = 1;
static int @P@_fk_incref = 2;

int main(void) {
  static const char* const names[@PU@_N] = @PU@_JOINT_NAMES;
  static const double lower[@PU@_N] = @PU@_LOWER, upper[@PU@_N] = @PU@_UPPER, vmax[@PU@_N] = @PU@_VMAX;
  double q[@PU@_N], x[8], bad[@PU@_N];
  @P@_status st;
  int i;
  printf("n %d\n", @PU@_N);
  for (i = 0; i < @PU@_N; ++i) {
    printf("joint %s %.17g %.17g %.17g\n", names[i], lower[i], upper[i], vmax[i]);
    /* a configuration inside the limits: 30 % of the way from lower to upper (or 0.3 rad) */
    q[i] = (isinf(lower[i]) || isinf(upper[i])) ? 0.3 : lower[i] + 0.3 * (upper[i] - lower[i]);
    bad[i] = q[i];
  }
  st = (@P@_status) @P@_fk_eval(q, x);
  printf("status %d %d\n", (int) st, st == @PU@_OK);
  printf("x");
  for (i = 0; i < 8; ++i) printf(" %.17g", x[i]);
  printf("\n");
  bad[0] = NAN;
  printf("bad %d\n", @P@_fk_eval(bad, x) == @PU@_BAD_INPUT);
  printf("codes %d %d %d %d\n", @P@_fk_work + @P@_fk_incref, (int) @PU@_OK, (int) @PU@_BAD_INPUT,
         (int) @PU@_NOT_FINITE);
  for (i = 0; i < @PU@_N; ++i) printf("q %.17g\n", q[i]);
  return 0;
}
"""


def _run(tmp_path, files: dict[str, bytes], prefix: str) -> dict:
    """Compile PROGRAM (which includes only ``<prefix>.h``) with the library; its output, parsed."""
    for name, data in files.items():
        if name.endswith((".c", ".h")):
            (tmp_path / name).write_bytes(data)
    (tmp_path / "prog.c").write_text(PROGRAM.replace("@PU@", prefix.upper()).replace("@P@", prefix))
    exe = tmp_path / "prog"
    p = subprocess.run([CC, *STRICT, "prog.c", f"{prefix}.c", "-o", str(exe), "-lm"], cwd=tmp_path,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-3000:]
    out = subprocess.run([str(exe)], capture_output=True, check=True).stdout.decode("utf-8")
    rec = {"joints": [], "q": []}
    for ln in out.splitlines():
        key, *vals = ln.split(" ")
        if key == "joint":
            rec["joints"].append((vals[0], *(float(v) for v in vals[1:])))
        elif key == "q":
            rec["q"].append(float(vals[0]))
        else:
            rec[key] = [float(v) for v in vals]
    return rec


@needs_cc
def test_header_alone_gives_n_names_limits_and_the_eval_api(tmp_path):
    """baxter_right: the header's N, names and limits are the screw table's (bit for bit), and
    fk_eval at a q built from those limits matches Pinocchio."""
    table = models.load("baxter_right").table
    files = codegen.target_files("baxter_right")
    rec = _run(tmp_path, files, "sdq_baxter_right")
    assert rec["n"] == [table.n]
    assert [j[0] for j in rec["joints"]] == list(table.joint_names)
    for i, (_, lo, hi, v) in enumerate(rec["joints"]):          # %.17g round-trips a double exactly
        assert (lo, hi, v) == (table.lower[i], table.upper[i], table.velocity_limits[i])
    assert rec["status"] == [0, 1] and rec["bad"] == [1] and rec["codes"] == [3, 0, 1, 2]
    q = np.array(rec["q"])
    assert np.all((table.lower <= q) & (q <= table.upper))
    x_ref = PinocchioChain(table).evaluate(q, np.zeros(table.n))[0]
    assert pose_error(np.array(rec["x"]), x_ref) < 1e-10


@needs_cc
def test_infinite_limits_and_unusual_joint_names(tmp_path):
    """±inf limits become ±HUGE_VAL, and names with quotes, backslashes, trigraph-like ``??=``
    and UTF-8 survive as C strings (strict C99, -Werror)."""
    q = ca.SX.sym("q", 2)
    fk = ca.Function("fk", [q], [ca.vertcat(ca.cos(q[0]), ca.sin(q[1]), q[0] * q[1], 0, 0, 0, 0, 1)],
                     ["q"], ["x"], {"cse": True})
    names = ('a"b\\c??=', "gelenk_ä")
    joints = JointConstants.of(names, (-math.inf, -0.5), (math.inf, 1e-300), (math.inf, 2.5))
    files = library_files("odd", [("fk", fk, "test")], joints=joints)
    rec = _run(tmp_path, files, "sdq_odd")
    assert rec["n"] == [2]
    assert rec["joints"][0][1:] == (-math.inf, math.inf, math.inf)
    assert rec["joints"][1][1:] == (-0.5, 1e-300, 2.5)
    # names: printed with %s, split on spaces (neither name has one)
    assert tuple(j[0] for j in rec["joints"]) == names
    x = np.array(rec["x"])
    qv = np.array(rec["q"])
    assert np.allclose(x, [np.cos(qv[0]), np.sin(qv[1]), qv[0] * qv[1], 0, 0, 0, 0, 1], atol=1e-15)


def test_nan_limit_is_refused():
    with pytest.raises(InputError, match="NaN"):
        JointConstants.of(("j",), (math.nan,), (1.0,), (1.0,))
