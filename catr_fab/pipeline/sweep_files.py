"""The sweep's files: ``sweep.csv``, ``sweep.json`` and ``sweep.svg`` (docs/sweep.md).

:mod:`catr_fab.sweep.run` runs a sweep and returns its result as data; this module summarises it
and writes the files atomically, for ``catr-fab sweep`` and the build's ``tolerance`` stage.
"""

from __future__ import annotations

from pathlib import Path

from catr_fab.io.atomic import write_bytes, write_text
from catr_fab.io.jsonio import dumps
from catr_fab.io.sweep_toml import load_tolerances
from catr_fab.sweep.run import SweepResult, make_plan, run_plan, summarise
from catr_fab.sweep.tolerance import ToleranceSpec

__all__ = ["write_outputs", "write_sweep"]


def write_outputs(result: SweepResult, out_dir: str | Path, svg: bool = True) -> tuple[list[Path], dict]:
    """Write sweep.csv, sweep.json (and sweep.svg) atomically into ``out_dir``; ``(files, summary)``."""
    out = Path(out_dir)
    summary = summarise(result)
    files = [write_bytes(out / "sweep.csv", result.csv)]
    if svg:
        from catr_fab.report.sweep_figures import report_section

        files.append(write_text(out / "sweep.svg", report_section(summary)[1]))
    else:
        summary["files"].pop("svg")
    files.append(write_text(out / "sweep.json", dumps(summary)))
    return files, summary


def write_sweep(robot, out_dir: str | Path, samples: int | None = None, seed: int = 0,
                tolerance: ToleranceSpec | None = None, scheduler: str | None = None,
                svg: bool = True) -> tuple[list[Path], dict]:
    """A tolerance sweep of ``robot`` written into ``out_dir``: ``(files, summary)`` (for the build).

    ``tolerance`` defaults to the documented defaults, ``samples`` to :data:`DEFAULT_SAMPLES`.
    """
    tolerance = load_tolerances(None) if tolerance is None else tolerance
    result = run_plan(make_plan("tolerance", robot, samples, seed, tolerance=tolerance), scheduler)
    return write_outputs(result, out_dir, svg=svg)
