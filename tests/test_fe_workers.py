"""The processes that solve a design's tubes side by side (docs/stiffness.md §3, "Side by side").

One fresh interpreter is started; once it has imported what a solve needs it forks the other
solvers, each with its own pipes.  A forked solver gives the same record, to the bit, as a
process started on its own, and an error in any solver reaches the caller.
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from catr_fab.pipeline import fe_runs, fe_worker
from catr_fab.pipeline.stages import _without_seconds  # a record without its timings, as the build writes it

TWO = ["distal-inner", "distal-outer"]


def test_one_interpreter_is_started_and_forks_the_other_solver(paper_robot, monkeypatch):
    started = []
    real = subprocess.Popen

    def counting(*args, **kwargs):
        started.append(args[0])
        return real(*args, **kwargs)

    monkeypatch.setattr(subprocess, "Popen", counting)
    two = fe_runs.stiffness_records(paper_robot, "coarse", cache_dir=False, tubes=TWO, workers=2)
    assert len(started) == 1 and started[0][-1].count(",") == 1   # one interpreter, handed one pipe pair
    monkeypatch.setattr(subprocess, "Popen", real)
    one = fe_runs.stiffness_records(paper_robot, "coarse", cache_dir=False, tubes=TWO, workers=1)
    # the larger tube goes to the first process, the other to the forked one: both the same bits
    for name in TWO:
        np.testing.assert_equal(_without_seconds(two[name]), _without_seconds(one[name]))   # exact, arrays included


def test_an_error_in_either_solver_reaches_the_caller(paper_robot):
    seg = paper_robot.segment("distal")
    jobs = [("distal-outer", seg.outer, seg.length, "no-such-level", "cut", 1),
            ("distal-inner", seg.inner, seg.length, "no-such-level", "cut", 1)]
    with pytest.raises(ValueError, match="no-such-level"):
        list(fe_runs._solve_all(jobs, 2))


def test_the_solvers_start_with_one_thread_and_the_callers_allocator_settings_last():
    env = fe_worker.worker_env({"GLIBC_TUNABLES": "glibc.malloc.arena_max=2", "PATH": "/bin"})
    assert env["OMP_THREAD_LIMIT"] == "1" and env["OPENBLAS_NUM_THREADS"] == "1" and env["PATH"] == "/bin"
    assert env["GLIBC_TUNABLES"] == fe_worker.MALLOC_TUNABLES + ":glibc.malloc.arena_max=2"
    assert fe_worker.worker_env({})["GLIBC_TUNABLES"] == fe_worker.MALLOC_TUNABLES
