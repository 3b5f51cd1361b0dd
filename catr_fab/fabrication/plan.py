"""The cut job as plain data: sheets, measurements, checks and the ``cutlist.json`` content.

Pure: :func:`plan_cut` builds every tube's :class:`~catr_fab.fabrication.sheet.CutSheet`
and fabrication checks; :func:`cutlist` turns a plan into the JSON-ready cut list.  Writing the
files is :mod:`catr_fab.pipeline.cut_files`'s job.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from catr_fab.check import Check
from catr_fab.design.model import Robot
from catr_fab.fabrication.checks import tube_fabrication_checks
from catr_fab.fabrication.pattern import PatternError
from catr_fab.fabrication.sheet import CutSheet, cut_sheet

__all__ = ["TubePlan", "CutPlan", "plan_cut", "cutlist", "FORMATS"]

FORMATS = ("dxf", "svg")


@dataclass(frozen=True)
class TubePlan:
    segment: str
    which: str
    sheet: CutSheet
    checks: list
    measured: dict


@dataclass(frozen=True)
class CutPlan:
    design: str
    mode: str
    kerf: float | None
    rotary: bool
    tubes: list = field(default_factory=list)

    @property
    def checks(self) -> list[Check]:
        return [c for t in self.tubes for c in t.checks]


def plan_cut(robot: Robot, mode: str = "outline", kerf: float | None = None, rotary: bool = False,
             min_feature: float | None = None, strict: bool = True) -> CutPlan:
    """Sheets and fabrication checks of every tube (proximal outer first).

    With ``strict`` (the default, used before writing files) a fabrication ``error`` — slits
    touching, outside the pattern section, an invalid polygon, a feature ≤ 0 — raises
    :class:`PatternError` listing them, so a broken pattern never reaches a file.
    """
    mf = robot.rules.min_feature if min_feature is None else min_feature
    tubes = []
    for seg, which, tube in robot.tubes():
        sheet = cut_sheet(seg, which, mode=mode, kerf=kerf, rotary=rotary)
        k = sheet.info["kerf"] if mode == "outline" else 0.0
        checks, measured = tube_fabrication_checks(seg, which, mf, kerf=k, mode=mode)
        tubes.append(TubePlan(seg.name, which, sheet, checks, measured or {}))
    plan = CutPlan(robot.name, mode, kerf, rotary, tubes)
    if strict:
        errors = [c for c in plan.checks if c.level == "error"]
        if errors:
            first = errors[0].message
            more = len(errors) - 1
            raise PatternError(f"refusing to write a broken cut file: {first}"
                               + (f" (and {more} more fabrication error{'s' * (more > 1)})" if more else ""))
    return plan


def cutlist(robot: Robot, plan: CutPlan, files: dict | None = None, jobs: dict | None = None) -> dict:
    """The ``cutlist.json`` content (keys: docs/files.md): one entry per tube, mm and rad.

    ``files`` maps ``"<segment>-<tube>"`` to the written file names; ``jobs`` maps it to the
    tube-laser time and cost estimate (:func:`catr_fab.fabrication.job.job_summary`; docs/job.md
    "Time and cost").
    """
    entries = []
    for tp in plan.tubes:
        seg = robot.segment(tp.segment)
        tube = seg.tube(tp.which)
        s = tube.slits
        info = tp.sheet.info
        phi = 0.0 if tp.which == "outer" else math.pi
        entries.append({
            "name": tp.sheet.name,
            "segment": tp.segment,
            "tube": tp.which,
            "files": list((files or {}).get(tp.sheet.name, [])),
            "od": tube.od,
            "id": tube.id,
            "material": tube.material.name,
            "total_length": info["total_length"],
            "base_length": tube.base_length,
            "pattern_length": seg.length,
            "tip_length": tube.tip_length,
            "pattern_x": info["pattern_x"],
            "circumference": info["circumference"],
            "N": s.N,
            "n": s.n,
            "slits": {"beta": s.beta, "l_s": s.l_s, "d_g": s.d_g, "d_s": s.d_s, "d_h": s.d_h,
                      "theta_s": s.theta_s, "pitch": s.pitch, "period": s.period,
                      "flank_run": s.flank_run, "neck_centreline": s.neck,
                      "spine_arc_outer": s.beta * tube.R_o},
            "pitch_residual": s.N * s.pitch - seg.length,
            "arc_residual": info["arc_residual"],
            "arc_residual_note": info["arc_residual_note"],
            "slit_ends": info["slit_ends"],
            "cut_path_length": info["cut_path_length"],
            "slit_path_length": info["slit_path_length"],
            "registration": {
                "spine_phi": phi,
                "spine_degrees": math.degrees(phi),
                "note": ("spine at phi = 0, the segment's reference" if tp.which == "outer" else
                         "spine at phi = pi: assemble rotated 180 degrees from the outer tube, fiducials "
                         "diametrically opposite; this file has its own spine at Y = 0"),
            },
            "fiducial_x": info["fiducial_x"],
            "kerf": {"mode": info["mode"], "kerf": info["kerf"], "compensation": info["kerf_compensation"]},
            "y_unit": info["y_unit"],
            "measured": tp.measured,
            "job": (jobs or {}).get(tp.sheet.name),
            "checks": [c.as_dict() for c in tp.checks],
        })
    return {
        "design": plan.design,
        "units": "mm, rad",
        "coordinates": ("X = axial position from the tube's base end (mm); Y = arc length on the outer surface "
                        "from the tube's own spine centreline, 0..pi*OD (mm), or rotary degrees "
                        "A = 360 Y/(pi OD) when y_unit = deg; the seam Y = 0 = pi*OD lies on the spine"),
        "layers": {"CUT": "through cut", "OUTLINE": "tube boundary, not cut", "MARK": "engrave (fiducial)",
                   "ANNOTATION": "printed notes, never cut (CAM ignores this layer)"},
        "mode": plan.mode,
        "kerf": plan.kerf,
        "rotary": plan.rotary,
        "tubes": entries,
        "errors": sum(c.level == "error" for c in plan.checks),
        "warnings": sum(c.level == "warning" for c in plan.checks),
    }
