"""Multi-segment forward kinematics (docs/model.md §6)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from catr_fab.physics import kinetostatics as K
from catr_fab.errors import InputError
from catr_fab.kinematics.fk import RobotModel, SegmentModel, forward, segment_states, segment_transform
from catr_fab.physics.slit import segment_locks

RNG = np.random.default_rng(20261213)


def Rz(a):
    c, s = math.cos(a), math.sin(a)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def Ry(t):
    c, s = math.cos(t), math.sin(t)
    T = np.eye(4)
    T[0, 0], T[0, 2], T[2, 0], T[2, 2] = c, s, -s, c
    return T


def Tx(x):
    T = np.eye(4)
    T[0, 3] = x
    return T


def Tz(z):
    T = np.eye(4)
    T[2, 3] = z
    return T


def chain(q, theta, alpha, L_b):
    """docs/model.md §6 literally: T_z(q) R_z(α) T_x(r) R_y(θ) T_x(-r) R_z(-α), r = L_b/θ."""
    if theta == 0.0:
        return Tz(q + L_b)
    r = L_b / theta
    return Tz(q) @ Rz(alpha) @ Tx(r) @ Ry(theta) @ Tx(-r) @ Rz(-alpha)


@pytest.fixture(scope="module")
def model(paper_robot):
    return RobotModel.from_design(paper_robot)


@pytest.fixture(scope="module")
def model1(single_robot):
    return RobotModel.from_design(single_robot)


def random_rows(model, m, rng=RNG, q_d_free=False, symmetric=False):
    """Rows uniform in ``model.bounds()``; ``symmetric`` narrows each ``D_p`` to ``±min(-lo, hi)``
    so that ``-D_p`` is in bounds too."""
    lo, hi = model.bounds()
    if symmetric:
        lo, hi = lo.copy(), hi.copy()
        half = np.minimum(-lo[1::3], hi[1::3])
        lo[1::3], hi[1::3] = -half, half
    A = lo + (hi - lo) * rng.random((m, model.n_inputs))
    if q_d_free and model.n_inputs == 6:
        A[:, 3] = np.abs(A[:, 3])
    return A


def homogeneous_fk(model, row):
    """FK by explicit 4x4 products, with the retracted-distal rule applied by hand."""
    T = np.eye(4)
    alpha_prev = None
    for k, s in enumerate(model.segments):
        q, D_p, theta_M = row[3 * k: 3 * k + 3]
        a = K.arc(D_p, theta_M, s.d_o, s.d_i, s.L)
        alpha = float(a.alpha)
        if alpha_prev is not None and q < 0:
            alpha = alpha_prev
        T = T @ chain(q, float(a.theta), alpha, float(a.L_b))
        alpha_prev = alpha
    return T


def test_straight(model):
    rows = np.array([[0.0, 0.0, 1.0, 0.0, 0.0, 2.0], [0.0, 0.0, 0.0, 7.5, 0.0, 3.0], [0.0, 0.0, 0.0, -12.0, 0.0, 0.0]])
    poses = forward(model, rows)
    L_sum = sum(s.L for s in model.segments)
    for row, p, R in zip(rows, poses.positions, poses.rotations):
        np.testing.assert_allclose(p, [0, 0, L_sum + row[0] + row[3]], rtol=0, atol=1e-12)
        np.testing.assert_allclose(R, np.eye(3), rtol=0, atol=1e-15)
    np.testing.assert_allclose(poses.directions, [[0, 0, 1]] * 3, rtol=0, atol=1e-15)


def test_single_segment_equals_eq5(model1):
    A = random_rows(model1, 200)
    s = model1.segments[0]
    poses = forward(model1, A)
    tip = K.tip_position(A[:, 1], A[:, 2], s.d_o, s.d_i, s.L) + np.c_[np.zeros((200, 2)), A[:, 0]]
    np.testing.assert_allclose(poses.positions, tip, rtol=0, atol=1e-12)


def test_matches_explicit_homogeneous_product(model):
    A = random_rows(model, 60)
    A[::3, 3] = -np.abs(A[::3, 3])  # some retracted distal rows
    A[1::7, 1] = 0.0                 # some straight proximal rows
    poses = forward(model, A)
    for row, p, R in zip(A, poses.positions, poses.rotations):
        T = homogeneous_fk(model, row)
        np.testing.assert_allclose(p, T[:3, 3], rtol=0, atol=1e-11)  # mm; round-off of 4x4 products
        np.testing.assert_allclose(R, T[:3, :3], rtol=0, atol=1e-13)


def test_segment_transform_matches_chain():
    for _ in range(50):
        q, theta, alpha, L_b = RNG.uniform(-5, 5), RNG.uniform(1e-3, 5), RNG.uniform(0, 7), RNG.uniform(20, 40)
        R, p = segment_transform(q, theta, alpha, L_b)
        T = chain(q, theta, alpha, L_b)
        np.testing.assert_allclose(R, T[:3, :3], rtol=0, atol=1e-14)
        np.testing.assert_allclose(p, T[:3, 3], rtol=0, atol=1e-11)
    R, p = segment_transform(2.0, 0.0, 1.0, 30.0)
    np.testing.assert_allclose(R, np.eye(3), atol=0)
    np.testing.assert_allclose(p, [0, 0, 32.0], atol=0)


def test_rotations_orthonormal(model):
    A = random_rows(model, 500)
    R = forward(model, A).rotations
    np.testing.assert_allclose(np.einsum("mji,mjk->mik", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-13)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-13)


def test_closing_rz_minus_alpha_convention(model):
    """Two segments with α_d = α_p compose to R_z(α) R_y(θ_p + θ_d) R_z(-α) (docs/model.md §6 decision)."""
    for _ in range(20):
        theta_M = RNG.uniform(0, 2 * math.pi)
        Dp_p, Dp_d = RNG.uniform(0.1, 2.5), RNG.uniform(0.1, 2.5)  # both pushed: Psi = 0 for both
        row = np.array([0.0, Dp_p, theta_M, 4.0, Dp_d, theta_M])
        sp, sd = model.segments
        th = Dp_p / (sp.d_o + sp.d_i) + Dp_d / (sd.d_o + sd.d_i)
        R = forward(model, row).rotations[0]
        expected = (Rz(theta_M) @ Ry(th) @ Rz(-theta_M))[:3, :3]
        np.testing.assert_allclose(R, expected, atol=1e-13)
        # The pointing direction stays in the common bending plane.
        n = R[:, 2]
        np.testing.assert_allclose(n[1] * math.cos(theta_M) - n[0] * math.sin(theta_M), 0.0, atol=1e-13)
    # Without the closing R_z(-α) the same inputs would twist the distal plane: the paper's chain
    # omits it, so pin that we differ from it whenever α ≠ 0.
    theta_M = 1.0
    row = np.array([0.0, 1.0, theta_M, 4.0, 1.0, theta_M])
    sp, sd = model.segments
    ap = K.arc(1.0, theta_M, sp.d_o, sp.d_i, sp.L)
    ad = K.arc(1.0, theta_M, sd.d_o, sd.d_i, sd.L)
    r_p, r_d = float(ap.L_b / ap.theta), float(ad.L_b / ad.theta)
    no_close = (Tz(0) @ Rz(theta_M) @ Tx(r_p) @ Ry(float(ap.theta)) @ Tx(-r_p)
                @ Tz(4.0) @ Rz(theta_M) @ Tx(r_d) @ Ry(float(ad.theta)) @ Tx(-r_d))
    assert np.abs(forward(model, row).positions[0] - no_close[:3, 3]).max() > 1e-3


def test_push_pull_near_symmetry(model1, model):
    """(θ_M + π, -D_p) bends the same way; only L_b differs (pushed d_o vs pulled d_i, Eq. 4).

    Within the locks on both sides (the pull lock is nearer than the push one), where no
    saturation breaks the symmetry."""
    A = random_rows(model1, 100, symmetric=True)
    B = A.copy()
    B[:, 1] = -A[:, 1]
    B[:, 2] = A[:, 2] + math.pi
    pa, pb = forward(model1, A), forward(model1, B)
    np.testing.assert_allclose(pa.rotations, pb.rotations, atol=1e-13)
    s = model1.segments[0]
    La = K.arc(A[:, 1], 0.0, s.d_o, s.d_i, s.L).L_b
    Lb = K.arc(B[:, 1], 0.0, s.d_o, s.d_i, s.L).L_b
    # With q = 0 (the proximal translation range is [0, 0]) the tip scales with L_b.
    assert np.all(A[:, 0] == 0)
    np.testing.assert_allclose(pb.positions, pa.positions * (Lb / La)[:, None], rtol=1e-12, atol=1e-12)
    # And the difference is real: d_o ≠ d_i, so the positions do differ.
    bent = np.abs(A[:, 1]) > 0.1
    assert np.all(np.linalg.norm(pa.positions - pb.positions, axis=1)[bent] > 1e-4)

    # Two segments (distal extended): rotations equal, each segment's vector scales by its ratio.
    A = random_rows(model, 50, q_d_free=True, symmetric=True)
    B = A.copy()
    B[:, [1, 4]] = -A[:, [1, 4]]
    B[:, [2, 5]] = A[:, [2, 5]] + math.pi
    pa, pb = forward(model, A), forward(model, B)
    np.testing.assert_allclose(pa.rotations, pb.rotations, atol=1e-12)
    sp, sd = model.segments
    for row_a, row_b, p in zip(A, B, pb.positions):
        Rp, tp = segment_transform(0.0, *_state(sp, row_a[1], row_a[2]))
        _, td = segment_transform(0.0, *_state(sd, row_a[4], row_a[5]))
        kp = _L_b(sp, row_b[1]) / _L_b(sp, row_a[1])
        kd = _L_b(sd, row_b[4]) / _L_b(sd, row_a[4])
        expected = kp * tp + row_a[0] * np.array([0, 0, 1]) + Rp @ (kd * td + [0, 0, row_a[3]])
        np.testing.assert_allclose(p, expected, rtol=0, atol=1e-11)


def _state(s, D_p, theta_M):
    a = K.arc(D_p, theta_M, s.d_o, s.d_i, s.L)
    return a.theta, a.alpha, a.L_b


def _L_b(s, D_p):
    return float(K.arc(D_p, 0.0, s.d_o, s.d_i, s.L).L_b)


def test_retracted_distal_locks_alpha(model):
    A = random_rows(model, 100)
    A[:, 3] = -np.abs(A[:, 3]) - 1e-3
    (qp, thp, ap, Lp), (qd, thd, ad, Ld) = segment_states(model, A)
    np.testing.assert_array_equal(ad, ap)
    # theta_M^d is ignored while retracted.
    B = A.copy()
    B[:, 5] = RNG.uniform(0, 2 * math.pi, 100)
    np.testing.assert_allclose(forward(model, A).positions, forward(model, B).positions, atol=0)
    # q_d = 0 frees it again (docs/model.md §6: alpha_d free when q_d >= 0).
    C = A.copy()
    C[:, 3] = 0.0
    C[:, 4] = np.abs(C[:, 4]) + 0.1
    _, (_, _, ad0, _) = segment_states(model, C)
    np.testing.assert_allclose(ad0, C[:, 5], atol=0)


def test_vectorised_equals_row_by_row(model):
    A = random_rows(model, 40)
    A[::4, 3] *= -1
    poses = forward(model, A)
    for k, row in enumerate(A):
        one = forward(model, row)
        np.testing.assert_allclose(one.positions[0], poses.positions[k], atol=0)
        np.testing.assert_allclose(one.rotations[0], poses.rotations[k], atol=0)


def test_bad_rows(model):
    with pytest.raises(InputError, match="6 columns"):
        forward(model, np.zeros((3, 5)))


def test_model_roundtrip(model):
    again = RobotModel.from_dict(model.to_dict())
    assert again == model
    assert [(s.Dp_pull, s.Dp_push) for s in again.segments] == [(s.Dp_pull, s.Dp_push) for s in model.segments]
    with pytest.raises(InputError):
        RobotModel.from_dict({"segments": [{"name": "x"}]})


@pytest.mark.parametrize("field", ["Dp_pull", "Dp_push", "stroke"])
def test_model_missing_field_is_named(model, field):
    data = model.to_dict()
    del data["segments"][1][field]
    with pytest.raises(InputError, match=rf"segments\[1\] lacks field\(s\) {field}\b"):
        RobotModel.from_dict(data)


def test_model_malformed_field_is_named(model):
    data = model.to_dict()
    data["segments"][0]["Dp_push"] = "far"
    with pytest.raises(InputError, match=r"segments\[0\]\.Dp_push = 'far' is not a number"):
        RobotModel.from_dict(data)
    data = model.to_dict()
    data["segments"][0]["stroke"] = [-2.5]
    with pytest.raises(InputError, match=r"segments\[0\]\.stroke = \[-2.5\] is not a \[min, max\] pair"):
        RobotModel.from_dict(data)


# ------------------------------------------------------------------- segment locks (§3.4)


def test_model_carries_the_locks_of_the_design(paper_robot, model):
    """SegmentModel's lock actuations are segment_locks' Dp_range, pull < 0 < push."""
    for seg, s in zip(paper_robot.segments, model.segments):
        assert (s.Dp_pull, s.Dp_push) == segment_locks(seg).Dp_range
        assert s.Dp_pull < 0.0 < s.Dp_push
    with pytest.raises(InputError, match="Dp_pull = 0.5 mm must be < 0"):
        SegmentModel("x", 0.6, 0.5, 30.0, (-2.5, 2.5), (0.0, 0.0), (0.0, 1.0), 0.5, 4.0)
    with pytest.raises(InputError, match="Dp_push = 0 mm must be > 0"):
        SegmentModel("x", 0.6, 0.5, 30.0, (-2.5, 2.5), (0.0, 0.0), (0.0, 1.0), -1.0, 0.0)


def test_bounds_are_stroke_cut_by_the_locks(paper_robot, model):
    lo, hi = model.bounds()
    for j, (seg, s) in enumerate(zip(paper_robot.segments, model.segments)):
        locks = segment_locks(seg)
        assert lo[3 * j + 1] == max(seg.stroke[0], locks.pull.Dp)
        assert hi[3 * j + 1] == min(seg.stroke[1], locks.push.Dp)
        # the paper design: pull-lock-limited below (|Dp_pull| < 2.5 mm), stroke-limited above
        assert lo[3 * j + 1] == locks.pull.Dp and hi[3 * j + 1] == seg.stroke[1]


def test_fk_beyond_a_lock_is_the_locked_pose(model):
    """Past a lock the segment stops bending: the pose is exactly that at the lock's Dp."""
    sp, sd = model.segments
    beyond = np.array([
        [0.0, sp.Dp_pull - 0.4, 0.7, 3.0, 1.0, 2.0],    # proximal pulled past its lock
        [0.0, -10.0, 0.7, 3.0, 1.0, 2.0],               # far past it
        [0.0, 1.0, 0.7, 3.0, sd.Dp_pull - 0.1, 2.0],    # distal pulled past its lock
        [0.0, sp.Dp_push + 1.0, 0.7, -5.0, sd.Dp_push + 2.0, 2.0],  # both pushed past (beyond the stroke)
    ])
    at_lock = beyond.copy()
    at_lock[:, 1] = np.clip(beyond[:, 1], sp.Dp_pull, sp.Dp_push)
    at_lock[:, 4] = np.clip(beyond[:, 4], sd.Dp_pull, sd.Dp_push)
    a, b = forward(model, beyond), forward(model, at_lock)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.rotations, b.rotations)
    assert a.locked.tolist() == [True] * 4 and b.locked.tolist() == [False] * 4
    inside = random_rows(model, 50)
    assert not forward(model, inside).locked.any()


def test_locked_proximal_bends_by_the_lock_angle(model1, single_robot):
    """Closed form: pulled past its lock a segment bends by θ_pull toward the inner spine,
    n = (-sin θ_pull, 0, cos θ_pull) at θ_M = 0 (Psi = π), tip at Eq. 5 with D_p = Dp_pull."""
    seg = single_robot.segments[0]
    locks = segment_locks(seg)
    s = model1.segments[0]
    po = forward(model1, np.array([[0.0, locks.pull.Dp - 0.5, 0.0], [0.0, locks.pull.Dp, 0.0]]))
    th = locks.pull.theta
    np.testing.assert_allclose(po.directions, [[-math.sin(th), 0.0, math.cos(th)]] * 2, atol=1e-14)
    L_b = s.L - abs(locks.pull.Dp) + th * s.d_i  # Eq. 4, pulled: L_i + θ d_i
    tip = L_b / th * np.array([-(1 - math.cos(th)), 0.0, math.sin(th)])
    np.testing.assert_allclose(po.positions, [tip, tip], atol=1e-12)
    assert po.locked.tolist() == [True, False]


def test_cli_fk_json_reports_locked_per_pose(tmp_path, capsys, model):
    """``catr-fab fk --json --limit lock``: {"poses": [{"x", "y", "z", "nx", "ny", "nz", "locked",
    "yields"}]}, the locked pose equal to the one at the lock; a stderr line names the locked rows."""
    import json

    from catr_fab.cli import main

    sp = model.segments[0]
    A = np.array([[0.0, 1.0, 0.3, 2.0, -1.0, 1.0],
                  [0.0, -2.5, 0.3, 2.0, -1.0, 1.0],      # proximal pulled past its -1.902 mm lock
                  [0.0, sp.Dp_pull, 0.3, 2.0, -1.0, 1.0]])  # exactly at it: not beyond
    csv = tmp_path / "a.csv"
    csv.write_text("q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n" + "\n".join(",".join(repr(float(x)) for x in r) for r in A) + "\n")
    assert main(["fk", "--inputs", str(csv), "--json", "--limit", "lock"]) == 0
    cap = capsys.readouterr()
    poses = json.loads(cap.out)["poses"]
    assert [set(p) for p in poses] == [{"x", "y", "z", "nx", "ny", "nz", "locked", "yields"}] * 3
    assert [p["locked"] for p in poses] == [False, True, False]
    assert [poses[1][k] for k in "xyz"] == [poses[2][k] for k in "xyz"]
    assert "1 row(s) drive a segment beyond its lock (rows 1)" in cap.err


# ------------------------------------------------------------------ the elastic limit


def test_the_elastic_limit_bounds_the_pose_and_flags_the_rows_that_yield(model):
    """Under ``elastic`` a row beyond a segment's elastic stroke gets the pose at the stroke and
    ``yields``; under ``lock`` the same row keeps its pose (within the locks) and still yields."""
    strokes = {"proximal": {"push": {"Dp": 0.5}, "pull": {"Dp": -0.5}}, "distal": None}
    elastic = model.with_elastic(strokes)
    lock = model.with_elastic(strokes, "lock")
    A = np.array([[0.0, 2.5, 0.3, 0.0, 1.0, 0.0],     # beyond the elastic stroke, within the lock
                  [0.0, 0.5, 0.3, 0.0, 1.0, 0.0],     # exactly at it: not beyond
                  [0.0, -0.2, 0.3, 0.0, 3.0, 0.0]])   # the distal segment's stroke is not known
    e, k = forward(elastic, A), forward(lock, A)
    assert e.yields.tolist() == [True, False, False] == k.yields.tolist()
    np.testing.assert_array_equal(e.positions[0], e.positions[1])
    np.testing.assert_array_equal(k.positions[0], forward(model, A[:1]).positions[0])
    assert not np.allclose(k.positions[0], k.positions[1])
    assert not e.locked.any() and forward(model, A).yields is None
    # the IK's and the workspace's box: the elastic stroke inside the locks and the stroke
    lo, hi = elastic.bounds()
    assert (lo[1], hi[1]) == (-0.5, 0.5)
    assert (lo[4], hi[4]) == (model.bounds()[0][4], model.bounds()[1][4])


def test_the_elastic_stroke_survives_kinematics_json(model):
    m = model.with_elastic({"proximal": {"push": {"Dp": 0.5}, "pull": {"Dp": -0.4}}, "distal": None})
    back = RobotModel.from_dict(json.loads(json.dumps(m.to_dict())))
    assert back == m and back.limit == "elastic" and back.segments[0].Dp_elastic == (-0.4, 0.5)
    with pytest.raises(InputError, match="Dp_elastic"):
        RobotModel.from_dict({**m.to_dict(), "segments": [{**m.to_dict()["segments"][0], "Dp_elastic": [0.4, 0.5]}]})
    with pytest.raises(InputError, match="limit"):
        RobotModel(model.segments, "plastic")
