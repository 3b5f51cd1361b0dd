"""The ``catr-fab`` command line (SPEC §8): argument parsing, exit codes, progress; nothing else.

``main(argv) -> int`` alone turns exceptions into exit codes: 0 ok; 2 bad input (design,
arguments, unreadable file) with one line on stderr naming the field, value and rule; 1 an
unexpected failure.  Heavy imports happen inside the subcommands so ``--help`` and
``--version`` stay instant.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

__all__ = ["main"]


class _ArgumentError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of exiting, so ``main`` owns the exit code and the message."""

    def error(self, message):  # noqa: D401 - argparse API
        raise _ArgumentError(f"{self.prog}: {message}")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("catr_fab")
    except PackageNotFoundError:
        return "0.0.0+unknown"


def _load(args):
    from .io.design_toml import load_design

    return load_design(getattr(args, "design", None))


def _emit_json(data) -> None:
    sys.stdout.write(json.dumps(data, indent=2, ensure_ascii=False) + "\n")


# ------------------------------------------------------------------------------ analyse


def _cmd_analyse(args) -> int:
    from .analysis import analyse

    robot = _load(args)
    result = analyse(robot)
    if args.json:
        _emit_json(result)
        return 0
    from rich.console import Console
    from rich.table import Table

    con = Console()
    con.print(f"[bold]{result['design']}[/bold]  (mm, rad; degrees in brackets)")
    for seg in result["segments"]:
        t = Table(title=f"segment {seg['name']}: spine sections (SPEC §2)")
        for col in ("tube", "area mm²", "d mm (Eq. 2)", "I_lateral mm⁴", "I_bend mm⁴", "I_annulus mm⁴"):
            t.add_column(col, justify="right")
        for which, s in seg["tubes"].items():
            t.add_row(which, f"{s['area']:.5f}", f"{s['neutral_offset']:.5f}", f"{s['I_lateral']:.4e}",
                      f"{s['I_bend']:.4e}", f"{s['I_annulus']:.4e}")
        con.print(t)
        con.print(
            f"  θ_up {seg['theta_up']:.4f} rad ({math.degrees(seg['theta_up']):.1f}°) needs D_p "
            f"{seg['Dp_for_theta_up']:+.3f} mm;  θ_down {seg['theta_down']:.4f} rad "
            f"({math.degrees(seg['theta_down']):.1f}°) needs {seg['Dp_for_theta_down']:+.3f} mm;  "
            f"stroke-limited {math.degrees(seg['theta_stroke_limited']):.1f}°"
        )
    ct = Table(title="checks")
    ct.add_column("level")
    ct.add_column("id")
    ct.add_column("message", overflow="fold")
    style = {"error": "red", "warning": "yellow", "info": "dim"}
    for c in result["checks"]:
        ct.add_row(f"[{style[c['level']]}]{c['level']}[/]", c["id"], c["message"])
    con.print(ct)
    return 0


# ----------------------------------------------------------------------------------- fk


def _cmd_fk(args) -> int:
    from .io.csvio import read_columns
    from .kinematics import RobotModel, forward

    robot = _load(args)
    model = RobotModel.from_design(robot)
    cols = read_columns(args.inputs, model.columns)
    import numpy as np

    A = np.column_stack([cols[c] for c in model.columns])
    poses = forward(model, A)
    rows = [
        {"x": float(p[0]), "y": float(p[1]), "z": float(p[2]),
         "nx": float(n[0]), "ny": float(n[1]), "nz": float(n[2])}
        for p, n in zip(poses.positions, poses.directions)
    ]
    if args.json:
        _emit_json({"design": robot.name, "poses": rows})
    else:
        sys.stdout.write("x,y,z,nx,ny,nz\n")
        for r in rows:
            sys.stdout.write(",".join(f"{r[k]:.6f}" for k in ("x", "y", "z", "nx", "ny", "nz")) + "\n")
    return 0


# -------------------------------------------------------------------------------- build


def _cmd_build(args) -> int:
    from .build import FINAL_STAGES, STAGES, run_build

    robot = _load(args)
    dest = Path(args.output) if args.output else Path("outputs") / robot.name
    quiet = args.quiet or args.json or not sys.stderr.isatty()
    progress = None
    live = None
    if not quiet:
        from rich.progress import Progress

        live = Progress(transient=True)
        live.start()
        task = live.add_task(f"building {robot.name}", total=len(STAGES) + len(FINAL_STAGES))

        def progress(name, dt):
            live.update(task, advance=1, description=f"{name} done ({dt:.2f} s)")

    try:
        summary = run_build(robot, dest, options={"chord": getattr(args, "chord", None)}, progress=progress)
    finally:
        if live is not None:
            live.stop()
    if args.json:
        _emit_json(summary)
    else:
        ran = ", ".join(f"{s['stage']} ({s['seconds']:.2f} s)" for s in summary["stages"])
        sys.stdout.write(f"built {robot.name} into {summary['output']}\nstages run: {ran}\n")
    return 0


# ------------------------------------------------------------------------------- report


def _cmd_report(args) -> int:
    """Run the whole pipeline in a scratch folder and keep only ``report.html`` (SPEC §8)."""
    import shutil
    import tempfile

    from .build import run_build
    from .io.atomic import write_bytes

    robot = _load(args)
    out = Path(args.output) if args.output else Path("outputs") / robot.name
    with tempfile.TemporaryDirectory(prefix="catr-fab-report.") as scratch:
        run_build(robot, Path(scratch) / robot.name)
        data = (Path(scratch) / robot.name / "report.html").read_bytes()
        shutil.rmtree(Path(scratch) / robot.name, ignore_errors=True)
    target = write_bytes(out / "report.html", data)
    sys.stdout.write(f"wrote {target}\n")
    return 0


# ------------------------------------------------------------------------------- parser


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="catr-fab", description=(
        "Turn a coaxial antagonistic tubular robot (CATR) design into laser-cut files, meshes and "
        "verified kinematics. Units: mm and rad. DESIGN defaults to the embedded paper design."))
    p.add_argument("--version", action="version", version=f"catr-fab {_version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    def design_arg(sp):
        sp.add_argument("design", nargs="?", metavar="DESIGN",
                        help="design TOML file (default: the embedded paper-dual-segment design)")

    sp = sub.add_parser("build", help="run every stage into outputs/<name>/ with manifest.json")
    design_arg(sp)
    sp.add_argument("-o", "--output", metavar="DIR", help="output folder (default outputs/<name>/)")
    sp.add_argument("--quiet", action="store_true", help="no progress display")
    sp.add_argument("--json", action="store_true", help="print a JSON summary")
    sp.set_defaults(func=_cmd_build)

    sp = sub.add_parser("analyse", help="spine sections, maximum angles and design checks")
    design_arg(sp)
    sp.add_argument("--json", action="store_true", help="JSON with the SPEC §8 keys")
    sp.set_defaults(func=_cmd_analyse)

    sp = sub.add_parser("fk", help="forward kinematics of actuation rows")
    design_arg(sp)
    sp.add_argument("--inputs", required=True, metavar="CSV",
                    help="CSV with columns q_p,Dp_p,thetaM_p[,q_d,Dp_d,thetaM_d] (mm, rad)")
    sp.add_argument("--json", action="store_true", help="JSON {poses: [{x,y,z,nx,ny,nz}]}")
    sp.set_defaults(func=_cmd_fk)

    sp = sub.add_parser("report", help="the self-contained HTML design report")
    design_arg(sp)
    sp.add_argument("-o", "--output", metavar="DIR", help="folder for report.html (default outputs/<name>/)")
    sp.set_defaults(func=_cmd_report)

    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``catr-fab``; returns the exit status."""
    from .errors import CatrFabError, InputError

    try:
        args = _parser().parse_args(argv)
    except _ArgumentError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help / --version
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        _parser().print_help(sys.stderr)
        return 2
    try:
        return args.func(args)
    except InputError as exc:
        print(f"catr-fab {args.command}: {exc}", file=sys.stderr)
        return 2
    except CatrFabError as exc:
        print(f"catr-fab {args.command}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("catr-fab: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # noqa: BLE001 - the one place that turns surprises into exit 1
        print(f"catr-fab {args.command}: unexpected failure: {type(exc).__name__}: {exc} "
              "(please report this with the design file)", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
