"""``catr-fab mesh`` and ``inspect``: tube meshes and their checks."""

from __future__ import annotations

import sys
from pathlib import Path

from catr_fab.cli.common import check_chord, design_arg, emit_json, load, output_dir, parse_formats

__all__ = ["register", "cmd_mesh", "cmd_inspect"]


def cmd_mesh(args) -> int:
    from catr_fab.io.meshfiles import FORMATS
    from catr_fab.pipeline.mesh_files import write_robot_meshes

    robot = load(args)
    formats = parse_formats(args.format, FORMATS)
    check_chord(args.chord)
    files, _meshes, summary = write_robot_meshes(robot, output_dir(args.output), formats=formats, chord=args.chord)
    if args.json:
        emit_json({"design": robot.name, "files": [str(f) for f in files], **summary})
    else:
        tri = sum(t["triangles"] for t in summary["tubes"])
        sys.stdout.write(f"wrote {len(files)} files into {args.output} ({len(summary['tubes'])} tubes, "
                         f"{tri} triangles, chord {summary['chord']:g} mm)\n")
    return 0


def cmd_inspect(args) -> int:
    from catr_fab.errors import GeometryError, InputError
    from catr_fab.mesh.inspection import inspect_mesh, tube_reference
    from catr_fab.io.meshfiles import read_mesh

    V, F = read_mesh(args.mesh)
    reference = None
    name = args.tube
    if args.design is not None and name is None:
        name = Path(args.mesh).stem          # <segment>-<tube>.<fmt> as `catr-fab mesh` writes
    if name is not None:
        robot = load(args)
        seg_name, _, which = name.rpartition("-")
        segment = next((s for s in robot.segments if s.name == seg_name), None)
        if segment is None or which not in ("outer", "inner"):
            names = ", ".join(f"{s.name}-{w}" for s, w, _ in robot.tubes())
            raise InputError(f"--tube {name!r}: not a tube of design {robot.name!r} (one of {names})")
        reference = tube_reference(segment, which)
    slits = "all" if args.all_slits else "ends"
    try:
        result = inspect_mesh(V, F, reference, slits=slits, manifold3d=True, against=args.against)
    except GeometryError as exc:  # the user's mesh cannot be measured as that tube: bad input
        raise InputError(f"mesh file {str(args.mesh)!r}: {exc}") from None
    result = {"mesh": str(args.mesh), **result}
    if args.json:
        emit_json(result)
    else:
        sys.stdout.write(f"{args.mesh}: watertight {result['watertight']}, genus {result['genus']}, "
                         f"volume {result['volume']:.6g} mm³\n")
        if result["relative_error"] is not None:
            rel = result["relative_error"]
            parts = [f"volume {rel['volume']:+.2e}", f"annulus I {rel['sections']['annulus']['I']:+.2e}"]
            parts += [f"spine {k} {v:+.2e}" for k, v in rel["sections"]["spine"].items()]
            verdict = "PASS" if result["passed"] else "FAIL"
            ref = result["reference"]
            if ref["kind"] == "faceted":
                against = (f"the design faceted as the mesh is: {ref['segments_per_turn']} and "
                           f"{ref['inner_segments_per_turn']} segments per turn, chord {ref['chord'] * 1e3:.3g} µm")
            else:
                against = "the smooth integrals"
            sys.stdout.write(f"vs {against} ({reference.name}, tolerance {result['tolerance']:g}): {verdict}\n  "
                             + "\n  ".join(parts) + "\n")
    if args.strict and result["passed"] is False:
        return 1
    return 0


def register(sub) -> None:
    """Add this module's subcommands to the parser."""
    sp = sub.add_parser("mesh", help="3D meshes <segment>-<tube>.stl/.3mf/.glb and assembly.glb")
    design_arg(sp)
    sp.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    sp.add_argument("--format", default="stl,3mf,glb", metavar="LIST",
                    help="comma-separated: stl,3mf,glb (default all three)")
    sp.add_argument("--chord", type=float, default=None, metavar="MM",
                    help="maximum chord error of the facets on the outer surface, mm (default 0.001 = 1 µm, "
                         "fabrication grade; `catr-fab inspect` compares it with the design faceted the same way)")
    sp.add_argument("--json", action="store_true", help="print a JSON summary")
    sp.set_defaults(func=cmd_mesh)

    sp = sub.add_parser("inspect", help="mesh checks (watertight, genus, volume, sections), vs analytic with a design")
    sp.add_argument("mesh", metavar="MESH", help="mesh file (STL, 3MF, GLB, OBJ, PLY, ...) in the tube frame")
    sp.add_argument("--design", metavar="DESIGN", default=None,
                    help="design TOML (default: the embedded paper design when --tube is given)")
    sp.add_argument("--tube", metavar="SEGMENT-TUBE", default=None,
                    help="which tube the mesh is, e.g. proximal-outer (default with --design: the file name)")
    sp.add_argument("--all-slits", action="store_true",
                    help="measure every slit's through-slit section (default: first, middle, last)")
    sp.add_argument("--against", choices=("faceted", "smooth"), default="faceted",
                    help="compare with the design faceted at the mesh's own corner angles (default) or with the "
                         "smooth integrals, a convergence check (docs/model.md §4.5)")
    sp.add_argument("--strict", action="store_true", help="exit 1 when the comparison fails")
    sp.add_argument("--json", action="store_true", help="JSON with the docs/model.md §8 inspect keys")
    sp.set_defaults(func=cmd_inspect)
