"""The cut-tube mesh builder (issue 4): topology, closed-form volumes, convergence, frames."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import LineString, box

from catr_fab.errors import GeometryError
from catr_fab.mesh.inspection import inspect_mesh, tube_reference
from catr_fab.mesh.topology import topology
from catr_fab.mesh.assembly import assembly_placement
from catr_fab.mesh.build import (angular_step, build_tube_mesh, robot_meshes,
                           tube_mesh)

R_O, R_I = 0.85, 0.75
PITCH = 0.5


def _rect_slit(beta=0.5):
    """A straight slit across the cut region, 0.04 mm wide, centred in its cell."""
    return box(beta * R_O / 2, PITCH / 2 - 0.02, (2 * math.pi - beta / 2) * R_O, PITCH / 2 + 0.02)


def _dovetail(beta=0.5, n=3, h=0.2, w=0.03):
    """A dovetail polyline (undercut flanks) thickened with shapely, ends clear of the spine."""
    u0, u1 = beta * R_O / 2 + w / 2, (2 * math.pi - beta / 2) * R_O - w / 2
    p = (u1 - u0) / n
    a = 0.05
    pts = [(u0, PITCH / 2 - h / 2)]
    for j in range(n):
        b = u0 + j * p
        pts += [(b + p / 4 + a, PITCH / 2 - h / 2), (b + p / 4, PITCH / 2 + h / 2),
                (b + 3 * p / 4, PITCH / 2 + h / 2), (b + 3 * p / 4 - a, PITCH / 2 - h / 2)]
    pts.append((u1, PITCH / 2 - h / 2))
    return LineString(pts).buffer(w / 2, quad_segs=6)


def _faceted_annulus_area(M):
    """Area of an annulus whose both circles are regular M-gons with vertices on them."""
    return M / 2 * math.sin(2 * math.pi / M) * (R_O**2 - R_I**2)


def test_angular_step_is_the_sagitta_inverse():
    for R, dphi in ((0.85, 0.01), (0.4, 0.2)):
        chord = R * (1 - math.cos(dphi / 2))
        assert angular_step(R, chord) == pytest.approx(dphi, rel=1e-9)
    with pytest.raises(GeometryError):
        angular_step(1.0, 0.0)


def test_uncut_tube_volume_is_the_faceted_annulus_exactly():
    m = build_tube_mesh(R_O, R_I, 10.0, 0.0, None, PITCH, 0, chord=1e-4)
    assert m.genus == 1
    M = m.segments_per_turn
    vol = inspect_mesh(m.vertices, m.faces)["volume"]
    # exact: the prism over the two regular M-gons (round-off only)
    np.testing.assert_allclose(vol, _faceted_annulus_area(M) * 10.0, rtol=1e-12, atol=0)


@pytest.mark.parametrize("region", [_rect_slit(), _dovetail()], ids=["rectangle", "dovetail"])
@pytest.mark.parametrize("N", [1, 7])
def test_slit_tube_is_closed_with_genus_one_plus_n(region, N):
    m = build_tube_mesh(R_O, R_I, 2.0 + N * PITCH + 1.0, 2.0, region, PITCH, N, chord=2e-4)
    topo = topology(m.vertices, m.faces)
    assert topo["closed"] and topo["oriented"] and topo["components"] == 1
    assert topo["genus"] == 1 + N == m.genus
    res = inspect_mesh(m.vertices, m.faces)
    assert res["watertight"] and res["genus"] == 1 + N
    # volume: faceted annulus prism minus N radial slit wedges.  The slit walls are radial, so a
    # slit removes its (u, v) area scaled by (R_o² - R_i²)/(2 R_o) — up to the same faceting of
    # the arcs, whose relative effect is below dphi²/6 of the slit volume.
    dphi = 2 * math.pi / m.segments_per_turn
    slit = region.area / R_O * (R_O**2 - R_I**2) / 2
    expected = _faceted_annulus_area(m.segments_per_turn) * m.length - N * slit
    np.testing.assert_allclose(res["volume"], expected, rtol=0, atol=N * slit * dphi**2)


def test_pattern_ending_a_rounding_error_short_of_the_tube_end():
    """N·pitch = L up to round-off and no tip land: no zero-height strip at the end."""
    N = 7
    length = 1.0 + N * PITCH * (1 + 1e-15) + 1e-12
    m = build_tube_mesh(R_O, R_I, length, 1.0, _rect_slit(), PITCH, N, chord=4e-4)
    assert topology(m.vertices, m.faces)["genus"] == 1 + N
    e = np.linalg.norm(m.vertices[m.faces[:, [1, 2, 0]]] - m.vertices[m.faces], axis=2)
    assert e.min() > 1e-5


def test_mesh_is_deterministic_and_slits_are_congruent():
    a = build_tube_mesh(R_O, R_I, 5.0, 1.0, _dovetail(), PITCH, 6, chord=2e-4)
    b = build_tube_mesh(R_O, R_I, 5.0, 1.0, _dovetail(), PITCH, 6, chord=2e-4)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
    # every cell has the same vertices up to a translation by the pitch
    z = a.vertices[:, 2]
    cell = lambda k: np.sort(z[(z > 1.0 + k * PITCH) & (z < 1.0 + (k + 1) * PITCH)] - k * PITCH)
    for k in range(1, 6):
        np.testing.assert_allclose(cell(k), cell(0), rtol=0, atol=1e-12)


def test_no_two_vertices_closer_than_the_snap():
    from catr_fab import tolerances

    m = build_tube_mesh(R_O, R_I, 3.0, 1.0, _dovetail(), PITCH, 2, chord=1e-5)
    e = np.linalg.norm(m.vertices[m.faces[:, [1, 2, 0]]] - m.vertices[m.faces], axis=2)
    assert e.min() >= tolerances.MESH_SNAP * 0.999


def test_region_must_fit_its_cell_and_pattern_the_tube():
    tall = box(0.3, -0.01, 4.0, 0.3)
    with pytest.raises(GeometryError, match="inside one"):
        build_tube_mesh(R_O, R_I, 5.0, 1.0, tall, PITCH, 2)
    seam = box(-0.1, 0.1, 4.0, 0.3)
    with pytest.raises(GeometryError, match="seam"):
        build_tube_mesh(R_O, R_I, 5.0, 1.0, seam, PITCH, 2)
    with pytest.raises(GeometryError, match="does not fit"):
        build_tube_mesh(R_O, R_I, 2.0, 1.0, _rect_slit(), PITCH, 4)


def test_second_order_convergence_in_the_angular_step():
    """Halving Δφ (chord / 4) divides every error by ≈ 4 (inscribed facets: error ∝ Δφ²)."""
    beta = 0.5
    errs = []
    steps = []
    for chord in (4e-4, 1e-4, 2.5e-5):
        m = build_tube_mesh(R_O, R_I, 2.0 + 3 * PITCH, 1.0, _dovetail(beta), PITCH, 3, chord=chord)
        from catr_fab.mesh.inspection import TubeReference

        ref = TubeReference("t", R_O, R_I, beta, 3, m.length, _dovetail(beta).area,
                            tuple(m.slit_band(k) for k in range(3)), 0.5)
        res = inspect_mesh(m.vertices, m.faces, ref, slits=[1], against="smooth")
        rel = res["relative_error"]
        errs.append([rel["sections"]["spine"][k] for k in ("area", "neutral_offset", "I_lateral", "I_bend")]
                    + [rel["sections"]["annulus"]["I"]])
        # spine quantities see the spine's column step, the annulus the mean step
        steps.append([m.info["spine_step"]] * 4 + [2 * math.pi / m.segments_per_turn])
    errs = np.abs(np.array(errs))
    steps = np.array(steps)
    order = np.log(errs[:-1] / errs[1:]) / np.log(steps[:-1] / steps[1:])
    # Observed order of every quantity between successive resolutions (2 for inscribed facets);
    # ±0.1 allows for the higher-order terms at the coarsest step.
    assert np.all(np.abs(order - 2.0) < 0.1), order


def test_paper_tubes_at_a_coarse_resolution(paper_robot):
    meshes = robot_meshes(paper_robot, chord=2e-4)
    for seg, which, tube in paper_robot.tubes():
        m = meshes[f"{seg.name}-{which}"]
        assert m.genus == 1 + tube.slits.N
        res = inspect_mesh(m.vertices, m.faces, tube_reference(seg, which), slits=[0], against="smooth")
        assert res["watertight"] and res["genus"] == 1 + tube.slits.N
        # at chord c the worst (I) error is ≈ Δφ²/3 = 8c/(3R): allow 1.5×
        dphi = 2 * math.pi / m.segments_per_turn
        for q, e in res["relative_error"]["sections"]["spine"].items():
            assert abs(e) < 0.5 * dphi**2, (m.name, q, e)
        # against the design faceted as the mesh is, only rounding is left (and the 1e-8-relative
        # grid of manifold3d's CrossSection booleans)
        fac = inspect_mesh(m.vertices, m.faces, tube_reference(seg, which), slits=[0])
        assert fac["passed"] and max(abs(e) for e in fac["relative_error"]["sections"]["spine"].values()) < 1e-9


def test_inner_tube_spine_is_at_pi(paper_robot):
    """docs/model.md §1: the outer tube's spine at φ = 0 (+x), the inner's at φ = π (-x)."""
    seg = paper_robot.segments[1]
    for which, sign in (("outer", 1.0), ("inner", -1.0)):
        m = tube_mesh(seg, which, chord=2e-4)
        res = inspect_mesh(m.vertices, m.faces, tube_reference(seg, which), slits=[0])
        cx, cy = res["sections"]["spine"]["centroid"]
        assert sign * cx > 0.9 * seg.tube(which).R_i
        assert abs(cy) < 1e-6


def test_assembly_places_patterns_end_to_end(paper_robot):
    place = assembly_placement(paper_robot)
    prox, dist = paper_robot.segments
    assert place["proximal-outer"] == -prox.outer.base_length
    assert place["proximal-inner"] == -prox.inner.base_length
    assert place["distal-outer"] == prox.length + prox.outer.tip_length - dist.outer.base_length


from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(beta=st.floats(0.3, 1.5), n=st.sampled_from([1, 3, 5]), h=st.floats(0.05, 0.3),
       w=st.floats(0.02, 0.06), N=st.integers(1, 6), chord=st.sampled_from([1e-4, 4e-4, 1e-3]),
       base=st.sampled_from([0.0, 1.5]), tip=st.sampled_from([0.0, 0.7]))
def test_property_every_dovetail_tube_is_closed_with_genus_one_plus_n(beta, n, h, w, N, chord, base, tip):
    """STYLE: every mesh is watertight with the expected genus (random slits, resolutions, lands)."""
    region = _dovetail(beta=beta, n=n, h=min(h, PITCH - w - 0.05), w=w)
    length = base + N * PITCH + tip
    m = build_tube_mesh(R_O, R_I, length, base, region, PITCH, N, chord=chord)
    topo = topology(m.vertices, m.faces)
    assert topo["closed"] and topo["oriented"] and topo["components"] == 1 and topo["genus"] == 1 + N
    np.testing.assert_allclose(m.vertices[:, 2].min(), 0.0, atol=0)
    np.testing.assert_allclose(m.vertices[:, 2].max(), length, atol=0)


def test_default_resolution_is_one_angular_step_for_every_tube(paper_robot):
    """The default chord is per tube, R_o (1 - cos(Δφ/2)) for Δφ = 1°: the same angular step
    (hence the same relative errors) on every tube, whatever its radius."""
    from catr_fab.mesh.build import DEFAULT_ANGULAR_STEP, default_chord

    assert DEFAULT_ANGULAR_STEP == pytest.approx(math.radians(1.0), rel=1e-15)
    for seg, which, tube in paper_robot.tubes():
        c = default_chord(tube.R_o)
        np.testing.assert_allclose(c, tube.R_o * (1 - math.cos(math.radians(0.5))), rtol=1e-12)
        np.testing.assert_allclose(angular_step(tube.R_o, c), math.radians(1.0), rtol=1e-9)
    # the columns divide three arcs (two cut-region pieces and the spine), each rounded up
    m = tube_mesh(paper_robot.segments[1], "inner")
    assert 360 <= m.segments_per_turn <= 363
    assert m.info["angular_step_max"] <= math.radians(1.0) * (1 + 1e-12)
    assert m.info["topology"]["genus"] == m.genus == 1 + paper_robot.segments[1].inner.slits.N
