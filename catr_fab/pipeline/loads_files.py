"""The build's ``loads`` stage: ``loads.json``, the rod model of every segment (docs/files.md "loads.json").

For each segment, over its reachable ``D_p`` (the locks within the stroke), the linearised tip
compliance of the rod of docs/model.md §3.7 with the actuator held in position and in force,
split into the bending plane (normal and axial) and across it (lateral).  When the first segment
is the paper's proximal one, Table IV under every set-up of
:mod:`catr_fab.validation.table_iv_rod`.  Each set-up's calibration on the 20 g rows (with the
30 and 40 g rows held out) is ``catr-fab calibrate --table-iv``'s, not the build's: its fits
would more than double the stage's cold cost (benchmarks/README.md "Rod load cases").  The
section stiffness is the ``stiffness`` stage's.

The rod solves take seconds (the Table IV set-ups most of them), so the JSON text is kept in
``$CATR_FAB_CACHE/loads`` by its arguments and the package's code
(:func:`catr_fab.report.figure_cache.cached_in`): a rebuild reads it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from catr_fab.pipeline.stages import BuildContext, json_text
from catr_fab.report.figure_cache import cached_in

__all__ = ["GRID", "loads_data", "stage_loads"]

#: ``D_p`` samples per segment across its reachable range.
GRID = 13

#: The keys of an FE tube record the rod reads.
_KEYS = ("EI_bend", "EI_lateral", "GJ", "EA", "neutral_axis", "strain_per_curvature")


def _sweep(segment, outer: dict, inner: dict) -> dict:
    from catr_fab.physics import rod
    from catr_fab.physics.loading import compliance_axes, section
    from catr_fab.physics.slit import segment_locks

    sec = section(segment, outer, inner)
    locks = segment_locks(segment)
    lo, hi = locks.pull.Dp_reachable, locks.push.Dp_reachable
    rows = []
    for D in np.linspace(lo, hi, GRID):
        row = {"Dp": float(D)}
        # unloaded, both holds share the state: one solve, two linearisations
        st = rod.solve([sec], [rod.Actuation(float(D))])
        for held, fixed in (("position", ()), ("force", (0,))):
            C = rod.compliance(st, force_held=fixed)
            axes = compliance_axes(C, st.tip_R[:, 2])
            row[held] = {"tip": st.tip.tolist(), "direction": st.tip_R[:, 2].tolist(), "N": st.N[0],
                         "compliance": C.tolist(), **axes}
        rows.append(row)
    return {"segment": segment.name, "frame": "segment base frame (x toward the outer spine, theta_M = 0)",
            "section": sec.as_dict(),
            "rows": rows}


def _job(job):
    """One independent piece of ``loads.json``, by kind: a segment's sweep or a Table IV column
    (module docstring).  Run in a worker process when there are two."""
    kind, robot, records, *rest = job
    if kind == "sweep":
        seg = robot.segments[rest[0]]
        return _sweep(seg, records[f"{seg.name}-outer"], records[f"{seg.name}-inner"])
    first = robot.segments[0]
    pair = (records[f"{first.name}-outer"], records[f"{first.name}-inner"])
    if kind == "column":
        from catr_fab.validation.table_iv_rod import column

        return column(first, *pair, *rest)
    raise ValueError(f"loads job kind {kind!r}")


def _run(jobs: list, workers: int) -> list:
    """``_job`` of each, in order: on ``workers`` forked processes when more than one (the rod
    solves are independent and pure, so the results do not depend on where they ran)."""
    if workers <= 1 or len(jobs) <= 1:
        return [_job(j) for j in jobs]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # the longest jobs first, so the two processes end together
    order = sorted(range(len(jobs)), key=lambda k: {"column": 0, "sweep": 1}[jobs[k][0]])
    with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=multiprocessing.get_context("fork")) as pool:
        done = dict(zip(order, pool.map(_job, [jobs[k] for k in order])))
    return [done[k] for k in range(len(jobs))]


@cached_in("loads", ignore=("workers",))
def _loads_text(robot, records: dict, table_iv: bool, *, workers: int = 1) -> str:
    from catr_fab.validation.table_iv_rod import HELD, SETUPS

    sweeps = [j for j, seg in enumerate(robot.segments)
              if all(f"{seg.name}-{w}" in records for w in ("outer", "inner"))]
    first = robot.segments[0]
    bench = table_iv and 0 in sweeps
    jobs = [("sweep", robot, records, j) for j in sweeps]
    if bench:
        jobs += [("column", robot, records, name, held) for name in SETUPS for held in HELD]
    results = _run(jobs, workers)
    out = {"model": "Kirchhoff rod, FE section stiffness, frictionless tubes welded at the tip (docs/model.md §3.7)",
           "units": {"compliance": "mm/N, mm/(N mm), rad/N, rad/(N mm)", "Dp": "mm", "N": "N"},
           "segments": results[: len(sweeps)], "table_iv": None}
    if bench:
        out["table_iv"] = {"segment": first.name, "setups": results[len(sweeps):],
                           "note": ("no fitting: FE section stiffness; the paper does not state its set-up, so "
                                    "every reading is shown; catr-fab calibrate --table-iv calibrates each on "
                                    "its 20 g rows and predicts the others (docs/calibration.md)")}
    return json_text(out)


def loads_data(robot, tubes: list[dict], table_iv: bool, workers: int = 1) -> dict:
    """``loads.json`` from the ``stiffness`` JSON's tube records (docs/files.md "loads.json"), its
    independent parts on ``workers`` processes.  The cache key leaves ``workers`` out: the bytes
    do not depend on it."""
    records = {t["name"]: {k: t[k] for k in _KEYS} for t in tubes}
    return json.loads(_loads_text(robot, records, table_iv, workers=workers))


def stage_loads(ctx: BuildContext) -> list[Path]:
    """``loads.json`` (module docstring); nothing when the ``stiffness`` stage did not run.
    ``ctx.results["loads"]`` is its data with ``figure_svg``, the report's compliance figure
    (:func:`catr_fab.report.loads_figures.compliance_ellipses`)."""
    from catr_fab.io.atomic import write_text
    from catr_fab.pipeline.bench import is_bench_segment

    stiffness = ctx.results.get("stiffness")
    if not stiffness:
        ctx.results["loads"] = None
        return []
    import os

    from catr_fab.report.loads_figures import compliance_ellipses

    workers = (ctx.options.get("workers") or os.cpu_count() or 1) if ctx.options.get("parallel", True) else 1
    data = loads_data(ctx.robot, stiffness["tubes"], is_bench_segment(ctx.robot.segments[0]), workers)
    path = ctx.out / "loads.json"
    write_text(path, json_text(data))
    # The report's compliance figure is drawn here, like the stiffness stage's strain map: on a
    # first build this stage's process has time to spare beside the others, where the report
    # stage at the end runs alone (benchmarks/README.md "Build end to end").
    ctx.results["loads"] = {**data, "figure_svg": compliance_ellipses(list(data["segments"]))}
    return [path]
