"""The FE stiffness of a design: each tube read from the cache or solved and cached (docs/stiffness.md §6).

:mod:`catr_fab.physics.fe` solves, :mod:`catr_fab.io.stiffness_cache` knows the keys and the
files; this module joins the two for ``catr-fab stiffness`` and the build's ``stiffness`` stage.
"""

from __future__ import annotations

import logging
from pathlib import Path

from catr_fab.design.model import Robot, Tube
from catr_fab.io.stiffness_cache import default_cache_dir, read_record, tube_key, write_record

__all__ = ["tube_record", "tube_records", "stiffness_records", "all_cached", "segment_strain", "stiffness_result", "stiffness_report", "elastic_strokes",
           "tolerance_factors"]

log = logging.getLogger("catr_fab")


def _folder(cache_dir) -> Path | None:
    return None if cache_dir is False else Path(cache_dir) if cache_dir is not None else default_cache_dir()


def _one_mesh(rec: dict) -> dict:
    """A ladder's record as its finest mesh alone would give it: the same solve, so the same values."""
    out = dict(rec)
    out["meshes"] = 1
    out["levels"] = rec["levels"][-1:]
    out["observed_order"] = None
    out["observed_orders"] = {k: None for k in rec["observed_orders"]}
    out["extrapolated"] = {k: None for k in rec["extrapolated"]}
    return out


def _cached(folder: Path | None, tube: Tube, length: float, level: str, kind: str, meshes: int) -> dict | None:
    """The cached record, or ``None``.  A one-mesh request is also met by the ladder's record."""
    if folder is None:
        return None
    rec = read_record(folder, tube_key(tube, length, level, kind, meshes))
    if rec is None and meshes == 1:
        rec = read_record(folder, tube_key(tube, length, level, kind, 3))
        rec = None if rec is None else _one_mesh(rec)
    return rec


def _store(folder: Path | None, tube: Tube, length: float, level: str, kind: str, meshes: int, rec: dict) -> None:
    if folder is None:
        return
    try:
        write_record(folder, tube_key(tube, length, level, kind, meshes), rec)   # write_bytes makes the folder
    except OSError as exc:
        # A cache that cannot be written (read-only, full) costs time next run, never this run.
        log.warning("stiffness cache %s not written (%s)", folder, exc)


class _Worker:
    """One solving process (:mod:`catr_fab.pipeline.fe_worker`), asked one job at a time through
    the binary streams ``send`` and ``receive``; ``proc`` the :class:`subprocess.Popen` of the
    first process (the others are its forked children)."""

    def __init__(self, send, receive, proc=None):
        self.send, self.receive, self.proc = send, receive, proc

    def ask(self, job) -> dict:
        import pickle

        from catr_fab.errors import CatrFabError

        pickle.dump(job, self.send, protocol=pickle.HIGHEST_PROTOCOL)
        self.send.flush()
        try:
            status, value = pickle.load(self.receive)
        except EOFError:
            status = None if self.proc is None else self.proc.poll()
            how = "a forked solver" if self.proc is None else "still running" if status is None else f"exit status {status}"
            raise CatrFabError(f"stiffness: the process solving {job[0]} ended without an answer ({how})") from None
        if status == "error":
            raise value
        return value

    def close(self) -> None:
        """End its input (it ends at the end of its input)."""
        self.send.close()


def _start_workers(n: int) -> tuple[list[_Worker], object]:
    """``n`` solving processes: one fresh interpreter, which forks the other ``n − 1`` once it has
    imported what a solve needs (:mod:`catr_fab.pipeline.fe_worker`); ``(workers, Popen)``."""
    import os
    import subprocess
    import sys

    import catr_fab
    from catr_fab.pipeline.fe_worker import worker_env

    env = worker_env(os.environ)
    # the child imports the same catr_fab as this process, installed or not: its root first on
    # PYTHONPATH, and -P keeps -m from putting the working folder (another checkout?) before it
    root = str(Path(catr_fab.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([root] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    mine, theirs = [], []
    for _ in range(n - 1):
        job_r, job_w = os.pipe()
        ans_r, ans_w = os.pipe()
        mine.append((job_w, ans_r))
        theirs.append((job_r, ans_w))
    try:
        proc = subprocess.Popen([sys.executable, "-P", "-m", "catr_fab.pipeline.fe_worker",
                                 *(f"{r},{w}" for r, w in theirs)],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env,
                                pass_fds=[fd for pair in theirs for fd in pair])
    finally:
        for pair in theirs:
            for fd in pair:
                os.close(fd)
    workers = [_Worker(proc.stdin, proc.stdout, proc)]
    workers += [_Worker(os.fdopen(w, "wb"), os.fdopen(r, "rb")) for w, r in mine]
    return workers, proc


def _solve_all(jobs: list, workers: int, progress=None, finished=None, meanwhile=None):
    """Yield ``(job, record)`` for every job, in the order of ``jobs``.

    ``finished(job, record)`` is called as each job is answered (the cache is written then, while
    the other tubes are still being solved); ``meanwhile()`` once every job is handed out, in this
    thread, which otherwise only waits.

    The tubes are solved side by side, up to ``workers`` at a time, each job in one of ``workers``
    processes: a fresh interpreter and its forked children (:mod:`catr_fab.pipeline.fe_worker`,
    which says why not ``multiprocessing``):
    CHOLMOD holds the GIL, so threads alone would gain nothing (docs/stiffness.md §3), and the
    meshing and assembly are Python too.  A thread per process hands it its jobs, in the order
    given (largest first).  Each solves with one BLAS thread (:func:`~catr_fab.pipeline.fe_worker.solve`), so the
    records are the same to the bit whatever the number of processes or cores.
    """
    if not jobs:
        return
    import queue
    from concurrent.futures import ThreadPoolExecutor, as_completed

    procs, first = _start_workers(max(1, min(workers, len(jobs))))
    idle: queue.Queue = queue.Queue()
    for w in procs:
        idle.put(w)

    def run(job):
        w = idle.get()
        try:
            return w.ask(job)
        finally:
            idle.put(w)

    try:
        with ThreadPoolExecutor(len(procs)) as pool:
            futures = [pool.submit(run, job) for job in jobs]
            if meanwhile is not None:
                meanwhile()
            for fut in as_completed(futures):
                job = jobs[futures.index(fut)]
                rec = fut.result()
                if finished is not None:
                    finished(job, rec)
                if progress is not None:
                    progress(job[0], job[5], job[5])
            records = [f.result() for f in futures]
    finally:
        for w in procs:
            w.close()
        first.wait()  # it waits for its forked children
        for w in procs[1:]:
            w.receive.close()
    yield from zip(jobs, records)


def _workers(workers) -> int:
    import os

    return max(1, int(workers)) if workers is not None else max(1, os.cpu_count() or 1)


def _records(jobs: list, level: str, kind: str, meshes: int, cache_dir, progress, solve: bool,
             workers, meanwhile=None) -> dict[str, dict | None]:
    """Per job ``(name, tube, length)``: the record from the cache, else solved (side by side) and cached
    (``meanwhile``: see :func:`_solve_all`)."""
    folder = _folder(cache_dir)
    out: dict[str, dict | None] = {}
    todo = []
    for name, tube, length in jobs:
        rec = _cached(folder, tube, length, level, kind, meshes)
        if rec is not None:
            rec["name"] = name
            rec["cached"] = True
            if progress is not None:
                progress(name, meshes, meshes)
        elif solve:
            todo.append((name, tube, length, level, kind, meshes))
        out[name] = rec
    # largest tube first: the processes finish together more nearly
    todo.sort(key=lambda job: -job[1].od)

    def store(job, rec):
        _store(folder, job[1], job[2], level, kind, meshes, rec)

    for job, rec in _solve_all(todo, _workers(workers), progress, store, meanwhile):
        name = job[0]
        rec["cached"] = False
        out[name] = rec
    return out


def tube_record(tube: Tube, length: float, level: str = "default", *, name: str = "tube", kind: str = "cut",
                cache_dir=None, progress=None, solve: bool = True, meshes: int = 1) -> dict | None:
    """The FE record of one tube (:func:`catr_fab.physics.fe.tube_stiffness`), from the cache if there.

    ``record["cached"]`` says whether it was read (True) or solved now (False).  With
    ``solve=False`` a tube that is not in the cache gives ``None`` instead of a solve.
    ``meshes``: 1, the level's finest mesh (also read from a cached ladder), or 3, the ladder.
    """
    return _records([(name, tube, length)], level, kind, meshes, cache_dir, progress, solve, 1)[name]


def tube_records(jobs: list, level: str = "default", cache_dir=None, progress=None, workers=None) -> dict[str, dict]:
    """Per job ``(name, tube, length)`` its FE record (cut, the level's finest mesh), from the cache
    or solved side by side and cached: :func:`tube_record` for many tubes at once."""
    return _records(jobs, level, "cut", 1, cache_dir, progress, True, workers)


def _selected(robot: Robot, tubes):
    from catr_fab.errors import InputError
    from catr_fab.physics.fe.summary import tube_name

    names = [tube_name(seg, which) for seg, which, _ in robot.tubes()]
    if tubes is None:
        return names
    tubes = [tubes] if isinstance(tubes, str) else list(tubes)
    bad = [t for t in tubes if t not in names]
    if bad:
        raise InputError(f"--tube = {bad[0]!r}: no such tube; expected one of {', '.join(names)}")
    return tubes


def stiffness_records(robot: Robot, level: str = "default", cache_dir=None, progress=None, tubes=None,
                      kind: str = "cut", meshes: int = 1, workers=None, solve: bool = True,
                      meanwhile=None) -> dict[str, dict | None]:
    """FE records of the robot's tubes (or of ``tubes``, names like ``proximal-outer``), cached;
    the tubes not in the cache are solved side by side on ``workers`` processes (default: one per
    core).  ``meshes``: see :func:`tube_record`; with ``solve=False`` a missing tube is ``None``.
    ``meanwhile()`` runs here while the tubes are solved (not when every tube is cached)."""
    from catr_fab.physics.fe.summary import tube_name

    want = _selected(robot, tubes)
    jobs = [(tube_name(seg, which), tube, seg.length) for seg, which, tube in robot.tubes()
            if tube_name(seg, which) in want]
    return _records(jobs, level, kind, meshes, cache_dir, progress, solve, workers, meanwhile)


def all_cached(robot: Robot, level: str = "default", cache_dir=None, meshes: int = 1) -> bool:
    """Whether every tube of ``robot`` is in the cache (so a build's stiffness stage solves nothing);
    reads only the records' names, not the records."""
    folder = _folder(cache_dir)
    if folder is None:
        return False
    keys = [(tube_key(tube, seg.length, level, "cut", meshes), tube_key(tube, seg.length, level, "cut", 3))
            for seg, _which, tube in robot.tubes()]
    return all(any((folder / f"{k}.json").exists() for k in pair[: 1 if meshes == 3 else 2]) for pair in keys)


def stiffness_result(robot: Robot, level: str = "default", cache_dir=None, progress=None, tubes=None,
                     meshes: int = 1, workers=None) -> dict:
    """The ``stiffness`` JSON of docs/model.md §8 for ``robot`` (every tube, or ``tubes``), cached per tube.

    ``progress(name, done, total)`` is called as the meshes of each tube are solved (or at once,
    with ``done == total``, for a tube read from the cache).
    """
    from catr_fab.physics.fe.summary import stiffness_json

    recs = stiffness_records(robot, level, cache_dir, progress, tubes, meshes=meshes, workers=workers)
    out = stiffness_json(robot, recs, level)
    out["cached"] = {name: rec["cached"] for name, rec in recs.items()}
    return out


def stiffness_report(robot: Robot, level: str = "default", cache_dir=None, progress=None, meshes: int = 1,
                     workers=None) -> dict:
    """Everything the report's stiffness section shows (:func:`catr_fab.validation.fe_comparison.report_data`).

    Plain data and one SVG string: the strain map of the cell of the tube that strains most at
    its push lock, the convergence table, the strain check at each lock, Table IV with the FE
    stiffness beside the measurements, the paper's reading and the fitted value (when the first
    segment is the one Table IV measured, else ``None``), and the
    actuator force to reach each lock beside the paper's force gauge.
    """
    from catr_fab.pipeline.bench import is_bench_segment
    from catr_fab.physics.fe.summary import stiffness_json
    from catr_fab.validation.fe_comparison import report_data

    from catr_fab.report.fe_figures import prepare_strain_map, strain_map_svg

    # what drawing the strain map needs is loaded while the tubes are solved, not after them
    recs = stiffness_records(robot, level, cache_dir, progress, meshes=meshes, workers=workers,
                             meanwhile=prepare_strain_map)
    data = report_data(robot, stiffness_json(robot, recs, level), table_iv=is_bench_segment(robot.segments[0]))
    pic = data["strain_map"]
    tube = next(t for t in data["tubes"] if t["name"] == pic["tube"])
    svg = strain_map_svg(recs[pic["tube"]]["_map"], tube, pic["kappa"], pic["limit"], pic["title"])
    data["strain_map"] = {"tube": pic["tube"], "kappa": pic["kappa"], "svg": svg}
    return data


def segment_strain(segment, level: str = "default", cache_dir=None, progress=None, workers=None) -> dict:
    """``{"outer": record, "inner": record, "elastic_stroke": ...}``: the FE records of the segment's
    two tubes, solved side by side and cached, and its elastic stroke
    (:func:`~catr_fab.physics.fe.summary.elastic_stroke`): what the optimiser's FE strain loop asks
    for (:func:`catr_fab.optimise.run.optimise_robot`)."""
    from catr_fab.physics.fe.summary import elastic_stroke, tube_name

    jobs = [(tube_name(segment, w), segment.tube(w), segment.length) for w in ("outer", "inner")]
    recs = _records(jobs, level, "cut", 1, cache_dir, progress, True, workers)
    out = {w: recs[tube_name(segment, w)] for w in ("outer", "inner")}
    out["elastic_stroke"] = elastic_stroke(segment, out["outer"], out["inner"])
    return out


def elastic_strokes(robot: Robot, solve: bool = False, level: str = "default", cache_dir=None,
                    progress=None, workers=None) -> dict[str, dict | None]:
    """Per segment name, its elastic stroke (:func:`catr_fab.physics.fe.summary.elastic_stroke`)
    from the FE records in the cache; ``None`` for a segment whose tubes are not there, unless
    ``solve`` (then they are solved, side by side, and cached)."""
    from catr_fab.physics.fe.summary import elastic_stroke, tube_name

    recs = stiffness_records(robot, level, cache_dir, progress, solve=solve, workers=workers)
    out = {}
    for seg in robot.segments:
        pair = [recs[tube_name(seg, w)] for w in ("outer", "inner")]
        out[seg.name] = None if None in pair else elastic_stroke(seg, *pair)
    return out


def tolerance_factors(robot: Robot, spec, level: str = "default", cache_dir=None, progress=None, workers=None):
    """The FE strain concentration of every tube of ``robot``, first order in the tolerances ``spec``
    (:class:`~catr_fab.sweep.fe_factor.FeFactors`, docs/sweep.md §7): each tube solved at its
    nominal cut and at ``±h`` in each varied parameter, side by side and cached."""
    from catr_fab.physics.fe.summary import strain_concentration
    from catr_fab.sweep.evaluate import base_of
    from catr_fab.sweep.fe_factor import from_concentrations, perturbations, perturbed_tube

    base = base_of(robot)
    cuts = perturbations(spec, base)
    seg_of = {s.name: s for s in robot.segments}
    jobs = []
    for key, param, delta in cuts:
        name = key.replace(".", "-") + ("" if param is None else f"@{param}{delta:+g}")
        jobs.append((name, perturbed_tube(robot, spec, key, param, delta), seg_of[key.split(".")[0]].length))
    recs = tube_records(jobs, level, cache_dir, progress, workers)
    k = {cut: strain_concentration(recs[job[0]]) for cut, job in zip(cuts, jobs)}
    return from_concentrations(spec, base, level, k)
