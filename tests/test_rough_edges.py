"""The rough edges a new user hits (issue 17, part 3), one test each."""
from __future__ import annotations

import io
import os
import re
import subprocess
import sys

import pytest
import yaml

from screwdq import codegen, models
from screwdq.cli import main
from screwdq.runtime.progress import Progress

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TEST_URDF = os.path.join(ROOT, "models", "data", "test_chain.urdf")
README = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()


def test_run_help_lists_every_experiment(capsys):
    from screwdq.runtime import experiments

    with pytest.raises(SystemExit) as exc:
        main(["run", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name, e in experiments.EXPERIMENTS.items():
        assert re.search(rf"^  {re.escape(name)} +{re.escape(e.summary)}", out, re.M), name
        assert f"`{name}`" in README, f"README does not list {name}"
    assert {"foam-bc", "foam-boc", "rope-u", "rope-s"} <= set(experiments.EXPERIMENTS)


def test_verify_urdf_says_how_to_give_base_and_tip(capsys):
    assert main(["verify", "--model", TEST_URDF]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--base LINK --tip LINK" in err
    assert "root link world" in err and "leaf links tool" in err        # the file's own links
    assert main(["verify", "--model", TEST_URDF, "--base", "base_link", "--tip", "tool", "--samples", "5"]) == 0


def test_unknown_model_lists_every_accepted_name(capsys):
    assert main(["verify", "--model", "nope"]) == 2
    err = capsys.readouterr().err
    names = [n for v in models.model_names().values() for n in v] + ["ar10"]
    assert len(names) > 10
    for n in names:
        assert re.search(rf"\b{re.escape(n)}\b", err), n


def test_generate_user_model_writes_to_the_current_folder(tmp_path, monkeypatch, capsys):
    d = models.builtin_table("test_chain").to_dict()
    d["name"] = "my_arm_rough_edges"
    (tmp_path / "arm.yaml").write_text(yaml.safe_dump(d))
    monkeypatch.chdir(tmp_path)
    assert main(["generate", "--model", "arm.yaml"]) == 0
    assert (tmp_path / "generated" / "my_arm_rough_edges" / "sdq_my_arm_rough_edges.c").is_file()
    assert not os.path.exists(os.path.join(ROOT, "generated", "my_arm_rough_edges"))
    # built-in libraries: the source tree's generated/ when running from it, else ./generated too
    assert codegen.generation_folder([codegen.TARGETS["baxter_right"]]) == os.path.join(ROOT, "generated")
    assert codegen.generation_folder(codegen.resolve_targets("pr2")) == str(tmp_path / "generated")
    monkeypatch.setattr(codegen, "source_tree", lambda: None)        # an installed screwdq
    assert codegen.generation_folder([codegen.TARGETS["baxter_right"]]) == str(tmp_path / "generated")


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_progress_bar_only_on_a_terminal():
    log, tty = io.StringIO(), _Tty()
    for stream in (log, tty):
        with Progress(100, "task", stream=stream) as p:
            for k in range(100):
                p.update(k)
    assert "\r" not in log.getvalue() and log.getvalue().startswith("task: done in")
    assert "\r" in tty.getvalue()


def test_run_finger_ik_summary_and_log_without_carriage_returns(tmp_path):
    p = subprocess.run([sys.executable, "-m", "screwdq.cli", "run", "finger-ik", "--duration", "1.5",
                        "--out", str(tmp_path / "fik")], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    assert re.search(r"^  λ 0\.5: x_error_mm [-\d.e]+, y_error_mm", p.stdout, re.M), p.stdout
    assert "\r" not in p.stderr and "\r" not in p.stdout


def test_bench_stage_reports_progress(tmp_path, monkeypatch, capsys):
    from screwdq import report as rp

    def bench(quick, say=None):
        say("compiling the harness")
        return {"rows": [], "flops_per_ns": 1.0, "sincos_ns": 9.0, "checks": {}}
    monkeypatch.setattr(rp, "_stage_verify", lambda quick: {"checks": [], "findings": [], "passed": True,
                                                             "samples": 0, "seconds": 0.0})
    monkeypatch.setattr(rp, "_stage_count", lambda quick: [])
    monkeypatch.setattr(rp, "_stage_experiments", lambda out, quick, model: {})
    monkeypatch.setattr(rp, "_stage_bench", bench)
    rp.report(str(tmp_path / "r"), quick=True, progress=True, model="baxter")
    err = capsys.readouterr().err
    assert "report [2/4] bench: compiling the harness" in err and "\r" not in err


def test_tests_use_a_temporary_cache():
    from screwdq.codegen.clib import cache_root

    home_cache = os.path.join(os.path.expanduser("~"), ".cache")
    for k in ("SCREWDQ_CACHE", "XDG_CACHE_HOME", "MPLCONFIGDIR"):
        assert not os.path.abspath(os.environ[k]).startswith(home_cache), k
    assert os.path.abspath(cache_root()) == os.path.abspath(os.environ["SCREWDQ_CACHE"])


def test_import_from_the_folder_above_a_clone(tmp_path):
    """``import screwdq`` where ``./screwdq`` is a clone (here: a link to this source tree)."""
    os.symlink(ROOT, tmp_path / "screwdq")
    code = ("import numpy as np, screwdq\n"
            "from screwdq import models\n"
            "from screwdq.errors import InputError\n"
            "assert screwdq.__version__ and callable(screwdq.load)\n"
            "assert abs(models.load('test_chain').fk(np.zeros(4))[0]) <= 1\n"
            "print(screwdq.__file__)\n")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.strip() == str(tmp_path / "screwdq" / "__init__.py")


def test_example_robot_data_urdfs_listed_and_resolved(tmp_path, capsys):
    assert main(["model", "--erd", "baxter"]) == 0
    out = capsys.readouterr().out
    m = re.search(r"^erd:(baxter_description/urdf/baxter\.urdf)  (\S+)$", out, re.M)
    assert m and os.path.isfile(m.group(2))
    assert main(["model", "--urdf", "erd:" + m.group(1), "--base", "base", "--tip", "right_hand_link",
                 "--out", str(tmp_path / "arm.yaml")]) == 0
    assert len(yaml.safe_load((tmp_path / "arm.yaml").read_text())["joints"]) == 7
    assert main(["model", "--erd", "no-such-robot"]) == 2
    assert "screwdq model --erd" in README and "cmeel.prefix/share/example-robot-data/robots" in README


SHIPPED = ("symbolic", "models", "codegen", "runtime", "verify", "screwdq", "generated", "docs")


def test_no_reference_to_documents_outside_the_repository(capsys):
    hits = []
    for folder in SHIPPED:
        for dp, _, files in os.walk(os.path.join(ROOT, folder)):
            for f in files:
                if f.endswith((".py", ".c", ".h", ".json", ".md", ".yaml", ".txt", ".in", ".cpp")):
                    text = open(os.path.join(dp, f), encoding="utf-8", errors="replace").read()
                    hits += [f"{dp}/{f}" for _ in re.findall(r"\bSPEC\b", text)]
    assert not re.search(r"\bSPEC\b", README)
    assert not hits, hits[:10]
    for cmd in ([], ["verify"], ["generate"], ["count"], ["run"], ["bench"], ["report"], ["model"]):
        with pytest.raises(SystemExit):
            main(cmd + ["--help"])
        assert "SPEC" not in capsys.readouterr().out


def test_ci_installs_a_browser_and_keeps_the_readme_commands():
    ci = open(os.path.join(ROOT, ".ci", "run"), encoding="utf-8").read()
    assert "command -v chromium" in ci and "apt-get update && apt-get install -y chromium" in ci
    block = re.search(r"## Set up \(fresh machine\)\n\n```sh\n(.*?)```", README, re.S).group(1)
    install, test = block.strip().splitlines()          # exactly two commands
    assert install in ci.splitlines() and test in ci.splitlines()
