"""``catr-fab build`` and ``report``: the whole pipeline and the HTML report."""

from __future__ import annotations

import sys
from pathlib import Path

from catr_fab.cli.common import check_chord, design_arg, emit_json, load, output_dir, progress_bar, quiet_run

__all__ = ["register", "cmd_build", "cmd_report"]


def cmd_build(args) -> int:
    from catr_fab.pipeline import FINAL_STAGES, STAGES, run_build

    robot = load(args)
    dest = Path(args.output) if args.output else Path("outputs") / robot.name
    check_chord(args.chord)  # run_build checks dest itself before any work
    with progress_bar(quiet_run(args)) as bar:
        steps, done = len(STAGES) + len(FINAL_STAGES), []

        def progress(name, dt):
            done.append(name)
            bar.update("build", len(done), steps, f"{name} done ({dt:.2f} s)")

        summary = run_build(robot, dest, options={"chord": getattr(args, "chord", None),
                                                  "step": bool(getattr(args, "step", False)),
                                                  "step_axis": getattr(args, "step_axis", "z"),
                                                  "workers": getattr(args, "workers", None),
                                                  "convergence": bool(getattr(args, "convergence", False))},
                            progress=progress if bar is not None else None)
    if args.json:
        emit_json(summary)
    else:
        ran = ", ".join(f"{s['stage']} ({s['seconds']:.2f} s)" for s in summary["stages"])
        sys.stdout.write(f"built {robot.name} into {summary['output']}\nstages run: {ran}\n")
    return 0


def cmd_report(args) -> int:
    """Run the whole pipeline in a scratch folder and keep only ``report.html`` (docs/model.md §8)."""
    import tempfile

    from catr_fab.pipeline import run_build
    from catr_fab.io.atomic import write_bytes

    robot = load(args)
    out = output_dir(Path(args.output) if args.output else Path("outputs") / robot.name, files=("report.html",))
    with tempfile.TemporaryDirectory(prefix="catr-fab-report.") as scratch:
        run_build(robot, Path(scratch) / robot.name)
        data = (Path(scratch) / robot.name / "report.html").read_bytes()
    target = write_bytes(out / "report.html", data)
    sys.stdout.write(f"wrote {target}\n")
    return 0


def _workers(text: str) -> int:
    """``--workers``: a whole number ≥ 1."""
    import argparse

    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number of processes ≥ 1")
    return n


def register(sub) -> None:
    """Add this module's subcommands to the parser."""
    sp = sub.add_parser("build", help="run every stage into outputs/<name>/ with manifest.json")
    design_arg(sp)
    sp.add_argument("-o", "--output", metavar="DIR", help="output folder (default outputs/<name>/)")
    sp.add_argument("--chord", type=float, default=None, metavar="MM",
                    help="shipped meshes: maximum chord error of the facets, mm (default 0.001 = 1 µm, "
                         "fabrication grade; the inspection compares them with the design faceted the same way)")
    sp.add_argument("--step", action="store_true",
                    help="also write the exact STEP solids <segment>-<tube>.step and assembly.step (as `catr-fab step` "
                         "does; checked in inspection.json; adds 60 MB on the paper design; an unchanged tube is read from "
                         "the STEP cache, a new one takes seconds)")
    sp.add_argument("--step-axis", choices=("z", "y"), default="z",
                    help="with --step: the tube axis of the STEP files, z (default) or y (as `catr-fab step --axis`)")
    sp.add_argument("--workers", type=_workers, default=None, metavar="N",
                    help="processes the stages may use (default: one per core); the files are the same for any N")
    sp.add_argument("--convergence", action="store_true",
                    help="solve each tube's FE ladder of three meshes (observed order, Richardson extrapolation, "
                         "shown in the report) instead of its finest mesh alone; about twice the FE time when "
                         "the tubes are not cached (docs/stiffness.md §4)")
    sp.add_argument("--quiet", action="store_true", help="no progress display")
    sp.add_argument("--json", action="store_true", help="print a JSON summary")
    sp.set_defaults(func=cmd_build)

    sp = sub.add_parser("report", help="the self-contained HTML design report")
    design_arg(sp)
    sp.add_argument("-o", "--output", metavar="DIR", help="folder for report.html (default outputs/<name>/)")
    sp.set_defaults(func=cmd_report)
