"""`screwdq report`: the page leads with verdicts, its images load in headless Chromium, files are
world-readable, and a failing stage is shown while the others run."""
from __future__ import annotations

import json
import os
import re
import shutil
import stat
import subprocess
import sys

import pytest

from screwdq import report as rp
from screwdq.claims import ERRATA, VERDICTS


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    """``screwdq report --quick`` into a temporary folder (a few minutes).

    ``SCREWDQ_TEST_REPORT=DIR`` checks the report a ``screwdq report --quick --out DIR`` of the
    same tree has just written instead (CI runs that command first, as the README's main job, so
    the suite does not run it a second time); its exit status was 0 or CI stopped there.
    """
    pre = os.environ.get("SCREWDQ_TEST_REPORT")
    if pre and os.path.isfile(os.path.join(pre, "index.html")):
        from pathlib import Path

        return Path(pre).resolve(), subprocess.CompletedProcess(["screwdq", "report"], 0, "", "")
    out = tmp_path_factory.mktemp("rep") / "report"
    p = subprocess.run([sys.executable, "-m", "screwdq.cli", "report", "--quick", "--out", str(out)],
                       capture_output=True, text=True)
    return out, p


def _modes(root):
    """Paths under ``root`` whose mode is not 0755 (folders) / 0644 (files)."""
    bad = []
    for dp, dirs, files in os.walk(root):
        if stat.S_IMODE(os.stat(dp).st_mode) != 0o755:
            bad.append(dp)
        bad += [os.path.join(dp, f) for f in files if stat.S_IMODE(os.stat(os.path.join(dp, f)).st_mode) != 0o644]
    return bad


def test_report_quick(quick_report):
    out, p = quick_report
    assert p.returncode == 0, p.stdout + p.stderr[-3000:]
    page = (out / "index.html").read_text()
    for section in ("Thesis claims", "Errata of the thesis", "Operation counts vs Table 2.1", "Verification",
                    "Experiments", "Bench"):
        assert section in page
    assert page.index("Thesis claims") < page.index("id='stages'") < page.index("id='ev-bench'")
    assert "SPEC" not in page and "\r" not in p.stderr       # no outside documents; no bars in a log
    data = json.loads((out / "report.json").read_text())
    assert all(s["ok"] for s in data["stages"].values())
    bench = data["stages"]["bench"]["status"]
    missed = [r["name"] for r in data["bench"] if r.get("target_met") is False]
    assert bench == ("targets missed" if missed else "ok")
    assert {"py_batch_fk_jacobian_100k", "py_single_fk"} <= {r["name"] for r in data["bench"]}
    assert set(data["errata"]) == set(rp.ERRATA)
    claims = data["claims"]
    assert len(claims) >= 25 and all(c["verdict"] in VERDICTS for c in claims)
    for c in claims:   # every evidence link lands on an anchor of the page
        assert f"id='{c['evidence'][1:]}'" in page, c
    assert sum(c["verdict"] != "not checked" for c in claims) >= 20
    assert (out / "report.md").exists() and "| **reproduced** |" in (out / "report.md").read_text()
    assert not [f for f in os.listdir(out.parent) if f.startswith((f".tmp-{out.name}-", f".old-{out.name}-"))]
    assert not _modes(out)


def test_report_in_chromium(quick_report):
    """The summary table and every image, as a browser shows them (fails in CI without a browser)."""
    out, p = quick_report
    exe = _chromium()
    if not exe:
        if os.environ.get("CI"):
            pytest.fail("CI is set but no chromium is installed (.ci/run installs Debian's chromium)")
        pytest.skip("chromium is not installed (Debian package chromium)")
    page = (out / "index.html").read_text()
    n = len(re.findall(r"<img ", page))
    assert n > 10
    dom = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=10000",
                          "--dump-dom", (out / "index.html").as_uri()], capture_output=True, text=True,
                         timeout=180).stdout
    title = re.search(r"<title>([^<]*)</title>", dom).group(1)
    assert title == f"screwdq report: images {n}/{n}", title
    table = re.search(r'<table id="claims-table">(.*?)</table>', dom, re.S).group(1)
    rows = re.findall(r'<tr id="(claim-[^"]+)" data-verdict="([^"]+)">', table)
    assert len(rows) >= 25 and {v for _, v in rows} <= set(VERDICTS)
    errata = re.search(r'<table id="errata-table">(.*?)</table>', dom, re.S).group(1)
    assert len(re.findall(r"<tr>", errata)) == len(ERRATA) + 1
    # the summary is the first thing on the page: before the stages and every plot
    assert dom.index('id="claims-table"') < dom.index('id="stages"') < dom.index("<img")


def _stub(monkeypatch, bench_rows=()):
    monkeypatch.setattr(rp, "_stage_verify", lambda quick: {"checks": [], "findings": [], "passed": True,
                                                             "samples": 0, "seconds": 0.0})
    monkeypatch.setattr(rp, "_stage_experiments", lambda out, quick, model: {})
    monkeypatch.setattr(rp, "_stage_count", lambda quick: [])
    if bench_rows:
        monkeypatch.setattr(rp, "_stage_bench", lambda quick, **kw: {
            "rows": list(bench_rows), "flops_per_ns": 1.0, "sincos_ns": 9.0, "checks": {}})


def test_failed_stage_is_shown_and_others_run(tmp_path, monkeypatch):
    _stub(monkeypatch)
    monkeypatch.setattr(rp, "_stage_bench", lambda quick, **kw: (_ for _ in ()).throw(RuntimeError("no compiler")))
    code = rp.report(str(tmp_path / "r"), quick=True, progress=False, model="baxter")
    assert code == 1
    page = (tmp_path / "r" / "index.html").read_text()
    assert "bench failed" in page and "no compiler" in page
    stages = json.loads((tmp_path / "r" / "report.json").read_text())["stages"]
    assert stages["count"]["ok"] and not stages["bench"]["ok"] and stages["bench"]["status"] == "FAILED"
    claims = json.loads((tmp_path / "r" / "report.json").read_text())["claims"]
    assert {c["verdict"] for c in claims} == {"not checked", "reproduced"}   # only the DQ product is computed


def _row(name, ours, pin, target=None, met=None, **kw):
    r = {"name": name, "ours_ns": ours, "ours_min_ns": ours, "ours_max_ns": ours, "pinocchio_ns": pin,
         "pinocchio_min_ns": pin, "pinocchio_max_ns": pin, "ratio": pin / ours, **kw}
    if target:
        r.update(target=target, target_met=met)
    return r


def test_missed_target_is_not_ok_and_drawn(tmp_path, monkeypatch, capsys):
    """A bench row that misses its target: stage "targets missed" (exit 0), the chart marks it;
    files readable by everyone whatever the umask; progress without carriage returns in a log."""
    _stub(monkeypatch, [_row("fk", 100.0, 200.0), _row("fk_jacobian", 150.0, 300.0, "ratio >= 3", False,
                                                       matrix_ns=170.0)])
    old = os.umask(0o077)
    try:
        code = rp.report(str(tmp_path / "r"), quick=True, progress=True, model="baxter")
    finally:
        os.umask(old)
    assert code == 0
    data = json.loads((tmp_path / "r" / "report.json").read_text())
    assert data["stages"]["bench"]["status"] == "targets missed" and data["stages"]["bench"]["ok"]
    page = (tmp_path / "r" / "index.html").read_text()
    assert "Targets missed: fk_jacobian" in page and "bench.png" in page
    assert (tmp_path / "r" / "bench.png").stat().st_size > 10_000
    assert not _modes(tmp_path / "r")
    err = capsys.readouterr().err
    assert "report [2/4] running bench" in err and "\r" not in err
    _stub(monkeypatch, [_row("fk", 100.0, 200.0), _row("fk_jacobian", 90.0, 300.0, "ratio >= 3", True)])
    rp.report(str(tmp_path / "r2"), quick=True, progress=False, model="baxter")
    data = json.loads((tmp_path / "r2" / "report.json").read_text())
    assert data["stages"]["bench"]["status"] == "ok"
