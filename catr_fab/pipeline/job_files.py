"""A design's rotary tube-laser programs written: ``<segment>-<tube>.nc`` and ``job.json`` (docs/job.md).

Plans every tube first (:mod:`catr_fab.fabrication.job`; a tube that cannot be cut leaves the
folder untouched), then writes each program (:func:`catr_fab.io.gcode.program_text`) and the
summary atomically.
"""

from __future__ import annotations

from pathlib import Path

from catr_fab.design.model import Robot
from catr_fab.fabrication.job import OPERATOR_SETS, job_summary, plan_job
from catr_fab.fabrication.machine import Machine
from catr_fab.io.atomic import write_text
from catr_fab.io.gcode import TIME_MODEL, job_json, program_text

__all__ = ["write_job"]


def write_job(robot: Robot, out_dir: str | Path, machine: Machine | str | Path | None = None,
              mode: str = "outline", kerf: float | None = None) -> tuple[list[Path], dict]:
    """Plan, write every tube's ``<segment>-<tube>.nc`` and ``job.json`` into ``out_dir``.

    ``machine`` is a :class:`Machine`, a profile path, or None for the default profile.  Returns
    ``(files written, job.json content)``.  Raises :class:`~catr_fab.errors.InputError` (a bad
    profile, an output folder that cannot be written) or ``PatternError`` (a tube that cannot be
    cut) before writing anything.
    """
    from catr_fab.io.machine_toml import load_machine
    from catr_fab.io.paths import output_dir

    if not isinstance(machine, Machine):
        machine = load_machine(machine)
    jobs = plan_job(robot, machine, mode=mode, kerf=kerf)
    out = output_dir(out_dir, files=tuple(f"{j.name}.nc" for j in jobs) + ("job.json",))
    files: list[Path] = []
    tubes = []
    for j in jobs:
        name = f"{j.name}.nc"
        files.append(write_text(out / name, program_text(j, robot.name)))
        tubes.append(job_summary(j, name))
    data = {
        "design": robot.name,
        "machine": machine.as_dict(),
        "units": "mm, mm/min, s, deg for the rotary axis",
        "coordinates": (f"{machine.axial} axial from the tube's base end; {machine.rotary} = "
                        f"{'' if machine.rotary_sign > 0 else '-'}360 Y/(pi OD) + {machine.rotary_zero:g} deg, "
                        "Y = arc length on the outer surface from the tube's own spine centreline"),
        "time_model": TIME_MODEL,
        "operator_must_set": list(OPERATOR_SETS),
        "tubes": tubes,
        "total_seconds": sum(t["total_seconds"] for t in tubes),
        "total_cost": (None if machine.rate_per_hour is None else sum(t["cost"] for t in tubes)),
    }
    files.append(write_text(out / "job.json", job_json(data)))
    return files, data
