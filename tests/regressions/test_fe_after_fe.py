"""The tubes of a design can be solved side by side in a process that has solved one before.

Found while making the FE parallel: CHOLMOD runs GNU OpenMP parallel regions, whose thread team
does not survive a fork, so a tube solved in a process forked from one that had factorised before
waited for ever in its first factorisation (a pytest worker that had run the FE tests, then a
build).  The tubes are now solved in a fresh interpreter and the solvers it forks before any
factorisation (catr_fab/pipeline/fe_worker.py), whatever the caller did before.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

SCRIPT = """
from catr_fab.io.design_toml import load_design
from catr_fab.physics.fe import tube_stiffness
from catr_fab.pipeline.fe_runs import stiffness_records

from threadpoolctl import threadpool_limits

robot = load_design(None)
seg = robot.segments[1]
import sksparse.cholmod
with threadpool_limits(limits=1):   # as the solving processes do: one BLAS thread, so the same bits
    here = tube_stiffness(seg.inner, seg.length, "coarse", meshes=1)      # CHOLMOD in this process first
recs = stiffness_records(robot, "coarse", cache_dir=False, tubes=["distal-inner", "distal-outer"], workers=2)
print(recs["distal-inner"]["EI_bend"] == here["EI_bend"], recs["distal-inner"]["strain_per_curvature"] == here["strain_per_curvature"])
"""


def test_tubes_solve_side_by_side_after_a_solve_in_the_caller():
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=180)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise AssertionError("the side-by-side FE hung after a solve in the calling process")
    assert proc.returncode == 0, err[-2000:]
    # solved in another process with one BLAS thread, the record is the same to the bit
    assert out.split() == ["True", "True"]
