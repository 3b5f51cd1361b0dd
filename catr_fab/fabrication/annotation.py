"""Where a cut sheet's notes go: in an uncut end of the tube, clear of the pattern (docs/files.md "Laser files").

The notes (units, axes, slit data, mode and kerf) are printed on the ``ANNOTATION`` layer, which
is plotted and never cut.  They are laid out in the wider of the tube's two uncut ends (the base
``X = 0 .. base``, or the tip ``X = base + L .. total``), at least :data:`CLEAR` from the
pattern, so that no text box meets a slit's box: on the paper's proximal tubes the notes used
to run from ``X = 0.5`` mm past the pattern start at 20 mm, over the slits.

A note's width is not known until a program picks a font, so the layout bounds it: no glyph of
a sans-serif font is wider than its em, and the em of a text of (cap) height ``h`` is
``h / 0.7`` (Arial's cap height is 0.716 em, DejaVu Sans' 0.729), so a line of ``c`` characters
is at most ``c h /`` :data:`CAP_EM` wide.  The phrases are set in as many lines as give the
largest height (at most :data:`HEIGHT`) that fits the end both ways.  An end too short for text
of :data:`MIN_HEIGHT` puts the notes under the sheet (``Y < 0``), outside the tube.
"""

from __future__ import annotations

__all__ = ["CAP_EM", "CLEAR", "HEIGHT", "LINE_PITCH", "MIN_HEIGHT", "below", "layout", "right"]

#: Largest text height, mm (DXF cap height; SVG font size).
HEIGHT = 0.5
#: Smallest height the notes are set at inside the tube, mm; below it they go under the sheet.
MIN_HEIGHT = 0.1
#: Cap height over em of a sans-serif font: a glyph is at most ``height / CAP_EM`` wide.
CAP_EM = 0.7
#: Baseline to baseline, in text heights.
LINE_PITCH = 1.4
#: Gap between the notes and the pattern (and the sheet's ends), mm.  The report's magnified
#: detail of a sheet starts 0.5 mm before the pattern, so no note reaches into it.
CLEAR = 1.0


def _lines(phrases: list[str], k: int) -> list[str]:
    """``phrases`` joined by ``"; "`` into ``k`` lines, in order, each closed once it reaches the
    average length."""
    total = sum(len(p) + 2 for p in phrases)
    lines, line = [], ""
    for i, p in enumerate(phrases):
        left = len(phrases) - i          # phrases still to place, this one included
        if line and (len(line) >= total / k or left < k - len(lines)) and len(lines) < k - 1:
            lines.append(line)
            line = ""
        line = f"{line}; {p}" if line else p
    lines.append(line)
    return lines


def layout(phrases: list[str], *, width: float, height: float, pattern: tuple[float, float]):
    """The notes ``[(X, Y, h, text)]`` (mm, ``Y`` before any rotary scaling) of a sheet ``width``
    × ``height`` whose pattern spans ``X = pattern[0] .. pattern[1]``.  ``X, Y`` is the left end of
    a line's baseline, as DXF ``TEXT`` and SVG ``<text>`` place it."""
    ends = [(CLEAR / 2.0, pattern[0] - CLEAR), (pattern[1] + CLEAR, width - CLEAR / 2.0)]
    x0, x1 = max(ends, key=lambda e: e[1] - e[0])
    room_y = height - CLEAR
    best = None
    for k in range(1, len(phrases) + 1):
        lines = _lines(phrases, k)
        h = min(HEIGHT, (x1 - x0) * CAP_EM / max(len(s) for s in lines), room_y / (k * LINE_PITCH))
        if best is None or h > best[0]:
            best = (h, lines)
    h, lines = best
    if h >= MIN_HEIGHT:
        # A block centred on the sheet's mid-height (opposite the spine centreline on the tube).
        top = height / 2.0 + len(lines) * LINE_PITCH * h / 2.0
        return [(x0, top - (j + 1) * LINE_PITCH * h + (LINE_PITCH - 1.0) * h, h, s) for j, s in enumerate(lines)]
    h = HEIGHT
    return [(CLEAR / 2.0, -(j + 1) * LINE_PITCH * h, h, s) for j, s in enumerate(phrases)]


def below(texts) -> float:
    """How far (file units) the notes ``[(X, Y, h, text)]`` reach under ``Y = 0`` (a descender
    is taken as half a height): 0 when they lie on the sheet."""
    return max([0.0] + [0.5 * h - y for _x, y, h, _t in texts])


def right(texts, width: float) -> float:
    """The page width (file units) that holds the sheet ``width`` and the notes
    ``[(X, Y, h, text)]``, each at most ``len(text) · h / CAP_EM`` wide (the bound used above)."""
    return max([float(width)] + [x + len(t) * h / CAP_EM for x, _y, h, t in texts])
