"""Fuzzing the generated C (issue 10): every function of every target vs CasADi, no NaN/Inf.

Default run: a bounded number of cases per function (whole file well under a minute).
Long run: ``pytest -m slow tests/test_fuzz_generated.py`` (or set ``SCREWDQ_FUZZ_N``
to the random cases per function for the default run too).

What the fuzzing found (and what was fixed, symbolic layer):

* ``dq_log`` (symbolic/screw.py): a dual quaternion whose primary part is all but zero
  (subnormal entries, e.g. a stick or set-point of 5e-324, whose squares underflow so
  ``‖v_p‖ = 0``) took the ``θ/‖v_p‖ → 2/s_p`` limit with ``s_p`` subnormal: ``2/s_p = inf``
  and ``inf · 0 = NaN``.  Reached every power/ln of the generated CTS functions
  (``absolute_pose``, ``absolute_pose_screw``, ``absolute_jacobian`` (exact), the three
  ``cts_step_*``).  Fixed: the limit uses 2 when ``|s_p| < 1e-150``.
* ``absolute_jacobian`` (exact, symbolic/cts.py): ``g = vec(k)/scal(k)`` with
  ``scal(k) = |q_r|² cos(θ_rel/4)`` divided 0/0 for a degenerate reference quaternion.
  Fixed with a floor of 1e-300 on the denominator (unit inputs: ``scal(k) ≥ 0.7``).
* The screw-task set-points (symbolic/trajectory.py, ``setpoint_linear``/``setpoint_cubic`` of
  ``baxter_dual``): ``t_f = 0`` divided 0/0 (pose and twist NaN), and a tiny ``t_f`` (≤ 1e-103)
  overflowed ``1/t_f³`` in the cubic coefficients (pose NaN even after the end).  Fixed: the
  profiles are evaluated in normalised time ``τ = clamp(t/t_f, 0, 1)``, ``t_f ≤ 0`` is a step
  at ``t = 0``, and the rate denominators are floored at 1e-100 s.
* The hand functions (3.1)/(3.2) have no real solution outside the model's slider range
  (acos of a number beyond ±1): documented in symbolic/hand.py; the C reports status 2
  there (tested below), and is fuzzed inside the range.
"""
from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from screwdq import codegen
from screwdq.codegen.clib import load_target_library
from screwdq.verify import fuzz

TARGET_NAMES = list(codegen.TARGETS)
N_DEFAULT = int(os.environ.get("SCREWDQ_FUZZ_N", "12"))
N_SLOW = 400


def _assert_clean(rep: fuzz.FuzzReport):
    assert rep.functions == len(load_target_library(rep.target).manifest["functions"])
    assert not rep.failures, rep.summary()


@pytest.mark.parametrize("name", TARGET_NAMES)
def test_fuzz_every_function_bounded(name):
    """Finite input → status 0, finite output equal to CasADi; NaN/±Inf input → status 1, untouched."""
    rep = fuzz.fuzz_target(name, N_DEFAULT, seed=10)
    _assert_clean(rep)
    assert rep.nan_checks > 0


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("name", TARGET_NAMES)
def test_fuzz_every_function_long(name, seed):
    rep = fuzz.fuzz_target(name, N_SLOW, seed=seed, nan_checks=(seed == 1))
    _assert_clean(rep)


# -- exact edge cases (E7) --------------------------------------------------------------
def _call(lib, fn, *inputs):
    status, outs = fuzz.raw_call(lib, fn, inputs)
    assert status == 0, (fn, status, inputs)
    assert all(np.all(np.isfinite(o)) for o in outs)
    return outs


def test_cts_at_exact_identity_and_half_turn_errors():
    """Set-points exactly at the current pose (zero screw error, E7) and a half turn away."""
    lib = load_target_library("baxter_dual")
    ident = fuzz.pose(np.array([1.0, 0, 0, 0]), np.zeros(3))
    q = np.zeros(14)
    sticks = [ident, ident]
    x_abs = _call(lib, "absolute_pose", q, *sticks)[0]
    x_rel = _call(lib, "relative_pose", q, *sticks)[0]
    gains = np.array([250.0, 250, 250, 250])
    for fn in ("cts_step_dq", "cts_step_dq_as_printed", "cts_step_conventional"):
        J, xi, xa, xr = _call(lib, fn, q, *sticks, x_abs, x_rel, gains)
        assert np.max(np.abs(xi)) < 1e-10, fn          # at the set-point: no command
        for axis in ([1, 0, 0], [0, 0, 1], [1, 1, 1]):
            H = fuzz.pose(fuzz.rot(math.pi, axis), np.zeros(3))
            for off in (0.0, 1e-15, -1e-15, 1e-12, -1e-9):
                Hn = fuzz.pose(fuzz.rot(math.pi + off, axis), np.zeros(3)) if off else H
                xd = fuzz.dq_mul_np(Hn, x_abs)
                J, xi, _, _ = _call(lib, fn, q, *sticks, xd, x_rel, gains)
                # a half turn: |θ_e| = π (either sense — the two-equilibria rule picks one)
                assert abs(np.linalg.norm(xi[0:3]) / 250 - math.pi) < 1e-6, (fn, axis, off)


def test_relative_half_turn_absolute_pose_finite():
    """θ_rel = π exactly (the absolute frame's singular point, cts.py docstring) stays finite."""
    lib = load_target_library("baxter_dual")
    from screwdq import models

    d = models.load_dual("baxter_dual")
    rng = np.random.default_rng(3)
    ident = fuzz.pose(np.array([1.0, 0, 0, 0]), np.zeros(3))
    for _ in range(20):
        q = rng.uniform(-2, 2, 14)
        x_r = np.array(d.ref.functions["fk"](q[:7])).ravel()
        x_t = np.array(d.tool.functions["fk"](q[7:])).ravel()
        for H in (fuzz.pose(np.array([0.0, 0, 0, 1]), np.zeros(3)),
                  fuzz.pose(fuzz.rot(math.pi, rng.normal(size=3)), rng.normal(size=3) * 0.1)):
            stick_t = fuzz.dq_mul_np(fuzz.dq_mul_np(fuzz.dq_conj_np(x_t), x_r), H)
            for fn in ("absolute_pose", "absolute_pose_screw", "absolute_jacobian"):
                out = _call(lib, fn, q, ident, stick_t)[0]
                if fn != "absolute_jacobian":
                    r = out[:4]
                    assert abs(r @ r - 1) < 1e-12 and abs(r @ out[4:]) < 1e-12


@pytest.mark.parametrize("name", ["baxter_right", "baxter_left"])
def test_fk_periodic_at_large_angles(name):
    """fk(q + 1e3·4π) = fk(q) and J(q + 1e3·2π) = J(q) within |q|·eps (all-revolute arms)."""
    lib = load_target_library(name)
    rng = np.random.default_rng(5)
    for _ in range(50):
        q = rng.uniform(-math.pi, math.pi, 7)
        k = rng.integers(-1000, 1001, 7)
        x = _call(lib, "fk", q)[0]
        xk = _call(lib, "fk", q + 4 * math.pi * k)[0]
        mag = np.max(np.abs(q + 4 * math.pi * k))
        assert np.max(np.abs(x - xk)) < 16 * mag * np.finfo(float).eps * 7
        J = _call(lib, "jacobian", q)[0]
        Jk = _call(lib, "jacobian", q + 2 * math.pi * k)[0]
        assert np.max(np.abs(J - Jk)) < 16 * mag * np.finfo(float).eps * 7 * max(1, np.max(np.abs(J)))
        r = xk[:4]
        assert abs(r @ r - 1) < 1e-13 and abs(r @ xk[4:]) < 1e-13


def test_subnormal_and_huge_joint_angles():
    lib = load_target_library("baxter_right")
    for v in (5e-324, -5e-324, 1e-310, 1e6, -1e6, 1e3 * 2 * math.pi):
        q = np.full(7, v)
        x = _call(lib, "fk", q)[0]
        assert abs(x[:4] @ x[:4] - 1) < 1e-12
        for fn in ("jacobian", "conventional_jacobian", "fk_jacobian"):
            _call(lib, fn, q)
        _call(lib, "jacobian_dot", q, np.full(7, v))
    # subnormal angles are the identity joint motion: same as q = 0
    x0 = _call(lib, "fk", np.zeros(7))[0]
    assert np.array_equal(_call(lib, "fk", np.full(7, 5e-324))[0], x0)


def test_hand_out_of_range_reports_status_2_not_garbage():
    """Outside the slider range (3.1)/(3.2) have no real solution: status 2 (documented), never a
    silent wrong number, never status 0 with a non-finite output."""
    lib = load_target_library("ar10")
    dom = fuzz.hand_domain()
    seen2 = 0
    for fn, arg in (("hand_index_sliders_to_joints", "s_i"), ("hand_thumb_sliders_to_joints", "s_t"),
                    ("hand_index_fk_sliders", "s_i"), ("hand_coupling", "phi")):
        (lo, hi) = dom[arg][0]
        for bad in (lo - 10 * (hi - lo), hi + 10 * (hi - lo)):
            v = np.array([bad] + [r[0] for r in dom[arg][1:]])
            status, outs = fuzz.raw_call(lib, fn, [v])
            assert status in (0, 2)
            if status == 0:
                assert all(np.all(np.isfinite(o)) for o in outs)
            seen2 += status == 2
    assert seen2 > 0


@pytest.mark.parametrize("fn", ["setpoint_linear", "setpoint_cubic"])
def test_setpoints_at_zero_tiny_and_negative_durations(fn):
    """t_f = 0 / < 0 is a step at t = 0; tiny t_f stays finite; normal t_f is unchanged."""
    lib = load_target_library("baxter_dual")
    ident = np.r_[1.0, 0, 0, 0, 0, 0, 0, 0]
    line = np.r_[0, 0, 1.0, 0, 0, 0]
    final = fuzz.pose(fuzz.rot(1.0, [0, 0, 1]), np.array([0, 0, 0.2]))
    for tf in (0.0, -1.0, -5e-324, 5e-324, 1e-300, 1e-100):
        for t in (-1.0, 0.0, 5e-324, 0.5 * tf, tf, 1.0, 1e300):
            x, tw, rate = _call(lib, fn, line, ident, ident, [1.0], [0.2], [t], [tf])
            if t >= max(tf, 0.0) and t >= 0 and (tf <= 0 or t > tf):
                assert np.allclose(x, final, atol=1e-15), (tf, t, x)
                assert not np.any(tw) and not np.any(rate)
            if t < 0:
                assert np.allclose(x, ident)
    x, tw, _ = _call(lib, fn, line, ident, ident, [1.0], [0.2], [4.0], [8.0])
    assert abs(tw[2] - (1 / 8 if fn == "setpoint_linear" else 1.5 / 8)) < 1e-15


def test_nan_input_documented_in_header():
    """The documented behaviour the fuzzing checks (status 1, outputs untouched) is in each header."""
    from screwdq.codegen import target_files

    for name in TARGET_NAMES:
        files = target_files(name)
        h = next(v for k, v in files.items() if k.endswith(".h")).decode()
        assert " *    1 if an input holds NaN/Inf or is outside the function's input domain (listed\n" \
               " *    below per function; outputs untouched), 2 if an output is not finite." in h
        man = json.loads(files["manifest.json"])
        for rec in man["functions"]:   # every declared domain is documented beside its function
            for chk in rec.get("input_checks", ()):
                assert chk["requires"].split(":")[0] in h, (name, rec["function"], chk)


def test_domain_checks_are_fuzzed():
    """Set-points with a zero / non-unit / non-Pluecker line or a non-unit pose, and the
    laws with a zero DQ, return status 1 (they returned a non-unit pose with status 0)."""
    rep = fuzz.fuzz_target("baxter_dual", 8, seed=4, nan_checks=False,
                           functions={"setpoint_linear", "setpoint_cubic"})
    assert not rep.failures, rep.summary()
    assert rep.domain_checks >= 2 * 3 * 4, rep.summary()    # 3 inputs x >= 4 bad variants, both
    rep = fuzz.fuzz_target("baxter_right", 8, seed=4, nan_checks=False,
                           functions={"rac_dq_acceleration", "rac_conventional_acceleration"})
    assert not rep.failures, rep.summary()
    assert rep.domain_checks >= 2 * 2 * 2, rep.summary()
    lib = load_target_library("baxter_dual")
    ident = np.r_[1.0, np.zeros(7)]
    for line in (np.zeros(6), np.r_[0, 0, 2.0, 0, 0, 0], np.r_[0, 0, 1.0, 0, 0, 0.3]):
        status, outs = fuzz.raw_call(lib, "setpoint_linear", [line, ident, ident, [0.5], [0.1], [1.0], [2.0]])
        assert status == 1 and all(np.all(o == fuzz.SENTINEL) for o in outs), line
