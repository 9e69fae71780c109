"""The CLI: exit codes 0/1/2, one-line errors, JSON report, and a check that can fail."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import yaml

import screwdq.models as M
from screwdq.cli import main
from screwdq.models.urdf_import import baxter_urdf


def run(*args):
    p = subprocess.run([sys.executable, "-m", "screwdq.cli", *args], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def test_verify_passes_and_writes_json(tmp_path):
    out = tmp_path / "sub" / "report.json"
    code, stdout, _ = run("verify", "--model", "test_chain", "--samples", "30", "--json", str(out))
    assert code == 0, stdout
    rep = json.loads(out.read_text())
    assert rep["passed"] and len(rep["checks"]) >= 7      # kinematics (7) + dynamics vs Pinocchio
    kin = [c for c in rep["checks"] if c["name"].startswith(("fk ", "jacobian", "conventional_jacobian"))]
    assert len(kin) == 7 and all(c["samples"] == 30 for c in kin)
    assert "0 failed" in stdout


def test_verify_fails_on_a_wrong_model(tmp_path):
    """A screw table 1 µm off the URDF must fail the Pinocchio checks (exit 1)."""
    d = M.builtin_table("baxter_right").to_dict()
    d["name"] = "perturbed"
    d["joints"][3]["point"][2] += 1e-6
    p = tmp_path / "perturbed.yaml"
    p.write_text(yaml.safe_dump(d))
    out = tmp_path / "r.json"
    code, stdout, _ = run("verify", "--model", str(p), "--samples", "20", "--json", str(out))
    assert code == 1
    rep = json.loads(out.read_text())
    failed = {c["name"] for c in rep["checks"] if not c["passed"]}
    assert "fk vs pinocchio" in failed and "jacobian vs pinocchio" in failed


def test_model_command_writes_yaml(tmp_path):
    out = tmp_path / "arm.yaml"
    assert main(["model", "--urdf", baxter_urdf(), "--base", "base", "--tip", "left_hand_link",
                 "--out", str(out)]) == 0
    m = M.load(str(out))
    ref = M.load("baxter_left")
    q = np.linspace(-0.5, 0.5, 7)
    assert np.allclose(m.fk(q), ref.fk(q), atol=1e-15)


def test_bad_input_exit_2_one_line(tmp_path):
    cases = [
        ("verify", "--model", "nope"),
        ("verify", "--samples", "0"),
        ("verify", "--samples", "many"),
        ("model", "--urdf", baxter_urdf(), "--base", "base", "--tip", "nowhere"),
        ("model", "--urdf", str(tmp_path / "absent.urdf"), "--base", "a", "--tip", "b"),
        ("model", "--urdf", baxter_urdf()),
        ("frobnicate",),
        (),
    ]
    for args in cases:
        code, stdout, stderr = run(*args)
        assert code == 2, (args, code, stderr)
        last = [l for l in stderr.strip().splitlines() if l.strip()]
        assert last and "error" in last[-1], (args, stderr)


def test_model_out_not_half_written(tmp_path):
    out = tmp_path / "arm.yaml"
    code, _, _ = run("model", "--urdf", baxter_urdf(), "--base", "base", "--tip", "bad", "--out", str(out))
    assert code == 2 and not out.exists()
    assert not [f for f in os.listdir(tmp_path) if f.startswith(".tmp")]


def test_run_command(tmp_path):
    out = tmp_path / "run"
    code, stdout, stderr = run("run", "cts-rel-rotation", "--controller", "dq", "--duration", "1.5",
                               "--out", str(out))
    assert code == 0, stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["controller"] == "dq" and m["duration_s"] == 1.5
    assert {"abs_dq_components.png", "rel_dq_components.png", "error_norms.png"} <= set(os.listdir(out))
    for args in (("run", "cts-nothing"), ("run", "cts-rel-rotation", "--controller", "pid"),
                 ("run", "cts-rel-rotation", "--duration", "-2")):
        code, _, stderr = run(*args)
        assert code == 2 and "error" in stderr.strip().splitlines()[-1]
