"""Optimise every segment of a robot, pick a design, and describe the result as data (docs/model.md §5, §8).

Pure: returns the new :class:`~catr_fab.design.model.Robot`, the fronts, CSV rows and a JSON-ready
summary; :mod:`catr_fab.cli` writes them.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from catr_fab import tolerances
from catr_fab.design.model import Robot, Segment
from catr_fab.errors import InputError
from catr_fab.optimise.model import (SLIT_FIELDS, TWO_PI, Formulation, PairModel, PairPoint,
                                     evaluate_point, formulation_for, slit_values, with_slits)
from catr_fab.design import slit_geometry
from catr_fab.physics import slit
from catr_fab.physics.sections import spine_fibre_distance
from catr_fab.optimise.solve import Front, Search, nondominated, pick_knee, relaxation_bound, trace_front, diagnose

__all__ = ["DEFAULT_KERF", "Pick", "parse_pick", "SegmentResult", "OptimiseResult", "optimise_robot",
           "csv_rows", "CSV_COLUMNS", "reference_points", "with_material"]

#: Default laser kerf (mm): ``MIN_FEATURE`` is "about twice a fibre laser's kerf on thin wall"
#: (tolerances), so half of it.  Table I's ``d_s ≥ 0.03 mm`` keeps it from binding.
DEFAULT_KERF = tolerances.MIN_FEATURE / 2.0

STRAIN_MODEL = (
    "spine strain ε = θ c / L at the push lock θ_U (and, reported, at the pull lock) "
    "(catr_fab.physics.kinetostatics.spine_strain): uniform curvature over the patterned length L "
    "(the paper's Assumption 1) and an inextensible neutral layer at the spine centroid d (Eq. 2), "
    "c = distance to the farthest spine fibre; a lower bound if the bending concentrates at the slits")


FE_STRAIN_MODEL = (
    "FE strain loop (docs/model.md §5.6): each segment's front was solved with the strain at its locks "
    "taken as k times that bound, k per tube from the FE peak strain per curvature of the chosen design "
    "(docs/stiffness.md); the chosen design was solved by FE, k raised to the FE's, and again until the FE "
    "peak at both locks was within the material's limit (segments[].fe_loop: iterations, final k, the FE "
    "strain at the locks); strain_outer/strain_inner are then k times the bound")


@dataclasses.dataclass(frozen=True, slots=True)
class Pick:
    """How the design is chosen from a front: ``knee``, ``angle`` (degrees) or ``eps``."""

    rule: str = "knee"
    value: float | None = None

    def describe(self) -> str:
        if self.rule == "knee":
            return "knee (farthest below the chord of the front in log f1, log f2)"
        if self.rule == "angle":
            return f"stiffest design whose push lock θ_up ≥ {self.value:g}° (min f2 s.t. f1 ≤ L/θ)"
        return f"Algorithm 1 stage 2 at ε = {self.value:g} (min f1 s.t. f2 ≤ ε f2m)"


def parse_pick(text: str | None) -> Pick:
    """``knee`` | ``angle:DEG`` | ``eps:VALUE`` (``=`` also accepted)."""
    if text is None or text == "knee":
        return Pick()
    key, _, val = text.replace("=", ":").partition(":")
    if key in ("angle", "eps") and val:
        try:
            v = float(val)
        except ValueError:
            v = math.nan
        if key == "angle" and 0 < v < 3600:
            return Pick("angle", v)
        if key == "eps" and v >= 1.0:
            return Pick("eps", v)
        raise InputError(f"--pick {text!r}: {key} needs a number ({'0 < degrees' if key == 'angle' else '≥ 1'})")
    raise InputError(f"--pick {text!r}: must be knee, angle:DEG or eps:VALUE")


@dataclasses.dataclass
class SegmentResult:
    """One pair's front, the chosen point and what it was compared with."""

    name: str
    form: Formulation
    front: Front
    chosen: PairPoint
    chosen_index: int
    relaxation: dict
    table_iii: list[dict]
    notes: list[str]
    fe_loop: list[dict] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class OptimiseResult:
    robot: Robot
    formulation: str
    pick: Pick
    segments: list[SegmentResult]
    summary: dict


def with_material(robot: Robot, material: str | None) -> Robot:
    """``robot`` with every tube's material replaced by ``robot.materials[material]`` (``None``: unchanged)."""
    if material is None:
        return robot
    if material not in robot.materials:
        raise InputError(f"--material {material!r}: unknown material (known: {', '.join(sorted(robot.materials))}; "
                         "add one with [materials.NAME] in the design file)")
    m = robot.materials[material]
    segs = tuple(dataclasses.replace(s, outer=dataclasses.replace(s.outer, material=m),
                                     inner=dataclasses.replace(s.inner, material=m)) for s in robot.segments)
    return dataclasses.replace(robot, segments=segs)


def _segment_with(seg: Segment, pt: PairPoint) -> Segment:
    """``seg`` with the slits of ``pt`` (integer ``N`` for an optimised point)."""
    return with_slits(seg, pt.outer, pt.inner)


def reference_points(seg: Segment, form: Formulation, reference) -> list[tuple[str, PairPoint]]:
    """Reference designs of ``seg`` (e.g. the paper's Table III) under the same model.

    reference : ``callable(segment) -> [(label, outer Slits, inner Slits), ...]`` (empty when it
    has none for this segment), or ``None``.  Each is evaluated as printed (``N`` may be a float).
    """
    if reference is None:
        return []
    return [(label, evaluate_point(seg, form, o, i, printed=True)) for label, o, i in reference(seg)]


def _dominating(points: list[PairPoint], f1: float, f2: float, rel: float = 1e-3):
    """Index of a front point weakly dominating ``(f1, f2)`` within ``rel`` (best f1), or None."""
    best = None
    for k, p in enumerate(points):
        if p.f1 <= f1 * (1 + rel) and p.f2 <= f2 * (1 + rel):
            if best is None or p.f1 < points[best].f1:
                best = k
    return best


def _paper_note(seg: Segment, pm: PairModel, front: Front) -> list[str]:
    """What the printed formulation's optimum looks like, measured on this pair."""
    grid = np.linspace(1e-3, TWO_PI - 1e-3, 2001)
    notes = []
    mono = []
    for tm in (pm.outer, pm.inner):
        dd = np.diff(tm.offset(grid))
        dI = np.diff(tm.moment(grid))
        mono.append(bool(np.all(dd < 0) and np.all(dI > 0)))
    p = front.points[0]
    arc_um = float(slit_geometry.cut_arc(seg.outer.R_o, p.outer.beta)) * 1000.0
    notes.append(
        "paper formulation: both objectives improve monotonically as β grows (checked on 2001 β in (0, 2π) "
        f"for both tubes: d decreasing, I increasing: {all(mono)}), and no printed constraint bounds β below 2π "
        f"(l_s → d_h/tan θ_s ∈ [{float(slit_geometry.flank_run(pm.outer.dh, pm.outer.th_max)):.3f}, "
        f"{float(slit_geometry.flank_run(pm.outer.form.bounds['d_h'][1], pm.outer.th_min)):.3f}] mm, inside Table I's "
        "0.1–0.7 mm). "
        f"The optimum therefore sits at the β cap 2π - {tolerances.PAPER_BETA_MARGIN:g} rad for both tubes: the "
        f"cut arc is {arc_um:.2f} µm, d_o + d_i = {(p.d_o + p.d_i) * 1000:.3f} µm, push lock θ_U = "
        f"{math.degrees(p.theta_up):.3g}° "
        f"(f1 = {p.f1:.3g} mm → 0 as β → 2π), I = the full annuli, and the closure term is maximised "
        f"(K = N_i d_s^i = {p.K:.3f} mm). Both stage-1 optima coincide, every ε-step returns the same point, "
        "and the front is that single point: the printed problem has no interior optimum and Table III's "
        "β ≈ 0.5 rad is not explained by it.")
    notes.append(f"paper formulation optimum is not manufacturable: tenon neck {p.outer.neck:.3f} mm (outer) < 0; "
                 "the physical formulation (default) exists for this reason")
    return notes


def _point_summary(seg: Segment, pt: PairPoint) -> dict:
    """One design as JSON-ready data (mm, rad unless the key says ``_deg``; docs/model.md §3.4).

    ``theta_up``/``theta_down`` are the paper's two formulas with the corrected signs: ``θ_o^U``
    (with the cos) is reached **pushing**, ``Dp_for_theta_up = +K``; ``θ_o^D`` pulling,
    ``Dp_for_theta_down = -N_o d_s^o``.  ``locks`` are the realised design's push and pull locks
    (which tube, which mechanism, reachable within the stroke), as ``analyse`` reports them.
    """
    lk = pt.locks
    return {
        "f1": pt.f1, "f2": pt.f2, "kappa_M": 1.0 / pt.f1, "I_sum": 1.0 / pt.f2,
        "theta_up_deg": math.degrees(pt.theta_up), "theta_down_deg": math.degrees(pt.theta_down),
        "Dp_for_theta_up": pt.K, "Dp_for_theta_down": -float(slit.closing_travel(pt.outer.N, pt.outer.d_s)),
        "strain_outer": pt.strain[0], "strain_inner": pt.strain[1],
        "theta_push_deg": math.degrees(lk.push.theta), "Dp_push": lk.push.Dp,
        "theta_pull_deg": math.degrees(lk.pull.theta), "Dp_pull": lk.pull.Dp,
        "strain_pull_outer": pt.strain_pull[0], "strain_pull_inner": pt.strain_pull[1],
        "locks": lk.as_dict(),
        "outer": slit_values(pt.outer), "inner": slit_values(pt.inner),
        "binding": pt.active, "violated": [c["name"] for c in pt.violated],
    }


#: Most FE solves of one segment's chosen design in the strain loop (docs/model.md §5.6).
FE_LOOP_MAX = 6


def _front_and_pick(k: int, seg: Segment, form: Formulation, formulation: str, pick: Pick, min_points: int,
                    max_points: int, progress):
    """The front of one segment under ``form`` and the point ``pick`` chooses on it.

    Returns ``(pm, search, front, points, chosen, index)``.  Raises :class:`InputError` naming
    why there is no design (:func:`~catr_fab.optimise.solve.diagnose`).
    """
    pm = PairModel(seg, form)
    search = Search(pm)
    front = trace_front(pm, min_points=min_points, max_points=max_points, progress=progress, search=search)
    if front is None:
        diag = diagnose(pm)
        mats = f"{seg.outer.material.name}/{seg.inner.material.name}"
        fixes = []
        if diag.get("least_strain_ratio", 0.0) > 1.0:
            others = [m for m in ("SS304-spring", "NiTi") if m not in (seg.outer.material.name, seg.inner.material.name)]
            fixes.append("a material with a larger strain_limit ("
                         + (f"--material {' or '.join(others)}, or " if others else "")
                         + "[materials.NAME] in the design file)")
        if diag.get("K_min", 0.0) > form.stroke_push:
            fixes.append(f"a push stroke ≥ +{diag['K_min']:.3f} mm (segments[{k}].stroke)")
        if diag.get("theta_push_min", 0.0) > form.theta_max:
            fixes.append("a larger --theta-max")
        raise InputError(
            f"segments[{k}] ({seg.name}): the {formulation} formulation has no feasible design with "
            f"{mats}: {diag['message']}; choose " + (" or ".join(fixes) or "other tube sizes"))
    points = list(front.points)
    if pick.rule == "knee":
        idx = pick_knee(points)
        return pm, search, front, points, points[idx], idx
    if pick.rule == "angle":
        sol = search.solve("f2", f1_max=seg.length / math.radians(pick.value))
    else:
        sol = search.solve("f1", f2_max=pick.value * front.f2m * (1 + 1e-12))
    chosen = pm.point(sol.beta_o, sol.beta_i) if sol is not None else None
    if chosen is None:
        raise InputError(f"--pick {pick.rule}:{pick.value:g}: no feasible design of segment "
                         f"{seg.name} meets it (front push lock θ_up "
                         f"{math.degrees(points[-1].theta_up):.1f}–{math.degrees(points[0].theta_up):.1f}°)")
    allp = points + [chosen]
    keep = nondominated(allp)
    points = [allp[j] for j in keep]
    front.eps = [front.eps[j] if j < len(front.eps) else None for j in keep]
    idx = next((j for j, p in enumerate(points) if p is chosen), None)
    if idx is None:  # dominated by a point already on the front (equal objectives)
        idx = min(range(len(points)), key=lambda j: abs(points[j].f1 - chosen.f1) + abs(points[j].f2 - chosen.f2))
        chosen = points[idx]
    return pm, search, front, points, chosen, idx


def _fe_step(seg: Segment, chosen: PairPoint, fe: dict, factor: tuple[float, float]) -> dict:
    """One step of the FE strain loop: the chosen design's FE peak strain at both locks and its
    strain concentration ``k`` per tube (docs/model.md §5.6).

    ``fe``: ``{"outer": record, "inner": record}``, each tube's FE record of the chosen design
    (:func:`~catr_fab.physics.fe.tube_stiffness`: ``strain_per_curvature`` ``s`` in mm and ``peak``).
    ``k = s / c(β)``, ``c`` the uniform bound's fibre distance, so the FE peak at a lock is
    ``s θ / L = k`` times the bound.  ``fe["elastic_stroke"]`` (optional): the design's elastic
    stroke (:func:`~catr_fab.physics.fe.summary.elastic_stroke`), passed through.
    """
    new = _segment_with(seg, chosen)
    L = float(seg.length)
    lk = chosen.locks
    out = {"k_used": list(factor), "k": [], "fe_strain": {"push": [], "pull": []}, "limit": [],
           "theta_push_deg": math.degrees(lk.push.theta), "theta_pull_deg": math.degrees(lk.pull.theta),
           "strain_per_curvature": []}
    for which in ("outer", "inner"):
        t = new.tube(which)
        s = float(fe[which]["strain_per_curvature"])
        out["strain_per_curvature"].append(s)
        out["k"].append(s / float(spine_fibre_distance(t.R_o, t.R_i, t.slits.beta)))
        out["fe_strain"]["push"].append(s * lk.push.theta / L)
        out["fe_strain"]["pull"].append(s * lk.pull.theta / L)
        out["limit"].append(t.material.strain_limit)
    out["within"] = all(e <= lim * (1.0 + 1e-6) for d in ("push", "pull")
                        for e, lim in zip(out["fe_strain"][d], out["limit"]))
    es = fe.get("elastic_stroke")
    out["elastic_stroke"] = None if es is None else {d: {k: es[d][k] for k in ("Dp", "theta", "tube", "feature",
                                                                             "lock_first")} for d in ("push", "pull")}
    return out


def optimise_robot(robot: Robot, formulation: str = "physical", pick: Pick | None = None,
                   material: str | None = None, kerf: float = DEFAULT_KERF, min_points: int = 25,
                   max_points: int = 120, theta_max: float | None = None, progress=None,
                   relaxation: bool = True, reference=None, check=None, strain_fe=None) -> OptimiseResult:
    """Trace the front of every segment and build the chosen design (paper Sec. III; docs/model.md §5).

    Parameters
    ----------
    robot : the design; its tube sizes, ``L``, stroke, materials and rules are kept, its slit
        parameters are replaced.
    formulation : ``"physical"`` (default) or ``"paper"``.
    pick : :class:`Pick`; default knee.
    material : override every tube's material by this name from ``robot.materials``.
    kerf : mm.  min_points, max_points : stage-2 solves per front (see :func:`trace_front`).
    theta_max : optional cap on ``θ_up`` (the push lock) in degrees (physical only).
    relaxation : compute the continuous-``N`` cvxpy bound of the chosen point (the cvxpy import
        alone costs ~1 s; the build skips it).
    progress : ``callable(segment_index, done, total)``.
    reference : reference designs to place beside each front (:func:`reference_points`); the
        paper's Table III is :func:`catr_fab.validation.optimise.paper_reference`.
    check : ``callable(robot) -> {"checks": [...]}`` run on the designed robot for the summary's
        ``checks`` (``analyse``; :func:`catr_fab.validation.optimise.optimise_checked` passes both);
        ``None``: ``checks`` is ``None``.
    strain_fe : ``callable(segment) -> {"outer": record, "inner": record, "elastic_stroke": ...}``,
        the FE records of a segment's two tubes and its elastic stroke
        (:func:`catr_fab.pipeline.fe_runs.segment_strain` solves and caches them), or ``None``.  Physical formulation: with it, each segment's front is
        solved with the strain concentration ``k`` of the tubes, the chosen design is solved by FE,
        ``k`` is raised to the FE's, and again, until the chosen design's FE peak strain at both
        locks is within the limit (docs/model.md §5.6); without it, ``k = 1`` (the uniform bound).

    Raises
    ------
    InputError
        The physical problem is infeasible for a segment (the message says which requirement
        cannot be met), or the pick rule has no solution.
    """
    pick = pick or Pick()
    if not (isinstance(max_points, int) and max_points >= 1):
        raise InputError(f"--points {max_points!r}: must be an integer ≥ 1")
    min_points = min(min_points, max_points)
    if not (kerf >= 0 and math.isfinite(kerf)):
        raise InputError(f"--kerf {kerf!r} mm: must be a non-negative finite width")
    robot = with_material(robot, material)
    if theta_max is not None and not (0 < theta_max < math.inf):
        raise InputError(f"--theta-max {theta_max!r}°: must be a positive angle")
    th_cap = math.radians(theta_max) if theta_max is not None else math.inf
    results = []
    new_segments = []
    for k, seg in enumerate(robot.segments):
        cb = (lambda done, total, k=k: progress(k, done, total)) if progress else None
        factor, loop = (1.0, 1.0), []
        while True:
            form = formulation_for(seg, formulation, robot.rules.min_feature, kerf, th_cap, factor)
            pm, search, front, points, chosen, idx = _front_and_pick(k, seg, form, formulation, pick, min_points,
                                                                    max_points, cb)
            if strain_fe is None or not form.physical:
                break
            step = _fe_step(seg, chosen, strain_fe(_segment_with(seg, chosen)), factor)
            loop.append(step)
            if step["within"]:
                break
            if len(loop) >= FE_LOOP_MAX:
                raise InputError(
                    f"segments[{k}] ({seg.name}): the FE strain loop did not settle in {FE_LOOP_MAX} FE solves "
                    f"(last k = {step['k'][0]:.3g} / {step['k'][1]:.3g}, FE peak at the push lock "
                    f"{step['fe_strain']['push'][0]:.3%} / {step['fe_strain']['push'][1]:.3%})")
            factor = (max(factor[0], step["k"][0]), max(factor[1], step["k"][1]))
        front.points = points
        rel = (relaxation_bound(pm, chosen.outer.beta, chosen.inner.beta) if relaxation else
               {"skipped": "relaxation bound not computed (optimise_robot(relaxation=False), as in the build)"})
        t3 = []
        for label, tp in reference_points(seg, form, reference):
            dom = _dominating(points, tp.f1, tp.f2)
            entry = {"label": label, **_point_summary(seg, tp), "dominated_by": dom}
            if dom is not None:
                entry["dominated_margin_f1"] = points[dom].f1 / tp.f1 - 1.0
                entry["dominated_margin_f2"] = points[dom].f2 / tp.f2 - 1.0
            t3.append(entry)
        notes = list(front.notes)
        if formulation == "paper":
            notes += _paper_note(seg, pm, front)
        results.append(SegmentResult(seg.name, form, front, chosen, idx, rel, t3, notes, loop))
        new_segments.append(_segment_with(seg, chosen))
    suffix = "paper-optimum" if formulation == "paper" else "optimised"
    name = robot.name if robot.name.endswith(suffix) else f"{robot.name}-{suffix}"
    new = Robot(name=name, segments=tuple(new_segments), rules=robot.rules, materials=robot.materials)
    summary = _summary(robot, new, formulation, pick, kerf, results, check)
    summary["theta_max_deg"] = theta_max
    return OptimiseResult(new, formulation, pick, results, summary)


def _summary(robot: Robot, new: Robot, formulation: str, pick: Pick, kerf: float, results, check) -> dict:
    report = check(new) if check is not None else None
    errors = [] if report is None else [c for c in report["checks"] if c["level"] == "error"]
    warnings = [] if report is None else [c for c in report["checks"] if c["level"] == "warning"]
    segs = []
    for seg, r in zip(robot.segments, results):
        f = r.front
        segs.append({
            "name": r.name,
            "materials": {w: {"name": seg.tube(w).material.name, "strain_limit": seg.tube(w).material.strain_limit}
                          for w in ("outer", "inner")},
            "stroke": list(seg.stroke),
            "points": len(f.points),
            "degenerate": f.degenerate,
            "f1m": f.f1m, "f2m": f.f2m, "eps0": f.eps0, "schedule": f.schedule, "solves": f.solves,
            "S_1m": _point_summary(seg, f.s1m), "S_2m": _point_summary(seg, f.s2m),
            "chosen": {"index": r.chosen_index, "pick": pick.describe(), **_point_summary(seg, r.chosen)},
            "relaxation": r.relaxation,
            "strain_model": ("fe" if r.fe_loop else "uniform"),
            "fe_loop": ({"iterations": len(r.fe_loop), "k": r.fe_loop[-1]["k"], "k_used": list(r.form.strain_factor),
                         "fe_strain_at_locks": r.fe_loop[-1]["fe_strain"],
                         "elastic_stroke": r.fe_loop[-1]["elastic_stroke"], "steps": r.fe_loop}
                        if r.fe_loop else None),
            "table_iii": r.table_iii,
            "notes": r.notes,
        })
    notes = [
        f"formulation {formulation!r} produced the design"
        + ("" if not errors else f", but analyse reports {len(errors)} error-level check(s) on it"),
        "N is an integer and n odd by exact enumeration; d_h = d_h,min and the other ties are broken by a "
        "fixed rule (catr_fab.optimise.model), so bounds such as d_h-min appear as binding",
        "slit ends at the spine edges are rounded (radius d_s/2) for stress relief (docs/model.md §4)",
        "locks (docs/model.md §3.4): theta_up is the paper's θ_o^U = N_o d_s^o / ((d_o + d_i) cos θ_s^o), the "
        "push lock (the outer tube's tenons lock, the inner's slits close), reached at D_p = +K "
        "(Dp_for_theta_up); the paper prints it as pulled, an erratum. theta_down (θ_o^D) is reached pulling. "
        "theta_push/theta_pull and locks are the realised design's two locks; the pull lock is always "
        "the smaller (N_o d_s^o = K cos θ_s^o)",
    ]
    if formulation == "physical":
        notes.append(STRAIN_MODEL)
        if any(r.fe_loop for r in results):
            notes.append(FE_STRAIN_MODEL)
        else:
            notes.append("the strain constraint used the uniform-curvature bound (k = 1), not the FE peak strain "
                         "at the spine roots (2.7-4.7x that bound on the paper design): catr-fab optimise "
                         "--strain fe designs against the FE (docs/model.md §5.6)")
    return {
        "design": robot.name,
        "output_design": new.name,
        "formulation": formulation,
        "pick": pick.describe(),
        "kerf": kerf,
        "min_feature": robot.rules.min_feature,
        "segments": segs,
        "checks": None if report is None else {"errors": [c["message"] for c in errors],
                                               "warnings": [c["message"] for c in warnings]},
        "notes": notes,
    }


_CSV_POINT = ["f1", "f2", "kappa_M", "I_sum", "theta_up_deg", "theta_down_deg", "Dp_for_theta_up",
              "Dp_for_theta_down", "strain_outer", "strain_inner"]
_CSV_LOCKS = ["theta_push_deg", "Dp_push", "theta_pull_deg", "Dp_pull", "strain_pull_outer", "strain_pull_inner"]

#: ``pareto.csv`` columns (mm, rad, degrees where ``_deg``).  ``Dp_for_theta_up`` is a push
#: (``> 0``), ``Dp_for_theta_down`` a pull; the lock columns follow ``binding``, then which tube
#: and mechanism sets each lock.
CSV_COLUMNS = (
    ["segment", "index", "chosen", "eps"] + _CSV_POINT
    + [f"{w}_{k}" for w in ("outer", "inner") for k in SLIT_FIELDS]
    + ["binding"] + _CSV_LOCKS + ["push_lock", "pull_lock"]
)


def csv_rows(result: OptimiseResult) -> list[list]:
    """``pareto.csv`` rows: every non-dominated design of every segment (columns :data:`CSV_COLUMNS`)."""
    rows = []
    for r in result.segments:
        seg = result.robot.segment(r.name)
        for k, (p, e) in enumerate(zip(r.front.points, r.front.eps)):
            s = _point_summary(seg, p)
            row = [r.name, k, int(k == r.chosen_index), "" if e is None else e]
            row += [s[c] for c in _CSV_POINT]
            row += [s[w][c] for w in ("outer", "inner") for c in SLIT_FIELDS]
            row.append(";".join(p.active))
            row += [s[c] for c in _CSV_LOCKS]
            row += [f"{lk.tube} {lk.mechanism}" for lk in (p.locks.push, p.locks.pull)]
            rows.append(row)
    return rows
