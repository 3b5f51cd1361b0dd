"""The calibration overlay: a :class:`~catr_fab.validation.calibrate.Calibration` as TOML and back
(docs/calibration.md §4).

``[calibration]`` holds the data files it came from (names, no dates: the same data give the
same bytes) and the method; ``[calibration.segments.NAME]`` each parameter, its 1σ
(``NAME_sigma``, only where fitted and determined), the parameters ``not_fitted``, and one
``[[calibration.segments.NAME.fits]]`` per fit with its rms and held-out errors.  A bad file is
an :class:`~catr_fab.errors.InputError` naming the field, the value and the rule (exit 2).
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Any

from catr_fab.errors import InputError
from catr_fab.io.atomic import write_text
from catr_fab.io.design_toml import toml_value
from catr_fab.io.textfile import read_user_text
from catr_fab.validation.calibrate import PARAMETERS, Calibration, Fit, SegmentCalibration

__all__ = ["dumps_calibration", "write_calibration", "loads_calibration", "load_calibration", "TILT_MAX"]

#: |base_tilt| beyond this (rad) is not a misalignment of a registered tracker but a wrong frame.
TILT_MAX = 0.5

_TOP = {"calibration"}
_CAL = {"sources", "method", "segments"}
_SCALARS = ("lever_scale", "length_offset", "inplane_compliance", "lateral_compliance")
_SEGMENT = ({"base_tilt", "base_tilt_sigma", "not_fitted", "fits"} | set(_SCALARS)
            | {f"{p}_sigma" for p in _SCALARS})
_FIT = {"kind", "parameters", "values", "sigma", "rows", "n", "dof", "rms", "max", "heldout_rms", "heldout_max",
        "heldout_method", "note"}
_KINDS = ("sweep", "loads-inplane", "loads-lateral")
_RULES = {
    "lever_scale": "a positive factor on d_o + d_i",
    "inplane_compliance": "a positive factor on 1/EI_bend",
    "lateral_compliance": "a positive factor on 1/EI_lateral",
}


def _name(name: str) -> str:
    """A segment name as a TOML key: bare where TOML allows it."""
    return name if re.fullmatch(r"[A-Za-z0-9_-]+", name) else toml_value(name)


def _line(key: str, value) -> list[str]:
    return [] if value is None else [f"{key} = {toml_value(value)}"]


def dumps_calibration(cal: Calibration) -> str:
    """The overlay's TOML text (floats as ``repr``: deterministic and lossless)."""
    lines = ["# catr-fab calibration overlay (docs/calibration.md); mm and rad",
             "[calibration]", *_line("sources", list(cal.sources)), *_line("method", cal.method), ""]
    for s in cal.segments:
        lines.append(f"[calibration.segments.{_name(s.name)}]")
        for p in _SCALARS:
            lines += _line(p, s.value(p)) + _line(f"{p}_sigma", s.sigma(p))
        lines += _line("base_tilt", [float(v) for v in s.base_tilt])
        sx, sy = s.sigma("base_tilt_x"), s.sigma("base_tilt_y")
        lines += _line("base_tilt_sigma", None if sx is None or sy is None else [sx, sy])
        lines += _line("not_fitted", [p for p in PARAMETERS if s.fit_of(p) is None])
        lines.append("")
        for f in s.fits:
            lines.append(f"[[calibration.segments.{_name(s.name)}.fits]]")
            for key in ("kind", "parameters", "values"):
                lines += _line(key, list(getattr(f, key)) if key != "kind" else f.kind)
            # TOML has no null: an undetermined sigma is NaN, said so by the note
            lines += _line("sigma", [math.nan if v is None else v for v in f.sigma])
            for key in ("rows", "n", "dof", "rms", "max", "heldout_rms", "heldout_max", "heldout_method", "note"):
                lines += _line(key, getattr(f, key))
            lines.append("")
    return "\n".join(lines)


def write_calibration(path: str | Path, cal: Calibration) -> Path:
    """Write the overlay atomically (:mod:`catr_fab.io.atomic`)."""
    return write_text(path, dumps_calibration(cal))


class _Reader:
    """Field checks that name the file, the field, the value and the rule."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, path: str, value: Any, rule: str):
        shown = repr(value) if isinstance(value, str) else str(value)
        shown = shown if len(shown) <= 40 else shown[:37] + "…"
        raise InputError(f"{self.source}: {path} = {shown}: {rule}")

    def table(self, data: Any, path: str, allowed: set[str]) -> dict:
        if not isinstance(data, dict):
            self.fail(path, data, "must be a table")
        for key in sorted(data):
            if key not in allowed:
                self.fail(f"{path}.{key}", data[key], f"unknown key (allowed: {', '.join(sorted(allowed))})")
        return data

    def number(self, data: dict, key: str, path: str, rule: str = "must be a finite number", *,
               positive: bool = False, nan: bool = False, integer: bool = False):
        value = data[key]
        ok = not isinstance(value, bool) and isinstance(value, int if integer else (int, float))
        if ok and not integer:
            ok = (nan and math.isnan(value)) or (math.isfinite(value) and (not positive or value > 0))
        if not ok:
            self.fail(f"{path}.{key}", value, rule)
        return value if integer else float(value)

    def strings(self, data: dict, key: str, path: str, choices=None) -> list[str]:
        value = data[key]
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            self.fail(f"{path}.{key}", value, "must be a list of strings")
        for v in value:
            if choices is not None and v not in choices:
                self.fail(f"{path}.{key}", v, f"unknown parameter (expected one of {', '.join(choices)})")
        return value

    def numbers(self, data: dict, key: str, path: str, size: int, rule: str, nan: bool = False) -> list[float]:
        value = data[key]
        if not isinstance(value, list) or len(value) != size:
            self.fail(f"{path}.{key}", value, f"must be a list of {size} numbers")
        return [self._item(value, k, f"{path}.{key}", rule, nan) for k in range(size)]

    def _item(self, values, k, path, rule, nan):
        v = values[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) or (nan and math.isnan(v))):
            self.fail(f"{path}[{k}]", v, rule)
        return float(v)


def _fit(r: _Reader, data: Any, path: str) -> Fit:
    d = r.table(data, path, _FIT)
    for key in sorted(_FIT - {"heldout_rms", "heldout_max", "note"} - set(d)):
        raise InputError(f"{r.source}: {path}.{key}: missing (required)")
    if d["kind"] not in _KINDS:
        r.fail(f"{path}.kind", d["kind"], f"expected one of {', '.join(_KINDS)}")
    params = r.strings(d, "parameters", path, PARAMETERS)
    k = len(params)
    values = r.numbers(d, "values", path, k, "must be a finite number")
    sigma = r.numbers(d, "sigma", path, k, "must be a number ≥ 0, or nan (undetermined)", nan=True)
    if any(s < 0 for s in sigma):
        r.fail(f"{path}.sigma", d["sigma"], "must be ≥ 0 (a 1-sigma uncertainty), or nan")
    ints = {key: r.number(d, key, path, "must be an integer", integer=True) for key in ("rows", "n", "dof")}
    err = {key: (r.number(d, key, path, "must be a number ≥ 0 (mm)") if key in d else None)
           for key in ("rms", "max", "heldout_rms", "heldout_max")}
    for key, v in err.items():
        if v is not None and v < 0:
            r.fail(f"{path}.{key}", v, "must be ≥ 0 (mm)")
    for key in ("heldout_method", "note"):
        if key in d and not isinstance(d[key], str):
            r.fail(f"{path}.{key}", d[key], "must be a string")
    return Fit(d["kind"], tuple(params), tuple(values), tuple(None if math.isnan(s) else s for s in sigma),
               ints["rows"], ints["n"], ints["dof"], err["rms"], err["max"], err["heldout_rms"], err["heldout_max"],
               d["heldout_method"], d.get("note", ""))


def _segment(r: _Reader, name: str, data: Any) -> SegmentCalibration:
    path = f"calibration.segments.{name}"
    d = r.table(data, path, _SEGMENT)
    v = {}
    for p in _SCALARS:
        if p in d:
            if p in _RULES:
                v[p] = r.number(d, p, path, f"must be {_RULES[p]} (docs/calibration.md §2)", positive=True)
            else:
                v[p] = r.number(d, p, path, "must be a finite number of mm added to L (docs/calibration.md §2)")
        sp = f"{p}_sigma"
        if sp in d and r.number(d, sp, path, "must be a finite number ≥ 0 (1 sigma)") < 0:
            r.fail(f"{path}.{sp}", d[sp], "must be ≥ 0 (1 sigma)")
    tilt = (0.0, 0.0)
    if "base_tilt" in d:
        rule = f"must be a finite angle within ±{TILT_MAX} rad (a small misalignment, docs/calibration.md §2)"
        tilt = tuple(r.numbers(d, "base_tilt", path, 2, rule))
        for k, t in enumerate(tilt):
            if abs(t) > TILT_MAX:
                r.fail(f"{path}.base_tilt[{k}]", t, rule)
    if "base_tilt_sigma" in d:
        r.numbers(d, "base_tilt_sigma", path, 2, "must be a finite number ≥ 0 (1 sigma)")
    if "not_fitted" in d:
        r.strings(d, "not_fitted", path, PARAMETERS)
    fits = d.get("fits", [])
    if not isinstance(fits, list):
        r.fail(f"{path}.fits", fits, "must be an array of tables ([[...fits]])")
    return SegmentCalibration(name, base_tilt=tilt, fits=tuple(_fit(r, f, f"{path}.fits[{k}]")
                                                                for k, f in enumerate(fits)), **v)


def loads_calibration(text: str, source: str = "<calibration>") -> Calibration:
    """The overlay of ``text``; :class:`InputError` naming the field, value and rule."""
    r = _Reader(source)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{source}: not valid TOML: {' '.join(str(exc).split())}") from None
    top = r.table(data, "(top level)", _TOP)
    if "calibration" not in top:
        raise InputError(f"{source}: calibration: missing (an overlay of catr-fab calibrate has a [calibration] table)")
    cal = r.table(top["calibration"], "calibration", _CAL)
    sources = r.strings(cal, "sources", "calibration") if "sources" in cal else []
    method = cal.get("method", "")
    if not isinstance(method, str):
        r.fail("calibration.method", method, "must be a string")
    segs = cal.get("segments", {})
    if not isinstance(segs, dict):
        r.fail("calibration.segments", segs, "must be a table of segments by name")
    return Calibration(tuple(_segment(r, name, s) for name, s in segs.items()), tuple(sources), method)


def load_calibration(path: str | Path) -> Calibration:
    """Read an overlay file written by :func:`write_calibration` (or by hand)."""
    return loads_calibration(read_user_text(path, "calibration"), source=str(path))
