"""Fabrication checks measured on the cut-pattern geometry (docs/model.md §4, §4.3).

Unlike :func:`catr_fab.validation.design_checks.design_checks`, which follow from the slit parameters, these
*measure* the shapely polygons that :mod:`catr_fab.fabrication.pattern` builds (arcs flattened with vertices
on the arcs, so distances between straight edges are exact and distances involving arcs are
over-estimated by at most the chord error, :data:`FAB_CHORD`):

- ``fab-slit-width``: width of every slit across the top plateau at the anti-spine
  ``u = π R_o`` (the middle of a plateau for odd ``n``), vs ``d_s`` and vs the kerf;
- ``fab-web``: the thinnest material between adjacent slits, ``min distance(slit k, slit k+1)``;
  closed form ``(d_s + d_g) - d_h - d_s`` because the undercut plateaus overlap in ``u``;
- ``fab-neck``: the thinnest tenon neck, the material width between the round corners at the
  feet of a tenon's two flanks (measured along the plateau lines ``v_k ± d_h/2``), closed form
  ``l_s - 2 d_h/tan θ_s - d_s``;
- ``fab-spine``: the uncut spine across the seam, ``min u + (2π R_o - max u)`` on the outer
  surface (closed form ``β R_o``), reported also on the inner surface (``× R_i/R_o``, the
  narrower one, which is compared with the minimum feature);
- ``fab-kerf-features``: every material feature (web, neck, spine) vs the kerf;
- ``fab-inside``: every slit inside the pattern section (``0 ≤ v ≤ L`` and the cut region);
- ``fab-disjoint``: no slit touching or overlapping another (an R-tree query over all slits);
- ``fab-valid``: every slit a valid simple polygon without holes, no zero-length edges;
- ``fab-fiducial``: where the engraved spine fiducial goes (a warning when the tube has no
  uncut base or tip land to carry it);
- ``fab-pattern``: the slit could not be built at all (then the others are skipped).

Levels follow :mod:`catr_fab.validation.design_checks`: ``error`` when the part cannot be cut as drawn, ``warning``
below the configurable minimum feature (``rules.min_feature``) or the kerf, ``info`` otherwise.
Checks never raise.
"""

from __future__ import annotations

import copy
import functools
import math

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from catr_fab import tolerances
from catr_fab.design.model import Robot, Segment, Tube
from catr_fab.fabrication.pattern import (
    PatternError,
    flatten,
    slit_centre,
    slit_centreline,
    slit_contour,
    wave,
)
from catr_fab.design import slit_geometry
from catr_fab.check import Check

__all__ = ["FAB_CHORD", "fabrication_checks", "measure_tube", "tube_fabrication_checks"]

#: Chord error (mm) of the polygons the checks measure: 10 nm (≈ 740 vertices a slit) keeps the
#: checks below 0.1 ms a slit (all slits are measured at once); straight-edge distances (web,
#: slit width, spine) are exact anyway, and arc-bounded ones (neck, between two arcs) err on the
#: safe side by at most 2 × 10 nm.
FAB_CHORD = 1e-5


def _slit_coords(tube: Tube, length: float, chord: float) -> np.ndarray:
    """Vertices of every slit polygon, ``(N, m, 2)`` mm: slit 0's flattened contour moved by ``k`` pitches.

    One numpy addition builds all the slits (each row is exactly ``base + (0, k × pitch)``, the
    polygon slit ``k`` is cut from), instead of one Python ``Polygon`` call per slit.
    """
    base = flatten(slit_contour(tube, length, 0), chord)
    s = tube.slits
    coords = np.repeat(base[None, :, :], s.N, axis=0)
    coords[:, :, 1] += (np.arange(s.N) * s.pitch)[:, None]
    return coords


def _crossings(a: np.ndarray, b: np.ndarray, axis: int, level) -> tuple[np.ndarray, np.ndarray]:
    """Where the edges ``a -> b`` (``(N, m, 2)``) of every ring cross the line ``x[axis] = level``.

    ``level`` is one value or one per ring.
    An edge crosses when its two ends lie on opposite sides (half-open: a vertex on the line
    counts once), so every closed ring crosses an even number of times and, sorted along the
    line, the crossings bound the runs inside the polygon: ``[c0, c1], [c2, c3], ...``.  Returns
    ``(ring, position)`` of every crossing, sorted by ring, then by position along the line.
    """
    lv = np.broadcast_to(np.asarray(level, dtype=float), a.shape[:1])[:, None]
    xa, xb = a[:, :, axis], b[:, :, axis]
    ring, i = np.nonzero((xa < lv) != (xb < lv))
    xa, xb = xa[ring, i], xb[ring, i]
    ya, yb = a[ring, i, 1 - axis], b[ring, i, 1 - axis]
    pos = ya + (lv[ring, 0] - xa) / (xb - xa) * (yb - ya)
    order = np.lexsort((pos, ring))
    return ring[order], pos[order]


def _rank(ring: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Index of each sorted crossing within its ring, and every ring's crossing count."""
    count = np.bincount(ring, minlength=n)
    start = np.cumsum(count) - count
    return np.arange(len(ring)) - start[ring], count


def _inside_lengths(a: np.ndarray, b: np.ndarray, axis: int, level: float, lo: float, hi: float) -> np.ndarray:
    """Per ring, the length of the segment ``x[axis] = level``, ``lo..hi`` along it, inside the polygon."""
    ring, pos = _crossings(a, b, axis, level)
    pos = np.clip(pos, lo, hi)
    rank, _ = _rank(ring, len(a))
    even = np.flatnonzero(rank % 2 == 0)
    return np.bincount(ring[even], weights=pos[even + 1] - pos[even], minlength=len(a))


def _material_pieces(a: np.ndarray, b: np.ndarray, level: np.ndarray, u_lo: float, u_hi: float,
                     tol: float) -> np.ndarray:
    """Lengths of material along ``v = level[k]`` between the parts of slit ``k`` (all slits at once).

    The gaps between one ring's consecutive inside runs; the end pieces (reaching ``u_lo`` or
    ``u_hi``, within ``tol``) and empty gaps are left out.
    """
    ring, pos = _crossings(a, b, 1, level)
    rank, count = _rank(ring, len(a))
    j = np.flatnonzero((rank % 2 == 1) & (rank + 1 < count[ring]))
    x0, x1 = pos[j], pos[j + 1]
    keep = (x1 - x0 > 0) & (x0 > u_lo + tol) & (x1 < u_hi - tol)
    return (x1 - x0)[keep]


def _webs(polys: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """``distance(slit k, slit k + 1)`` for every adjacent pair, measured on the two polygons.

    GEOS gets only the parts that can hold the closest points: with a reach ``M``, slit ``k`` is
    clipped to ``v ≥ v_min(k+1) - M`` and slit ``k + 1`` to ``v ≤ v_max(k) + M``.  Two closest
    points at distance ``d ≤ M`` lie in those parts, so the clipped distance ``d'`` (never below
    ``d``) equals ``d`` whenever ``d' ≤ M``.  The first pass reaches the bounding boxes' axial gap
    (or 0) plus 1e-3 of the slit height, which holds the plateaus' facing edges (the closest pair
    of an undercut pattern); a pair it does not settle is clipped again with ``M = d'`` (so
    ``d ≤ M``) plus that margin, and a clip left empty falls back to the whole polygons.
    """
    n = len(polys) - 1
    if n < 1:
        return np.empty(0)
    top, bottom = bounds[:-1, 3], bounds[1:, 1]
    margin = 1e-3 * (bounds[:-1, 3] - bounds[:-1, 1])
    u_lo, u_hi = bounds[:, 0].min() - 1.0, bounds[:, 2].max() + 1.0
    v_lo, v_hi = bounds[:, 1].min() - 1.0, bounds[:, 3].max() + 1.0

    def clipped(pairs: np.ndarray, reach: np.ndarray) -> np.ndarray:
        a = [shapely.clip_by_rect(polys[k], u_lo, bottom[k] - m, u_hi, v_hi) for k, m in zip(pairs, reach)]
        b = [shapely.clip_by_rect(polys[k + 1], u_lo, v_lo, u_hi, top[k] + m) for k, m in zip(pairs, reach)]
        return shapely.distance(np.array(a, dtype=object), np.array(b, dtype=object))

    out = np.full(n, np.nan)
    todo = np.arange(n)
    reach = np.maximum(bottom - top, 0.0) + margin
    d = clipped(todo, reach)
    settled = d <= reach
    out[settled] = d[settled]
    again = np.flatnonzero(~settled & np.isfinite(d))
    if len(again):
        out[again] = clipped(again, d[again] + margin[again])
    left = np.flatnonzero(~np.isfinite(out))
    if len(left):
        out[left] = shapely.distance(polys[left], polys[left + 1])
    return out


@functools.lru_cache(maxsize=16)
def _measure_tube(segment: Segment, which: str, chord: float) -> dict:
    tube = segment.tube(which)
    s = tube.slits
    L = segment.length
    w = wave(tube, L)
    coords = _slit_coords(tube, L, chord)
    ends = np.concatenate([coords[:, 1:], coords[:, :1]], axis=1)     # edge k: coords[:, k] -> ends[:, k]
    polys = shapely.polygons(np.concatenate([coords, coords[:, :1]], axis=1))
    exact = slit_contour(tube, L, 0)
    edges = np.hypot(*(np.roll(exact.points, -1, axis=0) - exact.points).T)

    # width along the vertical line u = π R_o, v = -1..L+1 (its inside runs, summed per slit)
    widths = _inside_lengths(coords, ends, 0, math.pi * tube.R_o, -1.0, L + 1.0)
    flank_gap = _flank_gap(polys[0], slit_centreline(tube, L, 0), s.d_s)
    bounds = shapely.bounds(polys)
    webs = _webs(polys, bounds)
    centres = np.array([slit_centre(tube, L, k) for k in range(s.N)])
    tol = 1e-9
    # material along the plateau lines v_k ± d_h/2 between the slit's parts (the tenon necks)
    necks = np.concatenate([_material_pieces(coords, ends, centres + side * (s.d_h / 2.0), w.u0 - 0.01, w.u1 + 0.01,
                                             tol) for side in (-1.0, 1.0)])
    u_min, v_min = bounds[:, 0].min(), bounds[:, 1].min()
    u_max, v_max = bounds[:, 2].max(), bounds[:, 3].max()
    spine_outer = u_min + (2.0 * math.pi * tube.R_o - u_max)
    tree = shapely.STRtree(polys)
    pairs = tree.query(polys, predicate="intersects")
    touching = int(np.sum(pairs[0] < pairs[1]))
    bad = ~shapely.is_valid(polys) | (shapely.get_num_interior_rings(polys) != 0)
    return {
        "slit_count": len(polys),
        "slit_width_min": float(widths.min()),
        "slit_width_max": float(widths.max()),
        "web": float(webs.min()) if len(webs) else None,
        "neck": float(necks.min()) if len(necks) else math.nan,
        "spine_outer": float(spine_outer),
        "spine_inner": float(spine_outer * tube.R_i / tube.R_o),
        "u_min": float(u_min), "u_max": float(u_max), "v_min": float(v_min), "v_max": float(v_max),
        "touching_pairs": touching,
        "invalid_slits": [int(k) for k in np.flatnonzero(bad)],
        "min_edge": float(edges.min()),
        "area": float(polys[0].area),
        "arc_residual": w.residual,
        "flank_gap": flank_gap,
    }


def measure_tube(segment: Segment, which: str, chord: float = FAB_CHORD) -> dict:
    """Measure one tube's cut pattern on its polygons (mm).  Raises :class:`PatternError`.

    Returns a dict: ``slit_count``, ``slit_width_min``/``max``, ``web`` (min over adjacent
    pairs), ``neck`` (min material neck over all slits), ``spine_outer``, ``spine_inner``,
    ``u_min``, ``u_max``, ``v_min``, ``v_max`` (extent of all slits), ``touching_pairs``,
    ``invalid_slits``, ``min_edge`` (shortest edge of the exact contour), ``area`` (one slit).

    Every slit's own polygon is measured, all slits at once: widths and necks from the crossings
    of the polygon edges with the measuring lines (numpy over all slits), webs with GEOS on the
    facing parts of each adjacent pair, validity and overlaps with shapely's array functions.
    Memoised on ``(segment, which, chord)`` (the kerf and mode of a cut do not change the
    polygons); callers get their own copy.
    """
    return copy.deepcopy(_measure_tube(segment, which, float(chord)))


def _flank_gap(poly: Polygon, centreline: np.ndarray, width: float) -> float | None:
    """Axial gap of the removed region across the middle of the first flank (mm).

    This is the travel one slit gives before its dovetail flanks touch when it opens (the tenon
    lock, closed form ``d_s / cos θ_s``, docs/model.md §3.4), measured on the polygon: the
    vertical line through the flank's midpoint cuts the region in one piece around the centreline.
    """
    a, b = centreline[1], centreline[2]          # the first flank: bottom plateau end -> top start
    mid = (a + b) / 2.0
    # The chord is the flank's own only while it stays clear of the plateaus' strips:
    # d_h/2 - r / cos θ_s > r, i.e. d_h > d_s (1 + 1/cos θ_s); otherwise it is not measured.
    rise = abs(b[1] - a[1])
    cos_t = abs(b[0] - a[0]) / math.hypot(*(b - a))
    # A vertical flank (θ_s = π/2, cos θ_s = 0) never locks by its flanks: nothing to measure.
    if cos_t <= 0.0 or rise <= width * (1.0 + 1.0 / cos_t):
        return None
    line = LineString([(mid[0], mid[1] - 1.0), (mid[0], mid[1] + 1.0)])
    cut = line.intersection(poly)
    for g in getattr(cut, "geoms", [cut]):
        y0, y1 = g.bounds[1], g.bounds[3]
        if y0 <= mid[1] <= y1:
            return float(y1 - y0)
    return None


def _lvl(error: bool, warn: bool) -> str:
    return "error" if error else "warning" if warn else "info"


def tube_fabrication_checks(segment: Segment, which: str, min_feature: float, kerf: float = 0.0,
                            mode: str = "outline", chord: float = FAB_CHORD) -> tuple[list[Check], dict | None]:
    """Fabrication checks of one tube and the measurements they used (``None`` if unbuildable).

    Pure and deterministic, so memoised (``analyse`` and ``cut`` in one build ask for the same
    tubes); callers get their own copies.
    """
    checks, measured = _tube_fabrication_checks(segment, which, float(min_feature), float(kerf), mode, float(chord))
    return list(checks), copy.deepcopy(measured)


@functools.lru_cache(maxsize=16)
def _tube_fabrication_checks(segment: Segment, which: str, min_feature: float, kerf: float,
                             mode: str, chord: float) -> tuple[tuple[Check, ...], dict | None]:
    checks, measured = _tube_fabrication_checks_uncached(segment, which, min_feature, kerf, mode, chord)
    return tuple(checks), measured


def _tube_fabrication_checks_uncached(segment: Segment, which: str, min_feature: float, kerf: float,
                                      mode: str, chord: float) -> tuple[list[Check], dict | None]:
    subject = f"{segment.name}.{which}"
    tube = segment.tube(which)
    s = tube.slits
    L = segment.length
    try:
        m = measure_tube(segment, which, chord)
    except PatternError as exc:
        return [Check("fab-pattern", "error", f"{subject}: {exc}", subject)], None
    out: list[Check] = []
    gtol = tolerances.GEOMETRY_ABS

    wmin, wmax = m["slit_width_min"], m["slit_width_max"]
    too_narrow = mode == "outline" and kerf > 0 and wmin < kerf
    out.append(Check(
        "fab-slit-width", _lvl(too_narrow or abs(wmin - s.d_s) > gtol or abs(wmax - s.d_s) > gtol, False),
        (f"{subject}: slit width measured {wmin:.6f}–{wmax:.6f} mm at u = π R_o over {m['slit_count']} slits "
         f"(d_s = {s.d_s:g} mm)" + (f"; narrower than the kerf {kerf:g} mm" if too_narrow else
                                    f"; kerf {kerf:g} mm ({mode})")),
        subject, wmin, s.d_s, "mm"))

    web = m["web"]
    if web is None:
        out.append(Check("fab-web", "info", f"{subject}: a single slit has no neighbour, no web to measure",
                         subject, None, min_feature, "mm"))
        web = math.inf
    else:
        out.append(Check(
            "fab-web", _lvl(web <= gtol, web < min_feature),
            (f"{subject}: thinnest web between adjacent slits measured {web:.6f} mm (closed form "
             f"pitch - d_h - d_s = {s.web:.6f} mm; minimum feature {min_feature:g} mm)"
             + ("; adjacent slits touch or overlap" if web <= gtol else "")),
            subject, web, min_feature, "mm"))

    neck = m["neck"]
    out.append(Check(
        "fab-neck", _lvl(not neck > gtol, not neck >= min_feature),
        (f"{subject}: thinnest tenon neck measured {neck:.6f} mm between the round corners at the flank "
         f"feet (closed form l_s - 2 d_h/tan θ_s - d_s = {s.material_neck:.6f} mm; minimum feature "
         f"{min_feature:g} mm)"),
        subject, neck, min_feature, "mm"))

    sp_o, sp_i = m["spine_outer"], m["spine_inner"]
    out.append(Check(
        "fab-spine", _lvl(sp_i < min_feature, False),
        (f"{subject}: uncut spine measured {sp_o:.6f} mm on the outer surface (β R_o = "
         f"{float(slit_geometry.spine_arc(tube.R_o, s.beta)):.6f} mm), {sp_i:.6f} mm on the inner surface (minimum feature {min_feature:g} mm)"),
        subject, sp_i, min_feature, "mm"))

    if kerf > 0:
        small = [(name, val) for name, val in (("web", web), ("neck", neck), ("spine", sp_i)) if val < kerf]
        out.append(Check(
            "fab-kerf-features", _lvl(False, bool(small)),
            (f"{subject}: material features vs kerf {kerf:g} mm: "
             + (", ".join(f"{n} {v:.4f} mm is narrower" for n, v in small) if small else
                f"web {web:.4f}, neck {neck:.4f}, spine {sp_i:.4f} mm all wider")),
            subject, float(min(web, neck, sp_i)), kerf, "mm"))

    w = wave(tube, L)
    inside = (m["v_min"] >= -gtol and m["v_max"] <= L + gtol
              and m["u_min"] >= w.u0 - gtol and m["u_max"] <= w.u1 + gtol)
    out.append(Check(
        "fab-inside", _lvl(not inside, False),
        (f"{subject}: slits span v = {m['v_min']:.6f}..{m['v_max']:.6f} mm of the pattern section 0..{L:g} mm "
         f"and u = {m['u_min']:.6f}..{m['u_max']:.6f} mm of the cut region {w.u0:.6f}..{w.u1:.6f} mm"
         + ("" if inside else ": a slit leaves the pattern section")),
        subject, m["v_max"], L, "mm"))

    tp = m["touching_pairs"]
    out.append(Check(
        "fab-disjoint", _lvl(tp > 0, False),
        f"{subject}: {tp} pair(s) of slits touch or overlap among {m['slit_count']}",
        subject, float(tp), 0.0, ""))

    bad = m["invalid_slits"]
    zero = m["min_edge"] <= gtol
    out.append(Check(
        "fab-valid", _lvl(bool(bad) or zero, False),
        (f"{subject}: {m['slit_count']} slit polygons, {len(bad)} invalid"
         + (f" (slits {bad[:5]})" if bad else "")
         + f"; shortest contour edge {m['min_edge'] * 1000:.3f} µm"),
        subject, float(len(bad)), 0.0, ""))

    rigid = tube.base_length > 0 or tube.tip_length > 0
    out.append(Check(
        "fab-fiducial", _lvl(False, not rigid),
        (f"{subject}: fiducial tick across the spine centreline at X = "
         + (f"{tube.base_length / 2:g} mm (middle of the rigid base)" if tube.base_length > 0 else
            f"{tube.base_length + L + tube.tip_length / 2:g} mm (middle of the tip land)" if rigid else
            "— none: the tube has no uncut section to engrave it on")),
        subject, None, None, ""))

    out.append(Check(
        "fab-arc-residual", "info",
        (f"{subject}: n p - (2π - β) R_o = {m['arc_residual'] * 1000:+.4f} µm absorbed equally by the two end "
         "half-plateaus at the spine edges (period, neck and spine cut as designed)"),
        subject, m["arc_residual"], None, "mm"))
    return out, m


def fabrication_checks(robot: Robot, kerf: float = 0.0, mode: str = "outline",
                       min_feature: float | None = None, chord: float = FAB_CHORD) -> list[Check]:
    """Fabrication checks of every tube, proximal outer first (docs/model.md §4.3)."""
    mf = robot.rules.min_feature if min_feature is None else min_feature
    out: list[Check] = []
    for seg, which, _ in robot.tubes():
        checks, _m = tube_fabrication_checks(seg, which, mf, kerf, mode, chord)
        out += checks
    return out
