"""Triangle meshes of the cut tubes and of the straight assembly (docs/model.md §1, §4, §4.5).

How a tube is built
-------------------
The cut tube is built *directly* as a closed triangle mesh from its unrolled plate, not by
subtracting one warped cutter per slit (measurements in benchmarks/README.md: a boolean per slit costs ≈ 2 s for a
single 60-slit tube at 256 segments per turn).

* The unrolled outer surface ``(u, z)`` (``u`` arc length on the outer surface from the tube's
  own spine centre, ``z`` axial from the base end) is split into **columns** by lines
  ``u = const``.  The spine edges (the extreme ``u`` of the slit region) are column lines, so the
  uncut spine's corners are mesh vertices; each arc between them is divided evenly with an
  angular step ``Δφ`` whose chord deviates from the circle by at most ``chord`` mm on the outer
  surface: ``Δφ = 2 acos(1 - chord / R_o)``.  This is the resolution parameter.  A design
  tube's default is the same angular step on every tube, ``Δφ = 1°``
  (:data:`DEFAULT_ANGULAR_STEP`; chord ``R_o (1 - cos 0.5°)``, 15–32 nm on the paper's tubes):
  the relative errors of everything inspected depend on ``Δφ`` alone, so one absolute chord for
  all tubes (the smallest tube's) made the largest ≈ 1.5× finer than it needed.
* All ``N`` slits are congruent (slit ``k`` is slit 0 moved by ``k`` pitches), so the plate is a
  stack of ``N`` identical **cells** of one pitch each.  One cell — a rectangle ``2π R_o ×
  pitch`` minus slit 0 — is split into its columns and triangulated once (shapely +
  ``manifold3d.triangulate``); the cell's bottom and top rows hold exactly the column points,
  so cells stack conformingly and the whole pattern is a numpy translation of one cell.  The
  uncut base and tip sections are one quad per column.
* The plate triangles are mapped to the outer cylinder ``R_o`` and, reversed, to the inner
  cylinder ``R_i`` at the *same angle* ``φ = u / R_o`` (cuts are radial, docs/model.md §4); every slit
  boundary edge becomes a radial wall quad; the two ends are annulus caps.  The seam
  ``u = 0 ≡ 2π R_o`` lies on the spine centreline, where nothing is cut.
* The result is checked exactly by edge bookkeeping (closed, consistently oriented, connected,
  genus ``1 + N`` from the Euler characteristic; the result is kept in ``info["topology"]``
  so that :func:`catr_fab.mesh.inspection.inspect_tube` does not compute it again);
  ``validate="manifold"`` also hands it to ``manifold3d.Manifold`` (≈ 1 s per 850k triangles,
  the larger part of the cost otherwise), as ``catr-fab inspect`` does.  The exported arrays
  are our own, deterministic ones (not Manifold's reordering).

Float32 exports (STL) and near-coincident vertices: slit-outline vertices closer than
:data:`~catr_fab.tolerances.MESH_SNAP` to a column line are moved onto it, so that no two
distinct vertices are closer than that (``MESH_SNAP`` ≫ the float32 spacing at the tube's
length).

Frames: a tube mesh is in its segment's frame — axis ``z``, base end at ``z = 0``, the outer
tube's spine centre at ``φ = 0`` (+x) and the inner tube's at ``φ = π`` (-x) (docs/model.md §1).  The
assembly places each segment straight along ``z`` (see :func:`catr_fab.mesh.assembly.assembly_placement`).
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass, field

import numpy as np

from catr_fab import tolerances
from catr_fab.errors import GeometryError
from catr_fab.fabrication.arcs import sagitta, sagitta_step

__all__ = [
    "TubeMesh",
    "angular_step",
    "build_tube_mesh",
    "tube_mesh",
    "tube_region",
    "robot_meshes",
    "default_chord",
    "DEFAULT_ANGULAR_STEP",
    "DEFAULT_CHORD",
]

log = logging.getLogger("catr_fab")

TWO_PI = 2.0 * math.pi

#: Default resolution of a design tube: the angular step of its facets, rad (1°; see
#: :data:`catr_fab.tolerances.MESH_ANGULAR_STEP`).  Each tube gets the chord that gives it.
DEFAULT_ANGULAR_STEP = tolerances.MESH_ANGULAR_STEP

#: Default of :func:`build_tube_mesh` when called without a chord: 1° on R = 0.85 mm, mm.
DEFAULT_CHORD = sagitta(0.85, DEFAULT_ANGULAR_STEP)


@dataclass(frozen=True)
class TubeMesh:
    """A closed, oriented triangle mesh of one cut tube (mm).

    vertices : (n, 3) float64, mm.  faces : (m, 3) int64, counter-clockwise seen from outside.
    R_o, R_i, length : mm.  pattern_start : mm — ``z`` of the first slit cell (the base length).
    pitch : mm.  N : number of slits.  region_v : (v_min, v_max), mm — the axial extent of slit
    0's region relative to the pattern start (slit ``k``'s band is shifted by ``k`` pitches).
    chord : mm — the resolution it was built with.  segments_per_turn : number of columns.
    spine_angle : rad — polar angle of the spine centre.  genus : as measured when validated
    (Euler characteristic; manifold3d's with ``validate="manifold"``), -1 when not validated.
    """

    vertices: np.ndarray
    faces: np.ndarray
    R_o: float
    R_i: float
    length: float
    pattern_start: float
    pitch: float
    N: int
    region_v: tuple[float, float]
    chord: float
    segments_per_turn: int
    spine_angle: float
    genus: int
    name: str = ""
    info: dict = field(default_factory=dict)

    @property
    def n_triangles(self) -> int:
        return int(len(self.faces))

    def slit_band(self, k: int) -> tuple[float, float]:
        """Axial band ``(z0, z1)`` (mm) that slit ``k``'s region spans."""
        z = self.pattern_start + k * self.pitch
        return (z + self.region_v[0], z + self.region_v[1])

    def translated(self, dz: float) -> np.ndarray:
        """Vertices moved by ``dz`` along the axis (mm), for the assembly."""
        v = self.vertices.copy()
        v[:, 2] += dz
        return v


def angular_step(R_o: float, chord: float) -> float:
    """Largest angular step (rad) whose chord on radius ``R_o`` deviates by ≤ ``chord`` (mm).

    ``Δφ = 2 acos(1 - chord / R_o)`` (sagitta of a chord); ``π/2`` when ``chord ≥ R_o``.

    Examples
    --------
    >>> round(angular_step(1.0, 1.0 - math.cos(0.05)), 12)
    0.1
    """
    if not (chord > 0 and math.isfinite(chord)):
        raise GeometryError(f"chord = {chord!r} mm: must be a positive finite length")
    return sagitta_step(R_o, chord)


def _divide(a: float, b: float, step: float) -> np.ndarray:
    """Points ``a..b`` (inclusive) evenly spaced with spacing ≤ ``step``."""
    n = max(1, int(math.ceil((b - a) / step - 1e-9)))
    return np.linspace(a, b, n + 1)


def _columns(u_a: float, u_b: float, C: float, du: float) -> np.ndarray:
    """Column lines ``0 .. C`` with the spine edges ``u_a``, ``u_b`` among them."""
    parts = [_divide(0.0, u_a, du), _divide(u_a, u_b, du)[1:], _divide(u_b, C, du)[1:]]
    cols = np.concatenate(parts)
    cols[0], cols[-1] = 0.0, C
    return cols


def _snap_ring(ring: np.ndarray, cols: np.ndarray, snap: float) -> np.ndarray:
    """Move ring vertices within ``snap`` of a column line onto it; drop repeated vertices."""
    u = ring[:, 0].copy()
    j = np.clip(np.searchsorted(cols, u), 1, len(cols) - 1)
    lo, hi = cols[j - 1], cols[j]
    near_lo = np.abs(u - lo) <= snap
    near_hi = np.abs(u - hi) <= snap
    u = np.where(near_lo, lo, np.where(near_hi, hi, u))
    out = np.column_stack([u, ring[:, 1]])
    keep = np.any(out != np.roll(out, 1, axis=0), axis=1)
    return out[keep]


def _split_ring_at_columns(ring: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Insert the crossing points of every ring edge with every column line it crosses.

    The crossing points get ``u`` exactly equal to the column coordinate, so the two columns
    that share a line see the same vertices.
    """
    out = []
    m = len(ring)
    for i in range(m):
        a = ring[i]
        b = ring[(i + 1) % m]
        out.append(a)
        ua, ub = a[0], b[0]
        if ua == ub:
            continue
        lo, hi = (ua, ub) if ua < ub else (ub, ua)
        j0 = np.searchsorted(cols, lo, side="right")
        j1 = np.searchsorted(cols, hi, side="left")
        inside = cols[j0:j1]
        if len(inside) == 0:
            continue
        if ub < ua:
            inside = inside[::-1]
        t = (inside - ua) / (ub - ua)
        v = a[1] + t * (b[1] - a[1])
        out.extend(np.column_stack([inside, v]))
    return np.asarray(out, dtype=float)


def _cell_triangulation(region, pitch: float, C: float, du: float, snap: float):
    """Triangulate one pattern cell ``[0, C] × [0, pitch]`` minus the slit region.

    Returns ``(cols, P, T, hole_edges)``: column lines (M+1,), plate vertices (n, 2) in
    ``(u, v)``, triangles (m, 3) counter-clockwise in ``(u, v)``, and the directed boundary edges
    of the slit hole (h, 2) with the plate on their left.
    """
    import manifold3d
    import shapely
    from shapely.geometry import Polygon

    ext = np.asarray(region.exterior.coords)[:-1]
    u_a, u_b = float(ext[:, 0].min()), float(ext[:, 0].max())
    v_a, v_b = float(ext[:, 1].min()), float(ext[:, 1].max())
    if not (snap < u_a and u_b < C - snap):
        raise GeometryError(
            f"slit region spans u = {u_a:.6g}..{u_b:.6g} mm: it must stay inside the cut region, "
            f"clear of the seam u = 0 ≡ {C:.6g} mm on the spine centreline")
    if not (snap < v_a and v_b < pitch - snap):
        raise GeometryError(
            f"slit region spans v = {v_a:.6g}..{v_b:.6g} mm around its centre: it must lie inside one "
            f"pitch (0..{pitch:.6g} mm), otherwise neighbouring slits touch (no web between them)")
    cols = _columns(u_a, u_b, C, du)
    ring = _snap_ring(ext, cols, snap)
    ring = _split_ring_at_columns(ring, cols)
    hole = Polygon(ring)
    if not hole.is_valid:
        raise GeometryError("slit region is not a valid simple polygon after snapping to the mesh columns")
    # Vertices of the hole that lie exactly on each column line (for conformity below).
    on_line: dict[int, np.ndarray] = {}
    col_index = {float(c): j for j, c in enumerate(cols)}
    for j in np.unique(np.searchsorted(cols, ring[:, 0])):
        if j < len(cols):
            vs = ring[ring[:, 0] == cols[j], 1]
            if len(vs):
                on_line[int(j)] = np.unique(vs)

    pieces_pts = []
    tris = []
    base = 0
    j_lo = int(np.searchsorted(cols, u_a)) - 1
    j_hi = int(np.searchsorted(cols, u_b))
    cut_cols = np.arange(max(j_lo, 0), min(j_hi, len(cols) - 2) + 1)
    # one vectorised GEOS call for every cut column (the spine columns are plain rectangles)
    pieces = shapely.orient_polygons(shapely.difference(
        shapely.box(cols[cut_cols], 0.0, cols[cut_cols + 1], pitch), hole))
    piece_of = dict(zip(cut_cols.tolist(), pieces))
    for j in range(len(cols) - 1):
        c0, c1 = float(cols[j]), float(cols[j + 1])
        if j not in piece_of:              # spine column: a plain rectangle
            polys = [np.array([[c0, 0.0], [c1, 0.0], [c1, pitch], [c0, pitch]])]
            rings = [polys]
        else:
            piece = piece_of[j]
            geoms = getattr(piece, "geoms", [piece])
            rings = []
            for g in geoms:
                if g.is_empty:
                    continue
                rr = [np.asarray(g.exterior.coords)[:-1]] + [np.asarray(h.coords)[:-1] for h in g.interiors]
                rings.append([_conform(r, cols, col_index, on_line, pitch) for r in rr])
        for rr in rings:
            tri = manifold3d.triangulate([np.ascontiguousarray(r, dtype=float) for r in rr])
            tri = np.asarray(tri, dtype=np.int64)
            pts = np.concatenate(rr)
            pieces_pts.append(pts)
            tris.append(tri + base)
            base += len(pts)
    P = np.concatenate(pieces_pts)
    T = np.concatenate(tris)
    # Weld the pieces: vertices shared by neighbouring columns are bitwise identical.
    P, inv = np.unique(P, axis=0, return_inverse=True)
    T = inv.reshape(-1)[T]
    # Area check: no degenerate triangles (they would silently change the genus; measurements in benchmarks/README.md).
    a = P[T[:, 1]] - P[T[:, 0]]
    b = P[T[:, 2]] - P[T[:, 0]]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    if np.any(cross <= 0):
        bad = int(np.sum(cross <= 0))
        raise GeometryError(f"cell triangulation produced {bad} degenerate or flipped triangles")
    # Directed boundary edges used once: the cell's bottom/top rows and the slit hole.
    e = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    key = np.sort(e, axis=1)
    _, first, counts = np.unique(key, axis=0, return_index=True, return_counts=True)
    if np.any(counts > 2):
        raise GeometryError("cell triangulation is not manifold (an edge is shared by more than two triangles)")
    once = e[first[counts == 1]]
    on_rows = (P[once[:, 0], 1] == P[once[:, 1], 1]) & np.isin(P[once[:, 0], 1], (0.0, pitch))
    on_sides = (P[once[:, 0], 0] == P[once[:, 1], 0]) & np.isin(P[once[:, 0], 0], (0.0, C))
    hole_edges = once[~on_rows & ~on_sides]
    return cols, P, T, hole_edges


def _conform(r: np.ndarray, cols: np.ndarray, col_index: dict, on_line: dict, pitch: float) -> np.ndarray:
    """Insert into ring ``r`` the hole vertices lying on its column-line edges (no T-junctions)."""
    out = []
    m = len(r)
    for i in range(m):
        a = r[i]
        b = r[(i + 1) % m]
        out.append(a)
        if a[0] == b[0] and float(a[0]) in col_index:
            vs = on_line.get(col_index[float(a[0])])
            if vs is None:
                continue
            lo, hi = (a[1], b[1]) if a[1] < b[1] else (b[1], a[1])
            mid = vs[(vs > lo) & (vs < hi)]
            if len(mid):
                if b[1] < a[1]:
                    mid = mid[::-1]
                out.extend(np.column_stack([np.full(len(mid), a[0]), mid]))
    return np.asarray(out, dtype=float)


def build_tube_mesh(R_o: float, R_i: float, length: float, pattern_start: float, region, pitch: float,
                    N: int, *, chord: float = DEFAULT_CHORD, spine_angle: float = 0.0, name: str = "",
                    validate: bool = True) -> TubeMesh:
    """Closed mesh of a tube of ``N`` congruent through-slits (docs/model.md §4.5).

    Parameters
    ----------
    R_o, R_i : float, mm — outer and inner radius.
    length : float, mm — whole tube length (base + pattern + tip).
    pattern_start : float, mm — ``z`` where the patterned section (cell of slit 0) starts.
    region : shapely Polygon — slit 0's removed region in pattern coordinates ``(u, v)`` mm
        (``u`` arc length on the outer surface from the spine centre, ``0 < u < 2π R_o``; ``v``
        axial from the pattern start, ``0 < v < pitch``).  Slit ``k`` is it moved by ``k·pitch``.
    pitch : float, mm — ``d_s + d_g``.
    N : int — number of slits.
    chord : float, mm — maximum chord error (sagitta) on the outer surface; sets the angular step.
    spine_angle : float, rad — polar angle of the spine centre (0 outer, π inner; docs/model.md §1).
    validate : ``True`` (exact topology check in numpy: closed, oriented, connected, genus
        ``1 + N``), ``"manifold"`` (also build a ``manifold3d.Manifold``: status and genus) or
        ``False``.

    Returns
    -------
    TubeMesh

    Raises
    ------
    GeometryError
        Region outside its cell, pattern longer than the tube, or a mesh that manifold3d rejects.
    """
    if not (0.0 <= R_i < R_o):
        raise GeometryError(f"radii R_o = {R_o!r}, R_i = {R_i!r} mm: need 0 <= R_i < R_o")
    if R_i == 0.0:
        raise GeometryError("R_i = 0: a solid rod has no wall to cut; the mesh builder needs a tube")
    if not (isinstance(N, (int, np.integer)) and N >= 0):
        raise GeometryError(f"N = {N!r}: must be a non-negative integer")
    end = pattern_start + N * pitch
    if pattern_start < 0 or end > length + tolerances.GEOMETRY_ABS:
        raise GeometryError(
            f"pattern z = {pattern_start:.6g}..{end:.6g} mm does not fit the tube length {length:.6g} mm "
            f"(N pitch = {N * pitch:.6g} mm)")
    # A tip land thinner than the vertex snap is round-off of N·pitch = L: the pattern ends at
    # the tube end (no sliver strip of zero-height triangles).
    if length - end < tolerances.MESH_SNAP:
        end = length
    C = TWO_PI * R_o
    dphi = angular_step(R_o, chord)
    du = dphi * R_o
    snap = tolerances.MESH_SNAP

    if N > 0:
        cols, P, T, hole_edges = _cell_triangulation(region, pitch, C, du, snap)
        v_min, v_max = region.bounds[1], region.bounds[3]
    else:
        cols = _divide(0.0, C, du)
        P = np.zeros((0, 2))
        T = np.zeros((0, 3), dtype=np.int64)
        hole_edges = np.zeros((0, 2), dtype=np.int64)
        v_min = v_max = 0.0
    M = len(cols) - 1                      # columns per turn = vertices per row (seam welded)

    # Rows of column points: base end, the N+1 cell boundaries, tip end.
    rows_z = []
    if pattern_start > 0 or N == 0:
        rows_z.append(0.0)
    cell_row0 = len(rows_z)
    if N > 0:
        rows_z.extend(pattern_start + np.arange(N + 1) * pitch)
        rows_z[-1] = end                       # the pattern's end, snapped to the tube end above
    if end < length or N == 0:
        rows_z.append(length)
    rows_z = np.asarray(rows_z, dtype=float)
    R = len(rows_z)

    # Local cell vertex classes.
    if N > 0:
        bottom = P[:, 1] == 0.0
        top = P[:, 1] == pitch
        interior = ~(bottom | top)
        col_of = np.searchsorted(cols, P[:, 0])
        row_cols_b = np.sort(P[bottom, 0])
        row_cols_t = np.sort(P[top, 0])
        if not (np.array_equal(row_cols_b, cols) and np.array_equal(row_cols_t, cols)):
            raise GeometryError("cell rows do not match the column points (the slit touches its cell boundary)")
        if np.any(np.isin(P[interior, 0], (0.0, C))):
            raise GeometryError("a slit vertex lies on the seam u = 0")
        n_int = int(interior.sum())
        int_idx = np.cumsum(interior) - 1
    else:
        n_int = 0

    n_row_verts = R * M
    n_surf = n_row_verts + N * n_int       # vertices per surface (outer, inner)

    # --- 2D coordinates (u, z) of one surface's vertices.
    uz = np.empty((n_surf, 2))
    uz[:n_row_verts, 0] = np.tile(cols[:M], R)
    uz[:n_row_verts, 1] = np.repeat(rows_z, M)
    if N > 0 and n_int:
        Pi = P[interior]
        ks = np.arange(N)
        uz[n_row_verts:, 0] = np.tile(Pi[:, 0], N)
        uz[n_row_verts:, 1] = (pattern_start + ks[:, None] * pitch + Pi[None, :, 1]).reshape(-1)

    faces = []
    # --- pattern cells, outer surface.
    if N > 0:
        ks = np.arange(N)
        colm = col_of % M                  # seam weld: u = C is u = 0
        # local -> global index per cell k: shape (N, n_local)
        loc = np.empty((N, len(P)), dtype=np.int64)
        loc[:, bottom] = (cell_row0 + ks)[:, None] * M + colm[bottom][None, :]
        loc[:, top] = (cell_row0 + ks + 1)[:, None] * M + colm[top][None, :]
        loc[:, interior] = n_row_verts + ks[:, None] * n_int + int_idx[interior][None, :]
        cell_faces = loc[:, T].reshape(-1, 3)
        faces.append(cell_faces)                               # outer, CCW in (u, z) = outward
        faces.append(cell_faces[:, ::-1] + n_surf)             # inner, reversed
        # walls: edge a->b with the plate on its left; wall normal points into the hole.
        ea = loc[:, hole_edges[:, 0]].reshape(-1)
        eb = loc[:, hole_edges[:, 1]].reshape(-1)
        oa, ob, ia, ib = ea, eb, ea + n_surf, eb + n_surf
        faces.append(np.column_stack([oa, ia, ib]))
        faces.append(np.column_stack([oa, ib, ob]))
    # --- uncut strips (base, tip): one quad per column between consecutive plain rows.
    j = np.arange(M)
    jn = (j + 1) % M
    if N == 0:
        plain = [(0, 1)]
    else:
        plain = [(0, 1)] if cell_row0 == 1 else []
        if R - 1 > cell_row0 + N:
            plain.append((R - 2, R - 1))
    for r0, r1 in plain:
        a, b, c, d = r0 * M + j, r0 * M + jn, r1 * M + jn, r1 * M + j
        quad = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
        faces.append(quad)
        faces.append(quad[:, ::-1] + n_surf)
    # --- end caps (annuli): bottom normal -z, top +z.
    ob, ib = 0 * M + j, 0 * M + j + n_surf
    obn, ibn = 0 * M + jn, 0 * M + jn + n_surf
    faces.append(np.column_stack([ob, ib, ibn]))
    faces.append(np.column_stack([ob, ibn, obn]))
    top_r = (R - 1) * M
    ot, it, otn, itn = top_r + j, top_r + j + n_surf, top_r + jn, top_r + jn + n_surf
    faces.append(np.column_stack([ot, itn, it]))
    faces.append(np.column_stack([ot, otn, itn]))
    F = np.concatenate(faces).astype(np.int64)

    # --- 3D vertices: outer then inner, same directions (radial cuts).  On a column line a vertex
    # lies on the circle, between two (a slit-outline vertex) on their chord at the same fraction:
    # the mesh is exactly the plate on the faceted cylinders (docs/model.md §4.5).
    u = uz[:, 0]
    j = np.clip(np.searchsorted(cols, u, side="right") - 1, 0, M - 1)
    ua, ub = cols[j], cols[j + 1]
    t = (u - ua) / (ub - ua)
    pa, pb = ua / R_o + spine_angle, ub / R_o + spine_angle
    cph = (1.0 - t) * np.cos(pa) + t * np.cos(pb)
    sph = (1.0 - t) * np.sin(pa) + t * np.sin(pb)
    V = np.empty((2 * n_surf, 3))
    V[:n_surf, 0] = R_o * cph
    V[:n_surf, 1] = R_o * sph
    V[n_surf:, 0] = R_i * cph
    V[n_surf:, 1] = R_i * sph
    V[:n_surf, 2] = uz[:, 1]
    V[n_surf:, 2] = uz[:, 1]

    genus, topo = _validate(V, F, 1 + N, name, validate)
    return TubeMesh(vertices=V, faces=F, R_o=float(R_o), R_i=float(R_i), length=float(length),
                    pattern_start=float(pattern_start), pitch=float(pitch), N=int(N),
                    region_v=(float(v_min), float(v_max)), chord=float(chord), segments_per_turn=int(M),
                    spine_angle=float(spine_angle), genus=int(genus), name=name,
                    info={"angular_step_max": dphi, "spine_step": _spine_step(cols, R_o, N),
                          "cell_triangles": int(len(T)),
                          "cell_hole_edges": int(len(hole_edges)), "topology": topo})


def _spine_step(cols: np.ndarray, R_o: float, N: int) -> float:
    """Angular step (rad) of the columns in the spine (the arc across the seam)."""
    if N == 0:
        return float(np.max(np.diff(cols)) / R_o)
    return float((cols[1] - cols[0]) / R_o)


def _validate(V: np.ndarray, F: np.ndarray, expected_genus: int, name: str, how) -> tuple[int, dict | None]:
    """Check the mesh is a closed, oriented, connected surface of genus ``1 + N``.

    ``how``: ``True``/``"topology"`` — exact edge bookkeeping in numpy
    (:func:`catr_fab.mesh.topology.topology`: every directed edge once, its reverse once; genus
    from the Euler characteristic), ≈ 0.1 s per 850k triangles; ``"manifold"`` — additionally
    build a ``manifold3d.Manifold`` (status, genus), ≈ 1 s per 850k triangles; ``False`` — skip.
    Returns ``(genus, topology dict)``, ``(-1, None)`` when skipped.
    """
    if how is False:
        return -1, None
    from catr_fab.mesh.topology import topology

    what = name or "tube"
    topo = topology(V, F)
    if not (topo["closed"] and topo["oriented"] and topo["components"] == 1):
        raise GeometryError(f"{what}: the mesh is not one closed oriented surface ({topo})")
    genus = int(topo["genus"])
    if how == "manifold":
        import manifold3d

        mesh = manifold3d.Mesh64(vert_properties=np.array(V, dtype=np.float64, order="C"),
                                 tri_verts=np.array(F, dtype=np.uint64, order="C"))
        man = manifold3d.Manifold(mesh)
        status = man.status()
        if status != manifold3d.Error.NoError:
            raise GeometryError(f"{what}: manifold3d rejected the mesh: {status}")
        genus = int(man.genus())
    if genus != expected_genus:
        raise GeometryError(f"{what}: mesh genus {genus}, expected 1 + N = {expected_genus}")
    return genus, topo


# ------------------------------------------------------------------------ design wrappers


def default_chord(R_o: float) -> float:
    """Chord (sagitta, mm) of the default angular step on a tube of outer radius ``R_o`` (mm).

    ``R_o (1 - cos(Δφ/2))`` with ``Δφ`` = :data:`DEFAULT_ANGULAR_STEP`: 32 nm on the paper's
    proximal outer tube (R_o = 0.85 mm), 15 nm on its distal inner tube (0.4 mm).

    Examples
    --------
    >>> round(angular_step(0.4, default_chord(0.4)) / DEFAULT_ANGULAR_STEP, 12)
    1.0
    """
    return sagitta(float(R_o), DEFAULT_ANGULAR_STEP)


def tube_region(tube, length: float, chord: float | None = None):
    """Slit 0's removed region of a design tube (docs/model.md §4), arcs flattened to ``chord`` mm.

    ``chord=None``: the tube's default chord (:func:`default_chord`).
    """
    from catr_fab.fabrication import pattern

    return pattern.slit_region(tube, length, 0, chord=default_chord(tube.R_o) if chord is None else chord)


def tube_mesh(segment, which: str, *, chord: float | None = None, validate: bool = True,
              cache: bool = True) -> TubeMesh:
    """Mesh of one design tube in its segment's frame (docs/model.md §1: outer spine at φ = 0, inner at π).

    ``chord`` (mm): the maximum chord error (sagitta) of the facets on the outer surface;
    ``None`` (default): the tube's :func:`default_chord`, i.e. the same angular step
    :data:`DEFAULT_ANGULAR_STEP` on every tube — the relative errors of the inspected
    quantities depend on the angular step alone (≈ Δφ²/6 for areas, Δφ²/3 for second
    moments), so one absolute chord for all tubes would make the largest tube ≈ 2× finer than
    the smallest needs.  The slit region comes from :func:`catr_fab.fabrication.pattern.slit_region` with
    the same chord as the cylinder, so the chord bounds the mesh's deviation from the designed
    surface everywhere.  Meshing is deterministic, so the last few meshes are memoised (the
    arrays are read-only): a build, its report and repeated builds in one process mesh each
    tube once.  ``cache=False`` builds without keeping it (the build's shipped and inspected
    meshes, each used once: memory stays at one tube's worth per thread).
    """
    c = default_chord(segment.tube(which).R_o) if chord is None else float(chord)
    if not cache:   # a mesh used once (written, or inspected and dropped) need not stay in memory
        return _tube_mesh_cached.__wrapped__(segment, which, c, validate)
    return _tube_mesh_cached(segment, which, c, validate)


@functools.lru_cache(maxsize=8)
def _tube_mesh_cached(segment, which: str, chord: float, validate) -> TubeMesh:
    from catr_fab.fabrication import pattern

    tube = segment.tube(which)
    L = segment.length
    s = tube.slits
    region = tube_region(tube, L, chord)
    total = pattern.tube_total_length(tube, L)
    m = build_tube_mesh(tube.R_o, tube.R_i, total, tube.base_length, region, s.pitch, s.N,
                        chord=chord, spine_angle=0.0 if which == "outer" else math.pi,
                        name=f"{segment.name}-{which}", validate=validate)
    m.vertices.setflags(write=False)
    m.faces.setflags(write=False)
    return m


def robot_meshes(robot, *, chord: float | None = None, validate: bool = True) -> dict[str, TubeMesh]:
    """Every tube of a design, keyed ``<segment>-<tube>``, proximal outer first (``chord`` as
    :func:`tube_mesh` takes it)."""
    return {f"{seg.name}-{which}": tube_mesh(seg, which, chord=chord, validate=validate)
            for seg, which, _ in robot.tubes()}
