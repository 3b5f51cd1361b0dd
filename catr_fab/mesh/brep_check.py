"""Checks of an exact B-rep solid, measured with OCP on the shape itself (issue 14; docs/model.md §8).

Every number comes from the B-rep, not from the construction that made it: ``BRepCheck`` for
validity, ``BRepGProp`` for the volume, the topology's Euler characteristic for the genus (one
handle per through-slit), the hole wires of the outer cylinder, and the bounds of the exact
surfaces.  :func:`check_solid` compares them with the tube's closed forms
(:func:`catr_fab.mesh.brep.analytic_volume`, OD × OD × length).
"""

from __future__ import annotations

from catr_fab.tolerances import STEP_BBOX_ABS, STEP_VOLUME_REL

__all__ = ["check_shape", "check_solid", "hole_wires", "is_valid", "shape_bounds", "shape_volume", "topology_counts"]


def topology_counts(shape) -> dict:
    """Vertices, edges, faces, wires, shells and solids of ``shape``, and the genus of its boundary.

    The Euler characteristic of a closed surface cut into faces that are discs with holes is
    ``χ = V - E + Σ_f (2 - w_f)`` (a face with ``w_f`` wires is a disc with ``w_f - 1`` holes, its
    χ is ``2 - w_f``; a seam edge counts once); for one connected closed surface the genus is
    ``1 - χ/2``.  A plain tube is genus 1; every through-slit adds a handle.  ``genus`` is
    ``None`` when χ is odd (not one closed orientable surface).
    """
    from OCP.OCP.collections import (
        IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as IndexedMap,
    )
    from OCP.TopAbs import (
        TopAbs_EDGE,
        TopAbs_FACE,
        TopAbs_SHELL,
        TopAbs_SOLID,
        TopAbs_VERTEX,
        TopAbs_WIRE,
    )
    from OCP.TopExp import TopExp
    from OCP.TopoDS import TopoDS_Iterator

    def count(kind) -> int:
        m = IndexedMap()
        TopExp.MapShapes_s(shape, kind, m)
        return m.Extent()

    faces = IndexedMap()
    TopExp.MapShapes_s(shape, TopAbs_FACE, faces)
    chi_faces = 0
    for i in range(1, faces.Extent() + 1):
        w = 0
        it = TopoDS_Iterator(faces.FindKey(i))
        while it.More():
            w += it.Value().ShapeType() == TopAbs_WIRE
            it.Next()
        chi_faces += 2 - w
    V, E = count(TopAbs_VERTEX), count(TopAbs_EDGE)
    chi = V - E + chi_faces
    return {"vertices": V, "edges": E, "faces": faces.Extent(), "wires": count(TopAbs_WIRE),
            "shells": count(TopAbs_SHELL), "solids": count(TopAbs_SOLID), "euler": chi,
            "genus": 1 - chi // 2 if chi % 2 == 0 else None}


def hole_wires(shape, R_o: float, tol: float = 1e-7) -> int:
    """Holes in the outer skin: inner wires of the faces lying on the cylinder of radius ``R_o``."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepTools import BRepTools
    from OCP.Geom import Geom_CylindricalSurface
    from OCP.TopAbs import TopAbs_FACE, TopAbs_WIRE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    holes = 0
    ex = TopExp_Explorer(shape, TopAbs_FACE)
    while ex.More():
        f = TopoDS.Face(ex.Current())
        surf = BRep_Tool.Surface_s(f)
        if isinstance(surf, Geom_CylindricalSurface) and abs(surf.Radius() - R_o) <= tol:
            outer = BRepTools.OuterWire_s(f)
            wx = TopExp_Explorer(f, TopAbs_WIRE)
            while wx.More():
                holes += not wx.Current().IsSame(outer)
                wx.Next()
        ex.Next()
    return holes


def is_valid(shape) -> bool:
    """``BRepCheck`` of a solid, sub-shape by sub-shape: every face, then every shell, then the solids.

    Each face is analysed on its own by ``BRepCheck_Analyzer`` with geometric controls on: its
    vertices (in their edges and in the face), its edges (3D curve against each pcurve on the
    face, same parameter, ranges), its wires (closed, connected, not self-intersecting, ordered)
    and the face (wires inside the surface, not crossing one another).  Every edge lies on two
    faces, so it is checked against both of its pcurves.  Then each shell is checked closed and
    consistently oriented (``BRepCheck_Shell``).  For a solid of one shell (every tube) these are
    the checks ``BRepCheck_Analyzer`` of the whole solid runs; analysed face by face they take two
    thirds of the time (0.74 s against 1.08 s on the proximal inner tube, measured), the
    whole-shape analyser spending the rest revisiting vertices from every face around them.
    ``tests/test_step.py`` shows both agree, on valid solids and on broken ones.  A solid of
    several shells (voids: their nesting and orientation are the analyser's solid checks) and
    any other shape go to the whole-shape analyser.
    """
    from OCP.BRepCheck import BRepCheck_Analyzer, BRepCheck_NoError, BRepCheck_Shell
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS, TopoDS_Iterator

    solids = TopExp_Explorer(shape, TopAbs_SOLID)
    single = solids.More()
    while solids.More() and single:
        it = TopoDS_Iterator(solids.Current())
        shells = 0
        while it.More():
            shells += 1
            it.Next()
        single = shells == 1
        solids.Next()
    if not single:
        return bool(BRepCheck_Analyzer(shape, True, False).IsValid())
    faces = TopExp_Explorer(shape, TopAbs_FACE)
    if not faces.More():
        return False
    while faces.More():
        if not BRepCheck_Analyzer(faces.Current(), True, False).IsValid():
            return False
        faces.Next()
    shells = TopExp_Explorer(shape, TopAbs_SHELL)
    while shells.More():
        sh = BRepCheck_Shell(TopoDS.Shell(shells.Current()))
        if sh.Closed(False) != BRepCheck_NoError or sh.Orientation(False) != BRepCheck_NoError:
            return False
        shells.Next()
    return True


def shape_volume(shape) -> float:
    """Volume (mm³) of a shape from its exact surfaces (``BRepGProp``, its fixed-order Gauss rule)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props)
    return float(props.Mass())


def shape_bounds(shape) -> tuple[float, float, float, float, float, float]:
    """Tight axis-aligned bounds ``(xmin, ymin, zmin, xmax, ymax, zmax)`` of the exact geometry, mm.

    Planes and cylinders get their exact box (``BRepBndLib.Add``: analytic bounds plus the face
    tolerance); a B-spline face's box from its poles is loose (its control polygon bulges past
    the cylinder), so a B-spline face whose pole box reaches past the running box is measured
    again on the surface itself (``AddOptimal``).  The result equals ``AddOptimal`` of the whole
    shape at a third of its cost (1.1 s on the proximal outer tube, measured).
    """
    from OCP.Bnd import Bnd_Box
    from OCP.BRep import BRep_Tool
    from OCP.BRepBndLib import BRepBndLib
    from OCP.Geom import Geom_BSplineSurface
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    box = Bnd_Box()
    splines = []
    ex = TopExp_Explorer(shape, TopAbs_FACE)
    while ex.More():
        f = TopoDS.Face(ex.Current())
        if isinstance(BRep_Tool.Surface_s(f), Geom_BSplineSurface):
            splines.append(f)
        else:
            BRepBndLib.Add_s(f, box, False)
        ex.Next()
    for f in splines:
        loose = Bnd_Box()
        BRepBndLib.Add_s(f, loose, False)
        if box.IsVoid() or not _inside(loose, box):
            BRepBndLib.AddOptimal_s(f, box, False, False)
    lo, hi = box.CornerMin(), box.CornerMax()
    return (lo.X(), lo.Y(), lo.Z(), hi.X(), hi.Y(), hi.Z())


def _inside(a, b) -> bool:
    """Whether box ``a`` lies inside box ``b``."""
    alo, ahi, blo, bhi = a.CornerMin(), a.CornerMax(), b.CornerMin(), b.CornerMax()
    return (blo.X() <= alo.X() and blo.Y() <= alo.Y() and blo.Z() <= alo.Z()
            and ahi.X() <= bhi.X() and ahi.Y() <= bhi.Y() and ahi.Z() <= bhi.Z())


def check_shape(shape, *, R_o: float, length: float, N: int, volume_analytic: float,
                volume_rel: float = STEP_VOLUME_REL, bbox_abs: float = STEP_BBOX_ABS) -> dict:
    """The docs/model.md §8 ``step`` checks of one tube's shape (mm), with ``passed`` and details.

    ``valid``: :func:`is_valid` (``BRepCheck``, geometric controls on).  ``solids``: how many.
    ``volume`` (``BRepGProp``) against ``volume_analytic``: ``relative_error``.
    ``through_holes``: genus - 1 (:func:`topology_counts`); ``details.hole_wires`` counts the
    holes in the outer skin as a second opinion.  ``details.bounding_box``: the bounds against
    ``[-R_o, R_o]² × [0, length]``.  ``passed``: all of them within ``volume_rel`` / ``bbox_abs``
    and ``through_holes == hole_wires == N``.
    """
    valid = is_valid(shape)
    topo = topology_counts(shape)
    volume = shape_volume(shape)
    bounds = shape_bounds(shape)
    expected = (-R_o, -R_o, 0.0, R_o, R_o, length)
    bbox_err = max(abs(a - b) for a, b in zip(bounds, expected))
    through = None if topo["genus"] is None else int(topo["genus"]) - 1
    holes = hole_wires(shape, R_o)
    rel = (volume - volume_analytic) / volume_analytic
    passed = (valid and topo["solids"] == 1 and abs(rel) <= volume_rel and through == N and holes == N
              and bbox_err <= bbox_abs)
    return {
        "valid": valid,
        "solids": topo["solids"],
        "volume": volume,
        "volume_analytic": volume_analytic,
        "relative_error": rel,
        "through_holes": through,
        "passed": bool(passed),
        "details": {
            "N": N,
            "hole_wires": holes,
            "topology": topo,
            "tolerance": {"relative_error": volume_rel, "bounding_box": bbox_abs},
            "bounding_box": {"min": list(bounds[:3]), "max": list(bounds[3:]),
                             "expected_min": list(expected[:3]), "expected_max": list(expected[3:]),
                             "max_error": bbox_err},
        },
    }


def check_solid(ts, **kw) -> dict:
    """:func:`check_shape` of a :class:`catr_fab.mesh.brep.TubeSolid` against its own closed forms."""
    return check_shape(ts.shape, R_o=ts.R_o, length=ts.length, N=ts.N, volume_analytic=ts.volume_analytic, **kw)
