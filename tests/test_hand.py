"""AR10-like hand (chapter 3): model, (3.1)–(3.17), MuJoCo closed chains, finite differences, E4."""
from __future__ import annotations

import copy
import doctest

import casadi as ca
import mujoco
import numpy as np
import pytest

from screwdq.errors import InputError
from screwdq.models import ar10, load_robot
from screwdq.models.ar10 import Hand, HandArm, hand_functions, load_params
from screwdq.models.ar10.mjcf import CONNECTS, SLIDERS, hand_mjcf, hand_on_arm_mjcf
from screwdq.symbolic import hand as sh
from screwdq.symbolic._types import show
from screwdq.verify import hand as vh


@pytest.fixture(scope="module")
def hand():
    return Hand()


def _four_bar_reference(phi, p, q, g, h, crossed=True):
    """Independent numpy reference: place J by circle intersection, keep the crossed (or open) assembly."""
    H, K = np.zeros(2), np.array([g, 0.0])
    F = p * np.array([np.cos(phi), np.sin(phi)])
    dvec = K - F
    dist = np.linalg.norm(dvec)
    a = (h * h - q * q + dist * dist) / (2 * dist)
    hh = np.sqrt(h * h - a * a)
    u = dvec / dist
    n = np.array([-u[1], u[0]])
    for J in (F + a * u + hh * n, F + a * u - hh * n):
        def o(p1, p2, p3):
            return np.sign((p2[0] - p1[0]) * (p3[1] - p1[1]) - (p2[1] - p1[1]) * (p3[0] - p1[0]))
        if (o(H, F, J) != o(H, F, K) and o(J, K, H) != o(J, K, F)) == crossed:   # rod JK crosses HF
            d = J - F
            return np.arctan2(d[1], d[0]) - phi
    raise AssertionError("no crossed assembly")


def test_parameters_are_human_sized(hand):
    P = load_params()
    ix = P["index"]
    length = ix["proximal_length"] + ix["four_bar"]["p"] + ix["distal_length"]
    assert 0.090 <= length <= 0.100
    assert np.isclose(hand.index_fk([0, 0])[5] * 2, length)
    for key, (lo, hi) in hand.beta_ranges().items():
        assert lo < 0.0 < hi and hi > 1.0, key


def test_bad_parameters_are_rejected(tmp_path):
    import yaml

    raw = yaml.safe_load(open(ar10.PARAMS_FILE))
    raw["index"]["mcp_triangle"]["slider_range"] = [10.0, 50.0]   # beyond b + c
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(InputError, match="slider range"):
        load_params(str(path))


def test_law_of_cosines_and_inverse():
    assert np.isclose(float(sh.slider_to_angle(5.0, 3.0, 4.0)), np.pi / 2)
    th = np.linspace(0.2, 2.9, 7)
    s = np.array([float(sh.angle_to_slider(t, 0.03, 0.012)) for t in th])
    back = np.array([float(sh.slider_to_angle(v, 0.03, 0.012)) for v in s])
    assert np.allclose(back, th, atol=1e-12)
    with pytest.raises(InputError, match="outside the triangle"):
        sh.slider_to_angle(0.05, 0.03, 0.012)


def test_coupling_matches_independent_geometry(hand):
    fb = hand.four_bar
    lo, hi = hand.beta_ranges()["index_2"]
    for b in np.linspace(lo, hi, 25):
        phi = fb["phi0"] + b
        ours = float(sh.four_bar_coupling(phi, fb["p"], fb["q"], fb["g"], fb["h"]))
        ref = _four_bar_reference(phi, fb["p"], fb["q"], fb["g"], fb["h"])
        assert abs(np.angle(np.exp(1j * (ours - ref)))) < 1e-12


def test_printed_root_is_the_open_assembly_when_sin_phi_positive(hand):
    fb = hand.four_bar
    f = hand.functions["hand_coupling"]                  # SX graph: no domain check
    for phi in (0.6, 1.0, 1.4):
        raw = float(f(phi))
        ref_open = _four_bar_reference(phi, fb["p"], fb["q"], fb["g"], fb["h"], crossed=False)
        assert abs(np.angle(np.exp(1j * (raw - ref_open)))) < 1e-12


def test_crossed_configuration_is_enforced(hand):
    fb = hand.four_bar
    args = (fb["p"], fb["q"], fb["g"], fb["h"])
    with pytest.raises(InputError, match="crossed"):
        sh.four_bar_coupling(0.5, *args)                 # sin φ > 0: the open assembly
    with pytest.raises(InputError, match="cannot close"):
        sh.four_bar_coupling(-0.5, 0.026, 0.024, 0.006, 0.050)   # h too long for the loop
    with pytest.raises(InputError, match="NaN"):
        sh.check_crossed(float("nan"), *args)
    x = ca.SX.sym("phi")
    assert isinstance(sh.four_bar_coupling(x, *args), ca.SX)   # symbolic: no check, a graph


def test_coupling_ratio_in_human_range(hand):
    lo, hi = hand.beta_ranges()["index_2"]
    f = [hand.ratio(b) for b in np.linspace(lo, hi, 20)]
    f = np.array([float(v) for v in f])
    assert np.all((f > 0.7) & (f < 0.95))


def test_thumb_axes_are_skew(hand):
    S = hand.thumb_table.screws
    mm = float(sh.axes_mutual_moment(S[:, 0], S[:, 1]))
    assert abs(mm) > 1e-3                               # not coplanar (§3.2.2)
    assert np.linalg.norm(np.cross(S[0:3, 0], S[0:3, 1])) > 0.5   # not parallel (> 30°)


def test_mjcf_structure_and_determinism():
    xml = hand_mjcf()
    assert xml == hand_mjcf()
    m = mujoco.MjModel.from_xml_string(xml)
    assert m.neq == len(CONNECTS)
    assert all(m.eq_type[i] == mujoco.mjtEq.mjEQ_CONNECT for i in range(m.neq))
    assert m.nu == 4
    for name in SLIDERS:
        act = m.actuator(name)
        assert m.jnt_type[act.trnid[0]] == mujoco.mjtJoint.mjJNT_SLIDE
        assert act.gainprm[0] > 0                      # position servo
    mb = mujoco.MjModel.from_xml_string(hand_on_arm_mjcf(load_robot("baxter")))
    assert mb.nu == 14 + 4 and mb.neq == 5 and mb.nq == 14 + m.nq


def test_mujoco_closed_chains_match_formulas(hand):
    checks = vh.check_mujoco_closure(15, hand) + vh.check_mujoco_closure(9, hand, (0, -9.81, 0), " g∥")
    for c in checks:
        assert c.passed, (c.name, c.max_error, c.tolerance)
        assert c.extra["max_residual_m"] < 1e-5
    four_bar = [c for c in checks if c.name.startswith("four-bar")]
    assert four_bar[0].max_error < 1e-5


def test_hand_on_baxter_sites():
    for c in vh.check_mujoco_hand_arm(2, seed=3):
        assert c.passed, (c.name, c.max_error, c.tolerance)


def test_jacobians_against_finite_differences(hand):
    for c in vh.check_finite_differences(16, seed=5, hand=hand):
        assert c.passed, (c.name, c.max_error, c.tolerance)


def test_sympy_proves_coupling_derivative():
    (c,) = vh.check_sympy_coupling_derivative()
    assert c.passed, c.note


def test_e4_printed_hand_arm_jacobian_is_wrong():
    f = vh.e4_finding(8, seed=2)
    assert f["status"] == "confirmed"
    n = f["numbers"]
    assert n["as_printed_arm_v_rows"] > 1e-3 and n["as_printed_index_v_rows"] > 1e-3
    assert n["as_printed_thumb_columns"] == 0.0            # the thumb column is printed right
    assert n["corrected_arm_block"] < 1e-7 and n["exact_all"] < 1e-7


def test_relative_jacobian_printed_order_equals_folded_signs(hand):
    rng = np.random.default_rng(0)
    bi, bt = rng.uniform(0.1, 1.0, 2), rng.uniform(0.1, 1.0, 2)
    Ji, Jt, xi = hand.index_jacobian(bi), hand.thumb_jacobian(bt), hand.index_fk(bi)
    Jp = np.array(sh.relative_jacobian_as_printed(Ji, Jt, xi))
    d = rng.normal(size=4)
    d38 = np.array(sh.relative_displacement_as_printed(d[:2], d[2:])).ravel()
    folded = np.array(sh.index_thumb_relative_jacobian(Ji, Jt, xi))
    assert np.allclose(Jp @ d38, folded @ d, atol=1e-14)


def test_hand_functions_for_codegen():
    funcs = hand_functions()
    names = [n for n, _ in funcs]
    assert len(names) == len(set(names))
    for name in ("hand_coupling", "hand_index_jacobian", "hand_index_jacobian_sliders", "hand_thumb_jacobian",
                 "hand_relative_jacobian", "hand_relative_position_jacobian", "hand_arm_J_abs",
                 "hand_arm_J_abs_as_printed"):
        assert name in names
    for name, f in funcs:
        assert isinstance(f, ca.Function) and f.is_a("SXFunction"), name
        args = [np.full(f.size1_in(i), 0.02 if "s_" in f.name_in(i) else (-2.0 if f.name_in(i) == "phi" else 0.1))
                for i in range(f.n_in())]
        out = np.array(f(*args))
        assert np.all(np.isfinite(out)), name


def test_doctests_of_hand_modules():
    import screwdq.models.ar10.mjcf as mj

    for mod in (sh, ar10, mj):
        res = doctest.testmod(mod, extraglobs={"show": show}, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert res.failed == 0, mod.__name__


def test_experiments_smoke(tmp_path):
    import json

    from screwdq.runtime import hand_experiments as hx

    m = hx.finger_ik(str(tmp_path / "f"), gains=(1.0,), duration=6.0)
    assert abs(m["table_3_1"]["1"]["x_error_mm"]) < 0.1 and abs(m["table_3_1"]["1"]["y_error_mm"]) < 0.1
    r = hx.thumb_index(str(tmp_path / "r"), gains=(0.8,), rates=(10.0,), duration=8.0, position_only=True,
                       command="integrated")
    e = r["table_3_2"]["10Hz"]["0.8"]
    assert max(abs(e["x_error_mm"]), abs(e["y_error_mm"]), abs(e["z_error_mm"])) < 0.1
    for d in ("f", "r"):
        assert json.load(open(tmp_path / d / "metrics.json"))
        assert any(p.suffix == ".png" for p in (tmp_path / d).iterdir())


def _longer_finger(tmp_path):
    """A user's hand file: the shipped one with a 10 mm longer proximal phalanx."""
    text = open(ar10.PARAMS_FILE, encoding="utf-8").read()
    assert "proximal_length: 45.0" in text
    path = tmp_path / "long_finger.yaml"
    path.write_text(text.replace("proximal_length: 45.0", "proximal_length: 55.0"))
    return str(path)


def test_hand_experiments_use_the_hand_file(tmp_path):
    """--hand FILE: the experiments' hand is the file's (its generated C, built in memory, evaluates
    that file's CasADi graph; the shipped hand's index tip is 10 mm nearer at home)."""
    from screwdq.runtime import hand_experiments as hx

    path = _longer_finger(tmp_path)
    c, vm, shipped = hx.make_hand("c", path), hx.make_hand("casadi", path), hx.make_hand("c")
    beta = np.array([0.3, 0.5])
    assert np.allclose(c.index_fk(beta), vm.index_fk(beta), atol=1e-14)
    tip = lambda h: np.array(h.index_fk([0.0, 0.0])).reshape(8)[4:8] * 2   # t = 2 d r* at r = 1
    assert np.isclose(tip(c)[1] - tip(shipped)[1], 0.010, atol=1e-12)


def test_verify_hand_file(tmp_path):
    from screwdq.verify.run import run_verify

    rep = run_verify([_longer_finger(tmp_path)], samples=20)
    assert rep["passed"] and {c["model"] for c in rep["checks"]} == {"long_finger", "baxter_right+long_finger"}
