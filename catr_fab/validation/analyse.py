"""The ``analyse`` result: sections, angles and checks of a design as plain data (docs/model.md §8).

Pure: takes a :class:`~catr_fab.design.model.Robot`, returns a JSON-ready dict whose keys are the
public contract of ``catr-fab analyse --json``.
"""

from __future__ import annotations

from dataclasses import asdict

from catr_fab.design import slit_geometry
from catr_fab.physics import slit
from catr_fab.validation.design_checks import design_checks
from catr_fab.validation.paper import TABLE3, TUBES_OD_ID_MM
from catr_fab.design.model import Robot
from catr_fab.physics.kinetostatics import max_angles, offsets
from catr_fab.physics.sections import spine_section

__all__ = ["analyse", "coupling_residuals", "table3_residuals"]


def analyse(robot: Robot, extra_checks=()) -> dict:
    """Sections, the paper's angle formulas, the locks and the design checks of every segment (docs/model.md §2, §3, §8).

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


def coupling_residuals(R_o: float, L: float, beta: float, l_s: float, d_g: float, N: float, n: int,
                       d_s: float, d_h: float, theta_s: float) -> dict:
    """Residuals of the two coupling equations of one tube (Eq. coupling; docs/model.md §5).

    Returns ``coupling`` = ``(2 l_s - 2 d_h/tan θ_s) n - (2π - β) R_o`` (mm), ``pitch`` =
    ``N (d_s + d_g) - L`` (mm) and both relative to their right-hand sides.  ``N`` may be the
    paper's unrounded value.
    """
    coupling = float(slit_geometry.coupling_residual(R_o, beta, l_s, d_h, theta_s, n))
    pitch = float(slit_geometry.pitch_residual(N, d_s, d_g, L))
    return {"coupling": coupling, "coupling_rel": coupling / float(slit_geometry.cut_arc(R_o, beta)),
            "pitch": pitch, "pitch_rel": pitch / L}


def table3_residuals(L: float = 30.0) -> dict:
    """The paper's Table III checked against its own constraints: coupling, pitch and closure residuals.

    Uses the printed (unrounded) Table III values and the Table II tubes read as OD / ID
    (docs/model.md §1).  Closure: ``N_o d_s^o / cos θ_s^o - N_i d_s^i`` per pair, absolute (mm)
    and relative.
    """
    tubes = {}
    for (seg, which), p in TABLE3.items():
        od, _ = TUBES_OD_ID_MM[(seg, which)]
        tubes[f"{seg}.{which}"] = coupling_residuals(od / 2, L, **p)
    closure = {}
    for seg in ("proximal", "distal"):
        o, i = TABLE3[(seg, "outer")], TABLE3[(seg, "inner")]
        lhs, rhs = (float(x) for x in slit.closure_sides(o["N"], o["d_s"], o["theta_s"], i["N"], i["d_s"]))
        closure[seg] = {"outer_side": lhs, "inner_side": rhs, "mismatch": lhs - rhs, "mismatch_rel": (lhs - rhs) / rhs}
    return {"tubes": tubes, "closure": closure}
