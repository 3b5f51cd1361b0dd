"""From per-tube FE records to the ``stiffness`` JSON of docs/model.md §8 (docs/stiffness.md §5).

A segment bends as its two tubes together with one deflection curve (Eqs. 7–8), so its bending
stiffness is ``EI_o + EI_i`` of the FE values, each about its own neutral axis, exactly where the
paper's statics puts ``E_o I_o + E_i I_i``.  Its peak strain at a lock is the larger of the two
tubes' FE peak strain per unit curvature times the lock's curvature ``θ / L`` (the same
uniform-curvature reading of docs/model.md §3.5 that the closed-form check uses, so the ratio of
the two is the strain concentration of the cut geometry).  The force to reach a lock is the
statics' ``F_A = EI θ / (L_b (d_o + d_i))`` (docs/model.md §3.6) with the FE ``EI``.
"""

from __future__ import annotations

from dataclasses import replace

from catr_fab.design.model import Robot, Segment
from catr_fab.physics import slit
from catr_fab.physics.kinetostatics import offsets, spine_strain
from catr_fab.physics.statics import SegmentStatics, actuation_force

__all__ = ["METHOD", "strain_concentration", "tube_json", "segment_summary", "elastic_stroke", "stiffness_json", "plain_json", "tube_name"]

#: What the ``method`` key says.
METHOD = ("linear-elastic finite elements (scikit-fem, 10-node tetrahedra) on the exact cut geometry: the "
          "unrolled pattern triangulated (gmsh) and extruded radially through the wall; periodic unit cell "
          "of one slit pitch with imposed macroscopic axial strain, curvatures and twist (first-order beam "
          "homogenisation); direct sparse Cholesky solve (CHOLMOD); each tube's finest mesh of the level, or with --convergence three "
          "meshes per tube and Richardson extrapolation")

#: Keys of a tube record that go into the JSON (the rest is working data).
_TUBE_KEYS = ("name", "kind", "level", "layers", "material", "E", "nu", "nu_source", "EI_bend", "EI_lateral",
              "EA", "GJ", "neutral_axis", "strain_per_curvature", "peak", "meshes", "levels", "observed_order",
              "observed_orders", "extrapolated", "closed_forms", "seconds")


def tube_name(segment: Segment, which: str) -> str:
    """``segment-tube``, e.g. ``proximal-outer``: the name used by ``--tube`` and the JSON."""
    return f"{segment.name}-{which}"


def strain_concentration(rec: dict) -> float:
    """``k = s / c(β)``: the tube's FE peak strain per unit curvature over the uniform-curvature
    fibre distance of docs/model.md §3.5, so that the FE peak at any bend is ``k`` times the
    uniform bound (docs/stiffness.md §7)."""
    return rec["strain_per_curvature"] / rec["closed_forms"]["fibre_distance"]


def tube_json(rec: dict) -> dict:
    """The JSON part of a tube record, with its ratios to the closed forms of docs/model.md §2."""
    out = {k: rec[k] for k in _TUBE_KEYS if k in rec}
    cf = rec["closed_forms"]
    out["ratios"] = {
        "EI_bend/E_I_bend": rec["EI_bend"] / cf["E_I_bend"],
        "EI_bend/E_I_lateral": rec["EI_bend"] / cf["E_I_lateral"],
        "EI_lateral/E_I_lateral": rec["EI_lateral"] / cf["E_I_lateral"],
        "EI_bend/E_I_axis": rec["EI_bend"] / cf["E_I_axis"],
        "neutral_axis/neutral_offset": rec["neutral_axis"] / cf["neutral_offset"],
        "strain_per_curvature/fibre_distance": strain_concentration(rec),
    }
    return out


def _strain(segment: Segment, recs: dict, theta: float) -> dict:
    kappa = theta / segment.length
    tubes = {}
    for which in ("outer", "inner"):
        tube = segment.tube(which)
        tubes[which] = {"fe": recs[which]["strain_per_curvature"] * kappa,
                        "uniform": spine_strain(tube, theta, segment.length),
                        "limit": tube.material.strain_limit}
    return tubes


def elastic_stroke(segment: Segment, outer: dict, inner: dict, locks=None) -> dict:
    """How far the segment can be pushed and pulled before the FE peak strain reaches the
    material's limit (docs/stiffness.md §7, "The elastic stroke").

    Each tube's peak strain is ``s κ`` with ``s`` its FE strain per unit curvature and ``κ = θ/L``
    (the reading of this module), and ``θ = |D_p| / (d_o + d_i)`` (Eq. 3), so a tube reaches its
    limit ``ε`` at ``θ = ε L / s`` and ``|D_p| = θ (d_o + d_i)``.  The smaller of the two tubes
    sets the segment's.  The model is linear, so pushing and pulling by the same ``|D_p|`` strain
    the same.  Per direction: ``Dp`` (signed, mm), ``theta``, the ``tube`` and the ``feature`` that
    set it, its ``limit``, and whether the lock comes first (``lock_first``: the lock then protects
    the tube).  ``tubes``: the same numbers for each tube.  ``locks``: the segment's
    :func:`~catr_fab.physics.slit.segment_locks`, when the caller has them already.
    """
    d = sum(offsets(segment))
    tubes = {}
    for which, rec in (("outer", outer), ("inner", inner)):
        limit = segment.tube(which).material.strain_limit
        theta = limit * segment.length / rec["strain_per_curvature"]
        tubes[which] = {"theta": theta, "Dp": theta * d, "limit": limit, "material": rec.get("material"),
                        "strain_per_curvature": rec["strain_per_curvature"], "feature": rec["peak"]["feature"]}
    first = min(tubes, key=lambda w: tubes[w]["Dp"])
    locks = locks if locks is not None else slit.segment_locks(segment)
    out = {}
    for direction, sign in (("push", 1.0), ("pull", -1.0)):
        lock = getattr(locks, direction)
        t = tubes[first]
        out[direction] = {"Dp": sign * t["Dp"], "theta": t["theta"], "tube": first, "feature": t["feature"],
                          "limit": t["limit"], "lock_first": abs(lock.Dp) <= t["Dp"], "Dp_lock": lock.Dp}
    out["tubes"] = tubes
    return out


def segment_summary(segment: Segment, outer: dict, inner: dict) -> dict:
    """Segment values from its two tube records: stiffness, strain and force at each lock."""
    recs = {"outer": outer, "inner": inner}
    locks = slit.segment_locks(segment)
    EI = outer["EI_bend"] + inner["EI_bend"]
    st = replace(SegmentStatics.from_segment(segment, "bend"), EI=EI, moment="fe")
    strain, reach, force, force_reach, detail = {}, {}, {}, {}, {}
    for direction in ("push", "pull"):
        lock = getattr(locks, direction)
        at_lock = _strain(segment, recs, lock.theta)
        at_reach = _strain(segment, recs, lock.theta_reachable)
        strain[direction] = max(t["fe"] for t in at_lock.values())
        reach[direction] = max(t["fe"] for t in at_reach.values())
        force[direction] = actuation_force(st, st.backbone_length(lock.Dp), lock.theta)
        force_reach[direction] = actuation_force(st, st.backbone_length(lock.Dp_reachable), lock.theta_reachable)
        detail[direction] = {"theta": lock.theta, "Dp": lock.Dp, "theta_reachable": lock.theta_reachable,
                             "Dp_reachable": lock.Dp_reachable, "lock_tube": lock.tube, "mechanism": lock.mechanism,
                             "at_lock": at_lock, "at_reachable": at_reach}
    return {
        "name": segment.name,
        "EI_bend": EI,
        "EI_lateral": outer["EI_lateral"] + inner["EI_lateral"],
        "EA": outer["EA"] + inner["EA"],
        "GJ": outer["GJ"] + inner["GJ"],
        "strain_at_lock": strain,
        "strain_at_reachable": reach,
        "force_at_lock": force,
        "force_at_reachable": force_reach,
        "locks": detail,
        "elastic_stroke": elastic_stroke(segment, outer, inner, locks),
        "closed_forms": {"EI_bend_spine": SegmentStatics.from_segment(segment, "bend").EI,
                         "EI_paper_reading": SegmentStatics.from_segment(segment, "lateral").EI,
                         "EI_welded": SegmentStatics.from_segment(segment, "axis").EI},
    }


def stiffness_json(robot: Robot, records: dict[str, dict], level: str) -> dict:
    """The ``stiffness`` JSON (docs/model.md §8) of the tubes in ``records`` (keyed by tube name).

    A segment appears when both its tubes were solved.
    """
    tubes, segments = [], []
    for seg in robot.segments:
        names = {which: tube_name(seg, which) for which in ("outer", "inner")}
        for which in ("outer", "inner"):
            if names[which] in records:
                tubes.append(tube_json(records[names[which]]))
        if all(n in records for n in names.values()):
            segments.append(segment_summary(seg, records[names["outer"]], records[names["inner"]]))
    return {
        "method": METHOD,
        "level": level,
        "units": {"stiffness": "N mm² (EI, GJ), N (EA)", "strain_per_curvature": "mm (strain per 1/mm)",
                  "force": "N", "angle": "rad", "length": "mm"},
        "tubes": tubes,
        "segments": segments,
        "notes": [
            "EI_bend, EI_lateral, GJ: each with the other resultants zero; EI_bend is about the tube's own "
            "neutral axis (axial force zero), as E I of the paper's statics; EA through that axis",
            "values are the finest mesh of the level; with three meshes ('meshes': 3, the convergence study of "
            "catr-fab stiffness --convergence) 'extrapolated' is Richardson's estimate of the mesh limit at the same "
            "number of element layers through the wall; with one mesh there is no observed order (null)",
            "peak strain: von Mises equivalent strain σ_vm/E (nodal average) under unit curvature in the spine "
            "plane; at a lock it is this times θ/L — linear elastic, no contact before the lock, so beyond the "
            "material's limit it says the tube yields, not by how much",
        ],
    }


def plain_json(records: list[dict], level: str) -> dict:
    """The ``--plain`` output: each tube uncut beside ``E π/4 (R_o⁴ - R_i⁴)``, ``E A`` and ``G J``."""
    tubes = []
    for rec in records:
        cf = rec["closed_forms"]
        closed = {"EI": cf["E_I_annulus"], "EA": cf["E_A_annulus"], "GJ": cf["G_J_annulus"]}
        fe = {"EI": rec["EI_bend"], "EI_lateral": rec["EI_lateral"], "EA": rec["EA"], "GJ": rec["GJ"]}
        tubes.append({
            "name": rec["name"], "EI_bend": rec["EI_bend"], "EI_lateral": rec["EI_lateral"], "EA": rec["EA"],
            "GJ": rec["GJ"], "closed_forms": closed, "levels": rec["levels"], "observed_order": rec["observed_order"],
            "extrapolated": rec["extrapolated"],
            "relative_error": {"EI_bend": fe["EI"] / closed["EI"] - 1.0, "EI_lateral": fe["EI_lateral"] / closed["EI"] - 1.0,
                               "EA": fe["EA"] / closed["EA"] - 1.0, "GJ": fe["GJ"] / closed["GJ"] - 1.0},
        })
    return {"method": METHOD + "; --plain: the same tubes uncut", "level": level, "plain": True, "tubes": tubes}
