"""FE stiffness benchmark (issue 11): time, peak memory and convergence of ``catr-fab stiffness``.

Run: ``python benchmarks/bench_stiffness.py [--level default] [--tube NAME ...] [--json]``.

Each tube of the paper design is solved cold (no cache) in its own process, so its wall time and
peak resident memory (``VmHWM``) are its own: the three meshes of its ladder, the two factorised
halves of each, the strain field.  Then the whole design is asked again through the cache, warm,
which is what a rebuild pays.  Prints a table; ``--json`` prints the rows.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, sys, time
from catr_fab.io.design_toml import load_design
from catr_fab.pipeline.fe_runs import stiffness_result
level, name = sys.argv[1], sys.argv[2]
t0 = time.perf_counter()
res = stiffness_result(load_design(), level, cache_dir=False, tubes=[name])
seconds = time.perf_counter() - t0
hwm = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM"))
print(json.dumps({"tube": res["tubes"][0], "seconds": seconds, "peak_MB": hwm / 1024}))
"""

TUBES = ("proximal-outer", "proximal-inner", "distal-outer", "distal-inner")


def _loadavg() -> str:
    try:
        with open("/proc/loadavg") as fh:
            return " ".join(fh.read().split()[:3])
    except OSError:
        return "n/a"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", default="default", choices=("coarse", "default", "fine"))
    ap.add_argument("--tube", action="append", choices=TUBES)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for name in args.tube or TUBES:
        load = _loadavg()
        out = subprocess.run([sys.executable, "-c", CHILD, args.level, name], check=True, capture_output=True,
                             text=True).stdout
        r = json.loads(out.strip().splitlines()[-1])
        t = r["tube"]
        lv = t["levels"]
        rows.append({
            "tube": name, "level": args.level, "layers": t["layers"], "seconds": r["seconds"], "peak_MB": r["peak_MB"],
            "loadavg": load, "elements": [x["elements"] for x in lv], "dofs": [x["dofs"] for x in lv],
            "EI_bend": [x["EI_bend"] for x in lv], "EI_lateral": [x["EI_lateral"] for x in lv],
            "strain_per_curvature": [x["strain_per_curvature"] for x in lv],
            "finest_change_EI_bend": abs(lv[2]["EI_bend"] - lv[1]["EI_bend"]) / lv[2]["EI_bend"],
            "finest_change_EI_lateral": abs(lv[2]["EI_lateral"] - lv[1]["EI_lateral"]) / lv[2]["EI_lateral"],
            "observed_orders": t["observed_orders"], "extrapolated": t["extrapolated"],
            "EI_bend/E_I_bend": t["ratios"]["EI_bend/E_I_bend"], "EI_bend/E_I_lateral": t["ratios"]["EI_bend/E_I_lateral"],
            "GJ": t["GJ"], "EA": t["EA"], "peak": t["peak"],
        })
    # warm: the whole design through a cache filled by one cold pass
    from catr_fab.io.design_toml import load_design
    from catr_fab.pipeline.fe_runs import stiffness_result

    robot = load_design()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        stiffness_result(robot, args.level, cache_dir=tmp)
        cold_all = time.perf_counter() - t0
        t0 = time.perf_counter()
        res = stiffness_result(robot, args.level, cache_dir=tmp)
        warm = time.perf_counter() - t0
    summary = {"rows": rows, "design_cold_seconds": cold_all, "design_warm_seconds": warm,
               "segments": [{k: s[k] for k in ("name", "EI_bend", "strain_at_lock", "force_at_lock")}
                            for s in res["segments"]],
               "cpus": os.cpu_count(), "loadavg_end": _loadavg()}
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"level {args.level}; {os.cpu_count()} CPUs")
    print("| tube | layers | elements (3 meshes) | EI_bend N mm² (3 meshes) | two finest | order | Richardson | "
          "EI_lat two finest | strain/κ mm (3 meshes) | s | peak MB | load |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        o = r["observed_orders"]["EI_bend"]
        ex = r["extrapolated"]["EI_bend"]
        print(f"| {r['tube']} | {r['layers']} | {' / '.join(map(str, r['elements']))} | "
              f"{' / '.join(f'{x:.4f}' for x in r['EI_bend'])} | {r['finest_change_EI_bend']:.2%} | "
              f"{'—' if o is None else f'{o:.2f}'} | {'—' if ex is None else f'{ex:.4f}'} | "
              f"{r['finest_change_EI_lateral']:.2%} | {' / '.join(f'{x:.4f}' for x in r['strain_per_curvature'])} | "
              f"{r['seconds']:.1f} | {r['peak_MB']:.0f} | {r['loadavg']} |")
    print(f"whole design cold {cold_all:.1f} s, warm (cache) {warm * 1e3:.1f} ms; load at the end {_loadavg()}")
    for s in summary["segments"]:
        print(f"{s['name']}: EI_bend {s['EI_bend']:.3f} N mm², strain at push/pull lock "
              f"{s['strain_at_lock']['push']:.2%} / {s['strain_at_lock']['pull']:.2%}, "
              f"force {s['force_at_lock']['push']:.3f} / {s['force_at_lock']['pull']:.3f} N")
    return 0


if __name__ == "__main__":
    sys.exit(main())
