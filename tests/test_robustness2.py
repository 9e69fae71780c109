"""Robustness, round two (issue 16): hostile input files, complete-or-nothing outputs,
strict schemas.  One test (or one parametrised test) per class of the issue, and a
property-based test of the promise: exit 0 with a correct model, or exit 2 with one
line on stderr and nothing written.

References are independent of the code under test: Pinocchio for the URDF import, a
numpy product of exponentials (Rodrigues) for the FK of a screw table, the C compiler
for the generated files, the operating system for file states.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import screwdq.models as M
from screwdq.atomic import atomic_folder, check_replaceable, write_atomic
from screwdq.cli import build_parser, main
from screwdq.errors import InputError
from screwdq.models import yaml_io
from screwdq.models.screw_table import make_joint, read_table, table_from_dict
from screwdq.models.urdf_import import table_from_urdf

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

ONE_JOINT_URDF = """<?xml version="1.0"?>
<robot name="one">
  <link name="base"/>
  <link name="arm">
    <inertial><mass value="1.5"/><origin xyz="0.1 0 0"/>
      <inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.2" rpy="0.1 0.2 0.3"/><axis xyz="0 1 1"/>
    <limit lower="-2" upper="2" velocity="3" effort="10"/>
  </joint>
  <joint name="fix" type="fixed">
    <parent link="arm"/><child link="tool"/><origin xyz="0.3 0 0" rpy="0 0.5 0"/>
  </joint>
</robot>
"""

#: A two-joint table (revolute + prismatic), the base of the schema tests.
GOOD = {
    "name": "two", "base": "b", "tip": "t",
    "joints": [
        {"name": "j1", "type": "revolute", "axis": [0.0, 0.0, 1.0], "point": [0.1, 0.0, 0.2],
         "lower": -2.0, "upper": 2.0, "velocity": 1.5, "effort": 10.0},
        {"name": "j2", "type": "prismatic", "axis": [1.0, 0.0, 0.0], "point": [0.0, 0.3, 0.2]},
    ],
    "home": {"position": [0.5, 0.1, 0.3], "quaternion_wxyz": [1.0, 0.0, 0.0, 0.0]},
}


def _write(path, data) -> str:
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return str(path)


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("screwdq: error: "), err
    assert "Traceback" not in err
    return lines[0]


# -- independent numpy reference: product of exponentials (A.51) with Rodrigues' formula ----
def _rodrigues(axis, angle):
    k = np.asarray(axis, float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _quat_matrix(wxyz):
    w, x, y, z = np.asarray(wxyz, float) / np.linalg.norm(wxyz)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def poe_reference(data: dict, q) -> np.ndarray:
    """4x4 pose of the tip from the raw table dict: T = e^{ξ1 q1} ... e^{ξn qn} T_home."""
    T = np.eye(4)
    for j, qi in zip(data["joints"], q):
        ax = np.asarray(j["axis"], float)
        ax = ax / np.linalg.norm(ax)
        E = np.eye(4)
        if j["type"] == "prismatic":
            E[:3, 3] = ax * qi
        else:
            R = _rodrigues(ax, qi)
            p = np.asarray(j["point"], float)
            E[:3, :3], E[:3, 3] = R, (np.eye(3) - R) @ p
        T = T @ E
    H = np.eye(4)
    H[:3, :3] = _quat_matrix(data["home"]["quaternion_wxyz"])
    H[:3, 3] = data["home"]["position"]
    return T @ H


def dq_matrix(x) -> np.ndarray:
    """4x4 pose of a UDQ [r; d]: t = 2 d r* (A.35), numpy quaternion algebra."""
    x = np.asarray(x, float).reshape(-1)
    r, d = x[:4], x[4:]
    rc = r * np.array([1, -1, -1, -1])
    w1, x1, y1, z1 = d
    w2, x2, y2, z2 = rc
    t = 2 * np.array([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                      w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                      w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = _quat_matrix(r), t
    return T


# == 1. YAML bombs: bounded before expansion, parsed once ==================================
def _laughs(levels=9, fanout=9):
    text = "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n"
    for i in range(1, levels + 1):
        text += f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * fanout) + "]\n"
    return text


@pytest.mark.parametrize("kind", ["laughs", "many-aliases", "recursive", "deep", "too-big", "binary",
                                  "two-docs", "python-tag", "bad-date"])
def test_yaml_bombs_are_bounded_before_expansion(tmp_path, capsys, kind):
    text = {"laughs": _laughs(),
            "many-aliases": "a: &a 1\nb: [" + ", ".join(["*a"] * (yaml_io.MAX_ALIASES + 1)) + "]\n",
            "recursive": "joints: &j [*j]\nhome: {}\n",
            "deep": "joints: " + "[" * 100000 + "]" * 100000 + "\n",
            "too-big": "# " + "x" * (yaml_io.MAX_BYTES + 10) + "\n",
            "binary": b"\xff\xfe\x00joints",
            "two-docs": "a: 1\n---\nb: 2\n",
            "python-tag": "a: !!python/object/apply:os.system [echo hi]\n",
            "bad-date": "a: 2020-13-45\n"}[kind]
    p = tmp_path / f"{kind}.yaml"
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    t0 = time.perf_counter()
    with pytest.raises(InputError) as exc:
        yaml_io.load_yaml(str(p), "screw table")
    assert time.perf_counter() - t0 < 5.0, "the bound must act before the expansion"
    msg = str(exc.value)
    assert str(p) in msg and "\n" not in msg
    assert main(["verify", "--model", str(p), "--samples", "1"]) == 2
    assert str(p) in _one_line_error(capsys)


def test_yaml_uses_the_c_loader_and_each_table_is_parsed_once(tmp_path, monkeypatch):
    if getattr(yaml, "CSafeLoader", None) is not None:
        assert issubclass(yaml_io._Loader, yaml.CSafeLoader)
    # a 2 MB table (long comment lines) parses in well under the ~22 s of the pure-Python loader
    big = _write(tmp_path / "big.yaml", yaml.safe_dump(GOOD, sort_keys=False)
                 + "".join(f"# {'x' * 100} {i}\n" for i in range(20000)))
    assert os.path.getsize(big) > 2e6
    t0 = time.perf_counter()
    read_table(big)
    assert time.perf_counter() - t0 < 5.0
    calls = []
    real = yaml_io.load_yaml
    monkeypatch.setattr(yaml_io, "load_yaml", lambda *a, **k: calls.append(a) or real(*a, **k))
    assert main(["generate", "--model", big, "--out", str(tmp_path / "gen")]) == 0
    assert len(calls) == 1, calls


def test_aliases_within_the_bounds_are_fine(tmp_path):
    text = ("joints:\n"
        "  - {name: a, type: revolute, axis: &z [0, 0, 1], point: [0, 0, 0]}\n"
        "  - {name: b, type: revolute, axis: *z, point: [0.1, 0, 0]}\n"
        "home: {position: [0.2, 0, 0], quaternion_wxyz: [1, 0, 0, 0]}\n")
    t = read_table(_write(tmp_path / "alias.yaml", text))
    assert [j.axis for j in t.joints] == [(0.0, 0.0, 1.0)] * 2


# == 2. one-DOF URDFs: import, FK vs Pinocchio, generate + compile =========================
def test_one_dof_urdf_end_to_end(tmp_path, capsys):
    urdf = _write(tmp_path / "one.urdf", ONE_JOINT_URDF)
    m = M.load(urdf, base="base", tip="tool")
    assert m.n == 1
    pm = pin.buildModelFromUrdf(urdf)
    pd = pm.createData()
    tool = pm.getFrameId("tool")
    for qv in (0.0, 0.7, -1.9):
        pin.framesForwardKinematics(pm, pd, np.array([qv]))
        M_ref = pd.oMf[tool].homogeneous          # base link is Pinocchio's world (root)
        assert np.allclose(dq_matrix(m.fk(np.array([qv]))), M_ref, atol=1e-12)
        pin.computeJointJacobians(pm, pd, np.array([qv]))
        J = np.reshape(pin.getFrameJacobian(pm, pd, tool, pin.WORLD), (6, 1))
        assert np.allclose(m.jacobian(np.array([qv])), np.r_[J[3:], J[:3]], atol=1e-12)
    table = str(tmp_path / "table.yaml")
    assert main(["model", "--urdf", urdf, "--base", "base", "--tip", "tool", "--out", table]) == 0
    out = tmp_path / "gen"
    assert main(["generate", "--model", table, "--out", str(out)]) == 0
    (folder,) = [p for p in out.iterdir()]
    subprocess.run(["make", "-s"], cwd=folder, check=True, capture_output=True)
    exe = next(p for p in folder.iterdir() if p.name.endswith("_example"))
    text = subprocess.run([str(exe), "0.7"], check=True, capture_output=True, text=True).stdout
    nums = [float(v) for v in text.replace("[", " ").replace("]", " ").replace("|", " ").split()[2:]]
    pin.framesForwardKinematics(pm, pd, np.array([0.7]))
    assert np.allclose(dq_matrix(nums), pd.oMf[tool].homogeneous, atol=1e-12)
    capsys.readouterr()


# == 3. names that are not C identifiers ===================================================
@pytest.mark.parametrize("name,ok", [("../../x", True), ("robot (1)", True), ("a*/ int x; /* ??/", True),
                                     ("1st arm", True), ({"a": 1}, False), ("a" * 300, False),
                                     (["x"], False), ("", False), ("tab\there", False)])
def test_model_names_are_sanitised_or_refused(tmp_path, capsys, name, ok):
    d = json.loads(json.dumps(GOOD))
    d["name"] = name
    out = tmp_path / "gen"
    rc = main(["generate", "--model", _write(tmp_path / "t.yaml", d), "--out", str(out)])
    if not ok:
        assert rc == 2 and "'name'" in _one_line_error(capsys)
        assert not out.exists()
        return
    assert rc == 0, capsys.readouterr().err
    (folder,) = list(out.iterdir())                    # one folder, inside --out (no ../)
    assert folder.parent == out and folder.name.isidentifier() and "__" not in folder.name
    prefix = json.loads((folder / "manifest.json").read_text())["prefix"]
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fsyntax-only",
                    str(folder / (prefix + ".c")), str(folder / "example.c")], cwd=folder, check=True)
    assert set(os.listdir(tmp_path)) == {"t.yaml", "gen"}


def test_urdf_file_name_with_spaces_and_long_links(tmp_path, capsys):
    urdf = _write(tmp_path / "robot (1).urdf", ONE_JOINT_URDF)
    t = table_from_urdf(urdf, "base", "tool")
    assert t.name.startswith("robot (1)")
    table = _write(tmp_path / "t.yaml", t.to_yaml())
    assert main(["generate", "--model", table, "--out", str(tmp_path / "g")]) == 0
    assert [p.name for p in (tmp_path / "g").iterdir()] == ["robot_1_tool"]
    capsys.readouterr()


# == 4. overflow slips past validation ====================================================
@pytest.mark.parametrize("where,value", [("axis", [1e308, 1e308, 0]), ("point", [1.7e308, 0, 0]),
                                         ("point", [2e6, 0, 0]), ("axis", [1e-300, 0, 0]),
                                         ("position", [0, 0, 1e300]),
                                         ("quaternion_wxyz", [1e308, 1e308, 0, 0])])
def test_overflowing_numbers_are_refused(tmp_path, capsys, where, value):
    d = json.loads(json.dumps(GOOD))
    (d["home"] if where in ("position", "quaternion_wxyz") else d["joints"][0])[where] = value
    p = _write(tmp_path / "t.yaml", d)
    with pytest.raises(InputError, match=where if where != "quaternion_wxyz" else "quaternion"):
        read_table(p)
    assert main(["generate", "--model", p, "--out", str(tmp_path / "g")]) == 2
    assert p in _one_line_error(capsys)
    with pytest.raises(InputError):   # the Python API too (numpy arrays)
        make_joint("j", "revolute", np.array([1e308, 1e308, 0.0]), np.zeros(3))
    # moments of accepted numbers are finite: |p| <= 1e6, |l| = 1
    j = make_joint("j", "revolute", [1e6, 1e6, 1e6], [1e6, -1e6, 1e6])
    assert np.all(np.isfinite(j.moment)) and abs(np.linalg.norm(j.axis) - 1) < 1e-15


# == 5. strict schema =======================================================================
def _mut(path, value=None, delete=False):
    def f(d):
        node = d
        for k in path[:-1]:
            node = node[k]
        if delete:
            node.pop(path[-1])
        else:
            node[path[-1]] = value
    return f


SCHEMA_CASES = {
    "typo-lower": (_mut(["joints", 0, "lowr"], -1.0), "lowr"),
    "top-unknown": (_mut(["joint"], []), "joint"),
    "home-unknown": (_mut(["home", "orientation"], [1, 0, 0, 0]), "orientation"),
    "string-number": (_mut(["joints", 0, "axis"], ["0", "0", "1"]), "axis"),
    "string-limit": (_mut(["joints", 0, "upper"], "2.0"), "upper limit"),
    "bool-number": (_mut(["joints", 1, "point"], [True, 0, 0]), "point"),
    "bool-limit": (_mut(["joints", 0, "velocity"], True), "velocity"),
    "nested-list": (_mut(["joints", 0, "axis"], [[0, 0, 1]]), "axis"),
    "negative-velocity": (_mut(["joints", 0, "velocity"], -1.0), "velocity"),
    "negative-effort": (_mut(["joints", 0, "effort"], -5.0), "effort"),
    "nan-limit": (_mut(["joints", 0, "lower"], float("nan")), "lower"),
    "type-list": (_mut(["joints", 0, "type"], ["revolute"]), "type"),
    "joint-name-dict": (_mut(["joints", 0, "name"], {"x": 1}), "joint name"),
    "base-number": (_mut(["base"], 3), "'base'"),
    "source-list": (_mut(["source"], ["a"]), "'source'"),
    "gravity-alone": (_mut(["gravity"], [0, 0, -9.81]), "gravity"),
    "inertia-unknown": (_mut(["inertias"], [{"mass": 1.0, "com": [0, 0, 0], "inertia": [1, 1, 1, 0, 0, 0],
                                             "masss": 2}] * 2), "masss"),
    "inertia-string-mass": (_mut(["inertias"], [{"mass": "1", "com": [0, 0, 0],
                                                 "inertia": [1, 1, 1, 0, 0, 0]}] * 2), "mass"),
    "placement-unknown": (_mut(["placement"], {"position": [0, 0, 0], "quaternion_wxyz": [1, 0, 0, 0],
                                               "scale": 2}), "scale"),
    "joints-not-list": (_mut(["joints"], {"j1": 1}), "joints"),
    "too-many-joints": (_mut(["joints"], [GOOD["joints"][0] | {"name": f"j{i}"} for i in range(200)]),
                        "joints"),
}


@pytest.mark.parametrize("case", sorted(SCHEMA_CASES))
def test_strict_schema_names_the_key_and_the_file(tmp_path, capsys, case):
    mutate, key = SCHEMA_CASES[case]
    d = json.loads(json.dumps(GOOD))
    mutate(d)
    p = _write(tmp_path / f"{case}.yaml", d)
    with pytest.raises(InputError) as exc:
        read_table(p)
    msg = str(exc.value)
    assert key in msg and p in msg and "\n" not in msg, msg
    assert main(["generate", "--model", p, "--out", str(tmp_path / "g")]) == 2
    _one_line_error(capsys)
    assert not (tmp_path / "g").exists()


def test_every_known_key_is_accepted(tmp_path):
    d = json.loads(json.dumps(GOOD))
    d["source"] = "nowhere.urdf"
    d["placement"] = {"position": [0.0, 0.35, 0.0], "quaternion_wxyz": [1.0, 0.0, 0.0, 0.0]}
    d["gravity"] = [0.0, 0.0, -9.81]
    d["inertias"] = [{"mass": 1.0, "com": [0.1, 0, 0], "inertia": [0.1, 0.2, 0.3, 0, 0, 0]},
                     {"mass": 0.5, "com": [0, 0.2, 0], "inertia": [0.01, 0.02, 0.03, 0, 0, 0]}]
    t = read_table(_write(tmp_path / "all.yaml", d))
    assert t.placement[:3] == (0.0, 0.35, 0.0) and t.extra["dynamics"].n == 2
    q = np.array([0.4, 0.1])
    assert np.allclose(dq_matrix(M.load(str(tmp_path / "all.yaml")).fk(q)), poe_reference(d, q), atol=1e-12)


# == 6. <mimic> joints and closed loops ====================================================
MIMIC_URDF = """<?xml version="1.0"?>
<robot name="m">
  <link name="a"/><link name="b"/><link name="c"/><link name="f"/>
  <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="bc" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/>
    <origin xyz="0.1 0 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/>
    <mimic joint="ab" multiplier="2"/></joint>
  <joint name="bf" type="prismatic"><parent link="b"/><child link="f"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/><mimic joint="ab"/></joint>
</robot>
"""

DETACHED_LOOP_URDF = """<?xml version="1.0"?>
<robot name="x">
  <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="cd" type="revolute"><parent link="c"/><child link="d"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="dc" type="revolute"><parent link="d"/><child link="c"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>
"""


def test_mimic_joints_on_the_chain_are_refused_and_loops_named(tmp_path, capsys):
    urdf = _write(tmp_path / "mimic.urdf", MIMIC_URDF)
    with pytest.raises(InputError, match=r"joint 'bc' .*<mimic>.*'ab'"):
        table_from_urdf(urdf, "a", "c")
    assert main(["model", "--urdf", urdf, "--base", "a", "--tip", "c"]) == 2
    assert "'bc'" in _one_line_error(capsys)
    assert table_from_urdf(urdf, "a", "b").n == 1          # the mimic joints are off this chain
    loop = _write(tmp_path / "loop.urdf", DETACHED_LOOP_URDF)
    for base, tip in (("c", "d"), ("a", "b")):             # the loop is found wherever the chain is
        with pytest.raises(InputError, match="closed kinematic loop not connected to the root"):
            table_from_urdf(loop, base, tip)
    undefined = _write(tmp_path / "undef.urdf", DETACHED_LOOP_URDF.replace('<link name="d"/>', ""))
    with pytest.raises(InputError, match="'d', which is not defined"):
        table_from_urdf(undefined, "a", "b")


# == 7. exit status 2 where 2 is promised ===================================================
@pytest.mark.parametrize("argv,words", [
    (["generate", "--model", "test_chain", "--out", "/proc/x"], "/proc"),
    (["run", "finger-ik", "--out", "/proc/x"], "/proc"),
    (["generate", "--model", "test_chain", "--out", "{tmp}/blocked"], "not a folder"),
    (["run", "finger-ik", "--duration", "inf", "--out", "{tmp}/o"], "--duration"),
    (["run", "thumb-index", "--duration", "inf", "--out", "{tmp}/o"], "--duration"),
    (["run", "finger-ik", "--duration", "nan", "--out", "{tmp}/o"], "--duration"),
    (["run", "rac-screw", "--duration", "1e9", "--out", "{tmp}/o"], "600"),
    (["run", "cts-abs-translation", "--servo-lag", "inf", "--out", "{tmp}/o"], "--servo-lag"),
    (["run", "cts-abs-translation", "--servo-lag", "0", "--out", "{tmp}/o"], "--servo-lag"),
    (["run", "cts-rel-rotation", "--noise", "inf", "--out", "{tmp}/o"], "--noise"),
    (["run", "cts-rel-rotation", "--noise", "-1", "--out", "{tmp}/o"], "--noise"),
    (["run", "rac-screw", "--noise", "0.01", "--out", "{tmp}/o"], "--noise"),
    (["run", "rac-screw", "--out", "{tmp}/foreign"], "not a previous output"),
])
def test_bad_cli_arguments_exit_2_before_any_work(tmp_path, capsys, argv, words):
    (tmp_path / "blocked").mkdir()
    (tmp_path / "blocked" / "test_chain").write_text("a file where the model folder goes")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "notes.txt").write_text("mine")
    before = sorted(str(p) for p in tmp_path.rglob("*"))
    t0 = time.perf_counter()
    assert main([a.replace("{tmp}", str(tmp_path)) for a in argv]) == 2
    assert words in _one_line_error(capsys)
    assert time.perf_counter() - t0 < 20
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before      # nothing written or removed


def test_duration_bound_is_in_the_help():
    run = next(a for a in build_parser()._subparsers._group_actions[0].choices["run"]._actions
               if "--duration" in a.option_strings)
    assert "600" in run.help


# == 8. urdfdom's own stderr ================================================================
def test_urdfdom_stderr_is_one_line(tmp_path):
    bad = _write(tmp_path / "nolimits.urdf", ONE_JOINT_URDF.replace(
        '<limit lower="-2" upper="2" velocity="3" effort="10"/>', ""))
    p = subprocess.run([sys.executable, "-c", "import sys; from screwdq.cli import main; "
                        "sys.exit(main(sys.argv[1:]))", "model", "--urdf", bad, "--base", "base",
                        "--tip", "tool"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("screwdq: error: cannot parse URDF"), p.stderr
    assert "limits" in lines[0]          # urdfdom's first line is kept in our message


# == 9. complete-or-nothing output folders ===================================================
def test_atomic_folder_is_complete_or_nothing(tmp_path):
    target = tmp_path / "out"
    with pytest.raises(RuntimeError):
        with atomic_folder(str(target)) as tmp:
            write_atomic(os.path.join(tmp, "metrics.json"), "{}")
            raise RuntimeError("killed half-way")
    assert os.listdir(tmp_path) == []                    # no target, no .tmp- sibling
    with atomic_folder(str(target), marker="metrics.json") as tmp:
        write_atomic(os.path.join(tmp, "metrics.json"), "1")
        write_atomic(os.path.join(tmp, "old.png"), b"x")
    with atomic_folder(str(target), marker="metrics.json") as tmp:
        write_atomic(os.path.join(tmp, "metrics.json"), "2")
    assert os.listdir(tmp_path) == ["out"] and os.listdir(target) == ["metrics.json"]
    assert (target / "metrics.json").read_text() == "2"
    assert (target / "metrics.json").stat().st_mode & 0o777 == 0o644
    assert target.stat().st_mode & 0o777 == 0o755
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    with pytest.raises(InputError, match="not a previous output"):
        check_replaceable(str(tmp_path / "mine"), marker="metrics.json")


def test_generate_kill_leaves_the_old_library(tmp_path, capsys, monkeypatch):
    table = _write(tmp_path / "t.yaml", GOOD)
    out = tmp_path / "gen"
    assert main(["generate", "--model", table, "--out", str(out)]) == 0
    folder = out / "two"
    old = {p.name: p.read_bytes() for p in folder.iterdir()}
    d = json.loads(json.dumps(GOOD))
    d["joints"][0]["point"] = [0.2, 0.0, 0.2]            # a different model, same name
    _write(tmp_path / "t.yaml", d)
    import screwdq.atomic as at

    n = {"files": 0}
    real = at._write_tree

    def dying(path, files):
        n["files"] += 1
        if n["files"] == 1:
            raise RuntimeError("killed")
        real(path, files)
    monkeypatch.setattr(at, "_write_tree", dying)
    with pytest.raises(RuntimeError):
        main(["generate", "--model", table, "--out", str(out)])
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == old      # old header + old manifest
    assert sorted(os.listdir(out)) == ["two"]                             # no .tmp- left behind
    monkeypatch.setattr(at, "_write_tree", real)
    assert main(["generate", "--model", table, "--out", str(out)]) == 0
    new = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert new.keys() == old.keys() and new != old
    capsys.readouterr()


def test_experiment_folder_appears_only_when_the_run_finished(tmp_path, monkeypatch):
    from screwdq.runtime import experiments
    from screwdq.runtime.output import save_figure, write_metrics

    def half_run(controller, duration, out, **_):
        write_metrics(out, {"x": 1.0})                   # metrics first, then the plot fails
        raise RuntimeError("killed before the plots")

    def full_run(controller, duration, out, **_):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        write_metrics(out, {"x": 2.0})
        save_figure(plt.figure(), out, "plot")
        return {"x": 2.0}

    monkeypatch.setitem(experiments.EXPERIMENTS, "fake",
                        experiments.Experiment("fake", half_run, ("dq",), 1.0, "test", robot=False))
    with pytest.raises(RuntimeError):
        experiments.run("fake", None, None, str(tmp_path / "o"))
    assert os.listdir(tmp_path) == []
    monkeypatch.setitem(experiments.EXPERIMENTS, "fake",
                        experiments.Experiment("fake", full_run, ("dq",), 1.0, "test", robot=False))
    experiments.run("fake", None, None, str(tmp_path / "o"))
    assert sorted(os.listdir(tmp_path / "o")) == ["metrics.json", "plot.png"]
    assert json.load(open(tmp_path / "o" / "metrics.json")) == {"x": 2.0}


# == 10. set-points and laws refuse inputs outside their domain ===============================
def test_setpoint_and_law_domains(tmp_path):
    from screwdq.codegen.clib import load_target_library
    from screwdq.models.control import evaluate_law
    from screwdq.symbolic.trajectory import evaluate_setpoint
    from screwdq.verify import fuzz

    ident = np.r_[1.0, np.zeros(7)]
    z_line = np.r_[0.0, 0, 1, 0.3, 0, 0]
    bad_lines = {"zero": np.zeros(6), "long": 2 * z_line, "not-pluecker": np.r_[0.0, 0, 1, 0, 0, 0.3]}
    lib = load_target_library("baxter_dual")
    for key in ("setpoint_linear", "setpoint_cubic"):
        x_d, _, _ = evaluate_setpoint(key, z_line, ident, ident, 0.5, 0.1, 1.0, 2.0)
        assert abs(x_d[:4] @ x_d[:4] - 1) < 1e-14 and abs(x_d[:4] @ x_d[4:]) < 1e-14
        status, _ = fuzz.raw_call(lib, key, [z_line, ident, ident, [0.5], [0.1], [1.0], [2.0]])
        assert status == 0
        for label, line in bad_lines.items():
            with pytest.raises(InputError, match="line"):
                evaluate_setpoint(key, line, ident, ident, 0.5, 0.1, 1.0, 2.0)
            status, outs = fuzz.raw_call(lib, key, [line, ident, ident, [0.5], [0.1], [1.0], [2.0]])
            assert status == 1 and all(np.all(o == fuzz.SENTINEL) for o in outs), label
        for arg in (1, 2):                                # frame, x0: non-unit DQs
            ins = [z_line, ident, ident, [0.5], [0.1], [1.0], [2.0]]
            ins[arg] = 1.5 * ident
            assert fuzz.raw_call(lib, key, ins)[0] == 1
    lib = load_target_library("baxter_right")
    args = [ident, np.zeros(6), np.zeros(6), ident, np.zeros(6), np.array([190.0, 6.0])]
    assert np.allclose(evaluate_law("rac_dq_acceleration", *args), 0)
    assert fuzz.raw_call(lib, "rac_dq_acceleration", args)[0] == 0
    for i in (0, 3):                                      # x_d, x_c zero
        bad = list(args)
        bad[i] = np.zeros(8)
        with pytest.raises(InputError, match="x_[dc]"):
            evaluate_law("rac_dq_acceleration", *bad)
        status, outs = fuzz.raw_call(lib, "rac_dq_acceleration", bad)
        assert status == 1 and np.all(outs[0] == fuzz.SENTINEL)
    man = lib.manifest
    rec = next(r for r in man["functions"] if r["function"] == "rac_dq_acceleration")
    assert [c["input"] for c in rec["input_checks"]] == ["x_d", "x_c"]


# == 11. a closed pipe ======================================================================
def test_broken_pipe_is_quiet(tmp_path):
    p = subprocess.Popen([sys.executable, "-c", "import sys, time; from screwdq.cli import main; "
                          "time.sleep(1.0); sys.exit(main(sys.argv[1:]))", "model", "--urdf",
                          _write(tmp_path / "one.urdf", ONE_JOINT_URDF), "--base", "base", "--tip", "tool"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()                                      # `| head` that has already left
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 141
    assert err == "", err


def test_broken_pipe_in_process(monkeypatch, tmp_path):
    class Closed:
        def write(self, s):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(sys, "stdout", Closed())
    assert main(["model", "--urdf", _write(tmp_path / "one.urdf", ONE_JOINT_URDF), "--base", "base",
                 "--tip", "tool"]) == 141


# == 12. the versions that shape generated/ are pinned ==========================================
def test_versions_that_shape_the_generated_bytes_are_pinned(tmp_path, capsys):
    """pyproject declares ranges; constraints.txt pins the exact generator set generated/ was
    made with, which is what is installed here and what the manifests record; a manifest made
    with another CasADi is named in one line by `generate --check`."""
    from importlib.metadata import version

    with open(os.path.join(ROOT, "constraints.txt"), encoding="utf-8") as fh:
        pins = dict(ln.split("==") for ln in fh.read().split() if "==" in ln and not ln.startswith("#"))
    man = json.load(open(os.path.join(ROOT, "generated", "baxter_right", "manifest.json")))
    for name in ("casadi", "pin", "example-robot-data", "mpmath", "osqp"):
        assert pins[name] == version(name) == man["generator_versions"][name], name
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as fh:
        deps = tomllib.load(fh)["project"]["dependencies"]
    assert not [d for d in deps if "==" in d]                # ranges a user's project can live with
    out = tmp_path / "gen"
    table = _write(tmp_path / "t.yaml", GOOD)
    assert main(["generate", "--model", table, "--out", str(out)]) == 0
    mp = out / "two" / "manifest.json"
    m = json.loads(mp.read_text())
    m["generator_versions"]["casadi"] = "3.6.0"
    mp.write_text(json.dumps(m, indent=1, sort_keys=True) + "\n")
    src = out / "two" / "sdq_two.c"
    src.write_text(src.read_text() + "\n/* edited */\n")
    capsys.readouterr()
    assert main(["generate", "--model", table, "--out", str(out), "--check"]) == 0
    text = capsys.readouterr().out
    assert "casadi 3.6.0 (installed " in text and "same functions" in text


# == 13. property: corrupted tables → exit 0 and a correct model, or exit 2, one line, nothing ==
BAD_VALUES = st.one_of(st.text(max_size=8), st.booleans(), st.none(), st.just([]), st.just({}),
                       st.just([[0.0, 0.0, 1.0]]), st.floats(allow_nan=True, allow_infinity=True),
                       st.integers(min_value=-10**30, max_value=10**30),
                       st.lists(st.floats(-1e6, 1e6), min_size=0, max_size=5),
                       st.sampled_from(["revolute", "prismatic", "continuous", "helical"]))

PATHS = ([["name"], ["base"], ["tip"], ["source"], ["home"], ["joints"], ["home", "position"],
          ["home", "quaternion_wxyz"]]
         + [["joints", k, key] for k in (0, 1) for key in
            ("name", "type", "axis", "point", "lower", "upper", "velocity", "effort")])


@st.composite
def corrupted(draw):
    """A table dict (deep copy of GOOD) with a few corruptions, and how to write it."""
    d = json.loads(json.dumps(GOOD))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        node = d
        try:
            for k in path[:-1]:
                node = node[k]
            action = draw(st.sampled_from(["delete", "value", "scale", "unknown"]))
            if action == "delete":
                node.pop(path[-1], None)
            elif action == "value":
                node[path[-1]] = draw(BAD_VALUES)
            elif action == "scale" and isinstance(node.get(path[-1]), list):
                k = draw(st.integers(-320, 320))
                node[path[-1]] = [v * 10.0 ** k if isinstance(v, float) else v for v in node[path[-1]]]
            elif action == "unknown":
                node[draw(st.sampled_from(["lowr", "axes", "extra", "Name"]))] = 1.0
        except (KeyError, IndexError, TypeError, AttributeError, OverflowError):
            pass
    alias = draw(st.sampled_from(["none", "shared", "bomb"]))
    return d, alias, draw(st.integers(2, 9))


def _yaml_text(d, alias, fan) -> str:
    text = yaml.safe_dump(d, sort_keys=False, default_flow_style=None, allow_unicode=True)
    if alias == "bomb":      # nested anchors as an extra key: refused by a bound or as unknown
        text = _laughs(levels=fan, fanout=fan) + text
    elif alias == "shared" and isinstance(d.get("joints"), list) and len(d["joints"]) == 2 \
            and isinstance(d["joints"][0], dict) and isinstance(d["joints"][1], dict) \
            and isinstance(d["joints"][0].get("point"), list) and len(d) > 1:
        # the second joint's point is an alias of the first's (a valid YAML reuse)
        j0, j1 = dict(d["joints"][0]), dict(d["joints"][1])
        j0.pop("point", None)
        j1.pop("point", None)
        pt = d["joints"][0]["point"]
        d["joints"][1]["point"] = pt

        def flow(x):
            return yaml.safe_dump(x, default_flow_style=True, width=10**9, allow_unicode=True).strip()
        rest = {k: v for k, v in d.items() if k != "joints"}
        text = (yaml.safe_dump(rest, sort_keys=False, default_flow_style=None, width=10**9, allow_unicode=True)
                + "joints:\n  - " + flow(j0)[:-1] + (", " if j0 else "") + "point: &p " + flow(pt)
                + "}\n  - " + flow(j1)[:-1] + (", " if j1 else "") + "point: *p}\n")
    return text


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(corrupted())
def test_property_corrupted_tables_keep_the_promise(case):
    d, alias, fan = case
    work = tempfile.mkdtemp(prefix="sdq-prop-")
    try:
        path = os.path.join(work, "table.yaml")
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(_yaml_text(d, alias, fan))
        out = os.path.join(work, "gen")
        import contextlib
        import io

        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            try:
                rc = main(["generate", "--model", path, "--out", out])
            except InputError as exc:  # pragma: no cover - must never escape main
                pytest.fail(f"InputError escaped main: {exc}")
        event(f"exit {rc}" + (f" ({alias} aliases)" if alias != "none" else ""))
        if rc == 0:
            (folder,) = os.listdir(out)
            files = set(os.listdir(os.path.join(out, folder)))
            assert {"manifest.json", "CMakeLists.txt", "Makefile"} <= files
            m = M.load(path)
            assert m.n == len(d["joints"])
            rng = np.random.default_rng(0)
            for _ in range(3):   # FK against the numbers as the user wrote them (numpy PoE)
                q = rng.uniform(-1.5, 1.5, m.n)
                ref = poe_reference(d, q)
                assert np.allclose(dq_matrix(m.fk(q)), ref, atol=1e-9 * max(1.0, np.abs(ref).max()))
        else:
            assert rc == 2, err.getvalue()
            lines = err.getvalue().strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("screwdq: error: "), err.getvalue()
            assert not os.path.exists(out)
            assert os.listdir(work) == ["table.yaml"]          # no .tmp- folder either
    finally:
        shutil.rmtree(work, ignore_errors=True)
