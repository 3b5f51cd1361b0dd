"""Tolerance and design sweeps (docs/sweep.md): the one model vectorised, on Dask.

* the vectorised pass/fail equals ``Robot`` validation + ``design_checks`` on the same samples
  built as designs, and the outputs equal the scalar model's;
* the lock angles' spread and percentiles agree with a first-order propagation of the
  tolerances (derivatives by central differences of the one model);
* a real ``dask scheduler`` with two ``dask worker`` processes gives the same sweep.csv bytes as
  the local run, and a worker killed mid-sweep loses and duplicates no sample;
* an interrupted sweep leaves no sweep.csv; bad ranges are refused up front (exit 2).
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy import optimize
from scipy import stats as sps

from catr_fab.cli import main
from catr_fab.errors import DesignError, InputError
from catr_fab.io.sweep_toml import load_tolerances, loads_grid, loads_tolerances
from catr_fab.physics import slit
from catr_fab.physics.kinetostatics import offsets, spine_strain
from catr_fab.physics.sections import neutral_offset
from catr_fab.sweep import run as sweep_run
from catr_fab.sweep.design import lhs_unit, points
from catr_fab.sweep.evaluate import base_of, evaluate, sample_robot
from catr_fab.report.sweep_figures import report_section
from catr_fab.sweep.rows import format_values, sci12
from catr_fab.pipeline.sweep_files import write_outputs
from catr_fab.sweep.run import make_plan, run_plan
from catr_fab.sweep.stats import src
from catr_fab.sweep.tolerance import PARAMETERS, as_cut, draw
from catr_fab.validation.design_checks import design_checks

#: The documented default tolerances (docs/sweep.md).
DEFAULTS = load_tolerances(None)

#: Relative agreement of the vectorised outputs with the scalar path: the same functions on the
#: same doubles, so only the order of a few operations differs (a few ulp).
SAME = 1e-12

_GAP = ("radial gap", "must pass through")


def _scalar_rules(robot, row: dict, waive: bool) -> set[str]:
    """Error-level rule ids of one sample built as a design (the scalar path)."""
    try:
        r = sample_robot(robot, row, waive_table1=waive)
    except DesignError as exc:
        rules = set()
        for v in exc.violations:
            rules |= {"radial-gap"} if any(g in v for g in _GAP) else set()
            rules |= {"table1-bound"} if "(Table I)" in v else set()
            assert any(g in v for g in _GAP) or "(Table I)" in v, f"unexpected violation: {v}"
        return rules
    return {c.id for c in design_checks(r) if c.level == "error"}


def _vector_rules(ev, j: int) -> set[str]:
    failed = {k.split(":")[0] for k, v in ev.errors.items() if v[j]}
    validation = failed & {"radial-gap", "table1-bound"}
    return validation or failed  # validation refuses the design before design_checks could run


def _check_equivalence(robot, params: dict, waive: bool) -> dict[str, int]:
    """Vectorised rules == scalar rules, and outputs == scalar model, on every sample; rule counts."""
    ev = evaluate(base_of(robot), params, waive_table1=waive)
    m = len(ev.passed)
    counts: dict[str, int] = {}
    for j in range(m):
        row = {k: float(v[j]) for k, v in params.items()}
        want = _scalar_rules(robot, row, waive)
        got = _vector_rules(ev, j)
        assert got == want, f"sample {j}: vectorised {sorted(got)} vs scalar {sorted(want)}"
        assert bool(ev.passed[j]) == (not want)
        for rule in want:
            counts[rule] = counts.get(rule, 0) + 1
        if want & {"radial-gap", "table1-bound"}:
            continue
        # The outputs against the scalar model on the robot built from the same numbers.
        r = sample_robot(robot, row, waive_table1=True)
        for seg in r.segments:
            locks = slit.segment_locks(seg)
            for d, lock in (("push", locks.push), ("pull", locks.pull)):
                assert ev.columns[f"{seg.name}.theta_{d}"][j] == pytest.approx(lock.theta, rel=SAME)
                assert ev.columns[f"{seg.name}.Dp_{d}"][j] == pytest.approx(lock.Dp, rel=SAME)
                assert ev.columns[f"{seg.name}.theta_{d}_reachable"][j] == pytest.approx(lock.theta_reachable, rel=SAME)
                for which in ("outer", "inner"):
                    eps = spine_strain(seg.tube(which), lock.theta, seg.length)
                    assert ev.columns[f"{seg.name}.{which}.strain_{d}"][j] == pytest.approx(eps, rel=SAME)
            so, si = seg.outer.slits, seg.inner.slits
            cm = float(slit.closure_mismatch(so.N, so.d_s, so.theta_s, si.N, si.d_s))
            assert ev.columns[f"{seg.name}.closure_mismatch"][j] == pytest.approx(cm, rel=SAME, abs=1e-15)
            assert ev.columns[f"{seg.name}.outer.neutral_offset"][j] == pytest.approx(offsets(seg)[0], rel=SAME)
    return counts


def test_vectorised_rules_equal_design_checks_tolerance(paper_robot):
    """200 tolerance samples with widths blown up so that webs, spines and gaps fail.

    Half with the tubes' OD and wall fixed: the paper's nested tubes sit exactly on the 0.05 mm
    radial gap, so a varying OD fails about half of the pairs and hides the other rules.
    """
    wide = """
        [all]
        kerf = { dist = "uniform", width = 0.01 }
        beta = { dist = "uniform", width = 0.45 }
        d_h = { dist = "uniform", width = 0.2 }
    """
    tubes = """
        od = { dist = "normal", width = 0.005 }
        wall = { dist = "normal", width = 0.005 }
    """
    base = base_of(paper_robot)
    counts = {}
    for text, seed in ((wide, 3), (wide + tubes, 4)):
        spec = loads_tolerances(text)
        params, _, _ = as_cut(spec, base, draw(spec, base, seed=seed, chunk=0, m=100))
        for k, v in _check_equivalence(paper_robot, params, waive=True).items():
            counts[k] = counts.get(k, 0) + v
    # Every error rule a tolerance sample can break occurred (the centreline neck cannot: the
    # cut arc scales plateau and flank run alike), and samples passed too.
    assert {"radial-gap", "web", "spine-width"} <= set(counts), counts
    assert sum(counts.values()) < 200


def test_vectorised_rules_equal_design_checks_design(paper_robot):
    """200 Latin-hypercube designs across Table I, necks, webs, spines and gaps."""
    space = loads_grid("""
        method = "lhs"
        [parameters]
        "proximal.outer.od" = { min = 1.68, max = 1.78 }
        "proximal.inner.od" = { min = 1.38, max = 1.45 }
        "proximal.outer.d_s" = { min = 0.02, max = 0.07 }
        "proximal.outer.N" = { min = 50, max = 80 }
        "proximal.outer.d_h" = { min = 0.1, max = 0.55 }
        "proximal.outer.theta_s" = { min = 0.4, max = 1.2 }
        "proximal.outer.l_s" = { min = 0.2, max = 0.7 }
        "proximal.outer.beta" = { min = 0.005, max = 0.3 }
        "distal.inner.n" = { values = [1, 3, 5] }
    """)
    # Table I waived everywhere, so that necks, webs and spines are reached; then the design as
    # published (only theta_s waived), so that unwaived Table I bounds are refused.
    relaxed = sample_robot(paper_robot, {}, waive_table1=True)
    counts = {}
    for robot, seed in ((relaxed, 5), (paper_robot, 6)):
        base = base_of(robot)
        unit = lhs_unit(100, len(space.axes), seed)
        params, _, _ = points(space, base, np.arange(100), unit)
        for k, v in _check_equivalence(robot, params, waive=False).items():
            counts[k] = counts.get(k, 0) + v
    assert {"radial-gap", "table1-bound", "tenon-neck", "web", "spine-width"} <= set(counts), counts


# ------------------------------------------------------------------ first-order propagation

ALL_NORMAL = """
    [all]
    od = { dist = "normal", width = 0.005 }
    wall = { dist = "normal", width = 0.005 }
    kerf = { dist = "normal", width = 0.005 }
    beta = { dist = "normal", width = 0.01 }
    d_h = { dist = "normal", width = 0.003 }
"""


def _linearise(spec, base, funcs):
    """Value at nominal and gradient (per unit deviate) of each ``f(params)``, central differences.

    Step: 1e-3 of each parameter's sigma, where the relative truncation error (∝ h²) is 1e-6 and
    round-off (∝ ulp/h) below 1e-9: both far inside the sampling error tested.
    """
    pairs = [(k, p) for k in base.tube_keys for p in PARAMETERS if spec.tol(k, p).varies]
    m = 1 + 2 * len(pairs)
    dev = {(k, p): np.zeros(m) for k in base.tube_keys for p in PARAMETERS}
    steps = []
    for j, (k, p) in enumerate(pairs):
        h = 1e-3 * spec.tol(k, p).sigma
        dev[(k, p)][1 + 2 * j], dev[(k, p)][2 + 2 * j] = h, -h
        steps.append(h)
    params, _, _ = as_cut(spec, base, dev)
    out = []
    for f in funcs:
        v = f(params)
        grad = np.array([(v[1 + 2 * j] - v[2 + 2 * j]) / (2 * steps[j]) for j in range(len(pairs))])
        out.append((v[0], grad))
    sigmas = np.array([spec.tol(k, p).sigma for k, p in pairs])
    return out, sigmas


def _lever(params, seg):
    return sum(neutral_offset(params[f"{seg}.{w}.od"] / 2, params[f"{seg}.{w}.id"] / 2, params[f"{seg}.{w}.beta"])
               for w in ("outer", "inner"))


def _samples(spec, base, n, seed=11):
    dev = draw(spec, base, seed=seed, chunk=0, m=n)
    params, _, _ = as_cut(spec, base, dev)
    return params, evaluate(base, params, waive_table1=True)


N_PROP = 20_000
#: Sampling error: the standard error of a sample std of n normal values is σ/√(2n) (0.5 % at
#: n = 20 000) and of the p-quantile sqrt(p(1-p)/n)/φ(z_p) σ (0.026 σ at p = 0.01); the tests
#: allow 4 standard errors.  Second-order terms of the model are ~1e-5 σ (the lever varies by
#: 0.3 %), far inside.
K_SE = 4.0


def test_pull_lock_percentiles_follow_first_order_propagation(paper_robot):
    """θ_pull = N_o d_s^o / (d_o + d_i) (outer slit closure): normal with the propagated σ."""
    spec = loads_tolerances(ALL_NORMAL)
    base = base_of(paper_robot)
    _, ev = _samples(spec, base, N_PROP)
    for seg in ("proximal", "distal"):
        name = f"{seg}.theta_pull"
        ((nominal, grad),), sig = _linearise(spec, base, [lambda p, n=name: evaluate(base, p, True).columns[n]])
        sigma = math.sqrt(float(np.sum((grad * sig) ** 2)))
        x = ev.columns[f"{seg}.theta_pull"]
        assert x.std(ddof=1) == pytest.approx(sigma, rel=K_SE / math.sqrt(2 * N_PROP))
        for q in (1, 50, 99):
            z = sps.norm.ppf(q / 100)
            se = math.sqrt(q / 100 * (1 - q / 100) / N_PROP) / sps.norm.pdf(z) * sigma
            assert np.percentile(x, q) == pytest.approx(nominal + z * sigma, abs=K_SE * se), (seg, q)


def test_push_lock_is_the_min_of_two_propagated_normals(paper_robot):
    """θ_push = min(outer tenon lock, inner slit closure), nearly tied by the closure rule.

    Each candidate is normal to first order; their minimum's mean and std are Clark's (1961)
    closed forms, its quantiles solve ``P(U > t, V > t) = 1 - p`` on the bivariate normal.
    """
    spec = loads_tolerances(ALL_NORMAL)
    base = base_of(paper_robot)
    _, ev = _samples(spec, base, N_PROP)
    for seg_b in base.segments:
        s, o, i = seg_b.name, f"{seg_b.name}.outer", f"{seg_b.name}.inner"
        U = lambda p: slit.opening_travel(p[f"{o}.N"], p[f"{o}.d_s"], p[f"{o}.theta_s"]) / _lever(p, s)
        V = lambda p: slit.closing_travel(p[f"{i}.N"], p[f"{i}.d_s"]) / _lever(p, s)
        ((mu, gu), (mv, gv)), sig = _linearise(spec, base, [U, V])
        su, sv = math.sqrt(np.sum((gu * sig) ** 2)), math.sqrt(np.sum((gv * sig) ** 2))
        rho = float(np.sum(gu * gv * sig ** 2)) / (su * sv)
        a = math.sqrt(su ** 2 + sv ** 2 - 2 * rho * su * sv)
        al = (mu - mv) / a
        mean = mu * sps.norm.cdf(-al) + mv * sps.norm.cdf(al) - a * sps.norm.pdf(al)
        m2 = (mu ** 2 + su ** 2) * sps.norm.cdf(-al) + (mv ** 2 + sv ** 2) * sps.norm.cdf(al) - (mu + mv) * a * sps.norm.pdf(al)
        std = math.sqrt(m2 - mean ** 2)
        x = ev.columns[f"{s}.theta_push"]
        assert x.mean() == pytest.approx(mean, abs=K_SE * std / math.sqrt(N_PROP))
        assert x.std(ddof=1) == pytest.approx(std, rel=K_SE / math.sqrt(2 * N_PROP) * 1.5)  # min: kurtosis ≤ 3.5
        joint = sps.multivariate_normal(mean=[-mu, -mv], cov=[[su ** 2, rho * su * sv], [rho * su * sv, sv ** 2]])
        cdf = lambda t: 1.0 - joint.cdf([-t, -t])  # P(min ≤ t)
        for q in (1, 50, 99):
            t = optimize.brentq(lambda t: cdf(t) - q / 100, mean - 8 * std, mean + 8 * std, xtol=1e-12 * mean)
            dens = (cdf(t + 1e-4 * std) - cdf(t - 1e-4 * std)) / (2e-4 * std)
            se = math.sqrt(q / 100 * (1 - q / 100) / N_PROP) / dens
            assert np.percentile(x, q) == pytest.approx(t, abs=K_SE * se), (s, q)


def test_default_tolerances_std_and_sensitivity(paper_robot):
    """Default file (uniform kerf): σ of θ_pull from first order; its SRCs are g_j σ_j / σ."""
    plan = make_plan("tolerance", paper_robot, tolerance=DEFAULTS, samples=N_PROP, seed=2)
    res = run_plan(plan)
    spec, base = plan.tolerance, plan.base
    coef, r2 = src(res.X, res.Y)
    for seg in ("proximal", "distal"):
        name = f"{seg}.theta_pull"
        ((_, grad),), sig = _linearise(spec, base, [lambda p, n=name: evaluate(base, p, True).columns[n]])
        sigma = math.sqrt(float(np.sum((grad * sig) ** 2)))
        col = res.output_names.index(name)
        # A uniform-dominated output has kurtosis < 3, so the normal standard error is an upper bound.
        assert res.Y[:, col].std(ddof=1) == pytest.approx(sigma, rel=K_SE / math.sqrt(2 * N_PROP))
        # SRC_j = g_j σ_j / σ to first order; the sample correlations scatter by ≈ 1/√n.
        assert r2[col] > 0.999
        np.testing.assert_allclose(coef[:, col], grad * sig / sigma, atol=K_SE / math.sqrt(N_PROP))


# ------------------------------------------------------------------ Dask: cluster and faults

DASK = Path(sys.executable).with_name("dask")


def _start(args, log: Path) -> subprocess.Popen:
    return subprocess.Popen([str(DASK), *args], stdout=log.open("wb"), stderr=subprocess.STDOUT,
                            start_new_session=True)


def _worker(sched_file: Path, log: Path) -> subprocess.Popen:
    return _start(["worker", "--scheduler-file", str(sched_file), "--nthreads", "1", "--no-nanny",
                   "--no-dashboard", "--host", "127.0.0.1", "--name", log.stem], log)


def _stop(p: subprocess.Popen) -> None:
    if p.poll() is None:
        p.terminate()
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A real ``dask scheduler`` and two ``dask worker`` processes on localhost: (address, sched file)."""
    if not DASK.exists():
        pytest.skip("the dask command line is not installed next to this Python")
    from distributed import Client

    d = tmp_path_factory.mktemp("dask")
    sched_file = d / "scheduler.json"
    procs = [_start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                     "--scheduler-file", str(sched_file)], d / "scheduler.log")]
    try:
        for _ in range(300):
            if sched_file.exists() and sched_file.stat().st_size:
                break
            time.sleep(0.05)
        else:
            pytest.fail("dask scheduler did not start: " + (d / "scheduler.log").read_text())
        procs += [_worker(sched_file, d / f"worker-{k}.log") for k in range(2)]
        address = json.loads(sched_file.read_text())["address"]
        with Client(address, timeout=20) as c:
            c.wait_for_workers(2, timeout=30)
        yield address, sched_file
    finally:
        for p in reversed(procs):
            _stop(p)


def test_cluster_and_local_write_the_same_bytes(cluster, tmp_path):
    address, _ = cluster
    common = ["sweep", "tolerance", "--samples", "4000", "--seed", "7", "--chunk", "300", "--no-svg", "-q"]
    assert main(common + ["-o", str(tmp_path / "local")]) == 0
    assert main(common + ["-o", str(tmp_path / "cluster"), "--scheduler", address]) == 0
    local = (tmp_path / "local" / "sweep.csv").read_bytes()
    assert (tmp_path / "cluster" / "sweep.csv").read_bytes() == local
    assert len(local.splitlines()) == 4001
    info = json.loads((tmp_path / "cluster" / "sweep.json").read_text())
    assert info["scheduler"] == address and info["samples"] == 4000
    # A Latin hypercube is drawn once and handed out in slices: the same bytes too.
    grid = tmp_path / "lhs.toml"
    grid.write_text('method = "lhs"\n[parameters]\n"distal.outer.d_s" = { min = 0.03, max = 0.04 }\n'
                    '"distal.inner.N" = { min = 70, max = 80 }\n')
    design = ["sweep", "design", "--grid", str(grid), "--samples", "700", "--seed", "1", "--chunk", "100",
              "--no-svg", "-q"]
    assert main(design + ["-o", str(tmp_path / "dl")]) == 0
    assert main(design + ["-o", str(tmp_path / "dc"), "--scheduler", address]) == 0
    assert (tmp_path / "dc" / "sweep.csv").read_bytes() == (tmp_path / "dl" / "sweep.csv").read_bytes()


def test_killed_worker_loses_and_duplicates_nothing(cluster, tmp_path, paper_robot):
    """A third worker joins and is killed (SIGKILL) mid-sweep, tasks in hand; every sample is there once."""
    address, sched_file = cluster
    from distributed import Client

    def rescheduled_tasks(dask_scheduler) -> int:
        """Sweep tasks the scheduler sent to a worker more than once (a local function: it is
        pickled by value, the scheduler cannot import this test module)."""
        from collections import Counter

        n = Counter(rec[0] for rec in dask_scheduler.transition_log
                    if str(rec[0]).startswith("catr-sweep-") and rec[2] == "processing")
        return sum(1 for v in n.values() if v > 1)

    victim = _worker(sched_file, tmp_path / "victim.log")
    try:
        with Client(address, timeout=20) as c:
            c.wait_for_workers(3, timeout=30)
            victim_address = next(a for a, w in c.scheduler_info()["workers"].items() if w["name"] == "victim")
            plan = make_plan("tolerance", paper_robot, tolerance=DEFAULTS, samples=30_000, seed=9, chunk=250)
            in_hand = []

            def progress(done, total):
                if done == 12 and victim.poll() is None:
                    in_hand.append(len(c.processing()[victim_address]))
                    victim.send_signal(signal.SIGKILL)
                    victim.wait(10)

            res = run_plan(plan, address, progress=progress)
            rescheduled = c.run_on_scheduler(rescheduled_tasks)
    finally:
        _stop(victim)
    assert victim.returncode == -signal.SIGKILL and in_hand and in_hand[0] >= 1, in_hand
    assert rescheduled >= 1  # the victim's tasks ran again elsewhere
    rows = res.csv.decode().splitlines()[1:]
    assert [int(r.split(",", 1)[0]) for r in rows] == list(range(30_000))
    assert res.csv == run_plan(plan).csv


def test_unreachable_scheduler_is_bad_input(paper_robot):
    plan = make_plan("tolerance", paper_robot, tolerance=DEFAULTS, samples=10)
    with pytest.raises(InputError, match="cannot reach"):
        run_plan(plan, "tcp://127.0.0.1:9", timeout=1.0)


# ------------------------------------------------------------------ outputs, interrupts, refusals

def test_interrupt_leaves_no_partial_csv(tmp_path, monkeypatch, capsys):
    real = sweep_run.evaluate_chunk

    def flaky(plan, k, unit=None):
        if k == 3:
            raise KeyboardInterrupt
        return real(plan, k, unit)

    monkeypatch.setattr(sweep_run, "evaluate_chunk", flaky)
    out = tmp_path / "out"
    assert main(["sweep", "tolerance", "--samples", "3000", "-o", str(out), "-q"]) == 130
    assert not out.exists() or not any(out.iterdir()), list(out.iterdir())
    assert "interrupted" in capsys.readouterr().err


def test_outputs_and_report_section(tmp_path, paper_robot):
    plan = make_plan("tolerance", paper_robot, tolerance=DEFAULTS, samples=2000, seed=4)
    res = run_plan(plan)
    files, _ = write_outputs(res, tmp_path)
    assert sorted(f.name for f in files) == ["sweep.csv", "sweep.json", "sweep.svg"]
    data = json.loads((tmp_path / "sweep.json").read_text())
    for key in ("kind", "samples", "seed", "scheduler", "metrics", "yield"):
        assert key in data
    assert set(data["metrics"]["proximal.theta_pull"]) == {"mean", "std", "p01", "p50", "p99"}
    assert data["yield"] == pytest.approx(data["metrics"]["pass"]["mean"])
    header = (tmp_path / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "sample" and header[-2:] == ["pass", "failed"]
    assert "proximal.outer.kerf" in header and "proximal.outer.d_s" in header
    sec, svg = report_section(data)
    assert sec["yield"] == data["yield"] and len(sec["ranking"]) == 10
    assert svg.lstrip().startswith("<?xml") and svg.rstrip().endswith("</svg>")
    assert (tmp_path / "sweep.svg").read_text() == svg  # deterministic, and drawable from sweep.json alone


def test_csv_numbers_are_exactly_sci12():
    """numpy's digits equal Python's "%.11e" (tidied) on every value: magnitudes 1e-30..1e30,
    both signs, zeros, powers of ten and their neighbours, near-ties, non-finite values."""
    rng = np.random.default_rng(1)
    p10 = 10.0 ** np.arange(-30, 31)
    vals = np.concatenate([
        rng.random(40_000) * 10.0 ** rng.integers(-30, 30, 40_000) * rng.choice([-1.0, 1.0], 40_000),
        p10, np.nextafter(p10, 0), np.nextafter(p10, np.inf), 9.9999999999995 * p10, 1.000000000005 * p10,
        [0.0, -0.0, 123456789012.5, 5e-324, 1e-300, -1e300, np.nan, np.inf, -np.inf, 1.7, 0.0317]])
    V = np.concatenate([vals, np.zeros(-len(vals) % 9)]).reshape(-1, 9)
    text, lengths = format_values(V)
    assert text.decode() == "".join(sci12(float(v)) + "," for v in V.ravel())
    assert int(lengths.sum()) == len(text)
    assert float(sci12(0.0317)) == 0.0317 and sci12(1.7) == "1.7e+00"


def test_design_grid_points(paper_robot):
    space = loads_grid("""
        [parameters]
        "proximal.outer.od" = { min = 1.68, max = 1.72, steps = 3 }
        "proximal.outer.d_s" = { values = [0.031, 0.032] }
        "proximal.inner.N" = { min = 70, max = 76, steps = 4 }
    """)
    plan = make_plan("design", paper_robot, space=space)
    assert plan.samples == 3 * 2 * 4
    res = run_plan(plan)
    base = base_of(paper_robot)
    params, inputs, derived = points(space, base, np.arange(plan.samples))
    wall = (1.7 - 1.5) / 2
    np.testing.assert_allclose(params["proximal.outer.id"], inputs["proximal.outer.od"] - 2 * wall, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(params["proximal.inner.d_g"], 30.0 / params["proximal.inner.N"] - 0.06)
    assert sorted(set(inputs["proximal.inner.N"])) == [70, 72, 74, 76]
    assert res.input_names == list(inputs) and set(res.derived_names) == set(derived)


@pytest.mark.parametrize("kind,text,needle", [
    ("tolerance", '[all]\nkerf = { dist = "uniform", width = 0.04 }', "the kerf would reach"),
    ("tolerance", 'kerf_nominal = 0.05\n[all]\nkerf = { dist = "uniform", width = 0.04 }', "slit width"),
    ("tolerance", '[all]\nwall = { dist = "normal", width = 0.2 }', "wall"),
    ("tolerance", '[all]\nod = { dist = "gauss", width = 0.005 }', "unknown distribution"),
    ("tolerance", '[all]\nod = { dist = "normal", width = -1 }', "must be ≥ 0"),
    ("tolerance", '[all]\nodd = { dist = "normal", width = 0.001 }', "unknown key"),
    ("tolerance", '[tubes."proximal.middle"]\nod = { width = 0.001 }', "no such tube"),
    ("design", '[parameters]\n"proximal.outer.od" = { min = 1.8, max = 1.7, steps = 3 }', "must be below max"),
    ("design", '[parameters]\n"proximal.outer.id" = { values = [1.5] }\n"proximal.outer.wall" = { values = [0.1] }',
     "not both"),
    ("design", '[parameters]\n"proximal.outer.N" = { values = [60.5] }', "whole numbers"),
    ("design", '[parameters]\n"proximal.outer.N" = { min = 60, max = 2000, steps = 2 }\n', "derived gap"),
    ("design", '[parameters]\n"proximal.outer.beta" = { min = 0.1, max = 7, steps = 2 }', "between 0 and 2π"),
])
def test_invalid_ranges_are_refused_up_front(tmp_path, capsys, kind, text, needle):
    f = tmp_path / "in.toml"
    f.write_text(text)
    opt = "--tolerances" if kind == "tolerance" else "--grid"
    out = tmp_path / "out"
    assert main(["sweep", kind, opt, str(f), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err
    assert not out.exists()


def test_table1_is_a_warning_for_tolerance_samples(paper_robot):
    """The paper's inner d_s = 0.06 mm sits on Table I's bound: a cut part is not refused for it
    (design sweeps keep the design's waivers: test_vectorised_rules_equal_design_checks_design)."""
    plan = make_plan("tolerance", paper_robot, tolerance=DEFAULTS, samples=500, seed=1)
    res = run_plan(plan)
    share = dict(zip(res.warning_names, res.W.mean(axis=0)))
    assert share["table1-bound:proximal.inner"] > 0.2
    assert not res.E[:, [n.startswith("table1") for n in res.error_names]].any()
