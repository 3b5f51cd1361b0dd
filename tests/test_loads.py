"""``catr-fab load``, the build's loads stage and Table IV under every set-up (docs/model.md §3.7, §7.2)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from catr_fab.cli import main
from catr_fab.physics import rod
from catr_fab.physics.loading import section

PROXIMAL = ["proximal-outer", "proximal-inner"]


@pytest.fixture(scope="module")
def coarse_records(paper_robot):
    from catr_fab.pipeline.fe_runs import stiffness_records

    return stiffness_records(paper_robot, "coarse", tubes=PROXIMAL)


@pytest.fixture(scope="module")
def records(paper_robot):
    from catr_fab.pipeline.fe_runs import stiffness_records

    return stiffness_records(paper_robot, "default", tubes=PROXIMAL)


def _load(capsys, *args):
    code = main(["load", "--level", "coarse", "--quiet", *args])
    out = capsys.readouterr()
    return code, out


def test_load_json_answers_with_the_fe_section(capsys, paper_robot, coarse_records):
    code, out = _load(capsys, "--Dp", "0", "--force", "0.001,0,0", "--json")
    assert code == 0, out.err
    data = json.loads(out.out)
    seg = paper_robot.segments[0]
    sec = section(seg, *(coarse_records[n] for n in PROXIMAL))
    # the straight held segment's in-plane compliance is the pair formula of docs/model.md §3.7
    beta = sec.lever**2 / (sec.lever**2 + sec.EI_bend * sec.C)
    C = np.array(data["compliance"])
    assert abs(C[0, 0] / (sec.L**3 / sec.EI_bend * (1 / 3 - beta / 4)) - 1) <= 1e-3
    assert abs(C[1, 1] / (sec.L**3 / (3 * sec.EI_lateral)) - 1) <= 1e-3
    np.testing.assert_allclose(C[:3, :3], C[:3, :3].T, rtol=0, atol=1e-6 * np.abs(C).max())
    assert data["deviation"] == pytest.approx(np.linalg.norm(np.subtract(data["loaded"]["position"],
                                                                         data["free"]["position"])))
    assert data["N_free"] == pytest.approx(0.0, abs=1e-12) and data["N"] < 0  # the held actuator pulls back
    assert set(data["strain"]) == {"outer", "inner"} and set(data["locks"]) == {"push", "pull"}


def test_load_force_held_is_softer_in_plane(capsys, coarse_records):
    devs = {}
    for held in ("position", "force"):
        code, out = _load(capsys, "--Dp", "1", "--force=-0.002,0,0", "--held", held, "--json")
        assert code == 0, out.err
        devs[held] = json.loads(out.out)["deviation"]
    assert devs["force"] > 2.5 * devs["position"]


def test_load_text_names_the_pair_force_and_strain(capsys, coarse_records):
    code, out = _load(capsys, "--Dp", "1.5", "--force", "0,0.01,0", "--gravity=0,-1,0")
    assert code == 0, out.err
    assert "pair force" in out.out and "peak strain" in out.out and "deviation" in out.out


@pytest.mark.parametrize("args, words", [
    (["--Dp", "1", "--force", "1,2"], "--force"),
    (["--Dp", "1", "--force", "1,nan,0"], "--force"),
    (["--Dp", "3.0"], "--Dp"),
    (["--Dp", "1", "--segment", "elbow"], "--segment"),
])
def test_load_refuses_bad_arguments(capsys, args, words):
    code, out = _load(capsys, *args)
    assert code == 2 and words in out.err and len(out.err.strip().splitlines()) == 1
    assert "Traceback" not in out.err


def test_gravity_needs_a_density(tmp_path, capsys, paper_toml_text, coarse_records):
    text = paper_toml_text.replace('material = "SS304"', 'material = "MINE"', 1)
    text += '\n[materials.MINE]\nE = 193000.0\nstrain_limit = 0.004\n'
    path = tmp_path / "d.toml"
    path.write_text(text, "utf-8")
    code = main(["load", str(path), "--level", "coarse", "--quiet", "--Dp", "1", "--gravity=-1,0,0"])
    err = capsys.readouterr().err
    assert code == 2 and "density" in err


def test_transmission_compliance_softens_the_held_segment(paper_robot, coarse_records):
    from dataclasses import replace

    from catr_fab.physics.loading import load_case

    seg = paper_robot.segments[0]
    o, i = (coarse_records[n] for n in PROXIMAL)
    stiff = load_case(seg, o, i, D_p=0.5, force=(-0.002, 0, 0))
    soft = load_case(replace(seg, transmission_compliance=0.5), o, i, D_p=0.5, force=(-0.002, 0, 0))
    free = load_case(seg, o, i, D_p=0.5, force=(-0.002, 0, 0), held="force")
    assert stiff["deviation"] < soft["deviation"] < free["deviation"]


def test_table_iv_setups_are_all_softer_than_the_bench(paper_robot, records):
    # the finding of docs/model.md §7.2: the frictionless rod with the FE section is softer than
    # the paper's segment under every reading of its set-up
    from catr_fab.validation.table_iv_rod import HELD, SETUPS, setups

    cols = setups(paper_robot.segments[0], *(records[n] for n in PROXIMAL))
    assert {(c["setup"], c["held"]) for c in cols} == {(s, h) for s in SETUPS for h in HELD}
    for c in cols:
        rows = [r for r in c["rows"] if r["predicted"] is not None]
        assert len(rows) == 9
        rms = np.sqrt(np.mean([(r["predicted"] - r["measured"]) ** 2 for r in rows]))
        assert c["rms"] == pytest.approx(rms)
        assert c["ratio_range"][0] > 1.0
    best = min(cols, key=lambda c: c["rms"])
    assert best["held"] == "position"


def test_loads_data_sweeps_each_segment_in_its_reach(paper_robot, coarse_records):
    from catr_fab.physics.slit import segment_locks
    from catr_fab.pipeline.loads_files import GRID, loads_data

    tubes = [{"name": n, **coarse_records[n]} for n in PROXIMAL]
    data = loads_data(paper_robot, tubes, table_iv=False)
    assert [s["segment"] for s in data["segments"]] == ["proximal"] and data["table_iv"] is None
    rows = data["segments"][0]["rows"]
    locks = segment_locks(paper_robot.segments[0])
    assert len(rows) == GRID
    assert rows[0]["Dp"] == pytest.approx(locks.pull.Dp_reachable) and rows[-1]["Dp"] == pytest.approx(
        locks.push.Dp_reachable)
    for r in rows:
        # holding the position can only stiffen the tip in the bending plane, never across it
        assert r["position"]["inplane"][0][0] <= r["force"]["inplane"][0][0]
        assert r["position"]["lateral"] == pytest.approx(r["force"]["lateral"], rel=1e-6)


def test_rod_state_continues_from_a_lighter_load(paper_robot, coarse_records):
    sec = section(paper_robot.segments[0], *(coarse_records[n] for n in PROXIMAL))
    light = rod.solve([sec], [rod.Actuation(1.0)], force=(-0.05, 0, 0))
    direct = rod.solve([sec], [rod.Actuation(1.0)], force=(-0.1, 0, 0))
    continued = rod.solve([sec], [rod.Actuation(1.0)], force=(-0.1, 0, 0), start=light)
    np.testing.assert_allclose(continued.tip, direct.tip, atol=1e-8)


def test_loads_are_the_same_on_one_and_two_processes(paper_robot):
    from catr_fab.pipeline import loads_files
    from catr_fab.pipeline.fe_runs import stiffness_records

    recs = stiffness_records(paper_robot, "coarse")
    records = {name: {k: rec[k] for k in loads_files._KEYS} for name, rec in recs.items()}
    one = loads_files._loads_text.uncached(paper_robot, records, False, workers=1)
    two = loads_files._loads_text.uncached(paper_robot, records, False, workers=2)
    assert one == two and len(json.loads(two)["segments"]) == 2


def test_calibrate_table_iv_needs_the_bench_segment(tmp_path, capsys, paper_toml_text):
    path = tmp_path / "d.toml"
    path.write_text(paper_toml_text.replace("length = 30.0", "length = 31.0", 1), "utf-8")
    assert main(["calibrate", str(path), "--table-iv", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "Table IV" in err and len(err.strip().splitlines()) == 1


def test_load_applies_a_calibration_overlay(tmp_path, capsys, paper_robot, coarse_records):
    from catr_fab.physics.loading import Adjust

    overlay = tmp_path / "cal.toml"
    overlay.write_text('[calibration]\nsources = []\nmethod = "by hand"\n\n'
                       '[calibration.segments.proximal]\ninplane_compliance = 0.5\nlever_scale = 1.1\n', "utf-8")
    code, out = _load(capsys, "--Dp", "0", "--force", "0.001,0,0", "--json", "--calibration", str(overlay))
    assert code == 0, out.err
    C = np.array(json.loads(out.out)["compliance"])
    sec = section(paper_robot.segments[0], *(coarse_records[n] for n in PROXIMAL),
                  Adjust(lever_scale=1.1, inplane_compliance=0.5))
    assert sec.EI_bend == pytest.approx(2.0 * section(paper_robot.segments[0],
                                                      *(coarse_records[n] for n in PROXIMAL)).EI_bend)
    beta = sec.lever**2 / (sec.lever**2 + sec.EI_bend * sec.C)
    assert abs(C[0, 0] / (sec.L**3 / sec.EI_bend * (1 / 3 - beta / 4)) - 1) <= 1e-3
