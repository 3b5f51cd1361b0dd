"""The slit optimiser with its design checked and set beside the paper's Table III (docs/model.md §5).

:func:`catr_fab.optimise.optimise_robot` takes its reference designs and its check as arguments,
so that the optimiser never reads the paper's published numbers; this module supplies them: the
Table III rows of a segment whose tubes are the paper's (as printed, and with ``N`` rounded and
``d_g`` re-solved, docs/model.md §4.4) and :func:`~catr_fab.validation.analyse.analyse`.
"""

from __future__ import annotations

from catr_fab.design.model import Segment, Slits
from catr_fab.optimise import optimise_robot
from catr_fab.validation.analyse import analyse
from catr_fab.validation.paper import TABLE3, TUBES_OD_ID_MM

__all__ = ["TABLE_II", "TABLE_III", "paper_reference", "optimise_checked"]

#: Radii (R_o, R_i) of the paper's tubes, Table II read as OD/ID per tube (docs/model.md §1), mm.
TABLE_II = {seg: {w: (TUBES_OD_ID_MM[(seg, w)][0] / 2.0, TUBES_OD_ID_MM[(seg, w)][1] / 2.0) for w in ("outer", "inner")}
            for seg in ("proximal", "distal")}

#: Table III of the paper as printed (N unrounded; θ_s in rad).
TABLE_III = {seg: {w: dict(TABLE3[(seg, w)]) for w in ("outer", "inner")} for seg in ("proximal", "distal")}


def paper_reference(seg: Segment) -> list[tuple[str, Slits, Slits]]:
    """Table III of the paper for ``seg``, N as printed and rounded: ``[(label, outer, inner), ...]``.

    Only for a segment named like a paper segment whose tubes are the Table II tubes; else ``[]``.
    """
    ref = TABLE_III.get(seg.name)
    radii = TABLE_II.get(seg.name)
    if ref is None or any(abs(seg.tube(w).R_o - radii[w][0]) > 1e-9 or abs(seg.tube(w).R_i - radii[w][1]) > 1e-9
                          for w in ("outer", "inner")):
        return []
    out = []
    for label, rounded in (("Table III (N as printed)", False), ("Table III (N rounded, d_g = L/N - d_s)", True)):
        ps = []
        for w in ("outer", "inner"):
            d = dict(ref[w])
            if rounded:
                d["N"] = int(round(d["N"]))
                d["d_g"] = seg.length / d["N"] - d["d_s"]
            ps.append(Slits(**d))
        out.append((label, ps[0], ps[1]))
    return out


def optimise_checked(robot, formulation: str = "physical", **kw):
    """:func:`~catr_fab.optimise.optimise_robot` with the paper's Table III beside each front and
    ``analyse`` run on the design it makes (what ``catr-fab optimise`` and the build use)."""
    return optimise_robot(robot, formulation, reference=paper_reference, check=analyse, **kw)
