"""Exact B-rep solids of the cut tubes, built face by face with OCP (docs/step.md; docs/model.md §1, §4).

What the solid is made of
-------------------------
A tube of outer radius ``R_o``, inner radius ``R_i`` and length ``H`` (base + pattern + tip) with
``N`` congruent through-slits.  Slit ``k`` is the closed contour of
:func:`catr_fab.fabrication.pattern.slit_contour` (lines and circular arcs in the unrolled
``(u, v)`` plane, docs/model.md §4.1) moved by ``k`` pitches; it is drawn on the cylinder at
``φ = u / R_o`` (measured from the tube's own spine centre, which sits at ``φ = 0`` (+x) on the
outer tube and ``φ = π`` (-x) on the inner one, docs/model.md §1) and ``z = base_length + v``, and
cut radially through the wall.  Every face is built directly (no boolean):

* **Outer and inner cylinders** — ``Geom_CylindricalSurface`` of radius ``R_o`` / ``R_i`` whose
  parameters are ``(φ - spine angle, z)``.  Every slit edge has its exact definition there as a
  2D curve: a contour line is a ``Geom2d_Line`` in ``(φ, z)`` (a helix on the cylinder, a circle
  for the plateaus at constant ``v``), a contour arc of radius ``r`` is the ellipse of semi-axes
  ``r / R_o`` (in ``φ``) and ``r`` (in ``z``), a ``Geom2d_Ellipse``.  The 3D curve of a helix or an
  arc is a B-spline fitted to that pcurve (``BRepLib.BuildCurves3d_s``, one span, deviation ≤
  :data:`CURVE_TOL`); a plateau's 3D curve is an exact ``Geom_Circle``.  Each cylinder is split
  into coaxial bands by full circles at ``z = base + k pitch`` (between two slits), one slit per
  band: checking (and writing) a face costs more than linearly in its holes (``BRepCheck``
  0.09 s for one face with 15 holes, 1.3 s with 60, measured).  The seam of every band lies on
  the spine centreline, where nothing is cut.
* **Slit walls** — one face per contour segment, the segment swept radially from ``R_i`` to ``R_o``
  (cuts are normal to the surface).  A plateau's wall is an exact ``Geom_Plane`` (``z`` constant)
  bounded by two circle arcs and two radial lines.  A flank's wall (a helicoid strip) and an arc's
  wall have no analytic type: each is a degree-(p, 1) ``Geom_BSplineSurface`` whose ``v``
  parameter is the radius, with the outer 3D B-spline as its ``r = R_o`` row and the same poles
  scaled by ``R_i / R_o`` towards the axis as its ``r = R_i`` row.  Scaling ``x, y`` is an affine
  map, so the surface is *exactly* the radial sweep of the outer curve; it departs from the
  designed wall only by the fitted curve's :data:`CURVE_TOL`.  One face per segment (rather than
  one per tangent-continuous run, tried) keeps every face one span and every edge one conic,
  which ``BRepGProp``'s fixed-order Gauss rule integrates to round-off.
* **End faces** — two exact planar annuli at ``z = 0`` and ``z = H``.

**Cells** (docs/step.md).  Cell ``k`` is slit ``k``'s walls with the outer and inner band around
it.  The first cell (from ``z = 0``) and the last (to ``z = H``) are faces of their own; every
cell between is *one* middle template (the band ``base .. base + pitch`` with slit 0's walls)
placed ``k`` pitches up by a ``TopLoc_Location``, OCC's way of using one face at several places
(the circle between two cells is the template's bottom and, one pitch up, its top).  So a tube
of ``N`` slits holds a few distinct faces per contour segment, not ``N``: building takes
milliseconds, and the checks analyse each distinct face once (every placement is the same face
moved rigidly) while the shell is checked closed and oriented with every face at every place.
No boolean, no sewing.  The faces are assembled with ``BRep_Builder`` into one closed shell and
one solid; every edge carries its 3D curve and one pcurve per face, all with the same parameter,
and the shell is consistently oriented (outward normals), which
:func:`catr_fab.mesh.brep_check.check_solid` verifies with ``BRepCheck``.

Frame: the tube frame of docs/model.md §1.4 (axis ``z``, base end at ``z = 0``), mm.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from catr_fab.errors import GeometryError
from catr_fab.mesh.brep_segments import ContourSegment, contour_segments, curve2d
from catr_fab.tolerances import GEOMETRY_ABS

__all__ = [
    "CURVE_TOL",
    "EDGE_TOL",
    "TubeSolid",
    "analytic_volume",
    "build_tube_solid",
    "preload",
    "robot_solids",
    "tube_solid",
]

#: Largest deviation (mm) of a fitted 3D B-spline (helix, arc) from its exact pcurve on the
#: cylinder: 1e-9 mm, a hundredth of OCC's confusion tolerance.  Measured on the paper design:
#: 6-7 poles per flank, 10-13 per arc, and B-rep volumes within 8e-13 of the closed form; 1e-7
#: would save only 7 % of the file.
CURVE_TOL = 1e-9

#: Tolerance (mm) given to every vertex, edge and face: OCC's ``Precision::Confusion`` (1e-7 mm),
#: the default of every kernel that reads the file; far above CURVE_TOL and far below any feature.
EDGE_TOL = 1e-7

_TWO_PI = 2.0 * math.pi
_MAX_DEGREE = 14      # B-spline degree allowed to a segment fit: one span per segment at CURVE_TOL
_MAX_SEGMENTS = 30


@dataclass(frozen=True)
class TubeSolid:
    """The exact solid of one cut tube (mm).

    shape : ``TopoDS_Solid``.  name : ``<segment>-<tube>``.  R_o, R_i, length : mm.  N : slits.
    spine_angle : rad, polar angle of the spine centre.  region_area : mm², the area of one slit
    region in ``(u, v)`` (:func:`catr_fab.fabrication.pattern.region_area`).  cells : the cell
    run of :func:`build_tube_solid` (``cells=True``), for the STEP writer.
    """

    shape: object
    name: str
    R_o: float
    R_i: float
    length: float
    N: int
    spine_angle: float
    region_area: float
    cells: tuple[int, int, int] | None = None

    @property
    def volume_analytic(self) -> float:
        return analytic_volume(self.R_o, self.R_i, self.length, self.N, self.region_area)


def analytic_volume(R_o: float, R_i: float, length: float, N: int, region_area: float) -> float:
    """Volume of a tube with ``N`` radial through-slits, mm³ (docs/model.md §2, §4.1).

    ``π (R_o² - R_i²) H - N (A / R_o) (R_o² - R_i²) / 2``: a region of area ``A`` in ``(u, v)``
    with ``u = R_o φ`` covers ``A / R_o`` in ``(φ, z)``, and cut radially it removes
    ``∫∫∫ r dr dφ dz = (A / R_o)(R_o² - R_i²) / 2`` (the same closed form as the mesh inspection's).

    Examples
    --------
    >>> round(analytic_volume(1.0, 0.5, 2.0, 0, 0.0) / math.pi, 12)
    1.5
    """
    a = R_o * R_o - R_i * R_i
    return math.pi * a * length - N * region_area / R_o * a / 2.0


# ------------------------------------------------------------------------------ the builder


class _Builder:
    """Builds one tube's solid (see the module docstring); one instance per solid."""

    def __init__(self, R_o, R_i, length, base, points, bulges, pitch, N, spine_angle):
        from OCP.BRep import BRep_Builder
        from OCP.Geom import Geom_CylindricalSurface
        from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
        from OCP.TopAbs import TopAbs_FORWARD, TopAbs_REVERSED
        from OCP.TopLoc import TopLoc_Location
        from OCP.TopoDS import TopoDS_Edge, TopoDS_Face, TopoDS_Vertex, TopoDS_Wire

        # The helpers below run tens of thousands of times: their classes are looked up once.
        self._k = (gp_Pnt, TopoDS_Vertex, TopoDS_Edge, TopoDS_Wire, TopoDS_Face, TopAbs_FORWARD, TopAbs_REVERSED)
        self.B = BRep_Builder()
        self.loc = TopLoc_Location()
        shift = gp_Trsf()
        shift.SetTranslation(gp_Vec(0.0, 0.0, pitch))
        #: One pitch along the axis; cell k is placed by its k-th power (locations compose exactly).
        self.step = TopLoc_Location(shift)
        self.R_o, self.R_i, self.H, self.base = R_o, R_i, length, base
        self.pitch, self.N, self.sa = pitch, N, spine_angle
        self.xs = gp_Dir(math.cos(spine_angle), math.sin(spine_angle), 0.0)
        ax3 = gp_Ax3(gp_Pnt(0.0, 0.0, 0.0), gp_Dir(0.0, 0.0, 1.0), self.xs)
        self.S_o = Geom_CylindricalSurface(ax3, R_o)
        self.S_i = Geom_CylindricalSurface(ax3, R_i)
        self.segs = contour_segments(points, bulges, R_o, base) if N > 0 else []
        self.cell_run = None

    # -- small topology helpers
    def vertex(self, x, y, z):
        gp_Pnt, TopoDS_Vertex = self._k[:2]
        v = TopoDS_Vertex()
        self.B.MakeVertex(v, gp_Pnt(x, y, z), EDGE_TOL)
        return v

    def edge(self, curve3d, t0, t1, v0, v1, pcurves, located=()):
        """An edge on ``curve3d`` over ``[t0, t1]`` with ``(pcurve, surface)`` pairs (same parameter).

        A pair of three, ``(pcurve, pcurve, surface)``, is a seam.  ``located``: more
        ``(pcurve, surface, location)`` triples, the edge's curve on a surface placed at
        ``location`` relative to the edge (a circle between two cells, seen from the cell below).
        """
        TopoDS_Edge, TopAbs_FORWARD, TopAbs_REVERSED = self._k[2], self._k[5], self._k[6]
        B = self.B
        e = TopoDS_Edge()
        B.MakeEdge(e, curve3d, EDGE_TOL)
        for pc in pcurves:
            if len(pc) == 3:        # a seam: two pcurves on one closed surface
                B.UpdateEdge(e, pc[0], pc[1], pc[2], self.loc, EDGE_TOL)
            else:
                B.UpdateEdge(e, pc[0], pc[1], self.loc, EDGE_TOL)
        for pc, surface, where in located:
            B.UpdateEdge(e, pc, surface, where, EDGE_TOL)
        B.Range(e, t0, t1)
        B.Add(e, v0.Oriented(TopAbs_FORWARD))
        B.Add(e, v1.Oriented(TopAbs_REVERSED))
        return e

    def wire(self, edges):
        w = self._k[3]()
        self.B.MakeWire(w)
        for e in edges:
            self.B.Add(w, e)
        w.Closed(True)
        return w

    def face(self, surface, wires, reverse=False):
        f = self._k[4]()
        self.B.MakeFace(f, surface, EDGE_TOL)
        for w in wires:
            self.B.Add(f, w)
        return f.Reversed() if reverse else f

    def at(self, k: int):
        """The location of cell ``k``: the pitch translation to the power ``k`` (identity for 0)."""
        return self.step.Powered(k) if k else self.loc

    # -- slit 0's geometry, reused (translated) by every slit
    def _template(self, seg: ContourSegment) -> dict:
        """Slit 0's curves and wall for one contour segment.

        A plateau has exact geometry: circle arcs on both cylinders and a plane at ``z``
        constant.  A helix or an arc: its exact pcurve (:func:`catr_fab.mesh.brep_segments.curve2d`), the outer 3D B-spline
        fitted to it on the outer cylinder (one span), the wall as that curve swept radially (its
        poles scaled by ``R_i / R_o`` form the inner row) and the inner 3D curve as the wall's
        inner row.  Faces of one span and edges of one conic keep ``BRepGProp``'s fixed-order
        Gauss integration exact to round-off; multi-span faces and multi-piece edges (tried: one
        face per tangent-continuous run) put its volume off by up to 10 % (measured).
        """
        from OCP.BRep import BRep_Tool
        from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
        from OCP.BRepLib import BRepLib
        from OCP.Geom import Geom_BSplineSurface, Geom_Circle, Geom_Plane
        from OCP.Geom2d import Geom2d_Circle, Geom2d_Line
        from OCP.GeomAbs import GeomAbs_C1
        from OCP.gp import gp_Ax2, gp_Ax3, gp_Ax22d, gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d
        from OCP.OCP.collections import (
            Array1_double,
            Array1_int,
            Array2_double,
            Array2_gp_Pnt,
        )

        first = seg
        if seg.kind == "plateau":
            (V,) = first.data
            s = first.sense
            # Axis -z runs the angle parameter backwards: 2π - θ = U (see catr_fab.mesh.brep_segments).
            axis = gp_Dir(0.0, 0.0, s)
            c_o, c_i = (Geom_Circle(gp_Ax2(gp_Pnt(0.0, 0.0, V), axis, self.xs), R) for R in (self.R_o, self.R_i))
            U0, U1 = first.start[0], (_TWO_PI - first.t1 if s < 0 else first.t1)
            # Plane frame (x', y') = (r cos U, r sin U); the circles run with the contour.
            ax = gp_Ax22d(gp_Pnt2d(0.0, 0.0), gp_Dir2d(1.0, 0.0), gp_Dir2d(0.0, s))
            return {"c2d": curve2d(first), "t0": first.t0, "t1": first.t1, "outer": c_o, "inner": c_i,
                    "wall": Geom_Plane(gp_Ax3(gp_Pnt(0.0, 0.0, V), gp_Dir(0.0, 0.0, 1.0), self.xs)),
                    "on_wall": (Geom2d_Circle(ax, self.R_i), Geom2d_Circle(ax, self.R_o),
                                Geom2d_Line(gp_Pnt2d(0.0, 0.0), gp_Dir2d(math.cos(U0), math.sin(U0))),
                                Geom2d_Line(gp_Pnt2d(0.0, 0.0), gp_Dir2d(math.cos(U1), math.sin(U1)))),
                    "face_forward": s > 0}
        c2d = curve2d(seg)
        k0, k1 = seg.t0, seg.t1
        e = BRepBuilderAPI_MakeEdge(c2d, self.S_o, k0, k1).Edge()
        if not BRepLib.BuildCurves3d_s(e, CURVE_TOL, GeomAbs_C1, _MAX_DEGREE, _MAX_SEGMENTS):
            raise GeometryError(f"could not fit a slit edge's 3D curve within {CURVE_TOL:g} mm")
        c = BRep_Tool.Curve_s(e, 0.0, 0.0)
        if abs(c.FirstParameter() - k0) > 1e-12 or abs(c.LastParameter() - k1) > 1e-12:
            raise GeometryError("fitted slit curve does not keep its pcurve's parameter range")
        lam = self.R_i / self.R_o
        n, nk, rational = c.NbPoles(), c.NbKnots(), c.IsRational()
        poles = Array2_gp_Pnt(1, n, 1, 2)
        weights = Array2_double(1, n, 1, 2) if rational else None
        for i in range(1, n + 1):
            p = c.Pole(i)
            poles.SetValue(i, 1, gp_Pnt(p.X() * lam, p.Y() * lam, p.Z()))
            poles.SetValue(i, 2, p)
            if rational:
                weights.SetValue(i, 1, c.Weight(i))
                weights.SetValue(i, 2, c.Weight(i))
        uk, um = Array1_double(1, nk), Array1_int(1, nk)
        for i in range(1, nk + 1):
            uk.SetValue(i, c.Knot(i))
            um.SetValue(i, c.Multiplicity(i))
        vk, vm = Array1_double(1, 2), Array1_int(1, 2)
        vk.SetValue(1, self.R_i)
        vk.SetValue(2, self.R_o)
        vm.SetValue(1, 2)
        vm.SetValue(2, 2)
        if rational:
            wall = Geom_BSplineSurface(poles, weights, uk, vk, um, vm, c.Degree(), 1)
        else:
            wall = Geom_BSplineSurface(poles, uk, vk, um, vm, c.Degree(), 1)
        return {"c2d": c2d, "t0": k0, "t1": k1, "outer": c, "inner": wall.VIso(self.R_i), "wall": wall,
                "on_wall": (Geom2d_Line(gp_Pnt2d(0.0, self.R_i), gp_Dir2d(1.0, 0.0)),
                            Geom2d_Line(gp_Pnt2d(0.0, self.R_o), gp_Dir2d(1.0, 0.0)),
                            Geom2d_Line(gp_Pnt2d(k0, 0.0), gp_Dir2d(0.0, 1.0)),
                            Geom2d_Line(gp_Pnt2d(k1, 0.0), gp_Dir2d(0.0, 1.0))),
                "face_forward": None}

    def slit(self):
        """Slit 0's wall faces and its hole wires ``(outer, inner)``; every slit is a placed copy.

        Per segment ``j``: an edge on each cylinder (outer ``E_o``, inner ``E_i``), a radial edge
        at its first vertex, and a wall face bounded by [E_i, radial(j+1), E_o reversed,
        radial(j) reversed] in its parameters (the contour runs counter-clockwise in ``(u, v)``).
        """
        from OCP.Geom import Geom_Line
        from OCP.gp import gp_Dir, gp_Pnt

        tpl = [self._template(seg) for seg in self.segs]
        m = len(self.segs)
        R_o, R_i = self.R_o, self.R_i
        starts = [seg.start for seg in self.segs]
        cs = [(math.cos(U + self.sa), math.sin(U + self.sa)) for U, _ in starts]
        walls = [t["wall"] for t in tpl]
        vo = [self.vertex(R_o * c, R_o * s, V) for (c, s), (_, V) in zip(cs, starts)]
        vi = [self.vertex(R_i * c, R_i * s, V) for (c, s), (_, V) in zip(cs, starts)]
        radial = []
        for j in range(m):
            line = Geom_Line(gp_Pnt(0.0, 0.0, starts[j][1]), gp_Dir(cs[j][0], cs[j][1], 0.0))
            jm = (j - 1) % m
            radial.append(self.edge(line, R_i, R_o, vi[j], vo[j],
                                    [(tpl[j]["on_wall"][2], walls[j]), (tpl[jm]["on_wall"][3], walls[jm])]))
        outer, inner, faces = [], [], []
        for j, t in enumerate(tpl):
            jn = (j + 1) % m
            eo = self.edge(t["outer"], t["t0"], t["t1"], vo[j], vo[jn], [(t["c2d"], self.S_o), (t["on_wall"][1], walls[j])])
            ei = self.edge(t["inner"], t["t0"], t["t1"], vi[j], vi[jn], [(t["c2d"], self.S_i), (t["on_wall"][0], walls[j])])
            outer.append(eo)
            inner.append(ei)
            w = [ei, radial[jn], eo.Reversed(), radial[j].Reversed()]
            if t["face_forward"]:
                # A plane of normal +z under the hole: the wire reversed, the face as it is.
                faces.append(self.face(walls[j], [self.wire([x.Reversed() for x in w[::-1]])]))
            else:
                # Natural normal (contour tangent × radial, or +z over the hole) points into
                # the material: the face is reversed.
                faces.append(self.face(walls[j], [self.wire(w)], reverse=True))
        hole = (self.wire([e.Reversed() for e in outer[::-1]]), self.wire([e.Reversed() for e in inner[::-1]]))
        return faces, hole

    def cells(self, walls, hole):
        """Every face of the tube, cell by cell (see the module docstring), and the two end annuli.

        Cell ``k`` holds slit ``k``'s walls and the outer and inner bands around it, bounded by
        the circles at ``z_k = base + k pitch`` (``z_0 = 0``, ``z_N = H``).  The first and the
        last cell are faces of their own (they reach the ends); every cell between is the middle
        template (``z = base .. base + pitch``, slit 0's hole) placed at ``k`` pitches.  The
        circle at ``base`` is the template's bottom and, placed one pitch up, its top and the
        first cell's top; it carries its pcurve on the cylinder seen from one pitch below.
        """
        from OCP.Geom import Geom_Plane
        from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt

        N = self.N
        Z = gp_Dir(0.0, 0.0, 1.0)
        # The last cell is built at slit 0 and placed at N - 1 pitches: its top is z_t there.
        z_top = self.H - (N - 1) * self.pitch if N >= 2 else self.H
        planes = (Geom_Plane(gp_Ax3(gp_Pnt(0.0, 0.0, 0.0), Z, self.xs)),
                  Geom_Plane(gp_Ax3(gp_Pnt(0.0, 0.0, z_top), Z, self.xs)))
        bands = {"first": [], "middle": [], "last": []}
        ends = ([], [])
        for R, S, side, reverse in ((self.R_o, self.S_o, 0, False), (self.R_i, self.S_i, 1, True)):
            made, c0, ct = self._bands(R, S, None if hole is None else hole[side], reverse, planes, z_top)
            for kind, face in made.items():
                bands[kind].append(face)
            ends[0].append(c0)
            ends[1].append(ct)
        # Annuli: outer circle counter-clockwise about +z, inner clockwise; the bottom faces -z.
        annuli = [self.face(planes[i], [self.wire([ends[i][0]]), self.wire([ends[i][1].Reversed()])], reverse=i == 0)
                  for i in (0, 1)]
        faces = []
        if N == 0:
            return [*bands["first"], *annuli]
        faces += walls + bands["first"]
        # Faces first + j size ... are the middle template placed j + 1 pitches up (the writer's
        # replay, catr_fab.io.step.brep_block).
        self.cell_run = (len(faces), len(walls) + 2, max(0, N - 2))
        for k in range(1, N - 1):
            where = self.at(k)
            faces += [f.Located(where) for f in walls + bands["middle"]]
        if N == 1:
            return faces + annuli
        where = self.at(N - 1)
        faces += [f.Located(where) for f in walls + bands["last"]]
        return [*faces, annuli[0], annuli[1].Located(where)]

    def _bands(self, R, S, hole, reverse, planes, z_top):
        """One cylinder's band faces ``{"first", "middle", "last"}`` (see :meth:`cells`; only
        "first" when ``N <= 1``), its circle at ``z = 0`` and its top circle."""
        from OCP.Geom import Geom_Circle, Geom_Line
        from OCP.Geom2d import Geom2d_Circle, Geom2d_Line
        from OCP.gp import gp_Ax2, gp_Ax22d, gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d

        H, N, base, pitch = self.H, self.N, self.base, self.pitch
        Z = gp_Dir(0.0, 0.0, 1.0)
        ring = gp_Ax22d(gp_Pnt2d(0.0, 0.0), gp_Dir2d(1.0, 0.0), gp_Dir2d(0.0, 1.0))
        px, py = R * self.xs.X(), R * self.xs.Y()
        holes = [] if hole is None else [hole]

        def circle(z, v, pcs, located=()):
            return self.edge(Geom_Circle(gp_Ax2(gp_Pnt(0.0, 0.0, z), Z, self.xs), R), 0.0, _TWO_PI, v, v,
                             [(Geom2d_Line(gp_Pnt2d(0.0, z), gp_Dir2d(1.0, 0.0)), S), *pcs], located)

        def seam(z0, z1, v0, v1):
            return self.edge(Geom_Line(gp_Pnt(px, py, 0.0), Z), z0, z1, v0, v1,
                             [(Geom2d_Line(gp_Pnt2d(_TWO_PI, 0.0), gp_Dir2d(0.0, 1.0)),
                               Geom2d_Line(gp_Pnt2d(0.0, 0.0), gp_Dir2d(0.0, 1.0)), S)])

        def band(bottom, top, s):
            # The inner wall's material lies outside its cylinder: the face is reversed.
            return self.face(S, [self.wire([bottom, s, top.Reversed(), s.Reversed()]), *holes], reverse=reverse)

        v0 = self.vertex(px, py, 0.0)
        c0 = circle(0.0, v0, [(Geom2d_Circle(ring, R), planes[0])])
        if N <= 1:
            vt = self.vertex(px, py, H)
            ct = circle(H, vt, [(Geom2d_Circle(ring, R), planes[1])])
            return {"first": band(c0, ct, seam(0.0, H, v0, vt))}, c0, ct
        vb = self.vertex(px, py, base)
        # Seen from one pitch below (the first cell's and the middle template's top), the
        # cylinder's parameter at this circle is base + pitch.
        cb = circle(base, vb, [], [(Geom2d_Line(gp_Pnt2d(0.0, base + pitch), gp_Dir2d(1.0, 0.0)), S,
                                    self.step.Inverted())])
        cb_up, vb_up = cb.Located(self.step), vb.Located(self.step)
        vt = self.vertex(px, py, z_top)
        ct = circle(z_top, vt, [(Geom2d_Circle(ring, R), planes[1])])
        return {"first": band(c0, cb_up, seam(0.0, base + pitch, v0, vb_up)),
                "middle": band(cb, cb_up, seam(base, base + pitch, vb, vb_up)),
                "last": band(cb, ct, seam(base, z_top, vb, vt))}, c0, ct

    def solid(self):
        from OCP.TopoDS import TopoDS_Shell, TopoDS_Solid

        walls, hole = self.slit() if self.N > 0 else ([], None)
        shell = TopoDS_Shell()
        self.B.MakeShell(shell)
        for f in self.cells(walls, hole):
            self.B.Add(shell, f)
        shell.Closed(True)
        solid = TopoDS_Solid()
        self.B.MakeSolid(solid)
        self.B.Add(solid, shell)
        return solid


def build_tube_solid(R_o: float, R_i: float, length: float, pattern_start: float, contour, pitch: float,
                     N: int, *, spine_angle: float = 0.0, cells: bool = False):
    """Exact B-rep solid (``TopoDS_Solid``) of a tube with ``N`` congruent radial through-slits.

    Parameters
    ----------
    R_o, R_i : float, mm — outer and inner radius, ``0 < R_i < R_o``.
    length : float, mm — whole tube length ``H``.
    pattern_start : float, mm — ``z`` of the pattern start (the base length).
    contour : :class:`catr_fab.fabrication.pattern.Contour` — slit 0 in ``(u, v)`` (mm, lines and
        arcs); slit ``k`` is it moved by ``k · pitch`` in ``v``.  It must lie strictly inside
        ``0 < u < 2π R_o`` and ``0 < v < pitch``.
    pitch : float, mm.  N : int, number of slits.
    spine_angle : float, rad — polar angle of ``u = 0`` (0 outer, π inner; docs/model.md §1).
    cells : bool — also return the cell run ``(first face, faces per cell, cells)`` or ``None``:
        the shell's faces ``first + j·size ..`` are the middle template placed ``j + 1`` pitches
        up (see the module docstring), which :func:`catr_fab.io.step.brep_block` replays.

    Raises
    ------
    GeometryError
        Bad radii, a contour outside its pitch cell or off the seam, or a pattern longer than the tube.
    """
    if not (0.0 < R_i < R_o):
        raise GeometryError(f"radii R_o = {R_o!r}, R_i = {R_i!r} mm: need 0 < R_i < R_o")
    if not (isinstance(N, (int, np.integer)) and N >= 0):
        raise GeometryError(f"N = {N!r}: must be a non-negative integer")
    P = np.asarray(contour.points, dtype=float) if N > 0 else np.zeros((0, 2))
    if N > 0:
        from catr_fab.fabrication.pattern import flatten

        # The arcs bulge past their vertices: bound the contour with its arcs (flattened to 1 nm).
        F = flatten(contour, GEOMETRY_ABS)
        if not (0.0 < F[:, 0].min() and F[:, 0].max() < _TWO_PI * R_o):
            raise GeometryError("slit contour must lie inside 0 < u < 2π R_o, clear of the seam on the spine centreline")
        if not (0.0 < F[:, 1].min() and F[:, 1].max() < pitch):
            raise GeometryError(f"slit contour spans v = {F[:, 1].min():.6g}..{F[:, 1].max():.6g} mm: it must lie "
                                f"inside one pitch (0..{pitch:.6g} mm)")
        end = pattern_start + N * pitch
        if pattern_start < 0.0 or end > length + GEOMETRY_ABS:
            raise GeometryError(f"pattern z = {pattern_start:.6g}..{end:.6g} mm does not fit the tube length "
                                f"{length:.6g} mm")
    b = _Builder(float(R_o), float(R_i), float(length), float(pattern_start), P,
                 np.asarray(contour.bulges, dtype=float) if N > 0 else np.zeros(0),
                 float(pitch), int(N), float(spine_angle))
    solid = b.solid()
    return (solid, b.cell_run) if cells else solid


# ------------------------------------------------------------------------ design wrappers


def tube_solid(segment, which: str) -> TubeSolid:
    """The exact solid of one design tube in its tube frame (memoised; docs/model.md §1, §4)."""
    return _tube_solid_cached(segment, which)


@functools.lru_cache(maxsize=8)
def _tube_solid_cached(segment, which: str) -> TubeSolid:
    from catr_fab.fabrication import pattern

    tube = segment.tube(which)
    L = segment.length
    s = tube.slits
    total = pattern.tube_total_length(tube, L)
    contour = pattern.slit_contour(tube, L, 0)
    spine = 0.0 if which == "outer" else math.pi
    shape, cells = build_tube_solid(tube.R_o, tube.R_i, total, tube.base_length, contour, s.pitch, s.N,
                                    spine_angle=spine, cells=True)
    return TubeSolid(shape=shape, name=f"{segment.name}-{which}", R_o=float(tube.R_o), R_i=float(tube.R_i),
                     length=float(total), N=int(s.N), spine_angle=spine, region_area=float(pattern.region_area(tube)),
                     cells=cells)


def preload() -> None:
    """Import the OCP modules the builder uses, once (before forking workers that share them)."""
    import OCP.BRep
    import OCP.BRepBuilderAPI
    import OCP.BRepCheck
    import OCP.BRepGProp
    import OCP.BRepLib
    import OCP.Geom
    import OCP.Geom2d  # noqa: F401


def robot_solids(robot) -> dict[str, TubeSolid]:
    """Every tube's solid keyed ``<segment>-<tube>``, proximal outer first."""
    return {f"{seg.name}-{which}": tube_solid(seg, which) for seg, which, _ in robot.tubes()}
