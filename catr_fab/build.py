"""The pipeline that ``catr-fab build`` runs (SPEC §8; issue 7).

Stages run in order into a fresh temporary folder next to the destination; only when every
stage succeeded is the folder swapped into place, so a failure leaves the previous complete
output untouched.  ``manifest.json`` lists every file with its sha256, the catr_fab version and
the resolved design.  Each stage is a function ``stage(ctx) -> list[Path]`` that returns the
files it wrote.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .design import Robot

__all__ = ["BuildContext", "STAGES", "FINAL_STAGES", "run_build"]

log = logging.getLogger("catr_fab")


@dataclass
class BuildContext:
    robot: Robot
    out: Path  # the temporary folder being filled
    options: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict)


def _json(data) -> str:
    return json.dumps(data, indent=2, sort_keys=False, ensure_ascii=False) + "\n"


def stage_analyse(ctx: BuildContext) -> list[Path]:
    from .analysis import analyse
    from .io.design_toml import dumps_design

    result = analyse(ctx.robot)
    ctx.results["analyse"] = result
    (ctx.out / "analysis.json").write_text(_json(result), "utf-8")
    (ctx.out / "design.toml").write_text(dumps_design(ctx.robot), "utf-8")
    return [ctx.out / "analysis.json", ctx.out / "design.toml"]


def stage_kinematics(ctx: BuildContext) -> list[Path]:
    from .kinematics import ACTUATION_COLUMNS, RobotModel

    model = RobotModel.from_design(ctx.robot)
    data = {
        "model": model.to_dict(),
        "conventions": {
            "units": "mm, rad",
            "actuation_columns": list(ACTUATION_COLUMNS[: model.n_inputs]),
            "D_p": "> 0 pushes the inner tube (bends toward the outer tube's spine, Psi = 0); < 0 pulls (Psi = pi)",
            "alpha": "theta_M + Psi, measured in the frame transported without twist (closing R_z(-alpha) kept; SPEC §6)",
            "retracted_distal": "while q_d < 0, alpha_d = alpha_p",
            "pointing_direction": "third column of the tip rotation (O3Z3)",
        },
        "equations": {
            "bendable_lengths": "Eq. 1: pulled L_o = L, L_i = L - |D_p|; pushed L_i = L, L_o = L - |D_p|",
            "neutral_offset": "Eq. 2 (SPEC §2 erratum): d = 4 sin(beta/2) (R_o^3 - R_i^3) / (3 beta (R_o^2 - R_i^2))",
            "bending_angle": "Eq. 3: theta = |D_p| / (d_o + d_i)",
            "backbone_length": "Eq. 4: pushed L_b = L_o + theta d_o; pulled L_b = L_i + theta d_i",
            "tip": "Eq. 5: (L_b/theta) [(1-cos theta) cos alpha, (1-cos theta) sin alpha, sin theta]",
            "chain": "T_z(q) R_z(alpha) T_x(r) R_y(theta) T_x(-r) R_z(-alpha), r = L_b/theta (SPEC §6)",
        },
    }
    (ctx.out / "kinematics.json").write_text(_json(data), "utf-8")
    return [ctx.out / "kinematics.json"]


def stage_report(ctx: BuildContext) -> list[Path]:
    from .report.render import render_report

    html = render_report(ctx.robot, ctx.results)
    (ctx.out / "report.html").write_text(html, "utf-8")
    return [ctx.out / "report.html"]


#: ``(name, function)`` in pipeline order.
STAGES: list[tuple[str, Callable[[BuildContext], list[Path]]]] = [
    ("analyse", stage_analyse),
    ("kinematics", stage_kinematics),
]

#: Stages that consume every other stage's results; they run after :data:`STAGES`.
FINAL_STAGES: list[tuple[str, Callable[[BuildContext], list[Path]]]] = [
    ("report", stage_report),
]


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def run_build(robot: Robot, dest: Path, options: dict | None = None, progress=None) -> dict:
    """Run every stage into a temporary folder and swap it into ``dest`` (SPEC §8).

    ``progress(name, seconds)`` is called after each stage.  Returns the summary dict
    (stages run with their seconds and files, destination).
    """
    from . import __version__
    from .io.design_toml import dumps_design

    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.building.", dir=dest.parent))
    ctx = BuildContext(robot=robot, out=tmp, options=dict(options or {}))
    stages = []
    try:
        for name, fn in STAGES + FINAL_STAGES:
            t0 = time.perf_counter()
            files = fn(ctx)
            dt = time.perf_counter() - t0
            stages.append({"stage": name, "seconds": round(dt, 4), "files": sorted(f.name for f in files)})
            if progress is not None:
                progress(name, dt)
        files = sorted(p for p in tmp.rglob("*") if p.is_file())
        manifest = {
            "catr_fab_version": __version__,
            "design": robot.name,
            "stages": [s["stage"] for s in stages],
            "files": [{"path": p.relative_to(tmp).as_posix(), "sha256": _sha256(p), "bytes": p.stat().st_size}
                      for p in files],
            "resolved_design": dumps_design(robot),
        }
        (tmp / "manifest.json").write_text(_json(manifest), "utf-8")
        # mkdtemp creates 0700; a build output is an ordinary folder (0777 minus the umask).
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)
        # Swap: move the old output aside, move the new one in, then delete the old one.
        old = None
        if dest.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{dest.name}.old.", dir=dest.parent))
            os.rmdir(old)
            os.replace(dest, old)
        os.replace(tmp, dest)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {"design": robot.name, "output": str(dest), "stages": stages}
