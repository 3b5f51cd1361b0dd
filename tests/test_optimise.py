"""Slit optimiser (issue 5; paper Sec. III; docs/model.md §5).

Expected values come from closed forms (Table I bounds, sector formulas written out here) or from
an independent brute-force evaluation of the original variables, never from the optimiser.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from catr_fab.validation.analyse import analyse
from catr_fab.physics.sections import spine_fibre_distance
from catr_fab.cli import main
from catr_fab.design.model import MATERIALS, TABLE1_BOUNDS, Slits
from catr_fab.errors import InputError
from catr_fab.io.design_toml import dumps_design, loads_design
from catr_fab.optimise import Pick, PairModel, formulation_for, optimise_robot, pick_knee, relaxation_bound, trace_front
from catr_fab.validation.optimise import TABLE_III, optimise_checked
from catr_fab.optimise.model import evaluate_point
from catr_fab.optimise.run import _segment_with, with_material
from catr_fab.fabrication.sheet import cut_sheet

TWO_PI = 2 * math.pi


@pytest.fixture(scope="module")
def nitinol(paper_robot):
    return with_material(paper_robot, "NiTi")


@pytest.fixture(scope="module")
def spring(paper_robot):
    return with_material(paper_robot, "SS304-spring")


@pytest.fixture(scope="module")
def results(paper_robot, nitinol, spring):
    return {
        "paper": optimise_checked(paper_robot, "paper"),
        "NiTi": optimise_checked(nitinol, "physical"),
        "SS304-spring": optimise_checked(spring, "physical"),
        "SS304": optimise_checked(paper_robot, "physical"),     # the design's own: hard-drawn 304
    }


def test_the_plain_optimiser_reads_no_paper_and_checks_nothing(paper_robot, results):
    """optimise_robot takes its reference designs and its check as arguments; without them the
    fronts and the chosen designs are the same, with no Table III rows and no checks."""
    plain = optimise_robot(paper_robot, "physical", relaxation=False)
    checked = results["SS304"]
    assert plain.summary["checks"] is None and all(r.table_iii == [] for r in plain.segments)
    assert [r.chosen.f1 for r in plain.segments] == [r.chosen.f1 for r in checked.segments]
    assert checked.summary["checks"] is not None and all(len(r.table_iii) == 2 for r in checked.segments)


# ------------------------------------------------------------------ closed forms the model uses


def _d(R_o, R_i, b):
    """Sector centroid, docs/model.md §2, written out independently of catr_fab.physics.sections."""
    return 4 * np.sin(b / 2) * (R_o**3 - R_i**3) / (3 * b * (R_o**2 - R_i**2))


def _I(R_o, R_i, b):
    return (R_o**4 - R_i**4) * (b - np.sin(b)) / 8


def _c(R_o, R_i, b):
    d = _d(R_o, R_i, b)
    x_min = np.where(np.cos(b / 2) >= 0, R_i * np.cos(b / 2), R_o * np.cos(b / 2))
    return np.maximum(R_o - d, d - x_min)


def test_fibre_distance_beyond_half_turn():
    # β = 3π/2: the sector edge lies at angle 3π/4, its outer corner at x = R_o cos(3π/4).
    R_o, R_i, b = 0.85, 0.75, 1.5 * math.pi
    d = _d(R_o, R_i, b)
    np.testing.assert_allclose(spine_fibre_distance(R_o, R_i, b), d + R_o / math.sqrt(2), rtol=1e-14)
    # β small: the farthest fibre is the inner edge or the outer crown, about half the wall.
    assert 0.04 < float(spine_fibre_distance(R_o, R_i, 1e-3)) < 0.06


def test_both_paper_objectives_improve_with_beta():
    # The fact behind the degenerate paper front: d(β) strictly decreasing, I(β) increasing.
    b = np.linspace(1e-3, TWO_PI - 1e-3, 4001)
    for R_o, R_i in ((0.85, 0.75), (0.7, 0.6), (0.55, 0.45), (0.4, 0.3)):
        assert np.all(np.diff(_d(R_o, R_i, b)) < 0)
        assert np.all(np.diff(_I(R_o, R_i, b)) > 0)


# --------------------------------------------------------------------------- paper formulation


@pytest.mark.parametrize("k", [0, 1])
def test_paper_front_is_one_point_at_the_beta_cap(results, paper_robot, k):
    r = results["paper"].segments[k]
    seg = paper_robot.segments[k]
    assert r.front.degenerate and len(r.front.points) == 1
    p = r.front.points[0]
    cap = TWO_PI - 1e-3
    assert p.outer.beta == pytest.approx(cap, abs=1e-7) and p.inner.beta == pytest.approx(cap, abs=1e-7)
    # Largest closure value inside Table I: d_s^i = 0.06 and the integer N with d_g ≥ 0.3 closest to it.
    N = math.floor(seg.length / (0.06 + 0.3))
    assert p.K == pytest.approx(N * 0.06, rel=1e-9)
    assert p.inner.N == N and p.inner.d_s == pytest.approx(0.06)
    # Both objectives at their infimum over the box: f2 is the two near-full annuli.
    I_cap = _I(seg.outer.R_o, seg.outer.R_i, cap) + _I(seg.inner.R_o, seg.inner.R_i, cap)
    assert p.f2 == pytest.approx(1 / I_cap, rel=1e-9)
    assert any("no interior optimum" in n for n in r.notes)


@pytest.mark.parametrize("k", [0, 1])
def test_table_iii_weakly_dominated_under_paper_formulation(results, k):
    r = results["paper"].segments[k]
    assert len(r.table_iii) == 2
    for t in r.table_iii:
        ok = [p for p in r.front.points if p.f1 <= t["f1"] * (1 + 1e-3) and p.f2 <= t["f2"] * (1 + 1e-3)]
        assert ok, t["label"]
        assert t["dominated_by"] is not None


def test_table_iii_objectives_closed_form(paper_robot):
    # f1 = L (d_o + d_i) cos θ_s^o / (N_o d_s^o), f2 = 1/(I_o + I_i) with Table III as printed.
    seg = paper_robot.segments[0]
    o, i = TABLE_III["proximal"]["outer"], TABLE_III["proximal"]["inner"]
    form = formulation_for(seg, "paper", 0.02, 0.01)
    pt = evaluate_point(seg, form, Slits(**o), Slits(**i), printed=True)
    dd = _d(0.85, 0.75, o["beta"]) + _d(0.7, 0.6, i["beta"])
    assert pt.f1 == pytest.approx(30 * dd * math.cos(o["theta_s"]) / (o["N"] * o["d_s"]), rel=1e-12)
    assert pt.f2 == pytest.approx(1 / (_I(0.85, 0.75, o["beta"]) + _I(0.7, 0.6, i["beta"])), rel=1e-12)
    bad = {c["name"] for c in pt.violated}
    # As printed, Table III leaves Table I (outer θ_s = 64.4° > 60°) and N is not an integer.
    assert {"theta_s-max.outer", "N-integer.outer", "N-integer.inner"} <= bad
    assert not {"coupling.outer", "coupling.inner", "closure"} & bad


# ------------------------------------------------------------------------ physical formulation


def test_annealed_ss304_is_infeasible_and_says_why(paper_robot):
    with pytest.raises(InputError) as exc:
        optimise_checked(paper_robot, "physical", material="SS304-annealed")
    msg = str(exc.value)
    assert "SS304-annealed" in msg and "strain" in msg and "0.11%" in msg and "\n" not in msg
    assert "--material" in msg  # what to do about it


def test_builtin_tempers_are_proof_over_modulus():
    # docs/model.md §9: σ_0.2 / E per temper (ASTM A213/A249 annealed minimum 205 MPa; typical
    # full-hard 760 MPa and spring 965 MPa); "SS304" is the hard-drawn tube the paper's raw tubes are.
    for name, proof in (("SS304", 760.0), ("SS304-annealed", 205.0), ("SS304-spring", 965.0)):
        m = MATERIALS[name]
        assert m.E == 193_000.0 and m.strain_limit == pytest.approx(proof / 193_000.0, rel=1e-15)
    assert "hard-drawn" in MATERIALS["SS304"].description and "A908" in MATERIALS["SS304"].description
    assert "A213" in MATERIALS["SS304-annealed"].description
    assert MATERIALS["NiTi"].strain_limit == 0.06
    assert (MATERIALS["SS304-annealed"].strain_limit < MATERIALS["SS304"].strain_limit
            < MATERIALS["SS304-spring"].strain_limit < MATERIALS["NiTi"].strain_limit)


@pytest.mark.parametrize("material", ["NiTi", "SS304-spring", "SS304"])
@pytest.mark.parametrize("k", [0, 1])
def test_every_front_design_satisfies_every_constraint(results, material, k):
    res = results[material]
    r = res.segments[k]
    assert len(r.front.points) >= 20
    seg = res.robot.segments[k]
    for p in r.front.points:
        assert not p.violated, [c["name"] for c in p.violated]
        for t in (p.outer, p.inner):
            assert isinstance(t.N, int) and t.n in (1, 3, 5)
        # Through the design model and the checks, independently of the optimiser's own rows.
        robot = dataclasses.replace(res.robot, segments=(_segment_with(seg, p),))
        back = loads_design(dumps_design(robot))
        errors = [c for c in analyse(back)["checks"] if c["level"] == "error"]
        assert not errors, errors
        for c in analyse(back)["checks"]:
            if c["id"] in ("spine-strain", "lock-push-stroke", "lock-pull-stroke", "web", "tenon-neck",
                           "spine-width"):
                assert c["level"] == "info", c["message"]
    # The front is sorted and non-dominated.
    f1 = [p.f1 for p in r.front.points]
    f2 = [p.f2 for p in r.front.points]
    assert all(a < b for a, b in zip(f1, f1[1:])) and all(a > b for a, b in zip(f2, f2[1:]))


@pytest.mark.parametrize("material", ["NiTi", "SS304-spring", "SS304"])
def test_chosen_design_cuts(results, material):
    robot = loads_design(dumps_design(results[material].robot))
    for seg, which, _ in robot.tubes():
        sheet = cut_sheet(seg, which)
        assert len(sheet.layers["CUT"]) == seg.tube(which).slits.N


def test_pick_by_angle(nitinol, results):
    res = optimise_checked(nitinol, "physical", pick=Pick("angle", 175.0))
    for r, ref in zip(res.segments, results["NiTi"].segments):
        assert math.degrees(r.chosen.theta_up) >= 175.0 - 1e-9
        # No traced design with θ_up ≥ 175° is stiffer (smaller f2) than the pick.
        ok = [p.f2 for p in ref.front.points if math.degrees(p.theta_up) >= 175.0]
        assert r.chosen.f2 <= min(ok) * (1 + 1e-9)


def test_knee_of_a_synthetic_front():
    class P:
        def __init__(self, f1, f2):
            self.f1, self.f2 = f1, f2

    # A front with a sharp corner at (2, 2) between (1, 100) and (100, 1).
    pts = [P(1, 100), P(1.5, 10), P(2, 2), P(10, 1.5), P(100, 1)]
    assert pick_knee(pts) == 2


# -------------------------------------------------------------------------- brute force grid


def _brute_force(seg, limits, stroke, m, kerf, nb=24, nN=4):
    """Every grid combination of the original variables, constraints evaluated directly."""
    L = seg.length
    B = TABLE1_BOUNDS
    (Ro_o, Ri_o), (Ro_i, Ri_i) = (seg.outer.R_o, seg.outer.R_i), (seg.inner.R_o, seg.inner.R_i)
    Ns = np.arange(46, 91, nN, dtype=float)
    ths = np.linspace(*B["theta_s"], 5)
    dhs = np.array(B["d_h"])
    dss = np.linspace(*B["d_s"], 4)
    ns = np.array([1.0, 3.0, 5.0])

    def tube_ok(R_o, R_i, b, n, N, ds, dh, th):
        a = dh / np.tan(th)
        ls = (TWO_PI - b) * R_o / (2 * n) + a          # coupling, 1st line
        dg = L / N - ds                                 # coupling, 2nd line
        neck = ls - 2 * a
        ok = (ds >= B["d_s"][0]) & (ds <= B["d_s"][1]) & (dg >= B["d_g"][0]) & (dg <= B["d_g"][1])
        ok &= (ls >= B["l_s"][0]) & (ls <= B["l_s"][1])
        ok &= (neck >= m) & (neck - ds >= m) & (neck >= ds)           # material neck l_s - 2a - d_s
        ok &= (dg - dh >= m) & (b * R_i >= m) & (ds >= kerf)
        return ok

    g = np.meshgrid(np.linspace(0.05, TWO_PI - 0.05, nb), ns, Ns, dss, dhs, ths, indexing="ij")
    bo, no, No, dso, dho, tho = (x.ravel() for x in g)
    ok = tube_ok(Ro_o, Ri_o, bo, no, No, dso, dho, tho)
    bo, K = bo[ok], (No * dso / np.cos(tho))[ok]
    # The pair only sees the outer tube through (β_o, K): drop exact duplicates.
    bo, K = np.unique(np.column_stack([bo, K]), axis=0).T
    g = np.meshgrid(np.linspace(0.05, TWO_PI - 0.05, nb), ns, Ns, dhs, ths, indexing="ij")
    bi, ni, Ni, dhi, thi = (x.ravel() for x in g)
    out_f1, out_f2 = [], []
    for s in range(0, bo.size, 400):
        Kc = K[s:s + 400, None]
        dsi = Kc / Ni[None, :]                          # the closure fixes the inner slit width
        ok = tube_ok(Ro_i, Ri_i, bi[None, :], ni[None, :], Ni[None, :], dsi, dhi[None, :], thi[None, :])
        dd = _d(Ro_o, Ri_o, bo[s:s + 400, None]) + _d(Ro_i, Ri_i, bi[None, :])
        theta = Kc / dd
        ok &= Kc <= stroke                              # the push that reaches θ_U
        ok &= theta * _c(Ro_o, Ri_o, bo[s:s + 400, None]) / L <= limits[0]
        ok &= theta * _c(Ro_i, Ri_i, bi[None, :]) / L <= limits[1]
        f1 = (L / theta)[ok]
        f2 = (1 / (_I(Ro_o, Ri_o, bo[s:s + 400, None]) + _I(Ro_i, Ri_i, bi[None, :])))
        f2 = np.broadcast_to(f2, ok.shape)[ok]
        out_f1.append(f1)
        out_f2.append(f2)
    f1, f2 = np.concatenate(out_f1), np.concatenate(out_f2)
    # Non-dominated grid points only (the others are dominated by these).
    order = np.lexsort((f2, f1))
    keep, best = [], np.inf
    for k in order:
        if f2[k] < best:
            keep.append(k)
            best = f2[k]
    return f1[keep], f2[keep], int(ok.size)


@pytest.mark.parametrize("material,k", [("NiTi", 0), ("SS304-spring", 1)])
def test_no_grid_point_dominates_the_front(nitinol, spring, material, k):
    robot = nitinol if material == "NiTi" else spring
    seg = robot.segments[k]
    form = formulation_for(seg, "physical", robot.rules.min_feature, 0.01)
    front = trace_front(PairModel(seg, form), min_points=100, max_points=150)
    g1, g2, _ = _brute_force(seg, form.strain_limit, form.stroke_push, form.feature, 0.01)
    assert g1.size >= 2  # the coarsened grid does reach the feasible region
    F1 = np.array([p.f1 for p in front.points])
    F2 = np.array([p.f2 for p in front.points])
    worst = 0.0
    for a, b in zip(g1, g2):
        # The best a front point does in f1 among those no worse than 0.5 % in f2.
        near = F2 <= b * 1.005
        assert near.any(), (a, b)
        worst = max(worst, F1[near].min() / a - 1.0)
    # 0.5 %: the bar; the 1e-8 rad zoom leaves the front far inside it.
    assert worst <= 0.005, worst


# ------------------------------------------------------------------ relaxation and cross-check


def test_relaxation_bounds_the_integer_optimum(results, paper_robot):
    import cvxpy as cp

    seg = paper_robot.segments[0]
    pm = PairModel(seg, formulation_for(seg, "paper", 0.02, 0.01))
    p = results["paper"].segments[0].chosen
    rel = relaxation_bound(pm, p.outer.beta, p.inner.beta)
    # Continuous N: the inner density L d_s/(d_s + d_g) peaks at d_s = 0.06, d_g = 0.3 (closed form).
    assert rel["tube_density_relaxed"]["inner"] == pytest.approx(30 * 0.06 / 0.36, rel=1e-6)
    assert rel["K_integer"] <= rel["K_relaxed"] * (1 + 1e-9)
    assert rel["integrality_gap"] == pytest.approx(1 - 4.98 / 5.0, abs=1e-6)
    # The same linear-fractional program, made linear by the Charnes-Cooper substitution
    # y = (d_s, d_g) / (d_s + d_g), t = 1 / (d_s + d_g), agrees.  (An LP, not cvxpy's DQCP
    # bisection: the bisection's conic solves fail on some cvxpy/solver releases.)
    ys, yg, t = cp.Variable(nonneg=True), cp.Variable(nonneg=True), cp.Variable(nonneg=True)
    prob = cp.Problem(cp.Maximize(30 * ys), [ys + yg == 1, ys >= 0.03 * t, ys <= 0.06 * t, yg >= 0.3 * t,
                                            yg <= 0.6 * t])
    prob.solve()
    assert prob.value == pytest.approx(rel["tube_density_relaxed"]["inner"], rel=1e-6)


def test_nsga2_finds_nothing_better(nitinol):
    """pymoo's NSGA-II on the original variables as an independent cross-check (small run)."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    seg = nitinol.segments[0]
    form = formulation_for(seg, "physical", nitinol.rules.min_feature, 0.01)
    front = trace_front(PairModel(seg, form), min_points=100, max_points=150)
    F1 = np.array([p.f1 for p in front.points])
    F2 = np.array([p.f2 for p in front.points])
    B = TABLE1_BOUNDS
    L = seg.length
    (Ro_o, Ri_o), (Ro_i, Ri_i) = (seg.outer.R_o, seg.outer.R_i), (seg.inner.R_o, seg.inner.R_i)

    class Pair(Problem):
        # x = β_o, β_i, N_o, N_i, n_o index, n_i index, d_s^o, θ_s^o, θ_s^i (d_h at its minimum;
        # d_s^i from the closure).  Integers by rounding inside the evaluation.
        def __init__(self):
            super().__init__(n_var=9, n_obj=2, n_ieq_constr=1,
                             xl=[0.05, 0.05, 45.5, 45.5, -0.49, -0.49, 0.03, B["theta_s"][0], B["theta_s"][0]],
                             xu=[6.2, 6.2, 90.49, 90.49, 2.49, 2.49, 0.06, B["theta_s"][1], B["theta_s"][1]])

        def _evaluate(self, X, out, *args, **kwargs):
            bo, bi, No, Ni = X[:, 0], X[:, 1], np.round(X[:, 2]), np.round(X[:, 3])
            no, ni = 2 * np.round(X[:, 4]) + 1, 2 * np.round(X[:, 5]) + 1
            dso, tho, thi = X[:, 6], X[:, 7], X[:, 8]
            K = No * dso / np.cos(tho)
            dsi = K / Ni
            viol = np.zeros(len(X))
            for R_o, R_i, b, n, N, ds, th in ((Ro_o, Ri_o, bo, no, No, dso, tho), (Ro_i, Ri_i, bi, ni, Ni, dsi, thi)):
                a = 0.25 / np.tan(th)
                ls = (TWO_PI - b) * R_o / (2 * n) + a
                dg = L / N - ds
                neck = ls - 2 * a
                for g in (0.03 - ds, ds - 0.06, 0.3 - dg, dg - 0.6, 0.1 - ls, ls - 0.7, 0.02 - neck,
                          0.02 - (neck - ds), ds - neck, 0.02 - (dg - 0.25), 0.02 - b * R_i):
                    viol += np.maximum(g, 0)
            dd = _d(Ro_o, Ri_o, bo) + _d(Ro_i, Ri_i, bi)
            theta = K / dd
            viol += np.maximum(K - 2.5, 0)
            viol += np.maximum(theta * _c(Ro_o, Ri_o, bo) / L - 0.06, 0)
            viol += np.maximum(theta * _c(Ro_i, Ri_i, bi) / L - 0.06, 0)
            out["F"] = np.column_stack([L / theta, 1 / (_I(Ro_o, Ri_o, bo) + _I(Ro_i, Ri_i, bi))])
            out["G"] = viol[:, None] - 1e-12

    res = minimize(Pair(), NSGA2(pop_size=60), ("n_gen", 60), seed=1, verbose=False)
    assert res.F is not None and len(res.F) > 0
    for a, b in res.F:
        near = F2 <= b * 1.005
        assert near.any() and F1[near].min() <= a * 1.005, (a, b)


# --------------------------------------------------------------------------------------- CLI


def test_cli_optimise_writes_deterministic_outputs(tmp_path, capsys):
    import json

    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["optimise", "-o", str(a), "--material", "NiTi", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert main(["optimise", "-o", str(b), "--material", "NiTi", "--quiet"]) == 0
    names = ["pareto.csv", "design.toml", "front.svg", "front.png", "summary.json"]
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n
    robot = loads_design((a / "design.toml").read_text())
    assert robot.name == "paper-dual-segment-optimised"
    assert summary["checks"]["errors"] == []
    rows = (a / "pareto.csv").read_text().splitlines()
    assert len(rows) - 1 == sum(s["points"] for s in summary["segments"])
    assert sum(r.split(",")[2] == "1" for r in rows[1:]) == 2  # one chosen design per segment


def test_cli_optimise_bad_input(tmp_path, capsys):
    assert main(["optimise", "-o", str(tmp_path), "--material", "Unobtainium"]) == 2
    assert "Unobtainium" in capsys.readouterr().err
    assert main(["optimise", "-o", str(tmp_path), "--material", "SS304-annealed"]) == 2   # infeasible
    err = capsys.readouterr().err
    assert "strain" in err and err.count("\n") == 1
    assert main(["optimise", "-o", str(tmp_path), "--pick", "angle:x"]) == 2


def test_custom_material_from_the_design_file_and_theta_cap(paper_toml_text):
    text = paper_toml_text + '\n[materials.SS304-cert]\nE = 193000.0\nstrain_limit = 0.008\n'
    robot = loads_design(text)
    with pytest.raises(InputError, match="θ_up cap 60.0°"):
        optimise_checked(robot, "physical", material="SS304-cert", theta_max=60.0)
    res = optimise_checked(robot, "physical", material="SS304-cert", theta_max=150.0)
    back = loads_design(dumps_design(res.robot))
    for seg, which, tube in back.tubes():
        assert tube.material.name == "SS304-cert" and tube.material.strain_limit == 0.008
    for r in res.segments:
        for p in r.front.points:
            assert max(p.strain) <= 0.008 * (1 + 1e-12)
            assert math.degrees(p.theta_up) <= 150.0 * (1 + 1e-12)
            assert not p.violated


def test_pick_by_eps_is_the_stage_two_solution(nitinol, results):
    res = optimise_checked(nitinol, "physical", pick=Pick("eps", 1.05))
    for r in res.segments:
        c = r.chosen
        assert c.f2 <= 1.05 * r.front.f2m * (1 + 1e-9)
        # Any traced design meeting the same ε-constraint has f1 at least the pick's.
        ok = [p.f1 for p in r.front.points if p.f2 <= 1.05 * r.front.f2m]
        assert c.f1 <= min(ok) * (1 + 1e-9)


def test_cli_kerf_default_matches_the_library():
    from catr_fab.optimise import DEFAULT_KERF

    assert DEFAULT_KERF == pytest.approx(0.01)


# ------------------------------------------------------------- locks, push cap, materials, JSON


def _locks_closed_form(seg, p):
    """docs/model.md §3.4 written out: push min(N_o d_s^o / cos θ_s^o, N_i d_s^i), pull
    min(N_o d_s^o, N_i d_s^i / cos θ_s^i), both over d_o + d_i."""
    o, i = p.outer, p.inner
    dd = _d(seg.outer.R_o, seg.outer.R_i, o.beta) + _d(seg.inner.R_o, seg.inner.R_i, i.beta)
    push = min(o.N * o.d_s / math.cos(o.theta_s), i.N * i.d_s) / dd
    pull = min(o.N * o.d_s, i.N * i.d_s / math.cos(i.theta_s)) / dd
    return push, pull, dd


@pytest.mark.parametrize("material", ["NiTi", "SS304"])
def test_front_angles_are_push_locks_and_pull_locks_are_reported(results, material):
    res = results[material]
    for r in res.segments:
        seg = res.robot.segment(r.name)
        for p in r.front.points:
            push, pull, dd = _locks_closed_form(seg, p)
            # The paper's θ_o^U is the push lock (the closure rule makes both tubes lock together).
            assert p.theta_up == pytest.approx(push, rel=1e-9) and p.theta_push == pytest.approx(push, rel=1e-9)
            assert p.theta_pull == pytest.approx(pull, rel=1e-12) and p.theta_pull < p.theta_push
            assert p.locks.push.Dp == pytest.approx(push * dd, rel=1e-9) and p.locks.push.Dp > 0
            assert p.locks.pull.Dp == pytest.approx(-pull * dd, rel=1e-12)
            # The physical problem caps the push: K = D_p(θ_U) within stroke[1].
            assert 0 < p.K <= seg.stroke[1] * (1 + 1e-12)
            # Both tubes lock together (closure), so either may be named, to the last ulp.
            assert (p.locks.push.tube, p.locks.push.mechanism) in (("outer", "tenon-lock"), ("inner", "slit-closure"))
        c = res.summary["segments"][[s.name for s in res.segments].index(r.name)]["chosen"]
        assert c["Dp_for_theta_up"] > 0 and c["Dp_for_theta_down"] < 0
        assert c["Dp_push"] == pytest.approx(r.chosen.K) and c["Dp_pull"] < 0
        assert c["theta_pull_deg"] == pytest.approx(math.degrees(r.chosen.theta_pull))
        assert c["locks"]["pull"]["mechanism"] in ("slit-closure", "tenon-lock")
        assert c["strain_pull_outer"] < c["strain_outer"]


def test_stroke_cap_is_the_push_stroke(nitinol):
    # A short pull stroke does not limit the push lock; a short push stroke does.
    short_pull = dataclasses.replace(nitinol, segments=tuple(
        dataclasses.replace(s, stroke=(-0.5, 2.5)) for s in nitinol.segments))
    seg = short_pull.segments[0]
    form = formulation_for(seg, "physical", 0.02, 0.01)
    assert form.stroke_push == 2.5
    front = trace_front(PairModel(seg, form), min_points=5, max_points=10)
    assert max(p.K for p in front.points) > 2.0          # pushes well past the 0.5 mm pull stroke
    short_push = dataclasses.replace(nitinol, segments=tuple(
        dataclasses.replace(s, stroke=(-2.5, 1.0)) for s in nitinol.segments))
    with pytest.raises(InputError, match=r"push stroke"):
        optimise_checked(short_push, "physical", relaxation=False)


def test_paper_material_is_hard_drawn_and_feasible(results):
    # The paper's "raw 304 stainless steel tubes" are as drawn: the default design optimises.
    res = results["SS304"]
    for r in res.segments:
        assert len(r.front.points) >= 20
        for p in r.front.points:
            assert max(p.strain) <= MATERIALS["SS304"].strain_limit * (1 + 1e-12)
    assert res.summary["checks"]["errors"] == []


def test_strain_per_radian_is_the_shared_strain_model(paper_robot):
    from catr_fab.physics.kinetostatics import spine_strain

    seg = paper_robot.segments[1]
    pm = PairModel(seg, formulation_for(seg, "physical", 0.02, 0.01))
    for tm, tube in ((pm.outer, seg.outer), (pm.inner, seg.inner)):
        for beta in (0.05, 0.5, 2.0, 4.0):
            t = dataclasses.replace(tube, slits=dataclasses.replace(tube.slits, beta=beta))
            assert float(tm.strain_per_radian(beta)) * 1.3 == pytest.approx(spine_strain(t, 1.3, seg.length),
                                                                             rel=1e-14)


def test_relaxation_bound_is_never_below_the_integer_optimum(results, paper_robot):
    """The continuous-N LP bounds the realised K on every front point and on off-front β pairs,
    with and without the caps (rel 1e-7: the LP solver's tolerance)."""
    for material in ("NiTi", "SS304"):
        res = results[material]
        for r, seg in zip(res.segments, res.robot.segments):
            pm = PairModel(seg, r.form)
            uncapped = PairModel(seg, dataclasses.replace(r.form, stroke_push=math.inf,
                                                          strain_limit=(math.inf, math.inf)))
            pts = r.front.points
            betas = [(p.outer.beta, p.inner.beta) for p in pts[:: max(1, len(pts) // 4)]]
            betas += [(0.3, 0.4), (1.0, 2.0), (3.0, 1.5)]
            for model in (pm, uncapped):
                for bo, bi in betas:
                    rel = relaxation_bound(model, bo, bi)
                    if rel["K_integer"] is None:
                        continue
                    assert rel["K_relaxed"] >= rel["K_integer"] * (1 - 1e-7), (material, seg.name, bo, bi)
                    assert rel["integrality_gap"] >= -1e-7


def test_relaxation_uses_the_material_neck_as_cut(paper_robot):
    # β_i = 5.68 rad on the proximal inner tube (R_o = 0.7): with n = 1 the half period
    # h = (2π - β) R_o / 2 is short, so the material neck h - a - d_s ≥ m caps d_s below Table I's
    # 0.06 mm, at d_s = h - a - m (a = d_h / tan 60°; ≈ 0.047 mm; the old l_s - 2a - d_s tan(θ_s/2)
    # would have allowed 0.06).  Continuous N at d_g = 0.3 (the web
    # d_g - d_h ≥ m is slack) gives the density L d_s / (d_s + 0.3).
    seg = paper_robot.segments[0]
    form = formulation_for(seg, "physical", 0.02, 0.01)
    pm = PairModel(seg, dataclasses.replace(form, stroke_push=math.inf, strain_limit=(math.inf, math.inf)))
    beta = 5.68
    h = (TWO_PI - beta) * 0.7 / 2
    ds = h - 0.25 / math.tan(math.radians(60)) - 0.02
    assert 0.03 < ds < 0.06
    rel = relaxation_bound(pm, 0.5, beta)
    assert rel["tube_density_relaxed"]["inner"] == pytest.approx(30 * ds / (ds + 0.3), rel=1e-6)


def test_outputs_have_no_nan_or_infinity(tmp_path, results):
    import json

    from catr_fab.pipeline.optimise_files import write_optimise_outputs

    def walk(x, path="summary"):
        # The summary itself, before the JSON writer turns any stray non-finite into null.
        if isinstance(x, float):
            assert math.isfinite(x), path
        elif isinstance(x, dict):
            for k, v in x.items():
                walk(v, f"{path}.{k}")
        elif isinstance(x, (list, tuple)):
            for k, v in enumerate(x):
                walk(v, f"{path}[{k}]")

    def refuse(token):
        raise AssertionError(f"{token} in summary.json")

    for key in ("paper", "SS304"):
        walk(results[key].summary)
        out = tmp_path / key
        write_optimise_outputs(results[key], out)
        json.loads((out / "summary.json").read_text(), parse_constant=refuse)
        text = (out / "pareto.csv").read_text()
        assert not {"nan", "inf", "-inf"} & set(text.lower().replace(",", " ").split())
    # Stage 1's S_1m answers no ε: None in the front (an empty CSV cell), never NaN.
    front = results["SS304"].segments[0].front
    assert front.eps[0] is None and all(e is None or math.isfinite(e) for e in front.eps)
    assert (tmp_path / "SS304" / "pareto.csv").read_text().splitlines()[1].split(",")[3] == ""


# ------------------------------------------------------------ the FE strain loop (docs/model.md §5.6)


def _fake_fe(k_true):
    """An FE stand-in whose peak strain per curvature is ``k_true`` times the uniform bound's fibre distance."""
    calls = []

    def fe(segment):
        calls.append(segment)
        return {w: {"strain_per_curvature": k_true * float(spine_fibre_distance(
                    segment.tube(w).R_o, segment.tube(w).R_i, segment.tube(w).slits.beta)),
                    "peak": {"feature": "spine root"}, "material": segment.tube(w).material.name}
                for w in ("outer", "inner")}
    return fe, calls


def test_the_fe_loop_raises_k_until_the_chosen_design_is_within_the_limit(paper_robot):
    """With a concentration of 3 the first front (k = 1) overshoots; the second, solved with the
    FE's k, is within the limit at both locks, and the summary says so."""
    robot = dataclasses.replace(paper_robot, segments=paper_robot.segments[:1])
    fe, calls = _fake_fe(3.0)
    res = optimise_robot(with_material(robot, "NiTi"), max_points=8, relaxation=False, strain_fe=fe)
    loop = res.summary["segments"][0]["fe_loop"]
    assert res.summary["segments"][0]["strain_model"] == "fe"
    assert loop["iterations"] == 2 == len(calls)
    assert loop["steps"][0]["k_used"] == [1.0, 1.0] and not loop["steps"][0]["within"]
    assert loop["k"] == pytest.approx([3.0, 3.0], rel=1e-12) and loop["k_used"] == pytest.approx([3.0, 3.0])
    limit = MATERIALS["NiTi"].strain_limit
    for d in ("push", "pull"):
        assert all(e <= limit * (1 + 1e-6) for e in loop["fe_strain_at_locks"][d])
    assert loop["elastic_stroke"] is None    # the stand-in gives none; segment_strain does
    chosen = res.segments[0].chosen
    # the chosen design's strain is k times the uniform bound, and its constraint rows check that
    row = next(c for c in chosen.constraints if c["name"] == "strain.outer")
    assert row["value"] == pytest.approx(chosen.strain[0]) and row["ok"]
    seg = res.robot.segments[0]
    c = float(spine_fibre_distance(seg.outer.R_o, seg.outer.R_i, seg.outer.slits.beta))
    assert chosen.strain[0] == pytest.approx(3.0 * c * chosen.theta_up / seg.length, rel=1e-9)


def test_without_the_fe_the_loop_is_the_uniform_bound(paper_robot):
    robot = dataclasses.replace(paper_robot, segments=paper_robot.segments[:1])
    res = optimise_robot(with_material(robot, "NiTi"), max_points=8, relaxation=False)
    s = res.summary["segments"][0]
    assert s["strain_model"] == "uniform" and s["fe_loop"] is None
    assert any("uniform-curvature bound (k = 1)" in n for n in res.summary["notes"])


def test_a_concentration_no_design_survives_names_the_least_fe_strain(paper_robot):
    robot = dataclasses.replace(paper_robot, segments=paper_robot.segments[:1])
    fe, _ = _fake_fe(40.0)
    with pytest.raises(InputError, match=r"least FE peak strain .* k = 40 outer, 40 inner") as err:
        optimise_robot(with_material(robot, "NiTi"), max_points=8, relaxation=False, strain_fe=fe)
    assert "\n" not in str(err.value)


@pytest.mark.slow
def test_optimise_designs_against_the_fe_strain_for_each_material(tmp_path, capsys):
    """NiTi returns designs whose FE peak strain at both locks, solved again independently from
    the written design.toml, is within 6 %; the two 304 tempers exit 2 with one line naming the
    least FE strain reachable."""
    from catr_fab.io.design_toml import load_design
    from catr_fab.pipeline.fe_runs import stiffness_result

    assert main(["optimise", "-o", str(tmp_path / "niti"), "--material", "NiTi", "--points", "8", "--quiet",
                 "--json"]) == 0
    import json

    summary = json.loads(capsys.readouterr().out)
    assert all(s["strain_model"] == "fe" and 1 <= s["fe_loop"]["iterations"] <= 6 for s in summary["segments"])
    # the locks protect the tubes: the elastic stroke lies beyond both
    assert all(s["fe_loop"]["elastic_stroke"][d]["lock_first"] for s in summary["segments"] for d in ("push", "pull"))
    designed = load_design(tmp_path / "niti" / "design.toml")
    fresh = stiffness_result(designed, cache_dir=False)       # not the optimiser's records: solved again
    for seg in fresh["segments"]:
        for d in ("push", "pull"):
            assert seg["strain_at_lock"][d] <= MATERIALS["NiTi"].strain_limit * (1 + 1e-6), (seg["name"], d)
    for material in ("SS304-spring", "SS304"):
        rc = main(["optimise", "-o", str(tmp_path / material), "--material", material, "--points", "8", "--quiet"])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and "least FE peak strain" in err, err
