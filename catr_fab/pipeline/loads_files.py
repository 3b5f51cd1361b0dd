"""The build's ``loads`` stage: ``loads.json``, the rod model of every segment (docs/files.md "loads.json").

For each segment, over its reachable ``D_p`` (the locks within the stroke), the linearised tip
compliance of the rod of docs/model.md §3.7 with the actuator held in position and in force,
split into the bending plane (normal and axial) and across it (lateral).  When the first segment
is the paper's proximal one, Table IV under every set-up of
:mod:`catr_fab.validation.table_iv_rod`, and each set-up calibrated on the 20 g rows with the
30 and 40 g rows held out (:mod:`catr_fab.validation.table_iv_calibration`, docs/calibration.md).  The section stiffness is the ``stiffness`` stage's.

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
        for held in ("position", "force"):
            st = rod.solve([sec], [rod.Actuation(float(D), held=held)])
            C = rod.compliance(st)
            axes = compliance_axes(C, st.tip_R[:, 2])
            row[held] = {"tip": st.tip.tolist(), "direction": st.tip_R[:, 2].tolist(), "N": st.N[0],
                         "compliance": C.tolist(), **axes}
        rows.append(row)
    return {"segment": segment.name, "frame": "segment base frame (x toward the outer spine, theta_M = 0)",
            "section": {"EI_bend": sec.EI_bend, "EI_lateral": sec.EI_lateral, "GJ": sec.GJ, "EA_o": sec.EA_o,
                        "EA_i": sec.EA_i, "d_o": sec.d_o, "d_i": sec.d_i, "L": sec.L,
                        "transmission": sec.transmission},
            "rows": rows}


@cached_in("loads")
def _loads_text(robot, records: dict, table_iv: bool) -> str:
    from catr_fab.validation.table_iv_rod import setups

    segments = []
    for seg in robot.segments:
        pair = [records.get(f"{seg.name}-{w}") for w in ("outer", "inner")]
        if None in pair:
            continue
        segments.append(_sweep(seg, *pair))
    out = {"model": "Kirchhoff rod, FE section stiffness, frictionless tubes welded at the tip (docs/model.md §3.7)",
           "units": {"compliance": "mm/N, mm/(N mm), rad/N, rad/(N mm)", "Dp": "mm", "N": "N"},
           "segments": segments, "table_iv": None}
    first = robot.segments[0]
    pair = [records.get(f"{first.name}-{w}") for w in ("outer", "inner")]
    if table_iv and None not in pair:
        from catr_fab.validation.table_iv_calibration import table_iv_calibration

        cols = setups(first, *pair)
        out["table_iv"] = {"segment": first.name, "setups": cols,
                           "note": ("no fitting: FE section stiffness; the paper does not state its set-up, so "
                                    "every reading is shown"),
                           "calibration": table_iv_calibration(first, *pair, frictionless=cols)}
    return json_text(out)


def loads_data(robot, tubes: list[dict], table_iv: bool) -> dict:
    """``loads.json`` from the ``stiffness`` JSON's tube records (docs/files.md "loads.json")."""
    records = {t["name"]: {k: t[k] for k in _KEYS} for t in tubes}
    return json.loads(_loads_text(robot, records, table_iv))


def stage_loads(ctx: BuildContext) -> list[Path]:
    """``loads.json`` (module docstring); nothing when the ``stiffness`` stage did not run."""
    from catr_fab.io.atomic import write_text
    from catr_fab.pipeline.bench import is_bench_segment

    stiffness = ctx.results.get("stiffness")
    if not stiffness:
        ctx.results["loads"] = None
        return []
    data = loads_data(ctx.robot, stiffness["tubes"], is_bench_segment(ctx.robot.segments[0]))
    ctx.results["loads"] = data
    path = ctx.out / "loads.json"
    write_text(path, json_text(data))
    return [path]
