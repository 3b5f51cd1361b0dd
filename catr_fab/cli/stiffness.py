"""``catr-fab stiffness``: finite-element stiffness and peak strain of the cut geometry (docs/stiffness.md)."""

from __future__ import annotations

import sys

from catr_fab.cli.common import design_arg, emit_json, load, output_dir, progress_bar, quiet_run

__all__ = ["register", "cmd_stiffness"]


def _print_result(out) -> None:
    w = sys.stdout.write
    w(f"method: {out['method']}\nlevel: {out['level']}\n")
    for t in out["tubes"]:
        cf, r = t["closed_forms"], t["ratios"]
        pk = t["peak"]
        w(f"{t['name']}: EI_bend {t['EI_bend']:.4g} N mm² ({r['EI_bend/E_I_bend']:.3g}× E·I_bend {cf['E_I_bend']:.4g}, "
          f"{r['EI_bend/E_I_lateral']:.3g}× E·I_lateral), EI_lateral {t['EI_lateral']:.4g} N mm², EA {t['EA']:.4g} N, "
          f"GJ {t['GJ']:.4g} N mm²; peak strain {t['strain_per_curvature']:.4g} mm per 1/mm of curvature "
          f"({r['strain_per_curvature/fibre_distance']:.3g}× the uniform-curvature bound) at the {pk['feature']} "
          f"({pk['surface']} surface); meshes {', '.join(str(lv['elements']) for lv in t['levels'])} elements, "
          f"EI_bend {', '.join(format(lv['EI_bend'], '.5g') for lv in t['levels'])}"
          + ("; one mesh (--convergence solves the ladder of three)" if t.get("meshes", 3) == 1
             else ", no observed order (the differences do not shrink steadily)" if t["observed_order"] is None
             else f", observed order {t['observed_order']:.2f}"
             + (f", extrapolated {t['extrapolated']['EI_bend']:.5g}" if t["extrapolated"]["EI_bend"] is not None
                else " (outside the asymptotic range: not extrapolated)"))
          + "\n")
    for s in out["segments"]:
        w(f"{s['name']}: EI_bend {s['EI_bend']:.4g} N mm² (spine-only closed form {s['closed_forms']['EI_bend_spine']:.4g}, "
          f"the paper's reading {s['closed_forms']['EI_paper_reading']:.4g}); peak strain at the push lock "
          f"{s['strain_at_lock']['push']:.2%}, pull lock {s['strain_at_lock']['pull']:.2%}; actuator force to the push "
          f"lock {s['force_at_lock']['push']:.3g} N, pull lock {s['force_at_lock']['pull']:.3g} N\n")


def _print_plain(out) -> None:
    for t in out["tubes"]:
        e = t["relative_error"]
        c = t["closed_forms"]
        sys.stdout.write(f"{t['name']} uncut: EI {t['EI_bend']:.6g} vs E·π/4·(R_o⁴-R_i⁴) {c['EI']:.6g} N mm² "
                         f"({e['EI_bend']:+.2e}); EA {t['EA']:.6g} vs E·A {c['EA']:.6g} N ({e['EA']:+.2e}); "
                         f"GJ {t['GJ']:.6g} vs G·J {c['GJ']:.6g} N mm² ({e['GJ']:+.2e})\n")


def cmd_stiffness(args) -> int:
    """FE stiffness of the design's tubes (docs/model.md §8, §11); ``--plain`` checks the solver on uncut tubes."""
    from catr_fab.io.jsonio import dumps
    from catr_fab.pipeline.fe_runs import stiffness_records, stiffness_result
    from catr_fab.physics.fe import plain_json

    robot = load(args)
    out_dir = output_dir(args.output, files=("stiffness.json",)) if args.output else None
    cache = False if args.no_cache else args.cache
    meshes = 3 if args.convergence else 1
    with progress_bar(quiet_run(args), unit="meshes") as bar:
        def progress(name, done, total):
            bar.update(name, done, total, f"{name}: FE solve")

        shown = progress if bar is not None else None
        if args.plain:
            recs = stiffness_records(robot, args.level, cache, shown, args.tube, kind="plain", meshes=meshes,
                                     workers=args.workers)
            out = plain_json(list(recs.values()), args.level)
        else:
            out = stiffness_result(robot, args.level, cache, shown, args.tube, meshes=meshes, workers=args.workers)
    if out_dir is not None:
        from catr_fab.io.atomic import write_text

        write_text(out_dir / "stiffness.json", dumps(out))
    if args.json:
        emit_json(out)
    elif args.plain:
        _print_plain(out)
    else:
        _print_result(out)
    return 0


def register(sub) -> None:
    """Add ``stiffness`` to the parser."""
    sp = sub.add_parser("stiffness", help="finite-element stiffness and peak strain of the cut tubes (docs/stiffness.md)")
    design_arg(sp)
    sp.add_argument("--tube", action="append", metavar="SEGMENT-TUBE",
                    help="solve only this tube, e.g. proximal-outer (repeatable; default: every tube)")
    sp.add_argument("--level", choices=("coarse", "default", "fine"), default="default",
                    help="mesh level: coarse (seconds), default (≈ 6 s for the paper's proximal outer tube), "
                         "fine (a minute)")
    sp.add_argument("--convergence", action="store_true",
                    help="solve the level's ladder of three meshes (the convergence study: observed order and "
                         "Richardson extrapolation; about twice the time) instead of its finest mesh alone")
    sp.add_argument("--workers", type=int, metavar="N",
                    help="processes solving tubes side by side (default: one per core)")
    sp.add_argument("--plain", action="store_true",
                    help="solve the same tubes uncut and compare with E·π/4·(R_o⁴-R_i⁴), E·A and G·J (the solver's check)")
    sp.add_argument("-o", "--output", metavar="DIR", help="also write stiffness.json into DIR")
    sp.add_argument("--cache", metavar="DIR",
                    help="cache folder (default $CATR_FAB_CACHE/stiffness, else ~/.cache/catr_fab/stiffness)")
    sp.add_argument("--no-cache", action="store_true", help="solve without reading or writing the cache")
    sp.add_argument("--json", action="store_true", help="print the stiffness JSON (docs/model.md §8)")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.set_defaults(func=cmd_stiffness)
