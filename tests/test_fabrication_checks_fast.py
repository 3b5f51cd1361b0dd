"""The vectorised :func:`catr_fab.fabrication.checks.measure_tube` against a slow reference.

The reference below is the per-slit implementation the module had before it measured all slits
at once (one shapely ``Polygon`` per slit, ``vline.intersection``, ``distance`` per adjacent
pair, two line differences per slit, ``is_valid`` per slit).  Both must give the same dict: same
keys, integers and lists equal, lengths within 1e-12 mm, on the paper design, on the paper
design with 6× the slits (L = 180 mm, N = 360 / 444) and on modified slit parameters.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Polygon

from catr_fab.errors import CatrFabError
from catr_fab.fabrication import checks as fab_checks
from catr_fab.fabrication.checks import (
    FAB_CHORD,
    fabrication_checks,
    measure_tube,
    tube_fabrication_checks,
)
from catr_fab.fabrication.pattern import (
    flatten,
    slit_centre,
    slit_centreline,
    slit_contour,
    wave,
)
from catr_fab.io.design_toml import default_design_text, loads_design

TOL = 1e-12  # mm


# ------------------------------------------------------------------ slow reference (per slit)


def _ref_polygons(segment, which, chord):
    tube = segment.tube(which)
    base = flatten(slit_contour(tube, segment.length, 0), chord)
    pitch = tube.slits.pitch
    return [Polygon(base + np.array([0.0, k * pitch])) for k in range(tube.slits.N)]


def _ref_pieces(poly, level, u_lo, u_hi, tol):
    rest = LineString([(u_lo, level), (u_hi, level)]).difference(poly)
    out = []
    for g in getattr(rest, "geoms", [rest]):
        if g.is_empty or g.length <= 0:
            continue
        x0, _, x1, _ = g.bounds
        if x0 <= u_lo + tol or x1 >= u_hi - tol:
            continue
        out.append(g.length)
    return out


def _ref_flank_gap(poly, centreline, width):
    a, b = centreline[1], centreline[2]
    mid = (a + b) / 2.0
    rise = abs(b[1] - a[1])
    cos_t = abs(b[0] - a[0]) / math.hypot(*(b - a))
    if rise <= width * (1.0 + 1.0 / cos_t):
        return None
    cut = LineString([(mid[0], mid[1] - 1.0), (mid[0], mid[1] + 1.0)]).intersection(poly)
    for g in getattr(cut, "geoms", [cut]):
        y0, y1 = g.bounds[1], g.bounds[3]
        if y0 <= mid[1] <= y1:
            return float(y1 - y0)
    return None


def reference_measure_tube(segment, which, chord=FAB_CHORD):
    tube = segment.tube(which)
    s = tube.slits
    L = segment.length
    w = wave(tube, L)
    polys = _ref_polygons(segment, which, chord)
    exact = slit_contour(tube, L, 0)
    edges = np.hypot(*(np.roll(exact.points, -1, axis=0) - exact.points).T)
    u_mid = math.pi * tube.R_o
    vline = LineString([(u_mid, -1.0), (u_mid, L + 1.0)])
    widths = [vline.intersection(p).length for p in polys]
    flank_gap = _ref_flank_gap(polys[0], slit_centreline(tube, L, 0), s.d_s)
    webs = [polys[k].distance(polys[k + 1]) for k in range(len(polys) - 1)]
    necks = []
    for k, p in enumerate(polys):
        vk = slit_centre(tube, L, k)
        for level in (vk - s.d_h / 2.0, vk + s.d_h / 2.0):
            necks += _ref_pieces(p, level, w.u0 - 0.01, w.u1 + 0.01, 1e-9)
    bounds = np.array([p.bounds for p in polys])
    u_min, v_min = bounds[:, 0].min(), bounds[:, 1].min()
    u_max, v_max = bounds[:, 2].max(), bounds[:, 3].max()
    spine_outer = u_min + (2.0 * math.pi * tube.R_o - u_max)
    pairs = shapely.STRtree(polys).query(polys, predicate="intersects")
    invalid = [k for k, p in enumerate(polys) if not p.is_valid or shapely.get_num_interior_rings(p) != 0]
    return {
        "slit_count": len(polys),
        "slit_width_min": float(min(widths)),
        "slit_width_max": float(max(widths)),
        "web": float(min(webs)) if webs else None,
        "neck": float(min(necks)) if necks else math.nan,
        "spine_outer": float(spine_outer),
        "spine_inner": float(spine_outer * tube.R_i / tube.R_o),
        "u_min": float(u_min), "u_max": float(u_max), "v_min": float(v_min), "v_max": float(v_max),
        "touching_pairs": int(np.sum(pairs[0] < pairs[1])),
        "invalid_slits": invalid,
        "min_edge": float(edges.min()),
        "area": float(polys[0].area),
        "arc_residual": w.residual,
        "flank_gap": flank_gap,
    }


# ------------------------------------------------------------------------------- helpers


def _clear_caches():
    for name in ("_measure_tube", "_tube_fabrication_checks"):
        getattr(fab_checks, name).cache_clear()


def _same(new, ref, label):
    assert set(new) == set(ref), label
    for key, r in ref.items():
        v = new[key]
        if isinstance(r, float) and isinstance(v, float):
            assert (math.isnan(v) and math.isnan(r)) or abs(v - r) <= TOL, (label, key, v, r)
        else:
            assert type(v) is type(r) and v == r, (label, key, v, r)


def _six_times():
    lines = []
    for line in default_design_text().splitlines():
        key = line.split("=")[0].strip()
        if key == "length":
            line = "length = 180.0"
        elif key == "N":
            line = f"N = {6 * int(line.split('=')[1].split()[0])}"
        lines.append(line)
    return loads_design("\n".join(lines) + "\n")


def _with_slits(robot, seg_index, which, **kw):
    segs = list(robot.segments)
    seg = segs[seg_index]
    tube = seg.tube(which)
    tube = dataclasses.replace(tube, slits=dataclasses.replace(tube.slits, **kw))
    return dataclasses.replace(seg, **{which: tube})


def _compare(seg, which, chord=FAB_CHORD):
    label = f"{seg.name}.{which} chord {chord:g}"
    try:
        ref = reference_measure_tube(seg, which, chord)
    except CatrFabError as exc:
        with pytest.raises(type(exc)):
            measure_tube(seg, which, chord)
        return None
    _clear_caches()
    new = measure_tube(seg, which, chord)
    _same(new, ref, label)
    return new


# --------------------------------------------------------------------------------- tests


def test_paper_design_matches_reference(paper_robot):
    for seg, which, _ in paper_robot.tubes():
        m = _compare(seg, which)
        assert m is not None and m["touching_pairs"] == 0 and m["flank_gap"] is not None


def test_six_times_the_slits_matches_reference():
    robot = _six_times()
    assert [t.slits.N for _, _, t in robot.tubes()] == [360, 444, 360, 444]
    for seg, which, _ in robot.tubes():
        assert _compare(seg, which)["slit_count"] == seg.tube(which).slits.N


def test_coarser_chord_matches_reference(paper_robot):
    for seg, which, _ in paper_robot.tubes():
        assert _compare(seg, which, chord=1e-3)["slit_count"] == seg.tube(which).slits.N


def _closing(robot, seg_index, which, **kw):
    """``_with_slits`` with ``l_s`` chosen so that ``n`` periods fill the cut arc (a buildable wave)."""
    tube = _with_slits(robot, seg_index, which, **kw).tube(which)
    s = tube.slits
    l_s = ((2.0 * math.pi - s.beta) * tube.R_o / s.n + 2.0 * s.d_h / math.tan(s.theta_s)) / 2.0
    return _with_slits(robot, seg_index, which, l_s=l_s, **kw)


@pytest.mark.parametrize("seg_index,which,kw", [
    (0, "outer", {"theta_s": math.pi / 2}),             # no undercut: plateau ends meet in u
    (0, "outer", {"theta_s": 2.0}),                     # overcut: the web is not the boxes' gap
    (0, "inner", {"theta_s": 1.3, "d_s": 0.09}),
    (0, "outer", {"theta_s": 1.4, "d_h": 0.45, "n": 3}),  # thin web 0.0183 mm
    (1, "outer", {"n": 7}),
    (1, "inner", {"theta_s": 0.7, "d_h": 0.15}),
    (1, "inner", {"N": 2, "d_g": 0.05, "d_h": 0.1}),    # two slits that overlap
])
def test_modified_designs_match_reference(paper_robot, seg_index, which, kw):
    waive = ("theta_s", "d_s", "d_g", "d_h", "n", "l_s")
    with np.errstate(divide="ignore"):
        assert _compare(_closing(paper_robot, seg_index, which, table1_waivers=waive, **kw), which) is not None


@pytest.mark.parametrize("kw, buildable", [
    ({"d_h": 0.49, "table1_waivers": ("theta_s", "d_h")}, True),   # neighbours overlap: webs 0
    ({"N": 1}, True),                                            # one slit: no web
    ({"l_s": 0.1, "table1_waivers": ("theta_s", "l_s")}, False),  # cannot be built: both raise
])
def test_edge_designs_match_reference(paper_robot, kw, buildable):
    m = _compare(_with_slits(paper_robot, 0, "outer", **kw), "outer")
    assert (m is not None) == buildable


def test_overlapping_slits_measured_as_touching(paper_robot):
    seg = _with_slits(paper_robot, 0, "outer", d_h=0.49, table1_waivers=("theta_s", "d_h"))
    m = _compare(seg, "outer")
    assert m["touching_pairs"] == seg.outer.slits.N - 1 and m["web"] == 0.0


def test_measurement_is_shared_across_kerfs_and_copied(paper_robot):
    _clear_caches()
    seg = paper_robot.segments[1]
    a = measure_tube(seg, "inner")
    a["invalid_slits"].append(99)
    b = measure_tube(seg, "inner")
    assert b["invalid_slits"] == [] and fab_checks._measure_tube.cache_info().hits >= 1
    _c0, m0 = tube_fabrication_checks(seg, "inner", 0.02)
    hits = fab_checks._measure_tube.cache_info().hits
    _c1, m1 = tube_fabrication_checks(seg, "inner", 0.02, kerf=0.03, mode="outline")
    assert m0 == m1 and fab_checks._measure_tube.cache_info().hits == hits + 1


def test_six_times_the_slits_checks_pass():
    """The 1,608 slits of the 6× design all pass (their speed is measured in benchmarks/, not here)."""
    robot = _six_times()
    _clear_caches()
    checks = fabrication_checks(robot)
    assert all(c.level == "info" for c in checks), [c.message for c in checks if c.level != "info"]
