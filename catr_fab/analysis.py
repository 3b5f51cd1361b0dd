"""The ``analyse`` result: sections, angles and checks of a design as plain data (SPEC §8).

Pure: takes a :class:`~catr_fab.design.Robot`, returns a JSON-ready dict whose keys are the
public contract of ``catr-fab analyse --json``.
"""

from __future__ import annotations

from dataclasses import asdict

from .checks import design_checks
from .design import Robot
from .kinetostatics import max_angles, offsets
from .sections import spine_section

__all__ = ["analyse"]


def analyse(robot: Robot, extra_checks=()) -> dict:
    """Sections, maximum angles and design checks of every segment (SPEC §2, §3, §8).

    ``extra_checks`` (e.g. fabrication checks measured on the cut pattern) are appended to the
    design checks.
    """
    segments = []
    for seg in robot.segments:
        tubes = {}
        for which in ("outer", "inner"):
            t = seg.tube(which)
            tubes[which] = spine_section(t.R_o, t.R_i, t.slits.beta).as_dict()
        ma = max_angles(seg)
        d_o, d_i = offsets(seg)
        entry = {"name": seg.name, "tubes": tubes, "d_o": d_o, "d_i": d_i}
        entry.update(asdict(ma))
        segments.append(entry)
    checks = [c.as_dict() for c in list(design_checks(robot)) + list(extra_checks)]
    return {"design": robot.name, "segments": segments, "checks": checks}
