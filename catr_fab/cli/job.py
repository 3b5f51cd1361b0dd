"""``catr-fab job``: a rotary tube-laser program per tube and ``job.json`` (docs/job.md)."""

from __future__ import annotations

import math
import sys

from catr_fab.cli.common import design_arg, emit_json, load, output_dir

__all__ = ["register", "cmd_job"]


def cmd_job(args) -> int:
    from catr_fab.errors import InputError
    from catr_fab.pipeline.job_files import write_job
    from catr_fab.io.machine_toml import load_machine

    if args.kerf is not None and not (args.kerf >= 0 and math.isfinite(args.kerf)):
        raise InputError(f"--kerf = {args.kerf!r} mm: must be a non-negative finite width")
    machine = load_machine(args.machine)
    robot = load(args)
    out = output_dir(args.output)
    files, data = write_job(robot, out, machine=machine, mode=args.mode, kerf=args.kerf)
    if args.json:
        emit_json({"design": robot.name, "machine": machine.name, "files": [str(f) for f in files],
                   "tubes": [{k: t[k] for k in ("name", "file", "mode", "kerf", "pierces", "cut_length",
                                                 "laser_on_seconds", "total_seconds", "cost", "currency")}
                             for t in data["tubes"]]})
    else:
        for t in data["tubes"]:
            sys.stdout.write(f"{t['file']}: {t['pierces']} pierces, {t['cut_length']:.1f} mm laser-on, "
                             f"{t['total_seconds']:.1f} s ({t['order_text']})\n")
        sys.stdout.write(f"wrote {len(files)} files into {out} for machine {machine.name} (see job.json)\n")
    return 0


def register(sub) -> None:
    """Add this module's subcommand to the parser."""
    sp = sub.add_parser("job", help="rotary tube-laser G-code <segment>-<tube>.nc per tube and job.json")
    design_arg(sp)
    sp.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    sp.add_argument("--machine", metavar="PROFILE.toml", default=None,
                    help="machine profile (default: the built-in linuxcnc-fibre profile: X axial, A rotary, "
                         "G94, M3/M5)")
    sp.add_argument("--mode", choices=("outline", "centreline"), default="outline",
                    help="outline: slit contours offset by kerf/2 into the removed region (default); "
                         "centreline: each centreline once, for a beam whose kerf equals d_s")
    sp.add_argument("--kerf", type=float, default=None, metavar="MM",
                    help="beam kerf (mm; default: the profile's kerf in outline mode, d_s in centreline mode)")
    sp.add_argument("--json", action="store_true", help="print a JSON summary")
    sp.set_defaults(func=cmd_job)
