"""Workspace volume (two methods) and spherical-cap dexterity (docs/model.md §6), against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from catr_fab.errors import InputError
from catr_fab.kinematics.fk import RobotModel, forward
from catr_fab.kinematics.workspace import (
    _dex_from,
    _fibonacci,
    _shifts6,
    alpha_volume,
    angle_limited_model,
    angle_limited_volume,
    dexterity,
    hull_volume,
    projections,
    sample_inputs,
    sample_tips,
    voxel_volume,
    volumes,
    workspace_volumes,
)
from catr_fab.validation.workspace import (
    PAPER_VOLUME_CM3,
    paper_angle_limited_volume,
    paper_angles,
    paper_workspace_volumes,
)


@pytest.fixture(scope="module")
def model(paper_robot):
    return RobotModel.from_design(paper_robot)


def _ball(n, r, seed=0):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    return v * r * rng.random(n)[:, None] ** (1 / 3)


def test_hull_of_a_ball():
    P = _ball(200_000, 10.0)
    # hull of n uniform points in a ball: deficit ∝ n^(-2/3) (Rényi–Sulanke), ≈ 1 % at 200k
    assert hull_volume(P) == pytest.approx(4 / 3 * math.pi * 1000, rel=2e-2)
    assert hull_volume(P) < 4 / 3 * math.pi * 1000  # a hull of inside points is smaller


def test_voxel_volume_of_a_box_and_its_holes():
    g = np.arange(0.25, 10, 0.5)  # centres of 0.5 mm voxels filling [0, 10]³
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    P = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    # voxels that tile the box exactly: count the boundary ones whole
    v, count = voxel_volume(P, 0.5, close=False, fill=False, boundary_weight=1.0)
    assert count == 20**3 and v == pytest.approx(1000.0, rel=1e-12)
    v_half, _ = voxel_volume(P, 0.5, close=False, fill=False)
    assert v_half == pytest.approx(1000.0 - 0.5 * (20**3 - 18**3) * 0.125, rel=1e-12)
    # remove an interior block of samples: raw occupancy sees a hole, closing+filling does not
    hole = np.all((P > 4) & (P < 6), axis=1)
    v_raw, _ = voxel_volume(P[~hole], 0.5, close=False, fill=False, boundary_weight=1.0)
    v_fill, _ = voxel_volume(P[~hole], 0.5, close=True, fill=True, boundary_weight=1.0)
    assert v_raw == pytest.approx(1000.0 - 8.0, rel=1e-12)
    assert v_fill == pytest.approx(1000.0, rel=1e-12)


def test_numpy_morphology_equals_scipy_ndimage():
    """The build's scipy-free closing/erosion are ndimage's with the default cross element."""
    from scipy import ndimage

    rng = np.random.default_rng(0)
    g = np.zeros((20, 20, 20), bool)
    g[2:-2, 2:-2, 2:-2] = rng.random((16, 16, 16)) < 0.7
    np.testing.assert_array_equal(_shifts6(g, np.logical_and), ndimage.binary_erosion(g))
    closed = _shifts6(_shifts6(g, np.logical_or), np.logical_and) | g
    np.testing.assert_array_equal(closed, ndimage.binary_closing(g) | g)


def test_voxel_of_a_ball_converges_to_the_ball():
    P = _ball(400_000, 10.0, seed=1)
    v = volumes(P, spv=50)
    # voxel edge 0.8 mm on a 10 mm ball: whole boundary voxels would add 3h/2r ≈ 12 %; counted
    # half, the residual (curvature, sampling) is a few %
    assert v["voxel_mm3"] == pytest.approx(4 / 3 * math.pi * 1000, rel=0.05)
    assert v["samples_per_voxel"] == 50


def test_alpha_shape_keeps_an_enclosed_cavity():
    """Spherical shell 5 ≤ r ≤ 10 mm: alpha shape and voxels (no filling) measure the shell,
    the hull the full ball — the situation of the paper workspace's axial cavity."""
    rng = np.random.default_rng(2)
    v = rng.normal(size=(40_000, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    r = (125.0 + (1000.0 - 125.0) * rng.random(40_000)) ** (1 / 3)  # uniform in the shell volume
    P = v * r[:, None]
    shell = 4 / 3 * math.pi * (1000.0 - 125.0)
    # spacing ≈ (V/n)^(1/3) ≈ 0.45 mm: α = 2 mm spans it and stays below the 5 mm cavity; the
    # faceted inner and outer surfaces lose a few % at this density
    assert alpha_volume(P, 2.0) == pytest.approx(shell, rel=0.05)
    assert voxel_volume(P, 1.0)[0] == pytest.approx(shell, rel=0.06)
    # the hull ignores the cavity: the full ball, less the n^(-2/3) deficit (≈ 2 % at 40k)
    assert hull_volume(P) == pytest.approx(4 / 3 * math.pi * 1000, rel=0.04)


def test_paper_workspace_two_methods_roughly_agree(model):
    P, N = sample_tips(model, 40_000, seed=3)
    v = volumes(P, alpha=8.0)  # α above the rim spacing of only 40k samples
    # small sample: coarse voxels (h ≈ 9 mm) over-read and the alpha shape under-reads, ~10 %
    # apart; < 5 % at 1M samples (benchmark)
    assert v["relative_difference"] < 0.2
    assert v["alpha_cm3"] < v["hull_cm3"] < v["bounding_cylinder_cm3"] < v["bounding_box_cm3"]
    # the reach: L_p + L_d + q_d,max = 70 mm along z
    assert v["extent_mm"]["z_max"] <= 70.0 + 1e-9
    np.testing.assert_allclose(np.linalg.norm(N, axis=1), 1.0, atol=1e-12)


def test_samples_stay_within_the_locks(model):
    """docs/model.md §3.4: the workspace samples D_p within [max(stroke_min, Dp_pull),
    min(stroke_max, Dp_push)], so no sample is a saturated (locked) pose."""
    A = sample_inputs(model, 20_000, seed=5)
    for j, s in enumerate(model.segments):
        D = A[:, 3 * j + 1]
        assert D.min() >= max(s.stroke[0], s.Dp_pull) and D.max() <= min(s.stroke[1], s.Dp_push)
        # the paper design: the pull lock (not the -2.5 mm stroke) bounds the pull side
        assert D.min() < s.Dp_pull + 0.01
    assert not forward(model, A).locked.any()
    P, _ = sample_tips(model, 20_000, seed=5)
    np.testing.assert_array_equal(P, forward(model, A).positions)


def test_angle_limited_model_is_bounded_by_the_angle_only(model):
    """±θ_j (d_o + d_i) of D_p (Eq. 3), no lock saturating inside it: at the bound a straight-
    distal robot points at exactly θ_p from the axis."""
    angles = paper_angles(model)
    np.testing.assert_allclose(np.degrees(angles), [170.0, 160.0], rtol=1e-15)
    lim = angle_limited_model(model, angles)
    lo, hi = lim.bounds()
    for j, (s, th) in enumerate(zip(model.segments, angles)):
        c = s.d_o + s.d_i
        np.testing.assert_allclose([lo[3 * j + 1], hi[3 * j + 1]], [-th * c, th * c], rtol=1e-15)
    sp = lim.segments[0]
    rows = np.array([[0.0, s_ * angles[0] * (sp.d_o + sp.d_i), 0.0, 0.0, 0.0, 0.0] for s_ in (1.0, -1.0)])
    po = forward(lim, rows)
    assert not po.locked.any()
    np.testing.assert_allclose(po.directions[:, 2], math.cos(angles[0]), atol=1e-14)
    # the real model: 170° pulled is far past the 75.8° pull lock (saturated); pushed it is inside
    # the 175.4° push lock but beyond the 2.5 mm stroke, which only the bounds enforce
    assert forward(model, rows).locked.tolist() == [False, True]
    assert rows[0, 1] > model.bounds()[1][1]
    with pytest.raises(InputError, match="1 angle"):
        angle_limited_model(model, [1.0])
    with pytest.raises(InputError, match=r"angles\[1\] = 0 rad"):
        angle_limited_model(model, [1.0, 0.0])


def test_lock_bounded_and_angle_limited_volumes_side_by_side(model):
    import dataclasses

    w = paper_workspace_volumes(model, n=20_000, seed=2, hull=False)
    assert set(w) == {"lock_bounded", "angle_limited", "paper_cm3"} and w["paper_cm3"] == PAPER_VOLUME_CM3 == 870.0
    assert workspace_volumes(model, n=20_000, seed=2, hull=False)["angle_limited"] is None   # no angles given
    lock, ang = w["lock_bounded"], w["angle_limited"]
    assert ang["angles_deg"] == pytest.approx([170.0, 160.0], rel=1e-15)
    # 170°/160° either way curl the tip further back than the 75.8°-pull / 99.7°-push proximal
    # segment can, so the angle-limited workspace reaches lower and holds more
    assert ang["extent_mm"]["z_min"] < lock["extent_mm"]["z_min"]
    assert ang["voxel_cm3"] > lock["voxel_cm3"]
    assert angle_limited_volume(model, paper_angles(model), n=20_000, seed=2, hull=False)["voxel_cm3"] == ang["voxel_cm3"]
    assert paper_angle_limited_volume(model, n=20_000, seed=2, hull=False)["voxel_cm3"] == ang["voxel_cm3"]
    # not the paper's robot: no stated angles, so ask for them
    other = RobotModel(tuple(dataclasses.replace(s, name=f"s{j}") for j, s in enumerate(model.segments)))
    assert paper_angles(other) is None
    assert paper_workspace_volumes(other, n=2000, hull=False)["angle_limited"] is None
    with pytest.raises(InputError, match="not the paper's"):
        paper_angle_limited_volume(other, n=2000)


def test_projections_count_every_sample(model):
    P, _ = sample_tips(model, 5000, seed=4)
    pr = projections(P, bins=40)
    for name in ("xy", "xz", "yz"):
        H, ea, eb = pr[name]
        assert H.shape == (40, 40) and H.sum() == 5000


def test_dex_of_a_cap_of_directions():
    """Directions filling a cap of half-angle 60°: Dex = (1 - cos 60°)/2 = 1/4."""
    d = _fibonacci(20000)
    axis = np.array([0.0, 0.0, 1.0])
    cap = d[d @ axis >= math.cos(math.radians(60.0))]
    res = _dex_from(cap, np.ones(len(cap), bool), _fibonacci(2000), math.radians(5.0))
    # the grid's outermost point sits within ~0.5° of the cap edge
    assert res.dex == pytest.approx(0.25, abs=0.005)
    np.testing.assert_allclose(res.axis, axis, atol=1e-3)
    # covered = the cap widened by the 5° grid radius: (1 - cos 65°)/2, grid-sampled (2000 points)
    assert res.coverage == pytest.approx((1 - math.cos(math.radians(65.0))) / 2, abs=0.01)


def test_dexterity_at_points(model):
    inner = dexterity(model, [20.0, 0.0, 40.0], starts=64)
    assert inner.reachable and 0.0 < inner.dex <= 1.0
    tip = dexterity(model, [0.0, 0.0, 69.999], starts=64)  # fully extended: almost one direction
    assert tip.reachable and tip.dex < inner.dex and tip.dex < 0.01
    out = dexterity(model, [0.0, 0.0, 120.0], starts=16)
    assert not out.reachable and out.dex == 0.0
