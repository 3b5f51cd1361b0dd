"""Calibration from bench data: the few parameters a real bench has and the model lacks
(docs/calibration.md).

Per segment: the effective lever ``lever_scale × (d_o + d_i)``, a bendable-length offset
``length_offset`` (mm added to ``L``), the base frame's misalignment ``base_tilt = (r_x, r_y)``
(rad; the model's tips are turned by ``R_x(r_x) R_y(r_y)`` before they meet the tracker's), and
one compliance factor per load direction, ``inplane_compliance`` (× ``1/EI_bend``) and
``lateral_compliance`` (× ``1/EI_lateral``), the fields of
:class:`catr_fab.physics.loading.Adjust`.

* Push/pull sweeps (docs/model.md §7.1): Eq. 5 with the calibrated lever and length, turned by
  the tilt, against the measured ``x, y, z``: ``lever_scale``, ``length_offset`` and
  ``base_tilt`` by :func:`scipy.optimize.least_squares`.  Rows beyond a lock are left out: their
  tip is the lock model's, not the lever's.
* Tip loads (Table IV's kind, docs/model.md §7.2): the deviation ``|P_free − P_load|`` of the rod
  (:func:`catr_fab.physics.loading.load_case`, actuator held in position, the tubes' weight along
  the load) against the measured one.  Loads along ``±x`` or ``±z`` lie in the bending plane
  (``θ_M = 0``) and fit ``inplane_compliance``; loads along ``±y`` fit ``lateral_compliance``
  with the in-plane factor held at its fit.  A factor without data stays 1, not fitted.

Positive factors are fitted as logarithms.  Uncertainty: 1σ from the Jacobian at the optimum,
``cov = s² (JᵀJ)⁻¹`` with ``s² = SSR / (n − p)``, mapped to each parameter by the delta method.
Held-out error: k-fold over the rows of a sweep, leave-one-load-level-out for loads.  Pure:
plain data in, plain data out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from catr_fab.errors import CatrFabError, InputError
from catr_fab.kinematics.fk import RobotModel, SegmentModel
from catr_fab.physics.kinetostatics import saturate, tip_position
from catr_fab.physics.loading import Adjust, load_case

__all__ = [
    "PARAMETERS",
    "UNITS",
    "DIRECTIONS",
    "INPLANE",
    "LATERAL",
    "METHOD",
    "Fit",
    "SegmentCalibration",
    "Calibration",
    "tilt_matrix",
    "sweep_tips",
    "fit_sweep",
    "load_vector",
    "check_loads",
    "predict_loads",
    "fit_loads",
    "calibrate_segment",
    "fit_factor",
    "error_stats",
]

#: Every calibrated parameter, in the overlay's order; ``base_tilt`` is ``(base_tilt_x, base_tilt_y)``.
PARAMETERS = ("lever_scale", "length_offset", "base_tilt_x", "base_tilt_y", "inplane_compliance",
              "lateral_compliance")

#: Each parameter's unit ("" for a factor).
UNITS = {"lever_scale": "", "length_offset": "mm", "base_tilt_x": "rad", "base_tilt_y": "rad",
         "inplane_compliance": "", "lateral_compliance": "", }

#: The value that changes nothing.
DEFAULTS = {"lever_scale": 1.0, "length_offset": 0.0, "base_tilt_x": 0.0, "base_tilt_y": 0.0,
            "inplane_compliance": 1.0, "lateral_compliance": 1.0}

#: Fitted as ``log``: they are positive factors.
_LOG = frozenset({"lever_scale", "inplane_compliance", "lateral_compliance"})

#: A load's direction in the segment's base frame (also the tubes' gravity direction).
DIRECTIONS = {"+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0), "+y": (0.0, 1.0, 0.0),
              "-y": (0.0, -1.0, 0.0), "+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0)}

#: Directions in the bending plane (``θ_M = 0``: the ``xz`` plane) and across it.
INPLANE = ("+x", "-x", "+z", "-z")
LATERAL = ("+y", "-y")

#: The ``method`` line of an overlay.
METHOD = ("scipy.optimize.least_squares; 1-sigma from the Jacobian at the optimum, cov = s^2 (J^T J)^-1, "
          "s^2 = SSR/(n-p); held-out: k-fold over sweep rows, leave-one-load-level-out for loads")

#: Folds of the sweep's held-out error (rows dealt round-robin, so each fold spans the sweep).
SWEEP_FOLDS = 5

#: The compliance factors' search range: beyond 1000× stiffer or softer than the FE section the
#: factor no longer stands for a missing shear or clearance but for a missing mechanism.
FACTOR_RANGE = (1e-3, 1e3)

#: Relative finite-difference step of the loads' Jacobian (on log factors): far above the rod
#: solver's 1e-12 convergence, far below the factors' uncertainty.
_DIFF_STEP = 1e-4


@dataclass(frozen=True)
class Fit:
    """One least-squares fit (docs/calibration.md §3).

    kind : ``"sweep"``, ``"loads-inplane"`` or ``"loads-lateral"``.
    parameters, values, sigma : the fitted names, values and 1σ (``None``: undetermined).
    rows : data rows fitted; residuals ``n`` (3 per sweep row), ``dof = n − p``.
    rms, max : mm, the fit's residual (a tip distance for sweeps, a deviation error for loads).
    heldout_rms, heldout_max : mm, the same on held-out rows (``None`` without held-out rows),
    by ``heldout_method``.  note : what limits the uncertainty or the held-out error, or "".
    """

    kind: str
    parameters: tuple[str, ...]
    values: tuple[float, ...]
    sigma: tuple[float | None, ...]
    rows: int
    n: int
    dof: int
    rms: float
    max: float
    heldout_rms: float | None
    heldout_max: float | None
    heldout_method: str
    note: str = ""

    def to_dict(self) -> dict:
        return {"kind": self.kind, "parameters": dict(zip(self.parameters, self.values)),
                "sigma": dict(zip(self.parameters, self.sigma)), "rows": self.rows, "n": self.n,
                "dof": self.dof, "rms": self.rms, "max": self.max, "heldout_rms": self.heldout_rms,
                "heldout_max": self.heldout_max, "heldout_method": self.heldout_method, "note": self.note}


def tilt_matrix(base_tilt) -> np.ndarray:
    """``R_x(r_x) R_y(r_y)`` (3, 3): the measured frame's axes from the model's base frame, turned
    about its ``x`` axis, then about its new ``y`` axis (docs/calibration.md §2)."""
    rx, ry = (float(v) for v in base_tilt)
    cx, sx, cy, sy = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    Ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    return Rx @ Ry


@dataclass(frozen=True)
class SegmentCalibration:
    """One segment's calibrated parameters (defaults: nothing changed) and the fits behind them."""

    name: str
    lever_scale: float = 1.0
    length_offset: float = 0.0
    base_tilt: tuple[float, float] = (0.0, 0.0)
    inplane_compliance: float = 1.0
    lateral_compliance: float = 1.0
    fits: tuple[Fit, ...] = ()

    def value(self, name: str) -> float:
        """A parameter of :data:`PARAMETERS` by name."""
        if name == "base_tilt_x":
            return float(self.base_tilt[0])
        if name == "base_tilt_y":
            return float(self.base_tilt[1])
        return float(getattr(self, name))

    def fit_of(self, name: str) -> Fit | None:
        """The fit that set parameter ``name``, or ``None`` (not fitted)."""
        return next((f for f in self.fits if name in f.parameters), None)

    def sigma(self, name: str) -> float | None:
        f = self.fit_of(name)
        return None if f is None else f.sigma[f.parameters.index(name)]

    @property
    def adjust(self) -> Adjust:
        """The rod's :class:`~catr_fab.physics.loading.Adjust` (the tilt is not the rod's)."""
        return Adjust(self.lever_scale, self.length_offset, self.inplane_compliance, self.lateral_compliance)

    @property
    def tilt(self) -> np.ndarray:
        """:func:`tilt_matrix` of ``base_tilt``."""
        return tilt_matrix(self.base_tilt)

    def kinematic(self, seg: SegmentModel) -> SegmentModel:
        """``seg`` with ``d_o, d_i × lever_scale`` and ``L + length_offset``.  The locks stay at
        their ``D_p``: a lock is a slit travel equal to ``D_p`` (docs/model.md §3.4), whatever the
        lever; so does the elastic stroke."""
        return replace(seg, d_o=seg.d_o * self.lever_scale, d_i=seg.d_i * self.lever_scale,
                       L=seg.L + self.length_offset)

    def to_dict(self) -> dict:
        return {"name": self.name, **{p: self.value(p) for p in PARAMETERS},
                "sigma": {p: self.sigma(p) for p in PARAMETERS},
                "fitted": {p: self.fit_of(p) is not None for p in PARAMETERS},
                "fits": [f.to_dict() for f in self.fits]}


@dataclass(frozen=True)
class Calibration:
    """Calibrated segments (by name), the data files they came from and the method."""

    segments: tuple[SegmentCalibration, ...]
    sources: tuple[str, ...] = ()
    method: str = METHOD

    def segment(self, name: str) -> SegmentCalibration:
        """The calibration of segment ``name``; one the overlay does not name changes nothing."""
        return next((s for s in self.segments if s.name == name), SegmentCalibration(name))

    def adjust(self, name: str) -> Adjust:
        """The rod's :class:`~catr_fab.physics.loading.Adjust` for segment ``name``."""
        return self.segment(name).adjust

    def apply(self, model: RobotModel) -> RobotModel:
        """The kinematic model with each segment's lever and length calibrated
        (:meth:`SegmentCalibration.kinematic`); the tilts are frames, see :meth:`base_rotation`."""
        return replace(model, segments=tuple(self.segment(s.name).kinematic(s) for s in model.segments))

    def base_rotation(self, model: RobotModel) -> np.ndarray:
        """The robot base's tilt: the first segment's (the distal segment's base is the proximal
        tip, so its own tilt has no meaning for the whole robot)."""
        return self.segment(model.segments[0].name).tilt

    def frames(self, model: RobotModel) -> dict[int, np.ndarray]:
        """``{segment index: tilt}``: the frame each segment's sweep is measured in."""
        return {j: self.segment(s.name).tilt for j, s in enumerate(model.segments)}

    def to_dict(self) -> dict:
        return {"sources": list(self.sources), "method": self.method,
                "segments": [s.to_dict() for s in self.segments]}


# --- least squares with the stated uncertainty ------------------------------------------------

def _covariance(J: np.ndarray, r: np.ndarray) -> tuple[np.ndarray | None, int, str]:
    """``s² (JᵀJ)⁻¹``, ``dof`` and a note; ``None`` when ``n − p ≤ 0`` or ``JᵀJ`` is singular."""
    n, p = J.shape
    dof = n - p
    if dof <= 0:
        return None, dof, f"n - p = {dof}: as many residuals as parameters, no uncertainty estimate"
    JtJ = J.T @ J
    if np.linalg.cond(JtJ) > 1e12:
        return None, dof, "J^T J is singular: the data do not determine every parameter"
    cov = float(r @ r) / dof * np.linalg.inv(JtJ)
    note = ""
    if dof < 5:
        note = (f"n - p = {dof}: the 1-sigma values rest on {dof} degree(s) of freedom and are themselves "
                f"uncertain by about {100.0 / math.sqrt(2 * dof):.0f} %")
    return cov, dof, note


def _solve(fun, names, x0, **kw):
    """Least squares of ``fun`` over the internal unknowns (logs of the positive factors);
    returns ``(values, sigma, dof, note, residual)`` in each parameter's own units."""
    res = least_squares(fun, np.asarray(x0, float), **kw)
    cov, dof, note = _covariance(res.jac, res.fun)
    u = res.x
    values = tuple(float(math.exp(v)) if n in _LOG else float(v) for n, v in zip(names, u))
    if cov is None:
        sigma = (None,) * len(names)
    else:
        sd = np.sqrt(np.diag(cov))
        # delta method: σ(exp u) = exp(u) σ(u)
        sigma = tuple(float(val * s) if n in _LOG else float(s) for n, val, s in zip(names, values, sd))
    return values, sigma, dof, note, res


def _internal(names, values) -> list[float]:
    return [math.log(values[n]) if n in _LOG else float(values[n]) for n in names]


def _external(names, u) -> dict:
    return {n: (math.exp(v) if n in _LOG else float(v)) for n, v in zip(names, u)}


def error_stats(err) -> tuple[float, float]:
    """``(rms, max)`` of ``|err|`` (mm)."""
    err = np.abs(np.asarray(err, float))
    return float(np.sqrt(np.mean(err ** 2))), float(err.max())


# --- sweeps ----------------------------------------------------------------------------------

_SWEEP = ("lever_scale", "length_offset", "base_tilt_x", "base_tilt_y")


def sweep_tips(seg: SegmentModel, Dp, theta_M=0.0, lever_scale: float = 1.0, length_offset: float = 0.0,
               base_tilt=(0.0, 0.0)) -> np.ndarray:
    """Calibrated expected tips (r, 3), mm: Eq. 5 with ``D_p`` saturated at the locks, lever
    ``lever_scale (d_o + d_i)``, length ``L + length_offset``, turned by :func:`tilt_matrix`
    (docs/calibration.md §2)."""
    D = saturate(np.asarray(Dp, float), seg.Dp_pull, seg.Dp_push)[0]
    P = tip_position(D, theta_M, seg.d_o * lever_scale, seg.d_i * lever_scale, seg.L + length_offset)
    return P @ tilt_matrix(base_tilt).T


def _fit_sweep_rows(seg, Dp, tM, P, start):
    def fun(u):
        v = _external(_SWEEP, u)
        return (sweep_tips(seg, Dp, tM, v["lever_scale"], v["length_offset"],
                           (v["base_tilt_x"], v["base_tilt_y"])) - P).ravel()

    return _solve(fun, _SWEEP, _internal(_SWEEP, start), method="lm", x_scale=[0.1, 1.0, 0.01, 0.01])


def fit_sweep(seg: SegmentModel, Dp, measured, theta_M=0.0, folds: int = SWEEP_FOLDS) -> Fit:
    """Fit ``lever_scale``, ``length_offset`` and ``base_tilt`` to one segment's measured sweep tips.

    Parameters
    ----------
    seg : the segment's kinematic model (design values).
    Dp : (r,) mm; measured : (r, 3) mm, the tips in the segment's base frame as the tracker
        registered it; theta_M : scalar or (r,) rad.
    folds : k of the k-fold held-out error (rows dealt round-robin; ``min(k, rows)``).
    """
    Dp = np.asarray(Dp, float)
    P = np.asarray(measured, float).reshape(-1, 3)
    tM = np.broadcast_to(np.asarray(theta_M, float), Dp.shape)
    keep = ~saturate(Dp, seg.Dp_pull, seg.Dp_push)[1]
    Dp, P, tM = Dp[keep], P[keep], tM[keep]
    if Dp.size < 2:
        raise InputError(f"segment {seg.name!r}: {Dp.size} sweep row(s) within the locks; the lever, length and "
                         "tilt need at least 2")
    values, sigma, dof, note, res = _fit_sweep_rows(seg, Dp, tM, P, DEFAULTS)
    rms, mx = error_stats(np.linalg.norm(res.fun.reshape(-1, 3), axis=1))
    k = min(int(folds), Dp.size)
    held = []
    start = dict(zip(_SWEEP, values))
    for f in range(k):
        test = np.arange(Dp.size) % k == f
        if (~test).sum() < 2:
            continue
        v = dict(zip(_SWEEP, _fit_sweep_rows(seg, Dp[~test], tM[~test], P[~test], start)[0]))
        pred = sweep_tips(seg, Dp[test], tM[test], v["lever_scale"], v["length_offset"],
                          (v["base_tilt_x"], v["base_tilt_y"]))
        held.extend(np.linalg.norm(pred - P[test], axis=1))
    h_rms, h_max = error_stats(held) if held else (None, None)
    skipped = int((~keep).sum())
    if skipped:
        note = "; ".join(x for x in (note, f"{skipped} row(s) beyond a lock left out") if x)
    return Fit("sweep", _SWEEP, values, sigma, int(Dp.size), int(res.fun.size), dof, rms, mx, h_rms, h_max,
               f"{k}-fold over rows, dealt round-robin", note)


# --- loads -----------------------------------------------------------------------------------

def load_vector(direction: str) -> tuple[float, float, float]:
    """The unit vector of a direction of :data:`DIRECTIONS`; :class:`InputError` otherwise."""
    if direction not in DIRECTIONS:
        raise InputError(f"direction = {direction!r}: expected one of {', '.join(DIRECTIONS)}")
    return DIRECTIONS[direction]


def check_loads(segment, rows, where=None) -> None:
    """Refuse a load row the rod cannot answer: ``D_p`` outside the stroke within the locks (the
    rod models no closed slit, docs/model.md §3.4), a load ≤ 0 N (the direction carries the sign),
    a negative deviation, an unknown direction.  ``where[k]`` names row ``k`` (default "row k+1")."""
    from catr_fab.physics.slit import segment_locks

    lo, hi = segment.stroke
    pull, push = segment_locks(segment).Dp_range
    a, b = max(lo, pull), min(hi, push)
    for k, (D, F, d, m) in enumerate(rows):
        at = f"{where[k] if where else f'row {k + 1}'} (segment {segment.name!r})"
        if not a <= D <= b:
            raise InputError(f"{at}: Dp = {D:g} mm: must lie in [{a:.4g}, {b:.4g}] mm, the stroke within the locks "
                             "(docs/model.md §3.4; the rod models no closed slit)")
        if not F > 0:
            raise InputError(f"{at}: load_N = {F:g} N: must be > 0 (the direction carries the sign)")
        if not m >= 0:
            raise InputError(f"{at}: deviation = {m:g} mm: must be ≥ 0 (|P_free - P_load|, docs/model.md §7.2)")
        if d not in DIRECTIONS:
            raise InputError(f"{at}: direction = {d!r}: expected one of {', '.join(DIRECTIONS)}")


def predict_loads(segment, outer: dict, inner: dict, rows, adjust: Adjust = Adjust(),
                  warm: list | None = None) -> list[float | None]:
    """The rod's deviation (mm) for each row ``(D_p mm, load N, direction)`` (more fields are
    ignored): actuator held in position, the tubes' weight along the load; ``None`` where no
    equilibrium continues from the unloaded shape.  ``warm``: one dict per row kept between
    calls with nearby ``adjust`` (:func:`catr_fab.physics.loading.load_series`)."""
    out = []
    for k, row in enumerate(rows):
        D, load_N, direction = row[0], row[1], row[2]
        g = load_vector(direction)
        try:
            lc = load_case(segment, outer, inner, D_p=float(D), force=tuple(float(load_N) * c for c in g),
                           held="position", gravity=g, adjust=adjust, warm=None if warm is None else warm[k])
        except CatrFabError as exc:
            if isinstance(exc, InputError):
                raise
            out.append(None)
            continue
        out.append(lc["deviation"])
    return out


def fit_factor(segment, outer, inner, rows, adjust: Adjust, name: str):
    """Least squares of one compliance factor ``name`` (as a log) over load ``rows`` (those of
    :func:`fit_loads`), the other fields held at ``adjust``; ``(value, sigma, dof, note, res)``
    with ``res`` scipy's result (``res.fun``: predicted − measured, mm).

    A row without equilibrium counts as a residual of the segment's length, so the fit moves
    away from it (the deviation of a hanging tip stays below that)."""
    penalty = float(segment.length)
    cache = {}
    warm = [{} for _ in rows]  # each row's last solution: the next factor's Newton starts there

    def dev(c):
        key = round(float(c), 15)
        if key not in cache:
            cache[key] = predict_loads(segment, outer, inner, rows, replace(adjust, **{name: float(c)}), warm)
        return cache[key]

    meas = np.array([r[3] for r in rows], float)
    base = dev(getattr(adjust, name))
    ok = [(p, m) for p, m in zip(base, meas) if p is not None]
    # start where the deviations would scale with the compliance (small loads): c Σpm / Σp²
    c0 = getattr(adjust, name)
    if ok and sum(p * p for p, _ in ok) > 0:
        c0 = c0 * sum(p * m for p, m in ok) / sum(p * p for p, _ in ok)

    def fun(u):
        pred = dev(math.exp(u[0]))
        return np.array([penalty if p is None else p - m for p, m in zip(pred, meas)])

    lo, hi = math.log(FACTOR_RANGE[0]), math.log(FACTOR_RANGE[1])
    u0 = min(max(math.log(max(c0, FACTOR_RANGE[0])), lo + 1e-3), hi - 1e-3)
    (value,), (sigma,), dof, note, res = _solve(fun, (name,), [u0], method="trf", bounds=([lo], [hi]),
                                                diff_step=_DIFF_STEP, xtol=1e-4, ftol=1e-6)
    if not FACTOR_RANGE[0] * 1.01 < value < FACTOR_RANGE[1] / 1.01:
        note = "; ".join(x for x in (note, f"{name} at the bound of {FACTOR_RANGE[0]:g}..{FACTOR_RANGE[1]:g}: "
                                     "this factor alone cannot fit these rows") if x)
    return value, sigma, dof, note, res


def _groups(rows):
    return ([r for r in rows if r[2] in INPLANE], [r for r in rows if r[2] in LATERAL])


def _fit_groups(segment, outer, inner, rows, adjust):
    """The sequential fit: in-plane factor, then lateral with it held. ``(adjust, {name: fit tuple})``."""
    inplane, lateral = _groups(rows)
    fits = {}
    for name, group in (("inplane_compliance", inplane), ("lateral_compliance", lateral)):
        if group:
            fits[name] = (group, fit_factor(segment, outer, inner, group, adjust, name))
            adjust = replace(adjust, **{name: fits[name][1][0]})
    return adjust, fits


def fit_loads(segment, outer: dict, inner: dict, rows, adjust: Adjust = Adjust()) -> tuple[Adjust, list[Fit]]:
    """Fit the compliance factors to measured tip deviations (docs/calibration.md §3).

    Parameters
    ----------
    segment : the design :class:`~catr_fab.design.model.Segment`; outer, inner : its tubes' FE
        records (:func:`catr_fab.pipeline.fe_runs.stiffness_records`).
    rows : ``[(D_p mm, load N, direction, deviation mm)]``, direction one of :data:`DIRECTIONS`.
    adjust : the lever and length already calibrated (from a sweep), the starting factors.

    Returns the calibrated :class:`Adjust` and one :class:`Fit` per fitted factor, with the
    leave-one-load-level-out error (each level predicted by a fit on the others).
    """
    rows = [(float(D), float(F), str(d), float(m)) for D, F, d, m in rows]
    check_loads(segment, rows)
    out_adjust, fits = _fit_groups(segment, outer, inner, rows, adjust)
    levels = sorted({r[1] for r in rows})
    held = {"inplane_compliance": [], "lateral_compliance": []}
    failed = 0
    if len(levels) > 1:
        for level in levels:
            train = [r for r in rows if r[1] != level]
            test = [r for r in rows if r[1] == level]
            # started at the full fit's factors: each fold is a small step from there
            a, _ = _fit_groups(segment, outer, inner, train, out_adjust)
            for r, p in zip(test, predict_loads(segment, outer, inner, test, a)):
                name = "inplane_compliance" if r[2] in INPLANE else "lateral_compliance"
                if p is None:
                    failed += 1
                else:
                    held[name].append(p - r[3])
    result = []
    for name, (group, (value, sigma, dof, note, res)) in fits.items():
        ok = res.fun[np.abs(res.fun) < float(segment.length)]
        rms, mx = error_stats(ok) if ok.size else (math.nan, math.nan)
        h = held[name]
        h_rms, h_max = error_stats(h) if h else (None, None)
        notes = [note] if note else []
        if len(levels) < 2:
            notes.append("one load level: no held-out error")
        if failed:
            notes.append(f"{failed} held-out row(s) without equilibrium")
        if ok.size < res.fun.size:
            notes.append(f"{res.fun.size - ok.size} fitted row(s) without equilibrium")
        result.append(Fit("loads-" + name.split("_")[0], (name,), (value,), (sigma,), len(group), int(res.fun.size),
                          dof, rms, mx, h_rms, h_max, "leave-one-load-level-out", "; ".join(notes)))
    return out_adjust, result


def calibrate_segment(name: str, *, kinematic: SegmentModel | None = None, sweep=None, segment=None,
                      fe=None, loads=None, folds: int = SWEEP_FOLDS) -> SegmentCalibration:
    """One segment's calibration from whatever data it has.

    sweep : ``(Dp (r,), measured (r, 3), theta_M)`` with ``kinematic`` its model;
    loads : rows of :func:`fit_loads` with ``segment`` and ``fe = (outer, inner)`` records.
    The sweep is fitted first; its lever and length enter the loads' rod.
    """
    cal = SegmentCalibration(name)
    fits = []
    if sweep is not None:
        Dp, P, tM = sweep
        f = fit_sweep(kinematic, Dp, P, tM, folds)
        v = dict(zip(f.parameters, f.values))
        cal = replace(cal, lever_scale=v["lever_scale"], length_offset=v["length_offset"],
                      base_tilt=(v["base_tilt_x"], v["base_tilt_y"]))
        fits.append(f)
    if loads:
        adjust, lf = fit_loads(segment, fe[0], fe[1], loads, cal.adjust)
        cal = replace(cal, inplane_compliance=adjust.inplane_compliance,
                      lateral_compliance=adjust.lateral_compliance)
        fits.extend(lf)
    return replace(cal, fits=tuple(fits))

