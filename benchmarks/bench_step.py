"""Benchmark: `catr-fab step` on the paper design, and on the paper design with 6× the slits (issue 14).

Runs the real console script in a subprocess (fresh interpreter, as a user would) and prints
the wall time, the per-tube seconds from the JSON (build, write, check; summed over the worker
processes), the file sizes and the peak resident memory of the children.  ``--read-back`` also
reads every file with gmsh and with OCP's STEPControl_Reader and compares the volumes with the
closed form; ``--six`` adds the 6× variant (L = 180 mm on both segments, N = 360 / 444).

Cold cases pass ``--no-cache``; one case reads every tube from the STEP cache (a scratch
``$CATR_FAB_CACHE`` filled first).  Usage: ``python benchmarks/bench_step.py [--repeat N]
[--read-back] [--six]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXE = Path(sys.executable).with_name("catr-fab")
TEMPLATE = Path(__file__).resolve().parents[1] / "templates" / "paper-dual-segment.toml"


def six_times(tmp: Path) -> Path:
    """The paper design with L = 180 mm and N = 360 / 444 on both segments."""
    text = TEMPLATE.read_text("utf-8")
    lines = []
    for line in text.splitlines():
        key = line.split("=")[0].strip()
        if key == "length":
            line = "length = 180.0"
        elif key == "N" and line.split("=")[1].split()[0] in ("60", "74"):
            line = f"N = {360 if line.split('=')[1].split()[0] == '60' else 444}"
        elif key == "name" and "paper-dual-segment" in line:
            line = 'name = "paper-6x-slits"'
        lines.append(line)
    path = tmp / "paper-6x-slits.toml"
    path.write_text("\n".join(lines) + "\n", "utf-8")
    return path


def run(args: list[str]) -> tuple[float, dict, float]:
    """Wall time, JSON and peak RSS (MB, of the largest process: the parent or one worker)."""
    cmd = [str(EXE), "step", *args, "--json"]
    timer = Path("/usr/bin/time")
    with tempfile.NamedTemporaryFile("r", suffix=".rss") as rss:
        if timer.exists():
            cmd = [str(timer), "-f", "%M", "-o", rss.name, *cmd]
        t0 = time.perf_counter()
        res = subprocess.run(cmd, capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t0
        text = Path(rss.name).read_text().strip().splitlines()
    peak = float(text[-1]) / 1024.0 if text else resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    return wall, json.loads(res.stdout), peak


def table(label: str, wall: float, summary: dict, peak: float) -> None:
    print(f"\n### {label}: wall {wall:.2f} s (incl. interpreter start), in-process {summary['seconds']:.2f} s, "
          f"peak RSS {peak:.0f} MB, load average {os.getloadavg()[0]:.2f}")
    print("| file | MB | build s | write s | check s | cached | valid | solids | rel. volume error | through-holes |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    total = 0
    for t in summary["tubes"]:
        s = t["seconds"]
        total += t["bytes"]
        rel = "" if t["relative_error"] is None else f"{t['relative_error']:+.1e}"
        print(f"| {t['file']} | {t['bytes'] / 1e6:.1f} | {s['build']:.2f} | {s['write']:.2f} | {s['check']:.2f} | "
              f"{t.get('cached')} | {t['valid']} | {t['solids']} | {rel} | {t['through_holes']} |")
    a = summary["assembly"]
    total += a["bytes"]
    print(f"| {a['file']} | {a['bytes'] / 1e6:.1f} | | | | | | {len(a['parts'])} parts | | |")
    print(f"| **all STEP** | **{total / 1e6:.1f}** | | | | | | | | |")


def read_back(out: Path, summary: dict) -> None:
    import gmsh

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from catr_fab.io.step_read import read_step
    from catr_fab.mesh.brep_check import shape_volume, topology_counts

    gmsh.initialize(interruptible=False)
    gmsh.option.setNumber("General.Terminal", 0)
    print("\n| file | gmsh s | gmsh volumes | gmsh rel. error | OCP s | OCP solids | OCP genus | OCP rel. error |")
    print("|---|---|---|---|---|---|---|---|")
    rows = [(t["file"], [t["volume_analytic"]]) for t in summary["tubes"]]
    rows.append((summary["assembly"]["file"], [t["volume_analytic"] for t in summary["tubes"]]))
    for name, analytic in rows:
        gmsh.clear()
        t0 = time.perf_counter()
        gmsh.model.occ.importShapes(str(out / name))
        gmsh.model.occ.synchronize()
        vols = [gmsh.model.occ.getMass(3, tag) for _d, tag in gmsh.model.getEntities(3)]
        tg = time.perf_counter() - t0
        t0 = time.perf_counter()
        shape = read_step(out / name)
        topo = topology_counts(shape)
        vo = shape_volume(shape)
        to = time.perf_counter() - t0
        expect = sum(analytic)
        genus = topo["genus"] if len(analytic) == 1 else "-"
        print(f"| {name} | {tg:.1f} | {len(vols)} | {(sum(vols) - expect) / expect:+.1e} | {to:.1f} | "
              f"{topo['solids']} | {genus} | {(vo - expect) / expect:+.1e} |")
    gmsh.finalize()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--read-back", action="store_true")
    ap.add_argument("--six", action="store_true")
    ap.add_argument("--six-only", action="store_true", help="only the 6x variant")
    opts = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        # Cold runs (--no-cache: every tube built, written and checked), then the cached run.
        cases = [] if opts.six_only else [("paper design, checks on (default), cold", ["--no-cache"], "paper"),
                                          ("paper design, --no-check, cold", ["--no-check", "--no-cache"], "nocheck"),
                                          ("paper design, checks on, tubes read from the STEP cache", [], "warm")]
        if opts.six or opts.six_only:
            cases.append(("paper design with 6× the slits, checks on, cold", [str(six_times(tmp)), "--no-cache"], "six"))
        # The cached case reads what a first, uncached write put in a scratch cache folder.
        os.environ["CATR_FAB_CACHE"] = str(tmp / "cache")
        run(["-o", str(tmp / "fill")])
        for label, extra, key in cases:
            best = None
            for k in range(opts.repeat):
                time.sleep(2.0)
                out = tmp / f"{key}{k}"
                wall, summary, peak = run([*extra, "-o", str(out)])
                if best is None or wall < best[0]:
                    best = (wall, summary, peak, out)
            table(label, best[0], best[1], best[2])
            if opts.read_back and key == "paper":
                read_back(best[3], best[1])


if __name__ == "__main__":
    main()
