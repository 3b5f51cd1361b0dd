"""The FE stiffness cache: keys and files, no solver (docs/stiffness.md §6).

A solve takes seconds per tube; a rebuild of an unchanged design must not repeat it.  Each tube
is cached on its own, keyed by the sha256 of what its unit cell depends on — its radii, slit
parameters but the slit count and ``E``, Poisson's ratio, the cell kind, the mesh level, the
FE method's version (:data:`~catr_fab.physics.fe.stiffness.FE_VERSION`), the number of meshes
solved (the finest alone, or the ladder of the convergence study) and the versions of gmsh
and scikit-fem — and of nothing else: renaming a segment, changing a land length or the other
segment, or lengthening it with the same pitch (more slits), re-solves nothing.  Per key, ``<key>.json`` holds the record and ``<key>.npz`` the strain
map of the finest mesh, both written atomically.

Where: ``cache_dir`` when given; else ``$CATR_FAB_CACHE/stiffness``; else
``$XDG_CACHE_HOME/catr_fab/stiffness``; else ``~/.cache/catr_fab/stiffness`` (:mod:`catr_fab.io.cache`).  The solves that read and fill it are :mod:`catr_fab.pipeline.fe_runs` (``cache_dir=False`` there
solves without reading or writing).
A cache file that cannot be read is ignored and rewritten.
"""

from __future__ import annotations

import io
import json
import logging
from dataclasses import asdict
from pathlib import Path

import numpy as np

from catr_fab.design.model import Tube
from catr_fab.io.atomic import write_bytes, write_text
from catr_fab.io.cache import cache_dir, digest
from catr_fab.io.jsonio import dumps

__all__ = [
    "default_cache_dir",
    "read_record",
    "tube_key",
    "write_record",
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


def tube_key(tube: Tube, length: float, level: str, kind: str = "cut", meshes: int = 1) -> str:
    """sha256 (hex) of everything the tube's FE result depends on (see the module docstring);
    ``meshes``: the level's finest mesh alone (1) or the ladder of three (3)."""
    from catr_fab.physics.fe.stiffness import FE_VERSION, LEVELS, poisson

    slits = asdict(tube.slits)
    slits.pop("table1_waivers", None)
    # The cell is one pitch d_s + d_g around slit 0: neither the number of slits nor the patterned
    # length L = N (d_s + d_g) changes it (``length`` is kept in the signature for the solver's
    # sake), so a longer segment with the same slits reads the same record.
    slits.pop("N", None)
    data = {"fe": FE_VERSION, "kind": kind, "level": asdict(LEVELS[level]), "meshes": meshes,
            "od": tube.od, "id": tube.id, "E": tube.material.E, "nu": poisson(tube.material)[0],
            "slits": slits, "versions": _versions()}
    return digest(data)


def read_record(folder: Path, key: str):
    """The cached record of ``key`` in ``folder`` with its strain map under ``"_map"``, or ``None``
    (absent, or damaged: then it is solved again)."""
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


def write_record(folder: Path, key: str, rec: dict) -> None:
    """Write ``rec`` (its ``"_map"`` as ``<key>.npz``, the rest as ``<key>.json``), atomically; the
    record last, so an entry without its record is never found."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(v) for k, v in rec["_map"].items()})
    write_bytes(folder / f"{key}.npz", buf.getvalue())
    write_text(folder / f"{key}.json", dumps({k: v for k, v in rec.items() if k != "_map"}))
