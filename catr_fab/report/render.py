"""The self-contained HTML design report (issue 7): context building and rendering.

``render_report(robot, results)`` returns the HTML text; it never writes a file.  ``results``
is the dict the build stages fill (``ctx.results``): ``analyse`` always, and whichever of
``cut``, ``mesh``, ``inspect``, ``verification``, ``workspace``, ``statics``, ``ik``,
``optimise`` ran.  A section whose stage did not run says so and names the command that
produces it.  Figures are inline SVG; there is no network access and no script.
"""

from __future__ import annotations

import math
import re
from importlib import resources

import numpy as np

from ..analysis import table3_residuals
from ..design import Robot
from ..kinematics import RobotModel
from ..paper import MEASURED_THETA_MAX_DEG, TABLE2_THETA_MAX_DEG, TABLE3
from . import figures

__all__ = ["render_report", "report_context"]


def _deg(x: float) -> float:
    return math.degrees(x)


def _tube_rows(robot: Robot) -> list[dict]:
    rows = []
    for seg, which, t in robot.tubes():
        s = t.slits
        rows.append({
            "tube": f"{seg.name}.{which}", "od": t.od, "id": t.id, "material": t.material.name,
            "base": t.base_length, "L": seg.length, "tip": t.tip_length,
            "beta": s.beta, "beta_deg": _deg(s.beta), "l_s": s.l_s, "d_g": s.d_g, "N": s.N, "n": s.n,
            "d_s": s.d_s, "d_h": s.d_h, "theta_s": s.theta_s, "theta_s_deg": _deg(s.theta_s),
            "period": s.period, "neck": s.neck, "pitch": s.pitch,
            "waivers": ", ".join(s.table1_waivers),
        })
    return rows


def _paper_rows(robot: Robot, analysis: dict) -> dict:
    res = table3_residuals()
    residuals = [{"tube": k, **v} for k, v in res["tubes"].items()]
    closure = [{"segment": k, **v} for k, v in res["closure"].items()]
    angles = []
    for seg in analysis["segments"]:
        name = seg["name"]
        angles.append({
            "segment": name,
            "paper_design": TABLE2_THETA_MAX_DEG.get(name),
            "paper_measured": MEASURED_THETA_MAX_DEG.get(name),
            "theta_up": _deg(seg["theta_up"]), "theta_down": _deg(seg["theta_down"]),
            "Dp_up": seg["Dp_for_theta_up"], "stroke_limited": _deg(seg["theta_stroke_limited"]),
        })
    n_rounding = [{"tube": f"{s}.{w}", "printed": p["N"], "ours": robot.segment(s).tube(w).slits.N
                   if any(g.name == s for g in robot.segments) else None}
                  for (s, w), p in TABLE3.items()]
    return {"residuals": residuals, "closure": closure, "angles": angles, "n_rounding": n_rounding}


def _inline_svg(svg: str, prefix: str) -> str:
    """A standalone SVG document made fit to inline: no XML prolog, element ids prefixed."""
    start = svg.find("<svg")
    svg = svg[start:] if start >= 0 else svg
    return re.sub(r'\bid="([^"]+)"', lambda m: f'id="{prefix}-{m.group(1)}"', svg)


def _crop(svg: str, x0: float, y0: float, width: float) -> str:
    """The same SVG with its viewBox cut to ``[x0, x0 + width]`` × full height (a magnified detail)."""
    m = re.search(r'viewBox="([-0-9.e ]+)"', svg)
    _, _, _, H = (float(v) for v in m.group(1).split())
    svg = svg.replace(m.group(0), f'viewBox="{x0!r} {y0!r} {width!r} {H!r}"', 1)
    return re.sub(r'(<svg[^>]*?) width="[^"]*" height="[^"]*"', r'\1', svg, count=1)


def _pattern_context(robot: Robot, cut: dict | None) -> list[dict] | None:
    """Per tube: the real cut sheet (zoomable SVG), a dimensioned slit close-up, cut-list numbers."""
    if not cut:
        return None
    from ..io.svg import svg_text

    by_name = {t["name"]: t for t in cut["cutlist"]["tubes"]}
    out = []
    for seg, which, tube in robot.tubes():
        name = f"{seg.name}-{which}"
        entry = by_name[name]
        sheet_svg = svg_text(cut["sheets"][name])
        out.append({
            "name": name,
            "entry": entry,
            "sheet_svg": _inline_svg(sheet_svg, name),
            "detail_svg": _inline_svg(_crop(sheet_svg, tube.base_length - 0.5, 0.0, 6.0), f"{name}-detail"),
            "closeup_svg": figures.slit_closeup(tube, seg.length, f"{name}: slits 0 and 1 near the spine edge"),
        })
    return out


def report_context(robot: Robot, results: dict) -> dict:
    """Everything the template shows, as plain data and SVG strings."""
    from .. import __version__

    analysis = results["analyse"]
    model = RobotModel.from_design(robot)
    seg_info = []
    for seg, a in zip(robot.segments, analysis["segments"]):
        seg_info.append({"name": seg.name, "d_o": a["d_o"], "d_i": a["d_i"], "stroke": seg.stroke,
                         "theta_up": a["theta_up"], "theta_down": a["theta_down"]})
    figs = {"theta_vs_dp": figures.theta_vs_dp(seg_info)}

    # The assembly bent at the stroke-limited θ_up (pull) and θ_down (push) of every segment,
    # all segments in the same plane (theta_M = 0), the distal fully extended.
    pull, push = [], []
    for seg, a in zip(robot.segments, analysis["segments"]):
        dd = a["d_o"] + a["d_i"]
        q = seg.translation[1]
        pull += [q, -a["theta_up_stroke_limited"] * dd, 0.0]
        push += [q, a["theta_down_stroke_limited"] * dd, 0.0]
    straight_row = []
    for seg in robot.segments:
        straight_row += [seg.translation[1], 0.0, 0.0]
    rows = [("straight", np.array(straight_row)),
            ("pulled: θ_up (stroke-limited)", np.array(pull)),
            ("pushed: θ_down (stroke-limited)", np.array(push))]
    figs["assembly"] = figures.bent_assembly(model, rows, radius=robot.segments[0].outer.R_o)

    pattern = _pattern_context(robot, results.get("cut"))

    checks = analysis["checks"]
    counts = {lvl: sum(c["level"] == lvl for c in checks) for lvl in ("error", "warning", "info")}
    return {
        "version": __version__,
        "design": robot.name,
        "tubes": _tube_rows(robot),
        "segments": analysis["segments"],
        "checks": checks,
        "counts": counts,
        "paper": _paper_rows(robot, analysis),
        "figures": figs,
        "pattern": pattern,
        "results": results,
        "deg": _deg,
    }


def render_report(robot: Robot, results: dict) -> str:
    """The report as one self-contained HTML string."""
    import jinja2

    template_text = resources.files("catr_fab.report").joinpath("report.html.j2").read_text("utf-8")
    env = jinja2.Environment(autoescape=jinja2.select_autoescape(default=True), undefined=jinja2.StrictUndefined,
                             trim_blocks=True, lstrip_blocks=True)
    env.filters["f"] = lambda x, fmt=".4g": "—" if x is None else format(x, fmt)
    return env.from_string(template_text).render(**report_context(robot, results))
