r"""The section a faceted tube mesh approximates, measured from the mesh (docs/model.md §4.5).

A triangle mesh of a tube cannot have the smooth integrals of docs/model.md §2: its circles are
polygons.  At the shipped 1 µm chord a 0.4 mm radius loses ≈ ``(4/3)·chord/R`` ≈ 3e-3 of the
annulus area, fifteen times the inspection's 2e-4 bar, so comparing a shipped mesh with the
smooth integrals fails a correct mesh.  Loosening the bar to the chord would let a radius
0.1 % off pass.  Instead the reference is **the design's own section with each arc replaced by
the chords the mesh actually has**: only the corner *angles* are read from the mesh (how
finely it is faceted, and where); the radii, the spine angle and its centre, the slit region
and the length are the design's.  A mesh that is the design faceted at those angles matches
to rounding; a wrong radius, wall, spine or slit count still shows at full size.

Corners
-------
A planar slice of a tube mesh is a ring of points, some at facet corners (where a facet edge
along the axis crosses the plane) and some on the chord between two corners (where a
diagonal edge crosses it).  :func:`ring_corners` keeps the points where the ring turns by
more than :data:`~catr_fab.tolerances.FACET_CORNER_TURN` (a facet corner turns by its angular
step, ≥ 1e-3 rad for any mesh coarser than a million segments per turn; a point on a chord
turns by rounding, ≈ 1e-12).  Their polar angles are the facet angles.

Reference integrals
-------------------
* Annulus: the polygons through ``(R_o, φ_j)`` (outer ring's corners) and ``(R_i, ψ_j)``
  (inner ring's), moments by Green's theorem.
* Spine: the design's spine ``c ± β/2`` (``c`` = 0 outer, π inner) at ``R_o`` and ``R_i``, with
  the mesh's corners strictly inside that range as the only other vertices.  Its centroid's
  polar angle is compared too, so a spine on the wrong side (a mirrored mesh) fails even
  though it has the same moments.
* Volume: radial cuts map the unrolled plate onto the faceted cylinders column by column
  (between two neighbouring corner angles ``Δφ`` apart the outer chord is ``2 R_o sin(Δφ/2)``,
  the inner ``2 R_i sin(Δφ/2)``, the distance between them ``(R_o - R_i) cos(Δφ/2)``), and the
  material behind a plate area ``dA`` of that column is ``(R_o² - R_i²) sin(Δφ)/(2 R_o Δφ) dA``
  (the trapezoid's area per unit ``u``, the same at every ``u`` of the column).  So

      V = length · ½ (R_o² - R_i²) Σ_j sin Δφ_j  -  N Σ_j A_j (R_o² - R_i²) sin(Δφ_j) / (2 R_o Δφ_j),

  ``A_j`` = the part of one slit region inside column ``j``.  It tends to the smooth volume of
  docs/model.md §2 as ``Δφ → 0``.  The slit region's own arcs are flattened at the chord the
  mesh shows on the cylinder, ``R_o (1 - cos(Δφ_max/2))``, as :mod:`catr_fab.mesh.build` does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from catr_fab import tolerances
from catr_fab.errors import GeometryError
from catr_fab.fabrication import arcs

__all__ = [
    "Facets",
    "ring_corners",
    "facets_of_ring",
    "faceted_annulus",
    "faceted_spine",
    "faceted_volume",
    "wrap_angle",
]

TWO_PI = 2.0 * math.pi


def wrap_angle(a):
    """Angle(s) in ``[-π, π)``, rad."""
    return np.mod(np.asarray(a, dtype=float) + math.pi, TWO_PI) - math.pi


def ring_corners(ring: np.ndarray, turn: float = tolerances.FACET_CORNER_TURN) -> np.ndarray:
    """The points of a closed ring where it turns by more than ``turn`` rad (its corners).

    ring : (k, 2) float, mm, closed implicitly.  Repeated points are dropped first.  Returns
    (m, 2) float in the ring's order (a ring with fewer than three corners is returned whole).
    """
    P = np.asarray(ring, dtype=float)
    keep = np.any(P != np.roll(P, 1, axis=0), axis=1)
    P = P[keep]
    if len(P) < 3:
        return P
    a = P - np.roll(P, 1, axis=0)          # incoming edge
    b = np.roll(P, -1, axis=0) - P         # outgoing edge
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = np.einsum("ij,ij->i", a, b)
    corners = P[np.abs(np.arctan2(cross, dot)) > turn]
    return corners if len(corners) >= 3 else P


@dataclass(frozen=True)
class Facets:
    """The facet angles of a tube mesh, measured on one slice through uncut material.

    outer, inner : sorted polar angles (rad, in ``[0, 2π)``, relative to the design's spine
    centre) of the corners of the outer and inner ring.  ``steps`` are the outer ring's angular
    steps, ``chord`` the largest sagitta they leave on ``R_o`` (mm).
    """

    outer: np.ndarray
    inner: np.ndarray
    R_o: float

    @property
    def steps(self) -> np.ndarray:
        a = self.outer
        return np.diff(np.r_[a, a[0] + TWO_PI])

    @property
    def segments_per_turn(self) -> int:
        return int(len(self.outer))

    @property
    def chord(self) -> float:
        return float(arcs.sagitta(self.R_o, float(self.steps.max())))

    def summary(self) -> dict:
        s = self.steps
        return {"segments_per_turn": self.segments_per_turn, "inner_segments_per_turn": int(len(self.inner)),
                "angular_step_max": float(s.max()), "angular_step_min": float(s.min()), "chord": self.chord}


def facets_of_ring(rings, R_o: float, R_i: float, centre: float) -> Facets:
    """Facet angles from the rings of a slice through an uncut part of the tube.

    rings : the slice's rings (:func:`catr_fab.mesh.inspection.section_rings`); each corner is given
    to the outer or inner circle by its radius (nearer ``R_o`` or ``R_i``).  centre : rad — the
    design's spine centre, so the angles are measured from it.
    """
    pts = np.concatenate([ring_corners(r) for r in rings]) if rings else np.zeros((0, 2))
    r = np.hypot(pts[:, 0], pts[:, 1])
    phi = np.mod(np.arctan2(pts[:, 1], pts[:, 0]) - centre, TWO_PI)
    mid = (R_o + R_i) / 2.0
    outer, inner = np.unique(phi[r > mid]), np.unique(phi[r <= mid])
    if len(outer) < 3 or len(inner) < 3:
        raise GeometryError(f"the slice has {len(outer)} outer and {len(inner)} inner facet corners: "
                            f"not a tube of radii {R_o:g}/{R_i:g} mm")
    return Facets(outer=outer, inner=inner, R_o=float(R_o))


def _circle(R: float, phi: np.ndarray, centre: float) -> np.ndarray:
    a = np.asarray(phi, dtype=float) + centre
    return np.column_stack([R * np.cos(a), R * np.sin(a)])


def faceted_annulus(R_o: float, R_i: float, facets: Facets, centre: float) -> list:
    """Rings of the faceted annulus: outer counter-clockwise, inner clockwise (mm)."""
    return [_circle(R_o, facets.outer, centre), _circle(R_i, facets.inner[::-1], centre)]


def faceted_spine(R_o: float, R_i: float, beta: float, facets: Facets, centre: float) -> np.ndarray:
    """Ring (counter-clockwise, mm) of the design's spine ``centre ± β/2`` with the mesh's corners.

    Corners within 1e-9 rad of a spine edge are the edge itself.
    """
    h = beta / 2.0
    eps = 1e-9

    def inside(angles):
        rel = wrap_angle(angles)
        return np.sort(rel[(rel > -h + eps) & (rel < h - eps)])

    o = np.r_[-h, inside(facets.outer), h]
    i = np.r_[-h, inside(facets.inner), h]
    return np.concatenate([_circle(R_o, o, centre), _circle(R_i, i[::-1], centre)])


def faceted_volume(R_o: float, R_i: float, length: float, N: int, region, facets: Facets) -> float:
    """Volume (mm³) of the tube faceted at ``facets`` (the module's formula).

    region : shapely Polygon of one slit region in pattern coordinates ``(u, v)`` (``u`` arc
    length on the outer surface from the spine centre, docs/model.md §4), already flattened at
    :attr:`Facets.chord`.  Columns are the outer corners' angles times ``R_o``.
    """
    from shapely import box

    a2 = R_o**2 - R_i**2
    phi = facets.outer
    d = facets.steps
    annulus = 0.5 * a2 * float(np.sum(np.sin(d)))
    cuts = 0.0
    if N == 0 or region.is_empty:
        return annulus * length
    _, v0, _, v1 = region.bounds
    for p, dp in zip(phi, d):
        for shift in (0.0, -TWO_PI):        # a column across the seam is seen from both sides
            lo, hi = (p + shift) * R_o, (p + shift + dp) * R_o
            piece = region.intersection(box(lo, v0 - 1.0, hi, v1 + 1.0)).area
            if piece > 0:
                cuts += piece * a2 * math.sin(dp) / (2.0 * R_o * dp)
    return annulus * length - N * cuts
