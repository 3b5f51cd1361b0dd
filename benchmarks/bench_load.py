"""Rod load-case benchmark: how long ``catr-fab load`` and the build's ``loads`` stage take.

Run: ``python benchmarks/bench_load.py [--runs N] [--json]``.

1. ``catr-fab load`` on the paper design with a warm stiffness cache, in a fresh process per run
   (interpreter, imports and the cache read included), for the cases a user asks: the proximal
   segment at ``D_p = 0.5, 1.0, 1.5 mm`` under 20 g along ``−x`` and across the plane, held in
   position and in force.  The solve alone is the ``seconds`` key the command prints.
2. The ``loads`` stage's work cold (no loads cache): the compliance sweeps of both segments and
   Table IV under every set-up (:func:`catr_fab.pipeline.loads_files.loads_data` uncached).

Prints a table; ``--json`` prints the rows.  The stiffness cache must hold the paper design
(run ``catr-fab stiffness`` once).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

CASES = [
    ("--Dp", "0.5", "--force=-0.196,0,0", "--held", "position"),
    ("--Dp", "1.0", "--force=-0.196,0,0", "--held", "position"),
    ("--Dp", "1.5", "--force=-0.196,0,0", "--held", "force"),
    ("--Dp", "1.0", "--force=0,-0.196,0", "--held", "position", "--gravity=0,-1,0"),
]


def _cli(args, runs: int) -> dict:
    walls, solves = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "catr_fab.cli", "load", "--quiet", "--json", *args],
                             capture_output=True, text=True, check=True).stdout
        walls.append(time.perf_counter() - t0)
        solves.append(json.loads(out)["seconds"])
    return {"case": " ".join(args), "wall_median": statistics.median(walls), "solve_median": statistics.median(solves),
            "solve_max": max(solves)}


def _stage() -> dict:
    from catr_fab.io.design_toml import load_design
    from catr_fab.pipeline import loads_files
    from catr_fab.pipeline.fe_runs import stiffness_records

    robot = load_design()
    recs = stiffness_records(robot, solve=False)
    tubes = [{"name": n, **r} for n, r in recs.items()]
    records = {t["name"]: {k: t[k] for k in loads_files._KEYS} for t in tubes}
    out = {}
    for workers in (1, 2):
        t0, c0 = time.perf_counter(), time.process_time()
        loads_files._loads_text.uncached(robot, records, True, workers=workers)
        out[workers] = (time.perf_counter() - t0, time.process_time() - c0)
    return {"case": "loads stage, cold (compliance sweeps and Table IV set-ups)", "wall": out[1][0],
            "cpu": out[1][1], "wall_2": out[2][0]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = [_cli(case, args.runs) for case in CASES]
    stage = _stage()
    if args.json:
        print(json.dumps({"cli": rows, "stage": stage}, indent=2))
        return
    print(f"{'case':70s} {'wall s':>8s} {'solve s':>8s} {'max':>6s}")
    for r in rows:
        print(f"{r['case']:70s} {r['wall_median']:8.2f} {r['solve_median']:8.3f} {r['solve_max']:6.3f}")
    print(f"{stage['case']}: {stage['wall']:.2f} s wall, {stage['cpu']:.2f} s CPU in one process; "
          f"{stage['wall_2']:.2f} s wall on two")


if __name__ == "__main__":
    main()
