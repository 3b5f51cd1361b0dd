"""The shop drawing of each tube: ``<segment>-<tube>.pdf`` (docs/drawing.md).

This module gathers, as plain data, everything a drawing shows: the design's dimensions, the
cut geometry (the slit regions of :mod:`catr_fab.fabrication.pattern`), the material and its
source, the general tolerances of the tolerance file, and the revision (the design's content
hash).  :func:`catr_fab.report.shop_drawing.drawing_pdf` draws it; :func:`write_drawings` writes
the files atomically, for ``catr-fab drawing`` and the build's ``drawing`` stage.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from catr_fab.design.model import Robot
from catr_fab.io.atomic import write_bytes

__all__ = ["revision", "drawing_data", "write_drawings", "DETAIL_CHORD", "PATTERN_CHORD"]

#: Chord (mm) the slit arcs are flattened to: 0.1 µm in the slit detail (0.005 mm on paper at
#: 50:1), 2 µm in the whole-tube view (0.01 mm on paper at 5:1).
DETAIL_CHORD = 1e-4
PATTERN_CHORD = 2e-3


def revision(robot: Robot) -> str:
    """The drawing's revision: the first 12 hex digits of the sha256 of the design file as
    catr_fab writes it (:func:`catr_fab.io.design_toml.dumps_design`), so any change to the design
    changes it and nothing else does."""
    from catr_fab.io.design_toml import dumps_design

    return hashlib.sha256(dumps_design(robot).encode("utf-8")).hexdigest()[:12]


def _tolerances(spec, key: str) -> list[dict]:
    """The general tolerances of one tube (docs/sweep.md §1): parameter, half-width, unit, distribution."""
    from catr_fab.sweep.tolerance import PARAMETERS, UNITS

    out = []
    for p in PARAMETERS:
        t = spec.tol(key, p)
        out.append({"parameter": p, "width": t.width if t.varies else 0.0, "unit": UNITS[p],
                    "dist": t.dist if t.varies else "fixed", "bias": t.bias})
    return out


def drawing_data(robot: Robot, segment, which: str, tolerance=None, quantity: int = 1,
                 mode: str = "outline", kerf: float | None = None) -> dict:
    """Everything the drawing of one tube shows, as plain data (docs/drawing.md §2)."""
    from catr_fab.fabrication.pattern import slit_centreline, slit_region, tube_total_length, wave
    from catr_fab.fabrication.sheet import kerf_for
    from catr_fab.io.sweep_toml import load_tolerances
    from catr_fab.physics.fe.summary import tube_name

    spec = load_tolerances(None) if tolerance is None else tolerance
    kerf_for(segment, which, mode, kerf)             # the cut stage's rule: a bad kerf is refused here too
    tube = segment.tube(which)
    s = tube.slits
    L = float(segment.length)
    w = wave(tube, L)
    region = np.asarray(slit_region(tube, L, 0, chord=PATTERN_CHORD).exterior.coords)
    detail = [np.asarray(slit_region(tube, L, k, chord=DETAIL_CHORD).exterior.coords) for k in (0, 1)]
    return {
        "part": tube_name(segment, which),
        "design": robot.name,
        "revision": revision(robot),
        "material": {"name": tube.material.name, "description": tube.material.description,
                     "E": tube.material.E, "strain_limit": tube.material.strain_limit},
        "stock": {"od": tube.od, "id": tube.id, "wall": (tube.od - tube.id) / 2.0,
                  "length": tube_total_length(tube, L)},
        "quantity": int(quantity),
        "tolerances": _tolerances(spec, f"{segment.name}.{which}"),
        "tolerance_source": spec.source,
        "kerf_nominal": spec.kerf_nominal,
        "cut": {"mode": mode, "kerf": kerf},    # kerf None: the file is the removed region itself
        "pattern": {"start": tube.base_length, "length": L, "tip": tube.tip_length,
                    "circumference": math.pi * tube.od, "N": s.N, "pitch": s.pitch,
                    "region": region, "u0": w.u0, "u1": w.u1},
        "slit": {"d_s": s.d_s, "l_s": s.l_s, "d_h": s.d_h, "theta_s": s.theta_s, "beta": s.beta,
                 "n": s.n, "d_g": s.d_g, "period": s.period, "flank_run": s.flank_run,
                 "neck": s.neck, "end_radius": s.d_s / 2.0, "spine_arc": s.beta * tube.R_o,
                 "spine_arc_inner": s.beta * tube.R_i, "regions": detail,
                 "centreline": slit_centreline(tube, L, 0), "end": w.end, "u0": w.u0},
    }


def write_drawings(robot: Robot, out: str | Path, tolerance=None, quantity: int = 1,
                   mode: str = "outline", kerf: float | None = None, durable: bool = True) -> list[Path]:
    """Write ``<segment>-<tube>.pdf`` for every tube of ``robot`` into ``out`` (atomically)."""
    from catr_fab.report.shop_drawing import drawing_pdf

    files = []
    for seg, which, _ in robot.tubes():
        data = drawing_data(robot, seg, which, tolerance, quantity, mode, kerf)
        files.append(write_bytes(Path(out) / f"{data['part']}.pdf", drawing_pdf(data), durable))
    return files
