"""Bench-verification protocol (docs/model.md §7): the D_p sweep, measured-vs-model errors, the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from catr_fab.cli import main
from catr_fab.errors import InputError
from catr_fab.io.csvio import read_columns, write_rows
from catr_fab.kinematics.fk import RobotModel, forward
from catr_fab.physics.slit import segment_locks
from catr_fab.validation.bench import (LOCKED_COLUMN, SWEEP_COLUMNS, compare, expected_rows, expected_sweep, sweep,
                                       sweep_values)


@pytest.fixture(scope="module")
def model(paper_robot):
    return RobotModel.from_design(paper_robot)


def _measured_from_expected(model):
    header, rows = expected_rows(model)
    arr = np.array([[float(v) for v in r] for r in rows])
    return {h: arr[:, k] for k, h in enumerate(header)}


def test_sweep_values_are_the_decimal_steps():
    v = sweep_values()
    assert v.size == 81  # 0→2 (21), 2→-2 (40 more), -2→0 (20 more)
    assert v[0] == 0.0 and v[20] == 2.0 and v[60] == -2.0 and v[-1] == 0.0
    for x in v:
        assert x == float(f"{x:.1f}")  # exactly the double of the one-decimal value
    np.testing.assert_allclose(np.abs(np.diff(v)), 0.1, atol=1e-15)


def test_sweep_bad_step():
    with pytest.raises(InputError, match="whole number"):
        sweep_values(2.0, 0.3)


def test_proximal_sweep_equals_robot_fk_of_the_proximal_segment(model):
    """Segment frame = base frame for the proximal sweep: compare with FK of segment 0 alone."""
    A, D, tips = expected_sweep(model, 0)
    prox = RobotModel(model.segments[:1])
    np.testing.assert_allclose(tips, forward(prox, A[:, :3]).positions, atol=1e-12)
    # Eq. 5 closed form at the peak push D_p = 2: θ = 2/(d_o+d_i), L_b = L - 2 d_i/(d_o+d_i)
    s = model.segments[0]
    th = 2.0 / (s.d_o + s.d_i)
    Lb = s.L - 2.0 * s.d_i / (s.d_o + s.d_i)
    np.testing.assert_allclose(tips[20], [Lb / th * (1 - math.cos(th)), 0.0, Lb / th * math.sin(th)], atol=1e-12)


@pytest.mark.parametrize("peak", [2.0, 2.5])
def test_sweep_is_flat_past_the_pull_lock(paper_robot, model, peak):
    """docs/model.md §3.4: past the proximal pull lock (-1.902 mm) the expected tip stays at the
    locked pose; those rows, and only those, are flagged locked."""
    lock = segment_locks(paper_robot.segments[0]).pull
    sw = sweep(model, 0, peak=peak)
    past = sw.Dp <= lock.Dp
    assert past.sum() == (1 if peak == 2.0 else 2 * 5 + 1)  # -2.0; or -2.0 … -2.5 and back
    np.testing.assert_array_equal(sw.tips[past], np.broadcast_to(sw.tips[past][0], sw.tips[past].shape))
    np.testing.assert_array_equal(sw.locked, sw.Dp < lock.Dp)
    # the locked tip: Eq. 5 at D_p = Dp_pull, θ = θ_pull toward the inner spine (-x)
    s = model.segments[0]
    th = lock.theta
    L_b = s.L - abs(lock.Dp) + th * s.d_i
    np.testing.assert_allclose(sw.tips[past][0], L_b / th * np.array([-(1 - math.cos(th)), 0.0, math.sin(th)]),
                               atol=1e-12)
    # inside the locks the tips still move with D_p
    inside = ~past
    assert np.unique(sw.tips[inside], axis=0).shape[0] == np.unique(sw.Dp[inside]).size
    # the distal segment's pull lock (-2.034 mm) lies beyond the ±2 mm sweep
    assert not sweep(model, 1).locked.any()


def test_expected_rows_carry_the_locked_column(model):
    header, rows = expected_rows(model)
    assert header == list(SWEEP_COLUMNS) + list(model.columns) + [LOCKED_COLUMN]
    flags = [r[-1] for r in rows]
    assert set(flags) <= {"0", "1"}
    D = np.array([r[1] for r in rows])
    seg = np.array([r[0] for r in rows])
    assert [f == "1" for f in flags] == list((seg == "0") & (D < model.segments[0].Dp_pull))


def test_distal_sweep_is_robot_fk_shifted_by_the_proximal_length(model):
    A, D, tips = expected_sweep(model, 1)
    assert np.all(A[:, 1] == 0.0) and np.all(A[:, 3] == 0.0)  # straight proximal, q_d = 0
    full = forward(model, A).positions
    np.testing.assert_allclose(full - [0.0, 0.0, model.segments[0].L], tips, atol=1e-12)


def test_compare_zero_and_known_offset(model):
    meas = _measured_from_expected(model)
    res = compare(model, meas)
    assert [s["name"] for s in res["segments"]] == ["proximal", "distal"]
    for s in res["segments"]:
        assert s["mean_error"] == 0.0 and s["max_error"] == 0.0 and s["rows"] == 81
    assert [s["locked_rows"] for s in res["segments"]] == [1, 0]  # proximal D_p = -2.0 < -1.902
    meas["x"] = meas["x"] + 3.0 * (meas["segment"] == 1)  # 3 mm offset on the distal tip only
    res = compare(model, meas)
    d = res["segments"][1]
    assert d["mean_error"] == pytest.approx(3.0, abs=1e-12)
    assert d["max_error"] == pytest.approx(3.0, abs=1e-12)
    assert d["error_percent_of_length"] == pytest.approx(10.0, abs=1e-9)  # 3 / 30 mm
    assert res["segments"][0]["mean_error"] == 0.0


def test_compare_one_segment_only(model):
    meas = _measured_from_expected(model)
    keep = meas["segment"] == 0
    res = compare(model, {k: v[keep] for k, v in meas.items()})
    assert len(res["segments"]) == 1


def test_compare_misaligned_and_malformed(model):
    meas = _measured_from_expected(model)
    short = {k: np.delete(v, 5) for k, v in meas.items()}
    with pytest.raises(InputError, match="80 measured rows, the sweep has 81"):
        compare(model, short)
    swapped = {k: v.copy() for k, v in meas.items()}
    swapped["Dp"][[3, 4]] = swapped["Dp"][[4, 3]]
    with pytest.raises(InputError, match="sweep step 3 .*misaligned"):
        compare(model, swapped)
    badseg = {k: v.copy() for k, v in meas.items()}
    badseg["segment"][0] = 2.0
    with pytest.raises(InputError, match="segment = 2 is not a segment index"):
        compare(model, badseg)
    wrong_input = {k: v.copy() for k, v in meas.items()}
    wrong_input["thetaM_p"][7] = 0.5
    with pytest.raises(InputError, match="thetaM_p = 0.5"):
        compare(model, wrong_input)


def test_cli_verify_round_trip(tmp_path, capsys):
    exp = tmp_path / "expected.csv"
    assert main(["verify", "--write-expected", str(exp)]) == 0
    cols = read_columns(exp, SWEEP_COLUMNS + (LOCKED_COLUMN,), ("q_p", "Dp_p", "thetaM_p", "q_d", "Dp_d", "thetaM_d"))
    assert cols["segment"].size == 162 and cols[LOCKED_COLUMN].sum() == 1
    # the expected file itself is a valid measured file (its locked column accepted): zero error
    capsys.readouterr()
    assert main(["verify", "--measured", str(exp), "--json"]) == 0
    assert all(s["max_error"] == 0.0 for s in json.loads(capsys.readouterr().out)["segments"])
    capsys.readouterr()
    # a "measured" file: the expected positions + 1 mm in z, without the actuation columns
    rows = [[s, d, x, y, z + 1.0] for s, d, x, y, z in zip(*(cols[c] for c in SWEEP_COLUMNS))]
    meas = tmp_path / "measured.csv"
    meas.write_text(write_rows(list(SWEEP_COLUMNS), rows), "utf-8")
    assert main(["verify", "--measured", str(meas), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for s in out["segments"]:
        assert set(s) >= {"name", "mean_error", "max_error", "error_percent_of_length"}
        assert s["mean_error"] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("text, message", [
    ("segment,Dp,x,y\n0,0,0,0\n", "lacks column"),
    ("segment,Dp,x,y,z\n0,zero,0,0,30\n", "not a number"),
    ("segment,Dp,x,y,z\n0,0,0,0,30\n0,0.2,0,0,30\n", "2 measured rows"),
])
def test_cli_verify_bad_csv_exit_2(tmp_path, capsys, text, message):
    p = tmp_path / "m.csv"
    p.write_text(text, "utf-8")
    assert main(["verify", "--measured", str(p)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_cli_ik_json_keys_and_unreachable(tmp_path, capsys):
    t = tmp_path / "t.csv"
    t.write_text("x,y,z\n25,-15,40\n25,-9,40\n0,0,500\n", "utf-8")
    assert main(["ik", "--targets", str(t), "--path", "--json", "--limit", "lock"]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert out["method"] == "fast"
    sols = out["solutions"]
    assert len(sols) == 3
    for s in sols:
        assert set(s) >= {"q_p", "Dp_p", "thetaM_p", "q_d", "Dp_d", "thetaM_d",
                          "position_error", "direction_error", "seconds"}
        assert s["seconds"] > 0
    assert sols[0]["position_error"] < 1e-3 and sols[0]["reachable"]
    assert not sols[2]["reachable"] and "not reachable" in cap.err


def test_cli_ik_bad_targets(tmp_path, capsys):
    t = tmp_path / "t.csv"
    t.write_text("x,y,z,nx,ny,nz\n25,-15,40,0,0,3\n", "utf-8")
    assert main(["ik", "--targets", str(t)]) == 2
    assert "unit vector" in capsys.readouterr().err


def test_build_stage_writes_sweeps_and_results(tmp_path, paper_robot, model):
    from catr_fab.pipeline import BuildContext, stage_verification
    from catr_fab.pipeline.verification_file import stage_verification_file

    ctx = BuildContext(robot=paper_robot, out=tmp_path)
    files = stage_verification(ctx)
    files += stage_verification_file(BuildContext(robot=paper_robot, out=tmp_path, results=dict(ctx.results)))
    names = sorted(f.name for f in files)
    assert names == ["sweep-distal.csv", "sweep-proximal.csv", "verification.json"]
    for j, seg in enumerate(model.segments):
        cols = read_columns(tmp_path / f"sweep-{seg.name}.csv", SWEEP_COLUMNS + (LOCKED_COLUMN,),
                            tuple(model.columns))
        res = compare(model, cols)  # the expected file is a valid measured file: zero error
        assert res["segments"][0]["name"] == seg.name and res["segments"][0]["max_error"] == 0.0
    ws = ctx.results["workspace"]
    assert 300 < ws["voxel_cm3"] < ws["bounding_cylinder_cm3"]
    assert ws["bound"].startswith("D_p within the stroke and the segment locks")
    assert ws["angle_limited"]["angles_deg"] == pytest.approx([170.0, 160.0])
    assert ws["angle_limited"]["voxel_cm3"] > ws["voxel_cm3"]  # the paper's angles reach further back
    t4 = ctx.results["statics"]["table_iv"]
    assert len(t4) == 9 and all(abs(r["predicted"] - r["measured"]) < 1.5 for r in t4)
    # deterministic bytes
    first = (tmp_path / "verification.json").read_bytes()
    out2 = tmp_path / "again"
    out2.mkdir()
    again = BuildContext(robot=paper_robot, out=out2)
    stage_verification(again)
    stage_verification_file(BuildContext(robot=paper_robot, out=out2, results=dict(again.results)))
    assert (out2 / "verification.json").read_bytes() == first


def test_cli_ik_ga_method(tmp_path, capsys):
    t = tmp_path / "t.csv"
    t.write_text("x,y,z,nx,ny,nz\n20,0,45,0.6,0,0.8\n", "utf-8")
    assert main(["ik", "--targets", str(t), "--method", "ga", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "ga" and len(out["solutions"]) == 1
    assert out["solutions"][0]["direction_error"] is not None
