"""A build whose stages run in forked processes, after a sweep ran in the same process, finishes.

Found on CI: dask's threaded scheduler keeps its thread pool for the life of the process, and a
process forked after a sweep inherited the pool without its threads, so a tolerance stage placed in
that child waited for ever (catr_fab/sweep/run.py now gives every run a pool of its own).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

SCRIPT = """
import sys
from pathlib import Path
from catr_fab import pipeline
from catr_fab.io.design_toml import load_design
from catr_fab.pipeline.sweep_files import write_sweep

out = Path(sys.argv[1])
robot = load_design(None)
write_sweep(robot, out / "sweep", samples=1000, seed=0, svg=False)   # dask's threads, here
pipeline.STAGES[:] = [s for s in pipeline.STAGES if s.name in ("analyse", "job", "tolerance")]
summary = pipeline.run_build(robot, out / "build", {"workers": 4})  # the sweep again, in a child
print(sorted(s["stage"] for s in summary["stages"]))
"""


def test_a_forked_stage_can_sweep_after_the_parent_swept(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT, str(tmp_path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=180)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)       # the build and its forked children
        proc.communicate()
        raise AssertionError("the build hung in a forked stage after a sweep in the parent")
    assert proc.returncode == 0, err[-2000:]
    from catr_fab.pipeline import FINAL_STAGES

    final = [s.name for s in FINAL_STAGES]   # they run whatever the stages before them
    assert out.strip().splitlines()[-1] == str(sorted(["analyse", "job", "tolerance", *final]))
