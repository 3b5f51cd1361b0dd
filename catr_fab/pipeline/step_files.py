"""A design's STEP files: every tube built, checked and serialised in worker processes, or read
from the STEP cache, then written as ``<segment>-<tube>.step`` and ``assembly.step``
(docs/step.md).  The entities and the file text are :mod:`catr_fab.io.step`'s.
"""

from __future__ import annotations

import time
from pathlib import Path

from catr_fab.io.step import (
    FIRST_BLOCK_ID,
    BrepBlock,
    assembly_chunks,
    brep_block,
    part_chunks,
)

__all__ = ["write_step"]

#: Entities per contour segment and slit, measured 29 on the paper's tubes; the id range kept
#: for a tube's block is three times this estimate (a larger block is renumbered, see below).
_ENTITIES_PER_SEGMENT = 30


def _tube_job(args):
    """Build one tube's solid, its entity block and (optionally) its checks (worker process)."""
    import time as _time

    from catr_fab.mesh.brep import tube_solid
    from catr_fab.mesh.brep_check import check_solid

    segment, which, first_id, check = args
    t = _time.perf_counter()
    ts = tube_solid(segment, which)
    built = _time.perf_counter() - t
    block = brep_block(ts.shape, ts.name, first_id, cells=ts.cells)
    written = _time.perf_counter() - t - built
    checks = check_solid(ts) if check else {"volume_analytic": ts.volume_analytic}
    return block, checks, {"build": built, "write": written, "check": _time.perf_counter() - t - built - written}


def _map(jobs, workers: int):
    """Run ``_tube_job`` over ``jobs``: in ``workers`` forked processes when that helps, else here.

    OCP holds the GIL, so threads would not help; a forked child starts with the design already
    loaded.  Results come back in the order of ``jobs``.
    """
    import multiprocessing as mp

    if workers > 1 and len(jobs) > 1 and "fork" in mp.get_all_start_methods():
        from concurrent.futures import ProcessPoolExecutor

        # Largest first, so that two workers finish close together.
        order = sorted(range(len(jobs)), key=lambda i: -jobs[i][4])
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=mp.get_context("fork")) as ex:
            futures = {i: ex.submit(_tube_job, jobs[i][:4]) for i in order}
            return [futures[i].result() for i in range(len(jobs))]
    return [_tube_job(j[:4]) for j in jobs]


def _write_chunks(path: Path, chunks, durable: bool) -> Path:
    """Write ASCII ``chunks`` to ``path`` without joining them (an assembly can be 100s of MB).

    ``durable``: atomically; else straight to ``path`` (:func:`catr_fab.io.atomic.write_chunks`).
    """
    from catr_fab.io.atomic import write_chunks

    return write_chunks(path, (c.encode("ascii") for c in chunks), durable)


def write_step(robot, out: str | Path, *, check: bool = True, assembly: bool = True, workers: int = 2,
               durable: bool = True, cache=True, axis: str = "z"):
    """Write ``<segment>-<tube>.step`` for every tube and ``assembly.step`` (docs/step.md; docs/model.md §8).

    Each tube is one named solid in its tube frame (docs/model.md §1.4), mm; the assembly places
    them as ``assembly.glb`` does (:func:`catr_fab.mesh.assembly.assembly_placement`, along ``z``).
    ``check`` adds the solid's checks (:func:`catr_fab.mesh.brep_check.check_solid`: ``BRepCheck``,
    solid count, volume against the closed form, through-holes, OCC's boolean pre-check
    ``BOPAlgo_ArgumentAnalyzer``, bounding box) to the summary;
    without it those keys are ``None`` (``volume_analytic`` is always there).  ``assembly=False``
    leaves ``assembly.step`` out (it is as large as all the tube files together).  The tubes are
    built, checked and serialised in ``workers`` processes.  ``durable=False`` writes plain files
    instead of atomic, fsynced ones (for a folder that is itself swapped into place when complete).
    ``cache``: a tube whose inputs and code are unchanged is read from the STEP cache
    (:mod:`catr_fab.io.step_cache`; ``True`` or ``None`` its default folder, a path another,
    ``False`` none) and its row says ``"cached": true``.  ``axis = "y"`` models every file along
    ``y`` instead of ``z`` (docs/step.md "Along Y"): each tube file is then an assembly of its one
    part, turned -90° about ``x``; the solids, their checks and the cache are those of ``z``.

    Returns ``(files, summary)``: the written paths and the docs/model.md §8 ``step`` dict
    ``{"tubes": [{"name", "file", "valid", "solids", "volume", "volume_analytic",
    "relative_error", "through_holes", "analyzer", "passed", "details", "bytes", "seconds", "cached"}],
    "assembly": {"file", "name", "parts", "placement_z", "bytes"} or None, "units": "mm", ...}``.
    """
    from catr_fab.fabrication import pattern
    from catr_fab.mesh.assembly import assembly_placement
    from catr_fab.mesh.brep import CURVE_TOL, preload

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tubes = list(robot.tubes())
    jobs, first = [], FIRST_BLOCK_ID
    for seg, which, tube in tubes:
        segments = len(pattern.slit_contour(tube, seg.length, 0).points) if tube.slits.N else 0
        estimate = _ENTITIES_PER_SEGMENT * tube.slits.N * segments + 1000
        jobs.append((seg, which, first, check, estimate))
        first += 3 * estimate
    from catr_fab.io import step_cache

    folder = None if cache is None or cache is False or cache is True else Path(cache)
    cache_keys = [step_cache.step_key(seg, which) for seg, which, *_ in jobs] if cache is not False else []
    hits = [step_cache.lookup(k, need_checks=check, name=f"{j[0].name}-{j[1]}", first_id=j[2], folder=folder)
            for k, j in zip(cache_keys, jobs)] or [None] * len(jobs)
    # Without checks, a checked entry gives only what an unchecked run reports (the closed form).
    hits = [None if h is None else (BrepBlock(*h[0]), h[1] if check else {"volume_analytic": h[1]["volume_analytic"]},
                                    h[2]) for h in hits]
    todo = [j for j, h in zip(jobs, hits) if h is None]
    if todo:
        preload()
    made = iter(_map(todo, workers) if todo else [])
    results = [h if h is not None else next(made) for h in hits]
    for k, j, h, r in zip(cache_keys, jobs, hits, results):
        if h is None:
            step_cache.store(k, r[0], r[1], r[2], checked=check, first_id=j[2], folder=folder)
    # A block that outgrew its id range would collide with the next one in the assembly:
    # renumber it here (never happens on the measured designs; costs one more serialisation).
    blocks = []
    nxt = FIRST_BLOCK_ID
    for (seg, which, *_), (block, _c, _s) in zip(jobs, results):
        if block.text and int(block.text[1:block.text.index("=")]) < nxt:
            from catr_fab.mesh.brep import tube_solid

            ts = tube_solid(seg, which)
            block = brep_block(ts.shape, block.name, nxt, cells=ts.cells)
        blocks.append(block)
        nxt = block.next_id

    def put(path: Path, chunks) -> Path:
        return _write_chunks(path, chunks, durable)

    from catr_fab import __version__

    system = f"catr-fab {__version__}"

    files, rows = [], []
    for block, (_b, checks, secs), cached in zip(blocks, results, [h is not None for h in hits]):
        name = f"{block.name}.step"
        if axis == "z":
            files.append(put(out / name, part_chunks(block, name, system)))
        else:
            files.append(put(out / name, assembly_chunks(f"{block.name} along {axis}", [(block, 0.0)], name,
                                                         system, axis)))
        row = {"name": block.name, "file": name}
        keys = ("valid", "solids", "volume", "volume_analytic", "relative_error", "through_holes", "analyzer",
                "passed", "details")
        row.update({k: checks.get(k) for k in keys})
        row["bytes"] = files[-1].stat().st_size
        row["seconds"] = secs
        row["cached"] = cached
        rows.append(row)
    asm = None
    if assembly:
        place = assembly_placement(robot)
        files.append(put(out / "assembly.step",
                         assembly_chunks(robot.name, [(b, place[b.name]) for b in blocks], "assembly.step",
                                          system, axis)))
        asm = {"file": "assembly.step", "name": robot.name, "parts": [b.name for b in blocks],
               "placement_z": {b.name: place[b.name] for b in blocks}, "bytes": files[-1].stat().st_size}
    summary = {
        "tubes": rows,
        "assembly": asm,
        "units": "mm",
        "axis": axis,
        "schema": "AP214 (automotive_design)",
        "curve_tolerance": CURVE_TOL,
        "seconds": time.perf_counter() - t0,
    }
    return files, summary
