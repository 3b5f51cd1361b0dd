"""The FE peak strain in a tolerance sweep (docs/sweep.md §7).

* the central differences recover a known slope and curvature, and the error estimate is the
  neglected second-order term exactly when the strain concentration is quadratic in one deviate;
* a perturbed cut is the sweep's own reading of that deviate (``as_cut``), and the nominal cut is
  the design's own tube;
* the sweep carries ``k`` to every sample: ``fe_strain = k × strain`` in sweep.csv, the
  ``fe-strain`` warning where that exceeds the limit at a reachable lock, sweep.json says which
  strain its warnings used;
* against full FE on 20 samples, solved one by one (slow).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from catr_fab.cli import main
from catr_fab.io.sweep_toml import load_tolerances, loads_tolerances
from catr_fab.sweep import run as sweep_run
from catr_fab.sweep.evaluate import base_of, evaluate, sample_tube
from catr_fab.sweep.fe_factor import (FeFactors, Term, TubeFactor, from_concentrations, perturbations,
                                      perturbed_tube, sample_factors)
from catr_fab.sweep.run import make_plan, run_plan
from catr_fab.sweep.tolerance import PARAMETERS, as_cut, draw

DEFAULTS = load_tolerances(None)


def _quadratic(base, spec, k0=3.0, a=20.0, b=400.0):
    """Concentrations of every cut of ``perturbations`` from ``k = k0 + a δ + b δ²`` in each parameter."""
    return {(key, p, d): k0 + (0.0 if p is None else a * d + b * d * d)
            for key, p, d in perturbations(spec, base)}


def test_perturbations_are_the_nominal_and_plus_minus_one_half_width(paper_robot):
    base = base_of(paper_robot)
    cuts = perturbations(DEFAULTS, base)
    assert cuts[:4] == [(k, None, 0.0) for k in base.tube_keys]
    assert len(cuts) == 4 + 2 * 4 * len(PARAMETERS)
    assert ("distal.inner", "kerf", -0.005) in cuts and ("distal.inner", "kerf", 0.005) in cuts


def test_a_linear_concentration_is_carried_exactly(paper_robot):
    base = base_of(paper_robot)
    a = 20.0
    fe = from_concentrations(DEFAULTS, base, "coarse", _quadratic(base, DEFAULTS, a=a, b=0.0))
    tf = fe.tube("proximal.outer")
    assert tf.k0 == pytest.approx(3.0, rel=1e-12) and tf.k_nominal == 3.0 and tf.scatter == pytest.approx(0.0, abs=1e-12)
    assert [t.param for t in tf.terms] == list(PARAMETERS)
    assert all(t.slope == pytest.approx(a, rel=1e-9) and t.curvature == pytest.approx(0.0, abs=1e-6) for t in tf.terms)
    dev = draw(DEFAULTS, base, 5, 0, 40)
    d = {p: dev[("proximal.outer", p)] for p in PARAMETERS}
    true = 3.0 + a * sum(d.values())
    assert tf.factor(d) == pytest.approx(true, rel=1e-12)
    assert tf.error(d) == pytest.approx(np.zeros(40), abs=1e-9)


def test_the_plane_is_the_least_squares_fit_of_the_solves(paper_robot):
    base = base_of(paper_robot)
    a, b = 20.0, 400.0
    k = _quadratic(base, DEFAULTS, a=a, b=b)
    rng = np.random.default_rng(2)
    k = {cut: v + (0.0 if cut[0] != "distal.outer" else 0.01 * rng.standard_normal()) for cut, v in k.items()}
    fe = from_concentrations(DEFAULTS, base, "coarse", k)
    for key in ("proximal.outer", "distal.outer"):
        cuts = [c for c in perturbations(DEFAULTS, base) if c[0] == key]
        X = np.array([[1.0] + [c[2] if c[1] == p else 0.0 for p in PARAMETERS] for c in cuts])
        y = np.array([k[c] for c in cuts])
        coef, rss, rank, _ = np.linalg.lstsq(X, y, rcond=None)
        tf = fe.tube(key)
        assert rank == 1 + len(PARAMETERS)
        assert tf.k0 == pytest.approx(coef[0], rel=1e-12)
        assert [t.slope for t in tf.terms] == pytest.approx(coef[1:], rel=1e-9)
        assert tf.scatter == pytest.approx(math.sqrt(rss[0] / (len(cuts) - len(coef))), rel=1e-9)
        # the curvature is the second difference about the nominal solve
        for t in tf.terms:
            lo, hi, mid = k[(key, t.param, -t.step)], k[(key, t.param, t.step)], k[(key, None, 0.0)]
            assert t.curvature == pytest.approx((hi - 2 * mid + lo) / t.step ** 2, rel=1e-12)
    # no noise: the curvature is the quadratic's 2 b, and one deviate's estimate covers b δ²
    tf = fe.tube("proximal.outer")
    assert all(t.curvature == pytest.approx(2 * b, rel=1e-6) for t in tf.terms)
    delta = np.array([-0.01, -0.002, 0.0, 0.004, 0.01])
    dev = {p: (delta if p == "wall" else np.zeros_like(delta)) for p in PARAMETERS}
    quad = tf.error(dev) - 3.0 * tf.scatter
    assert quad == pytest.approx(b * delta ** 2, rel=1e-6, abs=1e-15)


def test_a_fixed_tube_keeps_its_nominal_concentration(paper_robot):
    spec = loads_tolerances('[all]\nkerf = { dist = "uniform", width = 0.004 }\n'
                            '[tubes."proximal.inner"]\nkerf = { dist = "fixed", width = 0 }\n')
    base = base_of(paper_robot)
    fe = from_concentrations(spec, base, "coarse", _quadratic(base, spec))
    assert fe.tube("proximal.inner").terms == ()
    assert [t.param for t in fe.tube("distal.outer").terms] == ["kerf"]
    dev = draw(spec, base, 7, 0, 50)
    k, err = sample_factors(fe, base, dev)["proximal.inner"]
    assert np.all(k == 3.0) and np.all(err == 0.0)   # no terms, no scatter


def test_a_perturbed_cut_is_the_sweeps_reading_of_the_deviate(paper_robot):
    seg = paper_robot.segment("proximal")
    nominal = seg.outer
    assert perturbed_tube(paper_robot, DEFAULTS, "proximal.outer", None, 0.0) is nominal
    h = 0.005
    kerf = perturbed_tube(paper_robot, DEFAULTS, "proximal.outer", "kerf", h)
    assert kerf.slits.d_s == pytest.approx(nominal.slits.d_s + h, rel=1e-12)
    assert kerf.slits.d_s + kerf.slits.d_g == pytest.approx(nominal.slits.d_s + nominal.slits.d_g, rel=1e-12)
    assert (kerf.od, kerf.id, kerf.slits.beta) == (nominal.od, nominal.id, nominal.slits.beta)
    od = perturbed_tube(paper_robot, DEFAULTS, "proximal.outer", "od", h)
    assert od.od == pytest.approx(nominal.od + h) and od.od - od.id == pytest.approx(nominal.od - nominal.id)
    # the circumferential features follow the cut arc (2π - β) R_o
    scale = (nominal.od + h) / nominal.od
    assert od.slits.l_s == pytest.approx(nominal.slits.l_s * scale, rel=1e-12)
    # the same numbers as a sample of the sweep with that one deviate
    base = base_of(paper_robot)
    dev = {(k, p): np.zeros(1) for k in base.tube_keys for p in PARAMETERS}
    dev[("proximal.outer", "od")] = np.array([h])
    params, _, _ = as_cut(DEFAULTS, base, dev)
    row = {n: float(v[0]) for n, v in params.items()}
    assert sample_tube(nominal, "proximal.outer", row, True) == od


def _fake_factors(base) -> FeFactors:
    """k₀ = 4 with a kerf slope of −60 per mm on every tube (about the FE's, docs/sweep.md §7)."""
    return FeFactors("coarse", tuple(TubeFactor(k, 4.0, 4.01, 0.002, (Term("kerf", 0.005, -60.0, 800.0),))
                                     for k in base.tube_keys))


def test_the_sweep_carries_k_to_every_sample(paper_robot, tmp_path):
    base = base_of(paper_robot)
    fe = _fake_factors(base)
    plan = make_plan("tolerance", paper_robot, 600, 3, 250, tolerance=DEFAULTS, fe=fe)
    res = run_plan(plan)
    names = res.output_names
    col = {n: res.Y[:, names.index(n)] for n in names}
    kerf = res.X[:, res.input_names.index("proximal.outer.kerf")] - DEFAULTS.kerf_nominal
    k = 4.0 - 60.0 * kerf
    assert col["proximal.outer.fe_factor"] == pytest.approx(k, rel=1e-12)
    assert col["proximal.outer.fe_factor_error"] == pytest.approx(0.006 + 400.0 * kerf ** 2, rel=1e-9)
    for d in ("push", "pull"):
        assert col[f"proximal.outer.fe_strain_{d}"] == pytest.approx(k * col[f"proximal.outer.strain_{d}"], rel=1e-12)
    # the warning: k times the uniform strain at the reachable lock, above the limit
    limit = paper_robot.segment("proximal").outer.material.strain_limit
    reach = np.maximum(col["proximal.theta_push_reachable"], col["proximal.theta_pull_reachable"])
    uniform_at_reach = col["proximal.outer.strain_push"] * reach / col["proximal.theta_push"]
    warned = res.W[:, res.warning_names.index("fe-strain:proximal.outer")]
    assert np.array_equal(warned, k * uniform_at_reach > limit)
    # the analytic columns and pass/fail are those of the sweep without --fe
    plain = run_plan(make_plan("tolerance", paper_robot, 600, 3, 250, tolerance=DEFAULTS))
    assert np.array_equal(plain.passed, res.passed)
    assert np.array_equal(plain.Y, res.Y[:, [names.index(n) for n in plain.output_names]])
    summary = sweep_run.summarise(res)
    assert summary["yield_limit"] is sweep_run.FE_YIELD_LIMIT
    assert summary["fe"]["tubes"]["distal.inner"]["terms"]["kerf"]["slope"] == -60.0
    worst = float(np.max((0.006 + 400.0 * kerf ** 2) / k))
    assert summary["fe"]["max_relative_error_estimate"]["proximal.outer"] == pytest.approx(worst, rel=1e-9)
    assert "fe" not in sweep_run.summarise(plain) and sweep_run.summarise(plain)["yield_limit"] is sweep_run.YIELD_LIMIT


def test_evaluate_without_factors_has_no_fe_columns(paper_robot):
    base = base_of(paper_robot)
    params, _, _ = as_cut(DEFAULTS, base, draw(DEFAULTS, base, 0, 0, 5))
    ev = evaluate(base, params, True)
    assert not any("fe_" in n for n in ev.columns) and not any(n.startswith("fe-strain") for n in ev.warnings)


def test_fe_is_refused_for_a_design_sweep(paper_robot, tmp_path, capsys):
    grid = tmp_path / "grid.toml"
    grid.write_text('method = "grid"\n[parameters]\n"proximal.outer.beta" = { min = 0.5, max = 0.52, steps = 2 }\n')
    rc = main(["sweep", "design", "--grid", str(grid), "--fe", "-o", str(tmp_path / "o"), "-q"])
    err = capsys.readouterr().err
    assert rc == 2 and "--fe: applies to `sweep tolerance`" in err and "Traceback" not in err
    assert not (tmp_path / "o" / "sweep.csv").exists()


# --- against full FE -------------------------------------------------------------------------

#: The distal segment varies by the default tolerances, the proximal is held at its nominal cut,
#: so that 20 samples cost 40 small FE solves at the coarse level.
DISTAL_ONLY = "\n".join(['kerf_nominal = 0.025',
                         '[all]',
                         'od   = { dist = "normal",  width = 0.005 }',
                         'wall = { dist = "normal",  width = 0.005 }',
                         'kerf = { dist = "uniform", width = 0.005 }',
                         'beta = { dist = "normal",  width = 0.01 }',
                         'd_h  = { dist = "normal",  width = 0.003 }',
                         *[f'[tubes."proximal.{w}"]\n' + "\n".join(f'{p} = {{ dist = "fixed", width = 0 }}'
                                                                   for p in PARAMETERS) for w in ("outer", "inner")]])


@pytest.mark.slow
def test_first_order_k_against_full_fe_on_20_samples(paper_robot, tmp_path):
    from catr_fab.physics.fe.summary import strain_concentration
    from catr_fab.pipeline.fe_runs import tolerance_factors, tube_records

    spec = loads_tolerances(DISTAL_ONLY, "<distal only>")
    base = base_of(paper_robot)
    cache = tmp_path / "cache"                       # every solve here, none from the user's cache
    fe = tolerance_factors(paper_robot, spec, "coarse", cache_dir=cache)
    assert all(not fe.tube(f"proximal.{w}").terms for w in ("outer", "inner"))
    m = 20
    dev = draw(spec, base, 11, 0, m)
    params, _, _ = as_cut(spec, base, dev)
    approx = sample_factors(fe, base, dev)
    seg = paper_robot.segment("distal")
    jobs = [(f"{w}#{j}", sample_tube(seg.tube(w), f"distal.{w}", {n: float(v[j]) for n, v in params.items()}, True),
             seg.length) for w in ("outer", "inner") for j in range(m)]
    recs = tube_records(jobs, "coarse", cache_dir=cache)
    for w in ("outer", "inner"):
        full = np.array([strain_concentration(recs[f"{w}#{j}"]) for j in range(m)])
        k, err = approx[f"distal.{w}"]
        rel = np.abs(k - full) / full
        # what the samples span, and what the first order leaves of it (docs/sweep.md §7)
        spread = full.std() / full.mean()
        assert spread > 0.015
        assert np.corrcoef(k, full)[0, 1] > 0.9
        assert rel.max() <= 0.025 and math.sqrt(np.mean(rel ** 2)) <= 0.01
        # the error estimate covers every sample
        assert np.all(np.abs(k - full) <= err), (np.abs(k - full) / err).max()
