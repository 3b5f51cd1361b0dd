"""A build killed with SIGKILL left its hidden staging folder beside the output for ever.

Regression (issue 10 item 4): ``run_build`` stages into ``.<output>.building.<random>`` and
removes it on any exception, but SIGKILL (or a power cut) runs no handler, so the folder stayed.
The staging folder's name now carries the build's pid; the next build of the same output
removes the folders whose process is gone and never one whose process is alive.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from catr_fab import cli
from catr_fab.pipeline import staging_prefix


@pytest.fixture
def foundation_stages(monkeypatch):
    """Only the analyse and kinematics stages (the pattern of tests/test_cli.py): fast builds."""
    from catr_fab import pipeline

    monkeypatch.setattr(pipeline, "STAGES", [s for s in pipeline.STAGES if s.name in ("analyse", "kinematics")])


def _dead_pid() -> int:
    """The pid of a process that has exited and been reaped (so it no longer exists)."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def _folder(parent: Path, dest: Path, kind: str, pid: int) -> Path:
    path = parent / (staging_prefix(dest, kind, pid) + "abc123_x")
    path.mkdir()
    (path / "half-written.stl").write_bytes(b"solid")
    return path


def test_stale_staging_removed_live_kept(tmp_path, capsys, foundation_stages):
    dest = tmp_path / "robot"
    dead = _dead_pid()
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    try:
        stale_building = _folder(tmp_path, dest, "building", dead)
        stale_old = _folder(tmp_path, dest, "old", dead)
        live_other = _folder(tmp_path, dest, "building", sleeper.pid)    # a concurrent build
        live_self = _folder(tmp_path, dest, "building", os.getpid())     # this very process
        other_output = _folder(tmp_path, tmp_path / "robot2", "building", dead)  # not this output's
        # A name that only looks like a staging folder of this output is left alone.
        lookalike = tmp_path / f".robot.building.{dead}-nothost0.abc"
        lookalike.mkdir()

        assert cli.main(["build", "-o", str(dest), "--quiet"]) == 0, capsys.readouterr().err
        assert (dest / "manifest.json").is_file()
        assert not stale_building.exists() and not stale_old.exists()
        for kept in (live_other, live_self, other_output, lookalike):
            assert kept.is_dir() and (kept.exists()), kept
        assert (live_other / "half-written.stl").read_bytes() == b"solid"  # untouched inside too
    finally:
        sleeper.kill()
        sleeper.wait()


SLOW_BUILD = """
import sys, time
from pathlib import Path
from catr_fab import cli, pipeline

def stall(ctx):
    (ctx.out / "stalled").write_text("x")
    time.sleep(120)
    return []

pipeline.STAGES[:] = [s for s in pipeline.STAGES if s.name == "analyse"] + [pipeline.Stage("stall", stall, reads=("analyse",))]
sys.exit(cli.main(sys.argv[1:]))
"""


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_sigkilled_build_is_cleaned_by_the_next(tmp_path, capsys, foundation_stages):
    dest = tmp_path / "robot"
    proc = subprocess.Popen([sys.executable, "-c", SLOW_BUILD, "build", "-o", str(dest), "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not list(tmp_path.glob(".robot.building.*/stalled")):
            assert proc.poll() is None and time.monotonic() < deadline, "the build never reached its stall"
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    left = list(tmp_path.glob(".robot.building.*"))
    assert len(left) == 1 and left[0].name.startswith(staging_prefix(dest, "building", proc.pid))
    assert not dest.exists()

    assert cli.main(["build", "-o", str(dest), "--quiet"]) == 0, capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot"]
