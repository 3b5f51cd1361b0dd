"""The report's interactive 3D view (docs/files.md "The 3D view").

Fast: the transforms the page composes equal the forward kinematics over every slider value, the
slit cell is one pitch of the tube, the vendored library is the one its README names.  Slow (the
paper build): in headless Chromium the canvas is drawn, a D_p slider moved through the address
changes the picture and prints the tip ``catr-fab fk`` computes for the printed row, with no
console message and no request leaving the page; the report stays under 6 MB.
"""

from __future__ import annotations

import fnmatch
import hashlib
import html
import json
import re
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from browser import chromium, console_lines, needs_chromium, page_requests
from catr_fab.kinematics.fk import RobotModel, backbone, forward, segment_states, segment_transform
from catr_fab.kinematics.view import homogeneous, view_tables

#: The largest report the build may write (bytes).
REPORT_MAX_BYTES = 6_000_000
#: What the printed tip may differ from ``catr-fab fk`` by (mm).
TIP_AGREEMENT = 1e-6


def _cells(robot):
    return [{w: seg.tube(w).slits.N for w in ("outer", "inner")} for seg in robot.segments]


def _model(robot, limit):
    """The design's model, under ``limit``; its elastic strokes a fraction of each lock (inputs of
    this test, so that the elastic saturation is exercised without the finite elements)."""
    base = RobotModel.from_design(robot)
    strokes = {s.name: {"pull": {"Dp": 0.4 * s.Dp_pull}, "push": {"Dp": 0.3 * s.Dp_push}} for s in base.segments}
    return base.with_elastic(strokes, limit)


@pytest.mark.parametrize("limit", ["elastic", "lock"])
def test_the_composed_transforms_are_the_forward_kinematics_over_every_slider_value(paper_robot, limit):
    """Q Z(θ_M) A(D_p) Z(θ_M)ᵀ, what the page multiplies, is the chain of docs/model.md §6 at every
    (D_p, θ_M) of every segment's grid; whole rows composed segment by segment are ``forward``'s tips."""
    model = _model(paper_robot, limit)
    tables = view_tables(model, _cells(paper_robot))
    for j, t in enumerate(tables["segments"]):
        k, m = np.meshgrid(np.arange(len(t["Dp"])), np.arange(len(t["thetaM"])), indexing="ij")
        k, m = k.ravel(), m.ravel()
        Z = t["Z"][m]
        composed = t["Q"] @ Z @ t["A"][k] @ np.swapaxes(Z, -1, -2)
        rows = np.zeros((len(k), model.n_inputs))
        rows[:, 3 * j:3 * j + 3] = np.column_stack([np.full(len(k), t["q"]), t["Dp"][k], t["thetaM"][m]])
        direct = homogeneous(*segment_transform(*segment_states(model, rows)[j]))
        assert np.abs(composed - direct).max() < 1e-12, t["name"]
        assert t["locked"].any() and not t["locked"].all()       # the grid crosses a lock
        assert t["yields"].any() and not t["yields"].all()       # and the elastic stroke

    rng = np.random.default_rng(0)
    picks = [(rng.integers(len(t["Dp"]), size=2000), rng.integers(len(t["thetaM"]), size=2000))
             for t in tables["segments"]]
    M = np.broadcast_to(np.eye(4), (2000, 4, 4))
    rows = []
    for t, (k, m) in zip(tables["segments"], picks):
        Z = t["Z"][m]
        M = M @ t["Q"] @ Z @ t["A"][k] @ np.swapaxes(Z, -1, -2)
        rows.append(np.column_stack([np.full(len(k), t["q"]), t["Dp"][k], t["thetaM"][m]]))
    poses = forward(model, np.hstack(rows))
    assert np.abs(M[:, :3, 3] - poses.positions).max() < 1e-12
    assert np.abs(M[:, :3, 2] - poses.directions).max() < 1e-12


def test_the_drawn_cells_lie_on_the_backbone(paper_robot):
    """Cell n of a tube starts at Q Z C^n — fk.backbone's frame at n/N of the segment — and C^N = A."""
    model = _model(paper_robot, "elastic")
    tables = view_tables(model, _cells(paper_robot))
    t0, t1 = tables["segments"]
    for k in range(0, len(t0["Dp"]), 25):
        for which in ("outer", "inner"):
            N = t0["N"][which]
            C = t0["cells"][which][k]
            frame, frames = t0["Q"].copy(), []
            for _n in range(N + 1):
                frames.append(frame)
                frame = frame @ C
            assert np.abs(np.linalg.matrix_power(C, N) - t0["A"][k]).max() < 1e-12
            row = [t0["q"], t0["Dp"][k], 0.0, t1["q"], 0.0, 0.0]
            pts, rot = backbone(model, row, samples_per_segment=N + 1)
            F = np.array(frames)
            assert np.abs(F[:, :3, 3] - pts[1:N + 2]).max() < 1e-9
            assert np.abs(F[:, :3, :3] - rot[1:N + 2]).max() < 1e-12


def test_the_view_cell_is_one_pitch_of_the_tube(paper_robot):
    from catr_fab.mesh.cell import slit_cell
    from catr_fab.tolerances import VIEW_FACET_STEP

    seg = paper_robot.segments[0]
    for which in ("outer", "inner"):
        tube = seg.tube(which)
        V, F = slit_cell(seg, which, VIEW_FACET_STEP)
        assert V[:, 2].min() == pytest.approx(0.0, abs=1e-9) and V[:, 2].max() == pytest.approx(tube.slits.pitch)
        r = np.hypot(V[:, 0], V[:, 1])
        assert r.min() == pytest.approx(tube.R_i, rel=1e-2) and r.max() == pytest.approx(tube.R_o, rel=1e-9)
        assert F.min() == 0 and F.max() == len(V) - 1 and len(np.unique(F)) == len(V)
        # the slit is cut: the outer surface is short of the uncut cylinder by at least half the
        # slit's nominal area (d_s wide across the circumference less the spine)
        on = np.all(np.isclose(r[F], tube.R_o), axis=1)
        a, b, c = (V[F[on]][:, i] for i in range(3))
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
        slit = tube.slits.d_s * (2 * np.pi - tube.slits.beta) * tube.R_o
        assert 0 < area < 2 * np.pi * tube.R_o * tube.slits.pitch - 0.5 * slit, which


def test_the_vendored_library_is_the_one_its_readme_names(repo_root):
    vendor = repo_root / "catr_fab" / "report" / "vendor" / "three"
    readme = (vendor / "README.md").read_text("utf-8")
    listed = dict(re.findall(r"\| `([\w.]+\.js)` \| `([0-9a-f]{64})` \|", readme))
    assert set(listed) == {"three.module.min.js", "OrbitControls.js"}
    for name, digest in listed.items():
        assert hashlib.sha256((vendor / name).read_bytes()).hexdigest() == digest, name
    assert "MIT License" in (vendor / "LICENSE").read_text("utf-8")
    assert "three@0.170.0" in readme
    # every file the report reads at run time is package data (wheel and editable install)
    patterns = tomllib.loads((repo_root / "pyproject.toml").read_text("utf-8"))["tool"]["setuptools"]["package-data"]
    for f in [*vendor.iterdir(), repo_root / "catr_fab" / "report" / "view.js"]:
        rel = f.relative_to(repo_root / "catr_fab").as_posix()
        assert any(fnmatch.fnmatch(rel, p) for p in patterns["catr_fab"]), rel


# --- in the browser (the paper build) -----------------------------------------------------------

def _open(page, hash_, tmp_path, *args):
    """Chromium on ``page#hash_``: ``(DOM text, stderr)`` or the screenshot's path."""
    return chromium(["--window-size=1200,1100", *args, page.as_uri() + hash_], tmp_path)


def _dom(page, hash_, tmp_path) -> tuple[dict, str]:
    res = _open(page, hash_, tmp_path, "--dump-dom")
    assert res.returncode == 0, res.stderr[-2000:]
    text = lambda id_: html.unescape(re.search(rf'id="{id_}"[^>]*>([^<]*)<', res.stdout).group(1))
    tip_head, tip = text("view-tip").strip().splitlines()
    row_head, row = text("view-row").strip().splitlines()
    rect = [int(v) for v in re.search(r'id="view-canvas"[^>]*data-rect="([^"]+)"', res.stdout).group(1).split(",")]
    return {"tip": dict(zip(tip_head.split(","), map(float, tip.split(",")))), "tip_text": tip,
            "row": (row_head, row), "rect": rect, "state": text("view-state")}, res.stderr


def _canvas_pixels(page, hash_, rect, tmp_path) -> np.ndarray:
    from PIL import Image

    shot = tmp_path / "shot.png"
    shot.unlink(missing_ok=True)
    res = _open(page, hash_, tmp_path, f"--screenshot={shot}")
    assert shot.exists(), res.stderr[-2000:]
    assert console_lines(res.stderr) == []
    x, y, w, h = rect
    return np.asarray(Image.open(shot).convert("RGB"))[y + 2:y + h - 2, x + 2:x + w - 2].astype(int)


def _fk(row, tmp_path) -> dict:
    """``catr-fab fk --json`` of one printed row (its default limit, the elastic stroke from the FE cache)."""
    csv = tmp_path / "row.csv"
    csv.write_text("\n".join(row) + "\n", "utf-8")
    res = subprocess.run([sys.executable, "-m", "catr_fab.cli", "fk", "--inputs", str(csv), "--json"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)["poses"][0]


@pytest.fixture(scope="module")
def report_page(paper_build, tmp_path_factory):
    out, _ = paper_build
    page = tmp_path_factory.mktemp("view") / "report.html"
    page.write_bytes((out / "report.html").read_bytes())
    return page


def test_the_report_stays_under_six_megabytes(paper_build):
    out, _ = paper_build
    assert (out / "report.html").stat().st_size <= REPORT_MAX_BYTES


@needs_chromium
def test_a_d_p_slider_bends_the_drawing_and_prints_fks_tip(paper_build, report_page, tmp_path):
    out, _ = paper_build
    elastic = json.loads((out / "kinematics.json").read_text("utf-8"))["elastic_stroke"]
    push = elastic["proximal"]["push"]["Dp"]
    start, start_err = _dom(report_page, "#view:", tmp_path)
    assert console_lines(start_err) == []
    before = _canvas_pixels(report_page, "#view:", start["rect"], tmp_path)
    background = before[0, 0]
    drawn = np.any(before != background, axis=-1)
    assert len(np.unique(before.reshape(-1, 3), axis=0)) > 10 and drawn.mean() > 0.002   # not one colour

    # inside the elastic stroke, beyond it (held there), and turned about the axis
    for hash_ in (f"#view:Dp_p={0.5 * push:.2f}", f"#view:Dp_p={min(2.0, 1.5 * push):.2f},Dp_d=-0.2",
                  f"#view:Dp_p={0.5 * push:.2f},thetaM_p=1.0,Dp_d=0.1,thetaM_d=2.5"):
        moved, err = _dom(report_page, hash_, tmp_path)
        assert console_lines(err) == [], hash_
        assert moved["tip"] != start["tip"], hash_
        fk = _fk(moved["row"], tmp_path)
        for axis in ("x", "y", "z", "nx", "ny", "nz"):
            assert abs(moved["tip"][axis] - fk[axis]) <= TIP_AGREEMENT, (hash_, axis, moved["tip"], fk)
        assert ("elastic stroke" in moved["state"]) == bool(fk["yields"]), hash_
        after = _canvas_pixels(report_page, hash_, moved["rect"], tmp_path)
        assert np.any(after != before, axis=-1).mean() > 0.001, hash_


@needs_chromium
def test_the_view_loads_nothing_from_the_network(report_page, tmp_path):
    """Every request a page makes shows in Chromium's net log under the page's isolation key; the
    report makes none (its Content-Security-Policy forbids them), a page with one shows it."""
    probe = tmp_path / "probe.html"
    probe.write_text('<img src="http://example.invalid/probe.png">', "utf-8")
    for page, expected in ((probe, ["http://example.invalid/probe.png"]), (report_page, [])):
        log = tmp_path / f"{page.stem}.netlog.json"
        res = _open(page, "#view:Dp_p=0.2", tmp_path, f"--log-net-log={log}", "--dump-dom")
        assert res.returncode == 0, res.stderr[-2000:]
        assert page_requests(log) == expected, page.name
    assert console_lines(res.stderr) == []
