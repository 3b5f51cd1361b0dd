"""OCC's boolean pre-check (``BOPAlgo_ArgumentAnalyzer``) of the STEP solids, read back (docs/step.md "Pcurves").

A CAD program runs the analyser before a boolean (FreeCAD's ``Shape.check(True)``).  Here every
tube file of a small design is read back with OCP's ``STEPControl_Reader`` and the analyser,
called as a CAD program calls it on the whole solid, finds no fault: no curve off its surface,
no small edge, no C0 geometry, no self-interference.  The same file with its pcurves taken out
(what the writer wrote before it carried pcurves: 3D curves alone, the reader projecting the rest) is
faulted, so the check sees the defect it is there for.  The paper design's files are checked in
``tests/test_step.py`` (``test_paper_design_files_read_back``).
"""

from __future__ import annotations

import re

import pytest

from test_step import SMALL

from catr_fab.io import step
from catr_fab.io.step_read import read_step
from catr_fab.io.design_toml import loads_design
from catr_fab.mesh.brep import tube_solid
from catr_fab.mesh.brep_analyzer import MODES, analyse
from catr_fab.mesh.brep_check import placed_faces
from catr_fab.pipeline import step_files


@pytest.fixture(scope="module")
def small_files(tmp_path_factory):
    robot = loads_design(SMALL)
    files, summary = step_files.write_step(robot, tmp_path_factory.mktemp("analyzer"), workers=2, cache=False)
    return robot, files[:-1], summary


def _analyser_faults(shape, **modes):
    """The whole-solid analyser, as FreeCAD's ``Shape.check(True)`` runs it: ``[(status, distance)]``."""
    from OCP.BOPAlgo import BOPAlgo_ArgumentAnalyzer

    a = BOPAlgo_ArgumentAnalyzer()
    a.SetShape1(shape)
    for name in modes:
        setattr(a, name, True)
    a.Perform()
    return [(r.GetCheckStatus().name, r.GetMaxDistance1()) for r in a.GetCheckResult()]


def _without_pcurves(text: str) -> str:
    """The file with every ``EDGE_CURVE`` on its ``SURFACE_CURVE``'s 3D curve alone."""
    curve = dict(re.findall(r"^#(\d+)=SURFACE_CURVE\('',#(\d+),", text, re.M))
    assert curve, "the file has no SURFACE_CURVE"
    return re.sub(r"^(#\d+=EDGE_CURVE\('',#\d+,#\d+,#)(\d+)", lambda m: m.group(1) + curve.get(m.group(2), m.group(2)),
                  text, flags=re.M)


def test_read_back_tubes_have_no_analyser_fault(small_files):
    robot, files, summary = small_files
    for path, row in zip(files, summary["tubes"]):
        shape = read_step(path)
        found = _analyser_faults(shape, CurveOnSurfaceMode=True, SmallEdgeMode=True, ContinuityMode=True,
                                 SelfInterMode=True)
        assert found == [], (path.name, found[:5])
        a = analyse(shape)
        assert a["passed"] is True and set(a["faults"]) == set(MODES) and a["faults"]["self_interference"] is None
        assert not any(a["faults"].values()), a
        # The margin: every 3D curve within its declared tolerance of its pcurves, by a factor of 100.
        assert a["tolerance"] == step.UNCERTAINTY
        assert 0.0 < a["max_deviation"] <= a["tolerance"] / 100
        # What the writer checked on the B-rep is what the file carries.
        assert row["analyzer"]["passed"] is True
        assert a["max_deviation"] == pytest.approx(row["analyzer"]["max_deviation"], rel=0.05)


def test_projected_pcurves_are_faulted(small_files, tmp_path):
    """A reader that projects the 3D curves itself builds pcurves off them by more than the
    tolerance: the analyser faults those edges (the files before they carried pcurves)."""
    _robot, files, _summary = small_files
    for path in files:
        bare = tmp_path / path.name
        bare.write_text(_without_pcurves(path.read_text("ascii")), "ascii")
        shape = read_step(bare)
        found = _analyser_faults(shape, CurveOnSurfaceMode=True)
        assert found and {s for s, _ in found} == {"BOPAlgo_InvalidCurveOnSurface"}
        a = analyse(shape)
        assert a["passed"] is False and a["faults"]["curve_on_surface"] == len(found)
        assert a["max_deviation"] > a["tolerance"]
        assert max(d for _, d in found) == pytest.approx(a["max_deviation"], rel=1e-6)


def test_face_that_cannot_be_rebuilt_is_faulted(small_files):
    """A face holding only its hole wires is no area of its edges: the rebuild-face test faults it."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.BRepTools import BRepTools
    from OCP.TopAbs import TopAbs_FACE, TopAbs_WIRE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS, TopoDS_Face

    _robot, files, _summary = small_files
    shape = read_step(files[0])
    ex = TopExp_Explorer(shape, TopAbs_FACE)
    while ex.More():
        face = TopoDS.Face(ex.Current())
        outer = BRepTools.OuterWire_s(face)
        wx, holes = TopExp_Explorer(face, TopAbs_WIRE), []
        while wx.More():
            if not wx.Current().IsSame(outer):
                holes.append(wx.Current())
            wx.Next()
        if holes:
            break
        ex.Next()
    assert holes
    assert analyse(face)["faults"]["rebuild_face"] == 0
    B = BRep_Builder()
    broken = TopoDS_Face()
    B.MakeFace(broken, BRep_Tool.Surface_s(face), 1e-7)
    for w in holes:
        B.Add(broken, w)
    a = analyse(broken)
    assert a["faults"]["rebuild_face"] == 1 and a["passed"] is False


def test_placed_faces_are_analysed_once(paper_robot):
    """On the B-rep, the analyser runs on each distinct face (a rigid move keeps every one of its
    tests); the whole solid, every face at every place, gives the same: no fault."""
    ts = tube_solid(paper_robot.segments[1], "outer")
    a = analyse(ts.shape, faces=[g[0] for g in placed_faces(ts.shape)])
    assert a["passed"] is True and a["max_deviation"] <= a["tolerance"] / 100
    assert _analyser_faults(ts.shape, CurveOnSurfaceMode=True, SmallEdgeMode=True, ContinuityMode=True) == []
