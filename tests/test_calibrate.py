"""Calibration from bench data (docs/calibration.md): parameters recovered from a perturbed model
within their stated uncertainty, the overlay round trip, what ``--calibration`` does to ``fk``
and ``verify``, a bad overlay, and Table IV fitted on 20 g and predicted at 30 and 40 g."""

from __future__ import annotations

import numpy as np
import pytest

from catr_fab import cli
from catr_fab.io.calibration_toml import dumps_calibration, load_calibration, loads_calibration, write_calibration
from catr_fab.io.csvio import write_rows
from catr_fab.kinematics.fk import RobotModel, forward
from catr_fab.physics.kinetostatics import tip_position
from catr_fab.physics.loading import Adjust
from catr_fab.validation import calibrate as cal
from catr_fab.validation.bench import expected_rows, sweep_values

#: Tracker noise of the synthetic sweep (mm, per coordinate): the paper's EM sensors are
#: sub-millimetre; small enough that the fit is well inside the linear regime.
NOISE = 0.1

#: The perturbed bench: a lever 6 % long, 1.2 mm less bendable length, a tracker turned by ~1°.
SWEEP_TRUTH = {"lever_scale": 1.06, "length_offset": -1.2, "base_tilt_x": 0.02, "base_tilt_y": -0.015}

#: Within this many sigma (a 3-sigma band fails by chance 0.3 % of the time per parameter; the
#: seeds are fixed, so the test is deterministic).
K_SIGMA = 3.0


@pytest.fixture(scope="module")
def model(paper_robot):
    return RobotModel.from_design(paper_robot)


def _truth_tips(seg, D):
    t = SWEEP_TRUTH
    return cal.sweep_tips(seg, D, 0.0, t["lever_scale"], t["length_offset"], (t["base_tilt_x"], t["base_tilt_y"]))


@pytest.fixture(scope="module")
def sweep_fit(model):
    seg = model.segments[0]
    D = sweep_values()
    P = _truth_tips(seg, D) + np.random.default_rng(7).normal(0.0, NOISE, (D.size, 3))
    return cal.fit_sweep(seg, D, P)


def test_sweep_recovers_each_parameter_within_its_sigma(sweep_fit):
    f = sweep_fit
    for name, value, sigma in zip(f.parameters, f.values, f.sigma):
        assert sigma is not None and sigma > 0
        assert abs(value - SWEEP_TRUTH[name]) <= K_SIGMA * sigma, (name, value, sigma)
    # sensible, not huge: each sigma well below the perturbation it measures
    sig = dict(zip(f.parameters, f.sigma))
    assert sig["lever_scale"] < 0.1 * abs(SWEEP_TRUTH["lever_scale"] - 1.0)
    assert sig["length_offset"] < 0.1 * abs(SWEEP_TRUTH["length_offset"])
    assert sig["base_tilt_x"] < 0.1 * abs(SWEEP_TRUTH["base_tilt_x"])
    # the residual is the noise: rms of a 3D distance of N(0, σ²) per coordinate ≈ σ √3
    assert f.rms == pytest.approx(NOISE * np.sqrt(3.0), rel=0.2)
    assert f.heldout_rms >= f.rms * 0.95 and f.heldout_max >= f.heldout_rms
    assert f.dof == f.n - 4 and f.n == 3 * f.rows


def test_too_few_residuals_give_no_sigma(model):
    """Two rows, 6 residuals, 4 parameters: n − p = 2 is said, and one row alone is refused."""
    seg = model.segments[0]
    D = np.array([0.5, 1.5])
    f = cal.fit_sweep(seg, D, _truth_tips(seg, D))
    assert f.dof == 2 and "n - p = 2" in f.note
    with pytest.raises(cal.InputError):
        cal.fit_sweep(seg, D[:1], _truth_tips(seg, D[:1]))


def test_overlay_round_trips(tmp_path, sweep_fit, model):
    seg = cal.SegmentCalibration("proximal", *sweep_fit.values[:2], tuple(sweep_fit.values[2:]), fits=(sweep_fit,))
    c = cal.Calibration((seg,), ("sweep.csv",))
    path = write_calibration(tmp_path / "cal.toml", c)
    back = load_calibration(path)
    assert back == c
    assert dumps_calibration(back) == path.read_text("utf-8")
    assert back.adjust("proximal") == Adjust(sweep_fit.values[0], sweep_fit.values[1])
    assert back.adjust("distal") == Adjust()  # a segment the overlay does not name is unchanged
    assert back.segment("proximal").sigma("inplane_compliance") is None  # not fitted


def test_fk_calibration_is_a_scaled_lever_and_a_longer_segment(tmp_path, model, capsys):
    """Hand-derived: with lever_scale s and length_offset dL the tip is Eq. 5 with θ = D_p / (s d)
    and L_b = L + dL − θ s d_i (pushed; d_o pulled), i.e. the uncalibrated tip of a model with
    d_o, d_i × s and L + dL; the base tilt turns it."""
    s, dL, tilt = 1.1, 0.7, (0.01, -0.02)
    seg = cal.SegmentCalibration("proximal", s, dL, tilt)
    overlay = write_calibration(tmp_path / "cal.toml", cal.Calibration((seg,)))
    rows = np.array([[0.0, 1.0, 0.0, 0.0, 0.0, 0.0], [0.0, -1.5, 0.3, 0.0, 0.0, 0.0]])
    csv = tmp_path / "in.csv"
    csv.write_text(write_rows(list(model.columns), rows.tolist()))
    assert cli.main(["fk", "--inputs", str(csv), "--limit", "lock", "--calibration", str(overlay)]) == 0
    out = capsys.readouterr().out.splitlines()[1:]
    got = np.array([[float(v) for v in line.split(",")[:3]] for line in out])
    p = model.segments[0]
    d = p.d_o + p.d_i
    # segment 2 is straight: the tip is the proximal tip plus the distal length along its axis
    for k, (D, tM) in enumerate(rows[:, 1:3]):
        theta = abs(D) / (s * d)  # Eq. 3 with the scaled lever
        alpha = tM + (0.0 if D > 0 else np.pi)
        L_b = p.L + dL - theta * s * (p.d_i if D > 0 else p.d_o)  # Eq. 4 on the longer length
        P1 = L_b / theta * np.array([(1 - np.cos(theta)) * np.cos(alpha), (1 - np.cos(theta)) * np.sin(alpha),
                                     np.sin(theta)])  # Eq. 5
        np.testing.assert_allclose(tip_position(D, tM, p.d_o * s, p.d_i * s, p.L + dL), P1, atol=1e-12)
        axis = np.array([np.cos(alpha) * np.sin(theta), np.sin(alpha) * np.sin(theta), np.cos(theta)])
        want = cal.tilt_matrix(tilt) @ (P1 + model.segments[1].L * axis)
        np.testing.assert_allclose(got[k], want, atol=2e-6)  # fk prints 6 decimals
    # and forward() on the hand-scaled model gives the untilted tip
    from dataclasses import replace

    hand = RobotModel((replace(p, d_o=p.d_o * s, d_i=p.d_i * s, L=p.L + dL), model.segments[1]))
    np.testing.assert_allclose(cal.tilt_matrix(tilt) @ forward(hand, rows).positions.T, got.T, atol=2e-6)


def test_calibrate_then_verify_shrinks_the_error(tmp_path, model, capsys):
    """``calibrate --sweep`` on a perturbed bench, then ``verify --calibration``: the error drops
    to the noise."""
    header, rows = expected_rows(model, segments=[0])
    rng = np.random.default_rng(11)
    seg = model.segments[0]
    meas = [[r[0], r[1], *(_truth_tips(seg, [r[1]])[0] + rng.normal(0, NOISE, 3)), *r[5:]] for r in rows]
    csv = tmp_path / "sweep.csv"
    csv.write_text(write_rows(header, meas))
    overlay = tmp_path / "cal.toml"
    assert cli.main(["calibrate", "--sweep", str(csv), "-o", str(overlay)]) == 0
    text = capsys.readouterr().out
    assert "lever_scale" in text and "±" in text and "held-out" in text
    assert cli.main(["verify", "--measured", str(csv), "--json"]) == 0
    plain = __import__("json").loads(capsys.readouterr().out)["segments"][0]["rms_error"]
    assert cli.main(["verify", "--measured", str(csv), "--json", "--calibration", str(overlay)]) == 0
    fitted = __import__("json").loads(capsys.readouterr().out)["segments"][0]["rms_error"]
    assert fitted < 1.5 * NOISE * np.sqrt(3.0) < plain


@pytest.mark.parametrize("field, value, words", [
    ("lever_scale", "-1.0", "lever_scale = -1.0: must be a positive factor"),
    ("base_tilt", "[0.9, 0.0]", "base_tilt[0] = 0.9: must be a finite angle within ±0.5 rad"),
    ("lever_scle", "1.0", "lever_scle = 1.0: unknown key"),
])
def test_a_bad_overlay_exits_2_with_one_line(tmp_path, capsys, field, value, words):
    bad = tmp_path / "bad.toml"
    bad.write_text(f"[calibration]\nsources = []\n[calibration.segments.proximal]\n{field} = {value}\n")
    csv = tmp_path / "in.csv"
    csv.write_text("q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n0,1,0,0,0,0\n")
    assert cli.main(["fk", "--inputs", str(csv), "--limit", "lock", "--calibration", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"calibration.segments.proximal.{words}" in err[0] and "Traceback" not in err[0]
    with pytest.raises(cal.InputError):
        loads_calibration(bad.read_text(), str(bad))


@pytest.fixture(scope="module")
def fe(paper_robot):
    from catr_fab.physics.fe.summary import tube_name
    from catr_fab.pipeline.fe_runs import stiffness_records

    seg = paper_robot.segments[0]
    names = [tube_name(seg, w) for w in ("outer", "inner")]
    recs = stiffness_records(paper_robot, tubes=names, solve=True)
    return seg, recs[names[0]], recs[names[1]]


#: The perturbed bench's compliance: 40 % stiffer in plane, 20 % laterally, with the sweep's lever
#: and length (a pure in-plane set of loads sees no lateral factor, and vice versa).
LOAD_TRUTH = Adjust(1.05, -0.8, 0.6, 0.8)


@pytest.mark.slow
def test_loads_recover_the_compliance_factors(fe):
    """About 40 rod load cases: slow."""
    seg, outer, inner = fe
    rows = [(D, F, d) for D in (0.5, 1.0) for F in (0.05, 0.1) for d in ("+x", "-y")]
    dev = cal.predict_loads(seg, outer, inner, rows, LOAD_TRUTH)
    rng = np.random.default_rng(3)
    data = [(D, F, d, m + rng.normal(0.0, 0.02)) for (D, F, d), m in zip(rows, dev)]
    adjust, fits = cal.fit_loads(seg, outer, inner, data, Adjust(LOAD_TRUTH.lever_scale, LOAD_TRUTH.length_offset))
    assert [f.kind for f in fits] == ["loads-inplane", "loads-lateral"]
    for f in fits:
        (name,), (value,), (sigma,) = f.parameters, f.values, f.sigma
        truth = getattr(LOAD_TRUTH, name)
        assert 0 < sigma < 0.05 * truth
        assert abs(value - truth) <= K_SIGMA * sigma, (name, value, sigma)
        assert f.heldout_method == "leave-one-load-level-out" and f.heldout_rms is not None
        assert f.heldout_rms < 0.2  # mm: the noise is 0.02 mm
    assert adjust.lever_scale == LOAD_TRUTH.lever_scale


@pytest.mark.slow
def test_table_iv_fit_on_20_g_beats_every_frictionless_column(fe):
    """Fit on the 20 g rows, predict 30 and 40 g: the held-out rms of the best calibrated set-up
    is below the best frictionless column's rms (both computed here).  Only the vertical set-ups
    are calibrated: the claim is about the minimum, so a subset suffices."""
    from catr_fab.validation.table_iv_calibration import table_iv_calibration

    seg, outer, inner = fe
    out = table_iv_calibration(seg, outer, inner, setups=("vertical-down", "vertical-up"))
    best_plain = out["best_frictionless"]["rms"]
    best = out["best_calibrated"]
    assert best["heldout_rms"] < best_plain
    assert all(r["predicted"] is not None for r in best["rows"])
    assert sorted({r["load_g"] for r in best["rows"] if not r["train"]}) == [30, 40]
    assert 0 < best["value"] < 1  # the bench is stiffer than the frictionless rod


def test_ik_calibration_reaches_what_fk_calibration_gives(tmp_path, model, capsys):
    """ik with an overlay inverts fk with the same overlay: a tip fk gives for one actuation is a
    target ik reaches, and fk of ik's answer is that tip again."""
    import json

    seg = cal.SegmentCalibration("proximal", 1.07, -0.6, (0.015, -0.01))
    overlay = write_calibration(tmp_path / "cal.toml", cal.Calibration((seg,)))
    row = [0.0, 0.9, 0.4, 4.0, -0.7, 1.2]
    csv = tmp_path / "in.csv"
    csv.write_text(write_rows(list(model.columns), [row]))
    assert cli.main(["fk", "--inputs", str(csv), "--limit", "lock", "--calibration", str(overlay)]) == 0
    tip = [float(v) for v in capsys.readouterr().out.splitlines()[1].split(",")[:3]]
    targets = tmp_path / "t.csv"
    targets.write_text("x,y,z\n" + ",".join(repr(v) for v in tip) + "\n", "utf-8")
    assert cli.main(["ik", "--targets", str(targets), "--json", "--limit", "lock",
                     "--calibration", str(overlay)]) == 0
    sol = json.loads(capsys.readouterr().out)["solutions"][0]
    assert sol["reachable"] and sol["position_error"] < 1e-3
    back = tmp_path / "back.csv"
    back.write_text(write_rows(list(model.columns), [[sol[c] for c in model.columns]]))
    assert cli.main(["fk", "--inputs", str(back), "--limit", "lock", "--calibration", str(overlay)]) == 0
    again = [float(v) for v in capsys.readouterr().out.splitlines()[1].split(",")[:3]]
    np.testing.assert_allclose(again, tip, atol=2e-3)
    # without the overlay the same actuation lands elsewhere: the overlay did something
    assert cli.main(["fk", "--inputs", str(back), "--limit", "lock"]) == 0
    plain = [float(v) for v in capsys.readouterr().out.splitlines()[1].split(",")[:3]]
    assert np.linalg.norm(np.subtract(plain, tip)) > 0.1
