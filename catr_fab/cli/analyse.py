"""``catr-fab analyse``: sections, locks, the paper's angle formulas and the design checks."""

from __future__ import annotations

import math

from catr_fab.cli.common import design_arg, emit_json, load

__all__ = ["register", "cmd_analyse"]


def cmd_analyse(args) -> int:
    from catr_fab.validation.analyse import analyse

    from catr_fab.fabrication.checks import fabrication_checks

    from catr_fab.pipeline.fe_runs import elastic_strokes

    robot = load(args)
    result = analyse(robot, extra_checks=fabrication_checks(robot))
    strokes = elastic_strokes(robot, solve=bool(args.fe))
    for seg in result["segments"]:
        seg["elastic_stroke"] = strokes[seg["name"]]
    if args.json:
        emit_json(result)
        return 0
    from rich.console import Console
    from rich.table import Table

    con = Console()
    con.print(f"[bold]{result['design']}[/bold]  (mm, rad; degrees in brackets)")
    for seg in result["segments"]:
        t = Table(title=f"segment {seg['name']}: spine sections (docs/model.md §2)")
        for col in ("tube", "area mm²", "d mm (Eq. 2)", "I_lateral mm⁴", "I_bend mm⁴", "I_annulus mm⁴"):
            t.add_column(col, justify="right")
        for which, s in seg["tubes"].items():
            t.add_row(which, f"{s['area']:.5f}", f"{s['neutral_offset']:.5f}", f"{s['I_lateral']:.4e}",
                      f"{s['I_bend']:.4e}", f"{s['I_annulus']:.4e}")
        con.print(t)
        for direction in ("push", "pull"):
            lk = seg["locks"][direction]
            con.print(
                f"  {direction} lock {lk['theta']:.4f} rad ({math.degrees(lk['theta']):.1f}°) at D_p "
                f"{lk['Dp']:+.3f} mm, set by the {lk['tube']} tube ({lk['mechanism']}); reachable "
                f"{math.degrees(lk['theta_reachable']):.1f}° (lock or stroke)"
            )
        es = seg["elastic_stroke"]
        if es is None:
            con.print("  elastic stroke: the FE of this segment is not in the cache yet (catr-fab analyse --fe "
                      "solves it, ≈ 10–15 s a tube, then cached)")
        else:
            e = es["push"]
            con.print(
                f"  elastic stroke: |D_p| ≤ {e['Dp']:.3f} mm ({math.degrees(e['theta']):.1f}°) before the "
                f"{e['tube']} tube's {e['feature']} reaches its {100 * e['limit']:.2f} % limit (FE); "
                + ("the locks come first" if es["push"]["lock_first"] and es["pull"]["lock_first"] else
                   f"it yields before the locks (push {es['push']['Dp_lock']:+.3f}, pull {es['pull']['Dp_lock']:+.3f} mm)"))
        con.print(
            f"  paper's formulas: θ_up {math.degrees(seg['theta_up']):.1f}° (reached pushing, D_p "
            f"{seg['Dp_for_theta_up']:+.3f} mm), θ_down {math.degrees(seg['theta_down']):.1f}° "
            f"(D_p {seg['Dp_for_theta_down']:+.3f} mm)"
        )
    ct = Table(title="checks")
    ct.add_column("level")
    ct.add_column("id")
    ct.add_column("message", overflow="fold")
    style = {"error": "red", "warning": "yellow", "info": "dim"}
    for c in result["checks"]:
        ct.add_row(f"[{style[c['level']]}]{c['level']}[/]", c["id"], c["message"])
    con.print(ct)
    return 0


def register(sub) -> None:
    """Add this module's subcommands to the parser."""
    sp = sub.add_parser("analyse", help="spine sections, push and pull locks and design checks")
    design_arg(sp)
    sp.add_argument("--json", action="store_true", help="JSON with the docs/model.md §8 keys")
    sp.add_argument("--fe", action="store_true",
                    help="solve the finite elements of tubes not yet in the stiffness cache, for each segment's "
                         "elastic stroke (without it, the stroke is shown when the cache has it, else null)")
    sp.set_defaults(func=cmd_analyse)
