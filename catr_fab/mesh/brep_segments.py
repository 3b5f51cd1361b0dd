"""The slit contour's segments in the parameters of the tube's cylinders (docs/step.md).

The contour of :func:`catr_fab.fabrication.pattern.slit_contour` (lines and arcs in the unrolled
``(u, v)`` plane, DXF bulges) mapped to ``(U, V) = (u / R_o, base + v)``, the parameters of the
cylinders of :mod:`catr_fab.mesh.brep`: a constant-``v`` line is a plateau, another line a helix,
an arc of radius ``r`` the ellipse of semi-axes ``r / R_o`` and ``r``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from catr_fab.fabrication import arcs

__all__ = ["ContourSegment", "contour_segments", "curve2d"]

_TWO_PI = 2.0 * math.pi
_PLATEAU_ABS = 1e-12  # mm: a contour line whose ends differ less in v is a plateau (round-off is ~1e-15)


@dataclass(frozen=True)
class ContourSegment:
    """One contour segment in the cylinders' parameters ``(U, V) = (φ - spine angle, z)``.

    kind : "plateau" (constant V), "line" (a helix) or "arc".  t0, t1 : its parameter range on
    its 2D curve (increasing along the contour).  sense : +1/-1, the U direction of a plateau.
    start : (U, V) of its first vertex.  data : what :func:`curve2d` needs.
    """

    kind: str
    t0: float
    t1: float
    sense: float
    start: tuple[float, float]
    data: tuple


def contour_segments(points: np.ndarray, bulges: np.ndarray, R_o: float, base: float) -> list[ContourSegment]:
    """The contour's segments (DXF bulge convention) mapped to ``U = u / R_o``, ``V = base + v``."""
    m = len(points)
    out = []
    for i in range(m):
        A, C = points[i], points[(i + 1) % m]
        b = float(bulges[i])
        UA, VA = float(A[0]) / R_o, float(A[1]) + base
        UB, VB = float(C[0]) / R_o, float(C[1]) + base
        if b == 0.0 and abs(VA - VB) <= _PLATEAU_ABS:
            # A plateau (constant v, up to the round-off of the offset construction).
            VA = VB = 0.5 * (VA + VB)
            sense = 1.0 if UB > UA else -1.0
            # Parameter = U (sense +1) or 2π - U (sense -1): the angle parameter of the 3D circle.
            t0, t1 = (UA, UB) if sense > 0 else (_TWO_PI - UA, _TWO_PI - UB)
            out.append(ContourSegment("plateau", t0, t1, sense, (UA, VA), (VA,)))
        elif b == 0.0:
            dU, dV = UB - UA, VB - VA
            L = math.hypot(dU, dV)
            out.append(ContourSegment("line", 0.0, L, 0.0, (UA, VA), (UA, VA, dU / L, dV / L)))
        else:
            a = arcs.arc(A, C, b)
            phi, r, centre, a0 = a.sweep, a.radius, a.centre, a.start
            sgn = 1.0 if phi > 0 else -1.0
            Cu, Cv = float(centre[0]) / R_o, float(centre[1]) + base
            # The circle (u, v) = R_o C + r (cos θ, sin θ) is the ellipse (U, V) = C + (r/R_o cos θ, r sin θ).
            if r / R_o >= r:          # major axis along U: t = sgn θ
                t0 = sgn * a0
                data = (Cu, Cv, (1.0, 0.0), (0.0, sgn), r / R_o, r)
            else:                     # major axis along V: θ = π/2 + sgn t
                t0 = sgn * (a0 - math.pi / 2.0)
                data = (Cu, Cv, (0.0, 1.0), (-sgn, 0.0), r, r / R_o)
            t0 %= _TWO_PI             # OCC normalises a periodic curve's range into [0, 2π) ...
            if t0 > _TWO_PI - 1e-12:  # ... and rounds 2π - 1e-14 to 0
                t0 = 0.0
            out.append(ContourSegment("arc", t0, t0 + abs(phi), 0.0, (UA, VA), data))
    return out


def curve2d(seg: ContourSegment):
    """The segment's exact curve in the cylinders' ``(U, V)`` parameters."""
    from OCP.Geom2d import Geom2d_Ellipse, Geom2d_Line
    from OCP.gp import gp_Ax22d, gp_Dir2d, gp_Pnt2d

    if seg.kind == "plateau":
        (V,) = seg.data
        if seg.sense > 0:
            return Geom2d_Line(gp_Pnt2d(0.0, V), gp_Dir2d(1.0, 0.0))
        return Geom2d_Line(gp_Pnt2d(_TWO_PI, V), gp_Dir2d(-1.0, 0.0))
    if seg.kind == "line":
        UA, VA, du, dv = seg.data
        return Geom2d_Line(gp_Pnt2d(UA, VA), gp_Dir2d(du, dv))
    Cu, Cv, X, Y, major, minor = seg.data
    return Geom2d_Ellipse(gp_Ax22d(gp_Pnt2d(Cu, Cv), gp_Dir2d(*X), gp_Dir2d(*Y)), major, minor)
