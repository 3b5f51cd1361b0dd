"""The FE stiffness of a design: each tube read from the cache or solved and cached (docs/stiffness.md §6).

:mod:`catr_fab.physics.fe` solves, :mod:`catr_fab.io.stiffness_cache` knows the keys and the
files; this module joins the two for ``catr-fab stiffness`` and the build's ``stiffness`` stage.
"""

from __future__ import annotations

import logging
from pathlib import Path

from catr_fab.design.model import Robot, Tube
from catr_fab.io.stiffness_cache import default_cache_dir, read_record, tube_key, write_record

__all__ = ["tube_record", "stiffness_records", "stiffness_result", "stiffness_report", "elastic_strokes"]

log = logging.getLogger("catr_fab")


def tube_record(tube: Tube, length: float, level: str = "default", *, name: str = "tube", kind: str = "cut",
                cache_dir=None, progress=None, solve: bool = True) -> dict | None:
    """The FE record of one tube (:func:`catr_fab.physics.fe.tube_stiffness`), from the cache if there.

    ``record["cached"]`` says whether it was read (True) or solved now (False).  With
    ``solve=False`` a tube that is not in the cache gives ``None`` instead of a solve.
    """
    from catr_fab.physics.fe import tube_stiffness

    folder = None if cache_dir is False else Path(cache_dir) if cache_dir is not None else default_cache_dir()
    key = tube_key(tube, length, level, kind)
    if folder is not None:
        rec = read_record(folder, key)
        if rec is not None:
            rec["name"] = name
            rec["cached"] = True
            if progress is not None:
                progress(name, 3, 3)
            return rec
    if not solve:
        return None
    rec = tube_stiffness(tube, length, level, name=name, kind=kind, progress=progress)
    if folder is not None:
        try:
            write_record(folder, key, rec)   # write_bytes makes the folder
        except OSError as exc:
            # A cache that cannot be written (read-only, full) costs time next run, never this run.
            log.warning("stiffness cache %s not written (%s)", folder, exc)
    rec["cached"] = False
    return rec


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
                      kind: str = "cut") -> dict[str, dict]:
    """FE records of the robot's tubes (or of ``tubes``, names like ``proximal-outer``), cached."""
    from catr_fab.physics.fe.summary import tube_name

    want = _selected(robot, tubes)
    out = {}
    for seg, which, tube in robot.tubes():
        name = tube_name(seg, which)
        if name in want:
            out[name] = tube_record(tube, seg.length, level, name=name, kind=kind, cache_dir=cache_dir,
                                    progress=progress)
    return out


def stiffness_result(robot: Robot, level: str = "default", cache_dir=None, progress=None, tubes=None) -> dict:
    """The ``stiffness`` JSON of docs/model.md §8 for ``robot`` (every tube, or ``tubes``), cached per tube.

    ``progress(name, done, total)`` is called as the meshes of each tube are solved (or at once,
    with ``done == total``, for a tube read from the cache).
    """
    from catr_fab.physics.fe.summary import stiffness_json

    recs = stiffness_records(robot, level, cache_dir, progress, tubes)
    out = stiffness_json(robot, recs, level)
    out["cached"] = {name: rec["cached"] for name, rec in recs.items()}
    return out


def stiffness_report(robot: Robot, level: str = "default", cache_dir=None, progress=None) -> dict:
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

    from catr_fab.report.fe_figures import strain_map_svg

    recs = stiffness_records(robot, level, cache_dir, progress)
    data = report_data(robot, stiffness_json(robot, recs, level), table_iv=is_bench_segment(robot.segments[0]))
    pic = data["strain_map"]
    tube = next(t for t in data["tubes"] if t["name"] == pic["tube"])
    svg = strain_map_svg(recs[pic["tube"]]["_map"], tube, pic["kappa"], pic["limit"], pic["title"])
    data["strain_map"] = {"tube": pic["tube"], "kappa": pic["kappa"], "svg": svg}
    return data


def elastic_strokes(robot: Robot, solve: bool = False, level: str = "default", cache_dir=None,
                    progress=None) -> dict[str, dict | None]:
    """Per segment name, its elastic stroke (:func:`catr_fab.physics.fe.summary.elastic_stroke`)
    from the FE records in the cache; ``None`` for a segment whose tubes are not there, unless
    ``solve`` (then they are solved and cached)."""
    from catr_fab.physics.fe.summary import elastic_stroke, tube_name

    out = {}
    for seg in robot.segments:
        recs = [tube_record(seg.tube(w), seg.length, level, name=tube_name(seg, w), cache_dir=cache_dir,
                            progress=progress, solve=solve) for w in ("outer", "inner")]
        out[seg.name] = None if None in recs else elastic_stroke(seg, *recs)
    return out
