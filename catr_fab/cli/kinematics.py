"""``catr-fab fk``, ``ik`` and ``verify``: kinematics and the bench check."""

from __future__ import annotations

import sys

from catr_fab.cli.common import design_arg, emit_json, length_bounds, load

__all__ = ["register", "cmd_fk", "cmd_ik", "cmd_verify"]


def _rows_text(rows: list[int]) -> str:
    return f"{', '.join(map(str, rows[:10]))}{' …' if len(rows) > 10 else ''}"


def limited_model(robot, limit: str):
    """The kinematic model of ``robot`` under ``limit`` (``elastic`` or ``lock``, docs/stiffness.md §7).

    The elastic strokes come from the FE stiffness cache.  Under ``elastic`` a segment whose tubes
    are not cached is solved first (one line on stderr says so: seconds, once per design); under
    ``lock`` the cached ones are used to flag the rows that yield, and nothing is solved.
    """
    from catr_fab.kinematics.fk import RobotModel
    from catr_fab.pipeline.fe_runs import elastic_strokes

    strokes = elastic_strokes(robot)
    if limit == "elastic" and None in strokes.values():
        missing = [name for name, es in strokes.items() if es is None]
        print(f"catr-fab: solving the finite elements of segment(s) {', '.join(missing)} for the elastic stroke "
              "(seconds; cached for the next run; --limit lock skips it)", file=sys.stderr)
        strokes = elastic_strokes(robot, solve=True)
    return RobotModel.from_design(robot).with_elastic(strokes, limit)


def _calibration(args):
    """The ``--calibration`` overlay (docs/calibration.md §4), or ``None``."""
    if not getattr(args, "calibration", None):
        return None
    from catr_fab.io.calibration_toml import load_calibration

    return load_calibration(args.calibration)


def cmd_fk(args) -> int:
    from catr_fab.io.csvio import read_columns
    from catr_fab.kinematics.fk import forward

    from catr_fab.kinematics.fk import ACTUATION_COLUMNS

    robot = load(args)
    columns = ACTUATION_COLUMNS[: 3 * len(robot.segments)]
    cols = read_columns(args.inputs, columns, bounds=length_bounds(columns))   # bad input before any FE
    cal = _calibration(args)
    model = limited_model(robot, args.limit)
    import numpy as np

    A = np.column_stack([cols[c] for c in model.columns])
    if cal is not None:
        model = cal.apply(model)
    poses = forward(model, A)
    positions, directions = poses.positions, poses.directions
    if cal is not None:  # the robot base turned by the first segment's tilt (docs/calibration.md §2)
        R0 = cal.base_rotation(model)
        positions, directions = positions @ R0.T, directions @ R0.T
    yields = [None] * len(A) if poses.yields is None else [bool(y) for y in poses.yields]
    rows = [
        {"x": float(p[0]), "y": float(p[1]), "z": float(p[2]),
         "nx": float(n[0]), "ny": float(n[1]), "nz": float(n[2]), "locked": bool(lk), "yields": y}
        for p, n, lk, y in zip(positions, directions, poses.locked, yields)
    ]
    locked = [k for k, r in enumerate(rows) if r["locked"]]
    if locked:
        print(f"catr-fab fk: {len(locked)} row(s) drive a segment beyond its lock (rows {_rows_text(locked)}); "
              "their poses are the locked ones", file=sys.stderr)
    beyond = [k for k, r in enumerate(rows) if r["yields"]]
    if beyond:
        print(f"catr-fab fk: {len(beyond)} row(s) drive a segment beyond its elastic stroke, where a tube yields "
              f"(rows {_rows_text(beyond)}); "
              + ("their poses are those at the elastic stroke" if args.limit == "elastic"
                 else "their poses are computed as asked (--limit lock)"), file=sys.stderr)
    if args.json:
        emit_json({"design": robot.name, "limit": args.limit, "elastic_stroke": _strokes(model), "poses": rows})
    else:
        sys.stdout.write("x,y,z,nx,ny,nz\n")
        for r in rows:
            sys.stdout.write(",".join(f"{r[k]:.6f}" for k in ("x", "y", "z", "nx", "ny", "nz")) + "\n")
    return 0


def _strokes(model) -> dict:
    """Per segment, the ``D_p`` range ``[pull, push]`` of its elastic stroke (mm), or ``None``."""
    return {s.name: None if s.Dp_elastic is None else list(s.Dp_elastic) for s in model.segments}


def cmd_ik(args) -> int:
    """Inverse kinematics of a targets CSV (docs/model.md §8 ``ik`` keys; per-target ``seconds``)."""
    import numpy as np

    from catr_fab.io.csvio import read_columns

    from catr_fab.kinematics.fk import RobotModel
    from catr_fab.kinematics.ik import check_targets

    robot = load(args)
    cols = read_columns(args.targets, ("x", "y", "z"), ("nx", "ny", "nz"), bounds=length_bounds(("x", "y", "z")))
    P = np.column_stack([cols[c] for c in ("x", "y", "z")])
    N = np.column_stack([cols[c] for c in ("nx", "ny", "nz")]) if "nx" in cols else None
    check_targets(RobotModel.from_design(robot), P, N)   # bad targets before any FE
    cal = _calibration(args)
    model = limited_model(robot, args.limit)
    if cal is not None:  # targets into the calibrated model's base frame (docs/calibration.md §2)
        model = cal.apply(model)
        R0 = cal.base_rotation(model)
        P = P @ R0
        N = None if N is None else N @ R0
    import time

    t0 = time.perf_counter()
    if args.method == "ga":
        from catr_fab.kinematics.ga import solve_ga

        setup = 0.0
        res = solve_ga(model, P, N, path=args.path)
    else:
        from catr_fab.kinematics.ik import FastIK

        solver = FastIK(model)  # the cold-start table: built once, not part of any target's time
        setup = time.perf_counter() - t0
        res = solver.solve(P, N, path=args.path)
    rows = res.rows()
    unreachable = [k for k, r in enumerate(rows) if not r["reachable"]]
    if unreachable and res.method == "fast":
        print(f"catr-fab ik: {len(unreachable)} target(s) not reachable (rows {', '.join(map(str, unreachable[:10]))}"
              f"{' …' if len(unreachable) > 10 else ''}); the closest pose found is returned", file=sys.stderr)
    if args.json:
        emit_json({"design": robot.name, "method": res.method, "path": bool(args.path), "limit": args.limit,
                    "elastic_stroke": _strokes(model),
                    "units": "mm, rad; direction_error in rad", "setup_seconds": setup,
                    "solutions": rows})
    else:
        head = list(model.columns) + ["position_error", "direction_error", "seconds", "reachable"]
        sys.stdout.write(",".join(head) + "\n")
        for r in rows:
            sys.stdout.write(",".join("" if r[h] is None else (str(int(r[h])) if h == "reachable" else f"{r[h]:.9g}")
                                      for h in head) + "\n")
    return 0


def cmd_verify(args) -> int:
    """Measured vs model tip positions of the push/pull sweep (docs/model.md §7, §8 ``verify`` keys)."""
    from catr_fab.errors import InputError
    from catr_fab.kinematics.fk import RobotModel
    from catr_fab.validation.bench import LOCKED_COLUMN, SWEEP_COLUMNS, compare, expected_rows

    robot = load(args)
    model = RobotModel.from_design(robot)
    if not args.measured and not args.write_expected:
        raise InputError("verify needs --measured CSV and/or --write-expected CSV")
    cal = _calibration(args)
    frames = None
    if cal is not None:  # calibrated lever and length; each sweep in its segment's tilted frame
        model = cal.apply(model)
        frames = cal.frames(model)
    from catr_fab.io.paths import output_file

    expected = output_file(args.write_expected, "--write-expected") if args.write_expected else None
    result = None
    if args.measured:  # read and compared first: a bad measured file writes nothing
        from catr_fab.io.csvio import read_columns

        # a filled-in expected file carries the model's ``locked`` column: accepted, not compared
        columns = SWEEP_COLUMNS + tuple(model.columns)
        measured = read_columns(args.measured, SWEEP_COLUMNS, tuple(model.columns), extra=(LOCKED_COLUMN,),
                                bounds=length_bounds(columns))
        result = compare(model, measured, frames=frames)
    if expected is not None:
        from catr_fab.io.atomic import write_text
        from catr_fab.io.csvio import write_rows

        header, rows = expected_rows(model, frames=frames)
        write_text(expected, write_rows(header, rows))
        if result is None:
            sys.stdout.write(f"wrote {expected} ({len(rows)} rows)\n")
            return 0
    if args.json:
        emit_json({"design": robot.name, **result})
    else:
        for s in result["segments"]:
            sys.stdout.write(f"{s['name']}: mean {s['mean_error']:.3f} mm, max {s['max_error']:.3f} mm, "
                             f"{s['error_percent_of_length']:.1f} % of the segment length ({s['rows']} rows, "
                             f"{s['locked_rows']} beyond a lock)\n")
    return 0


def _limit_arg(sp) -> None:
    sp.add_argument("--limit", choices=("elastic", "lock"), default="elastic",
                    help="what bounds D_p besides the stroke: elastic (default), the locks and the elastic stroke, "
                         "where the FE peak strain of a tube reaches its material's limit (solved on the first run "
                         "of a design, then cached); lock, the locks alone (docs/stiffness.md §7)")


def _calibration_arg(sp, tilt: str) -> None:
    sp.add_argument("--calibration", metavar="FILE",
                    help="a calibration overlay from catr-fab calibrate: each segment's d_o and d_i × lever_scale, "
                         f"L + length_offset (the locks keep their D_p); {tilt} (docs/calibration.md)")


def register(sub) -> None:
    """Add this module's subcommands to the parser."""
    sp = sub.add_parser("fk", help="forward kinematics of actuation rows")
    design_arg(sp)
    sp.add_argument("--inputs", required=True, metavar="CSV",
                    help="CSV with columns q_p,Dp_p,thetaM_p[,q_d,Dp_d,thetaM_d] (mm, rad)")
    _limit_arg(sp)
    _calibration_arg(sp, "the poses turned by the first segment's base_tilt (the robot base); "
                         "the distal base_tilt is not applied")
    sp.add_argument("--json", action="store_true",
                    help="JSON {limit, elastic_stroke, poses: [{x,y,z,nx,ny,nz,locked,yields}]}")
    sp.set_defaults(func=cmd_fk)

    sp = sub.add_parser("ik", help="inverse kinematics of target positions (and pointing directions)")
    design_arg(sp)
    sp.add_argument("--targets", required=True, metavar="CSV",
                    help="CSV with columns x,y,z[,nx,ny,nz] (mm; unit pointing direction O3Z3)")
    sp.add_argument("--method", choices=("fast", "ga"), default="fast",
                    help="fast: analytic-Jacobian LM with a global cold start (default); ga: the paper's GA")
    sp.add_argument("--path", action="store_true",
                    help="treat the rows as a path: each target warm-starts from the previous solution")
    _limit_arg(sp)
    _calibration_arg(sp, "the targets read in the frame of the first segment's base_tilt (the robot base); "
                         "the distal base_tilt is not applied")
    sp.add_argument("--json", action="store_true",
                    help="JSON {method, solutions: [{q_p..thetaM_d, position_error, direction_error, seconds}]}")
    sp.set_defaults(func=cmd_ik)

    sp = sub.add_parser("verify", help="measured vs model tip positions of the D_p sweep 0 → 2 → -2 → 0")
    design_arg(sp)
    sp.add_argument("--measured", metavar="CSV",
                    help="CSV segment,Dp,x,y,z[,q_p..thetaM_d]: rows in sweep order, segment index 0 = proximal, "
                         "tip in the segment's base frame (mm)")
    sp.add_argument("--write-expected", metavar="CSV",
                    help="write the expected sweep (every segment, exact inputs) to this CSV")
    _calibration_arg(sp, "each segment's expected sweep tips turned by its own base_tilt")
    sp.add_argument("--json", action="store_true",
                    help="JSON {segments: [{name, mean_error, max_error, error_percent_of_length}]}")
    sp.set_defaults(func=cmd_verify)
