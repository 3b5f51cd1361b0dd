"""The rod of a segment with its actuator held (docs/model.md §3.7) against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from catr_fab.physics.rod import Actuation, RodSection, compliance, free_pair_force, solve

#: The paper's proximal segment, with stiffness values of the order its FE gives (N, mm).
PAPER_LIKE = RodSection(L=30.0, EI_bend=17.7, EI_lateral=282.0, GJ=22.6, EA_o=9300.0, EA_i=7360.0,
                        d_o=0.79, d_i=0.64)

#: A plain rod for the classical results: no lever, no offset.
PLAIN = RodSection(L=100.0, EI_bend=1000.0, EI_lateral=1500.0, GJ=800.0, EA_o=1e9, EA_i=1e9, d_o=0.0, d_i=0.0)


def _rel(a, b):
    return abs(a - b) / abs(b)


@pytest.mark.parametrize("held", ["position", "force"])
def test_small_lateral_load_is_the_cantilever(held):
    # F L^2 / EI = 1e-4: the geometric nonlinearity is ~1e-8 relative.
    sec = PAPER_LIKE
    F = 1e-4 * sec.EI_lateral / sec.L**2
    st = solve([sec], [Actuation(0.0, held=held, N=0.0 if held == "force" else None)], force=(0.0, F, 0.0))
    assert _rel(st.tip[1], F * sec.L**3 / (3.0 * sec.EI_lateral)) <= 1e-4


@pytest.mark.parametrize("transmission", [0.0, 0.05])
def test_held_in_plane_deflection_is_the_pair_formula(transmission):
    # F L^3 / EI (1/3 - beta/4), beta = d^2 / (d^2 + EI C), C per length incl. the drive's c_t / L
    from dataclasses import replace

    sec = replace(PAPER_LIKE, transmission=transmission)
    F = 1e-4 * sec.EI_bend / sec.L**2
    st = solve([sec], [Actuation(0.0)], force=(F, 0.0, 0.0))
    C = sec.C + transmission / sec.L
    beta = sec.lever**2 / (sec.lever**2 + sec.EI_bend * C)
    assert _rel(st.tip[0], F * sec.L**3 / sec.EI_bend * (1.0 / 3.0 - beta / 4.0)) <= 1e-4
    # and the held actuator takes the pair force the formula says: n = -d F L / (2 (d^2 + EI C))
    assert _rel(st.N[0], -sec.lever * F * sec.L / (2.0 * (sec.lever**2 + sec.EI_bend * C))) <= 1e-4


def test_force_held_in_plane_is_the_free_cantilever():
    sec = PAPER_LIKE
    F = 1e-4 * sec.EI_bend / sec.L**2
    st = solve([sec], [Actuation(0.0, held="force", N=0.0)], force=(F, 0.0, 0.0))
    assert _rel(st.tip[0], F * sec.L**3 / (3.0 * sec.EI_bend)) <= 1e-4


def test_large_deflection_elastica():
    # a tip load with F L^2 / EI = 1 normal to the straight rod: vertical deflection 0.3017 L
    sec = PLAIN
    st = solve([sec], [Actuation(0.0, held="force", N=0.0)], force=(sec.EI_bend / sec.L**2, 0.0, 0.0))
    assert abs(st.tip[0] / sec.L - 0.3017) <= 1e-3 * 0.3017


def test_pure_tip_moment_gives_a_circular_arc():
    sec = RodSection(L=30.0, EI_bend=20.0, EI_lateral=300.0, GJ=25.0, EA_o=9000.0, EA_i=7000.0, d_o=0.8, d_i=0.6)
    M = 1.5  # N mm about +y: bends toward +x; phi = M L / EI = 2.25 rad
    st = solve([sec], [Actuation(0.0, held="force", N=0.0)], moment=(0.0, M, 0.0))
    phi = M * sec.L / sec.EI_bend
    r = sec.EI_bend / M
    # the axis is an arc of radius r + d_o outside the outer neutral fibre's (which keeps L)
    ra = r + sec.d_o
    np.testing.assert_allclose(st.tip, [ra * (1 - np.cos(phi)), 0.0, ra * np.sin(phi)], rtol=0, atol=1e-4 * r)
    np.testing.assert_allclose(st.u[0][:, 1], 1.0 / r, rtol=1e-9)


def test_unloaded_held_segment_is_eq3_arc():
    sec = PAPER_LIKE
    D_p = 1.2
    st = solve([sec], [Actuation(D_p)])
    N = free_pair_force(sec, D_p)
    assert _rel(st.N[0], N) <= 1e-9
    theta = sec.lever * N * sec.L / sec.EI_bend
    # D_p = theta (d + EI C / d): Eq. 3 with the tubes' axial give
    assert _rel(D_p, theta * (sec.lever + sec.EI_bend * sec.C / sec.lever)) <= 1e-12
    np.testing.assert_allclose(st.u[0][:, 1], theta / sec.L, rtol=1e-9)


def test_lateral_load_on_unbent_segment_moves_nothing_in_plane():
    # to first order nothing: the unbent segment's compliance couples no lateral force into x or z
    st = solve([PAPER_LIKE], [Actuation(0.0)])
    C = compliance(st)
    assert abs(C[0, 1]) <= 1e-9 * C[1, 1] and abs(C[2, 1]) <= 1e-9 * C[1, 1]
    # a finite lateral load moves the tip in-plane only at second order (the tangent tilts, so the
    # load gains an axial part, which the outer fibre carries at d_o), the same for +F and -F
    x = {}
    for F in (0.01, 0.02, -0.02):
        x[F] = solve([PAPER_LIKE], [Actuation(0.0)], force=(0.0, F, 0.0)).tip
    assert abs(x[0.02][0]) <= 1e-2 * abs(x[0.02][1])
    assert abs(x[0.02][0] / x[0.01][0] - 4.0) <= 0.05 * 4.0
    np.testing.assert_allclose(x[-0.02] * [1, -1, 1], x[0.02], rtol=0, atol=1e-10)


@pytest.mark.parametrize("held", ["position", "force"])
@pytest.mark.parametrize("D_p, force", [(0.0, (0.0, 0.0, 0.0)), (1.5, (0.0, 0.0, 0.0)), (1.5, (-0.05, 0.02, 0.01))])
def test_compliance_is_reciprocal(held, D_p, force):
    st = solve([PAPER_LIKE], [Actuation(D_p, 0.3, held=held)], force=force)
    C = compliance(st)
    Cf = C[:3, :3]
    # dead forces are conservative: the force block is symmetric at any equilibrium; at zero load
    # the whole 6x6 is (a dead moment is not conservative under finite rotation).
    assert np.abs(Cf - Cf.T).max() <= 1e-5 * np.abs(Cf).max()
    if not any(force):
        assert np.abs(C - C.T).max() <= 1e-6 * np.abs(C).max()


def test_compliance_predicts_a_small_extra_load():
    st = solve([PAPER_LIKE], [Actuation(1.0)], force=(-0.02, 0.01, 0.0))
    dF = np.array([1e-4, -2e-4, 1e-4])
    st2 = solve([PAPER_LIKE], [Actuation(1.0)], force=(-0.02 + dF[0], 0.01 + dF[1], dF[2]), guess=st.x)
    predicted = compliance(st)[:3, :3] @ dF
    np.testing.assert_allclose(st2.tip - st.tip, predicted, rtol=0, atol=1e-3 * np.abs(predicted).max())


def test_two_straight_segments_chain_like_one_twice_as_long():
    from dataclasses import replace

    sec = PAPER_LIKE
    F = 1e-5
    two = solve([sec, sec], [Actuation(0.0), Actuation(0.0)], force=(0.0, F, 0.0))
    long = replace(sec, L=2 * sec.L)
    assert _rel(two.tip[1], F * long.L**3 / (3.0 * sec.EI_lateral)) <= 1e-4
    assert _rel(two.tip[2], 2 * sec.L) <= 1e-6  # shortened at second order by the lateral bend


def test_chain_advance_and_rotation_follow_the_fk_frames():
    # unloaded: the chain's tip is fk's (Eq. 17 with the kept R_z(-alpha)) for the rod's own arcs
    from catr_fab.kinematics.fk import segment_transform

    sec = PAPER_LIKE
    acts = [Actuation(1.0, 0.4), Actuation(-0.8, 1.9, q=3.0)]
    st = solve([sec, sec], acts)
    T = np.eye(4)
    for a in acts:
        N = free_pair_force(sec, a.D_p)
        theta = sec.lever * N * sec.L / sec.EI_bend
        L_b = sec.L + sec.d_o * theta  # the axis runs d_o outside the inextensible outer fibre
        alpha = a.theta_M if theta >= 0 else a.theta_M + np.pi
        R, p = segment_transform(a.q, abs(theta), alpha, L_b)
        Tk = np.eye(4)
        Tk[:3, :3], Tk[:3, 3] = R, p
        T = T @ Tk
    np.testing.assert_allclose(st.tip, T[:3, 3], atol=1e-7)
    np.testing.assert_allclose(st.tip_R, T[:3, :3], atol=1e-8)


def test_one_unloaded_solve_gives_both_holds_compliance():
    held = solve([PAPER_LIKE], [Actuation(1.0, 0.2)])
    force = solve([PAPER_LIKE], [Actuation(1.0, 0.2, held="force")])
    np.testing.assert_allclose(compliance(held, force_held=(0,)), compliance(force), rtol=0,
                               atol=1e-8 * np.abs(compliance(force)).max())
    # and the position hold is the stiffer in the bending plane
    assert compliance(held)[0, 0] < compliance(force)[0, 0]
