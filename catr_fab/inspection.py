"""Inspection of a closed tube mesh, against the analytic integrals when the design is known.

Issue 4; SPEC §2 (the integrals), §8 (the ``inspect`` JSON keys).  Works on any triangle mesh
(vertices + faces, e.g. read from a file another tool wrote); the tube frame is assumed: axis
``z`` through ``x = y = 0``, base end at ``z = 0`` (the frame :mod:`catr_fab.mesh` writes).

Measured
--------
* ``watertight``: every edge is shared by exactly two faces of opposite orientation (a closed,
  consistently oriented surface) and manifold3d accepts the mesh.
* ``genus``: ``(2 - χ)/2`` per connected component from the Euler characteristic
  ``χ = V - E + F``, summed; a tube with ``N`` through-slits has ``1 + N``.
* ``volume``: manifold3d's (divergence theorem) volume.
* ``sections.spine`` — the **through-slit section** of a slit: the material that joins the two
  sides of the slit, i.e. the intersection of the mesh's planar sections over the slit's axial
  band.  A single slice is not enough: a dovetail slit's mid-plane crosses its flanks and leaves
  tenon pieces (LIBRARY-NOTES).  Between two consecutive vertex heights every section vertex
  moves linearly, so the removed region is extreme at vertex heights; the sections are taken at
  every distinct vertex height inside the band and intersected (manifold3d ``CrossSection``).
  Its moments (Green's theorem, :func:`catr_fab.sections.polygon_moments`) are expressed in the
  spine's frame: ``neutral_offset`` = distance of the centroid from the axis, ``I_bend`` = second
  moment about the centroid along the radial direction through it, ``I_lateral`` = along the
  tangential direction (= ``∫ y² dA`` about the tube axis of SPEC §2 when the spine is centred
  on a radius).
* ``sections.annulus.I``: a slice through the rigid base (tip land when there is no base; the
  mesh's mid-height without a design), ``I = (∫x̄² + ∫ȳ²)/2`` about its centroid (half the polar
  moment, which a faceted annulus shares between both axes).

Analytic (with a design): SPEC §2 spine integrals; ``π/4 (R_o⁴ - R_i⁴)``; volume = annulus ×
length minus ``N`` slit volumes, each ``A/R_o · (R_o² - R_i²)/2`` for the region's exact area
``A`` (:func:`catr_fab.pattern.region_area`) — a region drawn on the outer surface and cut
radially removes that wedge.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from . import tolerances
from .errors import GeometryError
from .sections import annulus_area, annulus_moment, polygon_moments, spine_section

__all__ = [
    "TubeReference",
    "tube_reference",
    "topology",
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

    def analytic(self) -> dict:
        """The SPEC §8 ``analytic`` block: volume, spine (SPEC §2) and annulus integrals."""
        s = spine_section(self.R_o, self.R_i, self.beta)
        a = self.R_o**2 - self.R_i**2
        volume = float(annulus_area(self.R_o, self.R_i)) * self.length - self.N * self.region_area / self.R_o * a / 2.0
        return {
            "watertight": True,
            "genus": 1 + self.N,
            "volume": volume,
            "sections": {
                "spine": {"area": s.area, "neutral_offset": s.neutral_offset, "I_lateral": s.I_lateral,
                          "I_bend": s.I_bend},
                "annulus": {"I": float(annulus_moment(self.R_o, self.R_i))},
            },
        }


def tube_reference(segment, which: str, *, beta: float | None = None) -> TubeReference:
    """The reference of a design tube; ``beta`` overrides the spine angle of the analytic side.

    The bands come from :func:`catr_fab.pattern.slit_region` (slit 0's ``v`` extent, shifted by
    ``k`` pitches, offset by the base length).
    """
    from . import pattern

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
        raise GeometryError(f"{segment.name}.{which}: no rigid base or tip land to slice for the annulus check")
    return TubeReference(name=f"{segment.name}-{which}", R_o=tube.R_o, R_i=tube.R_i,
                         beta=float(s.beta if beta is None else beta), N=s.N, length=total,
                         region_area=pattern.region_area(tube), bands=bands, rigid_z=rigid)


# ------------------------------------------------------------------------------ topology


def topology(vertices: np.ndarray, faces: np.ndarray) -> dict:
    """Closedness, orientation and genus of a triangle mesh, from its edges alone.

    Returns ``{"closed", "oriented", "components", "euler", "genus"}``: ``closed`` — every
    undirected edge has exactly two faces; ``oriented`` — they traverse it in opposite
    directions; ``genus`` — ``Σ (2 - χ_c)/2`` over connected components (``None`` unless closed).
    """
    from scipy.sparse import coo_matrix, csr_matrix
    from scipy.sparse.csgraph import connected_components

    F = np.asarray(faces, dtype=np.int64)
    if len(F) == 0:
        return {"closed": False, "oriented": False, "components": 0, "euler": 0, "genus": None}
    n = int(F.max()) + 1
    used = np.bincount(F.reshape(-1), minlength=n) > 0
    a = F.reshape(-1)
    b = F[:, [1, 2, 0]].reshape(-1)
    directed = np.sort(a * n + b)
    reverse = np.sort(b * n + a)
    oriented = bool(np.all(directed[1:] > directed[:-1]) and np.array_equal(directed, reverse))
    if oriented:            # each directed edge once and its reverse once: two faces per edge
        closed = True
        n_edges = len(a) // 2
    else:
        und = np.unique(np.minimum(a, b) * n + np.maximum(a, b), return_counts=True)[1]
        closed = bool(np.all(und == 2))
        n_edges = len(und)
    if oriented:
        # The sorted directed keys a·n + b already are a CSR adjacency (rows a, sorted columns
        # b); an oriented closed mesh holds every edge both ways, so its strong components are
        # its components.  This skips scipy's COO → CSR copies, the larger part of the cost.
        rows = directed // n
        indptr = np.searchsorted(rows, np.arange(n + 1))
        g = csr_matrix((np.ones(len(directed), dtype=np.int8), directed % n, indptr), shape=(n, n))
        ncomp, label = connected_components(g, directed=True, connection="strong")
    else:
        g = coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(n, n)).tocsr()
        ncomp, label = connected_components(g, directed=False)
    comp_of_face = label[F[:, 0]]
    comps = np.unique(comp_of_face)
    euler = int(used.sum() - n_edges + len(F))
    genus = None
    if closed:
        Vc = np.bincount(label[used], minlength=ncomp)[comps]
        Fc = np.bincount(comp_of_face, minlength=ncomp)[comps]
        chi = Vc - 3 * Fc // 2 + Fc
        genus = int(np.sum((2 - chi) // 2))
    return {"closed": closed, "oriented": oriented, "components": int(len(comps)), "euler": euler, "genus": genus}


# ------------------------------------------------------------------------------ sections


def _manifold(vertices, faces):
    import manifold3d

    # Mesh64 needs writable C-contiguous arrays (LIBRARY-NOTES): always pass copies.
    mesh = manifold3d.Mesh64(vert_properties=np.array(vertices, dtype=np.float64, order="C"),
                             tri_verts=np.array(faces, dtype=np.uint64, order="C"))
    return manifold3d.Manifold(mesh)


def _frame_moments(rings) -> dict:
    """Area, neutral offset, I_lateral, I_bend of a section in its centroid's radial frame."""
    pm = polygon_moments(rings)
    cx, cy = pm.centroid
    d = math.hypot(cx, cy)
    e = (cx / d, cy / d) if d > 0 else (1.0, 0.0)
    t = (-e[1], e[0])
    return {"area": pm.area, "neutral_offset": d, "I_lateral": pm.central_along(t), "I_bend": pm.central_along(e),
            "centroid": [cx, cy]}


def through_slit_section(man, vertices: np.ndarray, band: tuple[float, float]) -> tuple[dict, int]:
    """Moments of the intersection of all planar sections over ``band`` (see module doc).

    Returns ``(moments, levels)`` with the SPEC §8 spine keys and the number of slices taken.
    """
    import manifold3d

    z0, z1 = band
    z = vertices[:, 2]
    levels = np.unique(z[(z >= z0) & (z <= z1)])
    if len(levels) == 0:
        levels = np.array([(z0 + z1) / 2.0])
    sections = [man.slice(float(h)) for h in levels]
    inter = manifold3d.CrossSection.batch_boolean(sections, manifold3d.OpType.Intersect)
    if inter.is_empty():
        raise GeometryError(f"nothing connects the two sides of the slit in z = {z0:.6g}..{z1:.6g} mm: "
                            "the tube is cut through")
    return _frame_moments(inter.to_polygons()), int(len(levels))


def slice_moments(man, z: float) -> dict:
    """Area and ``I = J/2`` (half the polar moment about the centroid) of the slice at ``z``."""
    cs = man.slice(float(z))
    if cs.is_empty():
        raise GeometryError(f"the mesh has no material at z = {z:.6g} mm")
    pm = polygon_moments(cs.to_polygons())
    return {"area": pm.area, "I": (pm.I_xx + pm.I_yy) / 2.0, "I_x": pm.I_yy, "I_y": pm.I_xx}


def _rel(measured, analytic):
    return (measured - analytic) / abs(analytic)


def inspect_mesh(vertices: np.ndarray, faces: np.ndarray, reference: TubeReference | None = None, *,
                 slits="ends", rtol: float = tolerances.MESH_CHECK_REL) -> dict:
    """Inspect a closed tube mesh; compare with ``reference`` when given (SPEC §8 ``inspect``).

    Parameters
    ----------
    vertices : (n, 3) float, mm.  faces : (m, 3) int.
    reference : TubeReference or None.
    slits : ``"ends"`` (first, middle, last slit), ``"all"`` or a sequence of slit indices whose
        through-slit sections are measured; the reported spine values are those of the slit
        with the largest relative error.
    rtol : relative tolerance of the comparison (default 2e-4, issue 4).

    Returns
    -------
    dict with ``watertight``, ``genus``, ``volume``, ``sections`` (``spine``, ``annulus``),
    ``analytic``, ``relative_error`` (the same keys), ``passed``, ``tolerance`` and details.
    """
    V = np.asarray(vertices, dtype=float)
    F = np.asarray(faces, dtype=np.int64)
    topo = topology(V, F)
    man = None
    status = "not closed"
    if topo["closed"] and topo["oriented"]:
        import manifold3d

        man = _manifold(V, F)
        st = man.status()
        status = str(st).split(".")[-1]
        if st != manifold3d.Error.NoError:
            man = None
    watertight = bool(topo["closed"] and topo["oriented"] and man is not None)
    if man is not None:
        volume = float(man.volume())
    else:  # divergence theorem on whatever is there (meaningless when not closed)
        a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
        volume = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
    out = {
        "watertight": watertight,
        "genus": topo["genus"],
        "volume": volume,
        "sections": {"spine": None, "annulus": None},
        "analytic": None,
        "relative_error": None,
        "passed": None,
        "tolerance": rtol,
        "details": {"vertices": int(len(V)), "triangles": int(len(F)), "components": topo["components"],
                    "closed": topo["closed"], "oriented": topo["oriented"], "manifold3d_status": status,
                    "frame": "tube axis z through x = y = 0, base end at z = 0, mm"},
    }
    if man is None:
        return out
    zmin, zmax = float(V[:, 2].min()), float(V[:, 2].max())
    rigid_z = reference.rigid_z if reference is not None else (zmin + zmax) / 2.0
    ann = slice_moments(man, rigid_z)
    out["sections"]["annulus"] = {"I": ann["I"]}
    out["details"]["annulus_slice"] = {"z": rigid_z, "area": ann["area"], "I_x": ann["I_x"], "I_y": ann["I_y"]}
    if reference is None:
        return out

    analytic = reference.analytic()
    N = reference.N
    if slits == "ends":
        ks = sorted({0, N // 2, N - 1}) if N > 0 else []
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
        mom, levels = through_slit_section(man, V, reference.bands[k])
        err = {key: _rel(mom[key], spine_an[key]) for key in spine_an}
        per_slit.append({"slit": k, "band": list(reference.bands[k]), "slices": levels, **mom})
        score = max(abs(e) for e in err.values())
        if worst is None or score > worst[0]:
            worst = (score, k, mom, err)
    # Same keys as the measurement (SPEC §8); a boolean has no relative error (None), the genus's
    # is (g - (1 + N)) / (1 + N), exactly 0 for a right mesh.
    rel = {"watertight": None,
           "genus": None if topo["genus"] is None else (topo["genus"] - analytic["genus"]) / analytic["genus"],
           "volume": _rel(volume, analytic["volume"]), "sections": {"spine": None, "annulus": None}}
    if worst is not None:
        out["sections"]["spine"] = worst[2]
        rel["sections"]["spine"] = worst[3]
        out["details"]["spine_slit"] = worst[1]
    out["details"]["slits"] = per_slit
    rel["sections"]["annulus"] = {"I": _rel(ann["I"], analytic["sections"]["annulus"]["I"])}
    out["analytic"] = analytic
    out["relative_error"] = rel
    errors = [rel["volume"], rel["sections"]["annulus"]["I"]]
    if rel["sections"]["spine"]:
        errors += list(rel["sections"]["spine"].values())
    out["passed"] = bool(watertight and topo["genus"] == analytic["genus"]
                         and all(abs(e) <= rtol for e in errors))
    out["design_tube"] = reference.name
    return out


def inspect_tube(segment, which: str, chord: float | None = None) -> dict:
    """Mesh a design tube (:func:`catr_fab.mesh.tube_mesh`) and inspect it against its design.

    Deterministic, so memoised for the last few tubes (a fresh copy is returned each time).
    """
    import copy

    from .mesh import DEFAULT_CHORD

    return copy.deepcopy(_inspect_tube_cached(segment, which, float(DEFAULT_CHORD if chord is None else chord)))


@functools.lru_cache(maxsize=8)
def _inspect_tube_cached(segment, which: str, chord: float) -> dict:
    from .mesh import tube_mesh

    m = tube_mesh(segment, which, chord=chord)
    res = inspect_mesh(m.vertices, m.faces, tube_reference(segment, which))
    res["mesh"] = {"triangles": m.n_triangles, "vertices": int(len(m.vertices)),
                   "segments_per_turn": m.segments_per_turn, "chord": m.chord}
    return res
