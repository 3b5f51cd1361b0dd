"""``catr-fab load``: a tip load on one segment with its actuator held (docs/model.md §3.7)."""

from __future__ import annotations

import math
import sys

from catr_fab.cli.common import design_arg, emit_json, fe_args, fe_records, load

__all__ = ["register", "cmd_load", "parse_vector"]


def parse_vector(text: str | None, option: str, unit: str) -> tuple[float, float, float] | None:
    """``"X,Y,Z"`` as three finite floats; :class:`InputError` naming ``option`` otherwise."""
    from catr_fab.errors import InputError

    if text is None:
        return None
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise InputError(f"{option} = {text!r}: expected three finite numbers X,Y,Z in {unit}")
    return values


def _segment(robot, name):
    from catr_fab.errors import InputError

    names = [s.name for s in robot.segments]
    if name is None:
        return robot.segments[0]
    if name not in names:
        raise InputError(f"--segment = {name!r}: no such segment; expected one of {', '.join(names)}")
    return robot.segments[names.index(name)]


def _check_Dp(segment, D_p: float) -> None:
    """``D_p`` inside the stroke and the locks: the rod has no contact model for a closed slit."""
    from catr_fab.errors import InputError
    from catr_fab.physics.slit import segment_locks

    lo, hi = segment.stroke
    pull, push = segment_locks(segment).Dp_range
    a, b = max(lo, pull), min(hi, push)
    if not (math.isfinite(D_p) and a <= D_p <= b):
        raise InputError(f"--Dp = {D_p:g} mm: must lie in [{a:.4g}, {b:.4g}] mm, segment {segment.name!r}'s stroke "
                         "within its locks (docs/model.md §3.4; the rod models no closed slit)")


def _print(out: dict) -> None:
    w = sys.stdout.write
    f, lo = out["free"]["position"], out["loaded"]["position"]
    w(f"segment {out['segment']}: D_p {out['Dp']:g} mm, θ_M {out['theta_M']:g} rad, actuator held in {out['held']}\n")
    w(f"load: force {out['force']} N, moment {out['moment']} N mm"
      + (f", tubes' weight along {out['gravity']} g" if out["gravity"] else "") + "\n")
    w(f"free tip   ({f[0]:.4f}, {f[1]:.4f}, {f[2]:.4f}) mm\n")
    w(f"loaded tip ({lo[0]:.4f}, {lo[1]:.4f}, {lo[2]:.4f}) mm; deviation {out['deviation']:.4f} mm\n")
    w(f"pair force: {out['N_free']:.4g} N free, {out['N']:.4g} N loaded (the actuator holds this)\n")
    C = out["compliance"]
    w("tip force compliance (mm/N), base frame:\n")
    for row in C[:3]:
        w("  " + "  ".join(f"{v:10.4g}" for v in row[:3]) + "\n")
    for which, s in out["strain"].items():
        w(f"{which} tube: peak strain {s['peak']:.3%} at s = {s['s']:.2f} mm (in-plane FE {s['inplane']:.3%}, "
          f"axial {s['axial']:.3%}, lateral bound {s['lateral_bound']:.3%}) against its limit {s['limit']:.3%}"
          + (" — YIELDS" if s["yields"] else "") + "\n")
    for direction, lk in out["locks"].items():
        if lk["engaged"]:
            w(f"the {direction} lock engages under the load ({lk['tube']} tube, {lk['mechanism']}): the rod's "
              "answer beyond it ignores the closed slits' contact\n")


def cmd_load(args) -> int:
    """Solve one load case (docs/model.md §3.7) with the FE section stiffness from the cache."""
    import time

    from catr_fab.physics.fe.summary import tube_name
    from catr_fab.physics.loading import Adjust, load_case

    robot = load(args)
    seg = _segment(robot, args.segment)
    _check_Dp(seg, args.Dp)
    force = parse_vector(args.force, "--force", "N") or (0.0, 0.0, 0.0)
    moment = parse_vector(args.moment, "--moment", "N mm") or (0.0, 0.0, 0.0)
    gravity = parse_vector(args.gravity, "--gravity", "g")
    names = [tube_name(seg, w) for w in ("outer", "inner")]
    recs = fe_records(args, robot, names)
    adjust = Adjust()
    if args.calibration:
        from catr_fab.io.calibration_toml import load_calibration

        adjust = load_calibration(args.calibration).adjust(seg.name)
    t0 = time.perf_counter()
    out = load_case(seg, recs[names[0]], recs[names[1]], D_p=args.Dp, theta_M=args.alpha, force=force,
                    moment=moment, held=args.held, gravity=gravity, adjust=adjust)
    out["seconds"] = time.perf_counter() - t0
    if args.json:
        emit_json(out)
    else:
        _print(out)
    return 0


def register(sub) -> None:
    """Add ``load`` to the parser."""
    sp = sub.add_parser("load", help="a tip load on one segment with its actuator held: deviation, compliance, "
                                     "strain (docs/model.md §3.7)")
    design_arg(sp)
    sp.add_argument("--segment", metavar="NAME", help="the loaded segment (default: the first, proximal)")
    sp.add_argument("--Dp", type=float, required=True, metavar="MM", help="push (> 0) or pull of the inner tube (mm)")
    sp.add_argument("--alpha", type=float, default=0.0, metavar="RAD",
                    help="the segment's base rotation θ_M (rad): the bending plane's azimuth (default 0)")
    sp.add_argument("--force", metavar="FX,FY,FZ",
                    help="tip force (N) in the segment's base frame (default 0,0,0); a value that starts with a "
                         "minus needs the = form, --force=-0.2,0,0")
    sp.add_argument("--moment", metavar="MX,MY,MZ", help="tip moment (N mm) about the tip axis point (default 0,0,0)")
    sp.add_argument("--held", choices=("position", "force"), default="position",
                    help="the actuator holds D_p (position, default: a lead screw) or its unloaded force (force)")
    sp.add_argument("--gravity", metavar="GX,GY,GZ",
                    help="the tubes' own weight along this vector in units of g, e.g. --gravity=-1,0,0 (default: none)")
    sp.add_argument("--calibration", metavar="FILE", help="a calibration overlay from catr-fab calibrate")
    fe_args(sp)
    sp.add_argument("--json", action="store_true", help="print the load case as JSON")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.set_defaults(func=cmd_load)
