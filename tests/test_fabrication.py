"""Fabrication checks measured on the pattern geometry, the cut CLI and the build stage (issue 3).

Includes the hypothesis property tests: random valid designs give valid, disjoint slit
polygons inside the pattern section; random broken ones give a clear error and no file.
"""

from __future__ import annotations

import dataclasses
import json
import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from catr_fab import cli
from catr_fab.validation.analyse import analyse
from catr_fab.design.model import Robot
from catr_fab.errors import DesignError
from catr_fab.fabrication.checks import FAB_CHORD, fabrication_checks, measure_tube, tube_fabrication_checks
from catr_fab.pipeline.cut_files import write_cut
from catr_fab.fabrication.pattern import PatternError, flatten, slit_contour, slit_region

TUBES = [("proximal", "outer"), ("proximal", "inner"), ("distal", "outer"), ("distal", "inner")]
EXACT = 1e-9  # straight-edge measurements: round-off only


def _replace_slits(robot, seg_index, which, **kw):
    segs = list(robot.segments)
    seg = segs[seg_index]
    tube = seg.tube(which)
    tube = dataclasses.replace(tube, slits=dataclasses.replace(tube.slits, **kw))
    segs[seg_index] = dataclasses.replace(seg, **{which: tube})
    return dataclasses.replace(robot, segments=tuple(segs))


def _by_id(checks, subject):
    return {c.id: c for c in checks if c.subject == subject}


# ------------------------------------------------------------------- measured vs closed form


@pytest.mark.parametrize("name,which", TUBES)
def test_measurements_match_closed_forms(paper_robot, name, which):
    seg = paper_robot.segment(name)
    tube = seg.tube(which)
    s = tube.slits
    a = s.d_h / math.tan(s.theta_s)
    m = measure_tube(seg, which)
    assert m["slit_count"] == s.N
    assert m["slit_width_min"] == pytest.approx(s.d_s, abs=EXACT)
    assert m["slit_width_max"] == pytest.approx(s.d_s, abs=EXACT)
    assert m["web"] == pytest.approx(s.pitch - s.d_h - s.d_s, abs=EXACT)  # measurements in benchmarks/README.md, not d_g
    # between two arcs: flattened chords over-estimate by at most 2 chord errors
    assert s.l_s - 2 * a - s.d_s <= m["neck"] + EXACT <= s.l_s - 2 * a - s.d_s + 2 * FAB_CHORD + EXACT
    assert m["spine_outer"] == pytest.approx(s.beta * tube.R_o, abs=EXACT)
    assert m["spine_inner"] == pytest.approx(s.beta * tube.R_i, abs=EXACT)
    assert m["touching_pairs"] == 0 and m["invalid_slits"] == []
    assert 0 < m["v_min"] and m["v_max"] < seg.length


def test_paper_design_has_no_fabrication_errors(paper_robot):
    checks = fabrication_checks(paper_robot)
    assert checks and all(c.level == "info" for c in checks), [c.message for c in checks if c.level != "info"]
    ids = {c.id for c in checks}
    assert {"fab-slit-width", "fab-web", "fab-neck", "fab-spine", "fab-inside", "fab-disjoint",
            "fab-valid", "fab-arc-residual"} <= ids
    assert len([c for c in checks if c.id == "fab-web"]) == 4


def test_analyse_can_include_fabrication_checks(paper_robot, capsys):
    result = analyse(paper_robot, extra_checks=fabrication_checks(paper_robot))
    assert any(c["id"] == "fab-web" for c in result["checks"])
    assert cli.main(["analyse", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    fab = [c for c in data["checks"] if c["id"].startswith("fab-")]
    assert len(fab) >= 4 * 8 and all(c["level"] in ("error", "warning", "info") for c in fab)


# --------------------------------------------------------------------- failing designs


def test_overlapping_slits_are_errors(paper_robot):
    # d_h close to the pitch: the undercut plateaus of neighbours overlap (web < 0)
    robot = _replace_slits(paper_robot, 0, "outer", d_h=0.49, table1_waivers=("theta_s", "d_h"))
    checks, m = tube_fabrication_checks(robot.segments[0], "outer", 0.02)
    c = {x.id: x for x in checks}
    assert c["fab-web"].level == "error" and c["fab-disjoint"].level == "error"
    assert m["touching_pairs"] == robot.segments[0].outer.slits.N - 1


def test_thin_web_is_a_warning(paper_robot):
    s = paper_robot.segments[0].outer.slits
    web = s.pitch - s.d_h - s.d_s
    checks = fabrication_checks(paper_robot, min_feature=web + 0.01)
    assert _by_id(checks, "proximal.outer")["fab-web"].level == "warning"


def test_kerf_wider_than_features_is_a_warning(paper_robot):
    checks, _ = tube_fabrication_checks(paper_robot.segments[1], "inner", 0.02, kerf=0.12, mode="outline")
    c = {x.id: x for x in checks}
    assert c["fab-kerf-features"].level == "warning" and "web" in c["fab-kerf-features"].message
    assert c["fab-slit-width"].level == "error"  # 0.06 mm slit, 0.12 mm kerf


def test_unbuildable_slit_is_one_error_check_not_an_exception(paper_robot):
    t = paper_robot.segments[0].outer
    a = t.slits.d_h / math.tan(t.slits.theta_s)
    robot = _replace_slits(paper_robot, 0, "outer", l_s=2 * a - 0.01, table1_waivers=("theta_s",))
    checks = fabrication_checks(robot)
    errs = [c for c in checks if c.level == "error"]
    assert [c.id for c in errs] == ["fab-pattern"] and "neck" in errs[0].message


def test_fiducial_needs_an_uncut_section(paper_robot):
    seg = paper_robot.segments[0]
    bare = dataclasses.replace(seg, outer=dataclasses.replace(seg.outer, base_length=0.0, tip_length=0.0))
    c = {x.id: x for x in tube_fabrication_checks(bare, "outer", 0.02)[0]}
    assert c["fab-fiducial"].level == "warning"
    c = {x.id: x for x in tube_fabrication_checks(seg, "outer", 0.02)[0]}
    assert c["fab-fiducial"].level == "info" and "X = 10 mm" in c["fab-fiducial"].message


# ------------------------------------------------------------------------- cut CLI


def test_cut_cli_writes_files_and_cutlist(tmp_path, capsys):
    out = tmp_path / "cut"
    assert cli.main(["cut", "-o", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    stems = ["distal-inner", "distal-outer", "proximal-inner", "proximal-outer"]
    assert names == sorted(["cutlist.json"] + [f"{s}.dxf" for s in stems] + [f"{s}.svg" for s in stems])
    data = json.loads((out / "cutlist.json").read_text())
    assert [t["name"] for t in data["tubes"]] == ["proximal-outer", "proximal-inner", "distal-outer", "distal-inner"]
    po, pi = data["tubes"][0], data["tubes"][1]
    assert po["registration"]["spine_degrees"] == 0.0 and pi["registration"]["spine_degrees"] == 180.0
    assert po["N"] == 60 and pi["N"] == 74 and po["n"] == 5
    assert po["total_length"] == pytest.approx(20 + 30 + 1, abs=EXACT)
    assert po["kerf"]["mode"] == "outline" and po["kerf"]["kerf"] == 0.0
    # cut path: N times one contour's exact perimeter (independent: a fine polygon's perimeter)
    tube = pytest.importorskip("catr_fab").load_design().segments[0].outer
    per = Polygon(flatten(slit_contour(tube, 30.0, 0), 1e-7)).length
    # chords are shorter than their arcs by ≈ Δ²/24 ≈ 2e-6 of the 0.7 mm of arc per slit
    assert 60 * per < po["cut_path_length"] < 60 * per * (1 + 1e-6)
    assert abs(po["arc_residual"] * 1000 - 0.1749) < 1e-3
    assert all(c["level"] == "info" for c in po["checks"])
    # a second run gives the same bytes
    first = {p.name: p.read_bytes() for p in out.iterdir()}
    assert cli.main(["cut", "-o", str(out)]) == 0
    assert first == {p.name: p.read_bytes() for p in out.iterdir()}


def test_cut_cli_format_and_mode_options(tmp_path):
    out = tmp_path / "c"
    assert cli.main(["cut", "-o", str(out), "--format", "svg", "--mode", "centreline"]) == 0
    assert not list(out.glob("*.dxf")) and len(list(out.glob("*.svg"))) == 4
    assert cli.main(["cut", "-o", str(tmp_path / "d"), "--format", "dxf,pdf"]) == 2


def test_cut_cli_bad_kerf_exits_2_with_one_line(tmp_path, capsys):
    out = tmp_path / "k"
    assert cli.main(["cut", "-o", str(out), "--kerf", "0.05"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "proximal.outer" in err and "slit 0" in err and "kerf 0.05 mm" in err
    assert not out.exists() or not list(out.iterdir())


def test_cut_refuses_broken_design_without_writing(tmp_path, paper_robot):
    robot = _replace_slits(paper_robot, 0, "outer", d_h=0.48, table1_waivers=("theta_s", "d_h"))
    with pytest.raises(PatternError, match="refusing to write"):
        write_cut(robot, tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_build_runs_the_cut_stage(tmp_path):
    from catr_fab import pipeline as build

    assert "cut" in [s.name for s in build.STAGES]
    from catr_fab.pipeline import BuildContext, stage_cut

    ctx = BuildContext(robot=pytest.importorskip("catr_fab").load_design(), out=tmp_path)
    files = stage_cut(ctx)
    assert {f.name for f in files} >= {"cutlist.json", "proximal-outer.dxf", "distal-inner.svg"}
    assert ctx.results["cut"]["cutlist"]["tubes"][0]["name"] == "proximal-outer"
    svgs = ctx.results["cut"]["sheet_svgs"]
    assert set(svgs) == {"proximal-outer", "proximal-inner", "distal-outer", "distal-inner"}
    assert svgs["distal-inner"] == (tmp_path / "distal-inner.svg").read_text("utf-8")   # the file's own text


# ----------------------------------------------------------------- property tests


def _single_segment_robot(paper_robot, Ro, wall, beta, d_s, d_h, theta_s, n, N, L, lsx):
    """A one-segment robot whose outer tube carries the random slits (inner: the paper's)."""
    a = d_h / math.tan(theta_s)
    # coupling (docs/model.md §5): (2 l_s - 2a) n = (2π - β) R_o, perturbed by lsx to leave a residual
    l_s = ((2 * math.pi - beta) * Ro / n + 2 * a) / 2 + lsx
    d_g = L / N - d_s
    seg = paper_robot.segments[0]
    outer = dataclasses.replace(
        seg.outer, od=2 * Ro, id=2 * (Ro - wall),
        slits=dataclasses.replace(seg.outer.slits, beta=beta, l_s=l_s, d_g=d_g, N=N, n=n, d_s=d_s, d_h=d_h,
                                  theta_s=theta_s, table1_waivers=("l_s", "d_g", "theta_s", "d_h", "d_s")))
    inner = dataclasses.replace(seg.inner, od=2 * (Ro - wall) - 0.1, id=2 * (Ro - wall) - 0.3)
    # the inner tube: one long period (n = 1) so that it is always cuttable at any size here
    inner = dataclasses.replace(inner, slits=dataclasses.replace(
        inner.slits, n=1, l_s=((2 * math.pi - inner.slits.beta) * inner.od / 2 + 2 * inner.slits.flank_run) / 2,
        N=N, d_g=L / N - inner.slits.d_s, table1_waivers=("l_s", "d_g")))
    seg = dataclasses.replace(seg, length=L, outer=outer, inner=inner, stroke=(-min(2.5, L / 2), min(2.5, L / 2)))
    return Robot(name="prop", segments=(seg,))


def _cuttable_margin(tube):
    """Smallest slack (mm) of the closed-form conditions for a dovetail slit to be cuttable.

    docs/model.md §4 geometry: the round corner at the first flank's top clears the spine
    (``end - a - r``, with the end half-plateau ``l_s/2 - residual/2``), the material neck
    survives the slit (``l_s - 2a - d_s``), neighbours do not overlap (web
    ``pitch - d_h - d_s``), and the sharp inner corners' trims ``r cot(θ_s/2)`` fit on the
    plateaus, the flanks and the end plateaus.
    """
    s = tube.slits
    a, r = s.flank_run, s.d_s / 2
    residual = s.n * s.period - (2 * math.pi - s.beta) * tube.R_o
    end = s.l_s / 2 - residual / 2
    trim = r / math.tan(s.theta_s / 2)
    return min(end - a - r, s.neck - s.d_s, s.pitch - s.d_h - s.d_s, s.l_s - 2 * trim,
               s.d_h / math.sin(s.theta_s) - trim, end - r - trim)


designs = st.fixed_dictionaries({
    "Ro": st.floats(0.6, 1.2),
    "wall": st.floats(0.05, 0.15),
    "beta": st.floats(0.2, 2.0),
    "d_s": st.floats(0.03, 0.06),
    "d_h": st.floats(0.25, 0.3),
    "theta_s": st.floats(math.radians(25), math.radians(65)),
    "n": st.sampled_from([1, 3, 5]),
    "N": st.integers(2, 12),
    "pitch": st.floats(0.33, 0.66),
    "lsx": st.floats(-2e-4, 2e-4),
})


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(p=designs)
def test_property_valid_designs_give_valid_disjoint_slits_inside(paper_robot, p):
    try:
        robot = _single_segment_robot(paper_robot, p["Ro"], p["wall"], p["beta"], p["d_s"], p["d_h"], p["theta_s"],
                                      p["n"], p["N"], p["N"] * p["pitch"], p["lsx"])
    except DesignError:
        assume(False)
    seg = robot.segments[0]
    tube = seg.outer
    s = tube.slits
    margin = _cuttable_margin(tube)
    assume(abs(margin) > 1e-6)  # within 1 nm of a limit either answer is right
    if margin < 0:
        with pytest.raises(PatternError):
            from catr_fab.fabrication.plan import plan_cut

            plan_cut(robot)
        return
    polys = [slit_region(tube, seg.length, k, chord=1e-5) for k in range(s.N)]
    u0, u1 = s.beta * tube.R_o / 2, (2 * math.pi - s.beta / 2) * tube.R_o
    for k, poly in enumerate(polys):
        assert poly.is_valid and not poly.interiors and poly.exterior.is_ccw
        umin, vmin, umax, vmax = poly.bounds
        assert u0 - 1e-9 <= umin and umax <= u1 + 1e-9
        assert 0 <= vmin and vmax <= seg.length + 1e-9
    for k in range(s.N - 1):
        assert polys[k].distance(polys[k + 1]) == pytest.approx(s.pitch - s.d_h - s.d_s, abs=1e-9)
        assert not polys[k].intersects(polys[k + 1])
    checks, _m = tube_fabrication_checks(seg, "outer", 0.0)
    assert not [c for c in checks if c.level == "error"], [c.message for c in checks if c.level == "error"]
    # and the file made from it reads back with N closed, valid slits and a clean audit
    import io

    import ezdxf
    import ezdxf.path

    from catr_fab.io.dxf import dxf_bytes
    from catr_fab.fabrication.sheet import cut_sheet

    doc = ezdxf.read(io.StringIO(dxf_bytes(cut_sheet(seg, "outer")).decode()))
    assert not doc.audit().has_errors
    cut = doc.modelspace().query('LWPOLYLINE[layer=="CUT"]')
    assert len(cut) == s.N and all(e.closed for e in cut)
    for e in cut:
        assert Polygon([(v.x, v.y) for v in ezdxf.path.make_path(e).flattening(1e-5)]).is_valid


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(p=designs, which=st.sampled_from(["web", "neck"]))
def test_property_broken_designs_raise_and_write_nothing(paper_robot, tmp_path_factory, p, which):
    if which == "web":   # pitch shorter than d_h + d_s: neighbouring slits overlap
        p = dict(p, pitch=p["d_h"] + p["d_s"] - 0.01)
    else:                # tenon shorter than its two flank runs plus the slit: no material neck
        a = p["d_h"] / math.tan(p["theta_s"])
        l_s = ((2 * math.pi - p["beta"]) * p["Ro"] / p["n"] + 2 * a) / 2
        p = dict(p, lsx=(2 * a + p["d_s"]) * 0.98 - l_s)
    try:
        robot = _single_segment_robot(paper_robot, p["Ro"], p["wall"], p["beta"], p["d_s"], p["d_h"], p["theta_s"],
                                      p["n"], p["N"], p["N"] * p["pitch"], p["lsx"])
    except DesignError:
        assume(False)
    s = robot.segments[0].outer.slits
    assert s.pitch - s.d_h - s.d_s < 0 or s.neck - s.d_s < 0
    out = tmp_path_factory.mktemp("broken")
    with pytest.raises(PatternError) as exc:
        write_cut(robot, out / "files")
    msg = str(exc.value)
    assert "\n" not in msg and "proximal.outer" in msg  # one line naming the tube
    # the message names the broken rule (a random design may break the neck as well as the web)
    keys = ("web", "overlap", "touch") if which == "web" and s.neck - s.d_s > 0.01 else ("web", "neck", "spine")
    assert any(k in msg for k in keys), msg
    assert not (out / "files").exists()
