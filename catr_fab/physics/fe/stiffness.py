"""Finite-element stiffness and peak strain of one patterned tube (docs/stiffness.md).

For each tube: its level's finest mesh, or a ladder of three meshes of the periodic unit cell (:mod:`~catr_fab.physics.fe.cell`,
:mod:`~catr_fab.physics.fe.volume`), each solved by :func:`~catr_fab.physics.fe.homogenise.periodic_cell`;
the finest gives the reported values, the three give the observed order and a Richardson
extrapolation (:mod:`~catr_fab.physics.fe.convergence`).  The peak strain is the largest von
Mises equivalent strain ``σ_vm / E`` in the cell under unit curvature in the spine plane (no axial
force, no lateral moment, no torque), i.e. strain per unit curvature (mm); where it occurs is
named from the slit geometry.

Material: ``E`` from the tube's material; Poisson's ratio from :data:`POISSON` (0.29 for 304
stainless, 0.33 for NiTi, 0.30 for any other material), stated in the output.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from catr_fab.design.model import Tube
from catr_fab.physics import sections
from catr_fab.physics.fe.cell import Sizing, cell_mesh
from catr_fab.physics.fe.convergence import richardson

__all__ = ["FE_VERSION", "POISSON", "poisson", "Level", "LEVELS", "LADDER_RATIO", "MESHES", "level_sizing",
           "tube_stiffness", "closed_forms", "locate_peak"]

#: Bumped whenever a change of method changes the numbers (part of the cache key).  fe-3: the
#: solves are CHOLMOD's Cholesky instead of SuperLU's LU (the same values to 3e-10); fe-4: in the
#: columns' nested-dissection order instead of AMD's (the same values to rounding).
FE_VERSION = "fe-4"

#: Poisson's ratio by material name: 304 stainless 0.29 (handbook, annealed and cold-worked
#: alike); superelastic NiTi 0.33 (austenite, manufacturers' data).
POISSON = {"SS304": 0.29, "SS304-annealed": 0.29, "SS304-spring": 0.29, "NiTi": 0.33}
#: Poisson's ratio used for a material not in :data:`POISSON`.
POISSON_OTHER = 0.30

#: Refinement ratio of the element sizes between successive meshes of a ladder (every size of
#: the size field, so the refinement is systematic).
LADDER_RATIO = 1.5


def poisson(material) -> tuple[float, str]:
    """``(ν, source)`` for a tube's material."""
    if material.name in POISSON:
        return POISSON[material.name], f"{material.name}: ν = {POISSON[material.name]:g} (handbook)"
    return POISSON_OTHER, f"{material.name}: not tabulated, ν = {POISSON_OTHER:g} assumed"


@dataclass(frozen=True, slots=True)
class Level:
    """A mesh level: the finest mesh of its ladder.

    scale : element sizes of the finest mesh relative to :func:`level_sizing` at 1 (smaller is
    finer).  layers : elements through the wall (the ladder refines in the plane of the wall, at
    this many layers).
    """

    name: str
    scale: float
    layers: int


#: The levels of ``catr-fab stiffness --level``.
LEVELS = {
    "coarse": Level("coarse", 2.0, 1),
    "default": Level("default", 1.5, 2),
    "fine": Level("fine", 1.5, 3),
}


def level_sizing(tube: Tube, scale: float) -> Sizing:
    """Element sizes (mm) of the finest mesh for ``tube`` at ``scale`` (1 = default), from the slit.

    The round slit ends and corners have radius ``d_s/2``.  At ``scale = 1`` the end size is
    ``d_s/64`` (the peak strain sits at the tip of the end, where the slit meets the spine, and
    converges slowly: halving this size from ``d_s/32`` moves it by 2 %), the corner size
    ``d_s/10``, the straight sides ``0.75 d_s`` and far from the slit ``0.6 ×`` the wall.  The
    sizes grow to the far size over two walls' distance from the slit, whatever ``scale``.
    """
    d_s = tube.slits.d_s
    wall = tube.R_o - tube.R_i
    return Sizing(end=d_s / 64.0, arc=d_s / 10.0, side=0.75 * d_s, far=0.6 * wall, reach=2.0 * wall).scaled(scale)


def closed_forms(tube: Tube) -> dict[str, float]:
    """The docs/model.md §2 stiffnesses of ``tube`` (N mm², N, mm): what the FE is set beside."""
    E = tube.material.E
    R_o, R_i, beta = tube.R_o, tube.R_i, tube.slits.beta
    nu, _ = poisson(tube.material)
    return {
        "E_I_bend": float(E * sections.bend_moment(R_o, R_i, beta)),
        "E_I_lateral": float(E * sections.lateral_moment(R_o, R_i, beta)),
        "E_I_axis": float(E * sections.axis_moment_x(R_o, R_i, beta)),
        "E_I_annulus": float(E * sections.annulus_moment(R_o, R_i)),
        "E_A_spine": float(E * sections.spine_area(R_o, R_i, beta)),
        "E_A_annulus": float(E * sections.annulus_area(R_o, R_i)),
        "G_J_annulus": float(E / (2.0 * (1.0 + nu)) * 2.0 * sections.annulus_moment(R_o, R_i)),
        "neutral_offset": float(sections.neutral_offset(R_o, R_i, beta)),
        "fibre_distance": float(sections.spine_fibre_distance(R_o, R_i, beta)),
    }


def locate_peak(tube: Tube, length: float, u: float, v: float, r: float) -> dict:
    """Name the place ``(u, v, r)`` (pattern coordinates, mm) of the cell's peak strain.

    ``feature``: ``"spine root"`` (within ``d_s`` of a round slit end, where the slit meets the
    spine), ``"tenon neck"`` (a corner at a flank's foot, docs/model.md §4.3), ``"flank top"``
    (a corner at a flank's top), ``"spine"`` or ``"web"``; ``surface``: inner, outer or within.
    """
    from catr_fab.fabrication.pattern import slit_centreline

    s = tube.slits
    rad = s.d_s / 2.0
    c = slit_centreline(tube, length, 0)
    W = 2.0 * math.pi * tube.R_o
    uu = u % W
    ends = np.array([c[0], c[-1]])
    corners = c[1:-1]
    d_end = float(np.min(np.hypot(ends[:, 0] - uu, ends[:, 1] - v)))
    d_c = np.hypot(corners[:, 0] - uu, corners[:, 1] - v)
    j = int(np.argmin(d_c))
    bottom = float(c[0, 1])
    if d_end <= 2.0 * rad:
        feature = "spine root"
    elif d_c[j] <= 2.0 * rad:
        feature = "tenon neck" if abs(corners[j, 1] - bottom) < 1e-9 else "flank top"
    elif uu <= s.beta * tube.R_o / 2.0 or uu >= W - s.beta * tube.R_o / 2.0:
        feature = "spine"
    else:
        feature = "web"
    wall = tube.R_o - tube.R_i
    surface = "inner" if abs(r - tube.R_i) < 1e-6 * wall else "outer" if abs(r - tube.R_o) < 1e-6 * wall else "within"
    return {"u": float(uu if uu <= W / 2 else uu - W), "v": float(v), "r": float(r), "feature": feature,
            "surface": surface, "phi": float((uu if uu <= W / 2 else uu - W) / tube.R_o)}


def _solve_mesh(tube: Tube, length: float, sizing: Sizing, layers: int, kind: str, E: float, nu: float,
                want_map: bool):
    t0 = time.perf_counter()
    # the solver's modules (scikit-fem, scipy.sparse: 0.1 s to import) only where a tube is solved:
    # reading the cache (catr-fab load, a rebuild) needs this module's levels and version alone
    from catr_fab.physics.fe.elasticity import p2_space, vertex_strain
    from catr_fab.physics.fe.homogenise import periodic_cell
    from catr_fab.physics.fe.volume import extrude

    cell = cell_mesh(tube, length, sizing, kind)
    vol = extrude(cell, tube.R_o, tube.R_i, layers)
    space = p2_space(vol)
    resp = periodic_cell(space, E, nu)    # assembles the stiffness, and frees it before the solves
    st = resp.stiffness()
    ee = vertex_strain(space, resp.unit_field("bend"), E, nu)
    node = int(np.argmax(ee))
    out = {
        "elements": int(space.elements), "triangles": int(len(cell.triangles)), "dofs": int(resp.dofs),
        "h": float(sizing.end), **st, "strain_per_curvature": float(ee[node]),
        "_peak_uvr": tuple(float(x) for x in vol.uvr[node]),
    }
    if want_map:
        # strain per curvature at each node of the cell, the largest through the wall
        n2 = len(vol.uv)
        out["_map"] = {"u": vol.uv[:, 0], "v": vol.uv[:, 1], "triangles": vol.triangles,
                       "value": ee.reshape(layers + 1, n2).max(axis=0), "width": cell.width}
    out["seconds"] = time.perf_counter() - t0
    return out


#: The meshes :func:`tube_stiffness` may solve: the level's finest alone, or the ladder of three.
MESHES = (1, 3)


def tube_stiffness(tube: Tube, length: float, level: str = "default", *, name: str = "tube", kind: str = "cut",
                   progress=None, meshes: int = 3) -> dict:
    """FE stiffness of ``tube`` at ``level`` from its finest mesh, with the convergence study of a
    ladder of three meshes when ``meshes = 3`` (docs/stiffness.md §4).

    Parameters
    ----------
    tube : Tube.  length : float, mm — the segment's patterned length.
    level : a key of :data:`LEVELS`.  name : the tube's name in the output (``segment-tube``).
    kind : ``"cut"`` (the tube), ``"plain"`` (the same tube uncut) or ``"strip"`` (its spine alone).
    progress : optional ``callable(name, done, total)`` called after each mesh.
    meshes : 3 (the ladder: observed order and Richardson extrapolation) or 1 (the finest mesh
        alone: the same values, to the bit, in about half the time; no order, no extrapolation).

    Returns
    -------
    dict — ``name``, ``EI_bend``, ``EI_lateral`` (N mm²), ``EA`` (N), ``GJ`` (N mm²),
    ``neutral_axis`` (mm), ``strain_per_curvature`` (mm), ``peak`` (where), ``meshes``, ``levels``
    (coarsest first), ``observed_order``, ``extrapolated`` (``None`` with one mesh),
    ``closed_forms``, ``material``, ``E``, ``nu``, and ``_map`` (the finest mesh's strain map; not
    JSON: the caller keeps or drops it).
    """
    if level not in LEVELS:
        raise ValueError(f"level = {level!r}: expected one of {tuple(LEVELS)}")
    if meshes not in MESHES:
        raise ValueError(f"meshes = {meshes!r}: expected one of {MESHES}")
    lv = LEVELS[level]
    E = float(tube.material.E)
    nu, nu_source = poisson(tube.material)
    finest = level_sizing(tube, lv.scale)
    runs = []
    t0 = time.perf_counter()
    for k in range(3 - meshes, 3):
        sizing = finest.scaled(LADDER_RATIO ** (2 - k))
        runs.append(_solve_mesh(tube, length, sizing, lv.layers, kind, E, nu, want_map=(k == 2)))
        if progress is not None:
            progress(name, len(runs), meshes)
    fine = runs[-1]
    h = tuple(r["h"] for r in runs[::-1])
    extrap, orders = {}, {}
    for key in ("EI_bend", "EI_lateral", "strain_per_curvature"):
        orders[key], extrap[key] = richardson(h, tuple(r[key] for r in runs[::-1])) if meshes == 3 else (None, None)
    u, v, r = fine["_peak_uvr"]
    out = {
        "name": name, "kind": kind, "level": level, "layers": lv.layers,
        "material": tube.material.name, "E": E, "nu": nu, "nu_source": nu_source,
        "EI_bend": fine["EI_bend"], "EI_lateral": fine["EI_lateral"], "EA": fine["EA"], "GJ": fine["GJ"],
        "neutral_axis": fine["neutral_axis"], "strain_per_curvature": fine["strain_per_curvature"],
        "peak": locate_peak(tube, length, u, v, r) if kind == "cut" else {"u": u, "v": v, "r": r},
        "meshes": meshes, "levels": [{k: x for k, x in run.items() if not k.startswith("_")} for run in runs],
        "observed_order": orders["EI_bend"], "observed_orders": orders,
        "extrapolated": extrap, "closed_forms": closed_forms(tube),
        "seconds": time.perf_counter() - t0, "_map": fine["_map"],
    }
    return out
