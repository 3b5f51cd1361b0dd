"""The laser sheet of one tube: slit contours, outline, fiducial and annotation (docs/model.md §4).

Built from the exact contours of :mod:`catr_fab.fabrication.pattern`; the DXF and SVG writers in
:mod:`catr_fab.io` serialise a :class:`CutSheet` as it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from catr_fab import tolerances
from catr_fab.design.model import Segment
from catr_fab.fabrication import annotation, arcs
from catr_fab.fabrication.pattern import (PatternError, flatten, slit_centreline, slit_contour,
                                          tube_subject, tube_total_length, wave)

__all__ = ["SheetPath", "CutSheet", "LAYERS", "kerf_for", "cut_sheet"]


@dataclass(frozen=True)
class SheetPath:
    """One drawable path of a cut sheet, file coordinates ``(X, Y)`` in mm.

    points : (m, 2) float.  bulges : (m,) float (arcs, DXF convention) or all zero.
    closed : bool.  tag : short label (``slit 12``, ``outline``, ``fiducial``).
    """

    points: np.ndarray
    bulges: np.ndarray
    closed: bool
    tag: str


@dataclass(frozen=True)
class CutSheet:
    """Everything one laser file of one tube shows, file coordinates (docs/model.md §4.1).

    layers : mapping layer name (``CUT``, ``OUTLINE``, ``MARK``) → list of :class:`SheetPath`.
    texts : list of ``(X, Y, height, text)`` annotations for the ``ANNOTATION`` layer.
    width, height : mm (``height`` in degrees when ``y_unit == "deg"``) — the sheet extent,
        total tube length × π·OD.
    y_unit : ``"mm"`` (arc length) or ``"deg"`` (rotary axis ``A = 360 Y / (π OD)``).
    info : plain-data facts for the cut list (mode, kerf, residual, registration, lengths).
    """

    name: str
    width: float
    height: float
    y_unit: str
    layers: dict
    texts: list
    info: dict = field(default_factory=dict)


LAYERS = ("CUT", "OUTLINE", "MARK", "ANNOTATION")


def _path_length(points: np.ndarray, bulges: np.ndarray, closed: bool) -> float:
    """Length of a line/arc path (mm), arcs measured exactly."""
    nxt = np.roll(points, -1, axis=0) if closed else points[1:]
    P = points if closed else points[:-1]
    B = bulges if closed else bulges[:-1]
    return float(np.sum(arcs.path_lengths(P, nxt, B)))


def kerf_for(segment: Segment, which: str, mode: str = "outline", kerf: float | None = None) -> float:
    """The kerf (mm) a sheet of ``mode`` is made for: ``kerf`` checked, or its default (outline:
    0, the removed region itself; centreline: ``d_s``).  Raises :class:`PatternError` for an
    unknown mode, a negative or non-finite kerf, or a centreline kerf off ``d_s`` by more than
    ``tolerances.KERF_MATCH``."""
    s = segment.tube(which).slits
    if mode not in ("outline", "centreline"):
        raise PatternError(f"mode = {mode!r}: must be 'outline' or 'centreline'")
    if kerf is not None and not (kerf >= 0 and math.isfinite(kerf)):
        raise PatternError(f"kerf = {kerf!r} mm: must be a non-negative finite width")
    if mode == "outline":
        return 0.0 if kerf is None else float(kerf)
    kerf_used = s.d_s if kerf is None else float(kerf)
    if abs(kerf_used - s.d_s) > tolerances.KERF_MATCH:
        raise PatternError(
            f"{segment.name}.{which}: centreline mode needs kerf = d_s = {s.d_s:g} mm within "
            f"{tolerances.KERF_MATCH:g} mm, got kerf = {kerf_used:g} mm (every one of the "
            f"{s.N} slits would be {kerf_used - s.d_s:+.4g} mm off width)")
    return kerf_used


def cut_sheet(segment: Segment, which: str, mode: str = "outline", kerf: float | None = None,
              rotary: bool = False, chord: float = tolerances.ROTARY_CHORD, marks: bool = True,
              annotate: bool = True) -> CutSheet:
    """The laser sheet of one tube: slits, outline, fiducial and annotation (docs/files.md "Laser files").

    Parameters
    ----------
    segment : Segment
    which : ``"outer"`` | ``"inner"``
    mode : ``"outline"`` — closed contours of the removed regions (``kerf`` compensation
        optional, default 0 = none); ``"centreline"`` — the open slit centrelines for one pass
        of a beam whose kerf equals ``d_s`` (``kerf`` defaults to ``d_s``; an error when
        ``|kerf - d_s| > tolerances.KERF_MATCH``).
    kerf : float, mm, or None.
    rotary : write ``Y`` as rotary-axis degrees ``A = 360 Y / (π OD)``; arcs are then
        flattened to chords of sagitta ≤ ``chord`` (mm, measured before scaling; default
        :data:`tolerances.ROTARY_CHORD` = 0.1 µm) because a circle does not stay a circle under
        the anisotropic scaling.
    marks, annotate : include the ``MARK`` fiducial and the ``ANNOTATION`` text.

    The fiducial is an engraved circumferential tick of length 2 × :data:`tolerances.MARK_HALF`
    centred on the spine centreline at the middle of the rigid base (the tip land when there is
    no base); it crosses the seam, so it is drawn as two halves at ``Y = 0`` and ``Y = π·OD``.

    Raises
    ------
    PatternError
        Unknown mode, a kerf that does not fit the slit, or a slit that cannot be built.
    """
    tube = segment.tube(which)
    s = tube.slits
    L = segment.length
    name = f"{segment.name}-{which}"
    subject = f"{segment.name}.{which}"
    kerf_used = kerf_for(segment, which, mode, kerf)
    try:
        P0 = slit_centreline(tube, L, 0)
        C0 = slit_contour(tube, L, 0, kerf_used) if mode == "outline" else None
    except PatternError as exc:
        msg = str(exc).replace(tube_subject(tube), f"{subject} ({tube_subject(tube)})", 1)
        raise PatternError(msg) from None

    W = tube_total_length(tube, L)
    H = math.pi * tube.od
    yscale = 360.0 / H if rotary else 1.0
    xb = tube.base_length

    def to_file(points: np.ndarray, dv: float) -> np.ndarray:
        # (u, v) -> (X, Y) = (base + v + dv, u)
        return np.column_stack([points[:, 1] + xb + dv, points[:, 0]])

    cut = []
    cut_len = 0.0
    if mode == "outline":
        C = C0.swapped()                     # (v, u) order, still counter-clockwise
        if rotary:
            pts = flatten(C, chord)
            base_pts, base_bul = pts, np.zeros(len(pts))
        else:
            base_pts, base_bul = C.points, C.bulges
        base_pts = base_pts + np.array([xb, 0.0])
        one_len = _path_length(C.points, C.bulges, True)
        for k in range(s.N):
            pts = base_pts + np.array([k * s.pitch, 0.0])
            pts = pts * np.array([1.0, yscale])
            cut.append(SheetPath(pts, base_bul.copy(), True, f"slit {k}"))
        cut_len = one_len * s.N
    else:
        one = to_file(P0, 0.0)
        one_len = _path_length(one, np.zeros(len(one)), False)
        for k in range(s.N):
            pts = one + np.array([k * s.pitch, 0.0])
            cut.append(SheetPath(pts * np.array([1.0, yscale]), np.zeros(len(pts)), False, f"slit {k}"))
        cut_len = one_len * s.N

    outline = np.array([[0.0, 0.0], [W, 0.0], [W, H], [0.0, H]]) * np.array([1.0, yscale])
    layers = {"CUT": cut, "OUTLINE": [SheetPath(outline, np.zeros(4), True, "outline")], "MARK": []}
    mark_x = None
    if marks:
        if tube.base_length > 0:
            mark_x = tube.base_length / 2.0
        elif tube.tip_length > 0:
            mark_x = xb + L + tube.tip_length / 2.0
        if mark_x is not None:
            h = min(tolerances.MARK_HALF, H / 4.0)
            for y0, y1, tag in ((0.0, h, "fiducial spine (Y = 0 half)"), (H - h, H, "fiducial spine (Y = π·OD half)")):
                pts = np.array([[mark_x, y0], [mark_x, y1]]) * np.array([1.0, yscale])
                layers["MARK"].append(SheetPath(pts, np.zeros(2), False, tag))
    texts = []
    if annotate:
        yu = "rotary A deg = 360 Y/(pi OD)" if rotary else "arc length mm"
        phrases = [
            f"{name}  OD {tube.od:g} ID {tube.id:g} mm  {tube.material.name}", "units mm", "X axial from base end",
            f"Y {yu}", "seam Y=0 on own spine centreline",
            f"N {s.N} slits, n {s.n}, d_s {s.d_s:g}, pitch {s.pitch:.6g}",
            f"slit ends rounded r {s.d_s / 2:g} (stress relief)", f"mode {mode}, kerf {kerf_used:g} mm",
            f"pattern X {xb:g}..{xb + L:g}", "this layer is not cut",
        ]
        # Text height in mm along X: in a rotary file the Y numbers are degrees, the glyphs stay mm.
        texts = [(x, y * yscale, h, line) for x, y, h, line in
                 annotation.layout(phrases, width=W, height=H, pattern=(xb, xb + L))]

    w = wave(tube, L)
    info = {
        "mode": mode,
        "kerf": kerf_used,
        "kerf_compensation": (f"outline offset inward by kerf/2 = {kerf_used / 2:g} mm" if mode == "outline" and kerf_used > 0
                              else "none (contours are the removed regions)" if mode == "outline"
                              else "centreline for one pass whose kerf equals d_s"),
        "y_unit": "deg" if rotary else "mm",
        "total_length": W,
        "circumference": H,
        "pattern_x": [xb, xb + L],
        "cut_path_length": cut_len,
        "slit_path_length": one_len,
        "arc_residual": w.residual,
        "arc_residual_note": ("n·p - (2π-β)R_o, absorbed equally by the two end half-plateaus at the spine edges; "
                              "l_s, θ_s, d_h, period and neck are cut as designed, the spine arc is exactly β·R_o"),
        "fiducial_x": mark_x,
        "slit_ends": "rounded, radius d_s/2 (stress relief)",
    }
    return CutSheet(name=name, width=W, height=H * yscale, y_unit="deg" if rotary else "mm",
                    layers=layers, texts=texts, info=info)
