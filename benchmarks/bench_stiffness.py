"""FE stiffness benchmark: time, peak memory and convergence of ``catr-fab stiffness``.

Run: ``python benchmarks/bench_stiffness.py [--level default] [--convergence] [--tube NAME ...]
[--runs N] [--json]``.

1. Each tube of the paper design is solved cold in a process of its own, one BLAS thread, as
   the solving processes of ``catr-fab stiffness`` do (``catr_fab.pipeline.fe_worker.solve``), so
   its wall time and peak resident memory (``VmHWM``) are its own: the finest mesh (or with
   ``--convergence`` the ladder of three), the two factorised halves of each, the strain field.
2. The whole design, cold, as a user runs it: ``catr-fab stiffness --no-cache`` (the tubes side by
   side, one process per core), ``--runs`` times; the wall time and the largest process's peak
   resident memory (``ru_maxrss`` of the children).
3. The whole design again through a filled cache, warm, which is what a rebuild pays.

Prints a table; ``--json`` prints the rows.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, sys, time
from catr_fab.io.design_toml import load_design
from catr_fab.pipeline.fe_worker import solve
from catr_fab.physics.fe import tube_name
from catr_fab.physics.fe.summary import tube_json
level, name, meshes = sys.argv[1], sys.argv[2], int(sys.argv[3])
robot = load_design()
seg, tube = next((s, t) for s, w, t in robot.tubes() if tube_name(s, w) == name)
t0 = time.perf_counter()
rec = solve((name, tube, seg.length, level, "cut", meshes))
seconds = time.perf_counter() - t0
hwm = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM"))
print(json.dumps({"tube": tube_json(rec), "seconds": seconds, "peak_MB": hwm / 1024}))
"""

from catr_fab.pipeline.fe_worker import THREAD_ENV  # noqa: E402 - the solving processes' thread limit

TUBES = ("proximal-outer", "proximal-inner", "distal-outer", "distal-inner")


def _loadavg() -> str:
    try:
        with open("/proc/loadavg") as fh:
            return " ".join(fh.read().split()[:3])
    except OSError:
        return "n/a"


def _design_cold(level: str, convergence: bool) -> tuple[float, float]:
    """Wall seconds and the largest process's peak RSS (MB) of one cold ``catr-fab stiffness``."""
    argv = [sys.executable, "-m", "catr_fab.cli", "stiffness", "--no-cache", "--quiet", "--json", "--level", level]
    if convergence:
        argv.append("--convergence")
    # ru_maxrss of RUSAGE_CHILDREN is the largest waited-for descendant's: measure in a fresh child
    probe = ("import resource, subprocess, sys, time; t0 = time.perf_counter(); "
             "subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL); "
             "print(time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    out = subprocess.run([sys.executable, "-c", probe, *argv], check=True, capture_output=True, text=True).stdout
    wall, rss_kb = out.split()
    return float(wall), float(rss_kb) / 1024


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", default="default", choices=("coarse", "default", "fine"))
    ap.add_argument("--convergence", action="store_true", help="the ladder of three meshes per tube")
    ap.add_argument("--tube", action="append", choices=TUBES)
    ap.add_argument("--runs", type=int, default=3, help="cold runs of the whole design (median reported)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    meshes = 3 if args.convergence else 1
    rows = []
    for name in args.tube or TUBES:
        load = _loadavg()
        out = subprocess.run([sys.executable, "-c", CHILD, args.level, name, str(meshes)], check=True,
                             capture_output=True, text=True, env={**os.environ, **THREAD_ENV}).stdout
        r = json.loads(out.strip().splitlines()[-1])
        t = r["tube"]
        lv = t["levels"]
        rows.append({
            "tube": name, "level": args.level, "layers": t["layers"], "meshes": meshes, "seconds": r["seconds"],
            "peak_MB": r["peak_MB"], "loadavg": load, "elements": [x["elements"] for x in lv],
            "dofs": [x["dofs"] for x in lv], "EI_bend": [x["EI_bend"] for x in lv],
            "EI_lateral": [x["EI_lateral"] for x in lv], "GJ": t["GJ"], "EA": t["EA"],
            "strain_per_curvature": [x["strain_per_curvature"] for x in lv],
            "observed_orders": t["observed_orders"], "extrapolated": t["extrapolated"], "peak": t["peak"],
        })
    cold = [_design_cold(args.level, args.convergence) for _ in range(args.runs)]
    from catr_fab.io.design_toml import load_design
    from catr_fab.pipeline.fe_runs import stiffness_result

    robot = load_design()
    with tempfile.TemporaryDirectory() as tmp:
        stiffness_result(robot, args.level, cache_dir=tmp, meshes=meshes)
        t0 = time.perf_counter()
        stiffness_result(robot, args.level, cache_dir=tmp, meshes=meshes)
        warm = time.perf_counter() - t0
    summary = {"rows": rows, "design_cold_seconds": [c[0] for c in cold], "design_cold_peak_MB": [c[1] for c in cold],
               "design_warm_seconds": warm, "cpus": os.cpu_count(), "loadavg_end": _loadavg()}
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"level {args.level}, {meshes} mesh(es) per tube; {os.cpu_count()} CPUs")
    print("| tube | layers | elements | EI_bend N mm² | EI_lateral | GJ | EA N | strain/κ mm | s | peak MB | load |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['tube']} | {r['layers']} | {' / '.join(map(str, r['elements']))} | "
              f"{' / '.join(f'{x:.6g}' for x in r['EI_bend'])} | {r['EI_lateral'][-1]:.6g} | {r['GJ']:.6g} | "
              f"{r['EA']:.6g} | {' / '.join(f'{x:.6g}' for x in r['strain_per_curvature'])} | "
              f"{r['seconds']:.2f} | {r['peak_MB']:.0f} | {r['loadavg']} |")
    walls = [c[0] for c in cold]
    print(f"whole design cold ({args.runs} runs): wall {' / '.join(f'{w:.2f}' for w in walls)} s, median "
          f"{statistics.median(walls):.2f} s; largest process peak "
          f"{' / '.join(f'{c[1]:.0f}' for c in cold)} MB; warm (cache) {warm * 1e3:.1f} ms; "
          f"load at the end {_loadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
