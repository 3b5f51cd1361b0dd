"""Benchmark: `catr-fab build` on the embedded paper design, end to end (issue 7).

Runs the real console script in a subprocess (fresh interpreter, as a user would), REPEAT
times, and prints wall time, the stage times from the JSON summary, and the peak resident
memory of the child (ru_maxrss).  Also checks that consecutive builds give identical manifest
hashes.  Runs are 3 s apart.  ``--step`` builds with ``--step`` too: one build first fills a
scratch STEP cache (its time is printed as the cold run), the timed runs then read the tubes'
solids from it; with ``--cold`` as well, every timed run starts from an empty STEP cache (the
first build of a design).  ``--first``: every run is a first build on a fresh machine: a new
empty ``CATR_FAB_CACHE`` (stiffness, rod load cases, figures) and a new empty ``MPLCONFIGDIR``
(matplotlib's font list) per run.  Usage:
``python benchmarks/bench_build.py [REPEAT] [--step [--cold] | --first]``.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ARGS = [a for a in sys.argv[1:] if not a.startswith("--")]
REPEAT = int(ARGS[0]) if ARGS else 3
STEP = "--step" in sys.argv[1:]
COLD = STEP and "--cold" in sys.argv[1:]
FIRST = "--first" in sys.argv[1:] and not STEP
PAUSE = 3.0  # seconds between runs
EXE = Path(sys.executable).with_name("catr-fab")


def one(out: Path, env: dict | None = None) -> tuple[float, dict, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    cmd = [str(EXE), "build", "-o", str(out), "--json", *(["--step"] if STEP else [])]
    res = subprocess.run(cmd, capture_output=True, text=True, check=True, env=env)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return wall, json.loads(res.stdout), max(peak, before) / 1024.0


def main() -> None:
    walls, manifests, peaks, stages = [], [], [], {}
    with tempfile.TemporaryDirectory() as tmp:
        if STEP:
            # A scratch STEP cache (the stiffness cache stays the user's: its cold solve is 45 s).
            os.environ["CATR_FAB_CACHE"] = str(Path(tmp) / "cache")
            stiff = Path(os.path.expanduser("~/.cache/catr_fab/stiffness"))
            if stiff.is_dir():
                (Path(tmp) / "cache").mkdir()
                (Path(tmp) / "cache" / "stiffness").symlink_to(stiff)
            wall, _s, peak = one(Path(tmp) / "cold")
            print(f"cold build --step (STEP cache empty, stiffness cache warm): {wall:.2f} s, peak {peak:.0f} MB")
        for k in range(REPEAT):
            time.sleep(PAUSE)  # let the previous run's ~200 MB of writes and its processes settle
            if COLD:
                import shutil

                shutil.rmtree(Path(tmp) / "cache" / "step", ignore_errors=True)
            out = Path(tmp) / f"run{k}"
            env = None
            if FIRST:
                env = {**os.environ, "CATR_FAB_CACHE": str(Path(tmp) / f"cache{k}"),
                       "MPLCONFIGDIR": str(Path(tmp) / f"mpl{k}")}
            wall, summary, peak = one(out, env)
            walls.append(wall)
            peaks.append(peak)
            for s in summary["stages"]:
                stages.setdefault(s["stage"], []).append(s["seconds"])
            size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
            m = json.loads((out / "manifest.json").read_text())
            manifests.append([(f["path"], f["sha256"]) for f in m["files"]])
    kind = (" --step, STEP cache empty each run" if COLD else " --step, STEP cache warm" if STEP
            else ", first build: every cache and the font list empty each run" if FIRST else "")
    print(f"catr-fab build{kind} (paper-dual-segment), {REPEAT} runs")
    print("| quantity | min | median | max |")
    print("|---|---|---|---|")
    walls_s = sorted(walls)
    print(f"| wall time (s, incl. interpreter start) | {walls_s[0]:.2f} | {walls_s[len(walls_s)//2]:.2f} | {walls_s[-1]:.2f} |")
    for name, ts in stages.items():
        ts = sorted(ts)
        print(f"| stage `{name}` (s) | {ts[0]:.3f} | {ts[len(ts)//2]:.3f} | {ts[-1]:.3f} |")
    print(f"| peak RSS of the build process (MB, max over runs) | | | {max(peaks):.0f} |")
    print(f"| output (bytes, all files) | | {size} | |")
    same = all(m == manifests[0] for m in manifests)
    print(f"\nmanifest hashes identical across runs: {same}")
    if not same:
        for k, m in enumerate(manifests[1:], start=1):
            diff = [a[0] for a, b in zip(manifests[0], m) if a != b]
            if diff:
                print(f"run {k} differs from run 0 in: {', '.join(diff)}")
        sys.exit(1)


if __name__ == "__main__":
    main()
