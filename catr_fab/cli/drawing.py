"""``catr-fab drawing``: a dimensioned shop drawing per tube, ``<segment>-<tube>.pdf`` (docs/drawing.md)."""

from __future__ import annotations

import sys

from catr_fab.cli.common import design_arg, emit_json, load, output_dir

__all__ = ["register", "cmd_drawing"]


def cmd_drawing(args) -> int:
    """Write one A3 PDF drawing per tube into the output folder."""
    from catr_fab.errors import InputError
    from catr_fab.io.sweep_toml import load_tolerances
    from catr_fab.pipeline.drawing_files import revision, write_drawings

    robot = load(args)
    if isinstance(args.quantity, bool) or args.quantity < 1:
        raise InputError(f"--quantity = {args.quantity}: must be a whole number of parts, at least 1")
    tolerance = load_tolerances(args.tolerances)
    names = [f"{seg.name}-{which}.pdf" for seg, which, _ in robot.tubes()]
    out = output_dir(args.output, files=tuple(names))
    files = write_drawings(robot, out, tolerance, args.quantity, args.mode, args.kerf)
    if args.json:
        emit_json({"design": robot.name, "revision": revision(robot), "quantity": args.quantity,
                   "files": [f.name for f in files]})
        return 0
    sys.stdout.write(f"drawings of {robot.name} (revision {revision(robot)}): "
                     f"{', '.join(f.name for f in files)} into {out}\n")
    return 0


def register(sub) -> None:
    """Add this module's subcommands to the parser."""
    sp = sub.add_parser("drawing", help="dimensioned A3 shop drawing per tube: <segment>-<tube>.pdf")
    design_arg(sp)
    sp.add_argument("-o", "--output", required=True, metavar="DIR", help="folder for the PDF files")
    sp.add_argument("--tolerances", metavar="TOL.toml",
                    help="tolerance file for the general tolerances (default: the documented defaults, docs/sweep.md)")
    sp.add_argument("--quantity", type=int, default=1, metavar="N", help="parts of each tube to order (default 1)")
    sp.add_argument("--mode", choices=("outline", "centreline"), default="outline",
                    help="the cut files' mode the notes describe (default outline)")
    sp.add_argument("--kerf", type=float, metavar="MM",
                    help="the kerf the cut files compensate, as given to `catr-fab cut` (default: none)")
    sp.add_argument("--json", action="store_true", help="print the written files as JSON")
    sp.set_defaults(func=cmd_drawing)
