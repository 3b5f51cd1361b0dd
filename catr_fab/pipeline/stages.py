"""The stages of ``catr-fab build``: each ``stage(ctx) -> list[Path]`` writes its files into
``ctx.out`` and leaves its results in ``ctx.results`` for the stages after it and the report.

Pure of I/O beyond the files each stage names; what each stage reads and writes, the process
layout (:mod:`catr_fab.pipeline.layout`) and the atomic swap are :mod:`catr_fab.pipeline`'s business.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

from catr_fab.design.model import Robot
from catr_fab.io.atomic import write_text
from catr_fab.io.jsonio import dumps

__all__ = ["BuildContext", "json_text", "stage_stiffness", "stage_step", "stage_tolerance", "BUILD_SWEEP_SAMPLES", "stage_job", "specimen", "SPECIMEN_SLITS", "stage_pictures", "PICTURE_CHORD", "stage_analyse", "stage_kinematics", "stage_limits", "elastic_model", "stage_cut", "stage_verification", "stage_optimise", "stage_ik", "stage_report_parts", "stage_report", "stage_mesh", "stage_inspect", "stage_inspection", "OPTIMISE_FALLBACK_MATERIALS", "BUILD_FRONT", "IK_LINE"]

log = logging.getLogger("catr_fab")


@dataclass
class BuildContext:
    robot: Robot
    out: Path  # the temporary folder being filled
    options: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict)


def json_text(data) -> str:
    """The text of a JSON file the build writes (the one strict writer)."""
    return dumps(data)


def stage_analyse(ctx: BuildContext) -> list[Path]:
    from catr_fab.validation.analyse import analyse
    from catr_fab.fabrication.checks import fabrication_checks
    from catr_fab.io.design_toml import dumps_design

    from catr_fab.validation.analyse import table3_residuals

    result = analyse(ctx.robot, extra_checks=fabrication_checks(ctx.robot))
    ctx.results["analyse"] = result
    ctx.results["paper"] = table3_residuals()
    write_text(ctx.out / "analysis.json", json_text(result), durable=False)
    write_text(ctx.out / "design.toml", dumps_design(ctx.robot), durable=False)
    return [ctx.out / "analysis.json", ctx.out / "design.toml"]


def stage_kinematics(ctx: BuildContext) -> list[Path]:
    from catr_fab.kinematics.fk import ACTUATION_COLUMNS, RobotModel

    model = RobotModel.from_design(ctx.robot)
    data = {
        "model": model.to_dict(),
        "conventions": {
            "units": "mm, rad",
            "actuation_columns": list(ACTUATION_COLUMNS[: model.n_inputs]),
            "D_p": "> 0 pushes the inner tube (bends toward the outer tube's spine, Psi = 0); < 0 pulls (Psi = pi)",
            "alpha": "theta_M + Psi, measured in the frame transported without twist (closing R_z(-alpha) kept; docs/model.md §6)",
            "retracted_distal": "while q_d < 0, alpha_d = alpha_p",
            "locks": ("Dp_pull < 0 < Dp_push per segment: beyond a lock the segment stops bending, FK uses D_p "
                      "saturated at the lock and flags the pose locked; IK, workspace and dexterity keep D_p in "
                      "[max(stroke_min, Dp_pull), min(stroke_max, Dp_push)] (docs/model.md §3.4)"),
            "pointing_direction": "third column of the tip rotation (O3Z3)",
        },
        "equations": {
            "bendable_lengths": "Eq. 1: pulled L_o = L, L_i = L - |D_p|; pushed L_i = L, L_o = L - |D_p|",
            "neutral_offset": "Eq. 2 (docs/model.md §2 erratum): d = 4 sin(beta/2) (R_o^3 - R_i^3) / (3 beta (R_o^2 - R_i^2))",
            "bending_angle": "Eq. 3: theta = |D_p| / (d_o + d_i)",
            "backbone_length": "Eq. 4: pushed L_b = L_o + theta d_o; pulled L_b = L_i + theta d_i",
            "tip": "Eq. 5: (L_b/theta) [(1-cos theta) cos alpha, (1-cos theta) sin alpha, sin theta]",
            "chain": "T_z(q) R_z(alpha) T_x(r) R_y(theta) T_x(-r) R_z(-alpha), r = L_b/theta (docs/model.md §6)",
        },
    }
    # kinematics.json itself is written by the final stage ``limits``, with the elastic strokes of
    # the ``stiffness`` stage (another process): this stage feeds the report's early figures.
    ctx.results["kinematics"] = {**_kinematics_figure_data(ctx.robot, model, ctx.results["analyse"]), "file": data}
    return []


def stage_limits(ctx: BuildContext) -> list[Path]:
    """``kinematics.json``: the ``kinematics`` stage's model and conventions with each segment's
    elastic stroke from the ``stiffness`` stage (docs/stiffness.md §7).  A final stage: the two
    run in different processes.  The model's ``limit`` is ``elastic``, as for ``catr-fab fk``.
    Nothing when the ``kinematics`` stage did not run."""
    if ctx.results.get("kinematics") is None:
        return []
    data = dict(ctx.results["kinematics"]["file"])
    model, strokes = elastic_model(ctx.results)
    data["model"] = model.to_dict()
    data["conventions"] = {**data["conventions"], "elastic_stroke": (
        "Dp_elastic = [pull, push] per segment: the D_p at which the FE peak strain of one of its tubes reaches "
        "the material's limit (docs/stiffness.md §7); under limit 'elastic' (fk, ik) D_p is bounded by it as well "
        "as by the locks and the stroke, and a row beyond it is flagged 'yields'")}
    data["elastic_stroke"] = {name: strokes.get(name) for name in (s.name for s in model.segments)}
    path = ctx.out / "kinematics.json"
    write_text(path, json_text(data), durable=False)
    return [path]


def elastic_model(results: dict):
    """``(model, strokes)``: the ``kinematics`` stage's model with each segment's elastic stroke from
    the ``stiffness`` stage (``{segment name: elastic_stroke or None}``), under the limit
    ``elastic`` as for ``catr-fab fk`` (docs/stiffness.md §7)."""
    from catr_fab.kinematics.fk import RobotModel

    segments = (results.get("stiffness") or {}).get("segments") or []
    strokes = {seg["name"]: seg["elastic_stroke"] for seg in segments}
    return RobotModel.from_dict(results["kinematics"]["file"]["model"]).with_elastic(strokes, "elastic"), strokes


def _kinematics_figure_data(robot: Robot, model, analysis) -> dict:
    """What the report's bending figures draw: θ(D_p) per segment (Eq. 3 with the locks, docs/model.md
    §3.4) and the backbone of the robot straight, pushed and pulled as far as it goes (the lock
    or the stroke, whichever comes first, every segment in the plane ``theta_M = 0``)."""
    import numpy as np

    from catr_fab.kinematics.fk import backbone
    from catr_fab.physics.kinetostatics import arc, saturate

    curves = []
    pull, push, straight = [], [], []
    for seg, a in zip(robot.segments, analysis["segments"]):
        lo, hi = seg.stroke
        locks = a["locks"]
        dmax = max(abs(locks["push"]["Dp"]), abs(locks["pull"]["Dp"]), abs(lo), abs(hi))
        dp = np.linspace(-dmax, dmax, 401)
        bounded = saturate(dp, locks["pull"]["Dp"], locks["push"]["Dp"])[0]
        curves.append({"name": seg.name, "stroke": seg.stroke, "Dp": dp,
                       "theta_free": np.sign(dp) * arc(dp, 0.0, a["d_o"], a["d_i"], seg.length).theta,
                       "theta_bounded": np.sign(bounded) * arc(bounded, 0.0, a["d_o"], a["d_i"], seg.length).theta,
                       "in_stroke": (dp >= lo) & (dp <= hi),
                       "theta_push": locks["push"]["theta"], "theta_pull": locks["pull"]["theta"]})
        q = seg.translation[1]
        pull += [q, locks["pull"]["Dp_reachable"], 0.0]
        push += [q, locks["push"]["Dp_reachable"], 0.0]
        straight += [q, 0.0, 0.0]
    states = [("straight", straight), ("pushed to the push limit", push), ("pulled to the pull limit", pull)]
    return {"theta_curves": curves,
            "assembly": [(title, backbone(model, np.array(row))[0]) for title, row in states]}


def stage_cut(ctx: BuildContext) -> list[Path]:
    """Laser files ``<segment>-<tube>.dxf/.svg`` and ``cutlist.json`` (docs/files.md "Laser files").

    Options (all optional): ``cut_mode`` (``outline``), ``kerf`` (mm), ``rotary`` (False),
    ``cut_formats`` (``("dxf", "svg")``).  ``ctx.results["cut"]`` holds the cut-list dict
    (``"cutlist"``), the written file names (``"files"``), each tube's sheet as SVG text
    (``"sheet_svgs"``, keyed ``<segment>-<tube>``) and the data of the report's slit close-up
    (``"closeups"``).
    """
    from catr_fab.io.svg import svg_text
    from catr_fab.pipeline.cut_files import write_cut

    formats = tuple(ctx.options.get("cut_formats") or ("dxf", "svg"))
    files, data, plan = write_cut(
        ctx.robot, ctx.out, formats=formats,
        mode=ctx.options.get("cut_mode") or "outline", kerf=ctx.options.get("kerf"),
        rotary=bool(ctx.options.get("rotary", False)))
    ctx.results["cut"] = {"cutlist": data, "files": [f.name for f in files],
                          # the SVG files just written, read back (not drawn again), or drawn when not asked for
                          "sheet_svgs": {t.sheet.name: (ctx.out / f"{t.sheet.name}.svg").read_text("utf-8")
                                         if "svg" in formats else svg_text(t.sheet) for t in plan.tubes},
                          "closeups": {f"{seg.name}-{which}": _slit_closeup(tube, seg.length)
                                       for seg, which, tube in ctx.robot.tubes()}}
    return files


#: The slits a report close-up shows, and the chord (mm) their arcs are flattened to there.
CLOSEUP_SLITS = (0, 1)
CLOSEUP_CHORD = 1e-4


def _slit_closeup(tube, length: float) -> dict:
    """The real removed regions of a tube's first slits, slit 0's centreline and the wave placement
    (docs/model.md §4), for the report's dimensioned close-up."""
    import numpy as np

    from catr_fab.fabrication.pattern import slit_centreline, slit_region, wave

    return {"wave": wave(tube, length), "centreline": slit_centreline(tube, length, 0),
            "regions": [np.column_stack(slit_region(tube, length, k, chord=CLOSEUP_CHORD).exterior.xy)
                        for k in CLOSEUP_SLITS]}


def stage_job(ctx: BuildContext) -> list[Path]:
    """Rotary tube-laser programs ``<segment>-<tube>.nc`` and ``job.json`` (docs/job.md).

    The default machine profile unless ``ctx.options["machine"]`` names one; the cut mode and kerf
    follow the ``cut`` stage's options.
    """
    from catr_fab.pipeline.job_files import write_job

    files, data = write_job(ctx.robot, ctx.out, machine=ctx.options.get("machine"),
                            mode=ctx.options.get("cut_mode") or "outline", kerf=ctx.options.get("kerf"))
    ctx.results["job"] = data
    return list(files)


#: Samples of the build's tolerance sweep: 1,000 give the yield to ±1 % (one standard error at a
#: 10 % yield) and a 1.4 MB ``sweep.csv`` (the build's output stays near 40 MB); its p01/p99 rest
#: on 10 samples per tail, so ``catr-fab sweep tolerance`` (100,000 in ≈ 5 s) is the one to quote.
BUILD_SWEEP_SAMPLES = 1000


def stage_tolerance(ctx: BuildContext) -> list[Path]:
    """A tolerance Monte-Carlo of the design under the default tolerances into ``tolerance/`` (docs/sweep.md)."""
    import json

    from catr_fab.pipeline.sweep_files import write_sweep

    files, _summary = write_sweep(ctx.robot, ctx.out / "tolerance", samples=BUILD_SWEEP_SAMPLES, seed=0, svg=False)
    ctx.results["tolerance"] = json.loads((ctx.out / "tolerance" / "sweep.json").read_text("utf-8"))
    return list(files)


def stage_drawing(ctx: BuildContext) -> list[Path]:
    """A dimensioned shop drawing ``<segment>-<tube>.pdf`` per tube (docs/drawing.md), with the
    cut stage's mode and kerf and the default tolerances."""
    from catr_fab.pipeline.drawing_files import write_drawings

    files = write_drawings(ctx.robot, ctx.out, mode=ctx.options.get("cut_mode") or "outline",
                           kerf=ctx.options.get("kerf"), durable=False)
    return files


def stage_step(ctx: BuildContext) -> list[Path]:
    """Exact STEP solids ``<segment>-<tube>.step`` and ``assembly.step`` (docs/step.md), when asked.

    Opt-in (``ctx.options["step"]``, ``catr-fab build --step``): on the paper design the files
    are 54 MB, which would put the default build over its 40 MB.  ``catr-fab step`` writes the
    same files.  The checks (valid, one solid, volume against the closed form, through-holes,
    bounding box) go into ``inspection.json``.  A tube whose solid did not change is read from the
    STEP cache (:mod:`catr_fab.io.step_cache`) with the checks made when it was first written.
    """
    if not ctx.options.get("step"):
        ctx.results["step"] = None
        return []
    from catr_fab.pipeline.step_files import write_step

    files, data = write_step(ctx.robot, ctx.out, check=True, assembly=True, cache=ctx.options.get("step_cache", True),
                             workers=int(ctx.options.get("mesh_workers", 2)), durable=False,
                             axis=ctx.options.get("step_axis") or "z")
    for tube in data["tubes"]:
        # Timings and whether the tube came from the STEP cache stay out of the files (same
        # design, same bytes); a cached tube's checks are those of the same bytes.
        tube.pop("seconds", None)
        tube.pop("cached", None)
    ctx.results["step"] = data
    return list(files)


def _without_seconds(data):
    """``data`` with every ``seconds`` entry dropped (timings stay out of the files)."""
    if isinstance(data, dict):
        return {k: _without_seconds(v) for k, v in data.items() if k != "seconds"}
    if isinstance(data, list):
        return [_without_seconds(v) for v in data]
    return data


def stage_stiffness(ctx: BuildContext) -> list[Path]:
    """``stiffness.json``: finite-element stiffness and strain of every tube (docs/stiffness.md).

    Solved once per tube and cached by what its cell depends on (``ctx.options["stiffness_cache"]``,
    else ``$CATR_FAB_CACHE/stiffness``, else the user cache folder): a rebuild of an unchanged design reads
    the cache (≈ 0.5 s with the report's data); the first build of a design solves each tube's
    finest mesh, the tubes side by side (``ctx.options["workers"]``, else one process per core), or
    with ``ctx.options["convergence"]`` the ladder of three meshes (docs/stiffness.md §4).
    """
    from catr_fab.pipeline.fe_runs import stiffness_report

    report = stiffness_report(ctx.robot, ctx.options.get("stiffness_level", "default"),
                              ctx.options.get("stiffness_cache"), meshes=3 if ctx.options.get("convergence") else 1,
                              workers=ctx.options.get("workers") if ctx.options.get("parallel", True) else 1)
    data = _without_seconds({k: report[k] for k in ("method", "tubes", "segments")})
    ctx.results["stiffness"] = _without_seconds(report)
    path = ctx.out / "stiffness.json"
    write_text(path, json_text(data))
    return [path]


#: Why the build's expected bench sweep and workspace are bounded by the locks, not the elastic
#: stroke (docs/stiffness.md §7).
LOCK_LIMIT_NOTE = ("D_p bounded by the stroke and the locks (catr-fab fk/ik --limit lock): these are the paper's "
                   "experiments, which drove the tubes past the elastic stroke; the elastic stroke of each segment, "
                   "beyond which a tube yields, is in kinematics.json (elastic_stroke)")


def stage_verification(ctx: BuildContext) -> list[Path]:
    """Expected push/pull sweeps per segment, workspace and Table IV numbers (docs/model.md §7).

    Writes ``sweep-<segment>.csv`` (docs/model.md §7 bench protocol, format in
    :mod:`catr_fab.validation.bench`); the final stage ``verification-file``
    (:func:`catr_fab.pipeline.bench.stage_verification_file`) writes ``verification.json`` from
    these results and the ``loads`` stage's Table IV set-ups.  ``ctx.results["verification"]``
    holds the sweep summary, ``ctx.results["workspace"]`` a quick voxel volume (50k seeded
    samples; the converged two-method study is in benchmarks/README.md) and
    ``ctx.results["statics"]`` Table IV beside the force-held model with the calibrated ``EI``.
    """
    from catr_fab.io.csvio import write_rows
    from catr_fab.kinematics.fk import RobotModel
    from catr_fab.validation.table_iv import TABLE_IV_EI_FIT, table_iv_fast, table_iv_models
    from catr_fab.validation.bench import PAPER_MEAN_ERROR, expected_rows, expected_sweep
    from catr_fab.kinematics.workspace import sample_tips
    from catr_fab.validation.workspace import paper_workspace_volumes

    model = RobotModel.from_design(ctx.robot)
    files = []
    sweeps = []
    expected = []
    for j, seg in enumerate(model.segments):
        _A, D, tips = expected_sweep(model, j)
        expected.append({"segment": seg.name, "Dp": D, "tips": tips})
        header, rows = expected_rows(model, [j])
        path = ctx.out / f"sweep-{seg.name}.csv"
        write_text(path, write_rows(header, rows))
        files.append(path)
        peak_push = max(rows, key=lambda r: r[1])
        peak_pull = min(rows, key=lambda r: r[1])
        sweeps.append({"segment": seg.name, "file": path.name, "rows": len(rows),
                       "tip_at_Dp_max": peak_push[2:5], "tip_at_Dp_min": peak_pull[2:5],
                       "frame": "segment base frame"})
    ctx.results["verification"] = {"sweeps": sweeps, "paper_mean_error": PAPER_MEAN_ERROR, "expected": expected,
                                   "protocol": "D_p 0 -> 2 -> -2 -> 0 mm in 0.1 mm steps, each segment alone",
                                   "limit": "lock", "limit_note": LOCK_LIMIT_NOTE}
    P, _ = sample_tips(model, 50_000, seed=0)
    # lock-bounded (what the robot reaches) beside the paper's 170°/160° angle-limited volume
    both = paper_workspace_volumes(model, points=P, hull=False)  # hull's scipy.spatial import alone costs ~0.5 s
    ws = both["lock_bounded"]
    ws.update(paper_cm3=both["paper_cm3"], q_p="as designed (paper: inactive)", angle_limited=both["angle_limited"],
              limit="lock", limit_note=LOCK_LIMIT_NOTE,
              note="quick voxel estimate (50k samples); converged hull/voxel study in benchmarks/README.md")
    ctx.results["workspace"] = ws
    ctx.results["workspace_points"] = P  # the report draws these; not written to any file
    statics = None
    from catr_fab.pipeline.bench import is_bench_segment

    # Table IV was measured on the paper's proximal segment only: compare when this design's
    # proximal segment is that one.
    if is_bench_segment(ctx.robot.segments[0]):
        rows = table_iv_fast(ctx.robot.segments[0], TABLE_IV_EI_FIT, mode="force")
        statics = {"table_iv": rows, "EI_fit": TABLE_IV_EI_FIT, "mode": "force-held F_A, elastica",
                   "columns": table_iv_models(ctx.robot.segments[0], TABLE_IV_EI_FIT),
                   "note": ("Table IV is the paper's bench data for its proximal segment; EI calibrated "
                            "to it (the spine-only I_bend model predicts 20-40 mm: see benchmarks/README.md)")}
    ctx.results["statics"] = statics
    return files


#: Materials tried, in order, when the design's own material admits no physical design
#: (docs/model.md §5.6): the report then shows what the front would be, plainly labelled as such.
OPTIMISE_FALLBACK_MATERIALS = ("SS304-spring", "NiTi")
#: The build's front resolution: 8–20 stage-2 solves per front (≥ 20 designs per pair, ≈ 0.3 s
#: for both pairs); ``catr-fab optimise`` traces the full 25–120.
BUILD_FRONT = {"min_points": 8, "max_points": 20}


def stage_optimise(ctx: BuildContext) -> list[Path]:
    """The slit optimiser's front for the design's tubes, into ``optimise/`` (docs/files.md "Optimiser").

    The build evaluates, it does not replace the design: the physical formulation (docs/model.md §5) is
    traced for the design's own materials; when they admit no design (SS304-annealed does not,
    inside Table I), the reason is recorded and the front is traced with the first feasible
    material of :data:`OPTIMISE_FALLBACK_MATERIALS`, labelled as such.  ``ctx.results["optimise"]``
    holds the summary, the infeasibility reason (or ``None``) and the material used.
    """
    from catr_fab.errors import InputError
    from catr_fab.pipeline.optimise_files import write_optimise_outputs
    from catr_fab.validation.optimise import optimise_checked

    infeasible = None
    material = None
    try:
        result = optimise_checked(ctx.robot, "physical", relaxation=False, **BUILD_FRONT)
    except InputError as exc:
        infeasible = str(exc)
        result = None
        for material in OPTIMISE_FALLBACK_MATERIALS:
            try:
                result = optimise_checked(ctx.robot, "physical", material=material, relaxation=False, **BUILD_FRONT)
                break
            except InputError:
                continue
    if result is None:
        ctx.results["optimise"] = {"infeasible": infeasible, "material": None, "summary": None, "result": None}
        return []
    from catr_fab.report.pareto import front_files

    files, summary = write_optimise_outputs(result, ctx.out / "optimise", front_files(result, png=False))
    ctx.results["optimise"] = {"infeasible": infeasible, "material": material, "summary": summary,
                               "front_svg": (ctx.out / "optimise" / "front.svg").read_text("utf-8")}
    return files


#: Six position targets on a line across the workspace (paper Fig. 10 prints none; docs/model.md §7.3).
IK_LINE = ((25.0, -15.0, 40.0), (25.0, 15.0, 40.0))


def stage_ik(ctx: BuildContext) -> list[Path]:
    """``ik.json``: the six-point line path solved by the fast IK, warm and cold (docs/model.md §7.3).

    Seconds are measured here and kept out of every file (deterministic outputs); they reach the
    report through ``ctx.results["ik"]`` only.
    """
    import numpy as np

    from catr_fab.kinematics.ik import FastIK, line_path
    from catr_fab.kinematics.fk import RobotModel, backbone

    model = RobotModel.from_design(ctx.robot)
    solver = FastIK(model)
    targets = line_path(IK_LINE[0], IK_LINE[1], 6)
    warm = solver.solve(targets, path=True)
    cold = solver.solve(targets, path=False)
    # docs/model.md §8 ``ik`` shape; per-target ``seconds`` are left out so the file's bytes are stable.
    data = {
        "design": ctx.robot.name,
        "method": "fast",
        "path": True,
        "targets": targets.tolist(),
        "solutions": warm.rows(),
    }
    for row in data["solutions"]:
        row.pop("seconds", None)
    ctx.results["ik"] = {
        "targets": targets, "solutions": warm.A, "backbones": [backbone(model, A)[0] for A in warm.A],
        "position_error_max": float(np.max(warm.position_error)),
        "reachable": bool(np.all(warm.reachable)),
        "seconds_warm_median": float(np.median(warm.seconds)),
        "seconds_cold_median": float(np.median(cold.seconds)),
    }
    path = ctx.out / "ik.json"
    write_text(path, json_text(data))
    return [path]


#: Report parts drawn at the end, from stages that may run elsewhere (cheap; not the tolerance figure).
LATE_PARTS = ("mesh", "optimise", "job", "stiffness", "view", "loads")


def stage_report_parts(ctx: BuildContext) -> list[Path]:
    """The report's figures that do not need the meshes, drawn while the meshes are built."""
    from catr_fab.report.result import BuildResult
    from catr_fab.report.render import PARTS, report_parts

    ctx.results["report_parts"] = report_parts(BuildResult.from_results(ctx.robot, ctx.results),
                                               [n for n in PARTS if n not in LATE_PARTS])
    return []


#: Chord (mm) of the coarse meshes drawn in the report: a picture, not a measurement.
PICTURE_CHORD = 2e-3


def stage_pictures(ctx: BuildContext) -> list[Path]:
    """Coarse meshes of every tube near its pattern start, for the report's pictures (no file)."""
    import numpy as np

    from catr_fab.mesh.build import tube_mesh

    pictures = []
    for seg, which, _t in ctx.robot.tubes():
        m = tube_mesh(seg, which, chord=PICTURE_CHORD, validate=False)
        z = m.vertices[m.faces][:, :, 2]
        keep = np.all((z > m.pattern_start - 0.8) & (z < m.pattern_start + 2.5), axis=1)
        pictures.append((f"{seg.name}-{which}", m.vertices, m.faces[keep]))
    ctx.results["mesh_pictures"] = tuple(pictures)
    return []


def stage_report(ctx: BuildContext) -> list[Path]:
    from catr_fab.report.render import render_report

    from catr_fab.report.result import BuildResult

    html = render_report(BuildResult.from_results(ctx.robot, ctx.results))
    write_text(ctx.out / "report.html", html, durable=False)
    return [ctx.out / "report.html"]


def stage_mesh(ctx: BuildContext) -> list[Path]:
    """Meshes ``<segment>-<tube>.<fmt>`` and ``assembly.glb`` (docs/files.md "Meshes"; docs/model.md §8).

    Options: ``chord`` (mm; default ``None``: the angular step
    :data:`catr_fab.mesh.build.DEFAULT_ANGULAR_STEP` on every tube), ``mesh_formats`` (default
    ``("stl", "3mf", "glb")``).  Two threads mesh and write the tubes; the files are written
    plainly (not fsynced one by one): the whole folder is swapped into place when complete.
    ``ctx.results["mesh"]`` holds the summary (with seconds) and the
    :class:`~catr_fab.mesh.build.TubeMesh` objects (``"meshes"``) for inspection.
    """
    from catr_fab.io.meshfiles import FORMATS
    from catr_fab.pipeline.mesh_files import write_robot_meshes

    files, meshes, summary = write_robot_meshes(
        ctx.robot, ctx.out, formats=tuple(ctx.options.get("mesh_formats") or FORMATS),
        chord=ctx.options.get("chord"), workers=int(ctx.options.get("mesh_workers", 2)), durable=False)
    ctx.results["mesh"] = {"summary": summary, "meshes": meshes}
    return files


#: Slit cells in the inspection's specimen of a tube (odd: the middle slit is one of them).
SPECIMEN_SLITS = 7


def specimen(segment, which: str):
    """The segment cut short to at most :data:`SPECIMEN_SLITS` of tube ``which``'s slit cells.

    That tube keeps its slits, pitch, radii and lands; only ``N`` and the patterned length become
    ``N' = min(N, SPECIMEN_SLITS)`` and ``N' (d_s + d_g)``, so every cell is one of the tube's own.
    The other tube of the segment is left as it is (only ``which`` is inspected).
    """
    import dataclasses

    t = segment.tube(which)
    k = min(t.slits.N, SPECIMEN_SLITS)
    if k == t.slits.N:
        return segment
    short = dataclasses.replace(t, slits=dataclasses.replace(t.slits, N=k))
    return dataclasses.replace(segment, length=k * t.slits.pitch, **{which: short})


def stage_inspect(ctx: BuildContext) -> list[Path]:
    """Every shipped tube mesh against the design faceted as it is (docs/model.md §4.5), and a
    specimen of each tube at a 1° angular step against the smooth integrals (§2), for
    ``inspection.json`` (written by :func:`stage_inspection`).

    ``tubes``: the arrays the mesh files were written from (the 3MF holds them exactly; STL and
    GLB round them to float32, which moves every error by < 1e-6, tests/test_inspect_facets.py),
    with the builder's topology reused and the first, middle and last slits' through-slit
    sections; a right mesh matches to rounding.  ``convergence``: the same check against §2 on
    an in-memory specimen (the tube with at most :data:`SPECIMEN_SLITS` of its identical slit
    cells, so it costs the same for 60 slits or 600) at the 1° step, where faceting is below the
    2e-4 bar.  Two threads, one tube each.  Timings stay out of the file so that the same design
    gives the same bytes.
    """
    from concurrent.futures import ThreadPoolExecutor

    from catr_fab.mesh.build import DEFAULT_ANGULAR_STEP
    from catr_fab.mesh.inspection import inspect_mesh, inspect_tube, tube_reference

    meshes = ctx.results["mesh"]["meshes"]
    names = [(f"{seg.name}-{which}", seg, which) for seg, which, _tube in ctx.robot.tubes()]

    def shipped(t):
        name, seg, which = t
        m = meshes[name]
        res = inspect_mesh(m.vertices, m.faces, tube_reference(seg, which), slits="ends",
                           topology_result=m.info.get("topology"))
        res["mesh"] = {"triangles": m.n_triangles, "vertices": int(len(m.vertices)),
                       "segments_per_turn": m.segments_per_turn, "chord": m.chord,
                       "angular_step": m.info["angular_step_max"]}
        return res

    with ThreadPoolExecutor(int(ctx.options.get("mesh_workers", 2))) as pool:
        tubes = dict(zip((n for n, _, _ in names), pool.map(shipped, names)))
        fine = list(pool.map(lambda t: inspect_tube(specimen(t[1], t[2]), t[2], None, slits="middle",
                                                    against="smooth"), names))
    convergence = {
        "against": "smooth", "angular_step": DEFAULT_ANGULAR_STEP,
        "measured_on": (f"an in-memory mesh at a 1° angular step of each tube's specimen: the same tube with at most "
                        f"{SPECIMEN_SLITS} of its identical slit cells, base and tip lands included"),
        "specimen_slits": {name: min(seg.tube(which).slits.N, SPECIMEN_SLITS) for name, seg, which in names},
        "passed": all(r["passed"] for r in fine),
        "tubes": {name: r for (name, _, _), r in zip(names, fine)},
    }
    data = {"design": ctx.robot.name, "units": "mm",
            "measured_on": ("the shipped meshes (the arrays their files were written from), against the design "
                            "faceted at each mesh's own corner angles"),
            "passed": all(t["passed"] for t in tubes.values()) and convergence["passed"],
            "tubes": tubes, "convergence": convergence}
    ctx.results["inspect"] = data
    return []


def stage_inspection(ctx: BuildContext) -> list[Path]:
    """``inspection.json``: the ``inspect`` stage's mesh checks with the STEP solids' checks
    (``step`` stage, when it ran).  A final stage: the two run in different processes.  Nothing
    when the ``inspect`` stage did not run."""

    if ctx.results.get("inspect") is None:
        return []
    data = dict(ctx.results["inspect"])
    step = ctx.results.get("step")
    if step:
        data["step"] = step["tubes"]
        data["passed"] = data["passed"] and all(t["passed"] for t in step["tubes"])
    ctx.results["inspect"] = data
    path = ctx.out / "inspection.json"
    write_text(path, json_text(data))
    return [path]
