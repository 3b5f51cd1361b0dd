"""Benchmark of the cut-tube mesher and its inspection (issue 4).

Run as ``python benchmarks/bench_mesh.py [--quick]``; prints Markdown tables:

1. meshing the four tubes of the paper design at the default resolution (1° angular step on
   every tube): seconds (best and median of repeats), triangles, peak memory;
2. writing the files and inspecting one tube; the build's mesh + inspect stages (2 threads);
3. the convergence of every inspected quantity against docs/model.md §2 over four resolutions (chord ÷ 4
   each step, i.e. the angular step halves), with the observed order.

Peak memory: ``tracemalloc`` peak (numpy and Python allocations) and the process's maximum
resident set size; manifold3d's C++ heap is only in the latter.
"""

from __future__ import annotations

import argparse
import math
import resource
import statistics
import sys
import time
import tracemalloc

import numpy as np


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _fresh_process_rss() -> tuple[float, float]:
    """Max RSS (MB) of a fresh interpreter after the imports, and after meshing all four tubes."""
    import subprocess

    # VmHWM (not ru_maxrss, which Linux carries over from the parent across exec)
    code = ("import catr_fab.mesh.build, catr_fab.fabrication.pattern, manifold3d, shapely, scipy.sparse.csgraph;"
            "from catr_fab.io.design_toml import load_design; r = load_design(None);"
            "hwm = lambda: int(open('/proc/self/status').read().split('VmHWM:')[1].split()[0]);"
            "a = hwm(); catr_fab.mesh.build.robot_meshes(r); b = hwm(); print(a / 1024, b / 1024)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    return float(out[0]), float(out[1])


def bench_meshing(robot, repeats: int) -> None:
    from catr_fab.mesh.build import DEFAULT_ANGULAR_STEP, _tube_mesh_cached, robot_meshes

    robot_meshes(robot, chord=1e-3)                     # warm imports and caches of pattern.py
    rows = []
    for validate in (True, "manifold"):
        times = []
        for _ in range(repeats):
            _tube_mesh_cached.cache_clear()
            t = time.perf_counter()
            meshes = robot_meshes(robot, validate=validate)
            times.append(time.perf_counter() - t)
        rows.append((validate, min(times), statistics.median(times), meshes))
    _tube_mesh_cached.cache_clear()
    tracemalloc.start()
    meshes = robot_meshes(robot)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss0, rss1 = _fresh_process_rss()

    print(f"### Meshing the paper design, default angular step {math.degrees(DEFAULT_ANGULAR_STEP):g}° "
          f"({repeats} repeats)\n")
    print("| validation | best s | median s |")
    print("|---|---:|---:|")
    names = {True: "topology (numpy, default)", "manifold": "topology + manifold3d.Manifold"}
    for validate, best, med, _ in rows:
        print(f"| {names[validate]} | {best:.2f} | {med:.2f} |")
    print()
    print("| tube | chord nm | segments/turn | max Δφ (rad) | triangles | vertices | genus |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    total = 0
    for name, m in meshes.items():
        total += m.n_triangles
        print(f"| {name} | {m.chord * 1e6:.1f} | {m.segments_per_turn} | {m.info['angular_step_max']:.4f} | "
              f"{m.n_triangles:,} | {len(m.vertices):,} | {m.genus} |")
    print(f"| **all four** | | | | **{total:,}** | | |")
    print(f"\nPeak memory while meshing all four: tracemalloc {peak / 2**20:.0f} MB; "
          f"a fresh process's max RSS {rss1:.0f} MB after meshing, {rss0:.0f} MB after the imports alone.\n")


def bench_files_and_inspection(robot) -> None:
    from catr_fab.mesh.inspection import inspect_mesh, tube_reference
    from catr_fab.io.meshfiles import FORMATS, mesh_bytes
    from catr_fab.mesh.build import tube_mesh

    print("### Writing and inspecting one tube (proximal-inner, the largest)\n")
    seg = robot.segments[0]
    m = tube_mesh(seg, "inner")
    print("| step | seconds | bytes |")
    print("|---|---:|---:|")
    for fmt in FORMATS:
        t = time.perf_counter()
        b = mesh_bytes(fmt, m.vertices, m.faces, m.name)
        print(f"| write {fmt} | {time.perf_counter() - t:.2f} | {len(b):,} |")
    for slits in ("middle", "ends"):
        t = time.perf_counter()
        inspect_mesh(m.vertices, m.faces, tube_reference(seg, "inner"), slits=slits,
                     topology_result=m.info["topology"])
        print(f"| inspect ({slits} slit{'s' if slits == 'ends' else ''}, builder's topology reused) | "
              f"{time.perf_counter() - t:.2f} | |")
    t = time.perf_counter()
    inspect_mesh(m.vertices, m.faces, tube_reference(seg, "inner"), slits="ends", manifold3d=True)
    print(f"| inspect as `catr-fab inspect` does (3 slits, own topology, manifold3d second opinion) | "
          f"{time.perf_counter() - t:.2f} | |\n")


def bench_build_stages(robot, repeats: int) -> None:
    """The build's mesh and inspect stages in one process, as the build's child runs them."""
    import shutil
    import tempfile
    from pathlib import Path

    from catr_fab.pipeline import BuildContext, stage_inspect, stage_mesh
    from catr_fab.mesh.inspection import _inspect_tube_cached
    from catr_fab.mesh.build import _tube_mesh_cached

    rows = []
    for _ in range(repeats):
        _tube_mesh_cached.cache_clear()
        _inspect_tube_cached.cache_clear()
        out = Path(tempfile.mkdtemp(prefix="bench_mesh_"))
        try:
            ctx = BuildContext(robot=robot, out=out)
            t = time.perf_counter()
            stage_mesh(ctx)
            t1 = time.perf_counter()
            stage_inspect(ctx)
            rows.append((t1 - t, time.perf_counter() - t1))
            size = sum(p.stat().st_size for p in out.iterdir())
        finally:
            shutil.rmtree(out, ignore_errors=True)
    mesh = statistics.median(r[0] for r in rows)
    insp = statistics.median(r[1] for r in rows)
    print(f"### The build's `mesh` and `inspect` stages alone (median of {repeats}, 2 threads each)\n")
    print("| stage | median s |")
    print("|---|---:|")
    print(f"| mesh (4 tubes: mesh, STL + 3MF + GLB, assembly.glb) | {mesh:.2f} |")
    print(f"| inspect (4 tubes, middle slit) | {insp:.2f} |")
    print(f"| **both** | **{mesh + insp:.2f}** |")
    print(f"\nFiles written: {size / 2**20:.0f} MiB.\n")


def bench_convergence(robot, factors) -> None:
    from catr_fab.mesh.inspection import inspect_mesh, tube_reference
    from catr_fab.mesh.build import build_tube_mesh, default_chord, tube_region
    from catr_fab.fabrication import pattern

    keys = ("volume", "area", "neutral_offset", "I_lateral", "I_bend", "annulus I")
    print("### Convergence against docs/model.md §2 (relative error, mesh − analytic)\n")
    print("Chords are multiples (16, 4, 1, 1/4) of each tube's default chord R_o (1 - cos 0.5°); "
          "chord ÷ 4 per row halves the angular step Δφ; 'order' is log(e_prev/e)/log(Δφ_prev/Δφ) "
          "with the spine's Δφ for the spine quantities and the mean Δφ for volume and annulus.\n")
    for seg, which, tube in robot.tubes():
        print(f"**{seg.name}-{which}** (R_o = {tube.R_o:g} mm, N = {tube.slits.N})\n")
        print("| chord mm | seg/turn | triangles | " + " | ".join(keys) + " |")
        print("|---:|---:|---:|" + "---:|" * len(keys))
        prev = None
        orders = []
        for f in factors:
            chord = f * default_chord(tube.R_o)
            region = tube_region(tube, seg.length, chord)
            m = build_tube_mesh(tube.R_o, tube.R_i, pattern.tube_total_length(tube, seg.length), tube.base_length,
                                region, tube.slits.pitch, tube.slits.N, chord=chord,
                                spine_angle=0.0 if which == "outer" else math.pi, name=f"{seg.name}-{which}")
            res = inspect_mesh(m.vertices, m.faces, tube_reference(seg, which), slits=[tube.slits.N // 2],
                               topology_result=m.info["topology"])
            rel = res["relative_error"]
            e = [rel["volume"], *(rel["sections"]["spine"][k] for k in keys[1:5]), rel["sections"]["annulus"]["I"]]
            steps = [2 * math.pi / m.segments_per_turn] + [m.info["spine_step"]] * 4 + [2 * math.pi / m.segments_per_turn]
            print(f"| {chord:.3g} | {m.segments_per_turn} | {m.n_triangles:,} | " + " | ".join(f"{x:+.2e}" for x in e) + " |")
            if prev is not None:
                orders.append([math.log(abs(pe) / abs(x)) / math.log(ps / s) for pe, x, ps, s in zip(prev[0], e, prev[1], steps)])
            prev = (e, steps)
        for j, o in enumerate(orders):
            print(f"| order {j + 1}→{j + 2} | | | " + " | ".join(f"{x:.2f}" for x in o) + " |")
        print()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one repeat, coarser convergence table")
    args = ap.parse_args(argv)
    from catr_fab.io.design_toml import load_design
    robot = load_design(None)
    import manifold3d  # noqa: F401
    from importlib.metadata import version

    print(f"manifold3d {version('manifold3d')}, trimesh {version('trimesh')}, shapely {version('shapely')}, "
          f"numpy {np.__version__}, Python {sys.version.split()[0]}\n")
    import os

    print(f"load average at start: {', '.join(f'{x:.2f}' for x in os.getloadavg())}\n")
    bench_meshing(robot, 1 if args.quick else 5)
    bench_files_and_inspection(robot)
    bench_build_stages(robot, 1 if args.quick else 5)
    factors = (16, 4, 1) if args.quick else (16, 4, 1, 0.25)
    bench_convergence(robot, factors)
    print(f"load average at end: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
