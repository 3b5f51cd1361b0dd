"""The FE stiffness of a design, cached on disk by what it depends on (docs/stiffness.md §6).

A solve takes seconds per tube; a rebuild of an unchanged design must not repeat it.  Each tube
is cached on its own, keyed by the sha256 of what its unit cell depends on — its radii, slit
parameters but the slit count and ``E``, Poisson's ratio, the cell kind, the mesh level, the
FE method's version (:data:`~catr_fab.physics.fe.stiffness.FE_VERSION`) and the versions of gmsh
and scikit-fem — and of nothing else: renaming a segment, changing a land length or the other
segment, or lengthening it with the same pitch (more slits), re-solves nothing.  Per key, ``<key>.json`` holds the record and ``<key>.npz`` the strain
map of the finest mesh, both written atomically.

Where: ``cache_dir`` when given; else ``$CATR_FAB_CACHE/stiffness``; else
``$XDG_CACHE_HOME/catr_fab/stiffness``; else ``~/.cache/catr_fab/stiffness`` (:mod:`catr_fab.io.cache`).  ``cache_dir=False`` solves without reading or writing.
A cache file that cannot be read is ignored and rewritten.
"""

from __future__ import annotations

import io
import json
import logging
from dataclasses import asdict
from pathlib import Path

import numpy as np

from catr_fab.design.model import Robot, Tube
from catr_fab.io.atomic import write_bytes, write_text
from catr_fab.io.cache import cache_dir, digest
from catr_fab.io.jsonio import dumps

__all__ = [
    "default_cache_dir",
    "stiffness_records",
    "stiffness_report",
    "stiffness_result",
    "tube_key",
    "tube_record",
]

log = logging.getLogger("catr_fab")


def default_cache_dir() -> Path:
    """The stiffness cache folder, ``stiffness`` in :func:`catr_fab.io.cache.cache_dir`."""
    return cache_dir("stiffness")


def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for pkg in ("gmsh", "scikit-fem"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "absent"
    return out


def tube_key(tube: Tube, length: float, level: str, kind: str = "cut") -> str:
    """sha256 (hex) of everything the tube's FE result depends on (see the module docstring)."""
    from catr_fab.physics.fe.stiffness import FE_VERSION, LEVELS, poisson

    slits = asdict(tube.slits)
    slits.pop("table1_waivers", None)
    # The cell is one pitch d_s + d_g around slit 0: neither the number of slits nor the patterned
    # length L = N (d_s + d_g) changes it (``length`` is kept in the signature for the solver's
    # sake), so a longer segment with the same slits reads the same record.
    slits.pop("N", None)
    data = {"fe": FE_VERSION, "kind": kind, "level": asdict(LEVELS[level]),
            "od": tube.od, "id": tube.id, "E": tube.material.E, "nu": poisson(tube.material)[0],
            "slits": slits, "versions": _versions()}
    return digest(data)


def _read(folder: Path, key: str):
    try:
        rec = json.loads((folder / f"{key}.json").read_text("utf-8"))
        with np.load(folder / f"{key}.npz") as z:
            rec["_map"] = {k: z[k] for k in z.files}
        rec["_map"]["width"] = float(rec["_map"]["width"])
        return rec
    except Exception as exc:  # noqa: BLE001 - any damage to a cache entry (a cut-short .npz, bad JSON) means: solve again
        if not isinstance(exc, FileNotFoundError):
            log.warning("stiffness cache %s unreadable (%s): solving again", key, exc)
        return None


def _write(folder: Path, key: str, rec: dict) -> None:
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(v) for k, v in rec["_map"].items()})
    write_bytes(folder / f"{key}.npz", buf.getvalue())
    write_text(folder / f"{key}.json", dumps({k: v for k, v in rec.items() if k != "_map"}))


def tube_record(tube: Tube, length: float, level: str = "default", *, name: str = "tube", kind: str = "cut",
                cache_dir=None, progress=None) -> dict:
    """The FE record of one tube (:func:`catr_fab.physics.fe.tube_stiffness`), from the cache if there.

    ``record["cached"]`` says whether it was read (True) or solved now (False).
    """
    from catr_fab.physics.fe import tube_stiffness

    folder = None if cache_dir is False else Path(cache_dir) if cache_dir is not None else default_cache_dir()
    key = tube_key(tube, length, level, kind)
    if folder is not None:
        rec = _read(folder, key)
        if rec is not None:
            rec["name"] = name
            rec["cached"] = True
            if progress is not None:
                progress(name, 3, 3)
            return rec
    rec = tube_stiffness(tube, length, level, name=name, kind=kind, progress=progress)
    if folder is not None:
        try:
            _write(folder, key, rec)   # write_bytes makes the folder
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
    from catr_fab.io.design_toml import is_bench_segment
    from catr_fab.physics.fe.summary import stiffness_json
    from catr_fab.validation.fe_comparison import report_data

    recs = stiffness_records(robot, level, cache_dir, progress)
    return report_data(robot, stiffness_json(robot, recs, level), {n: r["_map"] for n, r in recs.items()},
                       table_iv=is_bench_segment(robot.segments[0]))
