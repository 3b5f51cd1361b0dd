"""DXF writer for a tube's unrolled cut sheet (docs/files.md "Laser files"; ezdxf).

R2013 document, ``$INSUNITS = 4`` (millimetres), ``$MEASUREMENT = 1`` (metric), layers

- ``CUT`` (red, hairline): one closed LWPOLYLINE per slit (outline mode; arcs as exact bulges)
  or one open LWPOLYLINE per slit centreline (centreline mode);
- ``OUTLINE`` (grey, hairline, not cut): the tube boundary, total length × π·OD;
- ``MARK`` (green, hairline, engrave): the fiducial tick across the spine centreline;
- ``ANNOTATION`` (white/black, plotted, never cut): notes on units, axes, mode and kerf, in an
  uncut end of the tube, clear of the pattern (:mod:`catr_fab.fabrication.annotation`).  CAM
  must ignore this layer; it is there for prints and readers.

Deterministic: handles are allocated in creation order, and the header's dates and GUIDs
(``$TDCREATE``, ``$TDUPDATE``, ``$VERSIONGUID``, ``$FINGERPRINTGUID``, ezdxf's own metadata
marker) are written as ezdxf's fixed values (``ezdxf.options.write_fixed_meta_data_for_testing``,
set only while writing), so the same sheet always gives the same bytes.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

from catr_fab.fabrication import annotation
from catr_fab.fabrication.sheet import CutSheet
from catr_fab.io.atomic import write_bytes

__all__ = ["dxf_document", "dxf_bytes", "write_dxf", "LAYER_STYLE"]

#: layer → (ACI colour, plotted); lineweight 0 = hairline (0.00 mm).
LAYER_STYLE = {
    "CUT": (1, True),
    "OUTLINE": (8, True),
    "MARK": (3, True),
    "ANNOTATION": (7, True),
}


def dxf_document(sheet: CutSheet):
    """The ezdxf Drawing of ``sheet`` (file coordinates, mm)."""
    import ezdxf
    from ezdxf import units

    doc = ezdxf.new("R2013", setup=False, units=units.MM)
    doc.header["$MEASUREMENT"] = 1
    doc.header["$LUNITS"] = 2
    # Notes set under the sheet (an end too short for them) widen the extents downwards.
    doc.header["$EXTMIN"] = (0.0, -annotation.below(sheet.texts), 0.0)
    doc.header["$EXTMAX"] = (annotation.right(sheet.texts, sheet.width), float(sheet.height), 0.0)
    for name, (color, plot) in LAYER_STYLE.items():
        layer = doc.layers.add(name, color=color)
        layer.dxf.lineweight = 0
        layer.dxf.plot = 1 if plot else 0
    msp = doc.modelspace()
    for name in ("OUTLINE", "MARK", "CUT"):
        for path in sheet.layers.get(name, []):
            pts = [(float(x), float(y), float(b)) for (x, y), b in zip(path.points, path.bulges)]
            msp.add_lwpolyline(pts, format="xyb", close=bool(path.closed), dxfattribs={"layer": name})
    for x, y, h, text in sheet.texts:
        msp.add_text(text, height=float(h), dxfattribs={"layer": "ANNOTATION", "insert": (float(x), float(y))})
    # ezdxf registers the CLASS records of the entity types in use by iterating a *set*, so their
    # order (e.g. ACDBPLACEHOLDER vs LAYOUT) followed PYTHONHASHSEED and the bytes changed between
    # processes.  Register every class now and put the records in sorted order; writing adds none.
    doc.classes.add_required_classes(doc.dxfversion)
    records = doc.classes.classes
    ordered = sorted(records.items())
    records.clear()
    records.update(ordered)
    return doc


@contextlib.contextmanager
def _fixed_metadata():
    import ezdxf

    before = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        yield
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = before


def dxf_bytes(sheet: CutSheet) -> bytes:
    """The DXF file of ``sheet`` as bytes (UTF-8, ``\\n`` line ends), deterministic."""
    buf = io.StringIO()
    # ezdxf stamps its "created by" marker at creation and the dates/GUIDs at writing: both
    # must happen under the fixed-metadata option.
    with _fixed_metadata():
        dxf_document(sheet).write(buf)
    return buf.getvalue().encode("utf-8")


def write_dxf(sheet: CutSheet, path: str | Path | None = None) -> bytes | Path:
    """Write ``sheet`` to ``path`` atomically; with no path return the bytes."""
    data = dxf_bytes(sheet)
    if path is None:
        return data
    return write_bytes(path, data)

