"""The HTML design report: content, determinism, and a real browser opening it (issue 7).

The browser tests use Debian's headless Chromium (installed by ``.ci/run``); where it is
absent they are skipped with the reason shown in pytest's summary (``-rs``).
"""

from __future__ import annotations

import html
import html.parser
import math
import re

import pytest

from browser import chromium, console_lines, needs_chromium

from catr_fab.validation.analyse import analyse, table3_residuals
from catr_fab.io.design_toml import load_design
from catr_fab.validation.paper import TABLE3, TUBES_OD_ID_MM
from catr_fab.report.result import BuildResult
from catr_fab.report.render import render_report

REQUIRED_SECTIONS = ("summary", "parameters", "derived", "checks", "paper", "bending", "pattern", "mesh",
                     "optimiser", "verification", "workspace", "ik", "statics")


@pytest.fixture(scope="module")
def robot():
    return load_design(None)


@pytest.fixture(scope="module")
def report_html(paper_build):
    out, _ = paper_build
    return (out / "report.html").read_text("utf-8")


class _Collect(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids, self.tags, self.srcs = [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        if "id" in a:
            self.ids.append(a["id"])
        for key in ("src", "href"):
            if key in a and a[key] and not a[key].startswith("#"):
                self.srcs.append(a[key])


def test_report_has_every_section_and_is_self_contained(report_html):
    p = _Collect()
    p.feed(report_html)
    for sec in REQUIRED_SECTIONS:
        assert sec in p.ids, f"section {sec!r} missing"
    # self-contained: no external resource of any kind; the scripts are the 3D view's, inline
    # (its import map, its data and its module), under a policy that forbids every fetch
    assert p.srcs == []
    assert p.tags.count("script") == 3
    csp = re.search(r'<meta http-equiv="Content-Security-Policy" content="([^"]+)">', report_html)
    assert csp and html.unescape(csp.group(1)).startswith("default-src 'none';")
    assert report_html.count("<svg") >= 2


def test_report_is_deterministic(robot):
    once = render_report(BuildResult.from_results(robot, {"analyse": analyse(robot)}))
    assert render_report(BuildResult.from_results(robot, {"analyse": analyse(robot)})) == once


def test_every_stage_section_has_content(report_html):
    # a section whose stage ran shows its data, never the "did not run" note
    assert "did not run" not in report_html
    assert "was not sampled" not in report_html
    for text in ("cut path mm", "genus (1 + N)", "non-dominated designs", "sweep-proximal.csv",
                 "task-space volume", "median time per target, warm-started", "paper, measured mm"):
        assert text in report_html, text


def test_report_without_stages_says_what_did_not_run(robot):
    html = render_report(BuildResult.from_results(robot, {"analyse": analyse(robot)}))
    assert html.count("did not run") >= 4


def test_report_shows_table3_residuals_computed_from_the_printed_values(report_html):
    # Independent recomputation of one residual from the printed Table III (docs/model.md §1).
    p = TABLE3[("proximal", "outer")]
    R_o = TUBES_OD_ID_MM[("proximal", "outer")][0] / 2
    coupling = (2 * p["l_s"] - 2 * p["d_h"] / math.tan(p["theta_s"])) * p["n"] - (2 * math.pi - p["beta"]) * R_o
    assert table3_residuals()["tubes"]["proximal.outer"]["coupling"] == pytest.approx(coupling, abs=1e-15)
    assert f"{1000 * coupling:+.3f}" in report_html


def test_report_states_the_angles_beside_the_paper(robot, report_html):
    a = analyse(robot)
    prox = a["segments"][0]
    assert f"{math.degrees(prox['theta_up']):.1f}°" in report_html
    assert "170°" in report_html and "173°" in report_html


@needs_chromium
def test_every_cut_svg_opens_in_chromium_without_console_errors(paper_build, tmp_path):
    out, _ = paper_build
    svgs = sorted(out.glob("*.svg"))
    assert len(svgs) == 4
    for svg in svgs:
        res = chromium(["--dump-dom", svg.as_uri()], tmp_path)
        assert res.returncode == 0, res.stderr[-1000:]
        assert console_lines(res.stderr) == [], svg.name
        assert 'id="CUT"' in res.stdout and "<path" in res.stdout, svg.name


@needs_chromium
def test_report_opens_in_chromium_without_console_errors(report_html, tmp_path):
    page = tmp_path / "report.html"
    page.write_text(report_html, "utf-8")
    shot = tmp_path / "report.png"
    res = chromium(["--window-size=1200,2000", f"--screenshot={shot}", page.as_uri()], tmp_path)
    assert shot.exists() and shot.stat().st_size > 10_000, res.stderr[-2000:]
    assert console_lines(res.stderr) == []
    dom = chromium(["--dump-dom", page.as_uri()], tmp_path)
    assert dom.returncode == 0
    assert console_lines(dom.stderr) == []
    for sec in REQUIRED_SECTIONS:
        assert re.search(rf'id="{sec}"', dom.stdout), f"section {sec} not in the rendered DOM"
    # the figures survived parsing as SVG elements
    assert dom.stdout.count("<svg") >= 2


def test_a_figure_does_not_depend_on_what_was_drawn_or_set_before(robot):
    """Figures are drawn in named styles on matplotlib's defaults (catr_fab/report/drawing.py): a
    global setting, or another style's figure drawn first, leaves their bytes as they were."""
    import matplotlib

    from catr_fab.kinematics.fk import RobotModel
    from catr_fab.pipeline.stages import _kinematics_figure_data
    from catr_fab.report import figures
    from catr_fab.report.fe_figures import strain_map_svg

    kin = _kinematics_figure_data(robot, RobotModel.from_design(robot), analyse(robot))
    first = figures.theta_vs_dp(kin["theta_curves"])
    strain = {"u": [0.0, 1.0, 0.0], "v": [0.0, 0.0, 1.0], "triangles": [[0, 1, 2]], "value": [0.1, 0.2, 0.3]}
    tube = {"peak": {"u": 0.2, "v": 0.2, "feature": "spine root", "surface": "outer"}}
    fe_first = strain_map_svg(strain, tube, 0.01, 0.002, "cell")
    with matplotlib.rc_context({"font.size": 20, "axes.grid": False, "svg.hashsalt": "other"}):
        assert figures.theta_vs_dp(kin["theta_curves"]) == first
        assert strain_map_svg(strain, tube, 0.01, 0.002, "cell") == fe_first
    assert "font-size: 9px" in first            # the report style's text size, not the 20 set globally


def test_the_build_result_is_immutable_all_the_way_down(robot, tmp_path):
    """BuildResult freezes what the stages computed: no mapping, sequence or array in it can be changed."""
    import dataclasses

    import numpy as np

    from catr_fab import pipeline
    from catr_fab.design.frozen import FrozenMap
    from catr_fab.pipeline import BuildContext

    ctx = BuildContext(robot=robot, out=tmp_path)
    for stage in pipeline.STAGES:
        if stage.name in ("analyse", "kinematics", "cut", "verification", "ik"):
            stage.run(ctx)
    result = BuildResult.from_results(robot, ctx.results)
    seen = {"mappings": 0, "arrays": 0}

    def walk(v):
        if isinstance(v, FrozenMap):
            seen["mappings"] += 1
            with pytest.raises(TypeError):
                v["new"] = 1
            for x in v.values():
                walk(x)
        elif isinstance(v, tuple):
            for x in v:
                walk(x)
        elif isinstance(v, np.ndarray):
            seen["arrays"] += 1
            assert not v.flags.writeable
        elif dataclasses.is_dataclass(v):
            assert type(v).__dataclass_params__.frozen, type(v)
            for f in dataclasses.fields(v):
                walk(getattr(v, f.name))
        else:
            assert isinstance(v, (str, int, float, bool, type(None), np.generic)), type(v)

    for f in dataclasses.fields(result):
        walk(getattr(result, f.name))
    assert seen["mappings"] > 50 and seen["arrays"] > 10
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.cut = None
    with pytest.raises(TypeError, match="not plain immutable data"):
        BuildResult.from_results(robot, {"analyse": {}, "cut": {"sheet": object()}})
