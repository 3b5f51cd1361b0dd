"""The self-contained HTML design report: context building and rendering.

``render_report(result)`` returns the HTML text of a :class:`~catr_fab.report.result.BuildResult`;
it never writes a file and computes nothing the build did not (no workspace, Table IV or mesh is
re-run here): it arranges the build's numbers and draws them.  A section whose stage did not run
says so.  Figures are inline SVG; the one script is the 3D view (:mod:`catr_fab.report.view`),
inlined with its vendored library, and the page's Content-Security-Policy forbids every fetch.
"""

from __future__ import annotations

import functools
import math
import re
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np

from catr_fab.check import LEVELS
from catr_fab.design.model import Robot
from catr_fab.validation.paper import MEASURED_THETA_MAX_DEG, TABLE2_THETA_MAX_DEG, TABLE3
from catr_fab.report import figures
from catr_fab.report.view import CSP, view_context

if TYPE_CHECKING:
    from catr_fab.report.result import BuildResult

__all__ = ["render_report", "report_context", "report_parts", "job_rows", "PARTS"]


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


def _paper_rows(robot: Robot, analysis, res) -> dict:
    res = res or {"tubes": {}, "closure": {}}   # the analyse stage computes it; absent, the tables are empty
    residuals = [{"tube": k, **v} for k, v in res["tubes"].items()]
    closure = [{"segment": k, **v} for k, v in res["closure"].items()]
    angles = []
    for seg in analysis["segments"]:
        name = seg["name"]
        push, pull = seg["locks"]["push"], seg["locks"]["pull"]
        angles.append({
            "segment": name,
            "paper_design": TABLE2_THETA_MAX_DEG.get(name),
            "paper_measured": MEASURED_THETA_MAX_DEG.get(name),
            "theta_up": _deg(seg["theta_up"]), "theta_down": _deg(seg["theta_down"]),
            "Dp_up": seg["Dp_for_theta_up"], "Dp_down": seg["Dp_for_theta_down"],
            "push": {**push, "deg": _deg(push["theta"]), "reach_deg": _deg(push["theta_reachable"]),
                     "geo_deg": _deg(push["theta_geometric"])},
            "pull": {**pull, "deg": _deg(pull["theta"]), "reach_deg": _deg(pull["theta_reachable"]),
                     "geo_deg": _deg(pull["theta_geometric"])},
        })
    n_rounding = [{"tube": f"{s}.{w}", "printed": p["N"], "ours": robot.segment(s).tube(w).slits.N
                   if any(g.name == s for g in robot.segments) else None}
                  for (s, w), p in TABLE3.items()]
    return {"residuals": residuals, "closure": closure, "angles": angles, "n_rounding": n_rounding}


def _inline_svg(svg: str, prefix: str) -> str:
    """A standalone SVG document made fit to inline: no XML prolog, element ids prefixed."""
    start = svg.find("<svg")
    svg = svg[start:] if start >= 0 else svg
    svg = re.sub(r'\bid="([^"]+)"', lambda m: f'id="{prefix}-{m.group(1)}"', svg)
    # keep internal references (glyphs, clip paths) pointing at the renamed ids
    svg = re.sub(r'((?:xlink:)?href)="#([^"]+)"', lambda m: f'{m.group(1)}="#{prefix}-{m.group(2)}"', svg)
    return re.sub(r'url\(#([^)]+)\)', lambda m: f"url(#{prefix}-{m.group(1)})", svg)


def _crop(svg: str, x0: float, y0: float, width: float) -> str:
    """The same SVG with its viewBox cut to ``[x0, x0 + width]`` × full height (a magnified detail)."""
    m = re.search(r'viewBox="([-0-9.e ]+)"', svg)
    _, _, _, H = (float(v) for v in m.group(1).split())
    svg = svg.replace(m.group(0), f'viewBox="{x0!r} {y0!r} {width!r} {H!r}"', 1)
    return re.sub(r'(<svg[^>]*?) width="[^"]*" height="[^"]*"', r'\1', svg, count=1)


def _pattern_context(robot: Robot, cut: dict | None) -> dict | None:
    """Per tube: the real cut sheet (zoomable SVG), a dimensioned slit close-up, cut-list numbers."""
    if not cut:
        return None
    by_name = {t["name"]: t for t in cut["cutlist"]["tubes"]}
    out = []
    for seg, which, tube in robot.tubes():
        name = f"{seg.name}-{which}"
        entry = by_name[name]
        sheet_svg = cut["sheet_svgs"][name]
        out.append({
            "name": name,
            "entry": entry,
            "sheet_svg": _inline_svg(sheet_svg, name),
            "detail_svg": _inline_svg(_crop(sheet_svg, tube.base_length - 0.5, 0.0, 6.0), f"{name}-detail"),
        })
    closeups = figures.slit_closeups([(cut["closeups"][f"{seg.name}-{which}"],
                                       f"{seg.name}-{which}: slits 0 and 1 at the spine edge")
                                      for seg, which, _tube in robot.tubes()])
    return {"tubes": out, "closeups_svg": closeups}


def _job_context(job) -> dict | None:
    """Per tube the cut order and the time of its laser program (docs/job.md)."""
    if not job:
        return None
    return {"machine": job.get("machine"), "rows": job_rows(job)}


def job_rows(summary: dict) -> list[dict]:
    """Plain rows for the report, one per tube: name, order, times (s), cut length (mm), pierces, cost.

    ``summary`` is the dict :func:`catr_fab.pipeline.job_files.write_job` returns (the ``job.json`` content).
    """
    rows = []
    for t in summary.get("tubes", []):
        rows.append({"name": t["name"], "file": t["file"], "mode": t["mode"], "kerf": t["kerf"],
                     "order": t["order_text"], "pierces": t["pierces"], "cut_length": t["cut_length"],
                     "laser_on_seconds": t["laser_on_seconds"], "rapid_seconds": t["seconds"]["rapid"],
                     "total_seconds": t["total_seconds"], "cost": t["cost"], "currency": t["currency"]})
    return rows


def _tolerance_context(summary) -> dict | None:
    """Yield, lock-angle percentiles, failing rules and the sensitivity ranking of the tolerance sweep."""
    if not summary:
        return None
    from catr_fab.report.sweep_figures import report_section

    data, svg = report_section(summary)
    return {**data, "svg": _inline_svg(svg, "tolerance")}


def _optimise_context(opt: dict | None) -> dict | None:
    if not opt:
        return None
    s = opt.get("summary")
    return {
        "infeasible": opt.get("infeasible"),
        "material": opt.get("material"),
        "front_svg": _inline_svg(opt["front_svg"], "front") if opt.get("front_svg") else None,
        "segments": s["segments"] if s else [],
        "notes": s["notes"] if s else [],
    }


def _verification_context(ver, ws, points) -> dict | None:
    if not ver:
        return None
    out = {"sweeps": ver["sweeps"], "paper_mean_error": ver.get("paper_mean_error", {}),
           "protocol": ver.get("protocol", ""),
           "sweep_svg": figures.sweep_paths([(e["segment"], e["Dp"], e["tips"]) for e in ver["expected"]])}
    if ws:
        out["workspace"] = ws
        out["workspace_svg"] = figures.workspace_projections(points, ws.get("voxel_cm3"))
    return out


def _statics_context(st) -> dict | None:
    """Table IV: the paper's measurements beside the stiffness models' predictions (Eqs. 6–9)."""
    if not st:
        return None
    rows = [{"Dp": r["Dp"], "load_g": r["load_g"], "measured": r["measured"]} for r in st["table_iv"]]
    return {"rows": rows, "columns": st["columns"], "mode": st.get("mode", ""), "note": st.get("note", "")}


def _loads_context(loads) -> dict | None:
    """The rod's compliance over ``D_p`` and Table IV under every set-up (docs/model.md §3.7, §7.2),
    from the ``loads`` stage's results (its compliance figure, ``figure_svg``, drawn there)."""
    if not loads:
        return None
    from catr_fab.report.loads_figures import LOAD_N

    segments = []
    for seg in loads["segments"]:
        rows = seg["rows"]
        pick = rows[:: max(1, (len(rows) - 1) // 4)]
        segments.append({"name": seg["segment"], "section": seg["section"], "rows": [
            {"Dp": r["Dp"], **{held: {"normal": r[held]["inplane"][0][0], "axial": r[held]["inplane"][1][1],
                                      "lateral": r[held]["lateral"], "N": r[held]["N"]}
                               for held in ("position", "force")}} for r in pick]})
    t4 = loads.get("table_iv")
    setups = None
    if t4:
        first = t4["setups"][0]["rows"]
        setups = {"rows": [{"Dp": r["Dp"], "load_g": r["load_g"], "measured": r["measured"]} for r in first],
                  "columns": [{"label": f"{c['setup']}, held in {c['held']}", "description": c["description"],
                               "values": [r["predicted"] for r in c["rows"]],
                               "locks": [bool(r["locks"]) for r in c["rows"]], "rms": c["rms"],
                               "ratio_range": c["ratio_range"], "yields": c["yields"], "trend": c.get("trend")}
                              for c in t4["setups"]]}
        ranked = [c for c in setups["columns"] if c["rms"] is not None]
        setups["best"] = min(ranked, key=lambda c: c["rms"]) if ranked else None
    return {"svg": loads["figure_svg"], "load_g": LOAD_N / 9.80665e-3,
            "segments": segments, "setups": setups, "model": loads["model"]}


def _ik_context(ik: dict | None) -> dict | None:
    if not ik:
        return None
    from catr_fab.validation.paper import IK_SECONDS_PER_TARGET

    worst = max(ik["seconds_warm_median"], ik["seconds_cold_median"]) * 1000.0
    # A decade bound of the measured median, never below 10 ms: the measured ≈ 0.4 ms would have
    # to grow 25× to change the text, so the report's bytes do not follow machine load.
    bound = max(10.0, 10.0 ** math.ceil(math.log10(max(worst, 1e-6))))
    return {**{k: v for k, v in ik.items() if k not in ("targets", "solutions", "backbones", "seconds_warm_median",
                                                       "seconds_cold_median")},
            "time_bound_ms": bound,
            "paper_seconds": IK_SECONDS_PER_TARGET,
            "svg": figures.ik_path(np.asarray(ik["targets"]), list(ik["backbones"]))}


def _mesh_views(pictures) -> str | None:
    """3D pictures of every tube's real mesh (the build's coarse picture meshes)."""
    return figures.tube_views(list(pictures)) if pictures else None


def _mesh_context(insp, views_svg: str | None) -> dict | None:
    if not insp:
        return None

    def rows(tubes):
        return [{"name": name, "watertight": r["watertight"], "genus": r["genus"],
                 "expected_genus": r["analytic"].get("genus"), "triangles": r.get("mesh", {}).get("triangles"),
                 "segments_per_turn": r.get("mesh", {}).get("segments_per_turn"),
                 "rel": r["relative_error"], "passed": r.get("passed")} for name, r in tubes.items()]

    conv = insp.get("convergence")
    return {"rows": rows(insp["tubes"]), "step": insp.get("step"),
            "ship_chord": max((r["mesh"]["chord"] for r in insp["tubes"].values()), default=0.0),
            "passed": insp.get("passed"), "views_svg": views_svg,
            "convergence": None if not conv else {"angular_step": conv["angular_step"], "rows": rows(conv["tubes"]),
                                                  "specimen_slits": conv["specimen_slits"]}}


def _bending_figures(robot: Robot, kin) -> dict | None:
    """θ vs D_p and the assembly straight / pushed / pulled as far as the locks and the stroke allow
    (drawn from the ``kinematics`` stage's data; ``None`` when it did not run)."""
    if not kin:
        return None
    return {"theta_vs_dp": figures.theta_vs_dp(list(kin["theta_curves"])),
            "assembly": figures.bent_assembly(list(kin["assembly"]), len(robot.segments),
                                              radius=robot.segments[0].outer.R_o)}


#: The report's parts: name -> function(result) -> template data.
PARTS = {
    "figures": lambda r: _bending_figures(r.robot, r.kinematics),
    "pattern": lambda r: _pattern_context(r.robot, r.cut),
    "optimise": lambda r: _optimise_context(r.optimise),
    "job": lambda r: _job_context(r.job),
    "tolerance": lambda r: _tolerance_context(r.tolerance),
    "stiffness": lambda r: ({**r.stiffness, "strain_svg": _inline_svg(r.stiffness["strain_map"]["svg"], "strain")}
                            if r.stiffness else None),
    "verification": lambda r: _verification_context(r.verification, r.workspace, r.workspace_points),
    "statics": lambda r: _statics_context(r.statics),
    "loads": lambda r: _loads_context(r.loads),
    "ik": lambda r: _ik_context(r.ik),
    "mesh_views": lambda r: _mesh_views(r.mesh_pictures),
    "mesh": lambda r: _mesh_context(r.inspect, (r.parts or {}).get("mesh_views")),
    "view": lambda r: view_context(r.view, r.robot),
}


def report_parts(result: "BuildResult", names) -> dict:
    """Draw the named :data:`PARTS` now (the build does this while the meshes are built), and
    compile the template, so that the report at the end of the build only renders."""
    parts = {name: PARTS[name](result) for name in names}
    _template()
    return parts


def report_context(result: "BuildResult") -> dict:
    """Everything the template shows, as plain data and SVG strings.

    Parts already drawn (``result.parts``) are reused; the others are drawn here, in order, each
    seeing the parts before it (the mesh table reuses the mesh views).
    """
    from dataclasses import replace

    from catr_fab import __version__

    parts = dict(result.parts or {})
    for name in PARTS:
        if name not in parts:
            parts[name] = PARTS[name](replace(result, parts=parts))
    checks = result.analysis["checks"]
    counts = {lvl: sum(c["level"] == lvl for c in checks) for lvl in LEVELS}
    return {
        "version": __version__,
        "csp": CSP,
        "design": result.robot.name,
        "tubes": _tube_rows(result.robot),
        "segments": result.analysis["segments"],
        "checks": checks,
        "counts": counts,
        "paper": _paper_rows(result.robot, result.analysis, result.paper),
        **parts,
        "deg": _deg,
    }


@functools.lru_cache(maxsize=1)
def _template():
    """The report's jinja2 template, compiled once per process (0.15 s of CPU on its 37 kB)."""
    import jinja2

    template_text = resources.files("catr_fab.report").joinpath("report.html.j2").read_text("utf-8")
    env = jinja2.Environment(autoescape=jinja2.select_autoescape(default=True), undefined=jinja2.StrictUndefined,
                             trim_blocks=True, lstrip_blocks=True)
    env.filters["f"] = lambda x, fmt=".4g": "—" if x is None else format(x, fmt)
    return env.from_string(template_text)


def render_report(result: "BuildResult") -> str:
    """The report of a build as one self-contained HTML string."""
    return _template().render(**report_context(result))
