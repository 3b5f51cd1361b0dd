"""``catr-fab step``: exact B-rep STEP solids of the cut tubes and their assembly (docs/step.md)."""

from __future__ import annotations

import sys

from catr_fab.cli.common import design_arg, emit_json, load, output_dir

__all__ = ["cmd_step", "register"]


def cmd_step(args) -> int:
    from catr_fab.pipeline.step_files import write_step

    robot = load(args)
    names = tuple(f"{seg.name}-{which}.step" for seg, which, _ in robot.tubes()) + ("assembly.step",)
    out = output_dir(args.output, files=names)
    if args.workers < 1:
        from catr_fab.errors import InputError

        raise InputError(f"--workers = {args.workers}: must be at least 1")
    files, summary = write_step(robot, out, check=not args.no_check, workers=args.workers, cache=not args.no_cache,
                                axis=args.axis)
    passed = all(t["passed"] is not False for t in summary["tubes"])
    if args.json:
        emit_json({"design": robot.name, "files": [str(f) for f in files], **summary})
    else:
        lines = [(f"wrote {len(files)} STEP files into {args.output} ({summary['seconds']:.2f} s, mm, "
                  f"{summary['schema']})")]
        for t in summary["tubes"]:
            if t["valid"] is None:
                lines.append(f"  {t['file']}: {t['bytes'] / 1e6:.1f} MB (not checked)")
                continue
            verdict = ("PASS" if t["passed"] else "FAIL") + (" (cached)" if t.get("cached") else "")
            volume = "?" if t["volume"] is None else f"{t['volume']:.9g}"
            rel = "?" if t["relative_error"] is None else f"{t['relative_error']:+.1e}"
            a = t.get("analyzer")
            bop = "analyzer ?" if a is None else (f"{sum(n or 0 for n in a['faults'].values())} analyzer faults "
                                                  f"(curves on surfaces within {a['max_deviation']:.1e} mm)")
            lines.append(f"  {t['file']}: {verdict}  valid {t['valid']}, {t['solids']} solid, "
                         f"volume {volume} mm³ ({rel} vs analytic), "
                         f"{t['through_holes']} through-holes, {bop}, {t['bytes'] / 1e6:.1f} MB")
        a = summary["assembly"]
        lines.append(f"  {a['file']}: {len(a['parts'])} named solids placed as in assembly.glb, "
                     f"{a['bytes'] / 1e6:.1f} MB")
        sys.stdout.write("\n".join(lines) + "\n")
    return 1 if args.strict and not passed else 0


def register(sub) -> None:
    """Add this module's subcommand to the parser."""
    sp = sub.add_parser("step", help="exact B-rep solids <segment>-<tube>.step and assembly.step (AP214, mm)")
    design_arg(sp)
    sp.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    sp.add_argument("--no-check", action="store_true",
                    help="skip the checks of the solids (BRepCheck, volume, through-holes, bounding box, "
                         "OCC's boolean pre-check)")
    sp.add_argument("--no-cache", action="store_true",
                    help="build, write and check every tube anew (default: a tube whose solid and code are unchanged "
                         "is read from the STEP cache: $CATR_FAB_CACHE/step, else $XDG_CACHE_HOME/catr_fab/step, "
                         "else ~/.cache/catr_fab/step)")
    sp.add_argument("--workers", type=int, default=2, metavar="N",
                    help="processes that build, check and write the tubes (default 2)")
    sp.add_argument("--axis", choices=("z", "y"), default="z",
                    help="the tube axis of the files: z (the tube frame, default) or y (for shops that model tubes "
                         "along Y: each tube file an assembly of its one part turned onto Y)")
    sp.add_argument("--strict", action="store_true", help="exit 1 when a check fails")
    sp.add_argument("--json", action="store_true", help="print the docs/model.md §8 step JSON")
    sp.set_defaults(func=cmd_step)
