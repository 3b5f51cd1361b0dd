"""``catr-fab sweep tolerance|design``: Monte-Carlo of manufacturing variation, design-space sweeps (docs/sweep.md)."""

from __future__ import annotations

import sys

from catr_fab.cli.common import design_arg, emit_json, load, output_dir, progress_bar, quiet_run

__all__ = ["register", "cmd_sweep"]

_FILES = ("sweep.csv", "sweep.json", "sweep.svg")


def cmd_sweep(args) -> int:
    """Run a tolerance or design sweep on Dask and write sweep.csv, sweep.json, sweep.svg."""
    from catr_fab.io.sweep_toml import load_grid, load_tolerances
    from catr_fab.pipeline.sweep_files import write_outputs
    from catr_fab.sweep.run import make_plan, run_plan

    robot = load(args)
    out = output_dir(args.output, files=_FILES)
    if args.kind == "tolerance":
        if args.grid is not None:
            from catr_fab.errors import InputError

            raise InputError("--grid: applies to `sweep design`; a tolerance sweep reads --tolerances TOL.toml")
        tolerance = load_tolerances(args.tolerances)
        make_plan("tolerance", robot, args.samples, args.seed, args.chunk, tolerance=tolerance)  # refuse bad input first
        fe = _fe_factors(args, robot, tolerance) if args.fe else None
        plan = make_plan("tolerance", robot, args.samples, args.seed, args.chunk, tolerance=tolerance, fe=fe)
    else:
        if args.tolerances is not None:
            from catr_fab.errors import InputError

            raise InputError("--tolerances: applies to `sweep tolerance`; a design sweep reads --grid GRID.toml")
        if args.fe:
            from catr_fab.errors import InputError

            raise InputError("--fe: applies to `sweep tolerance` (the FE strain is carried to first order in the "
                             "tolerances, not across a design space)")
        space = load_grid(args.grid) if args.grid is not None else None
        plan = make_plan("design", robot, args.samples, args.seed, args.chunk, space=space)
    with progress_bar(quiet_run(args)) as bar:
        def progress(done, total):
            bar.update("sweep", done, total, f"{plan.kind} sweep: {plan.samples:,} samples")

        result = run_plan(plan, args.scheduler, progress=progress if bar is not None else None)
    files, summary = write_outputs(result, out, svg=not args.no_svg)
    if args.json:
        emit_json(summary)
        return 0
    sys.stdout.write(f"{plan.kind} sweep of {summary['design']}: {plan.samples:,} samples on {result.scheduler} in "
                     f"{result.seconds:.1f} s; yield {summary['yield']:.1%} (share passing every error-level rule)\n")
    fails = sorted(((v, k) for k, v in summary["checks"]["errors"].items() if v > 0), reverse=True)
    for share, rule in fails[:5]:
        sys.stdout.write(f"  fails {rule}: {share:.1%}\n")
    if plan.fe is not None:
        worst = max(summary["fe"]["max_relative_error_estimate"].items(), key=lambda kv: kv[1])
        fe_fails = [(v, k) for k, v in summary["checks"]["warnings"].items() if k.startswith("fe-strain:")]
        share, rule = max(fe_fails)
        sys.stdout.write(f"  FE peak strain ({plan.fe.level} level, first order in the tolerances): above the limit at "
                         f"a reachable lock in {share:.1%} ({rule}); error estimate at most {worst[1]:.2%} of k "
                         f"({worst[0]})\n")
    top = ", ".join(f"{r['parameter']} ({r['score']:.2f} on {r['output']})" for r in summary["ranking"][:3])
    sys.stdout.write(f"  most sensitive (|SRC| on the lock angles): {top}\n")
    sys.stdout.write(f"wrote {', '.join(f.name for f in files)} into {out}\n")
    return 0


def _fe_factors(args, robot, tolerance):
    """The FE strain concentrations of the tubes and their first-order change (solved or cached)."""
    from catr_fab.pipeline.fe_runs import tolerance_factors
    from catr_fab.sweep.evaluate import base_of
    from catr_fab.sweep.fe_factor import perturbations

    total = len(perturbations(tolerance, base_of(robot)))
    with progress_bar(quiet_run(args), unit="tubes") as bar:
        finished = set()

        def progress(name, done, total_meshes):
            if done == total_meshes:
                finished.add(name)
            bar.update("fe", len(finished), total, f"FE of each tube at ±1 tolerance ({name})")

        return tolerance_factors(robot, tolerance, args.fe_level, progress=progress if bar is not None else None)


def register(sub) -> None:
    """Add this module's subcommands to the parser."""
    sp = sub.add_parser("sweep", help="tolerance Monte-Carlo or design-space sweep on Dask: sweep.csv, sweep.json")
    sp.add_argument("kind", choices=("tolerance", "design"),
                    help="tolerance: manufacturing variation of DESIGN; design: a grid or Latin hypercube (--grid)")
    design_arg(sp)
    sp.add_argument("-o", "--output", required=True, metavar="DIR", help="folder for sweep.csv, sweep.json, sweep.svg")
    sp.add_argument("--samples", type=int, metavar="N",
                    help="samples (tolerance: default 10000; design with method = \"lhs\": default 1000)")
    sp.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0): same seed, same sweep.csv")
    sp.add_argument("--tolerances", metavar="TOL.toml", help="tolerance file (default: the documented defaults)")
    sp.add_argument("--grid", metavar="GRID.toml", help="design sweep: the parameters, their ranges and the method")
    sp.add_argument("--scheduler", metavar="ADDRESS",
                    help="tcp://HOST:PORT of a running dask.distributed scheduler; 'threads' (default) or "
                         "'processes' run on this machine's cores")
    sp.add_argument("--chunk", type=int, default=500, metavar="N",
                    help="samples per Dask task (default 500; part of what the seed reproduces)")
    sp.add_argument("--fe", action="store_true",
                    help="tolerance sweep: add the FE peak strain of each sample, the tubes' FE strain concentration "
                         "to first order in the tolerances (solves each tube at ±1 half-width per varied parameter; "
                         "cached)")
    sp.add_argument("--fe-level", choices=("coarse", "default", "fine"), default="default",
                    help="FE level for --fe (default: default)")
    sp.add_argument("--no-svg", action="store_true", help="do not draw sweep.svg")
    sp.add_argument("--json", action="store_true", help="print sweep.json on stdout")
    sp.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    sp.set_defaults(func=cmd_sweep)
