"""Workspace (reachable tip positions), its volume, and the spherical-cap dexterity (docs/model.md §6).

Paper Section IV-B.  Tip positions are FK of actuation rows drawn uniformly (seeded) from the
design's ranges, :meth:`~catr_fab.kinematics.fk.RobotModel.bounds`: ``D_p`` within the stroke
*and* the segment locks (docs/model.md §3.4), so no sample bends past a lock; with the paper
design ``q_p`` is inactive (range ``[0, 0]``), as in the paper, and :func:`sample_tips` can
widen it (``q_p_range``) to study an active proximal translation.

Beside that lock-bounded workspace, :func:`angle_limited_volume` measures the one given maximum
angles would give (either way, stroke and locks ignored), and :func:`workspace_volumes` returns
the two side by side; :mod:`catr_fab.validation.workspace` runs them at the paper's stated
angles (Table II: 170° proximal, 160° distal) beside its 870 cm³.  On the paper design the locks
stop the proximal segment at 75.8° pulled and the stroke at 99.7° pushed, well short of 170°, so
the lock-bounded volume is the smaller.

Volume, two methods (and an upper bound)
----------------------------------------
* **Voxel occupancy**: cubes of edge ``h`` holding at least one sample, after one binary
  closing (6-neighbour cross) that patches one-voxel gaps the sampling left; boundary voxels
  count half (a smooth surface cuts them about in half).  ``h`` follows from a stated number of
  samples per voxel ``spv``: ``h = (V_ref · spv / n)^(1/3)`` (default ``spv = 50``, ``V_ref``
  the hull volume).  Enclosed holes are **not** filled by default: the paper design's workspace
  has a genuine enclosed cavity around the axis (``z`` ≈ 1–29 mm, radius up to ≈ 16 mm; the tip
  reaches the axis below ``z ≈ 0`` by curling back), which filling would count.
* **Alpha shape**: the Delaunay tetrahedra of the samples whose circumradius is below ``α``
  (default 5 mm: above the sampling gaps at the rim from ~1M samples, below the cavity's radius),
  summed.  Delaunay in 3-D costs ~40 s per million points, so it runs on up to 1M samples.
* **Convex hull** (``scipy.spatial.ConvexHull``): an upper bound; it fills the cavity and the
  concave rim, ≈ 7 % more than the two estimates above.

Uniform sampling in *actuation* space is far from uniform in task space (dense near the axis,
sparse at the rim), which is why the raw occupancy without closing under-reports and why all
estimates creep up slowly with the sample count.

Dexterity (paper Eq. Dex)
-------------------------
``Dex = 2π R_s H_c / (4π R_s²) = H_c / (2 R_s)`` with ``R_s = 1``: the area fraction of the unit
sphere covered by the spherical cap that holds every reachable pointing direction at a point.
``H_c`` is the cap's **height** ``1 - cos γ`` (``γ`` its half-angle), so ``Dex ∈ [0, 1]``; the
paper's wording "distance between the sphere centre and the bottom of the cap" would be
``cos γ`` and makes a larger cone *less* dexterous, so the height is used.  Reachable directions
are sampled from the IK redundancy within the same lock bounds: position-only IK from many
random starts (5 free inputs, 3 constraints), each converged solution contributing its ``O3Z3``.  The cap is centred on the
normalised mean direction (an enclosing cap, not the minimal one); :func:`dexterity` also
reports the covered-area fraction of the sampled directions on a Fibonacci grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dataclasses import replace

from catr_fab.errors import InputError
from catr_fab.kinematics.fk import RobotModel, forward

__all__ = [
    "sample_inputs",
    "sample_tips",
    "hull_volume",
    "voxel_volume",
    "alpha_volume",
    "volumes",
    "angle_limited_model",
    "angle_limited_volume",
    "workspace_volumes",
    "projections",
    "Dexterity",
    "dexterity",
    "dexterity_map",
]

#: Default samples per voxel of the occupancy estimate (see the module docstring): with the
#: paper design's very uneven task-space density, fewer leave rim voxels empty that one closing
#: cannot patch (10 spv reads ≈ 4 % lower at 2M samples), more blur the voxels (h ≈ 2.4 mm at
#: 2M samples).
SAMPLES_PER_VOXEL = 50

#: Default alpha-shape radius (mm), see the module docstring.
ALPHA = 5.0


def sample_inputs(model: RobotModel, n: int, seed: int = 0, q_p_range=None) -> np.ndarray:
    """``n`` actuation rows uniform in the design's ranges (``q_p_range`` overrides ``q_p``)."""
    lo, hi = model.bounds()
    lo, hi = lo.copy(), hi.copy()
    if q_p_range is not None:
        lo[0], hi[0] = map(float, q_p_range)
    rng = np.random.default_rng(seed)
    return lo + (hi - lo) * rng.random((int(n), lo.size))


def sample_tips(model: RobotModel, n: int, seed: int = 0, q_p_range=None, chunk: int = 200_000):
    """Tip positions ``(n, 3)`` mm and directions ``(n, 3)`` of :func:`sample_inputs` rows."""
    A = sample_inputs(model, n, seed, q_p_range)
    P = np.empty((A.shape[0], 3))
    N = np.empty((A.shape[0], 3))
    for k in range(0, A.shape[0], chunk):
        po = forward(model, A[k:k + chunk])
        P[k:k + chunk] = po.positions
        N[k:k + chunk] = po.directions
    return P, N


def hull_volume(points) -> float:
    """Convex-hull volume of ``points (n, 3)`` (mm³)."""
    from scipy.spatial import ConvexHull

    return float(ConvexHull(np.asarray(points, float)).volume)


def _shifts6(grid, op):
    """Combine ``grid`` with its six face-neighbour shifts by ``op`` (``&`` erodes, ``|`` dilates);
    the outermost layer is treated as empty (callers pad the grid)."""
    out = grid.copy()
    for ax in range(3):
        for step in (1, -1):
            sh = np.roll(grid, step, axis=ax)
            edge = [slice(None)] * 3
            edge[ax] = 0 if step == 1 else -1
            sh[tuple(edge)] = False
            out = op(out, sh)
    return out


def voxel_volume(points, h: float, close: bool = True, fill: bool = False,
                 boundary_weight: float = 0.5) -> tuple[float, int]:
    """Occupied-voxel volume (mm³) and occupied-voxel count for cube edge ``h`` (mm).

    ``close``: one binary closing with the 6-neighbour cross (fills one-voxel gaps the sampling
    left); ``fill``: then fill enclosed holes (``scipy.ndimage.binary_fill_holes``; off by
    default, the paper workspace has a real enclosed cavity).
    ``boundary_weight``: weight of occupied voxels with an empty face neighbour.  A smooth
    surface cuts such voxels about in half, so 0.5 removes the first-order overestimate of
    ``area · h / 2`` that counting them whole gives (1.0 = plain occupancy).
    """
    P = np.asarray(points, float)
    idx = np.floor(P / h).astype(np.int64)
    idx -= idx.min(axis=0) - 2  # two empty voxels of padding on each side for the closing
    grid = np.zeros(tuple(idx.max(axis=0) + 3), bool)
    grid[tuple(idx.T)] = True
    if close:
        grid = _shifts6(_shifts6(grid, np.logical_or), np.logical_and) | grid
    if fill:
        from scipy import ndimage

        grid = ndimage.binary_fill_holes(grid)
    count = int(grid.sum())
    interior = int(_shifts6(grid, np.logical_and).sum())
    return (interior + boundary_weight * (count - interior)) * h**3, count


def alpha_volume(points, alpha: float = ALPHA) -> float:
    """Alpha-shape volume (mm³): Delaunay tetrahedra of circumradius below ``alpha`` (mm)."""
    from scipy.spatial import Delaunay

    P = np.asarray(points, float)
    tri = Delaunay(P)
    total = 0.0
    for k in range(0, tri.simplices.shape[0], 1_000_000):  # chunks bound the memory
        T = P[tri.simplices[k:k + 1_000_000]]
        E = T[:, 1:] - T[:, :1]  # (t, 3, 3) edge vectors from vertex 0
        vol = np.abs(np.linalg.det(E)) / 6.0
        rhs = 0.5 * np.einsum("tij,tij->ti", E, E)
        ok = vol > 1e-15
        centre = np.zeros_like(rhs)
        centre[ok] = np.linalg.solve(E[ok], rhs[ok][..., None])[..., 0]
        R = np.linalg.norm(centre, axis=1)
        total += float(vol[ok & (R < alpha)].sum())
    return total


def volumes(points, spv: float = SAMPLES_PER_VOXEL, hull: bool = True, alpha: float | None = None) -> dict:
    """Volume estimates of ``points`` (mm³ and cm³) with the voxel edge, spv and α used.

    ``hull=False`` skips the convex hull (pure numpy, no scipy import, for the build's quick
    estimate); the voxel edge then comes from a first occupancy pass at 4 mm.  ``alpha`` (mm)
    adds the alpha-shape volume; ``relative_difference`` is then voxel vs alpha shape, else
    voxel vs hull.
    """
    n = len(points)
    vh = hull_volume(points) if hull else None
    v_ref = vh if hull else voxel_volume(points, 4.0, boundary_weight=1.0)[0]
    h = (v_ref * spv / n) ** (1.0 / 3.0)
    vv, count = voxel_volume(points, h)
    va = alpha_volume(points, alpha) if alpha is not None else None
    other = va if va is not None else vh
    P = np.asarray(points)
    rho = float(np.hypot(P[:, 0], P[:, 1]).max())
    height = float(P[:, 2].max() - P[:, 2].min())
    return {
        "samples": n,
        "voxel_mm3": vv,
        "voxel_cm3": vv / 1e3,
        "alpha_cm3": va / 1e3 if va is not None else None,
        "alpha_mm": alpha,
        "hull_cm3": vh / 1e3 if vh is not None else None,
        "voxel_edge_mm": h,
        "samples_per_voxel": spv,
        "voxels": count,
        "relative_difference": abs(vv - other) / other if other is not None else None,
        "bounding_cylinder_cm3": math.pi * rho**2 * height / 1e3,
        "bounding_box_cm3": float(np.prod(P.max(axis=0) - P.min(axis=0))) / 1e3,
        "extent_mm": {"radius": rho, "z_min": float(P[:, 2].min()), "z_max": float(P[:, 2].max())},
    }


def angle_limited_model(model: RobotModel, angles) -> RobotModel:
    """``model`` with each segment's bending angle limited to ``angles[j]`` (rad) either way.

    ``D_p`` ranges over ``±θ_j (d_o + d_i)`` (Eq. 3 inverted), and the locks are moved out to the
    same values so nothing saturates: the stroke and the slit locks no longer bound the motion,
    only the bending angle does.  Translations and rotations are unchanged.  A model for
    comparison with the paper's stated angles, not one the hardware can reach.
    """
    angles = tuple(float(a) for a in angles)
    if len(angles) != len(model.segments):
        raise InputError(f"angle-limited workspace: {len(angles)} angle(s) given for "
                         f"{len(model.segments)} segment(s)")
    segs = []
    for j, (s, th) in enumerate(zip(model.segments, angles)):
        if not (th > 0.0 and math.isfinite(th)):
            raise InputError(f"angle-limited workspace: angles[{j}] = {th:g} rad must be > 0")
        D = th * (s.d_o + s.d_i)
        segs.append(replace(s, stroke=(-D, D), Dp_pull=-D, Dp_push=D))
    return RobotModel(tuple(segs))


def angle_limited_volume(model: RobotModel, angles, n: int = 1_000_000, seed: int = 0, **volume_kw) -> dict:
    """Workspace volume with each segment's bending angle limited to ``angles`` instead of by the
    ``D_p`` bounds (stroke and locks).

    What it is: the volume the robot would sweep if every segment could bend up to ``angles[j]``
    (rad) toward either spine, the stroke ignored (:func:`angle_limited_model`).  With the paper's
    stated maxima (:func:`catr_fab.validation.workspace.paper_angles`: 170° proximal, 160° distal)
    it is the comparison the report draws against the paper's 870 cm³; the workspace the hardware
    can reach is :func:`volumes` of :func:`sample_tips` (lock-bounded).  Returns :func:`volumes`'
    dict (``volume_kw`` passed on) plus ``"angles_deg"`` and ``"bound"``.
    """
    limited = angle_limited_model(model, angles)
    P, _ = sample_tips(limited, n, seed)
    out = volumes(P, **volume_kw)
    out.update(angles_deg=[math.degrees(a) for a in angles],
               bound="bending angle within ±angles, stroke and locks ignored")
    return out


def workspace_volumes(model: RobotModel, n: int = 1_000_000, seed: int = 0, angles=None, points=None,
                      **volume_kw) -> dict:
    """The lock-bounded workspace volume beside the angle-limited one, for side-by-side display.

    ``{"lock_bounded": volumes(...) of :func:`sample_tips` (``points`` when given),
    "angle_limited": :func:`angle_limited_volume` at ``angles`` (``None`` when no angles are
    given)}``.  Both use ``n`` samples, ``seed`` and ``volume_kw``.
    """
    if points is None:
        points, _ = sample_tips(model, n, seed)
    lock = volumes(points, **volume_kw)
    lock["bound"] = "D_p within the stroke and the segment locks"
    limited = None if angles is None else angle_limited_volume(model, angles, len(points), seed, **volume_kw)
    return {"lock_bounded": lock, "angle_limited": limited}


def projections(points, bins: int = 120, extent=None) -> dict:
    """2D occupancy histograms of the samples on the xy, xz and yz planes (Fig. 7(c)).

    Returns ``{"xy"|"xz"|"yz": (counts (bins, bins), edges_a, edges_b)}``.
    """
    P = np.asarray(points, float)
    if extent is None:
        m = float(np.abs(P).max()) * 1.02
        extent = (-m, m)
    out = {}
    for name, (a, b) in {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}.items():
        H, ea, eb = np.histogram2d(P[:, a], P[:, b], bins=bins, range=[extent, extent])
        out[name] = (H, ea, eb)
    return out


# ----------------------------------------------------------------------------- dexterity


@dataclass(frozen=True)
class Dexterity:
    """Dexterity at a point (paper Eq. Dex).

    dex : float — ``H_c / 2`` with ``H_c = 1 - cos γ``.
    half_angle : rad — ``γ``, cap half-angle about ``axis``.
    axis : (3,) — cap centre (normalised mean of the directions).
    coverage : float — area fraction of the sphere within ``grid_radius`` of a sampled direction.
    directions : (k, 3) — the distinct reachable directions found.
    reachable : bool — at least one IK start converged.
    """

    dex: float
    half_angle: float
    axis: np.ndarray
    coverage: float
    directions: np.ndarray
    reachable: bool


def _fibonacci(n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    r = np.sqrt(1.0 - z * z)
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def _reachable_directions(model: RobotModel, points, starts: int, seed: int):
    """Directions of converged position-only IK solutions from random starts, per point."""
    from catr_fab.kinematics.ik import FastIK

    solver = FastIK(model, table_size=2000, max_iter=30)
    pts = np.asarray(points, float).reshape(-1, 3)
    X0 = sample_inputs(model, pts.shape[0] * starts, seed)
    Pt = np.repeat(pts, starts, axis=0)
    X, cost, ok, _ = solver._lm_batch(X0, Pt, None)
    dirs = forward(model, X).directions
    return dirs.reshape(pts.shape[0], starts, 3), ok.reshape(pts.shape[0], starts)


def _dex_from(dirs, ok, grid, grid_radius):
    d = dirs[ok]
    if d.shape[0] == 0:
        return Dexterity(0.0, 0.0, np.full(3, np.nan), 0.0, d, False)
    mean = d.sum(axis=0)
    nrm = np.linalg.norm(mean)
    axis = mean / nrm if nrm > 1e-12 else d[0]
    gamma = float(np.arccos(np.clip(d @ axis, -1.0, 1.0)).max())
    cov = float((np.max(grid @ d.T, axis=1) >= math.cos(grid_radius)).mean())
    return Dexterity((1.0 - math.cos(gamma)) / 2.0, gamma, axis, cov, d, True)


def dexterity(model: RobotModel, point, starts: int = 256, seed: int = 0,
              grid_radius: float = math.radians(5.0)) -> Dexterity:
    """Spherical-cap dexterity at ``point`` (mm) from ``starts`` random IK starts."""
    dirs, ok = _reachable_directions(model, [point], starts, seed)
    return _dex_from(dirs[0], ok[0], _fibonacci(4000), grid_radius)


def dexterity_map(model: RobotModel, plane: str = "xz", offset: float = 0.0, extent=(-60.0, 60.0),
                  zextent=(-10.0, 72.0), cells: int = 25, starts: int = 64, seed: int = 0) -> dict:
    """Dexterity on a grid over a workspace slice (``plane`` "xz" at ``y = offset``, or "xy" at
    ``z = offset``).  Returns ``{"a", "b" (cell centres), "dex" (cells_b, cells_a; nan where no
    start converged), "plane", "offset"}``.
    """
    a = np.linspace(*extent, cells)
    b = np.linspace(*(zextent if plane == "xz" else extent), cells)
    A_, B_ = np.meshgrid(a, b)
    if plane == "xz":
        pts = np.column_stack([A_.ravel(), np.full(A_.size, offset), B_.ravel()])
    elif plane == "xy":
        pts = np.column_stack([A_.ravel(), B_.ravel(), np.full(A_.size, offset)])
    else:
        raise ValueError(f"plane = {plane!r}: expected 'xz' or 'xy'")
    dirs, ok = _reachable_directions(model, pts, starts, seed)
    grid = _fibonacci(2000)
    dex = np.array([(_dex_from(dirs[i], ok[i], grid, math.radians(5.0)).dex if ok[i].any() else np.nan)
                    for i in range(pts.shape[0])])
    return {"a": a, "b": b, "dex": dex.reshape(B_.shape), "plane": plane, "offset": offset}
