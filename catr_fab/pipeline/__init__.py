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
from typing import Callable

from catr_fab.design.model import Robot
from catr_fab.io.atomic import UMASK, write_text
from catr_fab.pipeline.stages import (  # noqa: F401 - re-exported: the stage functions and their context
    BuildContext,
    json_text,
    stage_analyse,
    stage_kinematics,
    stage_cut,
    stage_job,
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
    OPTIMISE_FALLBACK_MATERIALS,
    BUILD_FRONT,
    IK_LINE,
)

__all__ = ["BuildContext", "STAGES", "FINAL_STAGES", "run_build", "remove_stale_staging", "staging_prefix"]

log = logging.getLogger("catr_fab")


#: ``(name, function)`` in pipeline order.
STAGES: list[tuple[str, Callable[[BuildContext], list[Path]]]] = [
    ("analyse", stage_analyse),
    ("kinematics", stage_kinematics),
    ("cut", stage_cut),
    ("job", stage_job),
    ("tolerance", stage_tolerance),
    ("stiffness", stage_stiffness),
    ("optimise", stage_optimise),
    ("verification", stage_verification),
    ("ik", stage_ik),
    ("pictures", stage_pictures),
    ("report-parts", stage_report_parts),
    ("mesh", stage_mesh),
    ("step", stage_step),
    ("inspect", stage_inspect),
]

#: Stages that consume every other stage's results; they run after :data:`STAGES`.
FINAL_STAGES: list[tuple[str, Callable[[BuildContext], list[Path]]]] = [
    ("inspection", stage_inspection),
    ("report", stage_report),
]


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


#: The stages run in other processes alongside the first one's, per kind of build: each depends
#: only on the design, and no stage of another process reads their results (the final stages,
#: which do, run after all).  ``(stages, shares_imports)``: one process per group, its stages in
#: the group's order; a group that shares imports is forked after :data:`SHARED_IMPORTS`.  The
#: layouts balance the paper design on 2 cores (CPU seconds per process, warm stiffness cache,
#: measured; benchmarks/README.md): without STEP the first process 3.2 (its figures and the
#: report) and the other 2.5; with STEP the first 3.3, the meshes' 2.2 and the STEP process 2.2
#: with the tolerance sweep and the programs, which fit in its time.
LAYOUTS: dict[str, tuple[tuple[tuple[str, ...], bool], ...]] = {
    "default": ((("job", "tolerance", "stiffness", "optimise", "mesh", "inspect"), False),),
    "step": ((("step", "tolerance", "job"), False), (("stiffness", "optimise", "mesh", "inspect"), True)),
}

#: Modules the first process imports before it forks a group that shares imports (the meshes'
#: process needs them too: the optimiser's front figure, the mesh builder), so that the fork
#: shares them instead of each process importing its own (about 0.6 s of CPU, measured).  Only
#: worth it while another process runs: with STEP, the STEP process (which needs none of them)
#: is forked first and works while they load (first build 4.45 s against 4.77 s, median of 5);
#: without STEP the second core would wait (3.86 s against 4.04 s), so the default build does
#: not share.
SHARED_IMPORTS = ("matplotlib.pyplot", "scipy.optimize", "scipy.sparse.linalg", "scipy.spatial", "manifold3d",
                  "shapely")


def _run_in_child(robot: Robot, out: Path, options: dict, stages) -> tuple[dict, list]:
    """Run ``stages`` in this (child) process; return their results without heavy arrays."""
    # One thread: the parent process keeps the other core busy with the other stages.
    ctx = BuildContext(robot=robot, out=out, options={"mesh_workers": 1, **options})
    done = []
    for name, fn in stages:
        t0 = time.perf_counter()
        files = fn(ctx)
        done.append((name, time.perf_counter() - t0, [f.name for f in files]))
    results = dict(ctx.results)
    if "mesh" in results:  # the meshes themselves stay here; the report draws its own coarse ones
        results["mesh"] = {k: v for k, v in results["mesh"].items() if k != "meshes"}
    return results, done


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
    ctx = BuildContext(robot=robot, out=tmp, options=dict(options or {}))
    stages = []

    def record(name, dt, files):
        stages.append({"stage": name, "seconds": round(dt, 4), "files": sorted(f.name for f in files)})
        if progress is not None:
            progress(name, dt)

    try:
        import multiprocessing

        named = dict(STAGES)
        layout = LAYOUTS["step" if ctx.options.get("step") else "default"]
        groups = [([(n, named[n]) for n in g if n in named], shares) for g, shares in layout]
        groups = [(g, shares) for g, shares in groups if g]
        away = {n for g, _ in groups for n, _ in g}
        foreground = [(n, f) for n, f in STAGES if n not in away]
        pools, futures = [], []
        if groups and ctx.options.get("parallel", True) and "fork" in multiprocessing.get_all_start_methods():
            # The mesh and STEP stages are independent of the others and heavy: run them in other
            # processes while this one runs the rest (the build's ≤ 5 s bar, benchmarks/README.md
            # "Build end to end").  "fork", not "spawn": a spawned child re-imports the caller's
            # __main__ (a script without a main guard, or stdin, breaks) and pays every import again.
            # One pool per group: a fork pool starts its workers at the first submit, and a sharing
            # group must start after the imports.
            import importlib
            from concurrent.futures import ProcessPoolExecutor

            imported = False
            for g, shares in sorted(groups, key=lambda item: item[1]):   # the sharing groups last
                if shares and not imported:
                    for module in SHARED_IMPORTS:
                        importlib.import_module(module)
                    imported = True
                pools.append(ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")))
                futures.append(pools[-1].submit(_run_in_child, ctx.robot, ctx.out, ctx.options, g))
        else:
            foreground = list(STAGES)
        try:
            for name, fn in foreground:
                t0 = time.perf_counter()
                files = fn(ctx)
                record(name, time.perf_counter() - t0, files)
            for future in futures:
                child_results, child_stages = future.result()
                ctx.results.update(child_results)
                for name, dt, names in child_stages:
                    record(name, dt, [tmp / n for n in names])
        finally:
            for pool in pools:
                pool.shutdown(wait=True, cancel_futures=True)
        for name, fn in FINAL_STAGES:
            t0 = time.perf_counter()
            files = fn(ctx)
            record(name, time.perf_counter() - t0, files)
        order = {n: k for k, (n, _) in enumerate(STAGES + FINAL_STAGES)}
        stages.sort(key=lambda s: order.get(s["stage"], len(order)))
        files = sorted(p for p in tmp.rglob("*") if p.is_file())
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
