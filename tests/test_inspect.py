"""Mesh inspection (docs/model.md §4.5, §8.4): polygon moments, the paper design vs docs/model.md §2, files, foreign meshes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from catr_fab import tolerances
from catr_fab.io.meshfiles import FORMATS, assembly_glb_bytes, mesh_bytes, read_mesh
from catr_fab.mesh.build import robot_meshes, tube_mesh
from catr_fab.mesh.inspection import inspect_mesh, tube_reference
from catr_fab.mesh.topology import topology
from catr_fab.physics.sections import polygon_moments, spine_section

# ------------------------------------------------------------------- polygon moments


def _regular(n, R, cw=False):
    t = 2 * math.pi * np.arange(n) / n
    ring = np.column_stack([R * np.cos(t), R * np.sin(t)])
    return ring[::-1] if cw else ring


def test_rectangle_offset_and_rotated():
    b, h, x0, y0 = 2.0, 0.5, 3.0, -1.0
    ring = np.array([[x0, y0], [x0 + b, y0], [x0 + b, y0 + h], [x0, y0 + h]])
    m = polygon_moments([ring])
    np.testing.assert_allclose(m.area, b * h, rtol=1e-14)
    np.testing.assert_allclose(m.centroid, (x0 + b / 2, y0 + h / 2), rtol=1e-14)
    np.testing.assert_allclose([m.I_xx, m.I_yy, m.I_xy], [h * b**3 / 12, b * h**3 / 12, 0.0], rtol=1e-12, atol=1e-15)
    # rotated by 30°: the tensor rotates, I_xy = (I_1 - I_2) sin(2a)/2 (Mohr)
    a = math.radians(30)
    Rm = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    r = polygon_moments([ring @ Rm.T])
    I1, I2 = h * b**3 / 12, b * h**3 / 12
    np.testing.assert_allclose(r.I_xy, (I1 - I2) * math.sin(2 * a) / 2, rtol=1e-12)
    np.testing.assert_allclose(r.central_along((math.cos(a), math.sin(a))), I1, rtol=1e-12)


def test_triangle_centroid_and_moment():
    m = polygon_moments([np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 6.0]])])
    np.testing.assert_allclose(m.area, 9.0, rtol=1e-14)
    np.testing.assert_allclose(m.centroid, (1.0, 2.0), rtol=1e-14)
    np.testing.assert_allclose(m.I_yy, 3.0 * 6.0**3 / 36, rtol=1e-12)   # b h³/36 about the centroid


def test_regular_polygon_ring_with_clockwise_hole():
    """Regular n-gon of circumradius R: A = n R² sin(2π/n)/2, I = n R⁴ sin α (2 + cos α)/24."""
    n, Ro, Ri = 12, 1.3, 0.9
    al = 2 * math.pi / n
    I = lambda R: n * R**4 * math.sin(al) * (2 + math.cos(al)) / 24
    m = polygon_moments([_regular(n, Ro), _regular(n, Ri, cw=True)])
    np.testing.assert_allclose(m.area, n / 2 * math.sin(al) * (Ro**2 - Ri**2), rtol=1e-13)
    np.testing.assert_allclose([m.I_xx, m.I_yy], [I(Ro) - I(Ri)] * 2, rtol=1e-12)
    np.testing.assert_allclose(m.I_xy, 0.0, atol=1e-14)
    with pytest.raises(ValueError):
        polygon_moments([_regular(n, Ro, cw=True)])


def test_annular_sector_converges_to_spec_section_2():
    Ro, Ri, beta = 0.85, 0.75, 0.507
    s = spine_section(Ro, Ri, beta)
    errs = []
    for K in (32, 64):
        t = np.linspace(-beta / 2, beta / 2, K + 1)
        ring = np.r_[np.column_stack([Ro * np.cos(t), Ro * np.sin(t)]),
                     np.column_stack([Ri * np.cos(t[::-1]), Ri * np.sin(t[::-1])])]
        m = polygon_moments([ring])
        errs.append([m.area / s.area - 1, m.centroid[0] / s.neutral_offset - 1, m.I_yy / s.I_lateral - 1,
                     m.I_xx / s.I_bend - 1])
    errs = np.array(errs)
    assert np.all(errs < 0)                                   # inscribed
    np.testing.assert_allclose(errs[0] / errs[1], 4.0, rtol=0.01)   # second order in the step


# ------------------------------------------------------------------ the paper design


@pytest.fixture(scope="module")
def paper_meshes(paper_robot):
    return robot_meshes(paper_robot)   # default resolution, ≈ 1 s for the four tubes


def test_paper_design_at_default_resolution_meets_2e4_against_the_smooth_integrals(paper_robot, paper_meshes):
    """The convergence check (docs/model.md §4.5): at the default 1° step every tube is watertight,
    of genus 1 + N, and within 2e-4 of the smooth integrals of §2.

    One slit per tube here (the middle one) to keep the test fast; the cells are identical, and
    ``test_every_slit_of_one_tube_has_the_spine_section`` measures every slit.
    """
    for seg, which, tube in paper_robot.tubes():
        m = paper_meshes[f"{seg.name}-{which}"]
        res = inspect_mesh(m.vertices, m.faces, tube_reference(seg, which), slits=[tube.slits.N // 2],
                           against="smooth")
        assert res["watertight"], m.name
        assert res["genus"] == 1 + tube.slits.N
        rel = res["relative_error"]
        values = [rel["volume"], rel["sections"]["annulus"]["I"],
                  *(v for k, v in rel["sections"]["spine"].items() if k != "angle")]
        assert all(abs(e) <= tolerances.MESH_CHECK_REL for e in values), (m.name, rel)
        assert rel["sections"]["spine"]["angle"] < 1e-12
        # ... and the check is real: the mesh was measured, not the formula copied (inscribed
        # facets make every measured value smaller than the analytic one).
        assert all(-tolerances.MESH_CHECK_REL < e < -1e-6 for e in values), (m.name, rel)
        assert res["passed"] is True


def test_a_wrong_beta_fails_the_check(paper_robot, paper_meshes):
    seg = paper_robot.segments[0]
    m = paper_meshes["proximal-outer"]
    beta = seg.outer.slits.beta
    # (the right beta passes: test_paper_design_at_default_resolution_meets_2e4)
    # 0.1 % off in beta is 0.5 µm of arc on each spine edge — and the check sees it
    bad = inspect_mesh(m.vertices, m.faces, tube_reference(seg, "outer", beta=beta * 1.001), slits=[0])
    assert bad["passed"] is False
    assert abs(bad["relative_error"]["sections"]["spine"]["area"]) > tolerances.MESH_CHECK_REL


def test_every_slit_of_one_tube_has_the_spine_section(paper_robot):
    seg = paper_robot.segments[1]
    m = tube_mesh(seg, "outer", chord=4e-4)
    res = inspect_mesh(m.vertices, m.faces, tube_reference(seg, "outer"), slits="all")
    areas = np.array([s["area"] for s in res["details"]["slits"]])
    assert len(areas) == seg.outer.slits.N
    # congruent slits, the same mesh in every cell; manifold3d's CrossSection booleans round to
    # a fixed grid (Clipper2), which leaves ~1e-8 relative between the slits
    np.testing.assert_allclose(areas, areas[0], rtol=1e-7)


# ------------------------------------------------------------------------------ files


@pytest.mark.parametrize("fmt", FORMATS)
def test_files_are_deterministic_and_read_back(fmt, paper_robot, tmp_path):
    seg = paper_robot.segments[1]
    m = tube_mesh(seg, "inner", chord=4e-4)
    a = mesh_bytes(fmt, m.vertices, m.faces, m.name)
    b = mesh_bytes(fmt, m.vertices, m.faces, m.name)
    assert a == b
    assert b"uuid" not in a.lower()
    path = tmp_path / f"{m.name}.{fmt}"
    path.write_bytes(a)
    V, F = read_mesh(path)
    assert len(V) == len(m.vertices) and len(F) == len(m.faces)
    res = inspect_mesh(V, F, tube_reference(seg, "inner"), slits=[0])
    assert res["watertight"] and res["genus"] == 1 + seg.inner.slits.N
    ref = inspect_mesh(m.vertices, m.faces, tube_reference(seg, "inner"), slits=[0])
    # float32 files (STL, GLB) move vertices by ≤ 4e-6 mm at z ≈ 70 mm: volume within 1e-6;
    # 3MF keeps 9 decimals (≤ 5e-10 mm, ≈ 5e-9 of the 0.1 mm wall; measured 2e-9): within 1e-8
    tol = 1e-8 if fmt == "3mf" else 1e-6
    np.testing.assert_allclose(res["volume"], ref["volume"], rtol=tol, atol=0)


def test_3mf_has_no_timestamp_and_says_millimetre(paper_robot):
    import io
    import zipfile

    m = tube_mesh(paper_robot.segments[1], "inner", chord=4e-4)
    data = mesh_bytes("3mf", m.vertices, m.faces, m.name)
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        assert {i.date_time for i in z.infolist()} == {(1980, 1, 1, 0, 0, 0)}
        assert b'unit="millimeter"' in z.read("3D/3dmodel.model")


def test_assembly_glb_has_one_named_node_per_tube(paper_robot):
    import io

    import trimesh

    from catr_fab.mesh.assembly import assembly_placement

    meshes = robot_meshes(paper_robot, chord=4e-4)
    place = assembly_placement(paper_robot)
    items = [(name, m.vertices, m.faces, place[name]) for name, m in meshes.items()]
    a = assembly_glb_bytes(items)
    assert a == assembly_glb_bytes(items)
    import struct

    n = struct.unpack_from("<I", a, 12)[0]
    tree = json.loads(a[20:20 + n])
    # one named node and one named mesh per tube (a tube over 65,535 vertices has several primitives)
    assert [nd["name"] for nd in tree["nodes"]] == [m["name"] for m in tree["meshes"]] == list(meshes)
    assert any(len(m["primitives"]) > 1 for m in tree["meshes"])      # chord 4e-4: some tubes are split
    scene = trimesh.load(io.BytesIO(a), file_type="glb", merge_primitives=True)
    assert sorted(scene.geometry) == sorted(meshes)
    # glTF: metres, tube axis along +Y; the distal outer tube is moved along +Y by its offset (mm → m)
    y0 = scene.graph["distal-outer"][0][1, 3]
    np.testing.assert_allclose(y0, place["distal-outer"] * 1e-3, atol=1e-12)
    # a distinct material per tube role, so a viewer shows the nesting
    assert sorted(m["name"] for m in tree["materials"]) == ["inner tube", "outer tube"]
    for m in tree["meshes"]:
        assert {tree["materials"][p["material"]]["name"] for p in m["primitives"]} == {
            m["name"].rsplit("-", 1)[1] + " tube"}


def test_assembly_glb_is_in_metres_along_plus_y(paper_robot):
    """trimesh (as Blender and glTF viewers) reads glTF as metres with +Y up: the robot is 82 mm tall."""
    import io

    import trimesh

    from catr_fab.mesh.assembly import assembly_placement

    meshes = robot_meshes(paper_robot, chord=4e-3)
    place = assembly_placement(paper_robot)
    scene = trimesh.load(io.BytesIO(assembly_glb_bytes([(n, m.vertices, m.faces, place[n]) for n, m in meshes.items()])),
                         file_type="glb")
    lo, hi = scene.bounds
    # the longest stack: the distal tubes, their base behind the proximal tip, the tip land at the end
    top = max(place[n] + m.length for n, m in meshes.items())
    bottom = min(place[n] for n in meshes)
    np.testing.assert_allclose(hi[1] - lo[1], (top - bottom) * 1e-3, rtol=1e-6)
    assert abs((hi[1] - lo[1]) - 0.082) < 0.0015        # ≈ 82 mm, read as metres
    assert hi[0] - lo[0] < 0.002 and hi[2] - lo[2] < 0.002   # 1.7 mm wide


# ------------------------------------------------------------------ a foreign mesh


def test_inspect_a_trimesh_annulus_written_by_trimesh(tmp_path, capsys):
    import trimesh

    n, ro, ri, h = 64, 0.4, 0.3, 5.0
    ann = trimesh.creation.annulus(r_min=ri, r_max=ro, height=h, sections=n)
    path = tmp_path / "annulus.stl"
    ann.export(path)                      # trimesh's own STL writer
    V, F = read_mesh(path)
    res = inspect_mesh(V, F)
    assert res["watertight"] and res["genus"] == 1
    al = 2 * math.pi / n
    # exact for the faceted annulus (float32 STL: rtol 1e-6)
    np.testing.assert_allclose(res["volume"], n / 2 * math.sin(al) * (ro**2 - ri**2) * h, rtol=1e-6)
    I = lambda R: n * R**4 * math.sin(al) * (2 + math.cos(al)) / 24
    np.testing.assert_allclose(res["sections"]["annulus"]["I"], I(ro) - I(ri), rtol=1e-5)
    assert res["sections"]["spine"] is None and res["analytic"] is None
    # and through the command line, as an outside pipeline would call it
    from catr_fab.cli import main

    capsys.readouterr()
    assert main(["inspect", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["watertight"] is True and data["genus"] == 1


def test_topology_of_an_open_mesh():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    F = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3]])          # a tetrahedron missing one face
    t = topology(V, F)
    assert not t["closed"] and t["genus"] is None
    res = inspect_mesh(V, F)
    assert res["watertight"] is False
    closed = np.vstack([F, [[0, 3, 2]]])
    assert topology(V, closed)["genus"] == 0 and inspect_mesh(V, closed)["watertight"]


# ------------------------------------------------------------------------------- CLI


def test_cli_mesh_and_inspect(tmp_path, capsys):
    from catr_fab.cli import main

    out = tmp_path / "m"
    assert main(["mesh", "-o", str(out), "--format", "stl,glb", "--chord", "4e-4"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert "assembly.glb" in names and "proximal-outer.stl" in names and "distal-inner.glb" in names
    capsys.readouterr()
    assert main(["inspect", str(out / "distal-inner.stl"), "--tube", "distal-inner", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("watertight", "genus", "volume", "sections", "analytic", "relative_error"):
        assert key in data
    assert set(data["sections"]["spine"]) >= {"area", "neutral_offset", "I_lateral", "I_bend"}
    assert set(data["analytic"]["sections"]["annulus"]) == {"I"}
    assert data["genus"] == 75
    # the GLB (several uint16 primitives at this chord) reads back as the same closed tube
    assert main(["inspect", str(out / "distal-inner.glb"), "--tube", "distal-inner", "--json"]) == 0
    glb = json.loads(capsys.readouterr().out)
    assert glb["watertight"] is True and glb["genus"] == 75
    np.testing.assert_allclose(glb["volume"], data["volume"], rtol=1e-6)   # both float32
    assert main(["inspect", str(tmp_path / "missing.stl"), "--json"]) == 2
    assert main(["inspect", str(out / "distal-inner.stl"), "--tube", "nope-outer", "--json"]) == 2


def test_stl_records_match_trimesh_export(paper_robot):
    """Our numpy STL has trimesh's layout and corners; normals are those of the stored corners."""
    import trimesh
    from trimesh.exchange.stl import export_stl

    m = tube_mesh(paper_robot.segments[1], "inner", chord=4e-4)
    ours = mesh_bytes("stl", m.vertices, m.faces)
    ref = export_stl(trimesh.Trimesh(m.vertices, m.faces, process=False))
    rec = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    a = np.frombuffer(ours, dtype=rec, offset=84)
    b = np.frombuffer(ref, dtype=rec, offset=84)
    assert ours[80:84] == ref[80:84] and len(ours) == len(ref)
    assert np.array_equal(a["v"], b["v"])
    c = a["v"].astype(np.float64)
    n = np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    np.testing.assert_allclose(a["normal"], n, rtol=0, atol=1e-6)            # float32 round-off
    assert ours[:80].startswith(b"catr_fab binary STL, units mm")


@pytest.mark.skipif(__import__("shutil").which("admesh") is None, reason="admesh (Debian package) not installed")
def test_admesh_an_independent_stl_checker_agrees(paper_robot, tmp_path):
    import subprocess

    seg = paper_robot.segments[1]
    m = tube_mesh(seg, "inner", chord=4e-4)
    path = tmp_path / "distal-inner.stl"
    path.write_bytes(mesh_bytes("stl", m.vertices, m.faces))
    out = subprocess.run(["admesh", str(path)], capture_output=True, text=True, check=True).stdout
    stat = {k.strip(): v.split()[0] for k, v in (line.split(":", 1) for line in out.splitlines()
                                                 if ":" in line and not line.startswith(("Opening", "Input", "Header")))}
    assert stat["Number of parts"] == "1"
    for key in ("Degenerate facets", "Edges fixed", "Facets removed", "Facets added", "Facets reversed",
                "Backwards edges", "Normals fixed", "Total disconnected facets"):
        assert stat[key] == "0", (key, stat[key])
    vol = float(out.split("Volume   :")[1].split()[0])
    # admesh sums the divergence theorem in float32 over 300k facets: ≈ 1e-5 relative off
    np.testing.assert_allclose(vol, inspect_mesh(m.vertices, m.faces)["volume"], rtol=1e-4)


# ------------------------------------------------- the measurement methods themselves


def _faceted_spine(seg, which, m):
    """The spine the mesh should leave: the annular sector between the spine-edge columns,
    vertices on both circles at the mesh's column angles (an independent construction from the
    design's slit region and the builder's documented column rule)."""
    from catr_fab.mesh.build import _columns, angular_step, tube_region

    tube = seg.tube(which)
    ext = np.asarray(tube_region(tube, seg.length, m.chord).exterior.coords)[:-1]
    u_a, u_b = ext[:, 0].min(), ext[:, 0].max()
    C = 2 * math.pi * tube.R_o
    cols = _columns(u_a, u_b, C, angular_step(tube.R_o, m.chord) * tube.R_o)
    phi = np.r_[cols[cols >= u_b], cols[cols <= u_a] + C] / tube.R_o + m.spine_angle
    return np.r_[np.column_stack([tube.R_o * np.cos(phi), tube.R_o * np.sin(phi)]),
                 np.column_stack([tube.R_i * np.cos(phi[::-1]), tube.R_i * np.sin(phi[::-1])])]


def test_through_slit_section_is_exactly_the_faceted_spine(paper_robot):
    """S(z_ref) minus the shadows of the band's faces is the faceted spine sector, to Clipper's
    (scaled) grid: 1e-9 relative even for I_bend, which is ~700× smaller than ∫x² dA."""
    from catr_fab.mesh.inspection import _frame_moments, through_slit_section

    seg = paper_robot.segments[0]
    m = tube_mesh(seg, "inner", chord=4e-4)
    ref = tube_reference(seg, "inner")
    got, info = through_slit_section(m.vertices, m.faces, ref.bands[5])
    assert ref.bands[5][0] < info["z_ref"] < ref.bands[5][1] and info["faces_projected"] > 0
    exact = _frame_moments([_faceted_spine(seg, "inner", m)])
    for key in ("area", "neutral_offset", "I_lateral", "I_bend"):
        np.testing.assert_allclose(got[key], exact[key], rtol=1e-9, atol=0, err_msg=key)


def test_a_single_slice_is_not_the_through_slit_section(paper_robot):
    """The dovetail's mid-plane leaves tenon pieces: the band intersection removes them."""
    from catr_fab.mesh.inspection import section_rings, through_slit_section

    seg = paper_robot.segments[1]
    m = tube_mesh(seg, "outer", chord=4e-4)
    band = tube_reference(seg, "outer").bands[3]
    spine, info = through_slit_section(m.vertices, m.faces, band)
    one = polygon_moments(section_rings(m.vertices, m.faces, info["z_ref"]))
    assert one.area > 1.5 * spine["area"]


def test_volume_and_genus_agree_with_manifold3d(paper_robot):
    """Our divergence-theorem volume and Euler genus vs manifold3d's own (a second opinion)."""
    seg = paper_robot.segments[1]
    m = tube_mesh(seg, "inner", chord=4e-4)
    res = inspect_mesh(m.vertices, m.faces, manifold3d=True)
    op = res["details"]["manifold3d"]
    assert op["ok"] and op["status"] == "NoError" and res["watertight"]
    assert op["genus"] == res["genus"] == 1 + seg.inner.slits.N
    np.testing.assert_allclose(res["volume"], op["volume"], rtol=1e-12)      # round-off only


def test_section_rings_of_a_box_with_a_hole():
    """A square tube (outer 2×2, hole 1×1, height 1): one CCW ring and one CW ring."""
    import trimesh

    box = trimesh.creation.box((2.0, 2.0, 1.0))
    hole = trimesh.creation.box((1.0, 1.0, 2.0))
    import manifold3d

    def man(t):
        return manifold3d.Manifold(manifold3d.Mesh64(vert_properties=np.array(t.vertices, dtype=float),
                                                     tri_verts=np.array(t.faces, dtype=np.uint64)))
    out = (man(box) - man(hole)).to_mesh64()
    V, F = np.array(out.vert_properties)[:, :3], np.array(out.tri_verts, dtype=np.int64)
    from catr_fab.mesh.inspection import section_rings, slice_moments

    rings = section_rings(V, F, 0.1)
    m = polygon_moments(rings)
    np.testing.assert_allclose(m.area, 3.0, rtol=1e-12)
    np.testing.assert_allclose([m.I_xx, m.I_yy], [(16 - 1) / 12] * 2, rtol=1e-12)
    # a height on the vertices (z = ±0.5 are the caps) is moved off them, not rejected
    np.testing.assert_allclose(slice_moments(V, F, 0.0)["area"], 3.0, rtol=1e-12)
    assert topology(V, F)["genus"] == 1


def test_3mf_is_a_plain_zip_with_fixed_point_vertices(paper_robot):
    import io
    import re
    import zipfile

    m = tube_mesh(paper_robot.segments[1], "inner", chord=4e-4)
    data = mesh_bytes("3mf", m.vertices, m.faces, m.name)
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        assert z.testzip() is None
        assert z.namelist() == ["[Content_Types].xml", "_rels/.rels", "3D/3dmodel.model"]
        model = z.read("3D/3dmodel.model")
    xs = np.array(re.findall(rb'<vertex x="([^"]*)"', model), dtype=float)
    np.testing.assert_allclose(xs, m.vertices[:, 0], rtol=0, atol=5e-10)   # 9 decimals
