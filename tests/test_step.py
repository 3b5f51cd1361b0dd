"""Exact B-rep solids and their STEP files (issue 14): checks on the shape, read-back by OCP and gmsh.

Expected values are closed forms: the volume of a tube with N radial slits of area A
(``π (R_o² - R_i²) H - N (A / R_o)(R_o² - R_i²)/2``, the same formula the mesh inspection uses),
the genus ``1 + N``, the box ``OD × OD × H``.  The paper's four tubes are checked on the shape
(≈ 1.5 s each); a small two-tube design (4 and 5 slits) is written and read back by OCP and by
gmsh, and covers the command, the assembly and the bytes.  Reading a paper tube back costs 2-5 s
per reader; every file of the paper design is read back too, and put through OCC's boolean
pre-check (≈ 1 min, the suite's longest test).
"""

from __future__ import annotations

import json
import math
from collections import Counter

import pytest

from catr_fab.cli import main
from catr_fab.errors import GeometryError
from catr_fab.fabrication import pattern
from catr_fab.io import step
from catr_fab.io.step_read import read_step
from catr_fab.pipeline import step_files
from catr_fab.io.design_toml import load_design
from catr_fab.mesh import brep
from catr_fab.mesh.brep_analyzer import analyse
from catr_fab.mesh.brep_check import (
    check_shape,
    check_solid,
    is_valid,
    shape_volume,
    topology_counts,
)
from catr_fab.tolerances import STEP_VOLUME_REL

#: The paper's proximal segment shortened to 2 mm with 4 / 5 slits: two tubes, ~1 s to write.
SMALL = """
name = "small"

[[segments]]
name = "proximal"
length = 2.0
stroke = [-0.5, 0.5]
translation = [0.0, 0.0]
rotation = [0.0, 6.283185307179586]
compliant_length = 0.0

[segments.outer]
od = 1.7
id = 1.5
material = "SS304"
base_length = 1.0
tip_length = 1.0

[segments.outer.slits]
beta = 0.5070
l_s = 0.6348
N = 4
n = 5
d_s = 0.0317
d_h = 0.3
theta_s = 1.1238
table1_waivers = ["theta_s"]

[segments.inner]
od = 1.4
id = 1.2
material = "SS304"
base_length = 1.0
tip_length = 1.0

[segments.inner.slits]
beta = 0.5
l_s = 0.5815
N = 5
n = 5
d_s = 0.06
d_h = 0.25
theta_s = 0.9557
"""

#: A STEP reader rebuilds the pcurves the file leaves out by projection (to 1e-7 mm) and
#: integrates over them: measured 1e-8 relative on the proximal outer tube, so 1e-6 is the bar.
READ_BACK_REL = 1e-6


@pytest.fixture(scope="module")
def small_design(tmp_path_factory):
    path = tmp_path_factory.mktemp("small") / "small.toml"
    path.write_text(SMALL, "utf-8")
    return path


@pytest.fixture(scope="module")
def small_build(small_design, tmp_path_factory):
    out = tmp_path_factory.mktemp("small-step")
    robot = load_design(small_design)
    files, summary = step_files.write_step(robot, out, workers=2, cache=False)
    return robot, out, files, summary


@pytest.fixture(scope="module")
def gmsh_session():
    gmsh = pytest.importorskip("gmsh", reason="gmsh (the test extra) reads the STEP files back")
    gmsh.initialize(interruptible=False)
    gmsh.option.setNumber("General.Terminal", 0)
    yield gmsh
    gmsh.finalize()


def gmsh_volumes(g, path):
    """``[(name, volume, bbox)]`` of every volume gmsh reads from ``path`` (its own OCC import)."""
    g.clear()
    g.model.occ.importShapes(str(path))
    g.model.occ.synchronize()
    return [(g.model.getEntityName(3, tag), g.model.occ.getMass(3, tag), g.model.occ.getBoundingBox(3, tag))
            for _dim, tag in g.model.getEntities(3)]


def closed_form_volume(tube, L):
    a = tube.R_o ** 2 - tube.R_i ** 2
    H = tube.base_length + L + tube.tip_length
    return math.pi * a * H - tube.slits.N * pattern.region_area(tube) / tube.R_o * a / 2.0


# ----------------------------------------------------------------------------- the solids


@pytest.mark.parametrize("index", range(4), ids=["proximal-outer", "proximal-inner", "distal-outer", "distal-inner"])
def test_paper_tube_solid_is_exact(paper_robot, index):
    seg, which, tube = list(paper_robot.tubes())[index]
    ts = brep.tube_solid(seg, which)
    c = check_solid(ts)
    assert c["valid"] is True and c["solids"] == 1
    analytic = closed_form_volume(tube, seg.length)
    assert c["volume_analytic"] == pytest.approx(analytic, rel=1e-14)
    # Measured on the B-rep, not copied from the closed form.
    assert c["volume"] != analytic
    assert abs(c["relative_error"]) <= STEP_VOLUME_REL
    assert c["through_holes"] == tube.slits.N == c["details"]["hole_wires"]
    assert c["details"]["topology"]["genus"] == 1 + tube.slits.N
    assert c["details"]["bounding_box"]["max_error"] <= 1e-6
    assert c["passed"] is True


def test_analytic_volume_is_the_mesh_inspections(paper_robot):
    from catr_fab.mesh.inspection import tube_reference

    for seg, which, _ in paper_robot.tubes():
        assert brep.tube_solid(seg, which).volume_analytic == pytest.approx(
            tube_reference(seg, which).analytic()["volume"], rel=1e-14)


@pytest.mark.parametrize("R_o, R_i", [(0.85, 0.75), (1.5, 1.4)], ids=["R_o<1", "R_o>1"])
def test_either_ellipse_orientation(paper_robot, R_o, R_i):
    """An arc of radius r maps to an ellipse of semi-axes r/R_o and r: its major axis lies along
    φ when R_o < 1 mm and along z when R_o > 1 mm; both branches must give the exact solid."""
    seg = paper_robot.segments[0]
    tube = seg.outer
    contour = pattern.slit_contour(tube, seg.length, 0)
    s = tube.slits
    H = 1.0 + 3 * s.pitch + 1.0
    shape = brep.build_tube_solid(R_o, R_i, H, 1.0, contour, s.pitch, 3)
    analytic = brep.analytic_volume(R_o, R_i, H, 3, pattern.region_area(tube))
    c = check_shape(shape, R_o=R_o, length=H, N=3, volume_analytic=analytic)
    assert c["passed"] is True, c
    assert abs(c["relative_error"]) <= STEP_VOLUME_REL


def _small_solid(paper_robot, N=3):
    seg = paper_robot.segments[0]
    tube = seg.outer
    s = tube.slits
    return brep.build_tube_solid(tube.R_o, tube.R_i, 2.0 + N * s.pitch, 1.0, pattern.slit_contour(tube, seg.length, 0),
                                 s.pitch, N)


def _rebuilt(shape, change):
    """A new solid of ``shape``'s faces, face ``i`` replaced by ``change(i, face)`` (None drops it)."""
    from OCP.BRep import BRep_Builder
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS_Shell, TopoDS_Solid

    B = BRep_Builder()
    shell, solid = TopoDS_Shell(), TopoDS_Solid()
    B.MakeShell(shell)
    ex, i = TopExp_Explorer(shape, TopAbs_FACE), 0
    while ex.More():
        f = change(i, ex.Current())
        if f is not None:
            B.Add(shell, f)
        i, _ = i + 1, ex.Next()
    B.MakeSolid(solid)
    B.Add(solid, shell)
    return solid


def test_face_by_face_brepcheck_agrees_with_the_whole_shape_analyser(paper_robot):
    """is_valid runs BRepCheck per face, per shell: it must say what BRepCheck_Analyzer of the
    whole solid says, on a valid solid and on solids broken in topology and in geometry."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.gp import gp_Pnt
    from OCP.TopAbs import TopAbs_VERTEX
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    def whole(shape):
        return bool(BRepCheck_Analyzer(shape, True, False).IsValid())

    good = _small_solid(paper_robot)
    assert is_valid(good) is True and whole(good) is True
    last = topology_counts(good)["faces"] - 5                                    # in the last cell
    middle = len(pattern.slit_contour(paper_robot.segments[0].outer, paper_robot.segments[0].length, 0).points) + 5
    for broken in (_rebuilt(good, lambda i, f: None if i == 7 else f),            # a hole in the shell
                   _rebuilt(good, lambda i, f: f.Reversed() if i == 7 else f),    # one face turned inside out
                   _rebuilt(good, lambda i, f: f.Reversed() if i == last else f),  # ... in the last cell
                   _rebuilt(good, lambda i, f: None if i == middle else f)):      # a placed wall missing
        assert is_valid(broken) is False and whole(broken) is False
    # Geometry: one slit vertex moved 10 µm off its curves (a fresh solid: shapes share their TShapes).
    moved = _small_solid(paper_robot)
    v = TopoDS.Vertex(TopExp_Explorer(moved, TopAbs_VERTEX).Current())
    p = BRep_Tool.Pnt_s(v)
    BRep_Builder().UpdateVertex(v, gp_Pnt(p.X() + 0.01, p.Y(), p.Z()), 1e-7)
    assert is_valid(moved) is False and whole(moved) is False
    # A solid of two shells (a void, here one facing the wrong way) is the whole analyser's to judge.
    from OCP.TopAbs import TopAbs_SHELL
    from OCP.TopoDS import TopoDS_Solid

    B = BRep_Builder()
    two = TopoDS_Solid()
    B.MakeSolid(two)
    B.Add(two, TopExp_Explorer(good, TopAbs_SHELL).Current())
    B.Add(two, TopExp_Explorer(_small_solid(paper_robot, N=1), TopAbs_SHELL).Current())
    assert is_valid(two) == whole(two)


def test_cells_are_one_face_placed_again(paper_robot):
    """Every cell between the first and the last is the middle template placed k pitches up
    (docs/step.md): one TShape per wall and band, so the faces to analyse are a few per slit
    segment, not N; the whole-shape analyser and BRepGProp over every placed face agree with the
    per-face checks and the translated volume sum."""
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    from catr_fab.mesh.brep_check import placed_faces

    seg, which, tube = list(paper_robot.tubes())[1]          # proximal inner, 74 slits
    ts = brep.tube_solid(seg, which)
    groups = placed_faces(ts.shape)
    places = sorted(len(p) for _f, p, _s, _o in groups)
    segments = len(pattern.slit_contour(tube, seg.length, 0).points)
    # Walls: the template at slit 0 plus N - 1 placed copies; middle bands N - 2 copies each.
    assert places.count(tube.slits.N) == segments and places.count(tube.slits.N - 2) == 2
    assert topology_counts(ts.shape)["faces"] == segments * tube.slits.N + 2 * tube.slits.N + 2
    assert bool(BRepCheck_Analyzer(ts.shape, True, False).IsValid()) is True
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(ts.shape, props)
    assert shape_volume(ts.shape) == pytest.approx(props.Mass(), rel=1e-12)


def _canonical_faces(block) -> Counter:
    """Each ``ADVANCED_FACE`` of a block as a hash of everything it references, ids left out."""
    import hashlib
    import re

    body = {}
    for line in block.text.splitlines():
        n, rest = line.split("=", 1)
        body[int(n[1:])] = rest
    ref = re.compile(r"#(\d+)")
    memo: dict[int, str] = {}

    def canon(n: int) -> str:
        if n not in memo:
            text = ref.sub(lambda m: canon(int(m.group(1))), body[n])
            memo[n] = hashlib.sha1(text.encode()).hexdigest()
        return memo[n]

    return Counter(canon(n) for n, b in body.items() if b.startswith("ADVANCED_FACE"))


@pytest.mark.parametrize("index", range(4), ids=["proximal-outer", "proximal-inner", "distal-outer", "distal-inner"])
def test_replayed_cells_are_the_walked_entities(paper_robot, index):
    """From the fourth cell on the writer replays the third (catr_fab.io.step_replay): the faces
    it writes are the walk's, entity for entity once the ids are resolved.  Only the sharing of
    equal points between cells may differ (the walk shares a point by value with a far cell, and
    with it the axis placement of a cell's cylinder that sits at a far cell's circle)."""
    seg, which, _ = list(paper_robot.tubes())[index]
    ts = brep.tube_solid(seg, which)
    assert ts.cells is not None and ts.cells[2] == ts.N - 2
    walked, replayed = step.brep_block(ts.shape, ts.name), step.brep_block(ts.shape, ts.name, cells=ts.cells)
    faces = _canonical_faces(walked)
    assert sum(faces.values()) == topology_counts(ts.shape)["faces"]
    assert _canonical_faces(replayed) == faces

    def others(text):
        return sum(1 for line in text.splitlines() if "CARTESIAN_POINT" not in line and "AXIS2_PLACEMENT_3D" not in line)

    assert others(replayed.text) == others(walked.text)
    assert replayed.solid_id == replayed.next_id - 1


@pytest.mark.parametrize("N", [1, 2, 3, 4, 6])
def test_few_slits_make_exact_solids_and_files(paper_robot, N):
    """One slit (a single band), two (first and last cell, no middle), three (one placed cell),
    four and six (the writer replays from the fourth cell): every solid passes its checks and
    its STEP block names every face once."""
    seg = paper_robot.segments[0]
    tube = seg.outer
    s = tube.slits
    H = 1.0 + N * s.pitch + 1.0
    shape, cells = brep.build_tube_solid(tube.R_o, tube.R_i, H, 1.0, pattern.slit_contour(tube, seg.length, 0),
                                         s.pitch, N, cells=True)
    c = check_shape(shape, R_o=tube.R_o, length=H, N=N,
                    volume_analytic=brep.analytic_volume(tube.R_o, tube.R_i, H, N, pattern.region_area(tube)))
    assert c["passed"] is True, c
    block = step.brep_block(shape, "t", cells=cells)
    assert sum(_canonical_faces(block).values()) == topology_counts(shape)["faces"]
    assert _canonical_faces(block) == _canonical_faces(step.brep_block(shape, "t"))


def test_uncut_tube_is_an_annulus():
    shape = brep.build_tube_solid(1.0, 0.5, 2.0, 0.5, None, 1.0, 0)
    assert shape_volume(shape) == pytest.approx(math.pi * 0.75 * 2.0, rel=1e-12)
    assert topology_counts(shape)["genus"] == 1


@pytest.mark.parametrize("kwargs, match", [
    ({"R_o": 0.5, "R_i": 0.6}, "0 < R_i < R_o"),
    ({"pitch": 0.1}, "inside one pitch"),
    ({"length": 5.0}, "does not fit the tube length"),
])
def test_bad_tube_is_refused(paper_robot, kwargs, match):
    seg = paper_robot.segments[0]
    tube = seg.outer
    args = {"R_o": tube.R_o, "R_i": tube.R_i, "length": 51.0, "pattern_start": 20.0,
            "contour": pattern.slit_contour(tube, seg.length, 0), "pitch": tube.slits.pitch, "N": 60}
    args.update(kwargs)
    with pytest.raises(GeometryError, match=match):
        brep.build_tube_solid(**args)


# ------------------------------------------------------------------------------ the files


def test_step_reals():
    assert [step.step_real(v) for v in (0.85, 20.0, 1e-7, -2.5e-12, 0.0, -0.0, -3.0)] == \
        ["0.85", "20.", "1.E-07", "-2.5E-12", "0.", "0.", "-3."]
    # 12 significant digits: the value read back is within 5e-13 relative.
    assert abs(float(step.step_real(math.pi)) - math.pi) <= 5e-13 * math.pi
    with pytest.raises(ValueError):
        step.step_real(float("nan"))


def test_part_file_read_back(small_build, gmsh_session):
    robot, out, _files, summary = small_build
    for seg, which, tube in robot.tubes():
        name = f"{seg.name}-{which}"
        t = next(t for t in summary["tubes"] if t["name"] == name)
        H = tube.base_length + seg.length + tube.tip_length
        # OCP's reader: one valid solid of genus 1 + N, the same volume and box.
        shape = read_step(out / t["file"])
        c = check_shape(shape, R_o=tube.R_o, length=H, N=tube.slits.N, volume_analytic=t["volume_analytic"],
                        volume_rel=READ_BACK_REL)
        assert c["passed"] is True, c
        # gmsh (PyPI), an independent program: one volume, named, with the same volume and length.
        (vname, volume, box), = gmsh_volumes(gmsh_session, out / t["file"])
        assert vname.endswith(name)
        assert volume == pytest.approx(t["volume_analytic"], rel=READ_BACK_REL)
        assert box[2] == pytest.approx(0.0, abs=1e-6) and box[5] == pytest.approx(H, abs=1e-6)


def _box(shape) -> tuple[float, ...]:
    """``(xmin, ymin, zmin, xmax, ymax, zmax)`` of a shape by OCP (exact geometry, no gap)."""
    from OCP.BRepBndLib import BRepBndLib
    from OCP.Bnd import Bnd_Box

    b = Bnd_Box()
    b.SetGap(0.0)
    BRepBndLib.AddOptimal_s(shape, b, False, False)
    lo, hi = b.CornerMin(), b.CornerMax()
    return (lo.X(), lo.Y(), lo.Z(), hi.X(), hi.Y(), hi.Z())


def test_along_y_the_box_is_od_by_length_by_od(small_design, small_build, tmp_path, gmsh_session):
    """``--axis y``: each file's one solid is the z file's turned -90° about x (z onto y, y onto
    -z): OD × length × OD along Y, read by OCP and by gmsh, the same volume."""
    robot, _out, _files, summary_z = small_build
    files, summary = step_files.write_step(robot, tmp_path, workers=2, cache=True, axis="y")
    assert summary["axis"] == "y"
    for seg, which, tube in robot.tubes():
        name = f"{seg.name}-{which}"
        H = tube.base_length + seg.length + tube.tip_length
        shape = read_step(tmp_path / f"{name}.step")
        assert topology_counts(shape)["solids"] == 1
        x0, y0, z0, x1, y1, z1 = _box(shape)
        assert (y0, y1) == (pytest.approx(0.0, abs=1e-6), pytest.approx(H, abs=1e-6))
        assert x1 - x0 == pytest.approx(tube.od, abs=1e-6) and z1 - z0 == pytest.approx(tube.od, abs=1e-6)
        t = next(t for t in summary_z["tubes"] if t["name"] == name)
        assert shape_volume(shape) == pytest.approx(t["volume_analytic"], rel=READ_BACK_REL)
        (vname, volume, box), = gmsh_volumes(gmsh_session, tmp_path / f"{name}.step")
        assert vname.endswith(name) and volume == pytest.approx(t["volume_analytic"], rel=READ_BACK_REL)
        assert box[1] == pytest.approx(0.0, abs=1e-5) and box[4] == pytest.approx(H, abs=1e-5)
        # gmsh's box is OCC's quick one, loose across curved faces by up to 0.1 %: OD, not exactly
        assert box[3] - box[0] == pytest.approx(tube.od, rel=2e-3) and box[5] - box[2] == pytest.approx(tube.od, rel=2e-3)
    asm = read_step(tmp_path / "assembly.step")
    x0, y0, z0, x1, y1, z1 = _box(asm)
    assert y1 - y0 > max(x1 - x0, z1 - z0)          # the assembly runs along y too


def test_write_step_small_design(small_build, gmsh_session):
    robot, out, files, summary = small_build
    from catr_fab.mesh.assembly import assembly_placement

    names = [f"{seg.name}-{which}" for seg, which, _ in robot.tubes()]
    assert [f.name for f in files] == [f"{n}.step" for n in names] + ["assembly.step"]
    assert [t["name"] for t in summary["tubes"]] == names
    for t in summary["tubes"]:
        assert set(t) >= {"name", "file", "valid", "solids", "volume", "volume_analytic", "relative_error",
                          "through_holes"}
        assert t["passed"] is True, t
    place = assembly_placement(robot)
    # The assembly: OCP finds one solid per tube, their volumes add up; gmsh names each.
    shape = read_step(out / "assembly.step")
    topo = topology_counts(shape)
    assert topo["solids"] == len(names)
    total = sum(t["volume_analytic"] for t in summary["tubes"])
    assert shape_volume(shape) == pytest.approx(total, rel=READ_BACK_REL)
    vols = gmsh_volumes(gmsh_session, out / "assembly.step")
    assert sorted(n.rsplit("/", 1)[-1] for n, _, _ in vols) == sorted(names)
    for name, volume, box in vols:
        t = next(t for t in summary["tubes"] if name.endswith(t["name"]))
        tube = robot.segment(t["name"].rsplit("-", 1)[0]).tube(t["name"].rsplit("-", 1)[1])
        assert volume == pytest.approx(t["volume_analytic"], rel=READ_BACK_REL)
        # Placed along z as in assembly.glb: base end at the placement offset.
        assert box[2] == pytest.approx(place[t["name"]], abs=1e-6)
        assert box[5] - box[2] == pytest.approx(tube.base_length + robot.segments[0].length + tube.tip_length,
                                                abs=1e-6)
    text = (out / "assembly.step").read_text("ascii")
    for n in names:
        assert f"PRODUCT('{n}','{n}'" in text and f"MANIFOLD_SOLID_BREP('{n}'" in text
    assert "SI_UNIT(.MILLI.,.METRE.)" in text and step.SCHEMA in text


def test_step_bytes_are_deterministic(small_design, small_build, tmp_path, monkeypatch):
    robot, _out, files, _summary = small_build
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    again, _ = step_files.write_step(robot, tmp_path / "serial", workers=1, check=False, cache=False)
    for a, b in zip(files, again):
        assert a.read_bytes() == b.read_bytes(), a.name
    head = files[0].read_text("ascii").split("DATA;")[0]
    assert f"'{files[0].name}','{step.TIME_STAMP}'" in head
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    stamped, _ = step_files.write_step(robot, tmp_path / "stamped", workers=1, check=False, cache=False)
    a, b = files[0].read_text("ascii"), stamped[0].read_text("ascii")
    assert "2023-11-14T22:13:20" in b and a.replace(step.TIME_STAMP, "2023-11-14T22:13:20") == b


def test_cli_step(small_design, tmp_path, capsys):
    assert main(["step", str(small_design), "-o", str(tmp_path), "--json", "--strict"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["design"] == "small" and data["units"] == "mm"
    assert [t["file"] for t in data["tubes"]] == ["proximal-outer.step", "proximal-inner.step"]
    assert all(t["valid"] and t["solids"] == 1 for t in data["tubes"])
    assert (tmp_path / "assembly.step").stat().st_size == data["assembly"]["bytes"]
    assert main(["step", str(small_design), "-o", str(tmp_path), "--workers", "0"]) == 2


@pytest.mark.slow
def test_paper_design_files_read_back(paper_robot, tmp_path, gmsh_session):
    files, summary = step_files.write_step(paper_robot, tmp_path, cache=False)
    for t, path in zip(summary["tubes"], files):
        assert t["passed"] is True, t
        (_name, volume, _box), = gmsh_volumes(gmsh_session, path)
        assert volume == pytest.approx(t["volume_analytic"], rel=READ_BACK_REL)
        shape = read_step(path)
        assert topology_counts(shape)["genus"] == 1 + t["details"]["N"]
        # OCC's boolean pre-check of what a CAD program reads (tests/test_step_analyzer.py).
        bop = analyse(shape)
        assert bop["passed"] is True and bop["max_deviation"] <= bop["tolerance"] / 100, (t["name"], bop)
    vols = gmsh_volumes(gmsh_session, files[-1])
    assert len(vols) == len(summary["tubes"])
    assert sum(v for _, v, _ in vols) == pytest.approx(sum(t["volume_analytic"] for t in summary["tubes"]),
                                                       rel=READ_BACK_REL)
