"""``catr-fab cut``: the laser files and the cut list."""

from __future__ import annotations

import math
import sys

from catr_fab.cli.common import design_arg, emit_json, load, output_dir, parse_formats

__all__ = ["register", "cmd_cut"]


def cmd_cut(args) -> int:
    from catr_fab.fabrication.plan import FORMATS
    from catr_fab.pipeline.cut_files import write_cut

    robot = load(args)
    formats = parse_formats(args.format, FORMATS)
    if args.kerf is not None and not (args.kerf >= 0 and math.isfinite(args.kerf)):
        from catr_fab.errors import InputError

        raise InputError(f"--kerf = {args.kerf!r} mm: must be a non-negative finite width")
    files, data, _plan = write_cut(robot, output_dir(args.output), formats=formats, mode=args.mode,
                                   kerf=args.kerf, rotary=args.rotary)
    if args.json:
        emit_json({"design": robot.name, "files": [str(f) for f in files],
                    "errors": data["errors"], "warnings": data["warnings"]})
    else:
        sys.stdout.write(f"wrote {len(files)} files into {args.output} "
                         f"({data['errors']} fabrication errors, {data['warnings']} warnings; see cutlist.json)\n")
    return 0


def register(sub) -> None:
    """Add this module's subcommands to the parser."""
    sp = sub.add_parser("cut", help="unrolled laser-cut files <segment>-<tube>.dxf/.svg and cutlist.json")
    design_arg(sp)
    sp.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    sp.add_argument("--format", default="dxf,svg", metavar="LIST", help="comma-separated: dxf,svg (default both)")
    sp.add_argument("--mode", choices=("outline", "centreline"), default="outline",
                    help="outline: closed slit contours (default); centreline: open centrelines for one pass "
                         "whose kerf equals d_s")
    sp.add_argument("--kerf", type=float, default=None, metavar="MM",
                    help="beam kerf (mm): outline mode offsets contours inward by kerf/2 (default 0, no "
                         "compensation); centreline mode checks it equals d_s (default d_s)")
    sp.add_argument("--rotary", action="store_true",
                    help="write Y as rotary-axis degrees A = 360 Y/(pi OD) (arcs flattened)")
    sp.add_argument("--json", action="store_true", help="print a JSON summary")
    sp.set_defaults(func=cmd_cut)
