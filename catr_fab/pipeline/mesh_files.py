"""A design's meshes written: ``<segment>-<tube>.stl/.3mf/.glb`` and ``assembly.glb`` (docs/files.md).

Meshes every tube (:mod:`catr_fab.mesh.build`) and turns each into bytes
(:mod:`catr_fab.io.meshfiles`, :mod:`catr_fab.io.gltf`), in threads.
"""

from __future__ import annotations

from pathlib import Path

from catr_fab.errors import InputError
from catr_fab.io.atomic import write_bytes
from catr_fab.io.gltf import glb_from_parts, glb_part
from catr_fab.io.meshfiles import FORMATS, mesh_bytes

__all__ = ["write_robot_meshes"]


def write_robot_meshes(robot, out: str | Path, *, formats=FORMATS, chord: float | None = None,
                       workers: int = 2, durable: bool = True):
    """Mesh every tube of ``robot`` and write ``<segment>-<tube>.<fmt>`` and ``assembly.glb``.

    ``chord`` (mm) as :func:`catr_fab.mesh.build.tube_mesh` takes it; ``None`` is the shipping
    default :data:`catr_fab.tolerances.SHIP_CHORD` (1 µm).  The tubes are meshed and written by ``workers``
    threads (numpy, zlib and file writes release the GIL); the files and their bytes do not
    depend on the order.  ``durable=False`` writes plain files instead of atomic, fsynced ones:
    for a folder that is itself swapped into place when complete (``catr-fab build``).

    Returns ``(files, meshes, summary)``: written paths, ``{name: TubeMesh}`` and a plain-data
    summary (chord, angular step, per-tube triangles, segments per turn, seconds).
    """
    import time
    from concurrent.futures import ThreadPoolExecutor

    from catr_fab.mesh.assembly import assembly_placement
    from catr_fab.mesh.build import tube_mesh
    from catr_fab.tolerances import SHIP_CHORD

    chord = SHIP_CHORD if chord is None else float(chord)
    if not (chord > 0 and chord < 0.1):
        raise InputError(f"--chord = {chord!r} mm: must be a positive chord error below 0.1 mm")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    def put(path: Path, data: bytes) -> Path:
        return write_bytes(path, data, durable)

    def one(seg, which):
        t = time.perf_counter()
        m = tube_mesh(seg, which, chord=chord, cache=False)
        dt = time.perf_counter() - t
        written, part = [], None
        for fmt in formats:
            if fmt == "glb":
                part = glb_part(m.vertices, m.faces)
                data = glb_from_parts([(m.name, part, 0.0)])
            else:
                data = mesh_bytes(fmt, m.vertices, m.faces, m.name)
            written.append(put(out / f"{m.name}.{fmt}", data))
            del data
        return m, dt, written, part if part is not None else glb_part(m.vertices, m.faces)

    t0 = time.perf_counter()
    tubes_in = [(seg, which) for seg, which, _tube in robot.tubes()]
    with ThreadPoolExecutor(max(1, int(workers))) as pool:
        done = list(pool.map(lambda sw: one(*sw), tubes_in))
    files, meshes, tubes, parts = [], {}, [], {}
    for m, dt, written, part in done:
        meshes[m.name] = m
        parts[m.name] = part
        files.extend(written)
        tubes.append({"name": m.name, "triangles": m.n_triangles, "vertices": len(m.vertices),
                      "segments_per_turn": m.segments_per_turn, "chord": m.chord,
                      "angular_step": m.info["angular_step_max"], "genus": m.genus, "mesh_seconds": round(dt, 4)})
    place = assembly_placement(robot)
    files.append(put(out / "assembly.glb", glb_from_parts([(name, parts[name], place[name]) for name in meshes])))
    summary = {"chord": max(m.chord for m in meshes.values()),
               "units": {"stl": "mm", "3mf": "mm", "glb": "m, +Y up (tube axis along +Y)"},
               "formats": list(formats), "tubes": tubes,
               "assembly": {name: {"z_offset": place[name]} for name in meshes},
               "frame": ("per tube: axis z, base end at z = 0, outer spine at +x, inner spine at -x (docs/model.md §1); "
                         "GLB: (x, y, z) mm -> (x, z, -y) m, tube axis along +Y; "
                         "assembly: proximal pattern starts at z = 0, segments straight, patterns end to end"),
               "seconds": round(time.perf_counter() - t0, 4)}
    return files, meshes, summary
