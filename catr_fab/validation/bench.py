"""Bench-verification protocol: the push/pull sweep of Section V and measured-vs-model errors.

docs/model.md §7; paper Section V "Single Segment Test".  Each segment is swept alone,
``D_p: 0 → 2 → -2 → 0`` in 0.1 mm steps (81 rows), and its tip is compared with Eq. 5.

Segment locks (docs/model.md §3.4): the expected tip is Eq. 5 with ``D_p`` saturated at the
segment's locks (:func:`~catr_fab.physics.kinetostatics.saturate`), as the forward kinematics
does.  Past a lock the segment stops bending, so the expected tip stays at the locked pose: for
the paper design the proximal sweep is flat beyond its pull lock ``D_p = -1.902 mm`` (the
``-2.0 mm`` step), and such rows are flagged ``locked``.  The commanded ``Dp`` (and actuation
columns) are still the sweep's, which is what the bench is given.

The sweep
---------
Step ``i`` of a sweep has ``D_p = i · peak / n`` with ``n = peak / step`` an integer, so every
value is the double nearest to the decimal the bench controller is given (``0.3``, not
``0.30000000000000004``).  The full actuation row of each step (docs/model.md §8 columns) holds the other
inputs at their rest values: ``q = 0``, ``D_p = 0``, ``θ_M = 0`` (clipped into the design's
ranges; the paper design allows all of them), so e.g. the distal sweep has a straight proximal
segment and ``q_d = 0``.

Frame of the positions
----------------------
``x, y, z`` are the swept segment's tip in **its own base frame**: origin at the start of its
patterned section, ``z`` along the tube axis, ``x`` toward the outer tube's spine at
``θ_M = 0`` (so pushing moves the tip toward ``+x``).  This is the frame the paper's Eq. 5 is
written in and the one a bench registers the EM tracker to; for the paper design and the rest
inputs above it is the robot base frame for the proximal sweep and the base frame shifted by
``L_p`` along ``z`` for the distal one.

CSV formats (mm)
----------------
Expected sweep (written by ``catr-fab verify --write-expected`` and ``catr-fab build``):
``segment,Dp,x,y,z`` followed by the actuation columns ``q_p,Dp_p,thetaM_p[,q_d,Dp_d,thetaM_d]``
and ``locked`` — ``segment`` is the 0-based segment index (0 = proximal), ``Dp`` the commanded
push/pull, ``locked`` 1 where ``Dp`` lies beyond one of the segment's locks (the tip is the
locked pose), else 0.

Measured (``catr-fab verify --measured``): the same columns, the actuation columns optional (all
or none), ``locked`` optional and not compared (it is the model's, not a measurement).  For every segment that appears, its rows must follow the sweep order exactly (81 rows,
``Dp`` within :data:`DP_MATCH` of the sweep); a filled-in copy of the expected file is therefore
a valid measured file.  Rows of different segments may be interleaved.
"""

from __future__ import annotations

import math

import numpy as np

from catr_fab.errors import InputError
from dataclasses import dataclass

from catr_fab.kinematics.fk import RobotModel
from catr_fab.physics.kinetostatics import saturate, tip_position
from catr_fab.validation.paper import EM_MEAN_ERROR_MM

__all__ = [
    "SWEEP_COLUMNS",
    "LOCKED_COLUMN",
    "DP_MATCH",
    "PAPER_MEAN_ERROR",
    "sweep_values",
    "Sweep",
    "sweep",
    "expected_sweep",
    "expected_rows",
    "compare",
]

#: Leading columns of the sweep CSVs (the actuation columns of the model follow).
SWEEP_COLUMNS = ("segment", "Dp", "x", "y", "z")

#: Last column of the expected-sweep CSV: 1 where the row lies beyond a segment lock, else 0.
LOCKED_COLUMN = "locked"

#: A measured row's ``Dp`` must match the sweep within this (mm): far below the 0.1 mm step and
#: above the 6-digit rounding of a hand-typed or logged value.
DP_MATCH = 1e-6

#: The paper's reported mean tip errors (mm) of the sweep against EM tracking (Section V).
PAPER_MEAN_ERROR = dict(EM_MEAN_ERROR_MM)


def sweep_values(peak: float = 2.0, step: float = 0.1) -> np.ndarray:
    """``D_p`` values of the sweep ``0 → peak → -peak → 0`` (mm), shape ``(4n + 1,)``.

    Examples
    --------
    >>> v = sweep_values()
    >>> len(v), float(v[3]), float(v[20]), float(v[60]), float(v[-1])
    (81, 0.3, 2.0, -2.0, 0.0)
    """
    n = peak / step
    if not (peak > 0 and step > 0) or abs(n - round(n)) > 1e-9:
        raise InputError(f"sweep peak {peak} mm must be a positive whole number of steps {step} mm")
    n = int(round(n))
    idx = np.concatenate([np.arange(0, n + 1), np.arange(n - 1, -n - 1, -1), np.arange(-n + 1, 1)])
    return idx * peak / n


def _rest_row(model: RobotModel) -> np.ndarray:
    lo, hi = model.bounds()
    return np.clip(np.zeros(lo.size), lo, hi)


@dataclass(frozen=True)
class Sweep:
    """The expected sweep of one segment (docs/model.md §7; §3.4 for the locks).

    A : (r, 3k) float — actuation rows as commanded (mm, rad).
    Dp : (r,) float, mm — the commanded push/pull of the swept segment.
    tips : (r, 3) float, mm — Eq. 5 with ``Dp`` saturated at the locks, segment base frame.
    locked : (r,) bool — ``Dp`` beyond a lock (the tip is the locked pose).
    """

    A: np.ndarray
    Dp: np.ndarray
    tips: np.ndarray
    locked: np.ndarray


def sweep(model: RobotModel, segment: int, peak: float = 2.0, step: float = 0.1, frame=None) -> Sweep:
    """The sweep of one segment with its saturated tips and ``locked`` flags (docs/model.md §7).

    ``tips`` are Eq. 5 in the segment's own base frame (see the module docstring), with ``D_p``
    saturated at the segment's locks (docs/model.md §3.4); ``frame`` (3, 3), a calibrated tilt of
    that frame (docs/calibration.md §2), turns them: ``tips @ frame.T``.
    """
    if not 0 <= segment < len(model.segments):
        raise InputError(f"segment index {segment} is not in 0..{len(model.segments) - 1}")
    s = model.segments[segment]
    D = sweep_values(peak, step)
    lo, hi = s.stroke
    if D.min() < lo or D.max() > hi:
        raise InputError(f"segments[{segment}] ({s.name}): the sweep ±{peak} mm leaves the stroke "
                         f"{lo}..{hi} mm")
    A = np.tile(_rest_row(model), (D.size, 1))
    A[:, 3 * segment + 1] = D
    theta_M = A[0, 3 * segment + 2]
    D_bent, locked = saturate(D, s.Dp_pull, s.Dp_push)
    tips = tip_position(D_bent, theta_M, s.d_o, s.d_i, s.L)
    if frame is not None:
        tips = tips @ np.asarray(frame, dtype=float).T
    return Sweep(A, D, tips, locked)


def expected_sweep(model: RobotModel, segment: int, peak: float = 2.0, step: float = 0.1):
    """``(A (r, 3k), Dp (r,), tips (r, 3))`` of :func:`sweep` (tips saturated at the locks)."""
    sw = sweep(model, segment, peak, step)
    return sw.A, sw.Dp, sw.tips


def expected_rows(model: RobotModel, segments=None, peak: float = 2.0, step: float = 0.1, frames=None):
    """Header and rows of the expected-sweep CSV for ``segments`` (default: all), in order.

    Columns :data:`SWEEP_COLUMNS`, the model's actuation columns, then :data:`LOCKED_COLUMN`
    (``"1"`` / ``"0"``).  ``frames``: ``{segment index: (3, 3)}`` tilts of :func:`sweep`.
    """
    header = list(SWEEP_COLUMNS) + list(model.columns) + [LOCKED_COLUMN]
    rows = []
    for j in range(len(model.segments)) if segments is None else segments:
        sw = sweep(model, j, peak, step, (frames or {}).get(j))
        for a, d, p, lk in zip(sw.A, sw.Dp, sw.tips, sw.locked):
            rows.append([str(j), float(d), *map(float, p), *map(float, a), "1" if lk else "0"])
    return header, rows


def compare(model: RobotModel, measured: dict, peak: float = 2.0, step: float = 0.1, frames=None) -> dict:
    """Measured vs model tip positions of the sweep (docs/model.md §8 ``verify`` keys).

    Parameters
    ----------
    measured : ``{column: (r,) array}`` with at least :data:`SWEEP_COLUMNS` (as returned by
        :func:`catr_fab.io.csvio.read_columns`); actuation columns are checked when present.
    frames : ``{segment index: (3, 3)}``, calibrated tilts of each segment's base frame
        (:func:`sweep`); ``None`` compares in the model's frames.

    Returns
    -------
    dict ``{"segments": [{"name", "mean_error", "max_error", "error_percent_of_length",
    "rms_error", "rows", "locked_rows"}], "frame", "paper_mean_error"}``; errors are Euclidean
    tip distances (mm) against the saturated model tips, the percentage is
    ``100 · mean_error / L``, and ``locked_rows`` counts the sweep steps beyond a lock.

    Raises
    ------
    InputError
        a non-integer or unknown segment index, a segment with the wrong number of rows, or a
        row whose ``Dp`` (or actuation input) is not the sweep's at that step.
    """
    missing = [c for c in SWEEP_COLUMNS if c not in measured]
    if missing:
        raise InputError(f"measured data lacks column(s) {','.join(missing)} "
                         f"(expected {','.join(SWEEP_COLUMNS)})")
    seg = np.asarray(measured["segment"], dtype=float)
    k = len(model.segments)
    for r, v in enumerate(seg):
        if v != math.floor(v) or not 0 <= v < k:
            raise InputError(f"data row {r + 1}: segment = {v:g} is not a segment index 0..{k - 1} "
                             f"(0 = {model.segments[0].name})")
    has_inputs = all(c in measured for c in model.columns)
    out = []
    for j in sorted(set(int(v) for v in seg)):
        rows = np.flatnonzero(seg == j)
        s = model.segments[j]
        sw = sweep(model, j, peak, step, (frames or {}).get(j))
        A, D, tips = sw.A, sw.Dp, sw.tips
        if rows.size != D.size:
            raise InputError(f"segment {j} ({s.name}): {rows.size} measured rows, the sweep has {D.size} "
                             f"(D_p 0 → {peak:g} → -{peak:g} → 0 in {step:g} mm)")
        Dm = np.asarray(measured["Dp"], float)[rows]
        bad = np.flatnonzero(np.abs(Dm - D) > DP_MATCH)
        if bad.size:
            b = int(bad[0])
            raise InputError(f"segment {j} ({s.name}), sweep step {b} (data row {rows[b] + 1}): "
                             f"Dp = {Dm[b]:g} mm, the sweep expects {D[b]:g} mm (misaligned or out of order)")
        if has_inputs:
            Am = np.column_stack([np.asarray(measured[c], float)[rows] for c in model.columns])
            bad = np.argwhere(np.abs(Am - A) > DP_MATCH)
            if bad.size:
                b, c = map(int, bad[0])
                raise InputError(f"segment {j} ({s.name}), sweep step {b} (data row {rows[b] + 1}): "
                                 f"{model.columns[c]} = {Am[b, c]:g}, the sweep expects {A[b, c]:g}")
        P = np.column_stack([np.asarray(measured[c], float)[rows] for c in ("x", "y", "z")])
        err = np.linalg.norm(P - tips, axis=1)
        out.append({
            "name": s.name,
            "mean_error": float(err.mean()),
            "max_error": float(err.max()),
            "error_percent_of_length": float(100.0 * err.mean() / s.L),
            "rms_error": float(np.sqrt(np.mean(err ** 2))),
            "rows": int(rows.size),
            "locked_rows": int(sw.locked.sum()),
        })
    return {
        "segments": out,
        "frame": "each segment's own base frame (z along the axis, x toward the outer spine at theta_M = 0)",
        "paper_mean_error": PAPER_MEAN_ERROR,
    }
