"""Unrolled tenon-mortise slit geometry of a patterned tube (docs/model.md §4).

Pure geometry (numpy + shapely), no file formats.  Two coordinate systems are used:

*Pattern coordinates* ``(u, v)`` in mm (docs/model.md §4): ``u`` is arc length on the tube's **outer**
surface measured from the tube's *own* spine centre (``u = R_o φ``, ``0 ≤ u < 2π R_o``), ``v``
is the axial position from the start of the patterned section.  The spine occupies
``|u| ≤ β R_o / 2`` (mod ``2π R_o``); the cut region is ``β R_o/2 ≤ u ≤ (2π - β/2) R_o``.
Cuts are radial, so a pattern drawn in ``(φ, v)`` is the same through the wall.

*File coordinates* ``(X, Y)`` in mm (docs/model.md §4.1): ``X`` is the axial position from the tube's base
end (``X = base_length + v``), ``Y = u``.  The unrolled seam ``Y = 0 ≡ π·OD`` lies on the spine
centreline, so no cut crosses it and the spine is split between ``Y = 0`` and ``Y = π·OD``.
The inner tube of a segment is drawn in its own file with its own spine at ``Y = 0``; it is
assembled 180° from the outer tube (its spine at ``φ = π``), which the cut list records.

The slit (docs/model.md §4)
------------------
Slit ``k`` is centred at ``v_k = (k + 1/2)(d_s + d_g)``.  Its centreline is a dovetail wave of
``n`` periods ``p = 2 l_s - 2 a`` (``a = d_h / tan θ_s``): bottom plateaus at ``v_k - d_h/2``,
flanks rising/falling by ``d_h`` while running *back* by ``a`` (the undercut), top plateaus at
``v_k + d_h/2``.  The wave starts and ends half-way along a bottom plateau, at the spine edges,
so it is mirror-symmetric about the anti-spine ``u = π R_o`` (the centre of a top plateau when
``n`` is odd) and no flank or corner leaves the cut region as long as the round corner stays
clear of the spine (checked; :class:`PatternError` otherwise).

**Arc residual.**  The coupling equation ``n p = (2π - β) R_o`` rarely holds exactly (the paper
design leaves ``n p - (2π-β) R_o = +0.174 µm`` on the proximal outer tube).  The residual is
absorbed equally by the two end half-plateaus next to the spine (each changes by
``-residual/2``); ``l_s``, ``θ_s``, ``d_h``, the period and the neck are cut exactly as
designed, and the uncut spine arc is exactly ``β R_o``.  :func:`wave` reports the residual.

**Removed region.**  The centreline thickened to a constant perpendicular width ``d_s``: the
Minkowski sum of the centreline with a disc of diameter ``d_s`` (round joins at convex corners,
sharp inner corners, semicircular ends of radius ``d_s/2`` at the spine edges for stress
relief — exactly what one laser pass of kerf ``d_s`` along the centreline removes).  It is
built *exactly* as a closed contour of straight lines and circular arcs (:class:`Contour`,
vertices + DXF bulges), not by approximating a buffer; :func:`slit_region` flattens the arcs
to a shapely polygon with vertices *on* the arcs and a stated maximum chord error (sagitta).
The flattened polygon lies inside the exact region; its area deficit is about
``(2/3) (d_s/2) · chord · Σ|arc angles|``, measured 1.6e-6–2.1e-6 relative on the paper's
four tubes at the default 1 nm chord.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

from catr_fab import tolerances
from catr_fab.design.model import Slits, Tube
from catr_fab.errors import GeometryError, InputError
from catr_fab.design import slit_geometry
from catr_fab.fabrication import arcs

__all__ = [
    "PatternError",
    "Wave",
    "Contour",
    "wave",
    "slit_centre",
    "slit_centreline",
    "slit_contour",
    "slit_region",
    "flatten",
    "region_area",
    "tube_total_length",
    "tube_subject",
    "DEFAULT_CHORD",
]


#: Default maximum chord error (sagitta) in mm when arcs are flattened (see tolerances).
DEFAULT_CHORD = tolerances.ARC_CHORD


class PatternError(GeometryError, InputError):
    """The design (or a cut option) cannot be turned into a valid cut pattern.

    It is bad input (exit status 2): the message names the tube, the slit, the value and the rule.
    """


# ------------------------------------------------------------------------------ the wave


@dataclass(frozen=True, slots=True)
class Wave:
    """Where one tube's slit wave sits on the unrolled surface, mm (docs/model.md §4.1–§4.2).

    Only the placement: the slit's own dimensions stay on ``slits`` (the one slit type) and its
    formulas in :mod:`catr_fab.design.slit_geometry`.

    slits : the tube's :class:`~catr_fab.design.model.Slits`.
    R_o : outer radius.  r : half slit width ``d_s/2``.
    u0, u1 : cut region ``[β R_o/2, (2π - β/2) R_o]``.
    residual : ``n p - (u1 - u0)``, the first coupling equation's residual (> 0: the periods need
        more arc than the cut region offers).
    end : length of each end half-plateau measured from the spine edge, ``l_s/2 - residual/2``
        (the centreline itself starts ``r`` further in, where the round end begins).
    """

    slits: Slits
    R_o: float
    r: float
    u0: float
    u1: float
    residual: float
    end: float


def wave(tube: Tube, length: float) -> Wave:
    """The wave placement of ``tube`` on a patterned length ``length`` (mm; docs/model.md §4).

    ``length`` is the segment's patterned length ``L``; the pitch is the tube's ``d_s + d_g``
    (for a loaded design ``N (d_s + d_g) = L`` up to the ``pitch-residual`` check).  The
    coupling residual is split equally between the two end half-plateaus, so the spine arc is
    exactly ``β R_o``.
    """
    s = tube.slits
    R_o = tube.R_o
    u0 = s.beta * R_o / 2.0
    u1 = u0 + float(slit_geometry.cut_arc(R_o, s.beta))
    residual = float(slit_geometry.coupling_residual(R_o, s.beta, s.l_s, s.d_h, s.theta_s, s.n))
    return Wave(slits=s, R_o=R_o, r=s.d_s / 2.0, u0=u0, u1=u1, residual=residual,
                end=s.l_s / 2.0 - residual / 2.0)


def slit_centre(tube: Tube, length: float, k: int) -> float:
    """Axial centre ``v_k = (k + 1/2)(d_s + d_g)`` of slit ``k`` (mm from the pattern start; docs/model.md §4).

    Examples
    --------
    >>> from catr_fab import load_design
    >>> t = load_design().segments[0].outer
    >>> round(slit_centre(t, 30.0, 0), 12) == round(30.0 / 60 / 2, 12)
    True
    """
    return (k + 0.5) * tube.slits.pitch


def tube_subject(tube: Tube) -> str:
    return f"tube od {tube.od:g} mm"


def _check_wave(w: Wave, subject: str) -> None:
    """Raise :class:`PatternError` when the slit cannot be built inside its cut region."""
    r, a = w.r, w.slits.flank_run
    problems = []
    if w.slits.period <= 0:
        problems.append(f"period 2 l_s - 2 d_h/tan θ_s = {w.slits.period:.6g} mm must be positive")
    neck = w.slits.neck
    if neck <= 0:
        problems.append(f"tenon neck l_s - 2 d_h/tan θ_s = {neck:.6g} mm must be positive (docs/model.md §4)")
    # The round corner at the top of the first flank reaches u = u0 + end - a - r; it must not
    # cut into the spine.
    clear = w.end - a - r
    if clear < -tolerances.GEOMETRY_ABS:
        problems.append(
            f"the first flank's round corner reaches {-clear * 1000:.3f} µm into the spine "
            f"(end half-plateau l_s/2 - residual/2 = {w.end:.6g} mm must be ≥ d_h/tan θ_s + d_s/2 = "
            f"{a + r:.6g} mm; arc residual {w.residual * 1000:+.3f} µm)")
    # Inner (sharp) corners trim r·cot(θ_s/2) off each segment end on the concave side.
    trim = r / math.tan(w.slits.theta_s / 2.0)
    flank_len = w.slits.d_h / math.sin(w.slits.theta_s)
    if 2.0 * trim >= w.slits.l_s:
        problems.append(f"plateau l_s = {w.slits.l_s:.6g} mm is too short for the slit width: the inner corners "
                        f"need 2 (d_s/2) cot(θ_s/2) = {2 * trim:.6g} mm")
    if trim >= flank_len:
        problems.append(f"flank d_h/sin θ_s = {flank_len:.6g} mm is shorter than the inner-corner trim "
                        f"(d_s/2) cot(θ_s/2) = {trim:.6g} mm")
    if w.end - r - trim <= 0:
        problems.append(f"end half-plateau {w.end - r:.6g} mm is shorter than the inner-corner trim {trim:.6g} mm")
    # The material neck of a tenon lies between the round corners (radius d_s/2) at the feet of
    # its two flanks, centres l_s - 2a apart: l_s - 2a - d_s.
    mat_neck = w.slits.material_neck
    if neck > 0 and mat_neck <= 0:
        problems.append(f"material neck l_s - 2 d_h/tan θ_s - d_s = {mat_neck:.6g} mm: "
                        "the slit would cut the tenons off")
    if problems:
        raise PatternError(f"{subject}: cannot build the slit: " + "; ".join(problems))


def _centreline_k0(tube: Tube, length: float) -> np.ndarray:
    w = wave(tube, length)
    _check_wave(w, tube_subject(tube))
    b = slit_centre(tube, length, 0) - w.slits.d_h / 2.0
    t = b + w.slits.d_h
    ls, a, p = w.slits.l_s, w.slits.flank_run, w.slits.period
    pts = [(w.u0 + w.r, b)]
    for j in range(w.slits.n):
        # base: the middle of period j's bottom plateau (the wave's phase origin).
        base = w.u0 + w.end - ls / 2.0 + j * p
        pts += [(base + ls / 2.0, b), (base + ls / 2.0 - a, t), (base + 1.5 * ls - a, t),
                (base + 1.5 * ls - 2.0 * a, b)]
    pts.append((w.u1 - w.r, b))
    return np.asarray(pts, dtype=float)


@functools.lru_cache(maxsize=64)
def _centreline_k0_cached(tube: Tube, length: float) -> np.ndarray:
    arr = _centreline_k0(tube, length)
    arr.setflags(write=False)
    return arr


def slit_centreline(tube: Tube, length: float, k: int = 0) -> np.ndarray:
    """Centreline of slit ``k`` in pattern coordinates (docs/model.md §4).

    Parameters
    ----------
    tube : Tube
    length : float, mm — the segment's patterned length ``L``.
    k : int — slit index ``0..N-1`` (any integer is accepted; slits are congruent).

    Returns
    -------
    (4 n + 2, 2) float ndarray, mm — ``(u, v)`` vertices of the open dovetail polyline, from
    ``u = β R_o/2 + d_s/2`` to ``u = (2π - β/2) R_o - d_s/2`` (the round ends of radius
    ``d_s/2`` reach the spine edges exactly), all at ``v_k ± d_h/2``.  No two consecutive
    vertices coincide and no three are collinear.

    Raises
    ------
    PatternError
        When the slit cannot be built inside the cut region (neck ≤ 0, corner into the spine,
        plateaus or flanks too short for the slit width).
    """
    c = np.array(_centreline_k0_cached(tube, length))
    c[:, 1] += k * tube.slits.pitch
    return c


# --------------------------------------------------------------------------- contours


@dataclass(frozen=True)
class Contour:
    """A closed contour of lines and circular arcs, in the DXF LWPOLYLINE convention.

    points : (m, 2) float, mm — vertices (not repeated at the end).
    bulges : (m,) float — ``tan(φ/4)`` of the arc from vertex ``i`` to ``i+1`` (wrapping),
        ``φ`` its signed sweep (> 0 counter-clockwise); 0 for a straight line.
    """

    points: np.ndarray
    bulges: np.ndarray

    def translated(self, dx: float = 0.0, dy: float = 0.0) -> "Contour":
        return Contour(self.points + np.array([dx, dy]), self.bulges.copy())

    def swapped(self) -> "Contour":
        """The contour with its axes exchanged, ``(a, b) -> (b, a)``, kept counter-clockwise.

        Exchanging axes is a reflection: it reverses the orientation and the sign of every
        arc; reversing the vertex order restores both.
        """
        pts = self.points[::-1, ::-1].copy()
        # Segment j of the reversed contour runs from old vertex m-1-j to m-2-j: it is old
        # segment m-2-j reversed (-bulge) and reflected (-bulge again).
        m = len(self.bulges)
        idx = (m - 2 - np.arange(m)) % m
        return Contour(pts, self.bulges[idx].copy())


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _offset_contour(P: np.ndarray, rho: float, fillet: float) -> Contour:
    """Closed boundary of an open polyline thickened by ``rho`` on each side.

    Convex corners and both ends get arcs of radius ``rho`` about the vertex; inner corners
    are sharp (``fillet = 0``), or — for a contour offset inward by ``fillet`` from a region of
    half-width ``rho + fillet`` — arcs of radius ``fillet`` about that region's sharp corner.
    The contour runs counter-clockwise: along the right side forward, round the end, back
    along the left side, round the start.
    """
    d = _unit(np.diff(P, axis=0))                      # (m-1, 2) segment directions
    n = np.column_stack([-d[:, 1], d[:, 0]])          # left normals
    pts: list[tuple[float, float]] = []
    bul: list[float] = []

    def add(p, b=0.0):
        pts.append((float(p[0]), float(p[1])))
        bul.append(float(b))

    def turn(i):  # signed turn angle at interior vertex i (between segments i-1 and i)
        a, b = d[i - 1], d[i]
        return math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1])

    def miter(i, side, dist, tau):  # sharp corner of the side offset by dist at vertex i
        return P[i] + side * dist * (n[i - 1] + n[i]) / (1.0 + math.cos(tau))

    m = len(P)
    add(P[0] - rho * n[0])
    for i in range(1, m - 1):                          # right side, forward
        tau = turn(i)
        if tau > 0:                                     # left turn: right side convex
            add(P[i] - rho * n[i - 1], math.tan(tau / 4.0))
            add(P[i] - rho * n[i])
        else:
            M = miter(i, -1.0, rho + fillet, tau)
            if fillet > 0:
                add(M + fillet * n[i - 1], math.tan(tau / 4.0))
                add(M + fillet * n[i])
            else:
                add(M)
    add(P[-1] - rho * n[-1], 1.0)                      # end cap: half circle CCW
    add(P[-1] + rho * n[-1])
    for i in range(m - 2, 0, -1):                      # left side, backward
        tau = turn(i)
        if tau < 0:                                     # right turn: left side convex
            add(P[i] + rho * n[i], math.tan(-tau / 4.0))
            add(P[i] + rho * n[i - 1])
        else:
            M = miter(i, 1.0, rho + fillet, tau)
            if fillet > 0:
                add(M - fillet * n[i], math.tan(-tau / 4.0))
                add(M - fillet * n[i - 1])
            else:
                add(M)
    add(P[0] + rho * n[0], 1.0)                        # start cap back to the first vertex
    return Contour(np.asarray(pts, dtype=float), np.asarray(bul, dtype=float))


@functools.lru_cache(maxsize=64)
def _contour_k0(tube: Tube, length: float, kerf: float) -> Contour:
    r = tube.slits.d_s / 2.0
    if kerf < 0 or not math.isfinite(kerf):
        raise PatternError(f"kerf = {kerf!r} mm: must be a non-negative finite width")
    if tube.slits.d_s - kerf <= tolerances.KERF_MATCH:
        raise PatternError(
            f"{tube_subject(tube)}: slit 0 (and every one of its {tube.slits.N} congruent slits) is "
            f"d_s = {tube.slits.d_s:g} mm wide, not wider than the kerf {kerf:g} mm by more than "
            f"{tolerances.KERF_MATCH:g} mm: an outline cut cannot compensate it "
            "(use --mode centreline when the kerf equals d_s)")
    P = np.array(_centreline_k0_cached(tube, length))
    return _offset_contour(P, r - kerf / 2.0, kerf / 2.0)


def slit_contour(tube: Tube, length: float, k: int = 0, kerf: float = 0.0) -> Contour:
    """Exact closed contour (lines + arcs) of slit ``k``, pattern coordinates (docs/model.md §4).

    ``kerf = 0`` gives the removed region itself.  ``kerf > 0`` gives the kerf-compensated
    tool path: the region offset inward by ``kerf/2`` (straight sides and end/convex arcs move
    in by ``kerf/2``; each sharp inner corner becomes an arc of radius ``kerf/2`` about it), so
    that a beam of width ``kerf`` following it removes exactly the region.

    Raises
    ------
    PatternError
        When the slit cannot be built, or is not wider than the kerf (naming the slit).
    """
    c = _contour_k0(tube, length, float(kerf))
    return Contour(c.points + np.array([0.0, k * tube.slits.pitch]), c.bulges.copy())


def _arc_steps(sweep: float, radius: float, chord: float) -> int:
    """Sub-segments for an arc so that the sagitta of each chord is at most ``chord``."""
    step = arcs.sagitta_step(radius, chord)
    k = max(1, int(math.ceil(abs(sweep) / step - 1e-12)))
    # An even count puts a vertex at the middle of every arc: the tips of the round slit ends,
    # which touch the spine edges, are then exact polygon vertices.
    return k + (k % 2)


def flatten(contour: Contour, chord: float = DEFAULT_CHORD) -> np.ndarray:
    """Vertices of ``contour`` with every arc replaced by chords of sagitta ≤ ``chord`` (mm).

    Returns (m, 2) float, mm, not closed (first vertex not repeated).  Arc vertices lie on the
    exact arcs, so the polygon is inscribed in the exact region; every arc is split into an even
    number of chords so that its midpoint (the tip of a round slit end) is a vertex.
    """
    if not chord > 0:
        raise ValueError(f"chord = {chord!r} mm: must be positive")
    P, B = contour.points, contour.bulges
    m = len(P)
    out = []
    for i in range(m):
        A = P[i]
        out.append(A)
        b = B[i]
        if b == 0.0:
            continue
        a = arcs.arc(A, P[(i + 1) % m], b)
        centre, R, a0, phi = a.centre, a.radius, a.start, a.sweep
        k = _arc_steps(phi, R, chord)
        ang = a0 + phi * np.arange(1, k) / k
        out.extend(np.column_stack([centre[0] + R * np.cos(ang), centre[1] + R * np.sin(ang)]))
    return np.asarray(out, dtype=float)


def slit_region(tube: Tube, length: float, k: int = 0, chord: float = DEFAULT_CHORD) -> Polygon:
    """Removed region of slit ``k`` as a shapely Polygon in pattern coordinates ``(u, v)``, mm.

    The exact construction of :func:`slit_contour` (``kerf = 0``: the centreline thickened to
    perpendicular width ``d_s``, round joins and round ends of radius ``d_s/2``, sharp inner
    corners) with each arc flattened to chords of sagitta at most ``chord`` mm (vertices on the
    arcs; default :data:`DEFAULT_CHORD` = 1 nm: relative area error 1.6e-6–2.1e-6 on the paper's
    tubes, ≈ 2000–3100 vertices per slit).
    The region lies in ``β R_o/2 ≤ u ≤ (2π - β/2) R_o`` and touches both bounds at the tips of
    its round ends, so the uncut spine across the seam is exactly ``β R_o``; it spans
    ``v_k ± (d_h + d_s)/2``.  Region ``k`` is region 0 translated by ``k (d_s + d_g)`` in ``v``.
    Exterior ring counter-clockwise, no holes.

    Raises
    ------
    PatternError
        When the slit cannot be built inside its cut region.
    """
    pts = flatten(slit_contour(tube, length, 0), chord)
    pts = pts + np.array([0.0, k * tube.slits.pitch])
    return Polygon(pts)


def region_area(tube: Tube) -> float:
    """Exact area of one slit region, mm² — an independent closed form for tests and the cut list.

    A polyline of length ``Λ`` thickened by ``r = d_s/2`` with round ends and joins has area
    ``2 r Λ + π r² + Σ r² (|τ|/2 - tan(|τ|/2))`` over its corners of turn ``τ``; every corner of
    the dovetail turns by ``π - θ_s`` and there are ``4 n`` of them.  Valid while the region does
    not overlap itself (which :func:`slit_centreline` guarantees).
    """
    s = tube.slits
    r = s.d_s / 2.0
    cut = float(slit_geometry.cut_arc(tube.R_o, s.beta))
    flank = s.d_h / math.sin(s.theta_s)
    # The centreline advances cut - 2r in u; its 2n flanks each run back by a, so the plateaus
    # total cut - 2r + 2n a whatever the arc residual (which sits in the end plateaus).
    Lam = cut - 2.0 * r + 2.0 * s.n * s.flank_run + 2.0 * s.n * flank
    tau = math.pi - s.theta_s
    return 2.0 * r * Lam + math.pi * r * r + 4 * s.n * r * r * (tau / 2.0 - math.tan(tau / 2.0))


# ----------------------------------------------------------------------- the cut sheet


def tube_total_length(tube: Tube, length: float) -> float:
    """Whole tube length, rigid base + pattern + tip land (mm)."""
    return tube.base_length + length + tube.tip_length
