"""What the design report shows about the FE stiffness (docs/stiffness.md §7): plain data and one SVG.

Nothing here solves anything: it reads the ``stiffness`` result (docs/model.md §8) and the strain
map of the finest mesh, and sets them beside the closed forms, the paper's bench data and the
material limits.

* the strain check at each lock, push and pull: FE peak strain beside the uniform-curvature bound
  of docs/model.md §3.5, against the tube's material limit;
* Table IV predicted by the paper's statics (docs/model.md §3.6, force-held, as in §7.2) with the
  FE ``EI`` (no fitting), beside the measurements, the paper's reading ``E (I_o + I_i)`` with the
  lateral ``I``, and the ``EI`` fitted to Table IV itself; the rms error of each;
* the actuator force to reach each lock, beside the paper's force gauge range;
* the convergence table of each tube and the strain map of the cell that strains most.
"""

from __future__ import annotations

import io
import math

import numpy as np

from catr_fab.design.model import Robot
from catr_fab.errors import CatrFabError
from catr_fab.physics.statics import SegmentStatics
from catr_fab.validation.table_iv import TABLE_IV, TABLE_IV_EI_FIT, table_iv_fast
from catr_fab.validation.paper import FORCE_GAUGE_RANGE_N

__all__ = ["strain_checks", "table_iv_columns", "lock_forces", "convergence_table", "strain_map_svg",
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
                    "theta_at_limit": at["limit"] / at["fe"] * lk["theta"] if at["fe"] > 0 else math.inf,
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
    """Per tube: its three meshes (coarsest first), the observed order and Richardson's values."""
    out = []
    for t in result["tubes"]:
        lv = t["levels"]
        out.append({"name": t["name"], "layers": t["layers"], "levels": lv, "observed_order": t["observed_order"],
                    "observed_orders": t["observed_orders"], "extrapolated": t["extrapolated"],
                    "finest_change": {k: abs(lv[-1][k] - lv[-2][k]) / abs(lv[-1][k])
                                      for k in ("EI_bend", "EI_lateral", "strain_per_curvature")}})
    return out


def _mpl():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    matplotlib.rcParams.update({"svg.hashsalt": "catr-fab", "svg.fonttype": "none", "font.size": 8})
    return plt


def strain_map_svg(strain_map: dict, tube: dict, kappa: float, limit: float, title: str) -> str:
    """SVG of the equivalent strain over one cell, unrolled, at curvature ``kappa`` (1/mm).

    ``strain_map``: the finest mesh's ``u, v, triangles, value`` (strain per unit curvature, the
    largest through the wall) of the half cell; it is mirrored about the spine centre to show the
    whole circumference, spine in the middle.  A second panel zooms on the peak; the white line
    is the material limit ``limit``.  Deterministic (fixed hash salt, no date).
    """
    plt = _mpl()
    from matplotlib.tri import Triangulation

    u, v, tri = np.asarray(strain_map["u"]), np.asarray(strain_map["v"]), np.asarray(strain_map["triangles"])
    val = np.asarray(strain_map["value"]) * kappa * 100.0
    n = len(u)
    U = np.concatenate([u, -u])
    V = np.concatenate([v, v])
    T = np.vstack([tri, tri[:, [0, 2, 1]] + n])
    Z = np.concatenate([val, val])
    tr = Triangulation(U, V, T)
    fig, (ax, az) = plt.subplots(1, 2, figsize=(7.2, 2.7), gridspec_kw={"width_ratios": [3.2, 1]},
                                 layout="constrained")
    vmax = float(Z.max())
    pk = tube["peak"]
    for a in (ax, az):
        pc = a.tripcolor(tr, Z, shading="gouraud", cmap="viridis", vmin=0.0, vmax=vmax, rasterized=True)
        if 0.0 < limit * 100.0 < vmax:
            a.tricontour(tr, Z, levels=[limit * 100.0], colors="white", linewidths=0.8)
        a.plot([pk["u"], -pk["u"]], [pk["v"], pk["v"]], "r+", ms=8)
        a.set_aspect("equal")
    v0, v1 = float(v.min()), float(v.max())
    half = 0.3 * (v1 - v0)
    az.set_xlim(pk["u"] - half, pk["u"] + half)
    az.set_ylim(max(v0, pk["v"] - half), min(v1, pk["v"] + half))
    ax.set_xlabel("u (mm): arc length on the outer surface from the spine centre")
    ax.set_ylabel("v (mm): axial")
    az.set_xlabel(f"zoom: peak at the {pk['feature']}, {pk['surface']} surface")
    fig.suptitle(title, fontsize=8)
    fig.colorbar(pc, ax=[ax, az], label="equivalent strain (%)", shrink=0.9)
    buf = io.StringIO()
    fig.savefig(buf, format="svg", dpi=150, metadata={"Date": None, "Creator": "catr_fab"})
    plt.close(fig)
    text = buf.getvalue()
    return text[text.find("<svg"):]


def report_data(robot: Robot, result: dict, maps: dict[str, dict], *, table_iv: bool = True) -> dict:
    """Everything the report's stiffness section shows (see the module docstring).

    ``result``: the ``stiffness`` JSON of all tubes; ``maps``: the strain maps by tube name.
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
                                         "closed_forms")} for s in result["segments"]],
        "convergence": convergence_table(result),
        "strain_checks": checks,
        "table_iv": table_iv_columns(robot, result) if table_iv else None,
        "forces": lock_forces(result),
        "strain_map": {"tube": name, "kappa": kappa, "svg": strain_map_svg(maps[name], tube, kappa, worst["limit"], title)},
    }
