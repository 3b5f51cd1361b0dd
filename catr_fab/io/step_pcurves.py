"""The pcurves a STEP file carries: an edge's curves in its faces' parameters (docs/step.md "Pcurves").

A STEP ``EDGE_CURVE`` may give its 3D curve alone, and a reader then computes the curve in the
parameters of each face (the pcurve) by projection.  For a circle on a cylinder, a line on a
plane or a surface's own boundary row that projection is exact.  For a B-spline on a cylinder (a
slit's helix or arc, :mod:`catr_fab.mesh.brep`) it is an interpolation: OpenCASCADE's reader
(FreeCAD's too) then builds pcurves 2e-7 to 5e-7 mm off the 3D curve on edges it declares to
1e-7 mm, and its boolean pre-check (``BOPAlgo_ArgumentAnalyzer``) rejects the solid (measured
on the paper tubes).  So every edge whose 3D curve is a B-spline is written as a
``SURFACE_CURVE``: its 3D curve and its pcurve on each of its two faces
(``PCURVE`` > ``DEFINITIONAL_REPRESENTATION`` > a 2D curve), at the 3D curve's parameter.

* A 2D line is a ``LINE`` with a unit ``VECTOR``: its parameter is its arc length in ``(u, v)``,
  as in the B-rep.
* An ellipse (a slit's arc on a cylinder) is written as the polynomial B-spline that follows it
  at the same parameter, to :data:`PCURVE_FIT_TOL`.  Not as an ``ELLIPSE``: OpenCASCADE's reader
  turns every conic pcurve on a cylinder into a rational B-spline of another parameter
  (``GeomConvert_Units::DegreeToRadian``), finds it off the 3D curve and projects again.
* The 2D entities are shared by value: a tube's cells have the same pcurves, because each
  cell's faces lie on surfaces moved with the cell (:mod:`catr_fab.io.step`).

The other edges (circles, radial lines, the cylinders' seams) keep their 3D curve alone: every
reader's projection of them is exact.
"""

from __future__ import annotations

__all__ = ["PCURVE_FIT_TOL", "PCurves"]

#: Largest distance in ``(u, v)`` (rad, mm) between a pcurve and the B-spline written for it:
#: at 1e-11 (1e-11 mm on a 1 mm radius, a hundredth of the 3D curves' fit,
#: :data:`catr_fab.mesh.brep.CURVE_TOL`) a paper arc takes 10-12 poles, shared by every cell.
PCURVE_FIT_TOL = 1e-11

_FIT_DEGREE = 14     # as the 3D curves' fit (catr_fab.mesh.brep): one span at PCURVE_FIT_TOL
_FIT_SEGMENTS = 30

#: The parameter space of a surface, as every ``DEFINITIONAL_REPRESENTATION`` names it.
_CONTEXT_2D = ("( GEOMETRIC_REPRESENTATION_CONTEXT(2) PARAMETRIC_REPRESENTATION_CONTEXT() "
               "REPRESENTATION_CONTEXT('2D SPACE','') )")


class PCurves:
    """The pcurve entities of one B-rep block (:class:`catr_fab.io.step._Block`): its ``add``
    numbers them and its ``real`` writes the numbers; everything 2D is shared by value."""

    def __init__(self, block):
        from OCP.Geom2d import Geom2d_Line

        self._line = Geom2d_Line
        self.b = block
        self.context = None
        self.points: dict = {}
        self.dirs: dict = {}
        self.ids: dict = {}
        self.fits: dict = {}

    def _pair(self, table: dict, entity: str, v) -> int:
        """The 2D ``entity`` (``CARTESIAN_POINT`` or ``DIRECTION``) of ``v``, shared by its text."""
        r = self.b.real
        text = f"{r(v.X())},{r(v.Y())}"
        n = table.get(text)
        if n is None:
            n = table[text] = self.b.add(f"{entity}('',({text}))")
        return n

    def _point(self, p) -> int:
        return self._pair(self.points, "CARTESIAN_POINT", p)

    def _direction(self, d) -> int:
        return self._pair(self.dirs, "DIRECTION", d)

    def _shared(self, body: str) -> int:
        n = self.ids.get(body)
        if n is None:
            n = self.ids[body] = self.b.add(body)
        return n

    def curve2d(self, pc, t0: float, t1: float) -> int:
        """The ``DEFINITIONAL_REPRESENTATION`` of the 2D curve ``pc`` used over ``[t0, t1]``."""
        key = (id(pc), t0, t1)
        n = self.fits.get(key)
        if n is not None:
            return n[0]
        if isinstance(pc, self._line):
            ax = pc.Position()
            vector = self._shared(f"VECTOR('',#{self._direction(ax.Direction())},1.)")
            curve = self._shared(f"LINE('',#{self._point(ax.Location())},#{vector})")
        else:
            curve = self._spline(_fitted(pc, t0, t1))
        if self.context is None:
            self.context = self.b.add(_CONTEXT_2D)
        n = self._shared(f"DEFINITIONAL_REPRESENTATION('',(#{curve}),#{self.context})")
        # The curve is kept with its entity, so that its id stays its own.
        self.fits[key] = (n, pc)
        return n

    def _spline(self, g) -> int:
        """A polynomial 2D B-spline as its entity."""
        r = self.b.real
        poles = ",".join(f"#{self._point(g.Pole(i))}" for i in range(1, g.NbPoles() + 1))
        nk = g.NbKnots()
        mults = ",".join(str(g.Multiplicity(i)) for i in range(1, nk + 1))
        knots = ",".join(r(g.Knot(i)) for i in range(1, nk + 1))
        return self._shared(f"B_SPLINE_CURVE_WITH_KNOTS('',{g.Degree()},({poles}),.UNSPECIFIED.,.F.,.F.,"
                            f"({mults}),({knots}),.UNSPECIFIED.)")

    def surface_curve(self, curve3d: int, pcurves) -> int:
        """A ``SURFACE_CURVE`` of the 3D curve entity ``curve3d`` and ``pcurves``:
        ``[(surface entity, Geom2d curve, t0, t1), ...]`` (one or two)."""
        refs = [self.b.add(f"PCURVE('',#{surface},#{self.curve2d(pc, t0, t1)})") for surface, pc, t0, t1 in pcurves]
        return self.b.add(f"SURFACE_CURVE('',#{curve3d},({','.join(f'#{n}' for n in refs)}),.CURVE_3D.)")


def _fitted(pc, t0: float, t1: float):
    """The polynomial B-spline that follows ``pc`` over ``[t0, t1]`` at the same parameter,
    within :data:`PCURVE_FIT_TOL`."""
    from OCP.Geom2d import Geom2d_TrimmedCurve
    from OCP.Geom2dConvert import Geom2dConvert_ApproxCurve
    from OCP.GeomAbs import GeomAbs_C1

    fit = Geom2dConvert_ApproxCurve(Geom2d_TrimmedCurve(pc, t0, t1), PCURVE_FIT_TOL, GeomAbs_C1, _FIT_SEGMENTS,
                                    _FIT_DEGREE)
    if not (fit.IsDone() and fit.MaxError() <= PCURVE_FIT_TOL):
        raise ValueError(f"STEP writer: could not fit a pcurve within {PCURVE_FIT_TOL:g}")
    return fit.Curve()
