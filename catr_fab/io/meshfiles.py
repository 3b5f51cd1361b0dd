"""Mesh files: binary STL, 3MF, GLB per tube and the assembly GLB (docs/files.md "Meshes"; docs/model.md §8).

Every writer returns ``bytes`` (testable in memory) and is deterministic: the same mesh gives
the same bytes.  All three are packed with numpy here (no per-vertex Python), which also lets
them run in threads: numpy and zlib release the GIL on large arrays.

* **STL** (binary, float32) in trimesh's record layout (header, count, then normal + three
  corners + zero attribute per triangle); the header names the tool and the unit.  trimesh's
  own export is 10× slower on these meshes.
* **GLB** (glTF 2.0 binary, metres, +Y up): :mod:`catr_fab.io.gltf`.
* **3MF** is written with the standard library: the XML rows formatted in numpy (3-digit lookup
  tables, dropped characters as NUL removed by ``bytes.translate``), the archive by ``zipfile``
  with fixed :class:`zipfile.ZipInfo` (1980-01-01, fixed order, deflate level 6 of the zlib that
  Python carries), so the bytes do not depend on which optional compressor is installed.
  trimesh's 3MF exporter stamps every object with a random ``uuid4`` and the entries with the
  current time.  ``unit="millimeter"``, vertices in fixed point with 9 decimals (1 pm).

Units: STL and 3MF in millimetres (3MF says so; the STL header says "units mm"); GLB in metres.
"""

from __future__ import annotations

import functools
import io
import re
import struct
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from catr_fab.errors import InputError
from catr_fab.io.atomic import write_bytes
from catr_fab.io.gltf import (
    assembly_glb_bytes,
    from_gltf_frame,
    glb_bytes,
    to_gltf_frame,
)

__all__ = [
    "FORMATS",
    "assembly_glb_bytes",
    "from_gltf_frame",
    "glb_bytes",
    "mesh_bytes",
    "read_mesh",
    "stl_bytes",
    "threemf_bytes",
    "to_gltf_frame",
    "write_mesh",
]

FORMATS = ("stl", "3mf", "glb")

_STL_HEADER = b"catr_fab binary STL, units mm"
_STL_RECORD = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
#: zlib's level for the 3MF parts: the default, a fair size/speed balance on XML.
_ZIP_LEVEL = 6
_3MF_NS = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"


def stl_bytes(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """Binary STL (float32 coordinates, mm) with a fixed 80-byte header.

    Normals are the unit normals of the float32 corners as stored, computed in float64 (zero
    for a degenerate face, as trimesh writes them), so that a reader recomputing them from the
    file agrees (admesh otherwise "fixes" those of long sliver facets).
    """
    F = np.asarray(faces, dtype=np.int64)
    V32 = np.asarray(vertices, dtype=np.float64).astype(np.float32)
    V32d = V32.astype(np.float64)             # the stored corners, exactly, for the normals
    rec = np.empty(len(F), dtype=_STL_RECORD)
    rec["attr"] = 0
    for k in range(3):
        rec["v"][:, k] = V32[F[:, k]]
    p0, p1, p2 = (V32d[F[:, k]] for k in range(3))
    u = p1 - p0
    v = p2 - p0
    n = np.empty_like(u)
    n[:, 0] = u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1]
    n[:, 1] = u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2]
    n[:, 2] = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    norm = np.sqrt(np.einsum("ij,ij->i", n, n))
    np.divide(n, norm[:, None], out=n, where=norm[:, None] > 0)
    n[norm == 0] = 0.0
    rec["normal"] = n
    header = _STL_HEADER.ljust(80, b"\0") + struct.pack("<I", len(F))
    return header + rec.tobytes()


# --------------------------------------------------------------------------------- 3MF

#: "ddd" + NUL for 0..999, one little-endian word each: a row of words is its text once the NULs
#: are dropped.
_D3 = np.frombuffer(b"".join(b"%03d\0" % i for i in range(1000)), dtype="<u4")
_KEEP_LAST = np.array([0, 0x00FF0000, 0x00FFFF00, 0x00FFFFFF], dtype="<u4")   # last k of 3 digits
_POINT = np.frombuffer(b".\0\0\0", dtype="<u4")[0]
_ROWS_PER_BLOCK = 1 << 16


def _int_words(a: np.ndarray, groups: int) -> list:
    """Words of the decimal digits of ``0 <= a < 1000**groups``, leading zeros as NUL."""
    nd = np.searchsorted(10 ** np.arange(1, 3 * groups, dtype=np.int64), a, side="right") + 1
    words = []
    rest = a
    for k in range(groups):                                 # least significant group first
        words.append(_D3[rest % 1000] & _KEEP_LAST[np.clip(nd - 3 * k, 0, 3)])
        rest = rest // 1000
    return words[::-1]


def _fixed_words(x: np.ndarray, int_groups: int) -> list:
    """Words of ``x`` in fixed point with 9 decimals: sign, integer digits, point, 9 decimals.

    The sign of a non-negative number and the leading zeros of the integer part (one digit
    kept) are NUL; the nine decimals are always written (a fixed width formats fastest).
    """
    q = np.rint(x * 1e9).astype(np.int64)
    a = np.abs(q)
    ip = a // 1_000_000_000
    fr = a - ip * 1_000_000_000
    sign = np.where(q < 0, ord("-"), 0).astype("<u4")
    return [sign, *_int_words(ip, int_groups), _POINT, _D3[fr // 1_000_000], _D3[(fr // 1000) % 1000], _D3[fr % 1000]]


def _text_words(text: str) -> list:
    b = text.encode("ascii")
    return list(np.frombuffer(b + b"\0" * (-len(b) % 4), dtype="<u4"))


def _rows_text(columns: list, n: int) -> bytes:
    """Row-major text of ``n`` rows from word columns (arrays of n words or scalar words)."""
    W = np.empty((len(columns), n), dtype="<u4")
    for j, c in enumerate(columns):
        W[j] = c
    return W.T.tobytes().translate(None, b"\0")


def _groups_for(max_int: int) -> int:
    return max(1, -(-len(str(int(max_int))) // 3))


def _vertex_blocks(V: np.ndarray):
    if not np.all(np.isfinite(V)) or (len(V) and np.abs(V).max() >= 1e9):
        raise InputError("3MF: vertex coordinates must be finite and below 1e9 mm")
    g = _groups_for(np.abs(V).max() if len(V) else 0)
    for i in range(0, len(V), _ROWS_PER_BLOCK):
        B = V[i:i + _ROWS_PER_BLOCK]
        cols = (_text_words('<vertex x="') + _fixed_words(B[:, 0], g) + _text_words('" y="')
                + _fixed_words(B[:, 1], g) + _text_words('" z="') + _fixed_words(B[:, 2], g)
                + _text_words('"/>\n'))
        yield _rows_text(cols, len(B))


@functools.lru_cache(maxsize=1)
def _index_text_table() -> np.ndarray:
    """The digits of 0..999999 as two words each (8 MB, once): a lookup instead of divisions."""
    return np.stack(_int_words(np.arange(1_000_000, dtype=np.int64), 2), axis=1)


def _triangle_blocks(F: np.ndarray):
    n = int(F.max()) + 1 if len(F) else 1
    table = _index_text_table() if n <= 1_000_000 else None
    g = 2 if table is not None else _groups_for(n)
    for i in range(0, len(F), _ROWS_PER_BLOCK):
        B = F[i:i + _ROWS_PER_BLOCK]
        if table is not None:
            v = [[table[B[:, k], 0], table[B[:, k], 1]] for k in range(3)]
        else:
            v = [_int_words(B[:, k], g) for k in range(3)]
        cols = (_text_words('<triangle v1="') + v[0] + _text_words('" v2="') + v[1] + _text_words('" v3="')
                + v[2] + _text_words('"/>\n'))
        yield _rows_text(cols, len(B))


def threemf_bytes(vertices: np.ndarray, faces: np.ndarray, name: str = "tube") -> bytes:
    """3MF core-spec archive of one object, mm, deterministic (see module doc)."""
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64)
    if len(F) and (F.min() < 0 or F.max() >= len(V)):
        raise InputError("3MF: a face refers to a vertex that does not exist")
    head = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<model unit="millimeter" xml:lang="en-US" xmlns="{_3MF_NS}">\n'
        '<metadata name="Application">catr_fab</metadata>\n'
        f'<resources>\n<object id="1" name="{_xml_attr(name)}" type="model">\n<mesh>\n<vertices>\n')
    middle = "</vertices>\n<triangles>\n"
    tail = '</triangles>\n</mesh>\n</object>\n</resources>\n<build>\n<item objectid="1"/>\n</build>\n</model>\n'
    content_types = (
        b'<?xml version="1.0" encoding="UTF-8"?>\n'
        b'<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
        b'<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
        b'<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
        b"</Types>\n")
    rels = (
        b'<?xml version="1.0" encoding="UTF-8"?>\n'
        b'<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
        b'<Relationship Target="/3D/3dmodel.model" Id="rel0" '
        b'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
        b"</Relationships>\n")

    model = b"".join([head.encode("utf-8"), *_vertex_blocks(V), middle.encode("ascii"), *_triangle_blocks(F),
                      tail.encode("ascii")])
    return _zip([("[Content_Types].xml", content_types), ("_rels/.rels", rels), ("3D/3dmodel.model", model)])


def _zip(entries) -> bytes:
    """ZIP archive of ``entries`` = [(name, data)], deflated by ``zipfile``, in order, dated 1980-01-01.

    Every entry gets the same fixed :class:`zipfile.ZipInfo` fields (date, system, permissions),
    so the archive's bytes depend only on the data and on zlib.
    """
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in entries:
            info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3                      # unix, whatever the host
            info.external_attr = 0o100644 << 16
            zf.writestr(info, data, compress_type=zipfile.ZIP_DEFLATED, compresslevel=_ZIP_LEVEL)
    return buf.getvalue()


def _xml_attr(text: str) -> str:
    return (text.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;").replace(">", "&gt;"))


# --------------------------------------------------------------------------------- GLB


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


def _weld_equal(V: np.ndarray, F: np.ndarray):
    """Merge bitwise-equal vertices, keeping the first occurrences in their order (a mesh
    without repeats comes back unchanged)."""
    keys = np.ascontiguousarray(V, dtype=np.float64).view(np.dtype((np.void, 24))).reshape(-1)
    _uniq, first, inv = np.unique(keys, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return V[first[order]], rank[inv.reshape(-1)][F]


def read_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and faces (m, 3) of a mesh file (STL, 3MF, GLB/glTF, OBJ, PLY, OFF…).

    STL stores each triangle's corners separately; they are welded where they are bitwise
    equal (trimesh's loader).  A multi-mesh scene (GLB) is concatenated in its world frame, and
    its bitwise-equal vertices are welded too (our GLB splits a large tube into primitives whose
    vertex windows overlap), so a tube reads back as one closed mesh.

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
        if path.suffix.lower() in (".glb", ".gltf") and len(F):
            # a tube written as several windowed primitives comes back with the vertices shared by
            # overlapping windows repeated: weld them, then glTF (m, +Y up) → tube frame (mm, axis z)
            V, F = _weld_equal(V, F)
            V = from_gltf_frame(V)
        if path.suffix.lower() == ".stl" and len(F):
            # weld bitwise-equal corners (an STL has no shared vertices)
            V, inv = np.unique(V, axis=0, return_inverse=True)
            F = inv.reshape(-1)[F]
    if len(F) == 0:
        raise InputError(f"mesh file {str(path)!r}: no triangles")
    return V, F
