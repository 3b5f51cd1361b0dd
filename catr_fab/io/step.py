"""STEP files (ISO 10303-21, AP214 ``automotive_design``) of exact B-rep solids (docs/step.md; docs/model.md §8).

Written directly from the OCP shapes of :mod:`catr_fab.mesh.brep`, entity by entity, rather than
through OCC's ``STEPControl_Writer``: on the proximal outer tube (3962 faces) that writer took
2.6 s and wrote 14 MB without pcurves, 28 MB with them (measured; the four paper tubes took
19 s, before any assembly), and it stamps the header with the time.  This writer walks the
topology once (a tube's repeated cells replayed, :mod:`catr_fab.io.step_replay`), shares every
repeated point, direction and placement, and writes the same bytes for the same design on every
machine:

* **Header**: ``FILE_NAME`` carries the file's own name, a fixed time stamp
  (:data:`TIME_STAMP`, or ``SOURCE_DATE_EPOCH`` when set, the reproducible-builds convention) and
  ``catr-fab`` (with its version) as author, organisation and system.
* **Units**: millimetre, radian, steradian; uncertainty 1e-7 mm (the B-rep's tolerance).
* **Geometry**: ``PLANE``, ``CYLINDRICAL_SURFACE``, ``B_SPLINE_SURFACE_WITH_KNOTS``, ``LINE``,
  ``CIRCLE``, ``B_SPLINE_CURVE_WITH_KNOTS`` (rational ones as the standard complex entities), with
  reals at 12 significant digits (≤ 4e-11 mm at 71 mm, far below the 1e-9 mm the curves are
  fitted to).  An edge on a B-spline carries its pcurves too (``SURFACE_CURVE``,
  :mod:`catr_fab.io.step_pcurves`): a reader's projection of it is not exact.  The other edges
  carry their 3D curves only, which every reader projects exactly.  Each cell's faces lie on
  surfaces moved with the cell (a cylinder too), so every cell has the same pcurves.
* **Topology**: ``MANIFOLD_SOLID_BREP`` > ``CLOSED_SHELL`` > ``ADVANCED_FACE`` > ``FACE_BOUND``
  > ``EDGE_LOOP`` > ``ORIENTED_EDGE`` > ``EDGE_CURVE`` > ``VERTEX_POINT``; every loop runs
  counter-clockwise about its face's outward normal.
* **Products**: one named ``PRODUCT`` per solid (the solid carries the same name); an assembly
  file adds a root product and places each part with ``NEXT_ASSEMBLY_USAGE_OCCURRENCE`` and an
  ``ITEM_DEFINED_TRANSFORMATION``.

Reading back: :func:`catr_fab.io.step_read.read_step` (OCP ``STEPControl_Reader``); tests also read
every file with gmsh.
Writing a design's files (workers, checks, the cache): :mod:`catr_fab.pipeline.step_files`.
"""

from __future__ import annotations

import itertools
import os
import time
from dataclasses import dataclass

from catr_fab.io.step_pcurves import PCurves
from catr_fab.io.step_replay import cell_rule
from catr_fab.mesh.brep_check import translation

__all__ = [
    "SCHEMA",
    "TIME_STAMP",
    "UNCERTAINTY",
    "BrepBlock",
    "assembly_chunks",
    "assembly_step",
    "brep_block",
    "part_chunks",
    "part_step",
    "step_real",
]

#: The AP214 schema name as FILE_SCHEMA spells it.
SCHEMA = "AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }"

#: Fixed header time stamp: the bytes depend on the design alone (``SOURCE_DATE_EPOCH`` overrides).
TIME_STAMP = "1970-01-01T00:00:00"

#: Length uncertainty written to the representation context, mm (the B-rep's edge tolerance).
UNCERTAINTY = 1e-7

#: Entity ids below this are the product structure of a file; B-rep blocks start here.
FIRST_BLOCK_ID = 1000


def step_real(x: float) -> str:
    """A real in ISO 10303-21 syntax at 12 significant digits (``0.85``, ``20.``, ``1.E-07``).

    Examples
    --------
    >>> [step_real(v) for v in (0.85, 20.0, 1e-07, -2.5e-12, 0.0)]
    ['0.85', '20.', '1.E-07', '-2.5E-12', '0.']
    """
    s = f"{float(x):.12G}"
    if "." in s and "E" not in s:
        return s
    if s in ("-0", "0"):
        return "0."
    if "E" in s:
        m, e = s.split("E")
        return f"{m}.E{e}" if "." not in m else f"{m}E{e}"
    if not s.lstrip("-").isdigit():
        raise ValueError(f"{x!r} cannot be written as a STEP real")
    return s + "."


def _reals(values) -> str:
    return ",".join(step_real(v) for v in values)


@dataclass(frozen=True)
class BrepBlock:
    """The entities of one solid, numbered from ``first_id``: ``text`` (lines, each ``#n=...;``),
    ``solid_id`` (its ``MANIFOLD_SOLID_BREP``), ``next_id`` (the first id after the block)."""

    text: str
    solid_id: int
    next_id: int
    name: str


class _Block:
    """Entity table of one B-rep: numbering and value sharing."""

    def __init__(self, first_id: int):
        from OCP.Geom import (
            Geom_BSplineCurve,
            Geom_BSplineSurface,
            Geom_Circle,
            Geom_CylindricalSurface,
            Geom_Line,
            Geom_Plane,
        )

        self._types = (Geom_Plane, Geom_CylindricalSurface, Geom_BSplineSurface, Geom_Line, Geom_Circle,
                       Geom_BSplineCurve)
        self.reals: dict = {}
        self.lines: list[str] = []
        self.next = first_id
        self.points: dict = {}
        self.texts: dict = {}
        self.dirs: dict = {}
        self.axes: dict = {}
        self.vectors: dict = {}
        self.analytic: dict = {}
        self.knot_texts: dict = {}
        self.splines: dict = {}
        self.coords: dict = {}
        self.placed: dict = {}
        self.pcurves = PCurves(self)

    def add(self, body: str) -> int:
        n = self.next
        self.lines.append(f"#{n}={body};")
        self.next = n + 1
        return n

    def point(self, key: tuple[float, float, float]) -> int:
        """``CARTESIAN_POINT`` of ``(x, y, z)``, mm."""
        n = self.points.get(key)
        if n is None:
            # Shared by value as written: two doubles that print alike are one point.  The slits
            # repeat x and y, so their texts are kept too.
            r = self.reals
            x, y, z = key
            text = f"{r.get(x) or r.setdefault(x, step_real(x))},{r.get(y) or r.setdefault(y, step_real(y))}," \
                   f"{r.get(z) or r.setdefault(z, step_real(z))}"
            n = self.texts.get(text)
            if n is None:
                n = self.texts[text] = self.add(f"CARTESIAN_POINT('',({text}))")
                self.coords[n] = key
            self.points[key] = n
        return n

    def real(self, x: float) -> str:
        """:func:`step_real` of ``x``, kept: the cells repeat their ``x`` and ``y``."""
        r = self.reals
        return r.get(x) or r.setdefault(x, step_real(x))

    def direction(self, d) -> int:
        key = (step_real(d.X()), step_real(d.Y()), step_real(d.Z()))
        n = self.dirs.get(key)
        if n is None:
            n = self.dirs[key] = self.add(f"DIRECTION('',({key[0]},{key[1]},{key[2]}))")
        return n

    def axis2(self, ax, shift) -> int:
        """``AXIS2_PLACEMENT_3D`` of a ``gp_Ax2``/``gp_Ax3`` (location, main and X direction),
        moved by ``shift`` (``None`` or ``(dx, dy, dz)``, mm)."""
        key = (self.point(_moved(ax.Location().Coord(), shift)), self.direction(ax.Direction()),
               self.direction(ax.XDirection()))
        n = self.axes.get(key)
        if n is None:
            n = self.axes[key] = self.add(f"AXIS2_PLACEMENT_3D('',#{key[0]},#{key[1]},#{key[2]})")
        return n

    def _poles(self, g, kind: str):
        """A B-spline's data read once per curve or surface (the placed copies share it)."""
        hit = self.splines.get(id(g))
        if hit is None:
            hit = self.splines[id(g)] = (g, _spline_data(g, kind, self.knots))
        return hit[1]

    # -- geometry
    def surface(self, s, shift) -> int:
        """The entity of surface ``s`` moved by ``shift`` (``None`` or a translation, mm)."""
        Geom_Plane, Geom_CylindricalSurface, Geom_BSplineSurface = self._types[:3]
        if isinstance(s, Geom_Plane):
            key = ("plane", self.axis2(s.Position(), shift))
            if key not in self.analytic:
                self.analytic[key] = self.add(f"PLANE('',#{key[1]})")
            return self.analytic[key]
        if isinstance(s, Geom_CylindricalSurface):
            # Moved with its cell even along its own axis: every cell's pcurves are then the same.
            key = ("cylinder", self.axis2(s.Position(), shift), step_real(s.Radius()))
            if key not in self.analytic:
                self.analytic[key] = self.add(f"CYLINDRICAL_SURFACE('',#{key[1]},{key[2]})")
            return self.analytic[key]
        if isinstance(s, Geom_BSplineSurface):
            # Named by an edge's pcurve or by its face, whichever comes first: written once per
            # place.  _poles keeps ``s`` alive, so its id stays its own.
            self._poles(s, "surface")
            key = (id(s), shift)
            if key not in self.placed:
                self.placed[key] = self._bspline_surface(s, shift)
            return self.placed[key]
        raise TypeError(f"STEP writer: surface type {s.DynamicType().Name()} is not supported")

    def _bspline_surface(self, s, shift) -> int:
        du, dv, rows, knots, weights = self._poles(s, "surface")
        point = self.point
        if shift is None:
            ids = [",".join([f"#{point(p)}" for p in row]) for row in rows]
        else:
            ids = [",".join([f"#{point(_moved(p, shift))}" for p in row]) for row in rows]
        poles = "((" + "),(".join(ids) + "))"
        if weights is None:
            return self.add(f"B_SPLINE_SURFACE_WITH_KNOTS('',{du},{dv},{poles},.UNSPECIFIED.,.F.,.F.,.F.,{knots})")
        return self.add(f"(BOUNDED_SURFACE() B_SPLINE_SURFACE({du},{dv},{poles},.UNSPECIFIED.,.F.,.F.,.F.) "
                        f"B_SPLINE_SURFACE_WITH_KNOTS({knots}) GEOMETRIC_REPRESENTATION_ITEM() "
                        f"RATIONAL_B_SPLINE_SURFACE(({weights})) REPRESENTATION_ITEM('') SURFACE())")

    def knots(self, values, mults) -> tuple[str, str]:
        """``("(mults)", "(knots)")`` of a B-spline, kept by value: the slits repeat them."""
        key = (tuple(values), tuple(mults))
        text = self.knot_texts.get(key)
        if text is None:
            text = self.knot_texts[key] = (f"({','.join(map(str, mults))})", f"({_reals(values)})")
        return text

    def curve(self, c, shift) -> int:
        """The entity of curve ``c`` moved by ``shift`` (``None`` or a translation, mm)."""
        Geom_Line, Geom_Circle, Geom_BSplineCurve = self._types[3:]
        if isinstance(c, Geom_Line):
            ax = c.Position()
            d = self.direction(ax.Direction())
            v = self.vectors.get(d)
            if v is None:
                v = self.vectors[d] = self.add(f"VECTOR('',#{d},1.)")
            return self.add(f"LINE('',#{self.point(_moved(ax.Location().Coord(), shift))},#{v})")
        if isinstance(c, Geom_Circle):
            return self.add(f"CIRCLE('',#{self.axis2(c.Position(), shift)},{step_real(c.Radius())})")
        if isinstance(c, Geom_BSplineCurve):
            degree, poles, knots, weights = self._poles(c, "curve")
            point = self.point
            if shift is None:
                ids = ",".join([f"#{point(p)}" for p in poles])
            else:
                ids = ",".join([f"#{point(_moved(p, shift))}" for p in poles])
            if weights is None:
                return self.add(f"B_SPLINE_CURVE_WITH_KNOTS('',{degree},({ids}),.UNSPECIFIED.,.F.,.F.,{knots})")
            return self.add(f"(BOUNDED_CURVE() B_SPLINE_CURVE({degree},({ids}),.UNSPECIFIED.,.F.,.F.) "
                            f"B_SPLINE_CURVE_WITH_KNOTS({knots}) CURVE() GEOMETRIC_REPRESENTATION_ITEM() "
                            f"RATIONAL_B_SPLINE_CURVE(({weights})) REPRESENTATION_ITEM(''))")
        raise TypeError(f"STEP writer: curve type {c.DynamicType().Name()} is not supported")


def _moved(p: tuple[float, float, float], shift) -> tuple[float, float, float]:
    return p if shift is None else (p[0] + shift[0], p[1] + shift[1], p[2] + shift[2])


def _spline_data(g, kind: str, knots):
    """What a B-spline entity needs, read from OCP once: degree(s), pole coordinates, the knot
    texts (``knots`` of :class:`_Block`) and the weights text (``None`` when not rational)."""
    if kind == "curve":
        n, nk = g.NbPoles(), g.NbKnots()
        m, v = knots([g.Knot(i) for i in range(1, nk + 1)], [g.Multiplicity(i) for i in range(1, nk + 1)])
        poles = [g.Pole(i).Coord() for i in range(1, n + 1)]
        weights = _reals(g.Weight(i) for i in range(1, n + 1)) if g.IsRational() else None
        return g.Degree(), poles, f"{m},{v},.UNSPECIFIED.", weights
    nu, nv = g.NbUPoles(), g.NbVPoles()
    rows = [[g.Pole(i, j).Coord() for j in range(1, nv + 1)] for i in range(1, nu + 1)]
    nku, nkv = g.NbUKnots(), g.NbVKnots()
    um, uv = knots([g.UKnot(i) for i in range(1, nku + 1)], [g.UMultiplicity(i) for i in range(1, nku + 1)])
    vm, vv = knots([g.VKnot(i) for i in range(1, nkv + 1)], [g.VMultiplicity(i) for i in range(1, nkv + 1)])
    weights = None
    if g.IsURational() or g.IsVRational():
        weights = ",".join("(" + _reals(g.Weight(i, j) for j in range(1, nv + 1)) + ")" for i in range(1, nu + 1))
    return g.UDegree(), g.VDegree(), rows, f"{um},{vm},{uv},{vv},.UNSPECIFIED.", weights


def _name(s: str) -> str:
    """A STEP string literal's content (apostrophes doubled; ASCII only)."""
    if not s.isascii():
        raise ValueError(f"STEP name {s!r}: only ASCII is written")
    return s.replace("'", "''")


def brep_block(shape, name: str, first_id: int = FIRST_BLOCK_ID, cells=None) -> BrepBlock:
    """The entities of one ``TopoDS_Solid`` (one closed shell).

    A sub-shape placed by a translation (the cells of a tube, docs/step.md) is written with its
    geometry moved there: STEP has no placed faces inside one solid.  ``cells``: the solid's cell
    run ``(first face, faces per cell, cells)`` (:attr:`catr_fab.mesh.brep.TubeSolid.cells`), or
    ``None``; from the fourth cell on the entities are replayed from the third
    (:mod:`catr_fab.io.step_replay`), the same entities the walk would write up to the sharing of
    equal points between cells.

    Raises ``TypeError`` for geometry or topology this writer does not handle (a free shell, a
    sub-shape placed by more than a translation, a trimmed or offset curve or surface).
    """
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_BSplineCurve
    from OCP.OCP.collections import (
        IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as IndexedMap,
    )
    from OCP.TopAbs import (
        TopAbs_EDGE,
        TopAbs_FACE,
        TopAbs_FORWARD,
        TopAbs_SHELL,
        TopAbs_VERTEX,
    )
    from OCP.TopExp import TopExp, TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS, TopoDS_Iterator

    b = _Block(first_id)
    shells = TopExp_Explorer(shape, TopAbs_SHELL)
    if not shells.More():
        raise TypeError("STEP writer: the shape has no shell")
    shell = shells.Current()
    shells.Next()
    if shells.More():
        raise TypeError("STEP writer: a solid of more than one shell (voids) is not supported")

    vmap = IndexedMap()
    TopExp.MapShapes_s(shape, TopAbs_VERTEX, vmap)
    vid = {}

    def vertex(v) -> int:
        i = vmap.FindIndex(v)
        n = vid.get(i)
        if n is None:
            n = vid[i] = b.add(f"VERTEX_POINT('',#{b.point(BRep_Tool.Pnt_s(TopoDS.Vertex(v)).Coord())})")
        return n

    emap = IndexedMap()
    TopExp.MapShapes_s(shape, TopAbs_EDGE, emap)
    eid = {}

    curve_of, first_vertex, last_vertex, as_edge = BRep_Tool.Curve_s, TopExp.FirstVertex_s, TopExp.LastVertex_s, TopoDS.Edge

    def edge(e) -> int:
        i = emap.FindIndex(e)
        n = eid.get(i)
        if n is None:
            # FirstVertex/LastVertex without CumOri give the edge's own (forward) ends, whatever
            # the orientation of the use at hand.
            ef = as_edge(e)
            where = TopLoc_Location()
            c = curve_of(ef, where, 0.0, 0.0)
            v0, v1 = first_vertex(ef), last_vertex(ef)
            geometry = b.curve(c, _shift(where))
            if isinstance(c, Geom_BSplineCurve):
                # Its pcurves too: a reader's projection of a B-spline is not exact (step_pcurves).
                at = ef.Location()
                geometry = b.pcurves.surface_curve(geometry, [
                    (b.surface(rep.Surface(), _shift(at.Multiplied(rep.Location()))), rep.PCurve(), rep.First(),
                     rep.Last()) for rep in ef.TShape().Curves() if rep.IsCurveOnSurface()])
            n = eid[i] = b.add(f"EDGE_CURVE('',#{vertex(v0)},#{vertex(v1)},#{geometry},.T.)")
        return n

    def face(f) -> int:
        forward = f.Orientation() == TopAbs_FORWARD
        where = TopLoc_Location()
        surf = b.surface(BRep_Tool.Surface_s(f, where), _shift(where))
        bounds = []
        wires = TopoDS_Iterator(f.Oriented(TopAbs_FORWARD))
        while wires.More():
            # The loop as stored: counter-clockwise about the surface normal, head to tail.  A
            # reversed face turns it round (order and senses), so it runs counter-clockwise about
            # the face's own (outward) normal, which STEP's same_sense = .F. declares.
            oes = []
            it = TopoDS_Iterator(wires.Value())
            while it.More():
                e = it.Value()
                oes.append((edge(e), e.Orientation() == TopAbs_FORWARD))
                it.Next()
            if not forward:
                oes = [(n, not s) for n, s in reversed(oes)]
            refs = [b.add(f"ORIENTED_EDGE('',*,*,#{n},{_bool(s)})") for n, s in oes]
            loop = b.add(f"EDGE_LOOP('',({','.join(f'#{n}' for n in refs)}))")
            bounds.append(b.add(f"FACE_BOUND('',#{loop},.T.)"))
            wires.Next()
        return b.add(f"ADVANCED_FACE('',({','.join(f'#{n}' for n in bounds)}),#{surf},{_bool(forward)})")

    shell_faces = []
    fx = TopExp_Explorer(shell, TopAbs_FACE)
    while fx.More():
        shell_faces.append(TopoDS.Face(fx.Current()))
        fx.Next()
    first, size, count = cells if cells else (0, 0, 0)
    if count < 4 or first + count * size > len(shell_faces):
        faces = [face(f) for f in shell_faces]
    else:
        # Cells 0, 1 and 2 of the run by the walk; the rule learnt from 1 -> 2 writes the rest
        # (catr_fab.io.step_replay): cell 1 is the first whose cell below is itself a copy.  The
        # walk adds one line per entity, so a cell's lines are its ids.
        faces = [face(f) for f in shell_faces[:first + size]]
        l1 = len(b.lines)
        faces += [face(f) for f in shell_faces[first + size:first + 2 * size]]
        l2, n2, f2 = len(b.lines), b.next, len(faces)
        faces += [face(f) for f in shell_faces[first + 2 * size:first + 3 * size]]
        l3, n3 = len(b.lines), b.next

        def moved(j):      # placement of cell j from cell 2, mm
            return _delta(shell_faces[first + j * size].Location(), shell_faces[first + 2 * size].Location())

        rule = cell_rule(b.lines[l1:l2], b.lines[l2:l3], l3 - l2, b.coords, tuple(-x for x in moved(1)), b.real)
        if rule is None:
            faces += [face(f) for f in shell_faces[first + 3 * size:]]
        else:
            cell_faces = faces[f2:]
            for j in range(3, count):
                b.lines.append(rule.text(j - 2, moved(j), b.real))
                faces += [n + (j - 2) * rule.size for n in cell_faces]
            b.next = n3 + (count - 3) * rule.size
            # The cell after the run meets the last copy: its vertices and edges get their ids.
            last = shell_faces[first + (count - 1) * size].Location().Multiplied(
                shell_faces[first + 2 * size].Location().Inverted())
            on = (count - 3) * rule.size
            for shape_map, memo in ((vmap, vid), (emap, eid)):
                for i, n in [(i, n) for i, n in memo.items() if n2 <= n < n3]:
                    k = shape_map.FindIndex(shape_map.FindKey(i).Moved(last))
                    if k:
                        memo[k] = n + on
            faces += [face(f) for f in shell_faces[first + count * size:]]
    shell_id = b.add(f"CLOSED_SHELL('',({','.join(f'#{n}' for n in faces)}))")
    solid = b.add(f"MANIFOLD_SOLID_BREP('{_name(name)}',#{shell_id})")
    return BrepBlock(text="\n".join(b.lines) + "\n", solid_id=solid, next_id=b.next, name=name)


def _delta(a, b) -> tuple[float, float, float]:
    """Translation (mm) from placement ``b`` to placement ``a`` (both translations)."""
    ta, tb = _shift(a) or (0.0, 0.0, 0.0), _shift(b) or (0.0, 0.0, 0.0)
    return (ta[0] - tb[0], ta[1] - tb[1], ta[2] - tb[2])


def _shift(location):
    """``None`` for no placement, else the translation ``(dx, dy, dz)`` of ``location`` (mm)."""
    if location.IsIdentity():
        return None
    t = translation(location)
    if t is None:
        raise TypeError("STEP writer: a sub-shape placed by more than a translation is not supported")
    return t


def _bool(x: bool) -> str:
    return ".T." if x else ".F."


def _stamp() -> str:
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch and epoch.strip().isdigit():
        return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(int(epoch)))
    return TIME_STAMP


def _header(file_name: str, description: str, system: str) -> str:
    return ("ISO-10303-21;\nHEADER;\n"
            f"FILE_DESCRIPTION(('{_name(description)}'),'2;1');\n"
            f"FILE_NAME('{_name(file_name)}','{_stamp()}',('catr-fab'),('catr-fab'),"
            f"'{_name(system)}','{_name(system)}','');\n"
            f"FILE_SCHEMA(('{SCHEMA}'));\nENDSEC;\nDATA;\n")


_FOOTER = "ENDSEC;\nEND-ISO-10303-21;\n"


class _Structure:
    """Product-structure entities of one file (ids from 1, below :data:`FIRST_BLOCK_ID`)."""

    def __init__(self):
        self.lines: list[str] = []
        self.next = 1
        self.app = self.add("APPLICATION_CONTEXT('core data for automotive mechanical design processes')")
        self.add(f"APPLICATION_PROTOCOL_DEFINITION('international standard','automotive_design',2000,#{self.app})")
        self.pctx = self.add(f"PRODUCT_CONTEXT('',#{self.app},'mechanical')")
        self.pdctx = self.add(f"PRODUCT_DEFINITION_CONTEXT('part definition',#{self.app},'design')")
        length = self.add("( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) )")
        angle = self.add("( NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.) )")
        solid = self.add("( NAMED_UNIT(*) SI_UNIT($,.STERADIAN.) SOLID_ANGLE_UNIT() )")
        unc = self.add(f"UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE({step_real(UNCERTAINTY)}),#{length},"
                       "'distance_accuracy_value','confusion accuracy')")
        self.ctx = self.add(f"( GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNCERTAINTY_ASSIGNED_CONTEXT((#{unc})) "
                            f"GLOBAL_UNIT_ASSIGNED_CONTEXT((#{length},#{angle},#{solid})) "
                            "REPRESENTATION_CONTEXT('3D','3D context, millimetres') )")
        o = self.add("CARTESIAN_POINT('',(0.,0.,0.))")
        self.z = self.add("DIRECTION('',(0.,0.,1.))")
        self.x = self.add("DIRECTION('',(1.,0.,0.))")
        self.origin = self.add(f"AXIS2_PLACEMENT_3D('',#{o},#{self.z},#{self.x})")

    def add(self, body: str) -> int:
        n = self.next
        if n >= FIRST_BLOCK_ID:
            raise ValueError("STEP writer: too many products for the reserved id range")
        self.lines.append(f"#{n}={body};")
        self.next = n + 1
        return n

    def product(self, name: str) -> tuple[int, int]:
        """A named product; returns (product_definition, product_definition_shape)."""
        nm = _name(name)
        prod = self.add(f"PRODUCT('{nm}','{nm}','',(#{self.pctx}))")
        self.add(f"PRODUCT_RELATED_PRODUCT_CATEGORY('part',$,(#{prod}))")
        pdf = self.add(f"PRODUCT_DEFINITION_FORMATION('','',#{prod})")
        pd = self.add(f"PRODUCT_DEFINITION('design','',#{pdf},#{self.pdctx})")
        pds = self.add(f"PRODUCT_DEFINITION_SHAPE('','',#{pd})")
        return pd, pds

    def brep_representation(self, pds: int, solid_id: int) -> int:
        rep = self.add(f"ADVANCED_BREP_SHAPE_REPRESENTATION('',(#{self.origin},#{solid_id}),#{self.ctx})")
        self.add(f"SHAPE_DEFINITION_REPRESENTATION(#{pds},#{rep})")
        return rep


def part_step(block: BrepBlock, file_name: str, *, system: str = "catr-fab") -> str:
    """A STEP file holding one named part: the solid of ``block`` (mm)."""
    return "".join(part_chunks(block, file_name, system))


def part_chunks(block: BrepBlock, file_name: str, system: str = "catr-fab"):
    s = _Structure()
    _, pds = s.product(block.name)
    s.brep_representation(pds, block.solid_id)
    if block.text and int(block.text[1:block.text.index("=")]) < FIRST_BLOCK_ID:
        raise ValueError("STEP writer: the B-rep block overlaps the product ids")
    return [_header(file_name, f"exact B-rep of {block.name}", system), "\n".join(s.lines) + "\n", block.text, _FOOTER]


#: The axes a file may model the tubes along: ``z`` (the tube frame, the default) or ``y`` (for
#: shops whose CAM wants the tube along Y; docs/step.md "Along Y").
AXES = ("z", "y")


def assembly_step(name: str, parts: list[tuple[BrepBlock, float]], file_name: str, *,
                  system: str = "catr-fab", axis: str = "z") -> str:
    """A STEP assembly ``name`` of the parts ``(block, dz)``, each placed at ``z + dz`` (mm).

    The blocks must have disjoint id ranges (number them consecutively from
    :data:`FIRST_BLOCK_ID`); each part keeps its own product and name.  ``axis = "y"`` turns the
    whole assembly by -90° about ``x`` (tube axis ``z`` onto ``y``, ``y`` onto ``-z``), each part
    then placed at ``y + dz``.
    """
    return "".join(assembly_chunks(name, parts, file_name, system, axis))


def assembly_chunks(name: str, parts: list[tuple[BrepBlock, float]], file_name: str, system: str = "catr-fab",
                    axis: str = "z"):
    if axis not in AXES:
        raise ValueError(f"axis = {axis!r}: one of {AXES}")
    s = _Structure()
    root_pd, root_pds = s.product(name)
    placements = []
    along = s.z if axis == "z" else s.add("DIRECTION('',(0.,1.,0.))")
    for block, dz in parts:
        at = f"0.,0.,{step_real(dz)}" if axis == "z" else f"0.,{step_real(dz)},0."
        p = s.add(f"CARTESIAN_POINT('',({at}))")
        placements.append(s.add(f"AXIS2_PLACEMENT_3D('',#{p},#{along},#{s.x})"))
    root_rep = s.add(f"SHAPE_REPRESENTATION('',(#{s.origin},{','.join(f'#{n}' for n in placements)}),#{s.ctx})")
    s.add(f"SHAPE_DEFINITION_REPRESENTATION(#{root_pds},#{root_rep})")
    for (block, _dz), place in zip(parts, placements):
        pd, pds = s.product(block.name)
        rep = s.brep_representation(pds, block.solid_id)
        nm = _name(block.name)
        nauo = s.add(f"NEXT_ASSEMBLY_USAGE_OCCURRENCE('{nm}','{nm}','',#{root_pd},#{pd},$)")
        ppds = s.add(f"PRODUCT_DEFINITION_SHAPE('Placement','Placement of an item',#{nauo})")
        idt = s.add(f"ITEM_DEFINED_TRANSFORMATION('','',#{s.origin},#{place})")
        rel = s.add(f"( REPRESENTATION_RELATIONSHIP('','',#{rep},#{root_rep}) "
                    f"REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION(#{idt}) SHAPE_REPRESENTATION_RELATIONSHIP() )")
        s.add(f"CONTEXT_DEPENDENT_SHAPE_REPRESENTATION(#{rel},#{ppds})")
    ids = [(int(b.text[1:b.text.index("=")]), b.next_id) for b, _ in parts if b.text]
    for (_a0, a1), (b0, _b1) in itertools.pairwise(ids):
        if b0 < a1:
            raise ValueError("STEP writer: B-rep blocks of an assembly overlap")
    return [_header(file_name, f"assembly {name}", system), "\n".join(s.lines) + "\n",
            *(b.text for b, _ in parts), _FOOTER]

