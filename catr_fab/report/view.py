"""The report's interactive 3D view: the page data, the vendored WebGL library and the script
(docs/files.md "The 3D view").

It arranges what the build's ``view`` stage computed — each segment's transforms on its slider
grid and each tube's slit cell (:mod:`catr_fab.kinematics.view`) — into one JSON object the page
script (``view.js``) reads, and inlines three.js (``vendor/three``, see its README) through an import
map of ``data:`` URLs, so the report stays one file that loads nothing.  Matrices go in column-major
order (three.js's ``Matrix4.fromArray``), as little-endian float64 in base64; cell meshes as float32
positions and uint32 indices.
"""

from __future__ import annotations

import base64
import functools
import json
from importlib import resources

import numpy as np

from catr_fab.design.model import Robot

__all__ = ["view_context", "import_map", "VIEW_SCRIPT", "CSP"]

#: The page's Content-Security-Policy: nothing may be fetched; scripts are the inline ones and the
#: vendored modules of the import map (``data:``).
CSP = ("default-src 'none'; script-src 'unsafe-inline' data:; style-src 'unsafe-inline'; "
       "img-src data:; font-src data:; connect-src 'none'; form-action 'none'; base-uri 'none'")

#: The page script, next to this module.
VIEW_SCRIPT = "view.js"

#: The vendored modules: import-map specifier -> file under ``vendor/three``.
_MODULES = {"three": "three.module.min.js", "three/addons/controls/OrbitControls.js": "OrbitControls.js"}


def _b64(array, dtype: str) -> str:
    return base64.b64encode(np.ascontiguousarray(np.asarray(array), dtype=dtype).tobytes()).decode("ascii")


def _matrices(M) -> str:
    """4×4 transforms ``(…, 4, 4)`` as column-major float64, base64."""
    M = np.asarray(M, dtype=float)
    return _b64(np.swapaxes(M, -1, -2).reshape(-1), "<f8")


def _json(data) -> str:
    """JSON fit to sit inside a ``<script>`` element (no ``<`` that could close it)."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")


@functools.lru_cache(maxsize=1)
def import_map() -> str:
    """The import map that serves the vendored three.js modules from ``data:`` URLs."""
    vendor = resources.files("catr_fab.report").joinpath("vendor", "three")
    imports = {name: "data:text/javascript;base64," + base64.b64encode(vendor.joinpath(f).read_bytes()).decode("ascii")
               for name, f in _MODULES.items()}
    return _json({"imports": imports})


def _zones(values, flags) -> list[dict]:
    """Runs of equal ``flags`` along a slider, as ``{kind, left %, width %}`` (boundaries halfway
    between grid values): ``ok``, ``yields`` (beyond the elastic stroke) or ``locked``."""
    lo, hi = float(values[0]), float(values[-1])
    span = hi - lo or 1.0
    out, start = [], 0
    for k in range(1, len(values) + 1):
        if k == len(values) or flags[k] != flags[start]:
            a = lo if start == 0 else 0.5 * (values[start - 1] + values[start])
            b = hi if k == len(values) else 0.5 * (values[k - 1] + values[k])
            out.append({"kind": flags[start], "left": 100.0 * (a - lo) / span, "width": 100.0 * (b - a) / span})
            start = k
    return out


def _slider(t) -> dict:
    """What the template writes for one segment's sliders: ranges, start values, marks."""
    yields = t["yields"] if t["yields"] is not None else np.zeros(len(t["Dp"]), bool)
    kinds = ["locked" if lk else "yields" if y else "ok" for lk, y in zip(t["locked"], yields)]
    elastic = t["Dp_elastic"]
    return {"name": t["name"], "q": t["q"], "Dp_n": len(t["Dp"]), "Dp_start": t["Dp_start"],
            "Dp_value": float(t["Dp"][t["Dp_start"]]), "Dp_lo": float(t["Dp"][0]), "Dp_hi": float(t["Dp"][-1]),
            "thetaM_n": len(t["thetaM"]), "thetaM_start": t["thetaM_start"],
            "thetaM_value": float(t["thetaM"][t["thetaM_start"]]),
            "thetaM_lo": float(t["thetaM"][0]), "thetaM_hi": float(t["thetaM"][-1]),
            "Dp_pull": t["Dp_pull"], "Dp_push": t["Dp_push"],
            "elastic": None if elastic is None else (float(elastic[0]), float(elastic[1])),
            "zones": _zones(t["Dp"], kinds)}


def _tube_data(robot: Robot, j: int, which: str, t, cells) -> dict:
    seg = robot.segments[j]
    tube = seg.tube(which)
    vertices, faces = cells[f"{seg.name}-{which}"]
    return {"name": f"{seg.name}-{which}", "which": which, "R_o": tube.R_o, "R_i": tube.R_i,
            "base_length": tube.base_length, "tip_length": tube.tip_length, "N": int(t["N"][which]),
            "cells": _matrices(t["cells"][which]),
            "positions": _b64(np.asarray(vertices).reshape(-1), "<f4"),
            "index": _b64(np.asarray(faces).reshape(-1), "<u4")}


def view_context(view, robot: Robot) -> dict | None:
    """The template data of the 3D view (``None`` when the build's ``view`` stage did not run)."""
    if not view:
        return None
    tables, cells = view["tables"], view["cells"]
    segments = []
    for j, t in enumerate(tables["segments"]):
        flags = np.asarray(t["locked"], np.uint8) | (2 * np.asarray(t["yields"] if t["yields"] is not None
                                                                     else np.zeros(len(t["Dp"]), bool), np.uint8))
        segments.append({
            "name": t["name"], "q": t["q"], "Dp": _b64(t["Dp"], "<f8"), "thetaM": _b64(t["thetaM"], "<f8"),
            "Dp_start": t["Dp_start"], "thetaM_start": t["thetaM_start"],
            "Q": _matrices(t["Q"]), "Z": _matrices(t["Z"]), "A": _matrices(t["A"]),
            "stretch": _b64(t["stretch"], "<f8"), "flags": _b64(flags, "u1"),
            "tubes": [_tube_data(robot, j, which, t, cells) for which in ("outer", "inner")],
        })
    data = {"columns": list(tables["columns"]), "limit": tables["limit"], "segments": segments}
    script = resources.files("catr_fab.report").joinpath(VIEW_SCRIPT).read_text("utf-8")
    return {"data": _json(data), "import_map": import_map(), "script": script, "limit": tables["limit"],
            "columns": list(tables["columns"]), "start_row": list(tables["start_row"]),
            "start_tip": list(tables["start_tip"]), "angle_step_deg": tables["angle_step_deg"],
            "Dp_step": tables["Dp_step"], "sliders": [_slider(t) for t in tables["segments"]],
            "triangles": sum(len(cells[f"{t['name']}-{w}"][1]) * t["N"][w]
                             for t in tables["segments"] for w in ("outer", "inner"))}
