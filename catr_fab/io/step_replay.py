"""Replaying a repeated cell of STEP entities (docs/step.md "Bytes and time").

A tube's solid holds one middle cell placed ``N - 2`` times (:mod:`catr_fab.mesh.brep`), so its
STEP entities repeat: cell ``j + 1`` is cell ``j`` with every entity numbered ``size`` further
on, every reference to an entity of its own cell or of the cell below moved on by ``size`` too,
every reference to a shared entity (a direction, the cylinder, ...) kept, and every point moved
by one placement.  :func:`cell_rule` learns which reference is which by comparing two cells the
writer wrote entity by entity; :meth:`CellRule.text` then writes any later cell as one
``%``-format of its numbers and coordinates, which is about six times faster than walking the
shape again (the Python formatting of each entity is the writer's cost, not OCP).

Hand-written on purpose: no STEP library writes placed copies of entities, and this is the
writer's speed.  A cell that does not follow the rule (a point shared by value with a
neighbour, say) gives ``None`` and the writer walks the shape as usual.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

__all__ = ["CellRule", "cell_rule"]

_REF = re.compile(r"#(\d+)")

#: Largest difference (mm) between a point's move from one cell to the next and the placement.
_MOVE_ABS = 1e-9


@dataclass(frozen=True)
class CellRule:
    """One cell's entities as a ``%``-format (see the module docstring).

    template : the cell's lines joined by newlines, ``%d`` for each moving reference and ``%s``
    for each point's coordinates.  refs : the moving references as the learnt cell has them.
    ref_slots, point_slots : their places among the format's values.  points : the learnt
    cell's point coordinates, mm.  size : entities per cell.
    """

    template: str
    refs: np.ndarray
    ref_slots: np.ndarray
    point_slots: np.ndarray
    points: tuple[tuple[float, float, float], ...]
    size: int
    xy: tuple[str, ...] = ()

    def text(self, cells_on: int, shift: tuple[float, float, float], real) -> str:
        """The lines of the cell ``cells_on`` cells after the learnt one, its points moved by
        ``shift`` (mm) from the learnt cell's; ``real`` writes one coordinate."""
        values = np.empty(len(self.ref_slots) + len(self.point_slots), dtype=object)
        values[self.ref_slots] = (self.refs + cells_on * self.size).tolist()
        dx, dy, dz = shift
        if dx == 0.0 and dy == 0.0 and self.xy:      # along the axis: only z changes
            values[self.point_slots] = [xy + real(p[2] + dz) for xy, p in zip(self.xy, self.points)]
        else:
            values[self.point_slots] = [f"{real(x + dx)},{real(y + dy)},{real(z + dz)}" for x, y, z in self.points]
        return self.template % tuple(values)


def cell_rule(before: list[str], cell: list[str], size: int, points: dict[int, tuple[float, float, float]],
              shift: tuple[float, float, float], real=None) -> CellRule | None:
    """The rule that makes ``cell`` from ``before`` (the cell below it), or ``None``.

    ``before`` and ``cell`` are entity lines (``#n=...;``) of two consecutive cells written by the
    walk, ``size`` entities each; ``points`` maps each ``CARTESIAN_POINT`` id to its coordinates
    (mm); ``shift`` is the placement from ``before`` to ``cell``.  Every reference of ``cell``
    must be its counterpart's in ``before`` plus ``size`` (moving) or equal to it (shared), and
    every point must have moved by ``shift``.  ``real`` (which writes one coordinate), when
    given, keeps each point's ``x,y`` text for cells placed along ``z``.
    """
    if len(before) != len(cell) or size <= 0:
        return None
    pieces: list[str] = []
    refs: list[int] = []
    slots: list[int] = []
    point_slots: list[int] = []
    coords: list[tuple[float, float, float]] = []
    n = 0
    for a, b in zip(before, cell):
        pa, pb = _REF.split(a), _REF.split(b)
        own_a, own_b = int(pa[1]), int(pb[1])
        if own_b != own_a + size:
            return None
        if own_b in points:
            if own_a not in points:
                return None
            xa, xb = points[own_a], points[own_b]
            if any(abs(q - p - s) > _MOVE_ABS for p, q, s in zip(xa, xb, shift)):
                return None
            pieces.append("#%d=CARTESIAN_POINT('',(%s));")
            refs.append(own_b)
            slots.append(n)
            point_slots.append(n + 1)
            coords.append(xb)
            n += 2
            continue
        if len(pa) != len(pb) or pa[0::2] != pb[0::2]:
            return None
        line = []
        for k in range(len(pb)):
            if k % 2 == 0:
                line.append(pb[k].replace("%", "%%"))
                continue
            ra, rb = int(pa[k]), int(pb[k])
            if rb == ra + size:
                line.append("#%d")
                refs.append(rb)
                slots.append(n)
                n += 1
            elif rb == ra:
                line.append(f"#{rb}")
            else:
                return None
        pieces.append("".join(line))
    return CellRule(template="\n".join(pieces), refs=np.asarray(refs, dtype=np.int64),
                    ref_slots=np.asarray(slots, dtype=np.int64), point_slots=np.asarray(point_slots, dtype=np.int64),
                    points=tuple(coords), size=size,
                    xy=tuple(f"{real(x)},{real(y)}," for x, y, _z in coords) if real is not None else ())
