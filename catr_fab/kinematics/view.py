"""The report's 3D view: each segment's transforms on the grid of its sliders (docs/files.md "The 3D view").

The page bends the robot with this module's numbers and composes 4×4 matrices only; it evaluates
no formula of the model.  For segment ``j`` at the slider values ``(D_p, θ_M)``, with its advance
``q`` held at :func:`view_advance`, the segment transform of the chain of docs/model.md §6 is

    ``T_j = Q_j · Z(θ_M) · A_j(D_p) · Z(θ_M)ᵀ``

* ``Q_j = T_z(q_j)``;
* ``Z(θ_M) = R_z(θ_M)``, one matrix per value of the ``θ_M`` grid;
* ``A_j(D_p)``, one per value of the ``D_p`` grid: :func:`~catr_fab.kinematics.fk.segment_transform`
  of the segment's state for the row ``(q = 0, D_p, θ_M = 0)`` from
  :func:`~catr_fab.kinematics.fk.segment_states` — so ``D_p`` is saturated at the locks, and under
  the model's elastic limit at the elastic stroke, exactly as ``catr-fab fk`` does.

This is the chain because ``α = θ_M + Ψ(D_p)`` (docs/model.md §3.3) and ``R_z`` commutes with
``T_z``; tests/test_report_view.py compares the composition with the chain over the whole grid.

The drawing instances one slit cell of each tube ``k = 0 … N-1`` times along the segment: cell
``k`` sits at ``Q_j · Z · C_t(D_p)^k``, where ``C_t`` is the transform of ``1/N_t`` of the arc,
``segment_transform(0, θ/N_t, Ψ, L_b/N_t)``, and ``C_t^{N_t} = A`` (constant curvature; also tested).
The cell's frame is the backbone's, carried without twist (the closing ``R_z(-α)`` of §6), turned
by the tube's own ``θ_M``; the cell is stretched along its axis by ``L_b / L``.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from catr_fab.kinematics.fk import RobotModel, forward, saturate_rows, segment_states, segment_transform, yield_rows
from catr_fab.tolerances import VIEW_ANGLE_STEP, VIEW_DP_STEP

__all__ = ["slider_grid", "view_advance", "homogeneous", "rotation_z", "view_tables"]

#: Decimals the slider values are rounded to, so that a grid value prints as its decimal (1.3, not 1.3000000000000003).
_GRID_DECIMALS = 12


def slider_grid(lo: float, hi: float, step: float) -> np.ndarray:
    """The values a slider steps through: ``lo … hi`` evenly, about ``step`` apart, both ends included."""
    n = max(1, int(round((hi - lo) / step)) + 1) if hi > lo else 1
    return np.round(np.linspace(lo, hi, n), _GRID_DECIMALS)


def view_advance(model: RobotModel, j: int) -> float:
    """The advance ``q`` (mm) segment ``j`` is shown at: as far out as its translation allows.

    A distal segment is shown at ``q ≥ 0``: retracted (``q < 0``) its bending direction is tied to
    the proximal's (``α_d = α_p``, docs/model.md §6), which per-segment tables cannot compose.
    """
    q = float(model.segments[j].translation[1])
    return q if j == 0 else max(q, 0.0)


def homogeneous(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """4×4 homogeneous transforms ``(…, 4, 4)`` of rotations ``(…, 3, 3)`` and translations ``(…, 3)``."""
    out = np.zeros(R.shape[:-2] + (4, 4))
    out[..., :3, :3] = R
    out[..., :3, 3] = p
    out[..., 3, 3] = 1.0
    return out


def rotation_z(angles) -> np.ndarray:
    """``R_z(angle)`` as 4×4 transforms ``(m, 4, 4)``."""
    a = np.asarray(angles, dtype=float)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = c, -s, s, c, 1.0
    return homogeneous(R, np.zeros(a.shape + (3,)))


def _segment_table(model: RobotModel, j: int, cells: Mapping[str, int]) -> dict:
    s = model.segments[j]
    q = view_advance(model, j)
    Dp = slider_grid(*s.stroke, VIEW_DP_STEP)
    thetaM = slider_grid(*s.rotation, VIEW_ANGLE_STEP)
    rows = np.zeros((len(Dp), model.n_inputs))
    rows[:, 3 * j + 1] = Dp
    _q, theta, alpha, L_b = segment_states(model, rows)[j]
    locked = saturate_rows(model, rows)[1][:, j]
    yields = yield_rows(model, rows)
    zero = np.zeros_like(theta)
    return {
        "name": s.name, "q": q, "L": s.L, "Dp": Dp, "thetaM": thetaM,
        "Dp_start": int(np.argmin(np.abs(Dp))), "thetaM_start": int(np.argmin(np.abs(thetaM))),
        "Q": homogeneous(*segment_transform(q, 0.0, 0.0, 0.0)),
        "Z": rotation_z(thetaM),
        "A": homogeneous(*segment_transform(zero, theta, alpha, L_b)),
        "cells": {which: homogeneous(*segment_transform(zero, theta / n, alpha, L_b / n)) for which, n in cells.items()},
        "N": dict(cells), "stretch": L_b / s.L,
        "locked": locked, "yields": None if yields is None else yields,
        "stroke": s.stroke, "rotation": s.rotation, "Dp_pull": s.Dp_pull, "Dp_push": s.Dp_push,
        "Dp_elastic": s.Dp_elastic,
    }


def view_tables(model: RobotModel, cells: Sequence[Mapping[str, int]]) -> dict:
    """What the report's 3D view draws and prints, per segment (module docstring).

    ``cells[j]``: the slit count ``N`` of each tube of segment ``j`` (``{"outer": N_o, "inner": N_i}``).
    Per segment: its name, ``q``, ``L``; the slider grids ``Dp`` (its stroke in steps of
    :data:`~catr_fab.tolerances.VIEW_DP_STEP`) and ``thetaM`` (its rotation range in steps of
    :data:`~catr_fab.tolerances.VIEW_ANGLE_STEP`) and the indices the sliders start at (nearest 0);
    ``Q`` (4×4), ``Z`` (per ``θ_M``), ``A`` and each tube's cell transform (per ``D_p``), the
    stretch ``L_b / L``, whether each ``D_p`` lies beyond a lock (``locked``) or beyond the elastic
    stroke (``yields``, ``None`` when it is not known), and the stroke, locks and elastic stroke
    the sliders are marked with.  ``start_tip``: ``x, y, z, nx, ny, nz`` of the tip (mm) at the
    sliders' start (``start_row``), from
    :func:`~catr_fab.kinematics.fk.forward`.
    """
    segments = [_segment_table(model, j, cells[j]) for j in range(len(model.segments))]
    row = []
    for t in segments:
        row += [t["q"], float(t["Dp"][t["Dp_start"]]), float(t["thetaM"][t["thetaM_start"]])]
    poses = forward(model, np.array(row))
    tip = np.concatenate([poses.positions[0], poses.directions[0]])
    return {"columns": list(model.columns), "limit": model.limit, "segments": segments,
            "start_row": row, "start_tip": [float(x) for x in tip],
            "angle_step_deg": math.degrees(VIEW_ANGLE_STEP), "Dp_step": VIEW_DP_STEP}
