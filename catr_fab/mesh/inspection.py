r"""Inspection of a closed tube mesh, against the analytic integrals when the design is known.

See docs/model.md §4.5 (what it compares with), §2 (the integrals), §8 (the ``inspect`` JSON keys).
Works on any triangle mesh (vertices + faces, e.g. read from a file another tool wrote); the tube
frame is assumed: axis ``z`` through ``x = y = 0``, base end at ``z = 0`` (the frame
:mod:`catr_fab.mesh.build` writes).
Everything is measured on the vertex and face arrays alone, in numpy (no knowledge of how the
mesh was built); ``manifold3d=True`` adds manifold3d's own acceptance, genus and volume as a
second opinion (the ``inspect`` command does; ≈ 1 s per 850k triangles, so the build does not).

Measured
--------
* ``watertight``: finite vertices, and every edge shared by exactly two faces that traverse it
  in opposite directions (a closed, consistently oriented 2-manifold surface; with
  ``manifold3d=True`` manifold3d must accept the mesh too).
* ``genus``: ``(2 - χ)/2`` per connected component from the Euler characteristic
  ``χ = V - E + F``, summed; a tube with ``N`` through-slits has ``1 + N``.
* ``volume``: divergence theorem, ``Σ a·(b × c)/6`` over the faces (about the bounding-box
  centre, which keeps the sum free of cancellation).
* ``sections.spine`` — the **through-slit section** of a slit: the material that joins the two
  sides of the slit, i.e. the intersection ``∩ S(z)`` of the mesh's planar sections over the
  slit's axial band ``z0 < z < z1``.  A single slice is not enough: a dovetail slit's
  mid-plane crosses its flanks and leaves tenon pieces (measured; docs/model.md §4.3).  It is computed
  exactly, without sampling heights, from

      ∩_{z0<z<z1} S(z)  =  S(z_ref)  \  π(∂M ∩ {z0 < z < z1})     (up to sets of zero area),

  where ``S(z_ref)`` is the section at any height inside the band and ``π`` the projection on
  the ``xy`` plane of the part of every mesh face inside the band.  Proof: a point ``x`` of
  ``S(z_ref)`` belongs to every section of the band unless the vertical segment
  ``{x} × (z0, z1)`` leaves the solid somewhere, and it can only do so through the boundary
  ``∂M``, i.e. through a face whose projection contains ``x``; conversely a face crossed in the
  band has solid on one side and void on the other, so some section of the band misses the
  points just beside it.  Vertical faces project to segments (no area) and are skipped; a face
  is clipped to the slab before it is projected (a convex polygon of 3–5 corners).  The union
  of the projections and the difference are Clipper2 booleans (manifold3d ``CrossSection``) on
  coordinates scaled by a power of two to ≈ 1e6, so that Clipper's fixed 1e-8 grid does not
  move the spine's centroid (it did by 8 nm unscaled, 1e-5 of ``I_bend``).  An earlier version
  intersected the sections at every vertex height in the band; that is only an upper bound in
  general (between two vertex heights a section's vertices move linearly, but a point can
  leave and re-enter the section, e.g. in a twisted prism), and it cost 300+ slices per slit.
  The moments (Green's theorem, :func:`catr_fab.physics.sections.polygon_moments`) are expressed in
  the spine's frame: ``neutral_offset`` = distance of the centroid from the axis, ``I_bend`` =
  second moment about the centroid along the radial direction through it, ``I_lateral`` =
  along the tangential direction (= ``∫ y² dA`` about the tube axis of docs/model.md §2 when the spine
  is centred on a radius).
* ``sections.annulus.I``: a slice through the rigid base (tip land when there is no base; the
  mesh's mid-height without a design), ``I = (∫x̄² + ∫ȳ²)/2`` about its centroid (half the polar
  moment, which a faceted annulus shares between both axes).  Slices are taken at heights
  where no vertex lies (a height on a vertex is moved up by ≤ 1e-9 of the mesh height), so
  every face crossing the plane contributes one segment and the segments chain into rings
  through the edges they cross.

Analytic (with a design): docs/model.md §2 spine integrals; ``π/4 (R_o⁴ - R_i⁴)``; volume = annulus ×
length minus ``N`` slit volumes, each ``A/R_o · (R_o² - R_i²)/2`` for the region's exact area
``A`` (:func:`catr_fab.fabrication.pattern.region_area`) — a region drawn on the outer surface and cut
radially removes that wedge.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from catr_fab import tolerances
from catr_fab.errors import GeometryError
from catr_fab.mesh.facets import Facets, faceted_annulus, faceted_spine, faceted_volume, facets_of_ring, wrap_angle
from catr_fab.mesh.topology import mesh_volume, topology
from catr_fab.physics.sections import annulus_area, annulus_moment, polygon_moments, spine_section

__all__ = [
    "TubeReference",
    "tube_reference",
    "section_rings",
    "through_slit_section",
    "slice_moments",
    "inspect_mesh",
    "inspect_tube",
]


@dataclass(frozen=True)
class TubeReference:
    """What inspection needs to know about the designed tube (mm, rad).

    bands : ((z0, z1), ...) — axial band of each slit in the tube frame.
    rigid_z : height of the rigid-section slice.
    """

    name: str
    R_o: float
    R_i: float
    beta: float
    N: int
    length: float
    region_area: float
    bands: tuple[tuple[float, float], ...]
    rigid_z: float
    centre: float = 0.0
    tube: object = None
    segment_length: float = 0.0

    def analytic(self) -> dict:
        """The docs/model.md §8 ``analytic`` block of the smooth tube: volume, spine (docs/model.md §2)
        and annulus integrals."""
        s = spine_section(self.R_o, self.R_i, self.beta)
        a = self.R_o**2 - self.R_i**2
        volume = float(annulus_area(self.R_o, self.R_i)) * self.length - self.N * self.region_area / self.R_o * a / 2.0
        return self._block(volume, {"area": s.area, "neutral_offset": s.neutral_offset, "I_lateral": s.I_lateral,
                                    "I_bend": s.I_bend}, float(annulus_moment(self.R_o, self.R_i)))

    def faceted(self, facets: Facets) -> dict:
        """The same block for the design faceted at the mesh's own corner angles
        (:mod:`catr_fab.mesh.facets`; docs/model.md §4.5)."""
        if self.tube is None:
            raise GeometryError(f"{self.name}: a faceted reference needs the design tube (give against='smooth')")
        from catr_fab.fabrication import pattern

        spine = _frame_moments([faceted_spine(self.R_o, self.R_i, self.beta, facets, self.centre)])
        ann = polygon_moments(faceted_annulus(self.R_o, self.R_i, facets, self.centre))
        region = pattern.slit_region(self.tube, self.segment_length, 0, chord=facets.chord)
        volume = faceted_volume(self.R_o, self.R_i, self.length, self.N, region, facets)
        return self._block(volume, {k: spine[k] for k in ("area", "neutral_offset", "I_lateral", "I_bend")},
                           (ann.I_xx + ann.I_yy) / 2.0)

    def _block(self, volume: float, spine: dict, annulus_I: float) -> dict:
        return {
            "watertight": True,
            "genus": 1 + self.N,
            "volume": volume,
            "sections": {"spine": {**spine, "angle": float(wrap_angle(self.centre))}, "annulus": {"I": annulus_I}},
        }


def tube_reference(segment, which: str, *, beta: float | None = None) -> TubeReference:
    """The reference of a design tube; ``beta`` overrides the spine angle of the analytic side.

    The bands come from :func:`catr_fab.fabrication.pattern.slit_region` (slit 0's ``v`` extent, shifted by
    ``k`` pitches, offset by the base length).
    """
    from catr_fab.fabrication import pattern

    tube = segment.tube(which)
    L = segment.length
    s = tube.slits
    region = pattern.slit_region(tube, L, 0)
    _, v0, _, v1 = region.bounds
    zb = tube.base_length
    bands = tuple((zb + k * s.pitch + v0, zb + k * s.pitch + v1) for k in range(s.N))
    total = pattern.tube_total_length(tube, L)
    if tube.base_length > 0:
        rigid = tube.base_length / 2.0
    elif tube.tip_length > 0:
        rigid = total - tube.tip_length / 2.0
    else:
        # No lands: the full annulus still runs below the first slit, half a web deep
        # (v0 = web/2 > 0 for every design whose slits do not overlap).
        if v0 <= 0:
            raise GeometryError(f"{segment.name}.{which}: no uncut ring to slice for the annulus check "
                                "(no base or tip land, and the first slit starts at the pattern's edge)")
        rigid = zb + v0 / 2.0
    return TubeReference(name=f"{segment.name}-{which}", R_o=tube.R_o, R_i=tube.R_i,
                         beta=float(s.beta if beta is None else beta), N=s.N, length=total,
                         region_area=pattern.region_area(tube), bands=bands, rigid_z=rigid,
                         centre=0.0 if which == "outer" else math.pi, tube=tube, segment_length=L)


@dataclass(frozen=True)
class _Indexed:
    """A mesh with its per-face corner heights, computed once for all slices of one inspection."""

    V: np.ndarray
    F: np.ndarray
    Fz: np.ndarray       # (m, 3) corner heights
    zmin: np.ndarray     # (m,)
    zmax: np.ndarray     # (m,)

    @classmethod
    def of(cls, vertices, faces) -> "_Indexed":
        V = np.asarray(vertices, dtype=np.float64)
        F = np.asarray(faces, dtype=np.int64)
        Fz = V[:, 2][F]
        a, b, c = Fz[:, 0], Fz[:, 1], Fz[:, 2]     # (elementwise: far faster than .min(axis=1))
        return cls(V, F, Fz, np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c))


def _generic_height(heights: np.ndarray, z: float, span: float) -> float:
    """``z`` itself when no vertex lies there, else ``z`` moved up by ≤ 1e-9 ``span``."""
    if not np.any(heights == z):
        return float(z)
    above = heights[heights > z]
    below = heights[heights < z]
    step = 1e-9 * max(span, 1e-300)
    if len(above):
        return float(z + min(step, (above.min() - z) / 2.0))
    return float(z - min(step, (z - below.max()) / 2.0)) if len(below) else float(z)


def section_rings(vertices: np.ndarray, faces: np.ndarray, z: float, *, face_z: np.ndarray | None = None) -> list:
    """Rings of the planar section at height ``z`` of a closed oriented mesh (mm).

    ``z`` must not be the height of a vertex of a face that crosses it (callers pick such
    heights).  Every face with corners on both sides contributes one segment, from its edge
    that goes down through the plane to the one that goes up (this orientation puts the
    solid on the left for outward normals: outer boundaries counter-clockwise, holes
    clockwise, as :func:`catr_fab.physics.sections.polygon_moments` wants); a crossing point is computed
    once per undirected edge, so neighbouring faces share it bitwise, and the segments chain
    through the edges they share.

    Parameters
    ----------
    vertices : (n, 3) float, mm.  faces : (m, 3) int — may be any subset of a closed mesh's
        faces that contains every face crossing ``z``.
    face_z : (m, 3) float, optional — ``vertices[faces, 2]`` when already at hand.

    Returns
    -------
    list of (k, 2) float arrays, mm, in the order the chaining finds them (deterministic).

    Raises
    ------
    GeometryError
        When the segments do not close into rings (the mesh is not closed around ``z``).
    """
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64)
    Fz = V[:, 2][F] if face_z is None else face_z
    above = Fz > z
    cnt = above.sum(axis=1)
    sel = np.nonzero((cnt == 1) | (cnt == 2))[0]
    if len(sel) == 0:
        return []
    T, A = F[sel], above[sel]
    Tn, An = T[:, [1, 2, 0]], A[:, [1, 2, 0]]
    r = np.arange(len(sel))
    kd = np.argmax(A & ~An, axis=1)          # edge i → i+1 going down through the plane
    ku = np.argmax(~A & An, axis=1)          # ... going up
    n = len(V)
    da, db = T[r, kd], Tn[r, kd]
    ua, ub = T[r, ku], Tn[r, ku]
    dlo, dhi = np.minimum(da, db), np.maximum(da, db)
    dkey = dlo * n + dhi
    ukey = np.minimum(ua, ub) * n + np.maximum(ua, ub)
    order = np.argsort(dkey, kind="stable")
    pos = np.minimum(np.searchsorted(dkey[order], ukey), len(order) - 1)
    nxt = order[pos]
    if not np.array_equal(dkey[nxt], ukey):
        raise GeometryError(f"the section at z = {z:.9g} mm does not close (the mesh is open there)")
    zl, zh = V[dlo, 2], V[dhi, 2]
    t = (z - zl) / (zh - zl)
    P = V[dlo, :2] + t[:, None] * (V[dhi, :2] - V[dlo, :2])
    seen = np.zeros(len(sel), dtype=bool)
    nxt_l = nxt.tolist()
    rings = []
    for s in range(len(sel)):
        if seen[s]:
            continue
        idx = []
        i = s
        while not seen[i]:
            seen[i] = True
            idx.append(i)
            i = nxt_l[i]
        rings.append(P[idx])
    return rings


def _clipped_projections(V: np.ndarray, F: np.ndarray, z0: float, z1: float) -> list:
    """``xy`` projections (counter-clockwise convex polygons) of the faces' parts in ``z0 ≤ z ≤ z1``.

    Faces whose projection has no area (vertical faces) are left out.  The clipped part of a
    triangle is convex and its corners are the triangle's corners inside the slab plus the
    crossings of its edges with the two planes; a non-vertical face projects one-to-one, so
    sorting those corners by angle about their mean gives the projected polygon.  Crossing
    points are computed from each edge's lower-index end, so faces sharing an edge share them.
    """
    P = V[F]
    d1 = P[:, 1, :2] - P[:, 0, :2]
    d2 = P[:, 2, :2] - P[:, 0, :2]
    keep = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) != 0.0
    F, P = F[keep], P[keep]
    if len(F) == 0:
        return []
    Tz = P[:, :, 2]
    cands = [P[:, :, :2]]
    valid = [(Tz >= z0) & (Tz <= z1)]
    r = np.arange(len(F))
    for i, j in ((0, 1), (1, 2), (2, 0)):
        first = F[:, i] < F[:, j]
        ia = np.where(first, i, j)
        ib = np.where(first, j, i)
        Pa, Pb = P[r, ia], P[r, ib]
        za, zb = Pa[:, 2], Pb[:, 2]
        for h in (z0, z1):
            cross = (za - h) * (zb - h) < 0
            t = np.where(cross, (h - za) / np.where(cross, zb - za, 1.0), 0.0)
            cands.append((Pa[:, :2] + t[:, None] * (Pb[:, :2] - Pa[:, :2]))[:, None, :])
            valid.append(cross[:, None])
    C = np.concatenate(cands, axis=1)              # (m, 9, 2)
    ok = np.concatenate(valid, axis=1)             # (m, 9)
    cnt = ok.sum(axis=1)
    mean = (C * ok[:, :, None]).sum(axis=1) / np.maximum(cnt, 1)[:, None]
    ang = np.arctan2(C[:, :, 1] - mean[:, None, 1], C[:, :, 0] - mean[:, None, 0])
    ang = np.where(ok, ang, np.inf)
    C = np.take_along_axis(C, np.argsort(ang, axis=1, kind="stable")[:, :, None], axis=1)
    out = []
    for k in (3, 4, 5):
        rows = cnt == k
        if np.any(rows):
            out.extend(C[rows, :k])
    return out


def _clipper_scale(arrays) -> float:
    """Power of two that brings coordinates to ≈ 1e6 (Clipper2 rounds to a fixed 1e-8 grid and
    holds int64 coordinates: ≈ 1e14 grid units stay far inside its range)."""
    m = max((float(np.abs(a).max()) for a in arrays if len(a)), default=1.0)
    return 2.0 ** math.floor(math.log2(1e6 / m)) if m > 0 else 1.0


def _frame_moments(rings) -> dict:
    """Area, neutral offset, I_lateral, I_bend of a section in its centroid's radial frame."""
    pm = polygon_moments(rings)
    cx, cy = pm.centroid
    d = math.hypot(cx, cy)
    e = (cx / d, cy / d) if d > 0 else (1.0, 0.0)
    t = (-e[1], e[0])
    return {"area": pm.area, "neutral_offset": d, "I_lateral": pm.central_along(t), "I_bend": pm.central_along(e),
            "angle": math.atan2(cy, cx), "centroid": [cx, cy]}


def through_slit_section(vertices: np.ndarray, faces: np.ndarray, band: tuple[float, float], *,
                         _index: _Indexed | None = None) -> tuple[dict, dict]:
    """Moments of the intersection of all planar sections over ``band`` (see the module doc).

    Parameters
    ----------
    vertices : (n, 3) float, mm.  faces : (m, 3) int — a closed, oriented mesh.
    band : (z0, z1), mm — the slit's axial extent.

    Returns
    -------
    (moments, info) — the docs/model.md §8 spine keys (+ ``centroid``); ``info`` = ``{"z_ref",
    "faces_projected"}``.

    Raises
    ------
    GeometryError
        When nothing connects the two sides (the tube is cut through) or no face lies in the band.
    """
    import manifold3d

    X = _index if _index is not None else _Indexed.of(vertices, faces)
    z0, z1 = float(band[0]), float(band[1])
    sel = np.nonzero((X.zmax > z0) & (X.zmin < z1))[0]
    if len(sel) == 0 or not z1 > z0:
        raise GeometryError(f"no mesh face lies in the band z = {z0:.6g}..{z1:.6g} mm")
    Fb, Fzb = X.F[sel], X.Fz[sel]
    # S(z_ref) at the middle of the widest gap between the vertex heights inside the band.
    h = np.unique(Fzb)
    grid = np.concatenate([[z0], h[(h > z0) & (h < z1)], [z1]])
    g = int(np.argmax(np.diff(grid)))
    z_ref = float((grid[g] + grid[g + 1]) / 2.0)
    rings = section_rings(X.V, Fb, z_ref, face_z=Fzb)
    shadows = _clipped_projections(X.V, Fb, z0, z1)
    s = _clipper_scale(rings)
    section = manifold3d.CrossSection([np.ascontiguousarray(r * s) for r in rings])
    if shadows:
        shadow = manifold3d.CrossSection([np.ascontiguousarray(p * s) for p in shadows])
        section = section - shadow
    if section.is_empty():
        raise GeometryError(f"nothing connects the two sides of the slit in z = {z0:.6g}..{z1:.6g} mm: "
                            "the tube is cut through")
    polys = [np.asarray(p, dtype=float) / s for p in section.to_polygons()]
    return _frame_moments(polys), {"z_ref": z_ref, "faces_projected": int(len(shadows))}


def _slice(X: _Indexed, z: float) -> tuple[float, list]:
    """The height used and the rings of the slice at ``z`` (moved off a vertex height)."""
    span = float(X.V[:, 2].max() - X.V[:, 2].min()) if len(X.V) else 1.0
    sel = np.nonzero((X.zmax >= z) & (X.zmin <= z))[0]
    zg = _generic_height(X.Fz[sel], float(z), span)
    sel = np.nonzero((X.zmax > zg) & (X.zmin < zg))[0]
    rings = section_rings(X.V, X.F[sel], zg, face_z=X.Fz[sel])
    if not rings:
        raise GeometryError(f"the mesh has no material at z = {z:.6g} mm")
    return zg, rings


def slice_moments(vertices: np.ndarray, faces: np.ndarray, z: float, *, _index: _Indexed | None = None) -> dict:
    """Area and ``I = J/2`` (half the polar moment about the centroid) of the slice at ``z``.

    A height on a vertex is moved up by at most 1e-9 of the mesh height (the section is
    continuous in ``z`` away from horizontal faces); the height used is returned as ``z``.
    """
    X = _index if _index is not None else _Indexed.of(vertices, faces)
    return _ring_moments(*_slice(X, z))


def _ring_moments(zg: float, rings) -> dict:
    pm = polygon_moments(rings)
    return {"z": zg, "area": pm.area, "I": (pm.I_xx + pm.I_yy) / 2.0, "I_x": pm.I_yy, "I_y": pm.I_xx}


def _manifold3d_opinion(V: np.ndarray, F: np.ndarray) -> dict:
    """manifold3d's acceptance, genus and volume of the mesh (an independent second opinion)."""
    import manifold3d

    # Mesh64 needs writable C-contiguous arrays (measured; docs/model.md §4.3): always pass copies.
    mesh = manifold3d.Mesh64(vert_properties=np.array(V, dtype=np.float64, order="C"),
                             tri_verts=np.array(F, dtype=np.uint64, order="C"))
    man = manifold3d.Manifold(mesh)
    st = man.status()
    ok = st == manifold3d.Error.NoError
    # .name, not str(): manifold3d 4 prints the enum as prose ("No error").
    return {"status": st.name, "ok": bool(ok), "genus": int(man.genus()) if ok else None,
            "volume": float(man.volume()) if ok else None}


def _rel(measured, analytic):
    return (measured - analytic) / abs(analytic)


def inspect_mesh(vertices: np.ndarray, faces: np.ndarray, reference: TubeReference | None = None, *,
                 slits="ends", rtol: float = tolerances.MESH_CHECK_REL, manifold3d: bool = False,
                 topology_result: dict | None = None, against: str = "faceted") -> dict:
    """Inspect a closed tube mesh; compare with ``reference`` when given (docs/model.md §8 ``inspect``).

    Parameters
    ----------
    vertices : (n, 3) float, mm.  faces : (m, 3) int.
    reference : TubeReference or None.
    slits : ``"ends"`` (first, middle, last slit), ``"middle"``, ``"all"`` or a sequence of slit indices whose
        through-slit sections are measured; the reported spine values are those of the slit
        with the largest relative error.
    rtol : relative tolerance of the comparison (default 2e-4).
    manifold3d : also require manifold3d to accept the mesh and record its genus and volume.
    against : ``"faceted"`` (default) compares with the design faceted at the mesh's own corner
        angles (:mod:`catr_fab.mesh.facets`), ``"smooth"`` with the smooth integrals of
        docs/model.md §2 (a convergence check: the error is then the faceting's, ≈ Δφ²/6).
    topology_result : :func:`topology` of these very arrays when already computed (the mesh
        builder validates with it), to avoid doing it twice.

    Returns
    -------
    dict with ``watertight``, ``genus``, ``volume``, ``sections`` (``spine``, ``annulus``),
    ``analytic``, ``relative_error`` (the same keys), ``passed``, ``failures`` (one sentence per
    quantity outside its rule), ``tolerance``, ``reference``
    (which reference, and the facets measured: segments per turn, angular steps, chord) and
    details.  The spine's ``angle`` is its centroid's polar angle (rad); its relative error is
    the angular difference over π (a spine on the wrong side gives 1).
    """
    if against not in ("faceted", "smooth"):
        raise ValueError(f"against = {against!r}: must be 'faceted' or 'smooth'")
    V = np.asarray(vertices, dtype=float)
    F = np.asarray(faces, dtype=np.int64)
    topo = topology(V, F) if topology_result is None else topology_result
    finite = bool(np.all(np.isfinite(V)))
    watertight = bool(topo["closed"] and topo["oriented"] and finite)
    details = {"vertices": int(len(V)), "triangles": int(len(F)), "components": topo["components"],
               "closed": topo["closed"], "oriented": topo["oriented"], "finite": finite,
               "frame": "tube axis z through x = y = 0, base end at z = 0, mm"}
    if manifold3d and watertight:
        opinion = _manifold3d_opinion(V, F)
        details["manifold3d"] = opinion
        watertight = opinion["ok"]
    volume = mesh_volume(V, F)   # divergence theorem (meaningless when not closed)
    out = {
        "watertight": watertight,
        "genus": topo["genus"],
        "volume": volume,
        "sections": {"spine": None, "annulus": None},
        "analytic": None,
        "relative_error": None,
        "passed": None,
        "tolerance": rtol,
        "reference": None,
        "details": details,
    }
    if not watertight:
        if reference is not None:
            out["passed"] = False
            out["failures"] = [_not_watertight(details)]
        return out
    X = _Indexed.of(V, F)
    zmin, zmax = float(V[:, 2].min()), float(V[:, 2].max())
    rigid_z = reference.rigid_z if reference is not None else (zmin + zmax) / 2.0
    z_ann, rings = _slice(X, rigid_z)     # the rings too: the faceted reference reads its corners
    ann = _ring_moments(z_ann, rings)
    out["sections"]["annulus"] = {"I": ann["I"]}
    details["annulus_slice"] = {"z": ann["z"], "area": ann["area"], "I_x": ann["I_x"], "I_y": ann["I_y"]}
    if reference is None:
        return out

    if against == "faceted":
        facets = facets_of_ring(rings, reference.R_o, reference.R_i, reference.centre)
        analytic = reference.faceted(facets)
        out["reference"] = {"kind": "faceted", "slice_z": z_ann, **facets.summary()}
    else:
        analytic = reference.analytic()
        out["reference"] = {"kind": "smooth"}
    N = reference.N
    if slits == "ends":
        ks = sorted({0, N // 2, N - 1}) if N > 0 else []
    elif slits == "middle":
        ks = [N // 2] if N > 0 else []
    elif slits == "all":
        ks = list(range(N))
    else:
        ks = sorted({int(k) for k in slits})
        bad = [k for k in ks if not 0 <= k < N]
        if bad:
            raise GeometryError(f"slit indices {bad} outside 0..{N - 1}")
    spine_an = analytic["sections"]["spine"]
    worst = None
    per_slit = []
    for k in ks:
        mom, info = through_slit_section(V, F, reference.bands[k], _index=X)
        err = {key: _rel(mom[key], spine_an[key]) for key in spine_an if key != "angle"}
        err["angle"] = float(abs(wrap_angle(mom["angle"] - spine_an["angle"]))) / math.pi
        per_slit.append({"slit": k, "band": list(reference.bands[k]), **info, **mom})
        score = max(abs(e) for e in err.values())
        if worst is None or score > worst[0]:
            worst = (score, k, mom, err)
    # Same keys as the measurement (docs/model.md §8); a boolean has no relative error (None), the genus's
    # is (g - (1 + N)) / (1 + N), exactly 0 for a right mesh.
    rel = {"watertight": None,
           "genus": None if topo["genus"] is None else (topo["genus"] - analytic["genus"]) / analytic["genus"],
           "volume": _rel(volume, analytic["volume"]), "sections": {"spine": None, "annulus": None}}
    if worst is not None:
        out["sections"]["spine"] = worst[2]
        rel["sections"]["spine"] = worst[3]
        details["spine_slit"] = worst[1]
    details["slits"] = per_slit
    rel["sections"]["annulus"] = {"I": _rel(ann["I"], analytic["sections"]["annulus"]["I"])}
    out["analytic"] = analytic
    out["relative_error"] = rel
    out["failures"] = _failures(out, rtol)
    out["passed"] = not out["failures"]
    out["design_tube"] = reference.name
    return out


def _not_watertight(details: dict) -> str:
    why = [k for k in ("closed", "oriented", "finite") if not details[k]]
    if not why and "manifold3d" in details:
        why = [f"manifold3d says {details['manifold3d']['status']}"]
    return "not watertight (" + ", ".join(why) + ")"


def _failures(out: dict, rtol: float) -> list[str]:
    """Why a compared mesh fails, one sentence per quantity outside its rule (empty: it passes)."""
    an, rel = out["analytic"], out["relative_error"]
    found = []
    if out["genus"] != an["genus"]:
        found.append(f"genus {out['genus']}, expected {an['genus']} (1 + N through-slits)")
    rows = [("volume", out["volume"], an["volume"], rel["volume"]),
            ("annulus I", out["sections"]["annulus"]["I"], an["sections"]["annulus"]["I"],
             rel["sections"]["annulus"]["I"])]
    if rel["sections"]["spine"]:
        rows += [(f"spine {k}", out["sections"]["spine"][k], an["sections"]["spine"][k], e)
                 for k, e in rel["sections"]["spine"].items()]
    for name, got, want, e in rows:
        if not abs(e) <= rtol:
            found.append(f"{name} {got:.6g}, reference {want:.6g}: relative error {e:+.2e} beyond {rtol:g}")
    return found


def inspect_tube(segment, which: str, chord: float | None = None, *, slits="ends", against: str = "faceted") -> dict:
    """Mesh a design tube (:func:`catr_fab.mesh.build.tube_mesh`) and inspect it against its design.

    ``chord`` as :func:`catr_fab.mesh.build.tube_mesh` takes it (``None``: the default resolution);
    ``against`` as :func:`inspect_mesh` takes it.
    The builder's own topology check (the same :func:`topology`, on the same read-only arrays)
    is reused.  Deterministic, so memoised for the last few tubes (a fresh copy is returned).
    """
    import copy

    key_slits = slits if isinstance(slits, str) else tuple(int(k) for k in slits)
    return copy.deepcopy(_inspect_tube_cached(segment, which, None if chord is None else float(chord), key_slits,
                                              against))


@functools.lru_cache(maxsize=8)
def _inspect_tube_cached(segment, which: str, chord: float | None, slits, against: str) -> dict:
    from catr_fab.mesh.build import tube_mesh

    m = tube_mesh(segment, which, chord=chord, cache=False)   # the result is memoised, not the mesh
    res = inspect_mesh(m.vertices, m.faces, tube_reference(segment, which), slits=slits,
                       topology_result=m.info.get("topology"), against=against)
    res["mesh"] = {"triangles": m.n_triangles, "vertices": int(len(m.vertices)),
                   "segments_per_turn": m.segments_per_turn, "chord": m.chord,
                   "angular_step": m.info["angular_step_max"]}
    return res
