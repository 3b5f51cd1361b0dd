"""Benchmark: the paper design's four tubes to DXF + SVG (issue 3: "written in under 1 s").

Run as ``python benchmarks/bench_cut.py``.  Times (median of 5 runs, wall clock):

- ``sheets``: pattern geometry of all four tubes (``cut_sheet``);
- ``dxf`` / ``svg``: serialising the four sheets to bytes;
- ``write_cut``: the whole ``catr-fab cut`` job (geometry, fabrication checks measured on the
  polygons, DXF + SVG + cutlist.json written atomically to a temporary folder);
- ``checks``: the fabrication checks alone.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

from catr_fab import load_design
from catr_fab.fabrication.checks import fabrication_checks
from catr_fab.pipeline.cut_files import write_cut
from catr_fab.io.dxf import dxf_bytes
from catr_fab.io.svg import svg_text
from catr_fab.fabrication.sheet import cut_sheet


def _median(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def main() -> int:
    robot = load_design()
    tubes = [(seg, which) for seg, which, _ in robot.tubes()]
    import catr_fab.fabrication.pattern as P

    def sheets():
        P._contour_k0.cache_clear()
        P._centreline_k0_cached.cache_clear()
        return [cut_sheet(seg, which) for seg, which in tubes]

    t_sheets, sh = _median(sheets)
    t_dxf, dx = _median(lambda: [dxf_bytes(s) for s in sh])
    t_svg, sv = _median(lambda: [svg_text(s) for s in sh])
    t_checks, _ = _median(lambda: fabrication_checks(robot))
    with tempfile.TemporaryDirectory() as tmp:
        def job():
            P._contour_k0.cache_clear()
            P._centreline_k0_cached.cache_clear()
            return write_cut(robot, Path(tmp) / "cut")

        t_job, (files, _data, _plan) = _median(job)
        sizes = {f.name: f.stat().st_size for f in files}
    print("| stage | median s (4 tubes) |")
    print("|---|---|")
    for name, t in (("sheets (geometry)", t_sheets), ("dxf bytes", t_dxf), ("svg text", t_svg),
                    ("sheets + dxf + svg", t_sheets + t_dxf + t_svg), ("fabrication checks", t_checks),
                    ("write_cut (all of `catr-fab cut`)", t_job)):
        print(f"| {name} | {t:.3f} |")
    print()
    print("| tube | slits | CUT vertices | DXF bytes | SVG bytes |")
    print("|---|---|---|---|---|")
    for s, d in zip(sh, dx):
        nv = sum(len(p.points) for p in s.layers["CUT"])
        print(f"| {s.name} | {len(s.layers['CUT'])} | {nv} | {sizes[s.name + '.dxf']} | {sizes[s.name + '.svg']} |")
    ok = t_sheets + t_dxf + t_svg < 1.0
    print(f"\nfour tubes to DXF + SVG: {t_sheets + t_dxf + t_svg:.3f} s ({'< 1 s: ok' if ok else 'OVER 1 s'})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
