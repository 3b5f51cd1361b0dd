"""The commands' progress bar (catr_fab.cli.common.progress_bar): one helper for every command.

On a terminal a command shows a transient rich bar on stderr; with ``--quiet``, ``--json`` or
stderr redirected it shows nothing.  The tests run without a terminal, so they turn the bar on
explicitly and check that each command still does its work and that stdout carries only its
result.
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest

from catr_fab.cli import build as cli_build
from catr_fab.cli import common, main
from catr_fab.cli import optimise as cli_optimise
from catr_fab.cli import sweep as cli_sweep


class _Live:
    """Stands in for rich's Progress: records what the helper asks of it."""

    def __init__(self):
        self.added, self.updates = [], []

    def add_task(self, description, total):
        self.added.append((description, total))
        return len(self.added) - 1

    def update(self, task, **kw):
        self.updates.append((task, kw))


def test_one_task_per_key_made_on_first_use():
    live = _Live()
    tasks = common.ProgressTasks(live)
    tasks.update("proximal-outer", 1, 3, "proximal-outer: FE solve")
    tasks.update("distal-inner", 1, 3, "distal-inner: FE solve")
    tasks.update("proximal-outer", 3, 3, "proximal-outer: FE solve")
    assert live.added == [("proximal-outer: FE solve", 3), ("distal-inner: FE solve", 3)]
    assert live.updates[-1] == (0, {"completed": 3, "total": 3, "description": "proximal-outer: FE solve"})


def test_quiet_gives_no_bar():
    with common.progress_bar(True) as bar:
        assert bar is None
    assert common.quiet_run(SimpleNamespace(quiet=False, json=True)) is True
    assert common.quiet_run(SimpleNamespace(quiet=True, json=False)) is True


@pytest.mark.parametrize("unit", [None, "meshes"])
def test_bar_runs_and_stops(unit, capsys):
    with common.progress_bar(False, unit=unit) as bar:
        bar.update("k", 2, 4, "half way")
    # Transient, on stderr: nothing of it on stdout.
    assert capsys.readouterr().out == ""


@pytest.fixture
def bar_on(monkeypatch):
    for module in (cli_build, cli_optimise, cli_sweep):
        monkeypatch.setattr(module, "quiet_run", lambda args: False)


def test_build_with_the_bar(bar_on, tmp_path, capsys, monkeypatch):
    from catr_fab import pipeline

    monkeypatch.setattr(pipeline, "STAGES", [s for s in pipeline.STAGES if s.name in ("analyse", "kinematics")])
    out = tmp_path / "b"
    assert main(["build", "-o", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert stdout.startswith("built paper-dual-segment into") and "kinematics" in stdout
    assert (out / "manifest.json").is_file()


def test_sweep_with_the_bar(bar_on, tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["sweep", "tolerance", "--samples", "600", "--chunk", "200", "--seed", "3", "--no-svg",
                 "-o", str(out)]) == 0
    assert "tolerance sweep of paper-dual-segment: 600 samples" in capsys.readouterr().out
    assert json.loads((out / "sweep.json").read_text("utf-8"))["samples"] == 600


def test_optimise_with_the_bar(bar_on, tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["optimise", "-o", str(out), "--material", "NiTi", "--points", "4"]) == 0
    assert "wrote" in capsys.readouterr().out
    assert (out / "pareto.csv").is_file()
