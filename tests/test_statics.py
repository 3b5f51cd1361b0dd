"""Statics of one segment (paper Eqs. 6–9): closed-form limits of the solved deflection curve."""

from __future__ import annotations

import math

import numpy as np
import pytest

from catr_fab.physics.kinetostatics import tip_position
from catr_fab.physics.sections import bend_moment
from catr_fab.physics.statics import (
    G_N_PER_GRAM,
    SegmentStatics,
    actuation_force,
    linear_deflection,
    load_deviation,
    solve_deflection,
)
from catr_fab.validation.table_iv import TABLE_IV


@pytest.fixture(scope="module")
def seg(paper_robot):
    return paper_robot.segments[0]


@pytest.fixture(scope="module")
def st(seg):
    return SegmentStatics.from_segment(seg)


def test_stiffness_from_materials_and_sections(seg, st):
    expected = sum(seg.tube(w).material.E * bend_moment(seg.tube(w).R_o, seg.tube(w).R_i, seg.tube(w).slits.beta)
                   for w in ("outer", "inner"))
    assert st.EI == pytest.approx(float(expected), rel=1e-12)
    assert st.d_o > 0 > st.d_i  # signed neutral-layer coordinates: inner spine at -x


def test_zero_load_zero_force_is_straight(st):
    d = solve_deflection(st, st.L, F_A=0.0)
    np.testing.assert_allclose(d.phi, 0.0, atol=1e-12)
    np.testing.assert_allclose(d.x, 0.0, atol=1e-12)
    np.testing.assert_allclose(d.z, d.s, atol=1e-9)


@pytest.mark.parametrize("M", [0.5, -2.0, 8.0])
def test_pure_end_moment_gives_constant_curvature(st, M):
    d = solve_deflection(st, st.L, F_A=0.0, moment=M)
    kappa = M / st.EI
    # solve_bvp tolerance 1e-6 relative on the residual: curvature good to ~1e-6 of κ
    np.testing.assert_allclose(d.kappa, kappa, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(d.phi, kappa * d.s, atol=1e-6 * abs(kappa) * st.L + 1e-12)
    # the circular arc of radius 1/κ
    np.testing.assert_allclose(d.x, (1 - np.cos(kappa * d.s)) / kappa, atol=1e-5)
    np.testing.assert_allclose(d.z, np.sin(kappa * d.s) / kappa, atol=1e-5)


def test_actuation_force_alone_is_a_pure_moment(st):
    """F_A acts as the couple F_A (d_o - d_i): same arc as that end moment (Eq. 6 summed)."""
    F = 0.05
    a = solve_deflection(st, st.L, F_A=F)
    np.testing.assert_allclose(a.kappa, F * (st.d_o - st.d_i) / st.EI, rtol=1e-6)


@pytest.mark.parametrize("D_p", [0.5, 1.5, -1.0])
def test_displacement_held_unloaded_matches_kinematics(seg, st, D_p):
    """φ(L_b) = D_p/(d_o - d_i) and no load: the tip of Eq. 5 and F_A = EIθ/(L_b lever)."""
    L_b = st.backbone_length(D_p)
    theta = st.bend_angle(D_p)
    d = solve_deflection(st, L_b, theta=theta)
    tip = tip_position(abs(D_p), 0.0, st.d_o, -st.d_i, st.L)  # pushed-side L_b uses |D_p|
    L_b_eq4 = L_b
    r = L_b_eq4 / abs(theta)
    expected = np.array([math.copysign(r * (1 - math.cos(theta)), theta), r * math.sin(abs(theta))])
    np.testing.assert_allclose(d.tip, expected, atol=1e-5)
    if D_p > 0:
        np.testing.assert_allclose(d.tip, [tip[0], tip[2]], atol=1e-5)
    assert d.F_A == pytest.approx(actuation_force(st, L_b, theta), rel=1e-6)


def test_small_load_matches_linear_closed_form(st):
    """Tiny tip force: the elastica reduces to Eqs. 6–8, the difference being second order.

    The relative difference must shrink in proportion to the load (absolute error O(F²)):
    tip angle F L²/2EI ≈ 4e-3 rad at 1e-4 N, so geometric terms are ~1e-4 relative.
    """
    rel = []
    for F_ER in (1e-4, 1e-5):
        d = solve_deflection(st, st.L, F_A=0.0, load=(F_ER, 0.0))
        w = linear_deflection(st, d.s, L_b=st.L, F_ER=F_ER)
        assert w[-1] == pytest.approx(F_ER * st.L**3 / (3 * st.EI), rel=1e-12)  # cantilever
        rel.append(float(np.abs(d.x - w).max() / w.max()))
    assert rel[0] < 5e-4
    assert rel[1] == pytest.approx(rel[0] / 10, rel=0.1)


def test_load_deviation_grows_with_load(st):
    stiff = SegmentStatics(EI=250.0, d_o=st.d_o, d_i=st.d_i, L=st.L)
    devs = [load_deviation(stiff, 1.0, g, mode="force") for g in (20, 30, 40)]
    assert devs[0] < devs[1] < devs[2]
    assert devs[0] > 0


def test_table_iv_constants():
    assert TABLE_IV[0.5][20] == 6.65 and TABLE_IV[1.5][40] == 11.99
    assert G_N_PER_GRAM * 1000 == pytest.approx(9.80665)


def test_shooting_equals_solve_bvp(st):
    """Two independent solvers of the same BVP: RK4 shooting (numpy) and scipy's solve_bvp."""
    from catr_fab.physics.statics import shoot_tips

    L_b = st.backbone_length(1.0)
    theta = st.bend_angle(1.0)
    load = (-0.02, 0.01)
    a = solve_deflection(st, L_b, theta=theta, load=load)
    tips, FA = shoot_tips(st, L_b, theta=theta, load=load)
    np.testing.assert_allclose(tips.reshape(2), a.tip, atol=1e-5)
    assert float(FA) == pytest.approx(a.F_A, rel=1e-5)
    b = solve_deflection(st, L_b, F_A=0.03, load=load)
    tips, _ = shoot_tips(st, L_b, F_A=0.03, load=load)
    # a 50° bend under load: solve_bvp's tol 1e-6 (relative residual) leaves ~1e-5 mm at the tip
    np.testing.assert_allclose(tips.reshape(2), b.tip, atol=5e-5)


def test_table_iv_calibration_constant_is_the_fit(seg):
    """TABLE_IV_EI_FIT is what fit_stiffness computes from Table IV (to its 0.1 % xatol)."""
    from catr_fab.validation.table_iv import TABLE_IV_EI_FIT, fit_stiffness, table_iv_fast

    fit = fit_stiffness(seg, "force")
    assert fit["EI"] == pytest.approx(TABLE_IV_EI_FIT, rel=2e-3)
    rows = table_iv_fast(seg, fit["EI"], "force")
    np.testing.assert_allclose([r["predicted"] for r in rows], [p["predicted"] for p in fit["predicted"]],
                               atol=1e-5)
    # the fitted model reproduces every measurement within 1.5 mm (rms 0.8 mm)
    assert fit["max_abs_error"] < 1.5
