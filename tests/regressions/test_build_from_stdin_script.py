"""Regression: the build's mesh process broke when the caller's script had no main guard.

With the "spawn" start method the worker re-imported the caller's ``__main__``; a script read
from stdin (or one without ``if __name__ == "__main__"``) killed the pool with
BrokenProcessPool.  The worker is now forked.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

TEMPLATE = Path(__file__).resolve().parents[2] / "templates" / "paper-single-segment.toml"


@pytest.mark.slow
@pytest.mark.paper_build_group   # the same proximal tubes: their stiffness is cached by then
def test_run_build_from_a_script_on_stdin(tmp_path):
    script = (
        "from catr_fab import load_design\n"
        "from catr_fab.pipeline import run_build\n"
        f"s = run_build(load_design({str(TEMPLATE)!r}), __import__('pathlib').Path({str(tmp_path / 'out')!r}))\n"
        "print(','.join(x['stage'] for x in s['stages']))\n"
    )
    res = subprocess.run([sys.executable, "-"], input=script, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    stages = res.stdout.strip().split(",")
    assert "mesh" in stages and "inspect" in stages and stages[-1] == "report"
    assert (tmp_path / "out" / "proximal-outer.stl").is_file()
