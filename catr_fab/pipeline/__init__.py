"""The pipeline that ``catr-fab build`` runs (docs/model.md §8.2, §8.3).

Stages run in order into a fresh temporary folder next to the destination; only when every
stage succeeded is the folder swapped into place, so a failure leaves the previous complete
output untouched.  ``manifest.json`` lists every file with its sha256, the catr_fab version and
the resolved design.  Each stage is a function ``stage(ctx) -> list[Path]`` that returns the
files it wrote.  The temporary folder's name carries the build's pid, so that a build killed
outright (SIGKILL) leaves nothing for ever: the next build of the same output removes it
(:func:`remove_stale_staging`).  Every JSON file goes through :func:`catr_fab.io.jsonio.dumps`.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import tempfile
import time
from pathlib import Path

from catr_fab.design.model import Robot
from catr_fab.io.atomic import UMASK, write_text
from catr_fab.pipeline.layout import Stage, check_declarations, plan
from catr_fab.pipeline.shop_files import stage_shop
from catr_fab.pipeline.stages import (  # noqa: F401 - re-exported: the stage functions and their context
    BuildContext,
    json_text,
    stage_analyse,
    stage_kinematics,
    stage_cut,
    stage_job,
    stage_drawing,
    stage_tolerance,
    stage_stiffness,
    stage_verification,
    stage_optimise,
    stage_ik,
    stage_report_parts,
    stage_pictures,
    stage_report,
    stage_mesh,
    stage_step,
    stage_inspect,
    stage_inspection,
    stage_limits,
    OPTIMISE_FALLBACK_MATERIALS,
    BUILD_FRONT,
    IK_LINE,
)
from catr_fab.pipeline.view import stage_view, stage_view_cells
from catr_fab.pipeline.verification_file import stage_verification_file
from catr_fab.pipeline.loads_files import stage_loads

__all__ = ["BuildContext", "Stage", "STAGES", "FINAL_STAGES", "RESULTS", "run_build", "workers_of",
           "remove_stale_staging", "staging_prefix"]

log = logging.getLogger("catr_fab")


#: Every result key a stage leaves (``BuildResult`` reads them; docs/architecture.md, pipeline).
RESULTS = ("analyse", "paper", "kinematics", "cut", "job", "tolerance", "stiffness", "optimise", "verification",
           "workspace", "workspace_points", "statics", "ik", "mesh_pictures", "report_parts", "mesh", "step",
           "inspect", "view_cells", "view", "loads")

#: The STEP stage's cost with a warm STEP cache (the files are read back); a tube not in the
#: cache takes seconds.
STEP_COST = 0.15

#: The stages in pipeline order, with what each reads and writes and its cost: seconds of the
#: paper design with warm caches (the figure cache included), the median of three builds on two
#: processes, each stage's first imports included (benchmarks/README.md "Build end to end").
STAGES: list[Stage] = [
    Stage("analyse", stage_analyse, writes=("analyse", "paper"), cost=0.02),
    Stage("kinematics", stage_kinematics, reads=("analyse",), writes=("kinematics",), cost=0.01),
    Stage("cut", stage_cut, writes=("cut",), cost=1.1),
    Stage("job", stage_job, writes=("job",), cost=0.3),
    Stage("drawing", stage_drawing, cost=0.12),
    Stage("tolerance", stage_tolerance, writes=("tolerance",), cost=0.4),
    # cold: the four tubes of the paper design, 11.5-13 CPU seconds in the solving processes (16
    # before OMP_THREAD_LIMIT, catr_fab.pipeline.fe_worker)
    Stage("stiffness", stage_stiffness, writes=("stiffness",), cost=0.3, cold_cost=13.0),
    # joins the stiffness group (it reads its records); cold: the rod's sweeps and Table IV set-ups on
    # two processes, 2.8 CPU s, and the report's compliance figure, 0.5 (benchmarks/README.md "Rod load cases")
    Stage("loads", stage_loads, reads=("stiffness",), writes=("loads",), cost=0.05, cold_cost=3.3),
    Stage("optimise", stage_optimise, writes=("optimise",), cost=1.0),
    Stage("verification", stage_verification, writes=("verification", "workspace", "workspace_points", "statics"),
          cost=0.45),
    Stage("ik", stage_ik, writes=("ik",), cost=0.25),
    Stage("pictures", stage_pictures, writes=("mesh_pictures",), cost=0.1),
    Stage("view-cells", stage_view_cells, writes=("view_cells",), cost=0.08),
    Stage("report-parts", stage_report_parts, reads=("analyse", "paper", "kinematics", "cut", "tolerance",
                                                     "verification", "workspace", "workspace_points", "statics",
                                                     "ik", "mesh_pictures"),
          writes=("report_parts",), cost=0.1),
    Stage("mesh", stage_mesh, writes=("mesh",), cost=1.15),
    Stage("step", stage_step, writes=("step",), cost=STEP_COST, opt_in="step"),
    Stage("inspect", stage_inspect, reads=("mesh",), writes=("inspect",), cost=0.65),
]

#: Stages that consume every other stage's results; they run after :data:`STAGES`, here.
FINAL_STAGES: list[Stage] = [
    Stage("limits", stage_limits, reads=("kinematics", "stiffness"), final=True),
    Stage("inspection", stage_inspection, reads=("inspect", "step"), writes=("inspect",), final=True),
    Stage("verification-file", stage_verification_file, reads=("verification", "workspace", "statics", "loads"),
          final=True),
    Stage("shop", stage_shop, reads=("job",), final=True),
    Stage("view", stage_view, reads=("kinematics", "stiffness", "view_cells"), writes=("view",), final=True),
    Stage("report", stage_report, reads=RESULTS, final=True),
]


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _run_stage(stage: Stage, robot: Robot, out: Path, options: dict, results: dict) -> tuple[list[Path], float]:
    """Run ``stage`` with its declared reads of ``results``; add what it wrote; ``(files, seconds)``."""
    given = {k: results[k] for k in stage.reads if k in results}
    ctx = BuildContext(robot=robot, out=out, options=options, results=dict(given))
    t0 = time.perf_counter()
    files = stage.run(ctx)
    dt = time.perf_counter() - t0
    check_declarations(stage, given, ctx.results)
    results.update({k: ctx.results[k] for k in stage.writes if k in ctx.results})
    return files, dt


def _run_in_child(robot: Robot, out: Path, options: dict, names: tuple[str, ...]) -> tuple[dict, list]:
    """Run the stages ``names`` in this (child) process; return their results without heavy arrays."""
    named = {s.name: s for s in STAGES}
    # One thread: the other processes keep the other cores busy.
    options = {**options, "mesh_workers": 1}
    results: dict = {}
    done = []
    for name in names:
        files, dt = _run_stage(named[name], robot, out, options, results)
        done.append((name, dt, [f.name for f in files]))
    return results, done


def workers_of(options: dict) -> int:
    """Processes the build may use: ``options["workers"]``, else one per core (``os.cpu_count()``);
    one when ``options["parallel"]`` is false or the platform cannot fork."""
    import multiprocessing

    if not options.get("parallel", True) or "fork" not in multiprocessing.get_all_start_methods():
        return 1
    return max(1, int(options.get("workers") or os.cpu_count() or 1))


#: Kinds of hidden folder a build keeps beside its output: ``building`` while the stages fill it,
#: ``old`` for the previous output during the swap.
STAGING_KINDS = ("building", "old")


def _host_tag() -> str:
    """Eight hex digits naming this host, so that a shared folder's other hosts' pids are never judged here."""
    import socket
    import zlib

    return f"{zlib.crc32(socket.gethostname().encode('utf-8')):08x}"


def staging_prefix(dest: Path, kind: str = "building", pid: int | None = None) -> str:
    """Name prefix of the staging folders for ``dest``: ``.<name>.<kind>.<pid>-<host>.``.

    ``pid`` defaults to this process's.  :func:`tempfile.mkdtemp` appends its random suffix.  The
    pid lets a later build tell a folder left by a killed build (its pid is gone) from one a live
    build is still filling; the host tag keeps a shared folder's other hosts out of the judgement.
    """
    return f".{dest.name}.{kind}.{os.getpid() if pid is None else pid}-{_host_tag()}."


def _pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host (signal 0 checks without sending anything)."""
    if pid <= 0:  # 0 and negatives address process groups, not one process: never ours
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):  # another user's live process, or not a pid
        return True
    return True


def remove_stale_staging(dest: Path) -> list[Path]:
    """Remove the staging folders of ``dest`` whose build process is gone; return what was removed.

    A build killed with SIGKILL (or a power cut) cannot clean up, so the next build of the same
    output does it.  Only folders named by :func:`staging_prefix` for this ``dest`` and this host
    are considered, and one is removed only when its pid is not alive: a concurrent build's
    folder, another output's, or one of another host on a shared folder is never touched.  A pid
    reused by an unrelated process keeps its folder until that process ends (safe side).
    """
    import re

    kinds = "|".join(STAGING_KINDS)
    pattern = re.compile(rf"\.{re.escape(dest.name)}\.(?:{kinds})\.(\d{{1,10}})-{_host_tag()}\.[A-Za-z0-9_]+")
    try:
        entries = list(dest.parent.iterdir())
    except OSError:
        return []
    removed = []
    for entry in entries:
        m = pattern.fullmatch(entry.name)
        if m is None or entry.is_symlink() or not entry.is_dir() or _pid_alive(int(m.group(1))):
            continue
        shutil.rmtree(entry, ignore_errors=True)
        log.info("removed %s, left by build process %s that no longer runs", entry, m.group(1))
        removed.append(entry)
    return removed


def _check_destination(dest: Path) -> None:
    """Refuse a ``dest`` the swap would destroy: a file, a link, or a folder that is not a build output."""
    from catr_fab.errors import InputError
    from catr_fab.io.paths import check_parent

    if not dest.name:
        raise InputError(f"-o {dest}: a build output must be a named folder, not the file-system root")
    if dest.is_symlink():
        raise InputError(f"-o {dest}: is a symbolic link; give the folder itself")
    if dest.exists():
        if not dest.is_dir():
            raise InputError(f"-o {dest}: exists and is not a folder (a build output is a folder)")
        if not (dest / "manifest.json").is_file() and any(dest.iterdir()):
            raise InputError(f"-o {dest}: a folder that is not a catr-fab build output (no manifest.json) and "
                             "not empty; a build replaces its output whole, so give a new or empty folder")
    check_parent(dest, f"-o {dest}")


def run_build(robot: Robot, dest: Path, options: dict | None = None, progress=None) -> dict:
    """Run every stage into a temporary folder and swap it into ``dest`` (docs/model.md §8).

    ``progress(name, seconds)`` is called after each stage.  Returns the summary dict
    (stages run with their seconds and files, destination).  Raises
    :class:`~catr_fab.errors.InputError` before any work when ``dest`` cannot be a build output
    (a file, or a non-empty folder without ``manifest.json``).  Staging folders of earlier builds
    of ``dest`` that were killed are removed first (:func:`remove_stale_staging`).
    """
    from catr_fab import __version__
    from catr_fab.io.design_toml import dumps_design

    given = Path(dest)
    dest = Path(os.path.abspath(given))  # "-o ." names the folder; abspath keeps symbolic links visible
    _check_destination(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(dest)
    tmp = Path(tempfile.mkdtemp(prefix=staging_prefix(dest), dir=dest.parent))
    options = dict(options or {})
    results: dict = {}
    stages = []

    def record(name, dt, files):
        stages.append({"stage": name, "seconds": round(dt, 4), "files": sorted(f.name for f in files)})
        if progress is not None:
            progress(name, dt)

    try:
        import multiprocessing

        workers = workers_of(options)
        if "stiffness_cold" not in options:
            from catr_fab.pipeline.fe_runs import all_cached

            options["stiffness_cold"] = not all_cached(robot, options.get("stiffness_level", "default"),
                                                       options.get("stiffness_cache"),
                                                       3 if options.get("convergence") else 1)
        # a design whose FE is not cached has never had its rod load cases solved either
        options.setdefault("loads_cold", options["stiffness_cold"])
        layout = plan(STAGES, workers, options)
        pools, futures = [], []
        home_options = {"mesh_workers": max(1, workers - len(layout.away)), **options}
        if layout.away:
            # Each group of stages that is independent of the others runs in a process of its own
            # while this one runs its stages (the build's ≤ 5 s bar, benchmarks/README.md "Build end
            # to end").  "fork", not "spawn": a spawned child re-imports the caller's __main__ (a
            # script without a main guard, or stdin, breaks) and pays every import again.
            from concurrent.futures import ProcessPoolExecutor

            for group in layout.away:
                pools.append(ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")))
                futures.append(pools[-1].submit(_run_in_child, robot, tmp, options, tuple(s.name for s in group)))
        try:
            for stage in layout.home:
                files, dt = _run_stage(stage, robot, tmp, home_options, results)
                record(stage.name, dt, files)
            for future in futures:
                child_results, child_stages = future.result()
                results.update(child_results)
                for name, dt, names in child_stages:
                    record(name, dt, [tmp / n for n in names])
        finally:
            for pool in pools:
                pool.shutdown(wait=True, cancel_futures=True)
        for stage in FINAL_STAGES:
            files, dt = _run_stage(stage, robot, tmp, home_options, results)
            record(stage.name, dt, files)
        order = {s.name: k for k, s in enumerate(STAGES + FINAL_STAGES)}
        stages.sort(key=lambda s: order.get(s["stage"], len(order)))
        # sorted by the path as written (posix text), so shop/… and shop-….zip keep one order
        files = sorted((p for p in tmp.rglob("*") if p.is_file()), key=lambda p: p.relative_to(tmp).as_posix())
        manifest = {
            "catr_fab_version": __version__,
            "design": robot.name,
            "stages": [s["stage"] for s in stages],
            "files": [{"path": p.relative_to(tmp).as_posix(), "sha256": _sha256(p), "bytes": p.stat().st_size}
                      for p in files],
            "resolved_design": dumps_design(robot),
        }
        write_text(tmp / "manifest.json", json_text(manifest), durable=False)
        # mkdtemp creates 0700; a build output is an ordinary folder (0777 minus the umask).
        os.chmod(tmp, 0o777 & ~UMASK)
        # Swap: move the old output aside, move the new one in, then delete the old one.
        old = None
        if dest.exists():
            old = Path(tempfile.mkdtemp(prefix=staging_prefix(dest, "old"), dir=dest.parent))
            os.rmdir(old)
            os.replace(dest, old)
        os.replace(tmp, dest)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {"design": robot.name, "output": str(given), "stages": stages}
