"""OpenCASCADE's boolean pre-check of a solid, ``BOPAlgo_ArgumentAnalyzer`` (docs/step.md "Checks").

A CAD program runs this analyser before it cuts, fuses or welds a solid (FreeCAD's
``Shape.check(True)`` does): a solid it faults may make the boolean fail.  :func:`analyse` runs
its modes on one shape and counts the faults of each:

* ``curve_on_surface``: every edge's 3D curve against its pcurve on each of its faces; the
  largest distance (``GeomLib_CheckCurveOnSurface``, what the analyser measures) must be within
  the edge's tolerance.  ``max_deviation`` is that distance over every edge and face, and
  ``tolerance`` the largest edge tolerance, so the margin is in the report.
* ``small_edge``: no edge shorter than its vertices' tolerances.
* ``continuity``: no curve or surface that is only C0.
* ``rebuild_face``: every face can be rebuilt from its own edges (``BOPAlgo_BuilderFace``: one
  area, every edge used).  The analyser runs this test only for a named boolean operation, and
  OCP's binding cannot set one (``OperationType()`` returns a copy), so it is run here with the
  class the analyser uses for it.
* ``self_interference``: ``BOPAlgo_CheckerSI``, the analyser's own mode, on the whole shape;
  optional, because it costs 35 s on the smallest paper tube read back from its file (measured).

The first four are properties of a face and its edges, which a rigid move keeps: a face placed
at several places (the cells of a tube, docs/step.md) is analysed once, as
:func:`catr_fab.mesh.brep_check.is_valid` does.  A shape read back from a file has every face
once, so there the analyser sees the whole solid.
"""

from __future__ import annotations

__all__ = ["MODES", "analyse", "curve_on_surface_deviation"]

#: The modes :func:`analyse` reports, in its order.
MODES = ("curve_on_surface", "small_edge", "continuity", "rebuild_face", "self_interference")


def curve_on_surface_deviation(edge, face) -> float:
    """Largest distance (mm) between ``edge``'s 3D curve and its pcurve on ``face``."""
    from OCP.Adaptor3d import Adaptor3d_CurveOnSurface
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
    from OCP.Geom2dAdaptor import Geom2dAdaptor_Curve
    from OCP.GeomLib import GeomLib_CheckCurveOnSurface

    curve = BRepAdaptor_Curve(edge)
    pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
    on = Adaptor3d_CurveOnSurface(Geom2dAdaptor_Curve(pcurve, curve.FirstParameter(), curve.LastParameter()),
                                  BRepAdaptor_Surface(face, False))
    check = GeomLib_CheckCurveOnSurface(curve)
    check.Perform(on)
    if not check.IsDone():
        return float("inf")
    return float(check.MaxDistance())


def _rebuilds(face) -> bool:
    """Whether ``face`` is one area of its own edges, every edge used (the analyser's test)."""
    from OCP.BOPAlgo import BOPAlgo_BuilderFace
    from OCP.OCP.collections import List_TopoDS_Shape
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FORWARD, TopAbs_INTERNAL, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer

    edges = List_TopoDS_Shape()
    count = 0
    ex = TopExp_Explorer(face.Oriented(TopAbs_FORWARD), TopAbs_EDGE)
    while ex.More():
        e = ex.Current()
        if e.Orientation() == TopAbs_INTERNAL:
            edges.Append(e.Oriented(TopAbs_FORWARD))
            edges.Append(e.Oriented(TopAbs_REVERSED))
        else:
            edges.Append(e)
        count += 1
        ex.Next()
    builder = BOPAlgo_BuilderFace()
    builder.SetFace(face)
    builder.SetShapes(edges)
    builder.Perform()
    areas = list(builder.Areas())
    if len(areas) != 1:
        return False
    used = 0
    ex = TopExp_Explorer(areas[0], TopAbs_EDGE)
    while ex.More():
        used += 1
        ex.Next()
    return used == count


def _faults(shape, **modes) -> list:
    from OCP.BOPAlgo import BOPAlgo_ArgumentAnalyzer

    a = BOPAlgo_ArgumentAnalyzer()
    a.SetShape1(shape)
    for name, on in modes.items():
        setattr(a, name, on)
    a.Perform()
    return list(a.GetCheckResult())


def analyse(shape, *, self_interference: bool = False, faces=None) -> dict:
    """The analyser's faults of ``shape`` by mode (module docstring), and the measured margin.

    Returns ``{"faults": {mode: count or None (not run), "other": count of any other status,
    when there is one}, "statuses": {status name: count},
    "max_deviation": mm, "tolerance": mm, "passed": bool}``.  ``faces``: the faces to analyse,
    by default every face of ``shape`` at every place; one face per group of
    :func:`catr_fab.mesh.brep_check.placed_faces` is enough (module docstring).
    """
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    if faces is None:
        faces, ex = [], TopExp_Explorer(shape, TopAbs_FACE)
        while ex.More():
            faces.append(ex.Current())
            ex.Next()
    faults = dict.fromkeys(MODES, 0)
    statuses: dict = {}
    deviation, tolerance = 0.0, 0.0
    found = {"curve_on_surface": "BOPAlgo_InvalidCurveOnSurface", "small_edge": "BOPAlgo_TooSmallEdge",
             "continuity": "BOPAlgo_GeomAbs_C0"}
    for face in faces:
        face = TopoDS.Face(face)
        for r in _faults(face, CurveOnSurfaceMode=True, SmallEdgeMode=True, ContinuityMode=True):
            status = r.GetCheckStatus().name
            statuses[status] = statuses.get(status, 0) + 1
            mode = next((m for m, s in found.items() if s == status), "other")
            faults[mode] = faults.get(mode, 0) + 1
        faults["rebuild_face"] += not _rebuilds(face)
        ex = TopExp_Explorer(face, TopAbs_EDGE)
        while ex.More():
            e = TopoDS.Edge(ex.Current())
            deviation = max(deviation, curve_on_surface_deviation(e, face))
            tolerance = max(tolerance, BRep_Tool.Tolerance_s(e))
            ex.Next()
    if self_interference:
        for r in _faults(shape, SelfInterMode=True):
            status = r.GetCheckStatus().name
            statuses[status] = statuses.get(status, 0) + 1
            faults["self_interference"] += 1
    else:
        faults["self_interference"] = None
    return {"faults": faults, "statuses": statuses, "max_deviation": deviation, "tolerance": tolerance,
            "passed": not any(faults.values())}
