"""Benchmark: the paper design's four tube-laser programs (issue 12: "writing the four programs ≤ 1 s").

Run as ``python benchmarks/bench_job.py``.  Times (median of 5 runs, wall clock, caches of the
slit geometry cleared before each run):

- ``plan``: toolpaths of all four tubes (order, lead-ins, kerf offset, linearisation,
  quantisation, feeds, time estimate);
- ``text``: serialising the four planned programs;
- ``write_job``: the whole ``catr-fab job`` (profile read, plan, four ``.nc`` files and
  ``job.json`` written atomically to a temporary folder) — the figure the issue bounds.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from catr_fab import load_design
from catr_fab.fabrication.job import plan_job
from catr_fab.io.gcode import program_text
from catr_fab.pipeline.job_files import write_job
from catr_fab.io.machine_toml import load_machine

SECOND = Path(__file__).resolve().parents[1] / "catr_fab" / "machines" / "linuxcnc-sync-g93.toml"


def _median(fn, repeat=5):
    times = []
    result = None
    for _ in range(repeat):
        import catr_fab.fabrication.pattern as P

        P._contour_k0.cache_clear()
        P._centreline_k0_cached.cache_clear()
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def main() -> int:
    robot = load_design()
    print(f"load average before: {' '.join(open('/proc/loadavg').read().split()[:3])}" if os.path.exists(
        "/proc/loadavg") else "")
    print("| profile | mode | plan s | text s | write_job s | lines | bytes (4 programs) |")
    print("|---|---|---|---|---|---|---|")
    worst = 0.0
    for label, path, mode in (("linuxcnc-fibre (default)", None, "outline"),
                              ("linuxcnc-fibre (default)", None, "centreline"),
                              ("linuxcnc-sync-g93", SECOND, "outline")):
        machine = load_machine(path)
        t_plan, jobs = _median(lambda: plan_job(robot, machine, mode=mode))
        t_text, texts = _median(lambda: [program_text(j, robot.name) for j in jobs])
        with tempfile.TemporaryDirectory() as tmp:
            t_write, (files, _data) = _median(lambda: write_job(robot, Path(tmp) / "job", machine=path, mode=mode))
            size = sum(f.stat().st_size for f in files if f.suffix == ".nc")
        lines = sum(t.count("\n") for t in texts)
        worst = max(worst, t_write)
        print(f"| {label} | {mode} | {t_plan:.3f} | {t_text:.3f} | {t_write:.3f} | {lines} | {size} |")
    print(f"\nslowest write_job: {worst:.3f} s (bar: 1 s)")
    return 0 if worst <= 1.0 else 1


if __name__ == "__main__":
    sys.exit(main())
