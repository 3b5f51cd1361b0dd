"""Mesh files: binary STL, 3MF, GLB per tube and the assembly GLB (issue 4; SPEC §8).

Every writer returns ``bytes`` (testable in memory) and is deterministic: the same mesh gives
the same bytes.

* **GLB** (glTF 2.0 binary, float32 positions — the glTF spec allows no other position type)
  is written by trimesh, whose writer embeds no time or random identifier (checked by the
  tests: two exports are byte-identical).
* **STL** (binary, float32) is packed with numpy in trimesh's record layout (trimesh's export
  is 10× slower on these meshes); the header names the tool and the unit.  trimesh reads it.
* **3MF** is written here with the standard library: trimesh's 3MF exporter stamps every
  object with a random ``uuid4`` and the zip entries with the current time, and it needs lxml,
  which is not a dependency.  Our archive has fixed entry times (1980-01-01), a fixed entry
  order, ``unit="millimeter"`` and the vertices at 10 significant digits (≤ 1e-8 mm on a tube
  shorter than 100 mm, far below the 20 nm minimum vertex spacing; 3× faster to write and
  a third smaller than full precision).

Units: millimetres everywhere (3MF says so in the file; STL and GLB have no unit field: the STL
header says "units mm", glTF's convention is metres, so the GLB's asset ``extras`` record that
its coordinates are millimetres).
"""

from __future__ import annotations

import io
import re
import struct
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from ..errors import InputError
from .atomic import write_bytes

__all__ = [
    "FORMATS",
    "stl_bytes",
    "threemf_bytes",
    "glb_bytes",
    "assembly_glb_bytes",
    "mesh_bytes",
    "write_mesh",
    "read_mesh",
    "parse_formats",
    "write_robot_meshes",
]

FORMATS = ("stl", "3mf", "glb")

_STL_HEADER = b"catr_fab binary STL, units mm"
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
_3MF_NS = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"


def _trimesh(vertices, faces):
    import trimesh

    return trimesh.Trimesh(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64),
                           process=False, validate=False)


def stl_bytes(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """Binary STL (float32 coordinates, mm) with a fixed 80-byte header.

    Packed with numpy in the record layout of trimesh's ``export_stl`` (header, count, then
    normal + three corners + zero attribute per triangle); trimesh's own export spends 1–2 s per
    tube validating face normals, this takes ≈ 0.1 s.  Normals are the unit normals of the
    float32 corners as stored (zero for a degenerate face, as trimesh writes them).
    """
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64)
    tri = V[F].astype(np.float32)
    # Normals of the corners as stored (float32), so that a reader recomputing them from the
    # file agrees (admesh otherwise "fixes" those of long sliver facets).
    t64 = tri.astype(np.float64)
    n = np.cross(t64[:, 1] - t64[:, 0], t64[:, 2] - t64[:, 0])
    norm = np.linalg.norm(n, axis=1)
    n = np.divide(n, norm[:, None], out=np.zeros_like(n), where=norm[:, None] > 0)
    rec = np.zeros(len(F), dtype=np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")]))
    rec["normal"] = n
    rec["v"] = tri
    header = _STL_HEADER.ljust(80, b"\0") + struct.pack("<I", len(F))
    return header + rec.tobytes()


def threemf_bytes(vertices: np.ndarray, faces: np.ndarray, name: str = "tube") -> bytes:
    """3MF core-spec archive of one object, mm, deterministic (see module doc)."""
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64)
    parts = [
        '<?xml version="1.0" encoding="UTF-8"?>\n',
        f'<model unit="millimeter" xml:lang="en-US" xmlns="{_3MF_NS}">\n',
        '<metadata name="Application">catr_fab</metadata>\n',
        f'<resources>\n<object id="1" name="{_xml_attr(name)}" type="model">\n<mesh>\n<vertices>\n',
    ]
    parts.extend(_rows('<vertex x="%.10g" y="%.10g" z="%.10g"/>\n', V))
    parts.append("</vertices>\n<triangles>\n")
    parts.extend(_rows('<triangle v1="%d" v2="%d" v3="%d"/>\n', F))
    parts.append('</triangles>\n</mesh>\n</object>\n</resources>\n<build>\n<item objectid="1"/>\n</build>\n</model>\n')
    model = "".join(parts).encode("utf-8")
    content_types = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
        '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
        '<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
        "</Types>\n").encode("utf-8")
    rels = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
        '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
        'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
        "</Relationships>\n").encode("utf-8")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for entry, data in (("[Content_Types].xml", content_types), ("_rels/.rels", rels),
                            ("3D/3dmodel.model", model)):
            info = zipfile.ZipInfo(entry, date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, data, compress_type=zipfile.ZIP_DEFLATED, compresslevel=1)
    return buf.getvalue()


def _rows(fmt: str, A: np.ndarray, batch: int = 4096):
    """``fmt % row`` for every row, formatted a batch at a time (one % per batch is fast)."""
    flat = A.reshape(-1).tolist()
    width = A.shape[1]
    for i in range(0, len(A), batch):
        chunk = flat[i * width:(i + batch) * width]
        yield (fmt * (len(chunk) // width)) % tuple(chunk)


def _xml_attr(text: str) -> str:
    return (text.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;").replace(">", "&gt;"))


def _scene_glb(items) -> bytes:
    """GLB of ``items`` = [(name, vertices, faces, dz)], one node each, translated by ``dz`` (mm)."""
    import trimesh
    from trimesh.exchange.gltf import export_glb

    scene = trimesh.Scene()
    for name, vertices, faces, dz in items:
        T = np.eye(4)
        T[2, 3] = dz
        scene.add_geometry(_trimesh(vertices, faces), geom_name=name, node_name=name, transform=T)
    scene.metadata["units"] = "mm"

    def tag(tree):
        tree["asset"]["extras"] = {"units": "mm", "writer": "catr_fab"}

    return export_glb(scene, include_normals=False, tree_postprocessor=tag)


def glb_bytes(vertices: np.ndarray, faces: np.ndarray, name: str = "tube") -> bytes:
    """glTF 2.0 binary of one mesh (float32 positions, mm) via trimesh."""
    return _scene_glb([(name, vertices, faces, 0.0)])


def assembly_glb_bytes(items) -> bytes:
    """The assembly: ``items`` = [(name, vertices, faces, z offset mm)], one named node per tube."""
    return _scene_glb(list(items))


def mesh_bytes(fmt: str, vertices: np.ndarray, faces: np.ndarray, name: str = "tube") -> bytes:
    """The bytes of one mesh in ``fmt`` (``stl``, ``3mf``, ``glb``)."""
    if fmt == "stl":
        return stl_bytes(vertices, faces)
    if fmt == "3mf":
        return threemf_bytes(vertices, faces, name)
    if fmt == "glb":
        return glb_bytes(vertices, faces, name)
    raise InputError(f"--format {fmt!r}: must be one of {', '.join(FORMATS)}")


def write_mesh(path: str | Path, vertices: np.ndarray, faces: np.ndarray, name: str = "tube") -> Path:
    """Write a mesh atomically; the format is the file's suffix."""
    path = Path(path)
    return write_bytes(path, mesh_bytes(path.suffix.lower().lstrip("."), vertices, faces, name))


# ------------------------------------------------------------------------------- reading


_VERTEX_RE = re.compile(rb'<vertex\s+x="([^"]*)"\s+y="([^"]*)"\s+z="([^"]*)"\s*/>')
_TRIANGLE_RE = re.compile(rb'<triangle\s+v1="(\d+)"\s+v2="(\d+)"\s+v3="(\d+)"\s*/>')


def _read_3mf(data: bytes):
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            names = [n for n in z.namelist() if n.lower().endswith(".model")]
            if not names:
                raise InputError("3MF archive has no .model part")
            model = z.read(names[0])
    except zipfile.BadZipFile as exc:
        raise InputError(f"not a 3MF (zip) file: {exc}") from None
    # Fast path for one mesh written with plain x, y, z / v1, v2, v3 attributes (ours and most
    # writers'); anything else goes through the XML parser.
    if model.count(b"<mesh") == 1:
        vs = _VERTEX_RE.findall(model)
        ts = _TRIANGLE_RE.findall(model)
        if len(vs) == model.count(b"<vertex ") and len(ts) == model.count(b"<triangle "):
            V = np.array(vs, dtype=float).reshape(-1, 3)
            F = np.array(ts, dtype=np.int64).reshape(-1, 3)
            return V, F
    root = ET.fromstring(model)
    ns = {"m": root.tag.split("}")[0].strip("{")} if root.tag.startswith("{") else {"m": ""}
    verts, tris = [], []
    offset = 0
    for mesh in root.iter(f"{{{ns['m']}}}mesh" if ns["m"] else "mesh"):
        vs = [(float(v.get("x")), float(v.get("y")), float(v.get("z"))) for v in mesh.iter() if v.tag.endswith("vertex")]
        ts = [(int(t.get("v1")), int(t.get("v2")), int(t.get("v3"))) for t in mesh.iter() if t.tag.endswith("triangle")]
        verts.extend(vs)
        tris.extend((a + offset, b + offset, c + offset) for a, b, c in ts)
        offset += len(vs)
    return np.asarray(verts, dtype=float).reshape(-1, 3), np.asarray(tris, dtype=np.int64).reshape(-1, 3)


def _is_binary_stl(data: bytes) -> bool:
    return len(data) >= 84 and len(data) == 84 + 50 * struct.unpack("<I", data[80:84])[0]


def _read_binary_stl(data: bytes, path: Path):
    """Parse a binary STL and weld bitwise-equal corners (an STL has no shared vertices)."""
    n = struct.unpack("<I", data[80:84])[0]
    rec = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    tri = np.frombuffer(data, dtype=rec, count=n, offset=84)["v"].reshape(-1, 3)
    if len(tri) == 0:
        raise InputError(f"mesh file {str(path)!r}: no triangles")
    keys = np.ascontiguousarray(tri).view(np.dtype((np.void, 12))).reshape(-1)
    uniq, inv = np.unique(keys, return_inverse=True)
    V = np.frombuffer(uniq.tobytes(), dtype="<f4").reshape(-1, 3).astype(np.float64)
    return V, inv.reshape(-1, 3).astype(np.int64)


def read_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and faces (m, 3) of a mesh file (STL, 3MF, GLB/glTF, OBJ, PLY, OFF…).

    STL stores each triangle's corners separately; they are welded where they are bitwise
    equal (trimesh's loader).  A multi-mesh scene (GLB) is concatenated in its world frame.

    Raises
    ------
    InputError
        Missing, unreadable or empty file.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"mesh file {str(path)!r}: no such file")
    data = path.read_bytes()
    if path.suffix.lower() == ".3mf":
        V, F = _read_3mf(data)
    else:
        import trimesh

        if path.suffix.lower() == ".stl" and _is_binary_stl(data):
            return _read_binary_stl(data, path)
        try:
            loaded = trimesh.load(io.BytesIO(data), file_type=path.suffix.lower().lstrip("."), force="mesh",
                                  process=False)
        except Exception as exc:  # noqa: BLE001 - any parser failure is bad input
            raise InputError(f"mesh file {str(path)!r}: cannot be read ({type(exc).__name__}: {exc})") from None
        V = np.asarray(loaded.vertices, dtype=float)
        F = np.asarray(loaded.faces, dtype=np.int64)
        if path.suffix.lower() == ".stl" and len(F):
            # weld bitwise-equal corners (an STL has no shared vertices)
            V, inv = np.unique(V, axis=0, return_inverse=True)
            F = inv.reshape(-1)[F]
    if len(F) == 0:
        raise InputError(f"mesh file {str(path)!r}: no triangles")
    return V, F


# ------------------------------------------------------------------- a whole design


def parse_formats(text: str | None) -> tuple[str, ...]:
    """``"stl,3mf"`` → ``("stl", "3mf")``; ``None`` → all formats.  Unknown names are bad input."""
    if text is None:
        return FORMATS
    items = tuple(dict.fromkeys(t.strip().lower() for t in str(text).split(",") if t.strip()))
    bad = [t for t in items if t not in FORMATS]
    if bad or not items:
        raise InputError(f"--format {text!r}: must be a comma-separated list of {', '.join(FORMATS)}")
    return items


def write_robot_meshes(robot, out: str | Path, *, formats=FORMATS, chord: float | None = None):
    """Mesh every tube of ``robot`` and write ``<segment>-<tube>.<fmt>`` and ``assembly.glb``.

    Returns ``(files, meshes, summary)``: written paths, ``{name: TubeMesh}`` and a plain-data
    summary (chord, per-tube triangles, segments per turn, seconds).
    """
    import time

    from ..mesh import DEFAULT_CHORD, assembly_placement, tube_mesh

    chord = DEFAULT_CHORD if chord is None else float(chord)
    if not (chord > 0 and chord < 0.1):
        raise InputError(f"--chord = {chord!r} mm: must be a positive chord error below 0.1 mm")
    out = Path(out)
    files, meshes, tubes = [], {}, []
    t0 = time.perf_counter()
    for seg, which, _tube in robot.tubes():
        t = time.perf_counter()
        m = tube_mesh(seg, which, chord=chord)
        dt = time.perf_counter() - t
        meshes[m.name] = m
        for fmt in formats:
            files.append(write_bytes(out / f"{m.name}.{fmt}", mesh_bytes(fmt, m.vertices, m.faces, m.name)))
        tubes.append({"name": m.name, "triangles": m.n_triangles, "vertices": int(len(m.vertices)),
                      "segments_per_turn": m.segments_per_turn, "genus": m.genus, "mesh_seconds": round(dt, 4)})
    place = assembly_placement(robot)
    files.append(write_bytes(out / "assembly.glb", assembly_glb_bytes(
        [(name, m.vertices, m.faces, place[name]) for name, m in meshes.items()])))
    summary = {"chord": chord, "units": "mm", "formats": list(formats), "tubes": tubes,
               "assembly": {name: {"z_offset": place[name]} for name in meshes},
               "frame": ("per tube: axis z, base end at z = 0, outer spine at +x, inner spine at -x (SPEC §1); "
                         "assembly: proximal pattern starts at z = 0, segments straight, patterns end to end"),
               "seconds": round(time.perf_counter() - t0, 4)}
    return files, meshes, summary
