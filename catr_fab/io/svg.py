"""SVG writer for a tube's unrolled cut sheet (docs/files.md "Laser files"; hand-written XML).

``width``/``height`` in mm and ``viewBox="0 0 W H"`` in mm, so one user unit is one
millimetre.  One group per layer with the DXF layer names (``id`` and Inkscape layer label):
``CUT``, ``OUTLINE``, ``MARK`` and ``ANNOTATION``.  Paths are stroke-only hairlines
(``fill="none"``, ``stroke-width`` 0.01 mm).  The geometry groups carry
``transform="matrix(1 0 0 -1 0 H)"`` so that path coordinates are the DXF's file coordinates
``(X, Y)`` with ``Y`` up (the drawing is not mirrored against the DXF); arcs are exact SVG
``A`` commands (``sweep-flag = 1`` for counter-clockwise in those coordinates).  Numbers are
written with 6 decimals (1 nm) and the output is deterministic.
"""

from __future__ import annotations

import math
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from catr_fab.fabrication import annotation, arcs
from catr_fab.fabrication.sheet import CutSheet
from catr_fab.io.atomic import write_text

__all__ = ["svg_text", "write_svg", "path_data", "LAYER_COLOURS", "HAIRLINE"]

LAYER_COLOURS = {"CUT": "#ff0000", "OUTLINE": "#808080", "MARK": "#00a000", "ANNOTATION": "#000000"}

#: Stroke width of every path, mm: the hairline that laser software treats as "cut, don't fill".
HAIRLINE = 0.01


def _f(x: float) -> str:
    s = f"{x:.6f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def path_data(points, bulges, closed: bool) -> str:
    """SVG path ``d`` for a line/arc polyline in the DXF bulge convention (file coordinates)."""
    pts = [(float(x), float(y)) for x, y in points]
    bul = [float(b) for b in bulges]
    parts = [f"M{_f(pts[0][0])},{_f(pts[0][1])}"]
    m = len(pts)
    last = m if closed else m - 1
    for i in range(last):
        x1, y1 = pts[(i + 1) % m]
        if closed and i == m - 1 and bul[i] == 0.0:
            break  # Z draws the closing line
        b = bul[i]
        if b == 0.0:
            parts.append(f"L{_f(x1)},{_f(y1)}")
        else:
            a = arcs.arc(np.array(pts[i]), np.array((x1, y1)), b)
            R, phi = a.radius, a.sweep
            large = 1 if abs(phi) > math.pi + 1e-12 else 0
            sweep = 1 if phi > 0 else 0
            parts.append(f"A{_f(R)},{_f(R)} 0 {large} {sweep} {_f(x1)},{_f(y1)}")
    if closed:
        parts.append("Z")
    return " ".join(parts)


def svg_text(sheet: CutSheet) -> str:
    """The SVG document of ``sheet`` as text."""
    W, H = float(sheet.width), float(sheet.height)
    flip = f"matrix(1 0 0 -1 0 {_f(H)})"
    # Notes set under the sheet (an end too short for them, catr_fab.fabrication.annotation)
    # widen the page downwards; the sheet keeps its place.
    page = H + annotation.below(sheet.texts)
    page_w = annotation.right(sheet.texts, W)      # and sideways, when they are wider than the sheet
    unit = "mm" if sheet.y_unit == "mm" else "mm (Y in rotary degrees)"
    out = [
        '<?xml version="1.0" encoding="UTF-8" standalone="no"?>',
        (f'<svg xmlns="http://www.w3.org/2000/svg" '
         f'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" version="1.1" '
         f'width="{_f(page_w)}mm" height="{_f(page)}mm" viewBox="0 0 {_f(page_w)} {_f(page)}">'),
        f"<title>{escape(sheet.name)} unrolled cut pattern</title>",
        (f"<desc>catr_fab cut sheet, units {unit}. X = axial from the base end, Y = arc length on the "
         "outer surface (up), seam Y = 0 on the tube's own spine centreline. Layers CUT (cut), "
         "OUTLINE (tube boundary, not cut), MARK (engrave), ANNOTATION (printed notes, never cut: CAM "
         "ignores it).</desc>"),
    ]
    for name in ("OUTLINE", "MARK", "CUT"):
        colour = LAYER_COLOURS[name]
        out.append(f'<g id="{name}" inkscape:groupmode="layer" inkscape:label="{name}" fill="none" '
                   f'stroke="{colour}" stroke-width="{_f(HAIRLINE)}" transform="{flip}">')
        for p in sheet.layers.get(name, []):
            out.append(f'<path d="{path_data(p.points, p.bulges, p.closed)}"/>')
        out.append("</g>")
    out.append(f'<g id="ANNOTATION" inkscape:groupmode="layer" inkscape:label="ANNOTATION" '
               f'fill="{LAYER_COLOURS["ANNOTATION"]}" stroke="none" font-family="sans-serif">')
    for x, y, h, text in sheet.texts:
        out.append(f'<text x="{_f(x)}" y="{_f(H - y)}" font-size="{_f(h)}">{escape(text)}</text>')
    out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


def write_svg(sheet: CutSheet, path: str | Path | None = None) -> str | Path:
    """Write ``sheet`` to ``path`` atomically; with no path return the text."""
    text = svg_text(sheet)
    if path is None:
        return text
    return write_text(path, text)

