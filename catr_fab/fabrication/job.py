"""Rotary tube-laser toolpaths: cut order, pierces, lead-ins, kerf, linearisation, time (docs/job.md).

Pure planning (numpy only, no file formats): :func:`plan_tube` turns one tube of a design and a
:class:`Machine` profile into a :class:`TubeJob` — the ordered laser runs in the machine's own
quantised coordinates, the feed of every move and the time estimate.  Writing the program text is
:mod:`catr_fab.io.gcode`'s job, reading a profile file :mod:`catr_fab.io.machine_toml`'s.

Coordinates (docs/model.md §4.1, §8): ``X`` is axial, mm from the tube's base end
(``X = base_length + v``); ``Y = u`` is arc length on the outer surface from the tube's own spine
centreline.  The rotary axis reads ``A = s · 360 Y / (π OD) + A0`` (``s`` = the profile's
``rotary_sign``, ``A0`` = its ``rotary_zero``: 0 on the spine centreline by default).  A straight
line in ``(X, Y)`` is a straight line in ``(X, A)`` (a helix on the tube), so only arcs need
linearising, and they are linearised in ``(X, Y)`` *before* the wrap — a circle in ``Y`` is not a
circle in ``A`` unless ``π OD = 360``.

Toolpath rules (each one is also written into the program header and ``job.json``):

1. Outline mode cuts the exact slit contour offset by ``kerf/2`` into the removed region
   (:func:`catr_fab.fabrication.pattern.slit_contour`); centreline mode runs each slit's
   centreline once, with a beam whose kerf equals ``d_s``.
2. Every through-cut is pierced inside the removed region: outline slits on the slit centreline
   (the points farthest from kept material, ``d_s/2`` from both edges) on the plateau nearest the
   anti-spine, reaching the contour by a lead-in (a tangent arc or a line of the profile's length,
   clamped to the plateau) that stays within ``d_s/2 - kerf/2`` of that plateau's centreline, so
   the beam never touches kept material; the contour is then cut once round and the beam switched
   off where it started (no lead-out).  Centreline slits are pierced at one round end's centre and
   cut end to end (no lead-in: any would cut kept material), alternately from each end.
3. Order: the fiducial engraved first (engrave power and feed, no pierce), then the slits from the
   base end to the tip (``k = 0 .. N-1``; the stock is held on the tip side, so the slit being cut
   always has uncut, stiff tube between it and the support, and the already-cut pattern hangs on
   the free base side), then the parting cut: one full turn at ``X = W + kerf/2`` (``W`` = the
   tube's length), whose kerf falls in the stock beyond the tip, pierced on that line.
4. The beam is off for every rapid; no programmed point leaves ``0 ≤ X ≤ W + kerf/2``.

Time model: feed moves take their surface length over the profile's feed (the feed words are
computed so that the surface speed is the profile's: G94 per-move F, or G93 inverse time);
rapids take ``max(|ΔX|/rapid_axial, |ΔA|/rapid_rotary)`` (coordinated, no acceleration modelled);
each pierce adds its dwell.  Timing starts at ``X 0, A`` on the spine, where the program begins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from catr_fab import tolerances
from catr_fab.design.model import Segment
from catr_fab.fabrication.arcs import sagitta_step
from catr_fab.fabrication.pattern import (PatternError, flatten, slit_centreline, slit_contour,
                                          tube_total_length, Contour)
from catr_fab.fabrication.machine import Machine
from catr_fab.fabrication.sheet import cut_sheet

__all__ = ["Run", "TubeJob", "plan_tube", "plan_job", "job_summary", "OPERATOR_SETS"]

#: Share of a plateau's half-length a lead-in may use, so it keeps clear of the corners.
LEAD_PLATEAU_SHARE = 0.9

#: What a machine operator must still set; the program cannot (written to the header and job.json).
OPERATOR_SETS = (
    "work offsets: axial 0 at the tube's base end, faced square (the previous part's parting cut or a facing cut); "
    "rotary 0 where the profile's rotary_zero expects it; the uncut stock has no spine yet, so any angle will do "
    "for the outer tube, and the inner tube is assembled 180 deg from it (see cutlist.json registration)",
    "focus height and nozzle stand-off on the tube's outer surface, assist gas type and pressure",
    "pulse frequency, pulse width and the power scaling of the power words, tuned on a test cut so that the "
    "measured kerf equals the kerf this program compensates (or d_s per tube in centreline mode)",
    "the pierce dwell for the wall and material, if the profile's value does not pierce cleanly",
    "HAL wiring of the laser on/off and power words, axis velocity and acceleration limits, rotary wrap and soft "
    "limits, and the path blending tolerance (the program sets the profile's path control words)",
    "the tube support: a guide bushing at the beam, the chuck on the tip side, and a catcher for the part when "
    "the parting cut frees it",
)


@dataclass(frozen=True)
class Run:
    """One laser-on pass: a pierce (or engrave start) and the moves that follow it.

    kind : ``"engrave"`` | ``"slit"`` | ``"parting"``.  label : ``"fiducial"``, ``"slit 12"``, ``"parting"``.
    xy : (m, 2) float, mm — ``(X, Y)`` on the unrolled outer surface, exact (before quantising);
        ``xy[0]`` is where the beam comes on.
    lead : number of leading moves that form the lead-in (0: none).
    pierce : the beam comes on standing still and dwells (through-cuts) or not (engrave).
    power, feed : the profile's power number and surface feed (mm/min) of this pass.
    prog : (m', 2) float — the same path in program coordinates (axial in program units, rotary
        deg), quantised to the profile's decimals, consecutive repeats dropped.
    """

    kind: str
    label: str
    xy: np.ndarray
    lead: int
    pierce: bool
    power: float
    feed: float
    prog: np.ndarray = field(repr=False, default=None)


@dataclass(frozen=True)
class TubeJob:
    """The whole program of one tube, in cutting order, with its feeds and time estimate.

    runs : tuple of :class:`Run`.  feeds : per run, (m'-1,) float — the F word of each move.
    home : program coordinates where the program starts (axial 0, rotary on the spine).
    seconds : {"cut", "engrave", "dwell", "rapid", "laser_on", "total"}; lengths in mm.
    """

    name: str
    segment: str
    which: str
    od: float
    total_length: float
    x_max: float
    mode: str
    kerf: float
    offset: float
    machine: Machine
    runs: tuple
    feeds: tuple
    home: tuple
    seconds: dict
    lengths: dict
    rules: tuple
    lead: dict


# ------------------------------------------------------------------------------ geometry


def _uv_to_xy(pts: np.ndarray, xb: float) -> np.ndarray:
    return np.column_stack([pts[:, 1] + xb, pts[:, 0]])


def _plateau_near_antispine(P: np.ndarray, R_o: float) -> int:
    """Index ``j`` of the centreline plateau (segment of constant ``v``) nearest ``u = π R_o``."""
    flat = np.flatnonzero(np.abs(np.diff(P[:, 1])) < tolerances.GEOMETRY_ABS)
    mid = 0.5 * (P[flat, 0] + P[flat + 1, 0])
    return int(flat[np.argmin(np.abs(mid - math.pi * R_o))])


def _split_at(contour: Contour, q: np.ndarray, direction: np.ndarray) -> Contour:
    """The closed contour re-started at point ``q`` of one of its straight edges running along ``direction``."""
    P, B = contour.points, contour.bulges
    m = len(P)
    best, best_d = None, math.inf
    for i in range(m):
        if B[i] != 0.0:
            continue
        a, b = P[i], P[(i + 1) % m]
        ab = b - a
        length = math.hypot(*ab)
        if length == 0.0 or abs(ab @ direction) < 0.999 * length:
            continue
        t = float(np.clip((q - a) @ ab / length**2, 0.0, 1.0))
        dist = math.hypot(*(a + t * ab - q))
        if dist < best_d:
            best, best_d = i, dist
    if best is None or best_d > tolerances.GEOMETRY_ABS:
        raise PatternError(f"no straight contour edge passes through the entry point {q.tolist()} "
                           f"(nearest {best_d:.3g} mm): the plateau is too short for a lead-in")
    i = best
    pts = np.vstack([q[None, :], P[i + 1:], P[:i + 1]])
    bul = np.concatenate([[0.0], B[i + 1:], B[:i], [0.0]])
    return Contour(pts, bul)


def _lead_extent(shape: str, length: float, rho: float) -> float:
    """Along-plateau extent ``e`` (mm) of a lead-in of ``length`` from the centreline to a side ``rho`` away.

    ``line``: ``e = sqrt(length² - rho²)``; ``arc``: the circle tangent to the side at the entry
    that meets the centreline ``e`` back has radius ``R = (e² + rho²)/(2 rho)`` and arc length
    ``R asin(e/R)``, solved for ``rho ≤ e ≤ length`` (a quarter circle of radius ``rho`` at least).
    """
    if shape == "line":
        return float(math.sqrt(max(length * length - rho * rho, 0.0)))

    def arc_len(e):
        R = (e * e + rho * rho) / (2.0 * rho)
        return R * math.asin(min(1.0, e / R))

    lo, hi = rho, max(length, rho)
    if arc_len(lo) >= length:
        return float(lo)
    for _ in range(80):  # bisection: arc_len is increasing in e, and arc_len(e) >= e
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if arc_len(mid) < length else (lo, mid)
    return float(0.5 * (lo + hi))


def _lead_in(shape: str, mid: np.ndarray, d: np.ndarray, n: np.ndarray, rho: float, e: float,
             sagitta: float) -> np.ndarray:
    """Lead-in points (u, v) from the pierce on the centreline ``mid - e d`` to the entry ``mid - rho n``."""
    q = mid - rho * n
    s = mid - e * d
    if shape == "line" or e <= 0.0:
        return np.array([s, q])
    R = (e * e + rho * rho) / (2.0 * rho)
    phi_e = math.asin(min(1.0, e / R))
    steps = max(1, int(math.ceil(phi_e / sagitta_step(R, sagitta) - 1e-12)))
    phi = phi_e * (1.0 - np.arange(steps + 1) / steps)          # phi_e .. 0
    c = q + R * n
    pts = c - R * (np.sin(phi)[:, None] * d + np.cos(phi)[:, None] * n)
    pts[0], pts[-1] = s, q
    return pts


def _outline_slit(tube, L: float, kerf: float, m: Machine):
    """Slit 0 in (u, v): lead-in points (pierce first) and the closed loop from the entry back to it."""
    P = slit_centreline(tube, L, 0)
    C = slit_contour(tube, L, 0, kerf)
    rho = tube.slits.d_s / 2.0 - kerf / 2.0
    j = _plateau_near_antispine(P, tube.R_o)
    seg = P[j + 1] - P[j]
    half = 0.5 * math.hypot(*seg)
    d = seg / (2.0 * half)
    n = np.array([-d[1], d[0]])                 # left normal: the right side is at -rho n
    mid = 0.5 * (P[j] + P[j + 1])
    e_free = _lead_extent(m.lead_shape, m.lead_length, rho)
    e = min(e_free, LEAD_PLATEAU_SHARE * half)
    shape = m.lead_shape if e >= rho else "line"   # a tangent arc needs e >= rho (a quarter circle)
    lead = _lead_in(shape, mid, d, n, rho, e, m.sagitta)
    loop = flatten(_split_at(C, mid - rho * n, d), m.sagitta)
    loop = np.vstack([loop, loop[:1]])
    info = {"shape": shape, "requested_shape": m.lead_shape, "requested_length": m.lead_length,
            "length": float(np.sum(np.hypot(*np.diff(lead, axis=0).T))), "extent_along_plateau": e,
            "lateral_offset": rho, "pierce_u": float(lead[0, 0]), "entry_u": float(lead[-1, 0]),
            "clamped": bool(e < e_free)}
    return lead, loop, info


# ------------------------------------------------------------------ program coordinates


def _to_prog(xy: np.ndarray, od: float, m: Machine) -> np.ndarray:
    """(X mm, Y mm) → quantised (axial program units, rotary deg); consecutive repeats dropped."""
    ax = np.round(xy[:, 0] / m.unit_mm, m.decimals) + 0.0
    ro = np.round(m.rotary_sign * 360.0 * xy[:, 1] / (math.pi * od) + m.rotary_zero, m.decimals) + 0.0
    out = np.column_stack([ax, ro])
    keep = np.ones(len(out), bool)
    keep[1:] = np.any(np.diff(out, axis=0) != 0.0, axis=1)
    return out[keep]


def _surface_steps(prog: np.ndarray, od: float, m: Machine) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per move of ``prog``: |Δaxial| (mm), |Δrotary| (deg) and the surface length (mm)."""
    dax = np.abs(np.diff(prog[:, 0])) * m.unit_mm
    dro = np.abs(np.diff(prog[:, 1]))
    return dax, dro, np.hypot(dax, dro * math.pi * od / 360.0)


def _feed_words(prog: np.ndarray, od: float, feed: float, m: Machine) -> tuple[np.ndarray, np.ndarray]:
    """F word of each move and its duration in s, as a LinuxCNC reading of that F gives it.

    G93: ``F = 1 / minutes``.  G94 (docs/job.md): when the axial axis moves, F is in program units
    per minute *of the axial axis alone* (the rotary axis follows), so ``F = v |Δaxial| / ℓ``; a
    pure rotary move takes F in deg/min, ``F = v · 360 / (π OD)``.  Each F is rounded to the
    profile's decimals (what the program says) and the duration is computed from the rounded F.
    """
    dax, dro, ell = _surface_steps(prog, od, m)
    minutes = ell / feed
    if m.feed_mode == "G93":
        F = np.round(1.0 / minutes, m.decimals)
        return F, 60.0 / F
    dax_prog = dax / m.unit_mm
    rot_only = dax_prog == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        F = np.where(rot_only, feed * 360.0 / (math.pi * od), (feed / m.unit_mm) * dax_prog / ell)
    F = np.round(F, m.decimals)
    if np.any(F <= 0.0):
        raise PatternError(f"machine {m.name}: a feed word rounds to 0 at {m.decimals} decimals "
                           "(a near-circumferential move of a few nm axially); raise [path] decimals")
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(rot_only, dro / F, dax_prog / F) * 60.0
    return F, t


def _rapid_seconds(a: np.ndarray, b: np.ndarray, m: Machine) -> float:
    return 60.0 * max(abs(b[0] - a[0]) * m.unit_mm / m.rapid_axial, abs(b[1] - a[1]) / m.rapid_rotary)


# ------------------------------------------------------------------------------ planning


def _kerf_for(tube, mode: str, kerf: float | None, m: Machine) -> float:
    if mode == "centreline":
        return tube.slits.d_s if kerf is None else float(kerf)
    return m.kerf if kerf is None else float(kerf)


def _split_long(xy: np.ndarray, max_dy: float) -> np.ndarray:
    """``xy`` with every move longer than ``max_dy`` in ``Y`` split into equal straight pieces (exact).

    A quarter turn at most per move: a controller with a wrapped rotary axis takes the shorter
    way round, which is then always the programmed way.
    """
    d = np.abs(np.diff(xy[:, 1]))
    max_dy *= 1.0 + 1e-9  # an exact quarter turn stays one move
    if not np.any(d > max_dy):
        return xy
    out = [xy[:1]]
    for i, di in enumerate(d):
        k = max(1, int(math.ceil(di / max_dy)))
        t = (np.arange(1, k + 1) / k)[:, None]
        out.append(xy[i] + t * (xy[i + 1] - xy[i]))
    return np.vstack(out)


def _rules(mode: str, kerf: float, tube, m: Machine, lead: dict, W: float, x_part: float) -> tuple[str, ...]:
    """The toolpath rules of one program, as one-line sentences (ASCII: they go into the G-code header)."""
    s = tube.slits
    if mode == "outline":
        cut = (f"outline mode: each slit's exact contour offset by kerf/2 = {kerf / 2:.6g} mm into the removed "
               f"region (kerf {kerf:.6g} mm), counter-clockwise in (u, v), closed exactly once, beam off where it "
               "started, no lead-out")
        shape = ("arc tangent to the contour at the entry" if lead["shape"] == "arc" else "straight line")
        clamp = ", clamped to the plateau" if lead["clamped"] else ""
        pierce = (f"pierce on the slit centreline, d_s/2 = {s.d_s / 2:.6g} mm from both edges, on the plateau "
                  f"nearest the anti-spine; lead-in: {shape}, {lead['length']:.6g} mm long (profile asks "
                  f"{m.lead_length:.6g} mm{clamp}), within d_s/2 - kerf/2 = {lead['lateral_offset']:.6g} mm of "
                  "that plateau's centreline, so the beam never touches kept material")
    else:
        cut = (f"centreline mode: each slit's centreline run once end to end by a beam whose kerf equals "
               f"d_s = {s.d_s:.6g} mm; alternate slits start from alternate ends")
        pierce = ("pierce at the centre of a round slit end, on the centreline, the only removed material; "
                  "no lead-in, since any would cut kept material")
    feed = ("G93 inverse time, F = 1/minutes of each move" if m.feed_mode == "G93" else
            "G94 with F set per move: axial units/min of the axial component when the axial axis moves, "
            "deg/min for a rotary-only move")
    sign = "" if m.rotary_sign > 0 else "-"
    return (
        cut,
        pierce,
        f"arcs linearised to chords of sagitta <= {m.sagitta:.3g} mm on the unrolled surface before the wrap "
        "onto the rotary axis; only straight G1 moves, none longer than a quarter turn",
        f"order: fiducial engraved first at engrave power {m.engrave_power:g} and {m.engrave_feed:g} mm/min, "
        f"no pierce; then slits 0..{s.N - 1} from the base end to the tip, the stock held on the tip side so "
        "the slit being cut is never on the unsupported side; the parting cut last",
        f"parting: one full turn in four quarter turns at {m.axial} = W + kerf/2 = {x_part:.6g} mm (tube length "
        f"W = {W:.6g} mm), its kerf in the stock beyond the tip, pierced on that line",
        f"beam off for every rapid G0; every programmed point within {m.axial} 0..{x_part:.6g} mm",
        f"feeds held on the outer surface: {m.cut_feed:g} mm/min cutting (lead-ins included), "
        f"{m.engrave_feed:g} mm/min engraving; {feed}; pierce dwell {m.pierce_dwell:g} s",
        f"coordinates: {m.axial} axial in {m.units} from the tube's base end; {m.rotary} = {sign}360 Y/(pi OD) "
        f"+ {m.rotary_zero:g} deg, Y = arc length on the outer surface from the spine centreline, OD {tube.od:g} mm",
    )


def plan_tube(segment: Segment, which: str, machine: Machine | None = None, mode: str = "outline",
              kerf: float | None = None) -> TubeJob:
    """The program of one tube (module docstring: rules and time model).

    Parameters
    ----------
    segment, which : the tube (``"outer"`` | ``"inner"``).
    machine : :class:`Machine` (default profile values when None).
    mode : ``"outline"`` | ``"centreline"``.
    kerf : mm, or None for the profile's kerf (outline) / ``d_s`` (centreline).

    Raises
    ------
    PatternError
        Unknown mode, a kerf that does not fit the slit, a slit that cannot be built.
    """
    m = machine or Machine()
    tube = segment.tube(which)
    s = tube.slits
    L = segment.length
    k = _kerf_for(tube, mode, kerf, m)
    sheet = cut_sheet(segment, which, mode=mode, kerf=k, annotate=False)  # same checks and messages as `cut`
    xb = tube.base_length
    W = tube_total_length(tube, L)
    circ = math.pi * tube.od
    x_part = W + k / 2.0
    runs: list[Run] = []

    marks = sheet.layers["MARK"]
    if marks:
        mark_x = sheet.info["fiducial_x"]
        h = float(np.hypot(*(marks[0].points[1] - marks[0].points[0])))
        runs.append(Run("engrave", "fiducial", np.array([[mark_x, -h], [mark_x, h]]), 0, False,
                        m.engrave_power, m.engrave_feed))

    lead_info = {}
    if mode == "outline":
        lead, loop, lead_info = _outline_slit(tube, L, k, m)
        base = _uv_to_xy(np.vstack([lead, loop[1:]]), xb)
        nlead = len(lead) - 1
        for i in range(s.N):
            runs.append(Run("slit", f"slit {i}", base + np.array([i * s.pitch, 0.0]), nlead, True,
                            m.cut_power, m.cut_feed))
    else:
        base = _uv_to_xy(slit_centreline(tube, L, 0), xb)
        for i in range(s.N):
            pts = base if i % 2 == 0 else base[::-1]
            runs.append(Run("slit", f"slit {i}", pts + np.array([i * s.pitch, 0.0]), 0, True,
                            m.cut_power, m.cut_feed))
        lead_info = {"shape": "none", "length": 0.0, "note": "centreline mode: the pierce is on the path"}

    y0 = float(runs[-1].xy[-1, 1]) if runs else circ / 2.0
    turn = np.linspace(0.0, -circ, 5)                      # four quarter turns, each a rotary-only move
    runs.append(Run("parting", "parting", np.column_stack([np.full(5, x_part), y0 + turn]), 0, True,
                    m.cut_power, m.cut_feed))

    home = (0.0, round(m.rotary_zero, m.decimals) + 0.0)
    quarter = circ / 4.0
    runs = tuple(Run(r.kind, r.label, r.xy, r.lead, r.pierce, r.power, r.feed,
                     _to_prog(_split_long(r.xy, quarter), tube.od, m)) for r in runs)
    feeds, t_move = [], []
    for r in runs:
        F, t = _feed_words(r.prog, tube.od, r.feed, m)
        feeds.append(F)
        t_move.append(t)
    t_rapid, at = 0.0, np.array(home)
    rapid_len = 0.0
    for r in runs:
        t_rapid += _rapid_seconds(at, r.prog[0], m)
        dx = abs(r.prog[0, 0] - at[0]) * m.unit_mm
        dy = abs(r.prog[0, 1] - at[1]) * circ / 360.0
        rapid_len += math.hypot(dx, dy)
        at = r.prog[-1]
    lens = {r.label: float(np.sum(_surface_steps(r.prog, tube.od, m)[2])) for r in runs}
    t_cut = float(sum(np.sum(t) for r, t in zip(runs, t_move) if r.kind != "engrave"))
    t_eng = float(sum(np.sum(t) for r, t in zip(runs, t_move) if r.kind == "engrave"))
    pierces = sum(r.pierce for r in runs)
    t_dwell = pierces * m.pierce_dwell
    slit_runs = [r for r in runs if r.kind == "slit"]
    lead_len = float(sum(np.sum(_surface_steps(r.prog[:r.lead + 1], tube.od, m)[2]) for r in slit_runs if r.lead))
    t_rapid = float(t_rapid)
    seconds = {"cut": t_cut, "engrave": t_eng, "dwell": t_dwell, "rapid": t_rapid,
               "laser_on": t_cut + t_eng + t_dwell, "total": t_cut + t_eng + t_dwell + t_rapid}
    lengths = {"laser_on": float(sum(lens.values())),
               "slits": float(sum(lens[r.label] for r in slit_runs)),
               "lead_ins": lead_len,
               "fiducial": float(sum(lens[r.label] for r in runs if r.kind == "engrave")),
               "parting": lens["parting"], "rapid": float(rapid_len), "per_slit": lens[slit_runs[0].label] if slit_runs else 0.0}
    return TubeJob(name=f"{segment.name}-{which}", segment=segment.name, which=which, od=tube.od,
                   total_length=W, x_max=x_part, mode=mode, kerf=k,
                   offset=k / 2.0 if mode == "outline" else 0.0, machine=m, runs=runs, feeds=tuple(feeds),
                   home=home, seconds=seconds, lengths=lengths, rules=_rules(mode, k, tube, m, lead_info, W, x_part),
                   lead=lead_info)


def plan_job(robot, machine: Machine | None = None, mode: str = "outline", kerf: float | None = None) -> list[TubeJob]:
    """:func:`plan_tube` for every tube of ``robot``, proximal outer first."""
    return [plan_tube(seg, which, machine, mode, kerf) for seg, which, _t in robot.tubes()]


# ------------------------------------------------------------------------------ summaries


def _order(job: TubeJob) -> list[str]:
    return [r.label for r in job.runs]


def _order_text(job: TubeJob) -> str:
    m = job.machine
    slits = [r for r in job.runs if r.kind == "slit"]
    parts = []
    for r in job.runs:
        if r.kind == "engrave":
            parts.append(f"fiducial engrave at {m.axial} {r.xy[0, 0]:.4g} mm")
    if slits:
        parts.append(f"slits 0..{len(slits) - 1} base to tip ({m.axial} {slits[0].xy[:, 0].min():.4g}.."
                     f"{slits[-1].xy[:, 0].max():.4g} mm)")
    parts.append(f"parting at {m.axial} {job.x_max:.6g} mm")
    return " -> ".join(parts)


def job_summary(job: TubeJob, file: str | None = None) -> dict:
    """The ``job.json`` entry of one tube (docs/model.md §8 keys first, then details)."""
    m = job.machine
    cost = None if m.rate_per_hour is None else job.seconds["total"] / 3600.0 * m.rate_per_hour
    return {
        "name": job.name,
        "file": file or f"{job.name}.nc",
        "mode": job.mode,
        "kerf": job.kerf,
        "pierces": sum(r.pierce for r in job.runs),
        "cut_length": job.lengths["laser_on"],
        "laser_on_seconds": job.seconds["laser_on"],
        "total_seconds": job.seconds["total"],
        "order": _order(job),
        "order_text": _order_text(job),
        "segment": job.segment,
        "tube": job.which,
        "od": job.od,
        "total_length": job.total_length,
        "x_range": [0.0, job.x_max],
        "kerf_offset": job.offset,
        "engraves": sum(r.kind == "engrave" for r in job.runs),
        "slits": sum(r.kind == "slit" for r in job.runs),
        "lengths": job.lengths,
        "seconds": job.seconds,
        "moves": int(sum(len(r.prog) - 1 for r in job.runs)),
        "lead_in": job.lead,
        "sagitta": m.sagitta,
        "cost": cost,
        "currency": m.currency if cost is not None else None,
        "rules": list(job.rules),
    }
