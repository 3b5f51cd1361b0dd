"""GLB (glTF 2.0 binary) of the tube meshes and of the assembly (docs/files.md "Meshes"; docs/model.md §8).

Written with numpy (no per-vertex Python), deterministic (the same mesh gives the same bytes):

* **GLB** (glTF 2.0 binary) as the glTF spec asks: **metres, +Y up** — the tube frame (mm,
  axis z, outer spine at +x) is mapped by ``(x, y, z) mm → (x, z, −y) / 1000 m`` (a proper
  rotation about x, then the unit), so the tube axis runs along +Y; one named node and one
  named mesh per tube, a material per tube role (outer / inner, distinct colours, so a viewer
  shows the nesting), float32 ``POSITION`` (the only position type glTF allows without an
  extension) in one bufferView per tube, a JSON chunk with sorted keys and no time or random
  identifier.  Indices are ``uint16`` (half the bytes of ``uint32``; a third off the file): a
  tube of at most 65,535 vertices (every shipped tube) is one primitive; a larger one is split,
  in its stored triangle order, into primitives whose ``POSITION`` accessors are windows of at
  most 65,535 vertices into that one view (``byteOffset`` = first vertex × 12, the window's
  ``min``/``max``; windows may overlap, no vertex is copied) with indices relative to the window
  start.  A mesh with a triangle spanning more indices is first renumbered along the tube
  axis (:func:`_local_order`), and keeps one ``uint32`` primitive only if that does not help.
  :func:`catr_fab.io.meshfiles.read_mesh` welds the primitives back into one mesh in the tube
  frame, mm.
"""

from __future__ import annotations

import json
import struct

import numpy as np

from catr_fab.errors import InputError

__all__ = ["GLTF_SCALE", "ROLE_COLOURS", "assembly_glb_bytes", "from_gltf_frame", "glb_bytes", "glb_from_parts",
           "glb_part", "to_gltf_frame"]


#: glTF is metres: the tube frame's millimetres are scaled by this.
GLTF_SCALE = 1e-3

#: Base colours (linear RGBA) of the tube roles, so a viewer tells the nested tubes apart.
ROLE_COLOURS = {"outer": [0.80, 0.62, 0.20, 1.0], "inner": [0.25, 0.45, 0.80, 1.0]}


def to_gltf_frame(vertices: np.ndarray) -> np.ndarray:
    """Tube frame (mm, axis z) → glTF (m, +Y up): ``(x, y, z) → (x, z, −y) · 1e-3``."""
    V = np.asarray(vertices, dtype=np.float64)
    return np.column_stack([V[:, 0], V[:, 2], -V[:, 1]]) * GLTF_SCALE


def from_gltf_frame(vertices: np.ndarray) -> np.ndarray:
    """glTF (m, +Y up) → tube frame (mm, axis z), the inverse of :func:`to_gltf_frame`."""
    V = np.asarray(vertices, dtype=np.float64) / GLTF_SCALE
    return np.column_stack([V[:, 0], -V[:, 2], V[:, 1]])


def _role(name: str) -> str:
    return "inner" if name.endswith("inner") else "outer"


#: Vertices one ``uint16``-indexed primitive may address: indices 0..65534, since glTF 2.0
#: forbids the largest value of the index type (65535, the primitive-restart value) in indices.
_U16_WINDOW = 65535
_UINT16, _UINT32, _FLOAT = 5123, 5125, 5126


def _u16_windows(F: np.ndarray, n: int):
    """Windows ``(first triangle, end triangle, first vertex, end vertex)`` of ``uint16`` primitives.

    Triangles are taken in their stored order; a window grows while its triangles' vertex
    indices span fewer than :data:`_U16_WINDOW` values (the mesh builder stacks congruent cells
    along z, so consecutive triangles use nearby indices).  ``None`` when some triangle alone spans
    more (then the tube keeps ``uint32`` indices).  A mesh of at most 65,535 vertices is one window.
    """
    if n <= _U16_WINDOW:
        return [(0, len(F), 0, n)]
    lo = np.minimum(np.minimum(F[:, 0], F[:, 1]), F[:, 2])   # column by column: ~9x faster than axis=1
    hi = np.maximum(np.maximum(F[:, 0], F[:, 1]), F[:, 2])
    if not len(F) or int((hi - lo).max()) >= _U16_WINDOW:
        return None
    out, s, block = [], 0, 1 << 16
    while s < len(F):
        e = min(len(F), s + block)
        cl = np.minimum.accumulate(lo[s:e])
        ch = np.maximum.accumulate(hi[s:e])
        over = np.flatnonzero(ch - cl >= _U16_WINDOW)
        if not len(over) and e < len(F):        # the window may reach past this block: look further
            block *= 2
            continue
        k = int(over[0]) if len(over) else e - s  # triangles in this window
        out.append((s, s + k, int(cl[k - 1]), int(ch[k - 1]) + 1))
        s += k
    return out


def _bounds(cols: np.ndarray) -> tuple[list, list]:
    """``min`` / ``max`` of positions given as three contiguous rows (x, y, z): fast reductions."""
    if not cols.shape[1]:
        return [0.0] * 3, [0.0] * 3
    return [float(c) for c in cols.min(axis=1)], [float(c) for c in cols.max(axis=1)]


def _local_order(pos: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same mesh with its vertices in order along the tube axis (glTF ``y``), then its
    triangles in order of their first vertex, so that every triangle uses nearby indices.

    The builder numbers the outer surface's vertices first and the inner copies after them, so a
    wall triangle spans half the mesh; a tube of more than 2 × 65,535 vertices (six times the
    paper's slits) then fits no ``uint16`` window.  Sorted along the axis, a triangle spans one
    pitch of vertices.  Stable sorts keep the bytes deterministic.
    """
    order = np.argsort(pos[:, 1], kind="stable")
    new = np.empty(len(order), dtype=np.int64)
    new[order] = np.arange(len(order))
    G = new[F]
    first = np.minimum(np.minimum(G[:, 0], G[:, 1]), G[:, 2])
    return np.ascontiguousarray(pos[order]), G[np.argsort(first, kind="stable")]


def glb_part(vertices: np.ndarray, faces: np.ndarray) -> dict:
    """The binary payload of one glTF mesh: float32 positions (m, +Y up), indices, primitives.

    ``primitives`` lists, per glTF primitive, the window of the positions its ``POSITION``
    accessor covers (first vertex, count, bounds) and the slice of the index bytes it uses; the
    indices are ``uint16`` relative to the window start (``index_type`` 5123), or ``uint32`` in
    one primitive when :func:`_u16_windows` finds no windows (5125).
    """
    pos = np.ascontiguousarray(to_gltf_frame(vertices), dtype="<f4")
    F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(F) and (F.min() < 0 or F.max() >= len(pos) or len(pos) >= 2**32):
        raise InputError("GLB: a face refers to a vertex that does not exist")
    windows = _u16_windows(F, len(pos))
    if windows is None:
        pos, F = _local_order(pos, F)
        windows = _u16_windows(F, len(pos))
    cols = np.ascontiguousarray(pos.T)
    prims, chunks, at = [], [], 0
    if windows is None:
        chunks.append(np.ascontiguousarray(F, dtype="<u4").tobytes())
        lo, hi = _bounds(cols)
        prims.append({"first_vertex": 0, "vertices": len(pos), "min": lo, "max": hi,
                      "index_offset": 0, "index_count": int(F.size)})
    for t0, t1, v0, v1 in windows or ():
        chunks.append(np.ascontiguousarray(F[t0:t1] - v0, dtype="<u2").tobytes())
        lo, hi = _bounds(cols[:, v0:v1])
        prims.append({"first_vertex": v0, "vertices": v1 - v0, "min": lo, "max": hi,
                      "index_offset": at, "index_count": 3 * (t1 - t0)})
        at += len(chunks[-1])
    return {"positions": pos.tobytes(), "indices": b"".join(chunks), "vertices": len(pos),
            "index_type": _UINT32 if windows is None else _UINT16, "primitives": prims}


def glb_from_parts(items) -> bytes:
    """GLB of ``items`` = [(name, part, dz)]: one node per item, translated by ``dz`` (mm) along the tube axis.

    Per tube: one positions bufferView (``byteStride`` 12, as a view shared by several accessors
    must declare) and one index bufferView, each padded to 4 bytes; per primitive a ``POSITION``
    accessor windowing the positions (``byteOffset`` = first vertex × 12) and an index accessor.
    """
    chunks, views, accessors, meshes, nodes = [], [], [], [], []
    roles = sorted({_role(name) for name, _, _ in items}, key=("outer", "inner").index)
    materials = [{"name": f"{role} tube", "doubleSided": False,
                  "pbrMetallicRoughness": {"baseColorFactor": ROLE_COLOURS[role], "metallicFactor": 0.9,
                                           "roughnessFactor": 0.35}} for role in roles]
    offset = 0
    for k, (name, part, dz) in enumerate(items):
        for data, extra in ((part["positions"], {"target": 34962, "byteStride": 12}),
                            (part["indices"], {"target": 34963})):
            views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data), **extra})
            chunks.append(data)
            offset += len(data)
            pad = -len(data) % 4
            if pad:
                chunks.append(b"\0" * pad)
                offset += pad
        primitives = []
        for p in part["primitives"]:
            pos_acc = {"bufferView": 2 * k, "componentType": _FLOAT, "count": p["vertices"], "type": "VEC3",
                       "min": p["min"], "max": p["max"]}
            idx_acc = {"bufferView": 2 * k + 1, "componentType": part["index_type"], "count": p["index_count"],
                       "type": "SCALAR"}
            if p["first_vertex"]:
                pos_acc["byteOffset"] = 12 * p["first_vertex"]
            if p["index_offset"]:
                idx_acc["byteOffset"] = p["index_offset"]
            accessors += [pos_acc, idx_acc]
            primitives.append({"attributes": {"POSITION": len(accessors) - 2}, "indices": len(accessors) - 1,
                               "mode": 4, "material": roles.index(_role(name))})
        meshes.append({"name": name, "primitives": primitives})
        node = {"name": name, "mesh": k}
        if dz:
            node["translation"] = [0.0, float(dz) * GLTF_SCALE, 0.0]
        nodes.append(node)
    tree = {"asset": {"version": "2.0", "generator": "catr_fab"},
            "scene": 0, "scenes": [{"nodes": list(range(len(nodes)))}], "nodes": nodes, "meshes": meshes,
            "materials": materials, "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": offset}]}
    js = json.dumps(tree, sort_keys=True, separators=(",", ":")).encode("utf-8")
    js += b" " * (-len(js) % 4)
    total = 12 + 8 + len(js) + 8 + offset
    return b"".join([struct.pack("<III", 0x46546C67, 2, total), struct.pack("<II", len(js), 0x4E4F534A), js,
                     struct.pack("<II", offset, 0x004E4942), *chunks])


def glb_bytes(vertices: np.ndarray, faces: np.ndarray, name: str = "tube") -> bytes:
    """glTF 2.0 binary of one mesh (float32 positions; metres, +Y up)."""
    return glb_from_parts([(name, glb_part(vertices, faces), 0.0)])


def assembly_glb_bytes(items) -> bytes:
    """The assembly: ``items`` = [(name, vertices, faces, z offset mm)], one named node per tube."""
    return glb_from_parts([(name, glb_part(V, F), dz) for name, V, F, dz in items])
