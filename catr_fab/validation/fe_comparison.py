"""What the design report shows about the FE stiffness (docs/stiffness.md §7), as plain data.

Nothing here solves or draws anything: it reads the ``stiffness`` result (docs/model.md §8) and
sets it beside the closed forms, the paper's bench data and the material limits.

* the strain check at each lock, push and pull: FE peak strain beside the uniform-curvature bound
  of docs/model.md §3.5, against the tube's material limit;
* Table IV predicted by the paper's statics (docs/model.md §3.6, force-held, as in §7.2) with the
  FE ``EI`` (no fitting), beside the measurements, the paper's reading ``E (I_o + I_i)`` with the
  lateral ``I``, and the ``EI`` fitted to Table IV itself; the rms error of each;
* the actuator force to reach each lock, beside the paper's force gauge range;
* the convergence table of each tube, and which cell's strain map to show (the tube that strains
  most at its push lock; :mod:`catr_fab.report.fe_figures` draws it).
"""

from __future__ import annotations

import math

import numpy as np

from catr_fab.design.model import Robot
from catr_fab.errors import CatrFabError
from catr_fab.physics.statics import SegmentStatics
from catr_fab.validation.table_iv import TABLE_IV, TABLE_IV_EI_FIT, table_iv_fast
from catr_fab.validation.paper import FORCE_GAUGE_RANGE_N

__all__ = ["strain_checks", "table_iv_columns", "lock_forces", "convergence_table", 
           "report_data"]


def strain_checks(result: dict) -> list[dict]:
    """One row per segment, direction and tube: FE and uniform-curvature strain at the lock and at
    the reachable bend, the material limit, and whether each stays within it."""
    rows = []
    for seg in result["segments"]:
        for direction in ("push", "pull"):
            lk = seg["locks"][direction]
            for which in ("outer", "inner"):
                at, reach = lk["at_lock"][which], lk["at_reachable"][which]
                rows.append({
                    "segment": seg["name"], "direction": direction, "tube": which,
                    "theta": lk["theta"], "theta_reachable": lk["theta_reachable"],
                    "lock_tube": lk["lock_tube"], "mechanism": lk["mechanism"],
                    "fe": at["fe"], "uniform": at["uniform"], "limit": at["limit"],
                    "fe_reachable": reach["fe"], "uniform_reachable": reach["uniform"],
                    "fe_ok": at["fe"] <= at["limit"], "uniform_ok": at["uniform"] <= at["limit"],
                    "fe_reachable_ok": reach["fe"] <= at["limit"],
                    "theta_at_limit": seg["elastic_stroke"]["tubes"][which]["theta"],
                })
    return rows


def _column(segment, label: str, EI: float, measured: np.ndarray) -> dict:
    try:
        values = np.array([r["predicted"] for r in table_iv_fast(segment, EI)])
    except CatrFabError:
        return {"label": label, "EI": float(EI), "values": None, "rms": None, "max_abs": None,
                "note": "no equilibrium under the load: the segment folds over"}
    err = values - measured
    folded = bool(np.any(values > segment.length))
    return {"label": label, "EI": float(EI), "values": values.tolist(),
            "rms": float(np.sqrt(np.mean(err ** 2))), "max_abs": float(np.max(np.abs(err))),
            "note": ("a predicted deviation exceeds the segment length: the tip folds back, far outside the "
                     "small-deflection reading of the bench") if folded else ""}


def table_iv_columns(robot: Robot, result: dict) -> dict:
    """Table IV (paper, proximal segment) beside three predictions of the force-held statics.

    The FE ``EI`` of the first segment (``EI_o + EI_i``), the paper's reading ``E(I_o + I_i)``
    with the lateral ``I``, and :data:`~catr_fab.validation.table_iv.TABLE_IV_EI_FIT`.  Returns
    ``{"segment", "rows": [{"Dp", "load_g", "measured"}], "columns": [{"label", "EI", "values",
    "rms", "max_abs", "note"}]}`` (mm); ``values``/``rms`` are ``None`` when the statics finds no
    equilibrium.
    """
    segment = robot.segments[0]
    seg = next(s for s in result["segments"] if s["name"] == segment.name)
    rows = [{"Dp": D, "load_g": g, "measured": m} for D, loads in TABLE_IV.items() for g, m in loads.items()]
    measured = np.array([r["measured"] for r in rows])
    columns = [
        _column(segment, "FE (this model, no fitting)", seg["EI_bend"], measured),
        _column(segment, "the paper's reading, E(I_o + I_i) with the lateral I",
                SegmentStatics.from_segment(segment, "lateral").EI, measured),
        _column(segment, "EI fitted to Table IV", TABLE_IV_EI_FIT, measured),
    ]
    return {"segment": segment.name, "rows": rows, "columns": columns}


def lock_forces(result: dict) -> list[dict]:
    """The actuator force to reach each lock (and the reachable bend) with the FE ``EI``, beside the
    paper's force gauge range :data:`~catr_fab.validation.paper.FORCE_GAUGE_RANGE_N`."""
    rows = []
    for seg in result["segments"]:
        for direction in ("push", "pull"):
            f, fr = seg["force_at_lock"][direction], seg["force_at_reachable"][direction]
            lk = seg["locks"][direction]
            rows.append({"segment": seg["name"], "direction": direction, "theta": lk["theta"], "Dp": lk["Dp"],
                         "force": f, "theta_reachable": lk["theta_reachable"], "force_reachable": fr,
                         "gauge": FORCE_GAUGE_RANGE_N, "within_gauge": abs(f) <= FORCE_GAUGE_RANGE_N})
    return rows


def convergence_table(result: dict) -> list[dict]:
    """Per tube solved on a ladder: its three meshes (coarsest first), the observed order and
    Richardson's values.  A tube solved on its finest mesh alone has no row."""
    out = []
    for t in result["tubes"]:
        lv = t["levels"]
        if len(lv) < 2:
            continue
        out.append({"name": t["name"], "layers": t["layers"], "levels": lv, "observed_order": t["observed_order"],
                    "observed_orders": t["observed_orders"], "extrapolated": t["extrapolated"],
                    "finest_change": {k: abs(lv[-1][k] - lv[-2][k]) / abs(lv[-1][k])
                                      for k in ("EI_bend", "EI_lateral", "strain_per_curvature")}})
    return out


def report_data(robot: Robot, result: dict, *, table_iv: bool = True) -> dict:
    """Everything the report's stiffness section shows (see the module docstring).

    ``result``: the ``stiffness`` JSON of all tubes.
    ``table_iv``: whether the first segment is the one Table IV measured (else that key is ``None``).
    The picture is of the tube whose FE strain at its segment's push lock is largest.
    """
    checks = strain_checks(result)
    push = [c for c in checks if c["direction"] == "push"]
    worst = max(push, key=lambda c: c["fe"])
    name = f"{worst['segment']}-{worst['tube']}"
    tube = next(t for t in result["tubes"] if t["name"] == name)
    seg = robot.segment(worst["segment"])
    kappa = worst["theta"] / seg.length
    title = (f"{name}, one cell unrolled: equivalent strain σ_vm/E at the push lock θ = "
             f"{math.degrees(worst['theta']):.1f}° (κ = θ/L = {kappa:.4f}/mm), linear elastic\n"
             f"largest through the wall; white line: the {tube['material']} limit {worst['limit']:.2%}; "
             "+: the peak")
    return {
        "level": result["level"],
        "method": result["method"],
        "tubes": result["tubes"],
        "segments": [{k: s[k] for k in ("name", "EI_bend", "EI_lateral", "strain_at_lock", "force_at_lock",
                                         "closed_forms", "elastic_stroke")} for s in result["segments"]],
        "convergence": convergence_table(result),
        "strain_checks": checks,
        "table_iv": table_iv_columns(robot, result) if table_iv else None,
        "forces": lock_forces(result),
        # what the picture shows; :mod:`catr_fab.report.fe_figures` draws it from that tube's strain map
        "strain_map": {"tube": name, "kappa": kappa, "limit": worst["limit"], "title": title},
    }
