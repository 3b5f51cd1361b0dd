"""The STEP entities and checks of each tube, cached by what they depend on (docs/step.md, "The STEP cache").

Writing and checking one paper tube's solid costs 1-2.5 s of CPU (benchmarks/README.md); a
rebuild of a tube whose geometry did not change must not pay it again.  Each tube is cached on
its own, under the sha256 of

* its solid's inputs: outer and inner radius, total length, pattern start, slit count, pitch,
  the exact slit contour (every vertex and bulge, as the doubles they are), the spine angle;
* its name (the solid carries it);
* the code that turns them into entities and checks: the source of the modules in
  :data:`_CODE` (pattern, slit formulas, B-rep builder and its contour segments, checks, writer
  and its cell replay, tolerances), and the installed OCP (``cadquery-ocp-novtk`` or
  ``cadquery-ocp``) and numpy versions,

so renaming the design, editing a report option or another segment re-writes nothing, and any
change of geometry or code writes again.  The first entity id of a tube follows the sizes of
the tubes before it; an entry numbered from another first id is renumbered as it is read.  An
entry is ``<key>.step-block`` (the entity lines, exactly as written into the part
file) and ``<key>.json`` (ids, name, the block's sha256, the checks and the seconds they took
when first made).  Rows read from here say ``"cached": true``: the checks are those of those very
bytes, run when they were first written.  Each paper tube's entry is 5-9 MB; the folder is kept
under :data:`STEP_CACHE_LIMIT` by dropping the least recently used entries, and deleting it is
always safe.

Where: :func:`catr_fab.io.cache.cache_dir` ``("step")``.  An entry that cannot be read is ignored
and written again; both files are written atomically, the record last.  A folder that cannot be
written only logs a warning.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import re
from pathlib import Path

from catr_fab.io.atomic import write_bytes, write_text
from catr_fab.io.cache import cache_dir, digest, source_digest
from catr_fab.io.jsonio import dumps

__all__ = ["STEP_CACHE_LIMIT", "STEP_CACHE_VERSION", "lookup", "prune", "step_key", "store"]

log = logging.getLogger("catr_fab")

#: Bumped when an entry's layout changes.
STEP_CACHE_VERSION = 1

#: Bytes the STEP cache may hold (2 GB, about 70 paper-sized designs); the least recently used
#: entries go first (:func:`prune`).
STEP_CACHE_LIMIT = 2_000_000_000

#: The modules whose source is part of the key: they make the contour, the entities and the checks.
_CODE = ("catr_fab.fabrication.pattern", "catr_fab.fabrication.arcs", "catr_fab.design.slit_geometry",
         "catr_fab.physics.slit", "catr_fab.mesh.brep", "catr_fab.mesh.brep_segments", "catr_fab.mesh.brep_check",
         "catr_fab.mesh.brep_analyzer", "catr_fab.io.step", "catr_fab.io.step_pcurves", "catr_fab.io.step_replay",
         "catr_fab.pipeline.step_files", "catr_fab.tolerances")

#: Installed packages whose version is part of the key (OCP as either of its distributions).
_PACKAGES = (("ocp", ("cadquery-ocp-novtk", "cadquery-ocp")), ("numpy", ("numpy",)))

#: An entity id in a block (``#`` appears nowhere else: names are ``[a-z0-9-]``).
_ID = re.compile(rb"#(\d+)")

#: The check keys a checked entry must hold.
_CHECK_KEYS = ("valid", "solids", "volume", "volume_analytic", "relative_error", "through_holes", "analyzer", "passed",
               "details")


def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for label, dists in _PACKAGES:
        out[label] = "absent"
        for dist in dists:
            try:
                out[label] = f"{dist} {version(dist)}"
                break
            except PackageNotFoundError:
                continue
    return out


@functools.lru_cache(maxsize=1)
def _code() -> dict:
    """The code part of every key: read once per process (the sources do not change under it)."""
    return {"source": source_digest(*_CODE), "versions": _versions()}


def step_key(segment, which: str) -> str:
    """sha256 (hex) of everything the tube's STEP block and checks depend on (module docstring).

    Not its first entity id: a block numbered from another first id is renumbered on reading
    (:func:`lookup`)."""
    from catr_fab.fabrication import pattern

    tube = segment.tube(which)
    s = tube.slits
    contour = pattern.slit_contour(tube, segment.length, 0) if s.N else None
    data = {
        "version": STEP_CACHE_VERSION,
        "code": _code(),
        "name": f"{segment.name}-{which}",
        "R_o": float(tube.R_o), "R_i": float(tube.R_i),
        "length": float(pattern.tube_total_length(tube, segment.length)),
        "pattern_start": float(tube.base_length), "pitch": float(s.pitch), "N": int(s.N),
        "spine_angle": 0.0 if which == "outer" else "pi",
        "points": contour.points.tolist() if contour is not None else [],
        "bulges": contour.bulges.tolist() if contour is not None else [],
    }
    return digest(data)


def lookup(key: str, *, need_checks: bool, name: str, first_id: int, folder: Path | None = None):
    """``((text, solid_id, next_id, name), checks, seconds)`` of a cached tube, or ``None``
    (absent, unreadable, not what was asked for, or not checked when ``need_checks``).

    The entry must be whole: its record names ``name``, its block's sha256 is the one recorded,
    the block starts at the recorded first id and ends with the named solid at ``next_id - 1``,
    and a checked entry holds every check.  Anything else is logged and treated as absent
    (written again).  A block numbered from another first id is shifted to ``first_id``: every
    ``#n`` gains the same offset, which is exactly the text the writer gives from that first id
    (it numbers entities in traversal order, and no name or real contains ``#``).
    """
    folder = cache_dir("step") if folder is None else Path(folder)
    try:
        meta = json.loads((folder / f"{key}.json").read_text("utf-8"))
        if need_checks and not meta.get("checked"):
            return None
        data = (folder / f"{key}.step-block").read_bytes()
        solid_id, next_id = int(meta["solid_id"]), int(meta["next_id"])
        checks = meta["checks"]
        stored = int(meta["first_id"])
        if (meta["name"] != name or solid_id != next_id - 1
                or hashlib.sha256(data).hexdigest() != meta["sha256"]
                or not data.startswith(f"#{stored}=".encode("ascii"))
                or not data.rstrip(b"\n").rsplit(b"\n", 1)[-1].startswith(f"#{solid_id}=MANIFOLD_SOLID_BREP(".encode())
                or not isinstance(checks, dict) or "volume_analytic" not in checks
                or (meta.get("checked") and not all(k in checks for k in _CHECK_KEYS))):
            raise ValueError("entry does not match its record or the tube")
        try:
            (folder / f"{key}.json").touch()    # recency, for prune()
        except OSError:
            pass
        shift = int(first_id) - stored
        if shift:
            data = _ID.sub(lambda m: b"#%d" % (int(m.group(1)) + shift), data)
            solid_id, next_id = solid_id + shift, next_id + shift
        return (data.decode("ascii"), solid_id, next_id, name), checks, meta["seconds"]
    except FileNotFoundError:
        return None
    except Exception as exc:  # noqa: BLE001 - any damage to a cache entry means: make it again
        log.warning("STEP cache entry %s unreadable (%s): writing it again", key, exc)
        return None


def store(key: str, block, checks: dict, seconds: dict, *, checked: bool, first_id: int,
          folder: Path | None = None) -> None:
    """Keep one tube's block (a :class:`catr_fab.io.step.BrepBlock`), checks (``checked``:
    whether they were run, else only the closed forms) and seconds under ``key``."""
    folder = cache_dir("step") if folder is None else Path(folder)
    try:
        # write_bytes makes the folder.  The record last: an entry without its record is not found, never half-read.
        data = block.text.encode("ascii")
        write_bytes(folder / f"{key}.step-block", data)
        write_text(folder / f"{key}.json", dumps({"first_id": int(first_id), "solid_id": block.solid_id,
                                                  "next_id": block.next_id, "name": block.name,
                                                  "sha256": hashlib.sha256(data).hexdigest(),
                                                  "checked": bool(checked), "checks": checks, "seconds": seconds}))
    except OSError as exc:
        # A cache that cannot be written (read-only, full) costs time next run, never this run.
        log.warning("STEP cache %s not written (%s)", folder, exc)
        return
    prune(folder, keep=key)


def prune(folder: Path, limit: int | None = None, keep: str | None = None) -> list[str]:
    """Remove the least recently used entries of ``folder`` until it holds at most ``limit`` bytes.

    ``limit`` defaults to :data:`STEP_CACHE_LIMIT`.  Recency is the record's modification time,
    which :func:`lookup` refreshes on every hit; the entry ``keep`` (just written) stays.  Returns
    the keys removed.  Errors are logged, never raised: the cache is only an optimisation.
    """
    import os

    limit = STEP_CACHE_LIMIT if limit is None else int(limit)
    try:
        entries = []
        for rec in folder.glob("*.json"):
            blk = rec.with_suffix(".step-block")
            size = rec.stat().st_size + (blk.stat().st_size if blk.exists() else 0)
            entries.append((rec.stat().st_mtime_ns, rec.stem, size))
        total = sum(e[2] for e in entries)
        removed = []
        for _mtime, stem, size in sorted(entries):
            if total <= limit:
                break
            if stem == keep:
                continue
            for suffix in (".json", ".step-block"):
                try:
                    os.remove(folder / f"{stem}{suffix}")
                except FileNotFoundError:
                    pass
            total -= size
            removed.append(stem)
        return removed
    except OSError as exc:
        log.warning("STEP cache %s not pruned (%s)", folder, exc)
        return []
