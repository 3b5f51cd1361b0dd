r"""Arcs of a line/arc contour in the DXF bulge convention: one home for the maths (docs/model.md §4).

A contour is a closed (or open) polyline of vertices ``P_i`` with a **bulge** ``b_i`` per
segment: ``b = 0`` is the straight line to ``P_{i+1}``, otherwise ``b = tan(φ/4)`` with ``φ`` the
signed sweep of the circular arc to ``P_{i+1}`` (``φ > 0`` counter-clockwise).  For a chord of
length ``c`` the arc's radius is ``R = c / (2 sin(|φ|/2))``, its centre lies on the chord's
perpendicular bisector at ``(c/2) / tan(φ/2)`` to the left of ``P_i → P_{i+1}``, and its length
is ``R |φ| = c (φ/2) / sin(φ/2)``.  Flattened into chords of angle ``θ``, an arc leaves a
sagitta ``R (1 - cos(θ/2))``; the largest angle for a sagitta ``s`` is ``2 acos(1 - s/R)``.

The cut pattern, the laser sheet, the SVG writer, the B-rep's curves and the finite-element cell
all read their arcs through these functions, so they agree to the bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Arc", "arc", "sweep", "path_lengths", "sagitta", "sagitta_step"]


def sweep(bulge):
    """Signed sweep ``φ = 4 atan(b)`` (rad) of the arc with DXF bulge ``b`` (scalars or arrays)."""
    if isinstance(bulge, np.ndarray):
        return 4.0 * np.arctan(bulge)
    return 4.0 * math.atan(bulge)


@dataclass(frozen=True, slots=True)
class Arc:
    """A circular arc from ``A``: ``centre`` (2,) mm, ``radius`` mm, ``start`` = the polar angle
    of ``A`` about the centre (rad), ``sweep`` = signed sweep (rad, > 0 counter-clockwise)."""

    centre: np.ndarray
    radius: float
    start: float
    sweep: float


def arc(A: np.ndarray, B: np.ndarray, bulge: float) -> Arc:
    """The arc from ``A`` to ``B`` (each (2,) float, mm) with DXF ``bulge`` (non-zero)."""
    phi = 4.0 * math.atan(bulge)
    ch = B - A
    c = math.hypot(float(ch[0]), float(ch[1]))
    R = c / (2.0 * math.sin(abs(phi) / 2.0))
    left = np.array([-ch[1], ch[0]]) / c
    centre = (A + B) / 2.0 + left * (c / 2.0) / math.tan(phi / 2.0)
    start = math.atan2(float(A[1] - centre[1]), float(A[0] - centre[0]))
    return Arc(centre, R, start, phi)


def path_lengths(P: np.ndarray, Q: np.ndarray, bulges: np.ndarray) -> np.ndarray:
    """Length (mm) of every segment from ``P[j]`` to ``Q[j]`` with bulge ``bulges[j]``: the chord
    for a line, ``c (φ/2) / sin(φ/2)`` for an arc.  (m, 2), (m, 2), (m,) -> (m,)."""
    c = np.hypot(*(Q - P).T)
    phi = sweep(np.asarray(bulges, dtype=float))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(bulges == 0.0, c, c * (phi / 2.0) / np.sin(phi / 2.0))


def sagitta(radius: float, angle: float) -> float:
    """Largest gap (mm) between an arc of ``radius`` and a chord spanning ``angle`` rad of it,
    ``R (1 - cos(θ/2))``."""
    return radius * (1.0 - math.cos(angle / 2.0))


def sagitta_step(radius: float, chord: float) -> float:
    """Largest angle (rad) whose chord on ``radius`` deviates from the arc by ≤ ``chord`` (mm).

    ``2 acos(1 - chord / radius)``, capped at ``π/2`` (also when ``chord ≥ radius``).  Used for
    the slit arcs, the rotary programs' arcs and the tube's facets in :mod:`catr_fab.mesh.build`.
    """
    if chord >= radius:
        return math.pi / 2.0
    return min(math.pi / 2.0, 2.0 * math.acos(1.0 - chord / radius))
