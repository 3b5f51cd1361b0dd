"""The sweep's evaluation of the one model over arrays of designs (docs/sweep.md).

Every sample of a sweep is a complete design: for each tube ``od, id, beta, l_s, d_g, N, n, d_s,
d_h, theta_s`` as arrays of one length.  :func:`evaluate` computes its outputs with the model's
own vectorised functions (:mod:`catr_fab.design.slit_geometry`, :mod:`catr_fab.physics.slit`,
:mod:`catr_fab.physics.sections`; no
formula is written here) and decides pass/fail with the **error-level** rules of the design
(:func:`catr_fab.design.model.validate_robot` and
:func:`catr_fab.validation.design_checks.design_checks`), applied array-wise:

* ``radial-gap`` — nested tubes keep ``rules.radial_gap`` (within a segment, and between the
  proximal inner and the distal outer);
* ``table1-bound`` — a Table I bound that the tube does not waive;
* ``tenon-neck`` — the centreline neck ``l_s - 2 d_h / tan θ_s`` is ≤ 0;
* ``web`` — the web between neighbouring slits is ≤ 0;
* ``spine-width`` — the spine arc ``β R_i`` is below ``rules.min_feature``.

The other rules of ``validate_robot`` (positive, plausible sizes; ``0 < β < 2π``,
``0 < θ_s < π/2``; integer ``N``, ``n ∈ {1, 3, 5}``) cannot fail inside a sweep: the ranges
are checked before any sample is drawn (:mod:`catr_fab.sweep.tolerance`,
:mod:`catr_fab.sweep.design`).  A test builds samples as :class:`~catr_fab.design.model.Robot`
objects and checks that this pass/fail equals the scalar path's.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from catr_fab import tolerances
from catr_fab.design.model import TABLE1_BOUNDS, Robot, Tube
from catr_fab.design import slit_geometry
from catr_fab.design.nesting import gap_too_small, radial_gap
from catr_fab.physics import slit
from catr_fab.physics.kinetostatics import bending_strain
from catr_fab.physics.sections import bend_moment, lateral_moment, neutral_offset

__all__ = [
    "TUBE_FIELDS",
    "INTEGER_FIELDS",
    "TubeBase",
    "SegmentBase",
    "Base",
    "base_of",
    "nominal_params",
    "Evaluation",
    "evaluate",
    "sample_tube",
    "sample_robot",
]

#: The fields of one tube that a sample carries (the design file's, docs/model.md §8).
TUBE_FIELDS = ("od", "id", "beta", "l_s", "d_g", "N", "n", "d_s", "d_h", "theta_s")
INTEGER_FIELDS = ("N", "n")
_SLIT_FIELDS = ("beta", "l_s", "d_g", "N", "n", "d_s", "d_h", "theta_s")

@dataclass(frozen=True)
class TubeBase:
    """One tube of the base design: its key ``"SEGMENT.TUBE"``, nominal fields, strain limit, waivers."""

    key: str
    values: tuple[tuple[str, float], ...]
    strain_limit: float
    waivers: tuple[str, ...]

    def value(self, field: str) -> float:
        return dict(self.values)[field]


@dataclass(frozen=True)
class SegmentBase:
    name: str
    length: float
    stroke: tuple[float, float]
    outer: TubeBase
    inner: TubeBase


@dataclass(frozen=True)
class Base:
    """The base design flattened to plain numbers (picklable; what every sweep task receives)."""

    name: str
    segments: tuple[SegmentBase, ...]
    min_feature: float
    radial_gap: float

    def tubes(self):
        for seg in self.segments:
            yield seg, "outer", seg.outer
            yield seg, "inner", seg.inner

    @property
    def tube_keys(self) -> tuple[str, ...]:
        return tuple(t.key for _, _, t in self.tubes())


def base_of(robot: Robot) -> Base:
    """The :class:`Base` of a robot design."""
    segs = []
    for seg in robot.segments:
        tubes = {}
        for which in ("outer", "inner"):
            t = seg.tube(which)
            values = {"od": t.od, "id": t.id}
            values.update({f: getattr(t.slits, f) for f in _SLIT_FIELDS})
            tubes[which] = TubeBase(f"{seg.name}.{which}", tuple((f, float(values[f])) for f in TUBE_FIELDS),
                                    float(t.material.strain_limit), tuple(t.slits.table1_waivers))
        segs.append(SegmentBase(seg.name, float(seg.length), (float(seg.stroke[0]), float(seg.stroke[1])),
                                tubes["outer"], tubes["inner"]))
    return Base(robot.name, tuple(segs), float(robot.rules.min_feature), float(robot.rules.radial_gap))


def nominal_params(base: Base, m: int) -> dict[str, np.ndarray]:
    """Every tube field of the base design repeated ``m`` times, keyed ``"SEGMENT.TUBE.FIELD"``."""
    return {f"{t.key}.{f}": np.full(m, v) for _, _, t in base.tubes() for f, v in t.values}


@dataclass
class Evaluation:
    """What :func:`evaluate` returns (arrays of one length ``m``).

    columns : output name → values (mm, rad, mm⁴, dimensionless), in a stable order.
    errors : ``"rule:subject"`` → True where the sample breaks that error-level rule.
    warnings : ``"rule:subject"`` → True where the sample draws that warning.
    passed : True where no error-level rule is broken.
    """

    columns: dict[str, np.ndarray]
    errors: dict[str, np.ndarray]
    warnings: dict[str, np.ndarray]
    passed: np.ndarray


def _table1(values: dict[str, np.ndarray], waivers: tuple[str, ...]):
    """``(errors, warnings)``: where a Table I bound is broken, unwaived / waived.

    The comparison of :func:`catr_fab.design.model.table1_violations`, array-wise: the same
    relative slack ``1e-9 · max(|lo|, |hi|)``.
    """
    err = warn = None
    for name, (lo, hi) in TABLE1_BOUNDS.items():
        slack = 1e-9 * max(abs(lo), abs(hi))
        v = values[name]
        bad = (v < lo - slack) | (v > hi + slack)
        if name in waivers:
            warn = bad if warn is None else warn | bad
        else:
            err = bad if err is None else err | bad
    zero = np.zeros_like(values["d_s"], dtype=bool)
    return (zero if err is None else err), (zero if warn is None else warn)


def evaluate(base: Base, params: dict[str, np.ndarray], waive_table1: bool = False,
             strain_factor: dict[str, tuple] | None = None) -> Evaluation:
    """Outputs and pass/fail of ``m`` sample designs (docs/sweep.md; docs/model.md §2–§4).

    ``params`` maps ``"SEGMENT.TUBE.FIELD"`` to arrays (every field of every tube, see
    :func:`nominal_params`).  ``waive_table1`` reports every Table I bound as a warning, as a
    tube listing all of them in ``table1_waivers`` would (a tolerance sweep judges the part that
    was cut, not the optimiser's design space).  ``strain_factor``: per tube key ``(k, error)``
    arrays, the FE strain concentration of each sample and its error estimate
    (:func:`catr_fab.sweep.fe_factor.sample_factors`); with it each tube gains the columns
    ``fe_factor``, ``fe_factor_error``, ``fe_strain_push``, ``fe_strain_pull`` and the warning
    ``fe-strain`` (the FE peak at the reachable lock above the limit).
    """
    m = len(next(iter(params.values())))
    cols: dict[str, np.ndarray] = {}
    errors: dict[str, np.ndarray] = {}
    warns: dict[str, np.ndarray] = {}
    P = {}
    for seg, which, t in base.tubes():
        P[t.key] = {f: np.asarray(params[f"{t.key}.{f}"], dtype=float) for f in TUBE_FIELDS}
    for seg in base.segments:
        o, i = P[seg.outer.key], P[seg.inner.key]
        d = {}
        for which, tp, tb in (("outer", o, seg.outer), ("inner", i, seg.inner)):
            R_o, R_i = tp["od"] / 2.0, tp["id"] / 2.0
            d[which] = neutral_offset(R_o, R_i, tp["beta"])
        lever = d["outer"] + d["inner"]
        # lock_angles with a unit lever are the travels themselves (mm): the push/pull that
        # reaches each lock, as segment_locks computes it, without retyping the min.
        travel_push, travel_pull = slit.lock_angles(o["N"], o["d_s"], o["theta_s"], i["N"], i["d_s"],
                                                    i["theta_s"], 1.0)
        theta_push, theta_pull = travel_push / lever, travel_pull / lever
        lo, hi = seg.stroke
        reach_push = slit.reachable_travel(travel_push, hi) / lever
        reach_pull = slit.reachable_travel(travel_pull, -lo) / lever
        s = seg.name
        cols[f"{s}.theta_push"] = theta_push
        cols[f"{s}.theta_pull"] = theta_pull
        cols[f"{s}.Dp_push"] = travel_push
        cols[f"{s}.Dp_pull"] = -travel_pull
        cols[f"{s}.theta_push_reachable"] = reach_push
        cols[f"{s}.theta_pull_reachable"] = reach_pull
        mismatch = slit.closure_mismatch(o["N"], o["d_s"], o["theta_s"], i["N"], i["d_s"])
        cols[f"{s}.closure_mismatch"] = mismatch
        warns[f"closure-mismatch:{s}"] = np.abs(mismatch) > tolerances.CLOSURE_REL
        gap = radial_gap(o["id"], i["od"])
        cols[f"{s}.radial_gap"] = gap
        errors[f"radial-gap:{s}"] = gap_too_small(gap, base.radial_gap)
        theta_check = np.maximum(np.maximum(reach_push, reach_pull), 0.0)
        for which, tp, tb in (("outer", o, seg.outer), ("inner", i, seg.inner)):
            k = tb.key
            R_o, R_i = tp["od"] / 2.0, tp["id"] / 2.0
            cols[f"{k}.neutral_offset"] = d[which]
            cols[f"{k}.I_bend"] = bend_moment(R_o, R_i, tp["beta"])
            cols[f"{k}.I_lateral"] = lateral_moment(R_o, R_i, tp["beta"])
            # the strain model's one home, on arrays (docs/model.md §3.5)
            cols[f"{k}.strain_push"] = bending_strain(R_o, R_i, tp["beta"], theta_push, seg.length)
            cols[f"{k}.strain_pull"] = bending_strain(R_o, R_i, tp["beta"], theta_pull, seg.length)
            strain_check = bending_strain(R_o, R_i, tp["beta"], theta_check, seg.length)
            warns[f"spine-strain:{k}"] = strain_check > tb.strain_limit
            if strain_factor is not None:   # the FE peak: k times the bound (docs/sweep.md §7)
                fac, err = strain_factor[k]
                cols[f"{k}.fe_factor"] = fac
                cols[f"{k}.fe_factor_error"] = err
                cols[f"{k}.fe_strain_push"] = fac * cols[f"{k}.strain_push"]
                cols[f"{k}.fe_strain_pull"] = fac * cols[f"{k}.strain_pull"]
                warns[f"fe-strain:{k}"] = fac * strain_check > tb.strain_limit
            neck = slit_geometry.centreline_neck(tp["l_s"], tp["d_h"], tp["theta_s"])
            web = slit_geometry.web(tp["d_s"], tp["d_g"], tp["d_h"])
            spine = slit_geometry.spine_arc(R_i, tp["beta"])
            cols[f"{k}.material_neck"] = slit_geometry.material_neck(tp["l_s"], tp["d_h"], tp["theta_s"], tp["d_s"])
            cols[f"{k}.web"] = web
            cols[f"{k}.spine"] = spine
            errors[f"tenon-neck:{k}"] = neck <= 0
            warns[f"tenon-neck:{k}"] = (neck > 0) & (neck < base.min_feature)
            errors[f"web:{k}"] = web <= 0
            warns[f"web:{k}"] = (web > 0) & (web < base.min_feature)
            errors[f"spine-width:{k}"] = spine < base.min_feature
            have = slit_geometry.cut_arc(R_o, tp["beta"])
            res = slit_geometry.coupling_residual(R_o, tp["beta"], tp["l_s"], tp["d_h"], tp["theta_s"], tp["n"])
            warns[f"coupling-residual:{k}"] = np.abs(res / have) > tolerances.COUPLING_REL
            res = slit_geometry.pitch_residual(tp["N"], tp["d_s"], tp["d_g"], seg.length)
            warns[f"pitch-residual:{k}"] = np.abs(res / seg.length) > tolerances.PITCH_REL
            waivers = tuple(TABLE1_BOUNDS) if waive_table1 else tb.waivers
            err, warn = _table1(tp, waivers)
            errors[f"table1-bound:{k}"] = err
            warns[f"table1-bound:{k}"] = warn
    for prox, dist in zip(base.segments, base.segments[1:]):
        gap = radial_gap(P[prox.inner.key]["id"], P[dist.outer.key]["od"])
        cols[f"{prox.name}-{dist.name}.radial_gap"] = gap
        errors[f"radial-gap:{prox.name}-{dist.name}"] = gap_too_small(gap, base.radial_gap)
    cols = {k: np.broadcast_to(np.asarray(v, dtype=float), (m,)).copy() for k, v in cols.items()}
    errors = {k: np.broadcast_to(v, (m,)).copy() for k, v in errors.items()}
    warns = {k: np.broadcast_to(v, (m,)).copy() for k, v in warns.items()}
    passed = ~np.logical_or.reduce(list(errors.values())) if errors else np.ones(m, dtype=bool)
    return Evaluation(cols, errors, warns, passed)


def sample_tube(tube: Tube, key: str, row: dict[str, float], waive_table1: bool = False) -> Tube:
    """The tube ``key`` (``"SEGMENT.TUBE"``) of one sample (:func:`sample_robot`, without the checks
    between tubes that a :class:`Robot` makes)."""
    slit_values = {f: row.get(f"{key}.{f}", getattr(tube.slits, f)) for f in _SLIT_FIELDS}
    for f in INTEGER_FIELDS:
        slit_values[f] = round(float(slit_values[f]))
    for f in _SLIT_FIELDS:
        if f not in INTEGER_FIELDS:
            slit_values[f] = float(slit_values[f])
    waivers = tuple(TABLE1_BOUNDS) if waive_table1 else tube.slits.table1_waivers
    slits = dataclasses.replace(tube.slits, table1_waivers=waivers, **slit_values)
    return dataclasses.replace(tube, od=float(row.get(f"{key}.od", tube.od)),
                               id=float(row.get(f"{key}.id", tube.id)), slits=slits)


def sample_robot(robot: Robot, row: dict[str, float], waive_table1: bool = False) -> Robot:
    """One sample as a :class:`Robot` (the scalar path; raises DesignError like a design file would).

    ``row`` maps ``"SEGMENT.TUBE.FIELD"`` to numbers; missing fields keep the robot's values.
    ``waive_table1`` adds every Table I parameter to each tube's ``table1_waivers``.
    """
    segments = []
    for seg in robot.segments:
        tubes = {which: sample_tube(seg.tube(which), f"{seg.name}.{which}", row, waive_table1)
                 for which in ("outer", "inner")}
        segments.append(dataclasses.replace(seg, outer=tubes["outer"], inner=tubes["inner"]))
    return Robot(name=robot.name, segments=tuple(segments), rules=robot.rules, materials=robot.materials)
