"""``catr-fab calibrate``: the bench's lever, length, tilt and compliance from sweep and load data
(docs/calibration.md)."""

from __future__ import annotations

import sys

from catr_fab.cli.common import design_arg, emit_json, fe_args, fe_records, length_bounds, load

__all__ = ["register", "cmd_calibrate"]

#: Columns of the loads CSV (docs/calibration.md §4).
LOAD_COLUMNS = ("segment", "Dp", "load_N", "direction", "deviation")


def _segment_index(robot, value, where: str) -> int:
    """A ``segment`` cell: the 0-based index (0 = proximal) or the segment's name."""
    from catr_fab.errors import InputError

    names = [s.name for s in robot.segments]
    text = str(value).strip()
    if text in names:
        return names.index(text)
    try:
        number = float(text)
    except ValueError:
        number = None
    if number is None or number != int(number) or not 0 <= int(number) < len(names):
        raise InputError(f"{where}: segment = {text!r}: expected an index 0..{len(names) - 1} (0 = {names[0]}) "
                         f"or a name ({', '.join(names)})")
    return int(number)


def _read_sweeps(paths, robot, model) -> dict[int, list]:
    """``{segment index: [Dp list, tips list, theta_M list]}`` from verify-format sweep CSVs."""
    import numpy as np

    from catr_fab.io.csvio import read_columns
    from catr_fab.validation.bench import LOCKED_COLUMN, SWEEP_COLUMNS

    out: dict[int, list] = {}
    for path in paths:
        cols = read_columns(path, SWEEP_COLUMNS, tuple(model.columns), extra=(LOCKED_COLUMN,),
                            bounds=length_bounds(SWEEP_COLUMNS + tuple(model.columns)))
        seg = [_segment_index(robot, v, f"{path}: line {k + 2}") for k, v in enumerate(cols["segment"])]
        for k, j in enumerate(seg):
            col = model.columns[3 * j + 2]
            lo, hi = model.segments[j].rotation
            tM = cols[col][k] if col in cols else float(np.clip(0.0, lo, hi))  # the sweep's rest θ_M
            d = out.setdefault(j, [[], [], []])
            d[0].append(cols["Dp"][k])
            d[1].append([cols["x"][k], cols["y"][k], cols["z"][k]])
            d[2].append(tM)
    return out


def _read_loads(path, robot) -> dict[int, list]:
    """``{segment index: [(Dp, load_N, direction, deviation)]}``, each row checked."""
    from catr_fab.io.csvio import read_columns
    from catr_fab.validation.calibrate import check_loads

    cols = read_columns(path, LOAD_COLUMNS, strings=("segment", "direction"),
                        bounds={"Dp": (1e3, "mm"), "deviation": (1e3, "mm"), "load_N": (1e3, "N")})
    out: dict[int, list] = {}
    where: dict[int, list] = {}
    for k in range(len(cols["Dp"])):
        j = _segment_index(robot, cols["segment"][k], f"{path}: line {k + 2}")
        out.setdefault(j, []).append((float(cols["Dp"][k]), float(cols["load_N"][k]), str(cols["direction"][k]),
                                      float(cols["deviation"][k])))
        where.setdefault(j, []).append(f"{path}: line {k + 2}")
    for j, rows in out.items():
        check_loads(robot.segments[j], rows, where[j])
    return out


def _fmt(value: float, sigma, unit: str) -> str:
    u = f" {unit}" if unit else ""
    return f"{value:.6g}{u}" + (" ± (undetermined)" if sigma is None else f" ± {sigma:.2g}{u}")


def _print(cal, path) -> None:
    from catr_fab.validation.calibrate import PARAMETERS, UNITS

    w = sys.stdout.write
    for s in cal.segments:
        w(f"{s.name}:\n")
        for p in PARAMETERS:
            if s.fit_of(p) is None:
                w(f"  {p:<19} {s.value(p):g} (not fitted)\n")
            else:
                w(f"  {p:<19} {_fmt(s.value(p), s.sigma(p), UNITS[p])}\n")
        for f in s.fits:
            held = ("no held-out rows" if f.heldout_rms is None else
                    f"held-out ({f.heldout_method}): rms {f.heldout_rms:.4g} mm, max {f.heldout_max:.4g} mm")
            w(f"  {f.kind} fit: {f.rows} rows, n - p = {f.dof}, rms {f.rms:.4g} mm, max {f.max:.4g} mm; {held}\n")
            if f.note:
                w(f"    note: {f.note}\n")
    w("1-sigma from the Jacobian at the optimum, cov = s^2 (J^T J)^-1 with s^2 = SSR/(n-p)\n")
    w(f"wrote {path}\n")


def cmd_calibrate(args) -> int:
    """Fit the bench parameters per segment and write the overlay (docs/calibration.md)."""
    from catr_fab.errors import InputError
    from catr_fab.io.paths import output_file
    from catr_fab.kinematics.fk import RobotModel
    from catr_fab.validation.calibrate import METHOD, Calibration, calibrate_segment

    robot = load(args)
    if args.table_iv:
        return _table_iv(args, robot)
    model = RobotModel.from_design(robot)
    if not args.sweep and not args.loads:
        raise InputError("calibrate needs --sweep CSV and/or --loads CSV (or --table-iv)")
    if args.output is None:
        raise InputError("calibrate needs -o OVERLAY.toml, the overlay to write")
    out = output_file(args.output, "-o")
    names = [s.name for s in robot.segments]
    if args.segment is not None and args.segment not in names:
        raise InputError(f"--segment = {args.segment!r}: no such segment; expected one of {', '.join(names)}")
    sweeps = _read_sweeps(args.sweep or (), robot, model)
    loads = _read_loads(args.loads, robot) if args.loads else {}
    wanted = [j for j in range(len(names)) if (j in sweeps or j in loads)
              and (args.segment is None or names[j] == args.segment)]
    if not wanted:
        raise InputError(f"no data rows for segment {args.segment!r} in the given files")
    fe = {}
    if any(j in loads for j in wanted):
        from catr_fab.physics.fe.summary import tube_name

        tubes = [tube_name(robot.segments[j], w) for j in wanted if j in loads for w in ("outer", "inner")]
        recs = fe_records(args, robot, tubes)
        fe = {j: (recs[tube_name(robot.segments[j], "outer")], recs[tube_name(robot.segments[j], "inner")])
              for j in wanted if j in loads}
    import numpy as np

    segs = []
    for j in wanted:
        sw = sweeps.get(j)
        segs.append(calibrate_segment(
            names[j], kinematic=model.segments[j],
            sweep=None if sw is None else (np.array(sw[0]), np.array(sw[1]), np.array(sw[2])),
            segment=robot.segments[j], fe=fe.get(j), loads=loads.get(j)))
    sources = tuple(str(p) for p in (args.sweep or ())) + ((str(args.loads),) if args.loads else ())
    cal = Calibration(tuple(segs), sources, METHOD)
    from catr_fab.io.calibration_toml import write_calibration

    write_calibration(out, cal)
    if args.json:
        emit_json({"design": robot.name, "overlay": str(out), **cal.to_dict()})
    else:
        _print(cal, out)
    return 0


def _table_iv(args, robot) -> int:
    """``--table-iv``: every Table IV set-up calibrated on the 20 g rows and checked on the 30 and
    40 g rows it did not see, beside the frictionless columns (docs/calibration.md §5)."""
    from catr_fab.errors import InputError
    from catr_fab.pipeline.bench import is_bench_segment
    from catr_fab.physics.fe.summary import tube_name
    from catr_fab.validation.table_iv_calibration import table_iv_calibration

    first = robot.segments[0]
    if not is_bench_segment(first):
        raise InputError(f"--table-iv: the design's first segment {first.name!r} is not the paper's proximal segment, "
                         "the one Table IV measured")
    names = [tube_name(first, w) for w in ("outer", "inner")]
    recs = fe_records(args, robot, names)
    out = table_iv_calibration(first, recs[names[0]], recs[names[1]])
    if args.json:
        emit_json(out)
        return 0
    w = sys.stdout.write
    w("Table IV: each set-up calibrated on the 20 g rows (actuator held in position), 30 and 40 g held out\n")
    plain = {(c["setup"], c["held"]): c["rms"] for c in out["frictionless"]}
    for f in out["calibrated"]:
        w(f"{f['setup']}: {f['parameter']} = {f['value']:.3g} ± {f['sigma']:.2g}; fit rms {f['fit_rms']:.2f} mm, "
          f"held-out rms {f['heldout_rms']:.2f} mm (max {f['heldout_max']:.2f}); frictionless rms "
          f"{plain.get((f['setup'], 'position')) or float('nan'):.2f} mm" + (f" ({f['note']})" if f["note"] else "") + "\n")
    best = out["best_frictionless"]
    w(f"best frictionless column: {best['setup']}, held in {best['held']}, rms {best['rms']:.2f} mm\n")
    return 0


def register(sub) -> None:
    """Add ``calibrate`` to the parser."""
    sp = sub.add_parser("calibrate", help="fit the bench's lever, length offset, base tilt and compliance factors "
                                          "from sweep and load data; write a calibration overlay (docs/calibration.md)")
    design_arg(sp)
    sp.add_argument("--sweep", nargs="+", metavar="CSV",
                    help="push/pull sweep tips in the verify --measured format (segment,Dp,x,y,z[,q_p..thetaM_d]"
                         "[,locked]; mm, each segment's base frame): fits lever_scale, length_offset, base_tilt")
    sp.add_argument("--loads", metavar="CSV",
                    help="tip loads segment,Dp,load_N,direction,deviation (direction +x,-x,+y,-y,+z,-z in the "
                         "segment's base frame, also the tubes' gravity; deviation |P_free - P_load| mm): fits "
                         "inplane_compliance (±x, ±z) and lateral_compliance (±y), actuator held in position")
    sp.add_argument("--segment", metavar="NAME", help="calibrate this segment only (default: every one with data)")
    sp.add_argument("-o", "--output", metavar="OVERLAY.toml", help="the calibration overlay to write (required but "
                                                                   "with --table-iv)")
    sp.add_argument("--table-iv", action="store_true",
                    help="calibrate every Table IV set-up on its 20 g rows and check it on the 30 and 40 g rows "
                         "(the paper's proximal segment; prints, writes no overlay)")
    fe_args(sp, "the section stiffness for --loads")
    sp.add_argument("--json", action="store_true", help="print the calibration as JSON")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.set_defaults(func=cmd_calibrate)
