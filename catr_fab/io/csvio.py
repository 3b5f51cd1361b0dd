"""CSV input for kinematics commands (docs/model.md §8 columns), with clear errors."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from catr_fab.errors import InputError

__all__ = ["read_columns", "write_rows"]


def read_columns(path: str | Path, required: tuple[str, ...], optional: tuple[str, ...] = (),
                 extra: tuple[str, ...] = (),
                 bounds: Mapping[str, tuple[float, str]] | None = None,
                 strings: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Read a headed numeric CSV and return ``{column: (m,) float array}``.

    ``strings`` names columns (among the others) kept as stripped strings, ``(m,)`` object arrays.

    ``optional`` columns come all together or not at all; each ``extra`` column may be present
    or absent on its own.  ``bounds`` maps a column to ``(limit, unit)``: a value beyond
    ``±limit`` is refused (the plausibility limits of :mod:`catr_fab.design.limits`), so that
    a slip of units never reaches a solver.

    Raises :class:`InputError` naming the file, row and column for a missing file, a missing,
    repeated or unknown column, a non-numeric, non-finite or out-of-bounds cell, or no data rows.
    """
    p = Path(path)
    try:
        text = p.read_text("utf-8-sig")  # a BOM (spreadsheet export) is not part of the header
    except FileNotFoundError:
        raise InputError(f"{p}: CSV file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read CSV ({exc})") from None
    reader = csv.reader(io.StringIO(text))
    rows = [r for r in reader if r and any(c.strip() for c in r)]
    if not rows:
        raise InputError(f"{p}: empty CSV, expected a header with {','.join(required)}")
    header = [h.strip() for h in rows[0]]
    repeated = sorted({h for h in header if header.count(h) > 1})
    if repeated:
        raise InputError(f"{p}: column(s) {','.join(repeated)} appear more than once in the header")
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(f"{p}: header {','.join(header)} lacks column(s) {','.join(missing)} "
                         f"(expected {','.join(required + optional)})")
    unknown = [h for h in header if h not in required + optional + extra]
    if unknown:
        raise InputError(f"{p}: unknown column(s) {','.join(unknown)} (expected {','.join(required + optional + extra)})")
    present_opt = [c for c in optional if c in header]
    if present_opt and len(present_opt) != len(optional):
        raise InputError(f"{p}: optional columns {','.join(optional)} must be given together, got {','.join(present_opt)}")
    if len(rows) < 2:
        raise InputError(f"{p}: no data rows after the header")
    out = {h: [] for h in header}
    for k, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InputError(f"{p}: line {k} has {len(row)} fields, the header has {len(header)}")
        for h, cell in zip(header, row):
            if h in strings:
                if not cell.strip():
                    raise InputError(f"{p}: line {k}, column {h}: empty")
                out[h].append(cell.strip())
                continue
            try:
                value = float(cell)
            except ValueError:
                raise InputError(f"{p}: line {k}, column {h} = {cell.strip()!r}: not a number") from None
            if not math.isfinite(value):
                raise InputError(f"{p}: line {k}, column {h} = {cell.strip()!r}: not finite")
            limit, unit = bounds.get(h, (math.inf, "")) if bounds else (math.inf, "")
            if abs(value) > limit:
                raise InputError(f"{p}: line {k}, column {h} = {cell.strip()} {unit}: beyond ±{limit:g} {unit}, "
                                 "the plausible range (catr_fab.design.limits)")
            out[h].append(value)
    return {h: np.asarray(v, dtype=object if h in strings else float) for h, v in out.items()}


def write_rows(header: list[str], rows) -> str:
    """CSV text with ``repr``-exact floats (deterministic, lossless)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([repr(float(x)) if not isinstance(x, str) else x for x in row])
    return buf.getvalue()
