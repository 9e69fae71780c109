"""Strict YAML reading (models/yaml_io.py; issue 24 items 11, 12).

Before: a key given twice silently took the last value, ``1.0e6`` (YAML 1.1 has no float without
an exponent sign) was a string ("not numbers"), and a 310-digit integer in a placement or a screw
table raised OverflowError with a traceback (exit 1).
"""
from __future__ import annotations

import contextlib
import io
import os

import numpy as np
import pinocchio as pin
import pytest
import yaml

from screwdq import models
from screwdq.cli import main
from screwdq.errors import InputError
from screwdq.models.yaml_io import load_yaml

TEST_URDF = os.path.join(os.path.dirname(models.__file__), "data", "test_chain.urdf")


def run_cli(args):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(args)
    return rc, err.getvalue()


def assert_one_line(rc, err, *words):
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("screwdq: error: "), err
    for w in words:
        assert w in lines[0], err


@pytest.mark.parametrize("text,key,line", [
    ("a: 1\nb: 2\na: 3\n", "'a'", 3),
    ("joints:\n  - {name: j, name: k}\n", "'name'", 2),
    ("x:\n  position: [0, 0, 0]\n  position: [1, 0, 0]\n", "'position'", 3),
])
def test_a_duplicate_key_is_an_error_naming_it_and_its_line(tmp_path, text, key, line):
    p = tmp_path / "f.yaml"
    p.write_text(text)
    with pytest.raises(InputError, match=f"line {line}.*duplicate key {key}"):
        load_yaml(str(p))


def test_merge_keys_may_still_override(tmp_path):
    p = tmp_path / "f.yaml"
    p.write_text("base: &b {a: 1, b: 2}\nx: {<<: *b, a: 5}\n")
    assert load_yaml(str(p))["x"] == {"a": 5, "b": 2}


@pytest.mark.parametrize("text", ["1.0e6", "1e6", "-2.5E-3", ".5e3", "1.0e+6", "3.", "1_000.5", "+7e0"])
def test_floats_without_exponent_sign_are_numbers(tmp_path, text):
    """YAML 1.2's float forms; the reference is Python's own float() of the same text."""
    p = tmp_path / "f.yaml"
    p.write_text(f"v: {text}\ns: '{text}'\n")
    d = load_yaml(str(p))
    assert d["v"] == float(text.replace("_", "")) and isinstance(d["v"], float)
    assert d["s"] == text                       # quoted: still a string


def test_integers_and_strings_keep_their_type(tmp_path):
    p = tmp_path / "f.yaml"
    p.write_text("a: 10\nb: 0x1F\nc: e6\nd: 1e\ne: 1.2.3\n")
    assert load_yaml(str(p)) == {"a": 10, "b": 31, "c": "e6", "d": "1e", "e": "1.2.3"}


def test_a_robot_file_placement_written_1_0e6_style_loads(tmp_path):
    """A placement ``[0, 3.0e-1, 0]`` places the arm like ``[0, 0.3, 0]`` (Pinocchio's SE3 as the reference)."""
    f = tmp_path / "r.yaml"
    f.write_text(f"name: r\nurdf: {TEST_URDF}\narms:\n  - name: a\n    base: base_link\n    tip: tool\n"
                 "    placement: {position: [0, 3.0e-1, 0], quaternion_wxyz: [1, 0, 0, 0]}\n")
    arm = models.load(str(f), arm="a")
    plain = models.load(TEST_URDF, base="base_link", tip="tool")
    q = np.linspace(-0.4, 0.4, arm.n)
    M = pin.SE3(np.eye(3), np.array([0, 0.3, 0]))
    x0 = plain.fk(q)
    from conftest import dq_to_se3
    assert np.allclose((M * dq_to_se3(x0)).homogeneous, dq_to_se3(arm.fk(q)).homogeneous, atol=1e-12)


def test_duplicate_key_in_a_robot_file_is_one_line_and_writes_nothing(tmp_path):
    f = tmp_path / "r.yaml"
    f.write_text(f"name: r\nurdf: {TEST_URDF}\narms:\n  - name: a\n    base: base_link\n    base: link1\n"
                 "    tip: tool\n")
    assert_one_line(*run_cli(["generate", "--model", str(f), "--out", str(tmp_path / "g")]), "duplicate key 'base'")
    assert sorted(os.listdir(tmp_path)) == ["r.yaml"]


@pytest.mark.parametrize("where", ["placement", "table"])
def test_a_310_digit_integer_is_one_line(tmp_path, where):
    big = "9" * 310
    if where == "placement":
        f = tmp_path / "r.yaml"
        f.write_text(f"name: r\nurdf: {TEST_URDF}\narms:\n  - name: a\n    base: base_link\n    tip: tool\n"
                     f"    placement: {{position: [0, {big}, 0]}}\n")
    else:
        f = tmp_path / "t.yaml"
        f.write_text(yaml.safe_dump({"joints": [{"name": "j", "type": "revolute", "axis": [0, 0, 1],
                                                 "point": [0, 0, 0]}],
                                     "home": {"position": [0, 0, 0], "quaternion_wxyz": [1, 0, 0, 0]}})
                     .replace("- 0\n", f"- {big}\n", 1))
    assert_one_line(*run_cli(["generate", "--model", str(f), "--out", str(tmp_path / "g")]), "310 digits")
    assert not (tmp_path / "g").exists()


def test_a_310_digit_integer_through_python_is_an_input_error():
    from screwdq.models.placement import make_placement
    from screwdq.models.screw_table import make_joint

    with pytest.raises(InputError):
        make_placement([0, 10 ** 310, 0])
    with pytest.raises(InputError, match="beyond any float"):
        make_joint("j", "revolute", [0, 0, 1], [0, 0, 0], lower=-(10 ** 310))
