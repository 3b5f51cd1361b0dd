"""The unrolled unit cell of a patterned tube, triangulated (docs/stiffness.md §2).

One slit pitch of a tube, drawn in the pattern coordinates of docs/model.md §4.1: ``u`` is arc
length on the **outer** surface from the tube's own spine centre, ``v`` the axial position.  The
cell is one pitch long, ``0 ≤ v ≤ d_s + d_g``, around slit 0 (centred at ``v = (d_s+d_g)/2``);
its two axial edges run through the web, where the tube is whole.  Because every cut is radial,
this triangulation extruded through the wall (:mod:`catr_fab.physics.fe.volume`) conforms to every
slit face exactly.

**Half a cell.**  The slit wave is mirror-symmetric about the plane of the spine and the
anti-spine (docs/model.md §4.2: the coupling residual is shared equally by the two ends), so only
``0 ≤ u ≤ π R_o`` is meshed, from the spine centre to the anti-spine, where the slit crosses
the middle of a plateau (``n`` odd: a top plateau; even: a bottom one) and is cut there; the two
edges ``u = 0`` and ``u = π R_o`` lie in the mirror plane.  Loads in the spine plane (axial,
bending) are symmetric about it and the others (lateral bending, torsion) antisymmetric
(:mod:`catr_fab.physics.fe.homogenise`).

The slit boundary is given to the mesher as what it is, lines and circular arcs (the exact
contour of :func:`catr_fab.fabrication.pattern.slit_contour`), so every boundary node lies on the
exact cut.  Meshing is by gmsh (Frontal-Delaunay) with a size field that is finest at the slit's
round ends where it meets the spine (where the peak strain is), fine at the dovetail corners,
coarser along the straight slit sides and coarsest in the web and spine.  The two axial edges are
meshed periodically (same ``u`` on both) and, for the closed ring, so are ``u = 0`` and
``u = 2π R_o``: the cell's faces then match node for node, which the periodic conditions need.

Three kinds of cell: ``"cut"`` (the tube), ``"plain"`` (the same tube uncut) and ``"strip"``
(the spine sector alone, ``|u| ≤ β R_o / 2``): the last two have closed forms to check against.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from catr_fab.design.model import Tube
from catr_fab.errors import GeometryError
from catr_fab.fabrication import arcs
from catr_fab.fabrication.pattern import PatternError

__all__ = ["Sizing", "CellMesh", "KINDS", "cell_mesh", "cell_bounds"]

#: Cell kinds: the cut tube, the same tube uncut, the spine sector alone.
KINDS = ("cut", "plain", "strip")

#: gmsh keeps global state: one triangulation at a time in this process.
_GMSH_LOCK = threading.Lock()

#: Coordinates closer than this (mm) are the same node when matching periodic edges: gmsh places
#: periodic nodes by the exact translation, so they agree to rounding (~1e-15 mm).
_MATCH = 1e-9


@dataclass(frozen=True, slots=True)
class Sizing:
    """Target element edge lengths of the cell triangulation (mm).

    end : at the slit's round ends (the spine roots).  arc : at the dovetail corners.
    side : along the straight slit sides.  far : in the web and the spine.
    reach : distance from the slit (mm) over which the size grows from the slit's sizes to
        ``far``; linear in between.

    :meth:`scaled` multiplies every size and keeps ``reach``, so the whole size field scales by
    one factor: the meshes of a ladder are refined systematically, as Richardson extrapolation
    needs.
    """

    end: float
    arc: float
    side: float
    far: float
    reach: float

    def scaled(self, factor: float) -> "Sizing":
        """Every size times ``factor``; the reach stays."""
        return Sizing(self.end * factor, self.arc * factor, self.side * factor, self.far * factor, self.reach)


@dataclass(frozen=True)
class CellMesh:
    """A triangulated unit cell in pattern coordinates (docs/model.md §4.1).

    uv : (n, 2) float, mm — node ``(u, v)``; every node is used by a triangle.
    triangles : (m, 3) int — counter-clockwise in ``(u, v)``.
    kind : one of :data:`KINDS`.
    width : mm — ``u`` extent of the half cell (``π R_o``, or the strip's ``β R_o / 2``).
    v0, v1 : mm — axial bounds of the cell (one pitch apart).
    bottom, top : (k,) int — nodes on ``v = v0`` and their partners on ``v = v1`` (same ``u``).
    """

    uv: np.ndarray
    triangles: np.ndarray
    kind: str
    width: float
    v0: float
    v1: float
    bottom: np.ndarray
    top: np.ndarray

    @property
    def pitch(self) -> float:
        return self.v1 - self.v0


def cell_bounds(tube: Tube) -> tuple[float, float]:
    """Axial bounds ``(0, d_s + d_g)`` of the cell around slit 0 (mm), checked to cut no slit.

    Slit 0 spans ``v_0 ± (d_h + d_s)/2`` about ``v_0 = (d_s + d_g)/2`` (docs/model.md §4.2); the
    cell's edges stay in the web while the web ``d_s + d_g - d_h - d_s`` is positive.
    """
    s = tube.slits
    pitch = s.pitch
    if not s.web > 0:
        raise PatternError(f"tube od {tube.od:g} mm: web between slits d_g - d_h = {s.web:.6g} mm is not positive: "
                            "neighbouring slits overlap axially and no unit cell of one pitch has whole-tube edges "
                            "(docs/model.md §4.3)")
    return 0.0, pitch


class _Gmsh:
    """A gmsh model for one triangulation; initialises gmsh only if nobody else has."""

    def __enter__(self):
        import gmsh

        _GMSH_LOCK.acquire()
        self.gmsh = gmsh
        self.owner = not gmsh.isInitialized()
        if self.owner:
            gmsh.initialize(readConfigFiles=False, interruptible=False)
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)  # one thread: the same mesh on every run
        gmsh.model.add("catr_fab_cell")
        return gmsh

    def __exit__(self, *exc):
        try:
            self.gmsh.model.remove()
            if self.owner:
                self.gmsh.finalize()
        finally:
            _GMSH_LOCK.release()
        return False


def _threshold(field, curves, size_min, size_max, reach, sampling):
    d = field.add("Distance")
    field.setNumbers(d, "CurvesList", curves)
    field.setNumber(d, "Sampling", sampling)
    t = field.add("Threshold")
    field.setNumber(t, "InField", d)
    field.setNumber(t, "SizeMin", size_min)
    field.setNumber(t, "SizeMax", size_max)
    field.setNumber(t, "DistMin", 0.0)
    field.setNumber(t, "DistMax", reach)
    return t


def _half_slit(tube: Tube, length: float, W2: float):
    """The slit contour up to the anti-spine ``u = W2``: points, bulges, and where it is cut.

    Returns ``(P, B, i_up, i_low)``: the contour's vertices and bulges, and the indices of the two
    straight sides that cross ``u = W2`` (the upper side, run toward ``-u``, and the lower, run
    toward ``+u``; the contour is counter-clockwise).
    """
    from catr_fab.fabrication.pattern import slit_contour

    contour = slit_contour(tube, length, 0)
    P, B = contour.points, contour.bulges
    m = len(P)
    nxt = np.roll(np.arange(m), -1)
    straight = B == 0.0
    up = np.flatnonzero(straight & (P[:, 0] > W2) & (P[nxt, 0] < W2))
    low = np.flatnonzero(straight & (P[:, 0] < W2) & (P[nxt, 0] > W2))
    if len(up) != 1 or len(low) != 1 or abs(P[up[0], 1] - P[nxt[up[0]], 1]) > _MATCH \
            or abs(P[low[0], 1] - P[nxt[low[0]], 1]) > _MATCH:
        raise PatternError(f"tube od {tube.od:g} mm: the slit does not cross the anti-spine u = π R_o on one "
                            "straight plateau per side, so the mirror-symmetric half cell cannot be cut "
                            "(docs/model.md §4.2)")
    return P, B, int(up[0]), int(low[0])


def cell_mesh(tube: Tube, length: float, sizing: Sizing, kind: str = "cut", refine: int = 0) -> CellMesh:
    """Triangulate the half unit cell of ``tube`` (docs/stiffness.md §2).

    Parameters
    ----------
    tube : Tube — its pattern comes from :func:`catr_fab.fabrication.pattern.slit_contour`.
    length : float, mm — the segment's patterned length ``L``.
    sizing : Sizing — target element sizes.
    kind : ``"cut"`` | ``"plain"`` | ``"strip"``.
    refine : how many times the triangulation is then split uniformly (each triangle into four).

    Raises
    ------
    PatternError
        (bad input) When the slits overlap axially (no whole-tube cell edge) or the slit does not
        cross the anti-spine on a plateau; or any error of the pattern itself.
    GeometryError
        When the periodic edges of the mesh do not match (a meshing failure).
    """
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}: expected one of {KINDS}")
    v0, v1 = cell_bounds(tube)
    W2 = tube.slits.beta * tube.R_o / 2.0 if kind == "strip" else math.pi * tube.R_o
    with _Gmsh() as gmsh:
        g = gmsh.model.geo
        c = [g.addPoint(0.0, v0, 0), g.addPoint(W2, v0, 0), g.addPoint(W2, v1, 0), g.addPoint(0.0, v1, 0)]
        bottom, top, left = g.addLine(c[0], c[1]), g.addLine(c[3], c[2]), g.addLine(c[0], c[3])
        sides, corners, ends = [], [], []
        if kind == "cut":
            P, B, i_up, i_low = _half_slit(tube, length, W2)
            m = len(P)
            q_up = g.addPoint(W2, float(P[i_up, 1]), 0)
            q_low = g.addPoint(W2, float(P[i_low, 1]), 0)
            # the contour from q_up (on side i_up) round the spine end to q_low (on side i_low)
            order = [(i_up + 1 + k) % m for k in range((i_low - i_up - 1) % m)]
            tags = {i: g.addPoint(float(P[i, 0]), float(P[i, 1]), 0) for i in order + [(order[-1] + 1) % m]}
            path = [(g.addLine(q_up, tags[order[0]]), "side")]
            for i in order:
                j = (i + 1) % m
                if B[i] == 0.0:
                    path.append((g.addLine(tags[i], tags[j]), "side"))
                    continue
                a = arcs.arc(P[i], P[j], float(B[i]))
                centre, phi = a.centre, a.sweep
                ct = g.addPoint(float(centre[0]), float(centre[1]), 0)
                if abs(phi) > 0.75 * math.pi:  # gmsh arcs must sweep less than π: split the round end
                    R = float(np.linalg.norm(P[i] - centre))
                    am = math.atan2(P[i][1] - centre[1], P[i][0] - centre[0]) + phi / 2.0
                    mid = g.addPoint(float(centre[0] + R * math.cos(am)), float(centre[1] + R * math.sin(am)), 0)
                    path += [(g.addCircleArc(tags[i], ct, mid), "end"), (g.addCircleArc(mid, ct, tags[j]), "end")]
                else:
                    path.append((g.addCircleArc(tags[i], ct, tags[j]), "corner"))
            path.append((g.addLine(tags[(order[-1] + 1) % m], q_low), "side"))
            r_low, r_up = g.addLine(c[1], q_low), g.addLine(q_up, c[2])
            # material on the left: bottom, up the mirror to the slit, back along the slit round the
            # spine end (the contour reversed), up the mirror again, top, down the spine centre
            loop = [bottom, r_low] + [-t for t, _ in reversed(path)] + [r_up, -top, -left]
            for t, k in path:
                {"side": sides, "corner": corners, "end": ends}[k].append(t)
        else:
            loop = [bottom, g.addLine(c[1], c[2]), -top, -left]
        g.addPlaneSurface([g.addCurveLoop(loop)])
        g.synchronize()
        gmsh.model.mesh.setPeriodic(1, [top], [bottom], [1, 0, 0, 0, 0, 1, 0, v1 - v0, 0, 0, 1, 0, 0, 0, 0, 1])
        f = gmsh.model.mesh.field
        fields = []
        if kind == "cut":
            fields.append(_threshold(f, sides, sizing.side, sizing.far, sizing.reach, 400))
            fields.append(_threshold(f, corners, sizing.arc, sizing.far, sizing.reach, 40))
            fields.append(_threshold(f, ends, sizing.end, sizing.far, sizing.reach, 40))
        else:
            cst = f.add("MathEval")
            f.setString(cst, "F", repr(float(sizing.far)))
            fields.append(cst)
        mn = f.add("Min")
        f.setNumbers(mn, "FieldsList", fields)
        f.setAsBackgroundMesh(mn)
        for key, value in (("Mesh.MeshSizeExtendFromBoundary", 0), ("Mesh.MeshSizeFromPoints", 0),
                           ("Mesh.MeshSizeFromCurvature", 0), ("Mesh.Algorithm", 6)):
            gmsh.option.setNumber(key, value)
        gmsh.model.mesh.generate(2)
        for _ in range(refine):
            gmsh.model.mesh.refine()
        node_tags, xyz, _ = gmsh.model.mesh.getNodes()
        _, tri_nodes = gmsh.model.mesh.getElementsByType(2)
    node_tags = np.asarray(node_tags, dtype=np.int64)
    uv = np.asarray(xyz, dtype=float).reshape(-1, 3)[:, :2]
    index = np.full(int(node_tags.max()) + 1, -1, dtype=np.int64)
    index[node_tags] = np.arange(len(node_tags))
    tri = index[np.asarray(tri_nodes, dtype=np.int64).reshape(-1, 3)]
    return _finish(uv, tri, kind, W2, v0, v1)


def _finish(uv, tri, kind, W2, v0, v1) -> CellMesh:
    """Drop unused nodes (arc centres), orient the triangles, pair the axial edges."""
    used = np.zeros(len(uv), dtype=bool)
    used[tri.ravel()] = True
    keep = np.flatnonzero(used)
    new = np.full(len(uv), -1, dtype=np.int64)
    new[keep] = np.arange(len(keep))
    tri = new[tri]
    uv = uv[keep]
    a, b, c = uv[tri[:, 0]], uv[tri[:, 1]], uv[tri[:, 2]]
    cw = ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])) < 0
    tri[cw] = tri[cw][:, [0, 2, 1]]
    bottom = np.flatnonzero(np.abs(uv[:, 1] - v0) < _MATCH)
    top = np.flatnonzero(np.abs(uv[:, 1] - v1) < _MATCH)
    bottom = bottom[np.argsort(uv[bottom, 0])]
    top = top[_pair(uv[top, 0], uv[bottom, 0], "axial edges v = 0 / v = pitch")]
    return CellMesh(uv=uv, triangles=tri, kind=kind, width=W2, v0=v0, v1=v1, bottom=bottom, top=top)


def _pair(ref: np.ndarray, other: np.ndarray, what: str) -> np.ndarray:
    """Index ``j`` with ``ref[j[i]] == other[i]`` (to :data:`_MATCH`), or GeometryError."""
    if len(ref) != len(other):
        raise GeometryError(f"cell mesh: {what} carry {len(ref)} and {len(other)} nodes: the periodic mesh does not match")
    order = np.argsort(ref)
    pos = np.clip(np.searchsorted(ref[order], other), 0, len(ref) - 1)
    lo = np.clip(pos - 1, 0, len(ref) - 1)
    pick = np.where(np.abs(ref[order][lo] - other) < np.abs(ref[order][pos] - other), lo, pos)
    j = order[pick]
    if len(other) and np.max(np.abs(ref[j] - other)) > _MATCH:
        raise GeometryError(f"cell mesh: {what} nodes differ by up to {np.max(np.abs(ref[j] - other)):.3g} mm")
    return j
