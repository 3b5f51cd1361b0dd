"""Table IV under each set-up the paper may have used, by the rod of docs/model.md §3.7 (§7.2).

The paper hangs 20, 30 and 40 g from the proximal tip at ``D_p^p = 0.5, 1, 1.5 mm`` and does not
say how the segment was oriented or whether its actuator held a position or a force.  Each
set-up here is one reading: the bending plane vertical with the bend going up or down, or
horizontal with the load across it; the actuator held in position (a lead screw, the paper's
unit) or in force.  The tubes' own weight acts too.  Nothing is fitted: the section stiffness is
the FE one.
"""

from __future__ import annotations

import numpy as np

from catr_fab.design.model import Segment
from catr_fab.errors import CatrFabError
from catr_fab.physics.loading import Adjust, load_case, load_series
from catr_fab.physics.statics import G_N_PER_GRAM
from catr_fab.validation.paper import TABLE4_DEVIATION_MM

__all__ = ["SETUPS", "HELD", "cases", "predict", "column", "setups"]

#: ``{name: (description, gravity in the segment frame in g)}``.  The segment frame's ``x`` points
#: to the outer spine, the way a push bends (docs/model.md §1.4).
SETUPS = {
    "vertical-up": ("bending plane vertical, pushing bends the tip up, the load hangs from it", (-1.0, 0.0, 0.0)),
    "vertical-down": ("bending plane vertical, pushing bends the tip down, the load hangs from it", (1.0, 0.0, 0.0)),
    "horizontal": ("bending plane horizontal, the load hangs across it (lateral)", (0.0, -1.0, 0.0)),
}

#: The actuator holds its position (lead screw) or its unloaded force.
HELD = ("position", "force")


def cases() -> list[tuple[float, float, float]]:
    """Table IV as ``(D_p mm, load g, measured deviation mm)`` in the paper's order."""
    return [(D, g, m) for D, loads in TABLE4_DEVIATION_MM.items() for g, m in loads.items()]


def predict(segment: Segment, outer: dict, inner: dict, setup: str, held: str, adjust: Adjust = Adjust(),
            rows=None) -> list[dict]:
    """The rod's deviation for each Table IV row (or ``rows`` of ``(D_p, grams, measured)``) under one
    set-up: ``[{"Dp", "load_g", "measured", "predicted" (mm or None), "locks", "yields"}]``.
    ``predicted`` is ``None`` where no equilibrium continues from the unloaded shape."""
    g = np.asarray(SETUPS[setup][1])
    rows = list(rows if rows is not None else cases())
    by_Dp: dict[float, list] = {}
    for row in rows:
        by_Dp.setdefault(row[0], []).append(row)
    done = {}
    for D, group in by_Dp.items():
        group = sorted(group, key=lambda r: r[1])  # lightest first: each load continues from the last
        try:
            cases_ = load_series(segment, outer, inner, D_p=D, held=held, gravity=tuple(g), adjust=adjust,
                                 loads=[(tuple(grams * G_N_PER_GRAM * g), (0.0, 0.0, 0.0)) for _D, grams, _m in group])
        except CatrFabError:
            cases_ = _one_by_one(segment, outer, inner, D, group, g, held, adjust)
        for (_D, grams, _m), lc in zip(group, cases_):
            done[(D, grams)] = lc
    out = []
    for D, grams, meas in rows:
        lc = done[(D, grams)]
        if lc is None:
            out.append({"Dp": D, "load_g": grams, "measured": meas, "predicted": None, "locks": None, "yields": None})
            continue
        out.append({"Dp": D, "load_g": grams, "measured": meas, "predicted": lc["deviation"],
                    "locks": [d for d, lk in lc["locks"].items() if lk["engaged"]],
                    "yields": any(s["yields"] for s in lc["strain"].values()),
                    "strain": max(s["peak"] for s in lc["strain"].values()), "N": lc["N"]})
    return out


def _one_by_one(segment, outer, inner, D, group, g, held, adjust):
    """Each load alone, ``None`` where its branch ends before the load (a limit point)."""
    out = []
    for _D, grams, _m in group:
        try:
            out.append(load_case(segment, outer, inner, D_p=D, force=tuple(grams * G_N_PER_GRAM * g), held=held,
                                 gravity=tuple(g), adjust=adjust))
        except CatrFabError:
            out.append(None)
    return out


def _rms(rows) -> float | None:
    if any(r["predicted"] is None for r in rows):
        return None
    return float(np.sqrt(np.mean([(r["predicted"] - r["measured"]) ** 2 for r in rows])))


def _trend(rows) -> int:
    """How many loads see the deviation change from the smallest ``D_p`` to the largest the way
    the bench's did (it fell at every load: "larger bending angle presents better load-against
    capability")."""
    match = 0
    for grams in sorted({r["load_g"] for r in rows}):
        at = sorted((r for r in rows if r["load_g"] == grams), key=lambda r: r["Dp"])
        if at[0]["predicted"] is None or at[-1]["predicted"] is None:
            continue
        match += (at[-1]["predicted"] - at[0]["predicted"]) * (at[-1]["measured"] - at[0]["measured"]) > 0
    return int(match)


def column(segment: Segment, outer: dict, inner: dict, setup: str, held: str) -> dict:
    """One set-up and held mode: ``{"setup", "description", "held", "rows", "rms", "ratio", ...}``;
    ``ratio`` is the mean of predicted over measured (how far from the bench, as a factor) and
    ``trend`` how many of the three loads change with ``D_p`` as the bench's did."""
    rows = predict(segment, outer, inner, setup, held)
    ok = [r for r in rows if r["predicted"] is not None]
    ratio = float(np.mean([r["predicted"] / r["measured"] for r in ok])) if ok else None
    return {"setup": setup, "description": SETUPS[setup][0], "held": held, "rows": rows, "rms": _rms(rows),
            "ratio": ratio, "ratio_range": [min(r["predicted"] / r["measured"] for r in ok),
                                            max(r["predicted"] / r["measured"] for r in ok)] if ok else None,
            "locks_engaged": sum(1 for r in ok if r["locks"]), "trend": _trend(rows),
            "yields": sum(1 for r in ok if r["yields"])}


def setups(segment: Segment, outer: dict, inner: dict) -> list[dict]:
    """:func:`column` for every set-up × held mode, in :data:`SETUPS` × :data:`HELD` order."""
    return [column(segment, outer, inner, name, held) for name in SETUPS for held in HELD]
