"""Checks of an exact B-rep solid, measured with OCP on the shape itself (docs/step.md "Checks").

Every number comes from the B-rep, not from the construction that made it: ``BRepCheck`` for
validity, ``BRepGProp`` for the volume, the topology's Euler characteristic for the genus (one
handle per through-slit), the hole wires of the outer cylinder, and the bounds of the exact
surfaces.  :func:`check_solid` compares them with the tube's closed forms
(:func:`catr_fab.mesh.brep.analytic_volume`, OD × OD × length).
"""

from __future__ import annotations

import math

from catr_fab.tolerances import STEP_BBOX_ABS, STEP_VOLUME_REL

__all__ = ["check_shape", "check_solid", "hole_wires", "is_valid", "placed_faces", "shape_bounds", "shape_volume",
           "topology_counts", "translation"]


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


def placed_faces(shape):
    """The faces of ``shape`` grouped by the face they place:
    ``[(face, places, shifts, others), ...]``.

    A face that a solid holds at several places (the cells of a tube, docs/step.md) is one
    ``TopoDS_Face`` (its ``TShape``) with a ``TopLoc_Location`` per place.  ``face`` is the first
    occurrence; each group keeps one orientation (a face used both ways is two groups).
    ``shifts, others``: the places split by :func:`_translations`.
    """
    from OCP.OCP.collections import (
        IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as IndexedMap,
    )
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS

    plain = TopLoc_Location()
    seen = IndexedMap()
    groups: dict = {}
    ex = TopExp_Explorer(shape, TopAbs_FACE)
    while ex.More():
        f = TopoDS.Face(ex.Current())
        key = (seen.Add(f.Located(plain)), int(f.Orientation()))
        if key in groups:
            groups[key][1].append(f.Location())
        else:
            groups[key] = (f, [f.Location()])
        ex.Next()
    return [(f, places, *_translations(places)) for f, places in groups.values()]


def translation(location) -> tuple[float, float, float] | None:
    """The translation ``(dx, dy, dz)`` (mm) a ``TopLoc_Location`` applies, ``(0, 0, 0)`` for the
    identity, or ``None`` when it does more than translate."""
    from OCP.gp import gp_TrsfForm

    t = location.Transformation()
    if location.IsIdentity() or t.Form() == gp_TrsfForm.gp_Translation:
        v = t.TranslationPart()
        return (v.X(), v.Y(), v.Z())
    return None


def _translations(places) -> tuple[list[tuple[float, float, float]], list]:
    """``places`` split into their translations (:func:`translation`) and the other places."""
    moves = [translation(p) for p in places]
    return [m for m in moves if m is not None], [p for p, m in zip(places, moves) if m is None]


def _rigid(location) -> bool:
    """Whether a location moves a shape without deforming it (no scale, no mirror)."""
    t = location.Transformation()
    return abs(t.ScaleFactor() - 1.0) <= 1e-12 and not t.IsNegative()


def is_valid(shape, groups=None) -> bool:
    """``BRepCheck`` of a solid: every distinct face once, then every shell, then the solids.

    Each face is analysed by ``BRepCheck_Analyzer`` with geometric controls on: its vertices (in
    their edges and in the face), its edges (3D curve against each pcurve on the face, same
    parameter, ranges), its wires (closed, connected, not self-intersecting, ordered) and the
    face (wires inside the surface, not crossing one another).  Every edge lies on two faces, so
    it is checked against both of its pcurves.  A face the solid holds at several places (one
    ``TShape``, a location per place: the cells of a tube, docs/step.md) is analysed at its first
    place only: every other place is the same face moved rigidly (checked), and each of these
    controls is a distance or a parameter, which a rigid motion keeps.  Then each shell, with
    every face at every place, is checked closed and consistently oriented (``BRepCheck_Shell``:
    every edge used twice, once each way).  For a solid of one shell these are the checks
    ``BRepCheck_Analyzer`` of the whole solid runs, which analyses every place again (1.2 s on the
    proximal inner tube against 0.1 s, measured); ``tests/test_step.py`` shows both agree, on
    valid solids and on broken ones.  A solid of several shells (voids: their nesting and
    orientation are the analyser's solid checks) and any other shape go to the whole-shape
    analyser.  ``groups``: :func:`placed_faces` of ``shape``, when already made.
    """
    from OCP.BRepCheck import BRepCheck_Analyzer, BRepCheck_NoError, BRepCheck_Shell
    from OCP.TopAbs import TopAbs_SHELL, TopAbs_SOLID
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
    groups = placed_faces(shape) if groups is None else groups
    if not groups:
        return False
    for face, places, _shifts, _others in groups:
        if not all(_rigid(p) for p in places):
            return False
        if not BRepCheck_Analyzer(face, True, False).IsValid():
            return False
    shells = TopExp_Explorer(shape, TopAbs_SHELL)
    while shells.More():
        sh = BRepCheck_Shell(TopoDS.Shell(shells.Current()))
        if sh.Closed(False) != BRepCheck_NoError or sh.Orientation(False) != BRepCheck_NoError:
            return False
        shells.Next()
    return True


def shape_volume(shape, groups=None) -> float:
    """Volume (mm³) of a closed shape from its exact surfaces, BRepGProp's fixed-order Gauss rule.

    The volume is the sum over the faces of the cone each one spans from the origin,
    ``c(f) = (1/3) ∫_f P · n dA`` (``BRepGProp_Vinert``, what ``BRepGProp.VolumeProperties``
    sums).  A face placed at several translations ``t_k`` (the cells of a tube, docs/step.md) is
    integrated at its first place only, because ``c`` is affine in the translation:
    ``c(f + t) = c(f) + t · A_f / 3`` with the face's vector area ``A_f = ∫ n dA``, and
    ``t · A_f / 3 = Σ_a t_a (c(f) - c_a(f))`` where ``c_a`` is the cone from the unit point on
    axis ``a``.  So a face costs two or three integrations however often it occurs; the Gauss
    rule is linear in its integrand, so the sum equals ``VolumeProperties`` of the whole shape to
    round-off (``tests/test_step.py``).  A place that is not a translation is integrated as it is.
    ``groups``: :func:`placed_faces` of ``shape``, when already made.
    """
    from OCP.BRepGProp import BRepGProp_Domain, BRepGProp_Face, BRepGProp_Vinert
    from OCP.gp import gp_Pnt
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS, TopoDS_Iterator

    def cone(face, apex) -> float:
        face = TopoDS.Face(face)
        bf = BRepGProp_Face(face, True)
        if TopoDS_Iterator(face).More():
            return BRepGProp_Vinert(bf, BRepGProp_Domain(face), apex).Mass()
        return BRepGProp_Vinert(bf, apex).Mass()

    origin, units = gp_Pnt(0.0, 0.0, 0.0), (gp_Pnt(1.0, 0.0, 0.0), gp_Pnt(0.0, 1.0, 0.0), gp_Pnt(0.0, 0.0, 1.0))
    plain = TopLoc_Location()
    total = 0.0
    for face, _places, shifts, others in (placed_faces(shape) if groups is None else groups):
        total += sum(cone(face.Located(p), origin) for p in others)
        if shifts:
            home = face.Located(plain)
            c0 = cone(home, origin)
            total += len(shifts) * c0
            for a in range(3):
                s = sum(t[a] for t in shifts)
                if s != 0.0:
                    total += s * (c0 - cone(home, units[a]))
    return float(total)


def shape_bounds(shape, groups=None) -> tuple[float, float, float, float, float, float]:
    """Tight axis-aligned bounds ``(xmin, ymin, zmin, xmax, ymax, zmax)`` of the exact geometry, mm.

    Planes and cylinders get their exact box (``BRepBndLib.Add``: analytic bounds plus the face
    tolerance); a B-spline face's box from its poles is loose (its control polygon bulges past
    the cylinder), so a B-spline face whose pole box reaches past the running box is measured
    again on the surface itself (``AddOptimal``).  The result equals ``AddOptimal`` of the whole
    shape at a third of its cost (1.1 s on the proximal outer tube, measured).  A face placed at
    several translations (``groups`` of :func:`placed_faces`) is measured once and its box moved
    to each place: the box of a translated face is the translated box.
    """
    from OCP.Bnd import Bnd_Box
    from OCP.BRep import BRep_Tool
    from OCP.BRepBndLib import BRepBndLib
    from OCP.Geom import Geom_BSplineSurface
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS

    lo, hi = [math.inf] * 3, [-math.inf] * 3

    def corners(face, optimal=False):
        b = Bnd_Box()
        (BRepBndLib.AddOptimal_s(face, b, False, False) if optimal else BRepBndLib.Add_s(face, b, False))
        p, q = b.CornerMin(), b.CornerMax()
        return (p.X(), p.Y(), p.Z()), (q.X(), q.Y(), q.Z())

    def add(c, shifts):
        for t in shifts:
            for a in range(3):
                lo[a] = min(lo[a], c[0][a] + t[a])
                hi[a] = max(hi[a], c[1][a] + t[a])

    def inside(c, shifts):
        return all(lo[a] <= c[0][a] + t[a] and c[1][a] + t[a] <= hi[a] for t in shifts for a in range(3))

    plain = TopLoc_Location()
    splines = []
    for face, _places, shifts, others in (placed_faces(shape) if groups is None else groups):
        todo = [(TopoDS.Face(face.Located(plain)), shifts)] if shifts else []
        todo += [(TopoDS.Face(face.Located(p)), [(0.0, 0.0, 0.0)]) for p in others]
        for f, at in todo:
            if isinstance(BRep_Tool.Surface_s(f, TopLoc_Location()), Geom_BSplineSurface):
                splines.append((f, at))
            else:
                add(corners(f), at)
    for f, at in splines:
        if lo[0] == math.inf or not inside(corners(f), at):
            add(corners(f, optimal=True), at)
    return (lo[0], lo[1], lo[2], hi[0], hi[1], hi[2])


def check_shape(shape, *, R_o: float, length: float, N: int, volume_analytic: float,
                volume_rel: float = STEP_VOLUME_REL, bbox_abs: float = STEP_BBOX_ABS) -> dict:
    """The docs/model.md §8 ``step`` checks of one tube's shape (mm), with ``passed`` and details.

    ``valid``: :func:`is_valid` (``BRepCheck``, geometric controls on).  ``solids``: how many.
    ``volume`` (``BRepGProp``) against ``volume_analytic``: ``relative_error``.
    ``through_holes``: genus - 1 (:func:`topology_counts`); ``details.hole_wires`` counts the
    holes in the outer skin as a second opinion.  ``details.bounding_box``: the bounds against
    ``[-R_o, R_o]² × [0, length]``.  ``analyzer``: OCC's boolean pre-check
    (:func:`catr_fab.mesh.brep_analyzer.analyse`: curves on surfaces, small edges, continuity,
    faces rebuilt from their edges).  ``passed``: all of them within ``volume_rel`` /
    ``bbox_abs``, ``through_holes == hole_wires == N`` and no analyser fault.
    """
    from catr_fab.mesh.brep_analyzer import analyse

    groups = placed_faces(shape)
    valid = is_valid(shape, groups)
    analyser = analyse(shape, faces=[g[0] for g in groups])
    topo = topology_counts(shape)
    volume = shape_volume(shape, groups)
    bounds = shape_bounds(shape, groups)
    expected = (-R_o, -R_o, 0.0, R_o, R_o, length)
    bbox_err = max(abs(a - b) for a, b in zip(bounds, expected))
    through = None if topo["genus"] is None else int(topo["genus"]) - 1
    holes = hole_wires(shape, R_o)
    rel = (volume - volume_analytic) / volume_analytic
    passed = (valid and topo["solids"] == 1 and abs(rel) <= volume_rel and through == N and holes == N
              and bbox_err <= bbox_abs and analyser["passed"])
    return {
        "valid": valid,
        "solids": topo["solids"],
        "volume": volume,
        "volume_analytic": volume_analytic,
        "relative_error": rel,
        "through_holes": through,
        "analyzer": analyser,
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
