"""`screwdq report`: the page, its images in headless Chromium, and a failing stage."""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys

import pytest

from screwdq import report as rp


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "report"
    p = subprocess.run([sys.executable, "-m", "screwdq.cli", "report", "--quick", "--out", str(out)],
                       capture_output=True, text=True)
    return out, p


def test_report_quick(quick_report):
    out, p = quick_report
    assert p.returncode == 0, p.stdout + p.stderr[-3000:]
    page = (out / "index.html").read_text()
    for section in ("Operation counts vs Table 2.1", "Verification", "Errata", "Experiments", "Bench"):
        assert section in page
    data = json.loads((out / "report.json").read_text())
    assert all(s["ok"] for s in data["stages"].values())
    assert set(data["errata"]) == set(rp.ERRATA)
    assert (out / "report.md").exists()
    assert not [f for f in os.listdir(out.parent) if f.startswith(".report-")]


def test_report_images_load_in_chromium(quick_report):
    out, p = quick_report
    exe = _chromium()
    if not exe:
        pytest.skip("chromium is not installed (Debian package chromium)")
    page = (out / "index.html").read_text()
    n = len(re.findall(r"<img ", page))
    assert n > 0
    dom = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=10000",
                          "--dump-dom", (out / "index.html").as_uri()], capture_output=True, text=True,
                         timeout=120).stdout
    title = re.search(r"<title>([^<]*)</title>", dom).group(1)
    assert title == f"screwdq report: images {n}/{n}", title


def test_failed_stage_is_shown_and_others_run(tmp_path, monkeypatch):
    monkeypatch.setattr(rp, "_stage_verify", lambda quick: {"checks": [], "findings": [], "passed": True,
                                                             "samples": 0, "seconds": 0.0})
    monkeypatch.setattr(rp, "_stage_bench", lambda quick: (_ for _ in ()).throw(RuntimeError("no compiler")))
    monkeypatch.setattr(rp, "_stage_experiments", lambda out, quick: {})
    code = rp.report(str(tmp_path / "r"), quick=True, progress=False)
    assert code == 1
    page = (tmp_path / "r" / "index.html").read_text()
    assert "bench failed" in page and "no compiler" in page
    stages = json.loads((tmp_path / "r" / "report.json").read_text())["stages"]
    assert stages["count"]["ok"] and not stages["bench"]["ok"]
