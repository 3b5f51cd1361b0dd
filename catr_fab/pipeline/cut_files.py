"""Write a cut job: ``<segment>-<tube>.dxf/.svg`` and ``cutlist.json`` (docs/files.md "Laser files").

Every file is written atomically (:mod:`catr_fab.io.atomic`); the pattern is planned and
checked in full before the first file is written, so a design that cannot be cut leaves the
folder untouched.
"""

from __future__ import annotations

from pathlib import Path

from catr_fab.fabrication.plan import FORMATS, CutPlan, cutlist, plan_cut
from catr_fab.design.model import Robot
from catr_fab.io.atomic import write_bytes, write_text
from catr_fab.io.jsonio import dumps

__all__ = ["write_cut", "cutlist_json", "job_times"]


def job_times(robot: Robot, mode: str = "outline", kerf: float | None = None) -> dict:
    """Per tube: the default tube-laser profile's time and cost of cutting it (docs/job.md "Time and cost").

    The same plan ``catr-fab job`` writes; a tube the profile cannot cut (its kerf too wide for
    the slit) gets ``{"machine", "error"}`` instead of failing the cut list.
    """
    from catr_fab.fabrication.job import job_summary, plan_tube
    from catr_fab.fabrication.pattern import PatternError
    from catr_fab.io.machine_toml import load_machine

    machine = load_machine()
    out = {}
    for seg, which, _tube in robot.tubes():
        name = f"{seg.name}-{which}"
        try:
            s = job_summary(plan_tube(seg, which, machine, mode=mode, kerf=kerf))
        except PatternError as exc:
            out[name] = {"machine": machine.name, "error": str(exc)}
            continue
        out[name] = {"machine": machine.name, **{k: s[k] for k in (
            "mode", "kerf", "pierces", "cut_length", "laser_on_seconds", "total_seconds", "cost", "currency",
            "order_text")}}
    return out


def cutlist_json(data: dict) -> str:
    return dumps(data)


def write_cut(robot: Robot, out: str | Path, formats=FORMATS, mode: str = "outline",
              kerf: float | None = None, rotary: bool = False) -> tuple[list[Path], dict, CutPlan]:
    """Plan, check and write every tube's laser files and ``cutlist.json`` into ``out``.

    Returns ``(files written, cut-list dict, plan)``.  Raises
    :class:`~catr_fab.fabrication.pattern.PatternError` (bad input, exit status 2) before writing anything
    when a slit cannot be built or a fabrication check is an error.
    """
    from catr_fab.io.dxf import dxf_bytes
    from catr_fab.io.svg import svg_text

    out = Path(out)
    plan = plan_cut(robot, mode=mode, kerf=kerf, rotary=rotary)
    written: list[Path] = []
    names: dict[str, list[str]] = {}
    for tp in plan.tubes:
        stem = tp.sheet.name
        names[stem] = []
        if "dxf" in formats:
            written.append(write_bytes(out / f"{stem}.dxf", dxf_bytes(tp.sheet)))
            names[stem].append(f"{stem}.dxf")
        if "svg" in formats:
            written.append(write_text(out / f"{stem}.svg", svg_text(tp.sheet)))
            names[stem].append(f"{stem}.svg")
    data = cutlist(robot, plan, names, job_times(robot, mode=mode, kerf=kerf))
    written.append(write_text(out / "cutlist.json", cutlist_json(data)))
    return written, data, plan
