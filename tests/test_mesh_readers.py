"""The shipped meshes read back by programs other than ours.

* every 3MF by ``lib3mf``, the 3MF Consortium's reader: unit millimetre, no reader warning, a
  manifold oriented mesh with our vertex and triangle counts and our volume;
* every GLB by the Khronos glTF validator (npm ``gltf-validator``; ``.ci/run`` installs it under
  ``.ci/node``): 0 errors and 0 warnings — the shipped ones (one ``uint16`` primitive per tube) and
  the other two layouts of docs/model.md §8: a tube over 65,535 vertices split into windowed
  ``uint16`` primitives, and the ``uint32`` fallback;
* every STL by trimesh's own loader: closed, consistently wound, genus 1 + N, our volume;
* the 3MF bytes do not depend on whether an optional compressor is installed.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from catr_fab.pipeline.mesh_files import write_robot_meshes
from catr_fab.mesh.topology import mesh_volume

ROOT = Path(__file__).resolve().parents[1]
VALIDATOR = ROOT / ".ci" / "node" / "node_modules" / "gltf-validator"


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    from catr_fab import load_design

    out = tmp_path_factory.mktemp("meshes")
    files, meshes, _summary = write_robot_meshes(load_design(), out, durable=False)
    return out, files, meshes


def test_every_stl_reads_in_trimesh(shipped):
    """trimesh's own STL loader (it merges the corners itself): closed, genus 1 + N, same volume."""
    import trimesh

    from catr_fab import load_design

    out, _files, meshes = shipped
    robot = load_design()
    for seg, which, tube in robot.tubes():
        name = f"{seg.name}-{which}"
        m = meshes[name]
        loaded = trimesh.load(str(out / f"{name}.stl"), force="mesh")
        assert loaded.is_watertight and loaded.is_winding_consistent
        assert len(loaded.faces) == len(m.faces)
        assert (2 - loaded.euler_number) // 2 == 1 + tube.slits.N
        # float32 corners: the volume moves by < 1e-6 relative at z ≤ 70 mm
        assert loaded.volume == pytest.approx(mesh_volume(m.vertices, m.faces), rel=1e-6)


def test_every_3mf_reads_in_lib3mf(shipped):
    lib3mf = pytest.importorskip("lib3mf")
    out, _files, meshes = shipped
    wrapper = lib3mf.get_wrapper()
    for name, m in meshes.items():
        model = wrapper.CreateModel()
        reader = model.QueryReader("3mf")
        reader.ReadFromFile(str(out / f"{name}.3mf"))
        assert reader.GetWarningCount() == 0
        assert model.GetUnit() == lib3mf.ModelUnit.MilliMeter
        objects = model.GetMeshObjects()
        assert objects.MoveNext()
        obj = objects.GetCurrentMeshObject()
        assert obj.GetName() == name
        assert (obj.GetVertexCount(), obj.GetTriangleCount()) == (len(m.vertices), len(m.faces))
        assert obj.IsManifoldAndOriented()
        V = np.array([v.Coordinates[0:3] for v in obj.GetVertices()], dtype=float)
        F = np.array([t.Indices[0:3] for t in obj.GetTriangleIndices()], dtype=np.int64)
        # lib3mf keeps float32 coordinates: the volume moves by < 1e-6 relative at z ≤ 70 mm
        np.testing.assert_allclose(mesh_volume(V, F), mesh_volume(m.vertices, m.faces), rtol=1e-6)
        assert not objects.MoveNext()   # one object per file


_NO_VALIDATOR = pytest.mark.skipif(
    shutil.which("node") is None or not VALIDATOR.is_dir(),
    reason="the Khronos glTF validator is not installed (.ci/run installs it: npm gltf-validator)")


def _validate(path: Path) -> None:
    env = {**os.environ, "NODE_PATH": str(VALIDATOR.parent)}
    res = subprocess.run(["node", str(ROOT / "tests" / "tools" / "gltf_validate.js"), str(path)],
                         capture_output=True, text=True, env=env, timeout=120, check=False)
    assert res.returncode == 0, res.stderr
    report = json.loads(res.stdout)
    assert (report["errors"], report["warnings"]) == (0, 0), (path.name, report["messages"])
    return report


@_NO_VALIDATOR
def test_every_glb_passes_the_khronos_validator(shipped):
    _out, files, _meshes = shipped
    glbs = sorted(p for p in files if p.suffix == ".glb")
    assert len(glbs) == 5   # four tubes and the assembly
    for path in glbs:
        _validate(path)


@_NO_VALIDATOR
def test_split_and_uint32_glbs_pass_the_khronos_validator(tmp_path):
    from catr_fab import load_design
    from catr_fab.io.meshfiles import assembly_glb_bytes, glb_bytes
    from catr_fab.mesh.build import tube_mesh

    robot = load_design()
    big = tube_mesh(robot.segments[0], "inner", chord=4e-4)           # 91k vertices: 7 windows
    small = tube_mesh(robot.segments[1], "outer", chord=4e-3)
    perm = np.random.default_rng(0).permutation(len(big.vertices))   # spans over 65,535: uint32
    shuffled = np.empty_like(big.vertices)
    shuffled[perm] = big.vertices
    files = {"split.glb": glb_bytes(big.vertices, big.faces, big.name),
             "uint32.glb": glb_bytes(shuffled, perm[big.faces], big.name),
             "mixed.glb": assembly_glb_bytes([(big.name, big.vertices, big.faces, 0.0),
                                              (small.name, small.vertices, small.faces, 10.0),
                                              ("shuffled-inner", shuffled, perm[big.faces], 20.0)])}
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
        report = _validate(tmp_path / name)
        assert (report["errors"], report["warnings"]) == (0, 0)


def test_3mf_bytes_do_not_depend_on_an_optional_compressor():
    """The archive is ``zipfile``'s with fixed entries: hiding the ``deflate`` package changes nothing."""
    code = ("import sys, hashlib\n"
            "if sys.argv[1] == 'hide': sys.modules['deflate'] = None\n"
            "from catr_fab import load_design\n"
            "from catr_fab.io.meshfiles import threemf_bytes\n"
            "from catr_fab.mesh.build import tube_mesh\n"
            "seg = load_design().segments[1]\n"
            "m = tube_mesh(seg, 'inner', chord=4e-3)\n"
            "print(hashlib.sha256(threemf_bytes(m.vertices, m.faces, m.name)).hexdigest())\n")
    runs = [subprocess.run([sys.executable, "-c", code, mode], capture_output=True, text=True, check=True).stdout
            for mode in ("hide", "plain")]
    assert runs[0] == runs[1] and len(runs[0].strip()) == 64
    assert hashlib.sha256(b"").hexdigest() not in runs[0]
