"""The cut sheets' notes (docs/files.md, laser files): printed, and clear of the pattern.

The ``ANNOTATION`` layer of every paper tube's DXF, read back with ezdxf, is plotted (a print
shows it), and no text meets a slit: every ``TEXT``/``MTEXT`` box lies outside every ``CUT``
slit's box.  A text's box is taken two ways: ezdxf's own measurement with the font it resolves
(``ezdxf.bbox`` with ``fast=False``), and a font-free bound, ``characters × height / 0.7`` wide
(no sans-serif glyph is wider than its em, and the em is the cap height over 0.7: Arial's cap
height is 0.716 em) from half a height under the baseline to a height above it.
"""

from __future__ import annotations

import io
import math

import ezdxf
import pytest
from ezdxf import bbox

from catr_fab.fabrication import annotation
from catr_fab.fabrication.sheet import cut_sheet
from catr_fab.io.dxf import dxf_bytes
from catr_fab.io.svg import svg_text

TUBES = [("proximal", "outer"), ("proximal", "inner"), ("distal", "outer"), ("distal", "inner")]


def _boxes(doc, layer, query):
    out = []
    for e in doc.modelspace().query(f'{query}[layer=="{layer}"]'):
        b = bbox.extents([e], fast=False)
        out.append((e, (b.extmin.x, b.extmin.y, b.extmax.x, b.extmax.y)))
    return out


def _bound(text):
    """The font-free box of a TEXT entity (module docstring)."""
    x, y = text.dxf.insert.x, text.dxf.insert.y
    h = text.dxf.height
    return (x, y - 0.5 * h, x + len(text.dxf.text) * h / 0.7, y + h)


def _gap(a, b) -> float:
    """Distance between two boxes ``(x0, y0, x1, y1)``; 0 when they meet."""
    dx = max(a[0] - b[2], b[0] - a[2], 0.0)
    dy = max(a[1] - b[3], b[1] - a[3], 0.0)
    return math.hypot(dx, dy)


@pytest.mark.parametrize("name", TUBES, ids=lambda t: "-".join(t))
def test_annotation_is_plotted_and_clear_of_every_slit(paper_robot, name):
    seg = paper_robot.segment(name[0])
    sheet = cut_sheet(seg, name[1])
    doc = ezdxf.read(io.StringIO(dxf_bytes(sheet).decode("utf-8")))
    layer = doc.layers.get("ANNOTATION")
    assert layer.dxf.plot == 1 and layer.is_on() and not layer.is_frozen()
    slits = [box for _e, box in _boxes(doc, "CUT", "LWPOLYLINE")]
    assert len(slits) == seg.tube(name[1]).slits.N
    texts = _boxes(doc, "ANNOTATION", "TEXT MTEXT")
    assert len(texts) == len(sheet.texts) >= 1
    (_e, outline), = _boxes(doc, "OUTLINE", "LWPOLYLINE")
    for e, measured in texts:
        bound = _bound(e)
        # ezdxf's measurement lies inside the font-free bound, and both inside the tube's sheet.
        assert bound[0] <= measured[0] and measured[2] <= bound[2]
        assert outline[0] <= bound[0] and bound[2] <= outline[2] and outline[1] <= bound[1] and bound[3] <= outline[3]
        for box in (measured, bound):
            assert min(_gap(box, s) for s in slits) >= annotation.CLEAR, (e.dxf.text, box)
    # The SVG places the same notes.
    svg = svg_text(sheet)
    assert svg.count("<text ") == len(sheet.texts)


def test_notes_go_under_a_sheet_without_room():
    """Ends too short for readable notes put them under the sheet (Y < 0), outside the tube, and
    the DXF extents and the SVG page grow to hold them."""
    phrases = ["a note of some length", "another"]
    notes = annotation.layout(phrases, width=3.0, height=2.0, pattern=(0.5, 2.5))
    assert [t for *_xyh, t in notes] == phrases
    assert all(y < 0 and h == annotation.HEIGHT for _x, y, h, _t in notes)
    assert annotation.below(notes) > 0
    # wider than the 3 mm sheet: the page grows to the longest note's width bound
    widest = max(x + len(t) * h / annotation.CAP_EM for x, _y, h, t in notes)
    assert widest > 3.0 and annotation.right(notes, 3.0) == widest
    roomy = annotation.layout(phrases, width=40.0, height=4.0, pattern=(20.0, 38.0))
    assert annotation.below(roomy) == 0.0 and annotation.right(roomy, 40.0) == 40.0
    assert all(x + len(t) * h / 0.7 <= 20.0 - annotation.CLEAR and 0 < y < 4.0 for x, y, h, t in roomy)
