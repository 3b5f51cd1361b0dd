"""Inverse kinematics (docs/model.md §6) and the analytic Jacobian: fast solver, branches, GA baseline.

Targets are made by forward kinematics of random in-range inputs, so they are reachable by
construction; the checks measure the solution by FK again (independent of the solver).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from catr_fab import tolerances
from catr_fab.errors import InputError
from catr_fab.kinematics.ga import solve_ga
from catr_fab.kinematics.ik import FastIK, line_path, solve_fast
from catr_fab.kinematics.jacobian import pose_jacobian
from catr_fab.kinematics.fk import RobotModel, forward

#: The issue's acceptance bar (1 µm, 0.01°).
BAR_POS = 1e-3
BAR_DIR = math.radians(0.01)


@pytest.fixture(scope="module")
def model(paper_robot):
    return RobotModel.from_design(paper_robot)


@pytest.fixture(scope="module")
def solver(model):
    return FastIK(model, table_size=12000)


def _random_inputs(model, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = model.bounds()
    return lo + (hi - lo) * rng.random((n, lo.size))


def _angle(a, b):
    return 2.0 * np.arcsin(np.clip(0.5 * np.linalg.norm(a - b, axis=-1), 0.0, 1.0))


# ------------------------------------------------------------------------------ Jacobian


def test_jacobian_matches_central_differences(model):
    A = _random_inputs(model, 80, 1)
    A[:, 1] = np.where(np.abs(A[:, 1]) < 1e-3, 0.5, A[:, 1])  # away from the L_b kink at D_p = 0
    A[:, 4] = np.where(np.abs(A[:, 4]) < 1e-3, 0.5, A[:, 4])
    A[:, 3] = np.where(np.abs(A[:, 3]) < 1e-3, 1.0, A[:, 3])  # away from the q_d = 0 branch jump
    pj = pose_jacobian(model, A)
    po = forward(model, A)
    np.testing.assert_allclose(pj.positions, po.positions, atol=1e-12)
    np.testing.assert_allclose(pj.directions, po.directions, atol=1e-14)
    h = 1e-6
    for i in range(6):
        Ap, Am = A.copy(), A.copy()
        Ap[:, i] += h
        Am[:, i] -= h
        fp, fm = forward(model, Ap), forward(model, Am)
        # central differences: truncation ~h² |f'''| ≈ 1e-10 plus round-off ~1e-16·60/h ≈ 1e-8
        np.testing.assert_allclose(pj.J[:, :3, i], (fp.positions - fm.positions) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(pj.J[:, 3:, i], (fp.directions - fm.directions) / (2 * h), atol=1e-7)


def test_jacobian_three_segments_retracted_chain(model):
    """Central differences on a 3-segment chain with both later segments retracted: the
    θ_M^1 column carries all three planes, the others are zero."""
    import dataclasses

    s0, s1 = model.segments
    three = RobotModel((s0, s1, dataclasses.replace(s1, name="third")))
    A = _random_inputs(three, 30, 8)
    A[:, 3] = -np.abs(A[:, 3]) - 1.0
    A[:, 6] = -np.abs(A[:, 6]) - 1.0
    for i in (1, 4, 7):
        A[:, i] = np.where(np.abs(A[:, i]) < 1e-3, 0.5, A[:, i])
    pj = pose_jacobian(three, A)
    h = 1e-6
    for i in range(9):
        Ap, Am = A.copy(), A.copy()
        Ap[:, i] += h
        Am[:, i] -= h
        fp, fm = forward(three, Ap), forward(three, Am)
        np.testing.assert_allclose(pj.J[:, :3, i], (fp.positions - fm.positions) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(pj.J[:, 3:, i], (fp.directions - fm.directions) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(pj.J[:, :, [5, 8]], 0.0, atol=0.0)


def test_scalar_kernel_equals_vector_kernel(model):
    """The flat one-row kernel used by the LM is the vectorised one, also on a 3-segment chain
    with two retracted segments in a row (α_3 = α_2 = α_1)."""
    import dataclasses

    from catr_fab.kinematics.jacobian import chain_constants, kernel_scalar

    s0, s1 = model.segments
    three = RobotModel((s0, s1, dataclasses.replace(s1, name="third")))
    for m, seed in ((model, 4), (three, 5)):
        A = _random_inputs(m, 60, seed)
        A[:10, 1] = 0.0  # straight proximal
        A[10:20, 3::3] = -5.0  # every later segment retracted
        pj = pose_jacobian(m, A)
        c = chain_constants(m)
        for r in range(A.shape[0]):
            P, n, cols = kernel_scalar(c, [float(v) for v in A[r]])
            np.testing.assert_allclose(P, pj.positions[r], atol=1e-12)
            np.testing.assert_allclose(n, pj.directions[r], atol=1e-14)
            np.testing.assert_allclose(np.array(cols).T, pj.J[r], atol=1e-11)


def test_jacobian_straight_is_finite(model):
    """Straight segments (s = 0) use the series: finite, and the D_p column bends toward +x."""
    pj = pose_jacobian(model, np.array([0.0, 0.0, 0.0, 5.0, 0.0, 0.0]))
    assert np.all(np.isfinite(pj.J))
    # d n / d D_p^p at straight: rotation about +y by ds = dD/c → dn = (1/c, 0, 0)
    c = model.segments[0].d_o + model.segments[0].d_i
    np.testing.assert_allclose(pj.J[0, 3:, 1], [1.0 / c, 0.0, 0.0], atol=1e-12)


def test_retracted_distal_theta_column_is_zero(model):
    pj = pose_jacobian(model, np.array([0.0, 1.0, 0.3, -5.0, 1.5, 2.0]))
    np.testing.assert_allclose(pj.J[0, :, 5], 0.0, atol=0.0)


def test_jacobian_beyond_a_lock_is_the_saturated_one(model):
    """Past a lock the pose does not move with D_p (docs/model.md §3.4): that column is zero,
    the pose is forward()'s, and the other columns are those at the lock."""
    sp, sd = model.segments
    row = np.array([0.0, sp.Dp_pull - 0.3, 0.4, 3.0, sd.Dp_push + 0.5, 1.1])
    at = row.copy()
    at[1], at[4] = sp.Dp_pull, sd.Dp_push
    pj, pa = pose_jacobian(model, row), pose_jacobian(model, at)
    po = forward(model, row)
    np.testing.assert_allclose(pj.positions, po.positions, atol=1e-12)
    np.testing.assert_array_equal(pj.J[0, :, [1, 4]], 0.0)
    np.testing.assert_array_equal(pj.J[0, :, [0, 2, 3, 5]], pa.J[0, :, [0, 2, 3, 5]])
    assert np.abs(pa.J[0, :, [1, 4]]).max() > 0.1  # at the lock (inside derivative) it is not zero


# ------------------------------------------------------------------------------ fast IK


def test_cold_random_targets(model, solver):
    A = _random_inputs(model, 80, 7)
    po = forward(model, A)
    res = solver.solve(po.positions, po.directions)
    assert res.reachable.mean() >= 0.99
    got = forward(model, res.A)
    ok = res.reachable
    assert np.all(np.linalg.norm(got.positions - po.positions, axis=1)[ok] <= BAR_POS)
    assert np.all(_angle(got.directions, po.directions)[ok] <= BAR_DIR)
    # the reported errors are the measured ones
    np.testing.assert_allclose(res.position_error, np.linalg.norm(got.positions - po.positions, axis=1),
                               atol=1e-9)
    lo, hi = model.bounds()
    assert np.all(res.A >= lo - 1e-12) and np.all(res.A <= hi + 1e-12)


def test_batch_equals_quality_of_sequential(model, solver):
    A = _random_inputs(model, 60, 11)
    po = forward(model, A)
    res = solver.solve_batch(po.positions, po.directions)
    assert res.reachable.mean() >= 0.99
    got = forward(model, res.A)
    assert np.all(np.linalg.norm(got.positions - po.positions, axis=1)[res.reachable] <= BAR_POS)


def test_warm_path(model, solver):
    rng = np.random.default_rng(3)
    lo, hi = model.bounds()
    W = lo + (hi - lo) * rng.random((4, 6))
    t = np.linspace(0, 3, 60)
    A = np.column_stack([np.interp(t, np.arange(4), W[:, i]) for i in range(6)])
    po = forward(model, A)
    res = solver.solve(po.positions, po.directions, path=True)
    assert res.reachable.all()
    # warm starts need few iterations: median ≤ 6 LM steps (cold ones take ~10–30)
    assert np.median(res.iterations) <= 6


@pytest.mark.parametrize("row", [
    [0.0, 1.2, 0.4, 4.0, -1.0, 2.0],   # extended, proximal pushed, distal pulled
    [0.0, -1.2, 0.4 + math.pi, 4.0, 1.0, 2.0 + math.pi],  # the (θ_M + π, -D_p) twins
    [0.0, -2.0, 5.0, -12.0, 2.2, 1.0],  # retracted distal: α_d = α_p
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],     # straight, on the axis
])
def test_branches(model, solver, row):
    po = forward(model, np.array(row))
    x, pe, de, ok, _ = solver.solve_one(po.positions[0], po.directions[0])
    assert ok
    got = forward(model, x)
    assert np.linalg.norm(got.positions[0] - po.positions[0]) <= BAR_POS
    assert _angle(got.directions[0], po.directions[0]) <= BAR_DIR


def test_retracted_solution_reports_consistent_theta(model, solver):
    """A retracted solution's θ_M^d is the one its locked α implies, so q_d → 0 is continuous."""
    po = forward(model, np.array([0.0, 1.0, 1.0, -3.0, -1.5, 0.0]))
    x, *_ = solver.solve_one(po.positions[0], po.directions[0])
    if x[3] < 0:
        x0 = x.copy()
        x0[3] = 0.0
        # at q_d = 0 the distal base moves forward by |q_d|; the bending planes must agree
        a = forward(model, x0).rotations[0]
        b = forward(model, x).rotations[0]
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_position_only_targets(model, solver):
    A = _random_inputs(model, 30, 5)
    po = forward(model, A)
    res = solver.solve(po.positions)
    assert res.reachable.all()
    assert np.all(np.isnan(res.direction_error))
    assert np.all(res.position_error <= BAR_POS)


def test_unreachable_returns_closest_and_says_so(model, solver):
    far = np.array([[0.0, 0.0, 200.0]])
    res = solver.solve(far, np.array([[0.0, 0.0, 1.0]]))
    assert not res.reachable[0]
    # the closest pose: straight and fully extended, z = L_p + L_d + q_d,max = 70 mm
    z_max = sum(s.L for s in model.segments) + model.segments[1].translation[1]
    assert res.position_error[0] == pytest.approx(200.0 - z_max, abs=1e-3)
    lo, hi = model.bounds()
    assert np.all(res.A >= lo - 1e-12) and np.all(res.A <= hi + 1e-12)


def test_a_target_kilometres_away_is_unreachable_not_an_error(model, solver):
    """Finite but absurd targets (their squared distances overflow) still get the closest pose."""
    far = np.array([[1e300, 0.0, 0.0], [0.0, -1e200, 50.0]])
    res = solver.solve(far)
    assert not res.reachable.any()
    assert np.all(np.isfinite(res.position_error))
    assert res.position_error[0] == pytest.approx(1e300, rel=1e-12)
    lo, hi = model.bounds()
    assert np.all(res.A >= lo - 1e-12) and np.all(res.A <= hi + 1e-12)


def test_single_segment_design(single_robot):
    m1 = RobotModel.from_design(single_robot)
    A = _random_inputs(m1, 20, 2)
    po = forward(m1, A)
    res = solve_fast(m1, po.positions, po.directions, table_size=3000)
    assert res.reachable.all()


def test_bad_direction_is_input_error(solver):
    with pytest.raises(InputError, match="unit vector"):
        solver.solve(np.array([[0.0, 0.0, 60.0]]), np.array([[0.0, 0.0, 2.0]]))


def test_line_path_six_points_solved(model, solver):
    """Fig. 10: six points on a line, each warm-started from the previous."""
    a = forward(model, np.array([0.0, 1.5, 0.0, 5.0, 1.5, 0.0])).positions[0]
    b = forward(model, np.array([0.0, 1.5, 1.0, 5.0, 1.5, 1.0])).positions[0]
    pts = line_path(a, b, 6)
    np.testing.assert_allclose(pts[0], a)
    np.testing.assert_allclose(pts[-1], b)
    res = solver.solve(pts, path=True)
    assert res.reachable.all()


# ------------------------------------------------------------- lock bounds (docs/model.md §3.4)


@pytest.fixture(scope="module")
def lock_targets(model):
    """1,000 seeded targets (positions, directions, count per kind): a third FK of in-bound
    inputs (reachable), a third FK of a lock-free copy of the model with every D_p between the
    stroke's end and the pull lock (poses only a D_p past the lock would give), a third random
    points in a 160 × 160 × 140 mm box pointing +z (mostly unreachable)."""
    import dataclasses

    rng = np.random.default_rng(20261215)
    lo, hi = model.bounds()
    k = 333
    A = lo + (hi - lo) * rng.random((k, lo.size))
    free = RobotModel(tuple(dataclasses.replace(s, Dp_pull=-100.0, Dp_push=100.0) for s in model.segments))
    B = lo + (hi - lo) * rng.random((k, lo.size))
    for j, s in enumerate(model.segments):
        B[:, 3 * j + 1] = s.stroke[0] + (s.Dp_pull - s.stroke[0]) * rng.random(k)
    box = rng.uniform([-80.0, -80.0, -40.0], [80.0, 80.0, 100.0], (1000 - 2 * k, 3))
    pa, pb = forward(model, A), forward(free, B)
    P = np.vstack([pa.positions, pb.positions, box])
    N = np.vstack([pa.directions, pb.directions, np.tile([0.0, 0.0, 1.0], (box.shape[0], 1))])
    return P, N, k


def _assert_within_lock_bounds(model, res):
    lo, hi = model.bounds()
    for j, s in enumerate(model.segments):
        assert lo[3 * j + 1] == max(s.stroke[0], s.Dp_pull) and hi[3 * j + 1] == min(s.stroke[1], s.Dp_push)
        D = res.A[:, 3 * j + 1]
        assert np.all(D >= lo[3 * j + 1]) and np.all(D <= hi[3 * j + 1]), (D.min(), D.max())
    assert not forward(model, res.A).locked.any()


def test_fast_batch_never_leaves_the_lock_bounds(model, solver, lock_targets):
    P, N, k = lock_targets
    res = solver.solve_batch(P, N)
    _assert_within_lock_bounds(model, res)
    assert res.reachable[:k].mean() >= 0.99  # the in-bound third is still solved
    assert not res.reachable[k:].all()       # and the locks do remove poses


def test_fast_sequential_never_leaves_the_lock_bounds(model, lock_targets):
    """The scalar LM path (one target at a time, cold and warm); one candidate per target keeps
    the 1,000 solves to seconds — the bounds do not depend on how many starts are tried."""
    P, N, k = lock_targets
    small = FastIK(model, table_size=4000, candidates=1, max_iter=15)
    _assert_within_lock_bounds(model, small.solve(P, N))
    _assert_within_lock_bounds(model, small.solve(P[::5], path=True))


def test_ga_never_leaves_the_lock_bounds(model, lock_targets):
    """GA on the same 1,000 targets, two generations (the bounds are the GA's variable bounds;
    sampling, crossover and mutation each run)."""
    P, N, k = lock_targets
    _assert_within_lock_bounds(model, solve_ga(model, P, N, pop_size=12, elites=6, generations=2))


# ---------------------------------------------------------------------------- GA baseline


def test_ga_baseline_runs_in_bounds_and_is_deterministic(model):
    A = _random_inputs(model, 2, 9)
    po = forward(model, A)
    r1 = solve_ga(model, po.positions, po.directions, seed=4)
    r2 = solve_ga(model, po.positions, po.directions, seed=4)
    np.testing.assert_array_equal(r1.A, r2.A)
    lo, hi = model.bounds()
    assert np.all(r1.A >= lo - 1e-12) and np.all(r1.A <= hi + 1e-12)
    assert np.all(np.isfinite(r1.position_error))
    # 400 evaluations find the neighbourhood, not the point: error well under the robot's reach
    assert np.all(r1.position_error < 70.0)
    assert r1.method == "ga" and np.all(r1.iterations == 400)


def test_result_rows_have_spec_keys(model, solver):
    po = forward(model, np.array([0.0, 1.0, 0.0, 2.0, 1.0, 0.0]))
    rows = solver.solve(po.positions, po.directions).rows()
    assert set(rows[0]) >= {"q_p", "Dp_p", "thetaM_p", "q_d", "Dp_d", "thetaM_d",
                            "position_error", "direction_error", "seconds"}
    assert tolerances.IK_POSITION <= BAR_POS


def test_limited_rotation_and_active_translation_stay_in_bounds(model):
    """Non-full-turn θ_M ranges are bounds (no wrap, no rotation symmetry) and q_p can be free."""
    import dataclasses

    s0, s1 = model.segments
    m2 = RobotModel((dataclasses.replace(s0, translation=(0.0, 20.0), rotation=(0.0, 3.0)),
                     dataclasses.replace(s1, rotation=(1.0, 4.0))))
    solver = FastIK(m2, table_size=8000)
    assert not solver.symmetric and solver.free.all()
    A = _random_inputs(m2, 40, 21)
    po = forward(m2, A)
    lo, hi = m2.bounds()
    for res in (solver.solve(po.positions, po.directions), solver.solve_batch(po.positions, po.directions)):
        assert res.reachable.mean() >= 0.95
        assert np.all(res.A >= lo - 1e-12) and np.all(res.A <= hi + 1e-12)
        got = forward(m2, res.A)
        assert np.all(np.linalg.norm(got.positions - po.positions, axis=1)[res.reachable] <= BAR_POS)
