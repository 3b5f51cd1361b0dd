"""``catr-fab optimise``: the slit optimiser."""

from __future__ import annotations

import sys

from catr_fab.cli.common import design_arg, emit_json, load, output_dir, progress_bar, quiet_run

__all__ = ["register", "cmd_optimise"]


def cmd_optimise(args) -> int:
    """Trace the slit-design front of every segment and write the chosen design (docs/model.md §5, §8)."""
    from catr_fab.pipeline.optimise_files import write_optimise_outputs
    from catr_fab.optimise import parse_pick
    from catr_fab.validation.optimise import optimise_checked

    robot = load(args)
    pick = parse_pick(args.pick)
    out = output_dir(args.output, files=("pareto.csv", "design.toml", "front.svg", "front.png", "summary.json"))
    with progress_bar(quiet_run(args)) as bar:
        def progress(k, done, total):
            bar.update(k, done, total, f"{robot.segments[k].name}: tracing the front")

        from catr_fab.pipeline.fe_runs import segment_strain

        def fe_of(segment):
            if bar is not None:
                bar.update(segment.name, 0, 1, f"{segment.name}: FE of the chosen design")
            return segment_strain(segment)

        strain_fe = fe_of if args.strain == "fe" and args.formulation == "physical" else None

        result = optimise_checked(robot, args.formulation, pick=pick, material=args.material,
                                  kerf=args.kerf, max_points=args.points, theta_max=args.theta_max,
                                  progress=progress if bar is not None else None, strain_fe=strain_fe)
    from catr_fab.report.pareto import front_files

    files, summary = write_optimise_outputs(result, out, front_files(result))
    if args.json:
        emit_json(summary)
        return 0
    for s in summary["segments"]:
        c = s["chosen"]
        sys.stdout.write(
            f"{s['name']}: {s['points']} Pareto designs ({s['schedule']}); chosen #{c['index']} "
            f"push lock θ_up {c['theta_up_deg']:.1f}° (D_p {c['Dp_for_theta_up']:+.3f} mm), pull lock "
            f"{c['theta_pull_deg']:.1f}° (D_p {c['Dp_pull']:+.3f} mm), f1 {c['f1']:.4g} mm, "
            f"f2 {c['f2']:.4g} mm⁻⁴, strain {c['strain_outer']:.3%}/{c['strain_inner']:.3%}\n")
        fl = s.get("fe_loop")
        if fl:
            fs, es = fl["fe_strain_at_locks"], fl["elastic_stroke"]
            stroke = "" if not es else (
                f"; elastic stroke |D_p| ≤ {es['push']['Dp']:.3f} mm ("
                + ("the locks come first" if es["push"]["lock_first"] and es["pull"]["lock_first"]
                   else "yields before a lock") + ")")
            sys.stdout.write(
                f"  FE strain loop: {fl['iterations']} FE solve(s), final k {fl['k'][0]:.3g} (outer) / "
                f"{fl['k'][1]:.3g} (inner); FE peak at the push lock {fs['push'][0]:.3%}/{fs['push'][1]:.3%}, "
                f"pull lock {fs['pull'][0]:.3%}/{fs['pull'][1]:.3%}{stroke}\n")
        for note in s["notes"]:
            sys.stdout.write(f"  note: {note}\n")
    for note in summary["notes"]:
        sys.stdout.write(f"note: {note}\n")
    sys.stdout.write(f"wrote {', '.join(f.name for f in files)} into {out}\n")
    return 0


def register(sub) -> None:
    """Add this module's subcommands to the parser."""
    sp = sub.add_parser("optimise", help="slit optimiser (paper Algorithm 1): Pareto front, chosen design TOML")
    design_arg(sp)
    sp.add_argument("-o", "--output", required=True, metavar="DIR",
                    help="folder for pareto.csv, design.toml, front.svg/.png and summary.json")
    sp.add_argument("--formulation", choices=("paper", "physical"), default="physical",
                    help="physical (default): manufacturable necks/webs, stroke and spine strain; "
                         "paper: the problem exactly as printed")
    sp.add_argument("--pick", metavar="RULE", default="knee",
                    help="knee (default) | angle:DEG (stiffest design with θ_up ≥ DEG) | eps:VALUE "
                         "(Algorithm 1 stage 2 at ε = VALUE ≥ 1)")
    sp.add_argument("--material", metavar="NAME",
                    help="use this material for every tube (SS304 = hard-drawn, SS304-annealed, SS304-spring, NiTi "
                         "or a [materials.NAME])")
    sp.add_argument("--kerf", type=float, default=0.01, metavar="MM",
                    help="laser kerf: d_s ≥ kerf and every feature ≥ kerf (default 0.01 mm)")
    sp.add_argument("--theta-max", type=float, metavar="DEG",
                    help="physical: cap θ_up (e.g. 180, where the slit-closure model is unverified)")
    sp.add_argument("--strain", choices=("fe", "uniform"), default="fe",
                    help="physical: the strain at the locks from the FE peak of the chosen design, refined until "
                         "it is within the limit (default; seconds of FE per step, cached), or the "
                         "uniform-curvature bound (docs/model.md §5.6)")
    sp.add_argument("--points", type=int, default=120, metavar="N",
                    help="most ε-steps per front (the paper's 0.01 steps when they fit; default 120)")
    sp.add_argument("--quiet", action="store_true", help="no progress display")
    sp.add_argument("--json", action="store_true", help="print the JSON summary")
    sp.set_defaults(func=cmd_optimise)
