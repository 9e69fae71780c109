"""Every input is a bounded regular file (models/input_file.py, urdf_import's bounds, issue 24 item 10).

A FIFO named as ``--model`` used to block forever; a huge URDF ran for minutes (Pinocchio's parser
is quadratic in the links) or crashed the interpreter (it recurses per level).  Each case must now
be one line on stderr, exit 2, and nothing written.
"""
from __future__ import annotations

import contextlib
import io
import os
import signal

import pytest

from screwdq.cli import main
from screwdq.models import urdf_import

TEST_URDF = os.path.join(os.path.dirname(urdf_import.__file__), "data", "test_chain.urdf")


@contextlib.contextmanager
def deadline(seconds: int):
    """Fail instead of hanging (the FIFO cases blocked forever before the fix)."""
    def boom(*_):
        raise TimeoutError(f"still blocked after {seconds} s")
    old = signal.signal(signal.SIGALRM, boom)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def run_cli(args) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(args)
    return rc, err.getvalue()


def one_line_error(rc, err, *words):
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("screwdq: error: "), err
    for w in words:
        assert w in lines[0], err


@pytest.mark.parametrize("suffix,args", [
    (".yaml", ["generate"]), (".yaml", ["count"]), (".yaml", ["verify"]),
    (".urdf", ["verify", "--base", "base_link", "--tip", "tool"]), (".urdf", ["verify"]),
])
def test_a_fifo_as_model_is_refused_at_once(tmp_path, suffix, args):
    fifo = tmp_path / f"robot{suffix}"
    os.mkfifo(fifo)
    with deadline(60):
        rc, err = run_cli(args[:1] + ["--model", str(fifo)] + args[1:] + (
            ["--out", str(tmp_path / "gen")] if args[0] == "generate" else []))
    assert rc == 2, err
    if "--base" in args or suffix == ".yaml":
        one_line_error(rc, err, "FIFO", str(fifo))
    assert sorted(os.listdir(tmp_path)) == [fifo.name]


def test_a_fifo_as_urdf_of_screwdq_model_and_of_a_robot_file(tmp_path):
    fifo = tmp_path / "arm.urdf"
    os.mkfifo(fifo)
    robot = tmp_path / "r.yaml"
    robot.write_text(f"name: r\nurdf: {fifo}\narms:\n  - {{name: a, base: base_link, tip: tool}}\n")
    with deadline(60):
        one_line_error(*run_cli(["model", "--urdf", str(fifo), "--base", "a", "--tip", "b"]), "FIFO")
        one_line_error(*run_cli(["generate", "--model", str(robot), "--out", str(tmp_path / "g")]), "FIFO")
    assert not (tmp_path / "g").exists()


def _chain_urdf(n_links: int, wide: bool, pad: int = 0) -> str:
    """``n_links`` links hanging from one root (``wide``) or in one line, fixed joints."""
    parts = ['<robot name="big"><link name="l0"/>']
    for i in range(1, n_links):
        parts.append(f'<link name="l{i}"/><joint name="j{i}" type="fixed"><parent link="l{0 if wide else i - 1}"/>'
                     f'<child link="l{i}"/><origin xyz="0 0 0.01"/></joint>')
    parts.append("<!--" + "x" * pad + "-->" if pad else "")
    return "".join(parts) + "</robot>"


@pytest.mark.parametrize("what,text,word", [
    ("too many links", _chain_urdf(urdf_import.MAX_URDF_LINKS + 1, wide=True), "links"),
    ("too deep", _chain_urdf(urdf_import.MAX_URDF_DEPTH + 2, wide=False), "below the root"),
    ("too large", _chain_urdf(3, wide=True, pad=urdf_import.MAX_URDF_BYTES), "larger than"),
])
def test_huge_urdfs_are_refused_before_pinocchio_parses_them(tmp_path, what, text, word):
    path = tmp_path / "big.urdf"
    path.write_text(text)
    one_line_error(*run_cli(["verify", "--model", str(path), "--base", "l0", "--tip", "l1"]), word, str(path))


def test_bounds_leave_every_shipped_urdf_in():
    """The bounds are far above any real robot: example-robot-data's largest URDFs pass them."""
    for path in urdf_import.list_urdfs():
        if os.path.getsize(path) > 100_000:
            urdf_import.check_urdf_tree(path)
