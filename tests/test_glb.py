"""GLB layout (docs/model.md §8): uint16 indices in windowed primitives, read back as one welded tube.

The files are decoded here with numpy alone (not trimesh), so the layout is checked as glTF 2.0
defines it: accessor windows into one positions view per tube, bounds per window, indices below
the window size and never 65535 (the primitive-restart value glTF forbids), 4-byte alignment.
"""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest

from catr_fab.io.meshfiles import from_gltf_frame, glb_bytes, read_mesh, to_gltf_frame
from catr_fab.mesh.build import tube_mesh
from catr_fab.tolerances import SHIP_CHORD

_DTYPES = {5123: "<u2", 5125: "<u4", 5126: "<f4"}
#: Vertices a uint16 primitive may address: indices 0..65534 (65535 is the restart value glTF forbids).
_U16_WINDOW = 65535


def _decode(data: bytes):
    """(tree, [(mesh name, [(positions window, indices, componentType)])]) of a GLB."""
    magic, version, total = struct.unpack_from("<III", data, 0)
    assert (magic, version, total) == (0x46546C67, 2, len(data))
    jlen, jtype = struct.unpack_from("<II", data, 12)
    assert jtype == 0x4E4F534A and jlen % 4 == 0
    tree = json.loads(data[20:20 + jlen])
    blen, btype = struct.unpack_from("<II", data, 20 + jlen)
    assert btype == 0x004E4942 and blen == tree["buffers"][0]["byteLength"] and blen % 4 == 0
    binary = data[28 + jlen:28 + jlen + blen]
    assert len(binary) == blen
    for v in tree["bufferViews"]:
        assert v["byteOffset"] % 4 == 0 and v["byteOffset"] + v["byteLength"] <= blen

    def read(acc_index):
        acc = tree["accessors"][acc_index]
        view = tree["bufferViews"][acc["bufferView"]]
        width = 3 if acc["type"] == "VEC3" else 1
        dtype = np.dtype(_DTYPES[acc["componentType"]])
        start = view["byteOffset"] + acc.get("byteOffset", 0)
        assert acc.get("byteOffset", 0) % dtype.itemsize == 0
        assert acc.get("byteOffset", 0) + acc["count"] * width * dtype.itemsize <= view["byteLength"]
        return acc, np.frombuffer(binary, dtype=dtype, count=acc["count"] * width, offset=start).reshape(-1, width)

    meshes = []
    for m in tree["meshes"]:
        prims = []
        for p in m["primitives"]:
            assert p["mode"] == 4
            pacc, pos = read(p["attributes"]["POSITION"])
            iacc, idx = read(p["indices"])
            assert tree["bufferViews"][pacc["bufferView"]].get("byteStride") == 12
            assert tree["bufferViews"][iacc["bufferView"]]["target"] == 34963
            assert pacc["min"] == [float(c) for c in pos.min(axis=0)]      # exact bounds of the window
            assert pacc["max"] == [float(c) for c in pos.max(axis=0)]
            prims.append((pos, idx.reshape(-1, 3).astype(np.int64), iacc["componentType"]))
        meshes.append((m["name"], prims))
    return tree, meshes


def _canonical(T: np.ndarray) -> np.ndarray:
    """Triangles of vertex ids rotated to start at their least id (winding kept), rows sorted."""
    r = np.argmin(T, axis=1)
    T = np.stack([T[np.arange(len(T)), (r + k) % 3] for k in range(3)], axis=1)
    return T[np.lexsort(T.T[::-1])]


def _same_triangles(Va, Fa, Vb, Fb) -> bool:
    """Same set of triangles, each as its three vertex coordinates in order (up to rotation)."""
    _u, ids = np.unique(np.vstack([Va, Vb]), axis=0, return_inverse=True)
    ids = ids.reshape(-1)
    return np.array_equal(_canonical(ids[:len(Va)][Fa]), _canonical(ids[len(Va):][Fb]))


def _stored(V: np.ndarray) -> np.ndarray:
    """What a GLB holds of the tube-frame vertices, back in the tube frame: the float32 metres."""
    return from_gltf_frame(to_gltf_frame(V).astype("<f4").astype(np.float64))


def _check_file(data: bytes, V: np.ndarray, F: np.ndarray, tmp_path, name: str):
    """The decoded primitives and :func:`read_mesh` both give the tube's triangles."""
    tree, meshes = _decode(data)
    assert [m for m, _ in meshes] == [name] and [n["name"] for n in tree["nodes"]] == [name]
    (_, prims), = meshes
    pos_all = np.frombuffer(data, dtype="<f4", count=3 * len(V),
                            offset=28 + struct.unpack_from("<I", data, 12)[0]).reshape(-1, 3)
    tris = []
    for pos, idx, ctype in prims:
        assert idx.min() >= 0 and idx.max() < len(pos)
        if ctype == 5123:
            assert len(pos) <= _U16_WINDOW and idx.max() < 65535
        tris.append(pos[idx].reshape(-1, 3))
    # the windows' triangles are the tube's triangles (the positions view may hold them renumbered
    # along the axis, :func:`catr_fab.io.gltf._local_order`), each with its winding
    got = np.vstack(tris).reshape(-1, 3, 3)
    Vg, Fg = np.unique(got.reshape(-1, 3), axis=0, return_inverse=True)
    assert _same_triangles(Vg.astype(np.float64), Fg.reshape(-1, 3),
                           to_gltf_frame(V).astype("<f4").astype(np.float64), np.asarray(F))
    assert len(pos_all) == len(V)
    path = tmp_path / f"{name}.glb"
    path.write_bytes(data)
    Vr, Fr = read_mesh(path)
    assert len(Vr) == len(V) and len(Fr) == len(F)                 # welded: no vertex repeated
    assert len(np.unique(Vr, axis=0)) == len(Vr)
    assert _same_triangles(Vr, Fr, _stored(V), np.asarray(F))
    return tree, prims


@pytest.mark.parametrize("which", ["outer", "inner"])
@pytest.mark.parametrize("seg_index", [0, 1])
def test_paper_tubes_are_uint16_and_read_back_as_the_same_triangles(paper_robot, tmp_path, seg_index, which):
    m = tube_mesh(paper_robot.segments[seg_index], which, chord=SHIP_CHORD)
    data = glb_bytes(m.vertices, m.faces, m.name)
    tree, prims = _check_file(data, m.vertices, m.faces, tmp_path, m.name)
    assert {a["componentType"] for a in tree["accessors"] if a["type"] == "SCALAR"} == {5123}
    assert len(prims) == 1 and len(m.vertices) <= _U16_WINDOW     # every shipped tube: one primitive
    # 12 bytes per vertex and 6 per triangle (each view padded to 4), plus the JSON
    binary = struct.unpack_from("<I", data, 20 + struct.unpack_from("<I", data, 12)[0])[0]
    assert binary == 12 * len(m.vertices) + 6 * len(m.faces) + (-6 * len(m.faces) % 4)


def test_large_tube_is_split_into_uint16_windows(paper_robot, tmp_path):
    m = tube_mesh(paper_robot.segments[0], "inner", chord=4e-4)       # 91k vertices: over one window
    assert len(m.vertices) > _U16_WINDOW
    data = glb_bytes(m.vertices, m.faces, m.name)
    assert data == glb_bytes(m.vertices, m.faces, m.name)
    tree, prims = _check_file(data, m.vertices, m.faces, tmp_path, m.name)
    assert len(prims) > 1 and {c for _, _, c in prims} == {5123}
    # one positions view shared by the windows: no vertex is written twice
    assert len({a["bufferView"] for a in tree["accessors"] if a["type"] == "VEC3"}) == 1
    assert tree["bufferViews"][0]["byteLength"] == 12 * len(m.vertices)
    assert all(a.get("byteOffset", 0) % 12 == 0 for a in tree["accessors"] if a["type"] == "VEC3")


def test_vertices_far_apart_in_the_numbering_are_renumbered_along_the_axis(paper_robot, tmp_path):
    """The builder numbers the inner copies after the outer vertices, and a shuffled numbering
    is worse: either way triangles span more than a window, and the writer renumbers the
    vertices along the tube axis so that uint16 windows still hold them."""
    m = tube_mesh(paper_robot.segments[1], "inner", chord=4e-4)
    perm = np.random.default_rng(0).permutation(len(m.vertices))    # same tube, vertices shuffled
    V = np.empty_like(m.vertices)
    V[perm] = m.vertices
    F = perm[np.asarray(m.faces)]
    assert int((F.max(axis=1) - F.min(axis=1)).max()) >= _U16_WINDOW
    data = glb_bytes(V, F, m.name)
    _tree, prims = _check_file(data, V, F, tmp_path, m.name)
    assert len(prims) > 1 and {c for _, _, c in prims} == {5123}
    assert data == glb_bytes(V, F, m.name)


def test_a_triangle_spanning_more_than_a_window_along_the_axis_keeps_uint32(tmp_path):
    """A triangle that spans more than 65,535 vertices even in axial order: one uint32 primitive."""
    n = 70_000
    z = np.arange(n, dtype=float)
    V = np.column_stack([np.cos(z), np.sin(z), z])
    F = np.array([[0, 1, n - 1], [1, 2, n - 1]])
    tree, prims = _check_file(glb_bytes(V, F, "long"), V, F, tmp_path, "long")
    assert len(prims) == 1 and prims[0][2] == 5125
    assert tree["accessors"][0]["count"] == len(V)


def test_windows_of_a_synthetic_stack_cover_every_triangle_once(tmp_path):
    """Rings of 16 vertices stacked along z (a capped prism), 8,000 rings: 128,000 vertices."""
    k, n = 16, 8000
    t = 2 * np.pi * np.arange(k) / k
    V = np.column_stack([np.tile(np.cos(t), n), np.tile(np.sin(t), n), np.repeat(np.arange(n, dtype=float), k)])
    a = np.arange(n - 1)[:, None] * k + np.arange(k)[None, :]
    b = a - np.arange(k) + (np.arange(k) + 1) % k
    side = np.concatenate([np.stack([a, b, a + k], -1), np.stack([b, b + k, a + k], -1)], axis=1).reshape(-1, 3)
    fan = np.stack([np.zeros(k - 2, int), np.arange(2, k), np.arange(1, k - 1)], -1)
    F = np.vstack([fan, side, fan[:, ::-1] + (n - 1) * k])
    _tree, prims = _check_file(glb_bytes(V, F, "stack"), V, F, tmp_path, "stack")
    assert len(prims) == 2 and {c for _, _, c in prims} == {5123}
    Vr, Fr = read_mesh(tmp_path / "stack.glb")
    from catr_fab.mesh.topology import topology

    assert topology(Vr, Fr)["genus"] == 0
