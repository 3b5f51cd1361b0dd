"""Finite-element stiffness of the cut geometry (docs/stiffness.md), checked against what is known exactly.

* the same tube uncut (``--plain``) against ``E·π/4·(R_o⁴ - R_i⁴)``, ``E·A`` and ``G·J``;
* the spine strip alone against ``E·I_bend``, ``E·I_lateral``, ``E·A`` and the neutral offset of
  docs/model.md §2, and its peak strain against ``κ c``;
* three meshes per tube: the two finest within 1 %, an observed order and Richardson's value;
* the number of cells: the periodic cell of one pitch and of two agree, and a stack of cells
  between rigid plates gives the same ``EI`` once its ends are accounted for;
* the cache, the segment summary, the report data and the command.

Everything runs at the coarse level (or coarser), which is what keeps this file to seconds.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest
import scipy.sparse as sp

from catr_fab import cli
from catr_fab.physics import sections
from catr_fab.physics.fe import closed_forms, tube_stiffness
from catr_fab.physics.fe.cell import cell_mesh
from catr_fab.physics.fe.convergence import observed_order, richardson
from catr_fab.physics.fe.elasticity import p2_space
from catr_fab.physics.fe.homogenise import periodic_cell, plate_compliance
from catr_fab.physics.fe.stiffness import level_sizing, poisson
from catr_fab.physics.fe.volume import extrude
from catr_fab.physics.kinetostatics import spine_strain
from catr_fab.physics.slit import segment_locks
from catr_fab.validation.paper import FORCE_GAUGE_RANGE_N

TUBES = ("proximal-outer", "proximal-inner", "distal-outer", "distal-inner")


def _tube(robot, name):
    seg_name, which = name.split("-")
    seg = robot.segment(seg_name)
    return seg, seg.tube(which)


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("stiffness-cache")


@pytest.fixture(scope="module")
def coarse(paper_robot, cache_dir):
    """The coarse ``stiffness`` result of the paper design on the ladder of three meshes, and its
    solve time (cached in ``cache_dir``)."""
    from catr_fab.pipeline.fe_runs import stiffness_result

    t0 = time.perf_counter()
    result = stiffness_result(paper_robot, "coarse", cache_dir=cache_dir, meshes=3)
    return result, time.perf_counter() - t0


# ------------------------------------------------------------------------- exact checks


@pytest.mark.parametrize("name", TUBES)
def test_plain_tube_matches_the_annulus(paper_robot, name):
    """Uncut: bending, axial and torsional stiffness of the annulus (curved P2 elements make the
    cylinder exact to O(h³); measured 1e-5 or better, the bound is the issue's 1 %)."""
    seg, tube = _tube(paper_robot, name)
    rec = tube_stiffness(tube, seg.length, "coarse", name=name, kind="plain")
    E = tube.material.E
    nu, _ = poisson(tube.material)
    EI = E * float(sections.annulus_moment(tube.R_o, tube.R_i))
    EA = E * float(sections.annulus_area(tube.R_o, tube.R_i))
    GJ = E / (2.0 * (1.0 + nu)) * 2.0 * float(sections.annulus_moment(tube.R_o, tube.R_i))
    for key, exact in (("EI_bend", EI), ("EI_lateral", EI), ("EA", EA), ("GJ", GJ)):
        assert rec[key] == pytest.approx(exact, rel=0.01), key
        assert rec[key] != exact, f"{key}: the FE value should differ from the closed form (it was measured)"
    assert rec["neutral_axis"] == pytest.approx(0.0, abs=1e-6 * tube.R_o)


def test_plain_cli_json(capsys, cache_dir):
    rc = cli.main(["stiffness", "--plain", "--level", "coarse", "--tube", "distal-inner", "--json",
                   "--cache", str(cache_dir)])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["plain"] is True
    (t,) = out["tubes"]
    assert t["name"] == "distal-inner"
    for key in ("EI_bend", "EA", "GJ"):
        assert abs(t["relative_error"][key]) < 0.01


@pytest.mark.parametrize("name", ("proximal-outer", "distal-inner"))
def test_spine_strip_matches_the_section_integrals(paper_robot, name):
    """The spine sector alone is a prismatic beam: Saint-Venant bending gives exactly E·I_bend about
    its centroid (Eq. 2) and a peak strain κ·c; 2 % is the issue's bound (measured ≤ 0.2 %)."""
    seg, tube = _tube(paper_robot, name)
    rec = tube_stiffness(tube, seg.length, "coarse", name=name, kind="strip")
    E, beta = tube.material.E, tube.slits.beta
    cf = closed_forms(tube)
    assert rec["EI_bend"] == pytest.approx(E * float(sections.bend_moment(tube.R_o, tube.R_i, beta)), rel=0.02)
    assert rec["EI_lateral"] == pytest.approx(E * float(sections.lateral_moment(tube.R_o, tube.R_i, beta)), rel=0.02)
    assert rec["EA"] == pytest.approx(E * float(sections.spine_area(tube.R_o, tube.R_i, beta)), rel=0.02)
    assert rec["neutral_axis"] == pytest.approx(float(sections.neutral_offset(tube.R_o, tube.R_i, beta)), rel=0.01)
    assert rec["strain_per_curvature"] == pytest.approx(cf["fibre_distance"], rel=0.02)


def test_assembly_is_scikit_fem_linear_elasticity(paper_robot):
    """The batched element contraction builds exactly ``skfem.asm(linear_elasticity)`` (curved P2)."""
    from skfem import Basis, ElementTetP2, ElementVector, asm
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    from catr_fab.physics.fe.elasticity import stiffness_matrix

    seg, tube = _tube(paper_robot, "distal-inner")
    space = p2_space(extrude(cell_mesh(tube, seg.length, level_sizing(tube, 6.0), "cut"), tube.R_o, tube.R_i, 1))
    K = stiffness_matrix(space, 193_000.0, 0.29)
    ref = asm(linear_elasticity(*lame_parameters(193_000.0, 0.29)),
              Basis(space.mesh, ElementVector(ElementTetP2()), intorder=3))
    assert abs(K - ref).max() <= 1e-9 * abs(ref).max()


def test_the_solver_refuses_what_is_not_positive_definite():
    """The solves are Cholesky factorisations (docs/stiffness.md §3): a rigid motion left free (a
    singular stiffness) or an indefinite matrix is refused, and a positive definite one is solved."""
    from catr_fab.errors import CatrFabError
    from catr_fab.physics.fe.homogenise import _solve, factorise

    n = 40
    spd = sp.diags([-np.ones(n - 1), 2.0 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc")
    free = spd.tolil()
    free[0, 0] = free[n - 1, n - 1] = 1.0          # both ends free: the constant is a null vector
    B = np.ones((n, 2))
    assert np.abs(spd @ _solve(spd, B) - B).max() < 1e-12
    for bad in (free.tocsc(), -spd):
        with pytest.raises(CatrFabError, match="not positive definite"):
            factorise(bad)


# -------------------------------------------------------------------------- convergence


def test_observed_order_of_a_known_sequence():
    """f = 1 + h² on sizes 1, 1.5, 3 (unequal ratios): order 2, limit 1 (Celik's iteration)."""
    h = (1.0, 1.5, 3.0)
    f = tuple(1.0 + x * x for x in h)
    assert observed_order(h, f) == pytest.approx(2.0, rel=1e-9)
    p, ext = richardson(h, f)
    assert ext == pytest.approx(1.0, rel=1e-9)
    assert observed_order(h, (1.0, 1.1, 1.05)) is None          # oscillating: no order
    p, ext = richardson(h, tuple(1.0 + x ** 0.3 for x in h))     # far from asymptotic: order, no value
    assert p == pytest.approx(0.3, rel=1e-6) and ext is None


@pytest.mark.parametrize("name", TUBES)
def test_three_meshes_converge(coarse, name):
    """Every tube: three meshes, finer ones with more elements, the two finest within 1 %."""
    result, _ = coarse
    t = next(t for t in result["tubes"] if t["name"] == name)
    lv = t["levels"]
    assert len(lv) == 3
    assert lv[0]["elements"] < lv[1]["elements"] < lv[2]["elements"]
    for key in ("EI_bend", "EI_lateral"):
        assert abs(lv[2][key] - lv[1][key]) / lv[2][key] <= 0.01, key
    if t["extrapolated"]["EI_bend"] is not None:
        assert t["observed_order"] > 0
        # Richardson's value lies beyond the finest, on the side the meshes move to
        step = lv[2]["EI_bend"] - lv[1]["EI_bend"]
        assert (t["extrapolated"]["EI_bend"] - lv[2]["EI_bend"]) * step >= 0
    # the cut tube is far softer than uncut and stiffer than its bare spine
    cf = t["closed_forms"]
    assert cf["E_I_bend"] < t["EI_bend"] < cf["E_I_annulus"]
    assert t["peak"]["feature"] == "spine root"


def test_independent_of_the_number_of_cells(paper_robot):
    """Two periodic cells give one cell's EI; cells between welded rigid plates give it too once
    the plates' constant end compliance is taken out: (c(n+1) - c(n)) / p = 1/EI.

    Measured on this mesh: periodic 1 vs 2 cells 8e-5; slope from 2→3 cells 0.07 % off, the end
    compliance c(n) - n p/EI the same for 2 and 3 cells to 0.5 %.
    """
    seg, tube = _tube(paper_robot, "proximal-outer")
    E = tube.material.E
    nu, _ = poisson(tube.material)
    cell = cell_mesh(tube, seg.length, level_sizing(tube, 3.0), "cut")
    p = cell.pitch
    EI_1 = periodic_cell(p2_space(extrude(cell, tube.R_o, tube.R_i, 1)), E, nu).stiffness()["EI_bend"]
    EI_2 = periodic_cell(p2_space(extrude(cell, tube.R_o, tube.R_i, 1, cells=2)), E, nu).stiffness()["EI_bend"]
    assert EI_2 == pytest.approx(EI_1, rel=1e-3)
    c = {n: plate_compliance(p2_space(extrude(cell, tube.R_o, tube.R_i, 1, cells=n)), E, nu) for n in (2, 3)}
    assert p / (c[3] - c[2]) == pytest.approx(EI_1, rel=0.005)
    end = {n: c[n] - n * p / EI_1 for n in c}
    assert end[3] == pytest.approx(end[2], rel=0.02)
    # the rigid plates stiffen: the ends' compliance is negative, and two cells alone read ≥ 5 % stiff
    assert end[2] < 0 and 2 * p / c[2] > 1.05 * EI_1


# ---------------------------------------------------------------------- results, cache


def test_result_keys_and_segments(coarse, paper_robot):
    """docs/model.md §8 keys; segment EI = EI_o + EI_i; strain and force at each lock from closed forms."""
    result, _ = coarse
    assert set(result) >= {"method", "tubes", "segments"}
    for t in result["tubes"]:
        assert set(t) >= {"name", "EI_bend", "EI_lateral", "EA", "GJ", "strain_per_curvature", "levels",
                          "observed_order", "extrapolated"}
        assert set(t["extrapolated"]) >= {"EI_bend", "EI_lateral"}
        assert all(set(lv) >= {"elements", "EI_bend", "EI_lateral"} for lv in t["levels"])
    tubes = {t["name"]: t for t in result["tubes"]}
    for s in result["segments"]:
        seg = paper_robot.segment(s["name"])
        o, i = tubes[f"{seg.name}-outer"], tubes[f"{seg.name}-inner"]
        assert s["EI_bend"] == pytest.approx(o["EI_bend"] + i["EI_bend"], rel=1e-12)
        assert s["EI_lateral"] == pytest.approx(o["EI_lateral"] + i["EI_lateral"], rel=1e-12)
        locks = segment_locks(seg)
        for direction in ("push", "pull"):
            theta = getattr(locks, direction).theta
            fe = max(o["strain_per_curvature"], i["strain_per_curvature"]) * theta / seg.length
            assert s["strain_at_lock"][direction] == pytest.approx(fe, rel=1e-12)
            uniform = s["locks"][direction]["at_lock"]["outer"]["uniform"]
            assert uniform == pytest.approx(spine_strain(seg.outer, theta, seg.length), rel=1e-12)
            # F_A = EI θ / (L_b (d_o + d_i)) (docs/model.md §3.6)
            from catr_fab.physics.statics import SegmentStatics

            st = SegmentStatics.from_segment(seg, "bend")
            L_b = st.backbone_length(getattr(locks, direction).Dp)
            assert s["force_at_lock"][direction] == pytest.approx(s["EI_bend"] * theta / (L_b * st.lever), rel=1e-12)


def test_cache_skips_the_solve(coarse, paper_robot, cache_dir):
    """A second request of an unchanged design reads the cache: same numbers, no solve."""
    from catr_fab.pipeline.fe_runs import stiffness_result

    first, seconds = coarse
    t0 = time.perf_counter()
    again = stiffness_result(paper_robot, "coarse", cache_dir=cache_dir)
    warm = time.perf_counter() - t0
    assert all(again["cached"].values())
    assert warm < 1.0 and warm < seconds / 5
    assert [t["EI_bend"] for t in again["tubes"]] == [t["EI_bend"] for t in first["tubes"]]


def test_cache_key_is_per_tube_and_follows_the_cell(paper_robot):
    """The key changes with what the cell depends on, and with nothing else."""
    from dataclasses import replace

    from catr_fab.io.stiffness_cache import tube_key

    seg = paper_robot.segments[0]
    t = seg.outer
    k = tube_key(t, seg.length, "coarse")
    assert k == tube_key(replace(t, base_length=t.base_length + 5.0), seg.length, "coarse")
    assert k != tube_key(replace(t, slits=replace(t.slits, d_s=t.slits.d_s * 1.01)), seg.length, "coarse")
    assert k != tube_key(t, seg.length, "default")
    assert k != tube_key(t, seg.length, "coarse", kind="plain")
    # Six times the length with six times the slits: the same pitch, the same cell, the same key.
    from catr_fab.fabrication.pattern import slit_centreline, slit_contour

    t6 = replace(t, slits=replace(t.slits, N=6 * t.slits.N))
    assert t6.slits.pitch == t.slits.pitch
    assert tube_key(t6, 6 * seg.length, "coarse") == k
    a, b = slit_contour(t, seg.length, 0), slit_contour(t6, 6 * seg.length, 0)
    assert (a.points == b.points).all() and (a.bulges == b.bulges).all()
    assert (slit_centreline(t, seg.length, 0) == slit_centreline(t6, 6 * seg.length, 0)).all()


def test_report_data(coarse, paper_robot, cache_dir):
    """Report section: strain map SVG, Table IV beside three predictions with their rms, forces vs the gauge."""
    from catr_fab.pipeline.fe_runs import stiffness_report
    from catr_fab.validation.table_iv import TABLE_IV, TABLE_IV_EI_FIT, table_iv_fast

    rep = stiffness_report(paper_robot, "coarse", cache_dir=cache_dir)   # one mesh: read from the cached ladders
    assert rep["strain_map"]["svg"].startswith("<svg")
    assert rep["convergence"] == [] and all(t["meshes"] == 1 and len(t["levels"]) == 1 for t in rep["tubes"])
    ladder = stiffness_report(paper_robot, "coarse", cache_dir=cache_dir, meshes=3)
    assert [len(c["levels"]) for c in ladder["convergence"]] == [3] * 4
    for one, three in zip(rep["tubes"], ladder["tubes"]):
        assert one["levels"] == three["levels"][-1:] and one["EI_bend"] == three["EI_bend"]
    tiv = rep["table_iv"]
    assert [r["measured"] for r in tiv["rows"]] == [m for loads in TABLE_IV.values() for m in loads.values()]
    labels = [c["label"] for c in tiv["columns"]]
    assert len(labels) == 3 and labels[0].startswith("FE")
    fitted = tiv["columns"][2]
    pred = np.array([r["predicted"] for r in table_iv_fast(paper_robot.segments[0], TABLE_IV_EI_FIT)])
    meas = np.array([r["measured"] for r in tiv["rows"]])
    assert fitted["rms"] == pytest.approx(float(np.sqrt(np.mean((pred - meas) ** 2))), rel=1e-12)
    fe = tiv["columns"][0]
    assert fe["EI"] == pytest.approx(rep["segments"][0]["EI_bend"], rel=1e-12)
    for f in rep["forces"]:
        assert f["gauge"] == FORCE_GAUGE_RANGE_N
        assert f["within_gauge"] == (abs(f["force"]) <= FORCE_GAUGE_RANGE_N)
    rows = rep["strain_checks"]
    assert len(rows) == 2 * 2 * len(paper_robot.segments)
    # Six times as long with six times the slits: the same cells (read from the cache), but no
    # bench to compare with, so no Table IV (its loads fold the 180 mm segment: no equilibrium).
    from dataclasses import replace

    from catr_fab.pipeline.bench import is_bench_segment

    long = replace(paper_robot, segments=tuple(
        replace(seg, length=6 * seg.length, outer=replace(seg.outer, slits=replace(seg.outer.slits, N=6 * seg.outer.slits.N)),
                inner=replace(seg.inner, slits=replace(seg.inner.slits, N=6 * seg.inner.slits.N)))
        for seg in paper_robot.segments))
    assert is_bench_segment(paper_robot.segments[0]) and not is_bench_segment(long.segments[0])
    rep6 = stiffness_report(long, "coarse", cache_dir=cache_dir)
    assert rep6["table_iv"] is None
    assert [t["EI_bend"] for t in rep6["tubes"]] == [t["EI_bend"] for t in rep["tubes"]]
    for r in rows:
        # the cut geometry concentrates strain: the FE peak exceeds the uniform-curvature bound
        assert r["fe"] > r["uniform"] > 0
        assert r["theta_at_limit"] == pytest.approx(r["limit"] / r["fe"] * r["theta"], rel=1e-12)


def test_cli_json_and_bad_tube(capsys, cache_dir, coarse):
    rc = cli.main(["stiffness", "--tube", "proximal-outer", "--level", "coarse", "--json", "--cache", str(cache_dir)])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert [t["name"] for t in out["tubes"]] == ["proximal-outer"] and out["segments"] == []
    assert out["cached"] == {"proximal-outer": True}
    rc = cli.main(["stiffness", "--tube", "proximal-middle", "--level", "coarse", "--cache", str(cache_dir)])
    assert rc == 2
    err = capsys.readouterr().err
    assert "proximal-middle" in err and len(err.strip().splitlines()) == 1


def test_cli_writes_stiffness_json(tmp_path, capsys, cache_dir, coarse):
    rc = cli.main(["stiffness", "--level", "coarse", "-o", str(tmp_path), "--cache", str(cache_dir), "--quiet"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "proximal: EI_bend" in text
    data = json.loads((tmp_path / "stiffness.json").read_text("utf-8"))
    assert len(data["tubes"]) == 4 and len(data["segments"]) == 2
    assert all(math.isfinite(t["EI_bend"]) for t in data["tubes"])


# -------------------------------------------------------------------------- the elastic stroke


def test_the_elastic_stroke_is_where_the_fe_peak_strain_meets_the_limit(paper_robot):
    """|D_p| = ε L (d_o + d_i) / s for the tube that reaches its limit first (docs/stiffness.md §7):
    at that D_p, Eq. 3's angle over L times s is the limit, and the other tube is below its own."""
    from catr_fab.physics.fe.summary import elastic_stroke
    from catr_fab.physics.kinetostatics import arc, offsets

    seg = paper_robot.segments[0]
    outer = {"strain_per_curvature": 0.315, "peak": {"feature": "spine root"}}
    inner = {"strain_per_curvature": 0.185, "peak": {"feature": "web"}}
    es = elastic_stroke(seg, outer, inner)
    d_o, d_i = offsets(seg)
    eps = seg.outer.material.strain_limit
    assert es["push"]["Dp"] == pytest.approx(eps * seg.length * (d_o + d_i) / 0.315, rel=1e-12)
    assert es["pull"]["Dp"] == -es["push"]["Dp"]
    assert es["push"]["tube"] == "outer" and es["push"]["feature"] == "spine root"
    theta = float(arc(es["push"]["Dp"], 0.0, d_o, d_i, seg.length).theta)
    assert 0.315 * theta / seg.length == pytest.approx(eps, rel=1e-12)
    assert 0.185 * theta / seg.length < seg.inner.material.strain_limit
    # hard-drawn 304 yields long before the paper design's locks (push 4.4 mm, pull −1.9 mm)
    assert not es["push"]["lock_first"] and not es["pull"]["lock_first"]
    assert es["push"]["Dp_lock"] == pytest.approx(4.4, abs=0.01)
    # a tube ten times less strained at the root lets the lock come first
    soft = elastic_stroke(seg, {**outer, "strain_per_curvature": 0.0315}, {**inner, "strain_per_curvature": 0.0185})
    assert soft["pull"]["lock_first"] and soft["pull"]["Dp"] == pytest.approx(10 * es["pull"]["Dp"])


def test_analyse_shows_the_elastic_stroke_from_the_cache_and_solves_only_when_asked(tmp_path, monkeypatch, capsys):
    import json

    monkeypatch.setenv("CATR_FAB_CACHE", str(tmp_path))           # an empty cache: nothing to show, nothing solved
    assert cli.main(["analyse", "--json"]) == 0
    segs = json.loads(capsys.readouterr().out)["segments"]
    assert [s["elastic_stroke"] for s in segs] == [None, None]
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]      # no solve wrote a cache entry
