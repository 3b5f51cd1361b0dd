"""`inspect` compares a mesh with the design faceted as the mesh is (docs/model.md §4.5).

A shipped 1 µm mesh passes at the 2e-4 bar (the smooth integrals of §2 fail it by 1e-3 to
5e-3, as they should); a wrong mesh still fails, and says why: a slit missing, both radii
0.1 % large, a wall 1 µm thin, and a mirrored spine.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from catr_fab import tolerances
from catr_fab.cli import main
from catr_fab.io.meshfiles import mesh_bytes
from catr_fab.mesh.build import tube_mesh
from catr_fab.mesh.facets import faceted_volume, facets_of_ring, ring_corners
from catr_fab.mesh.inspection import inspect_mesh, tube_reference

RTOL = tolerances.MESH_CHECK_REL


def _errors(res) -> list[float]:
    rel = res["relative_error"]
    return [rel["volume"], rel["sections"]["annulus"]["I"], *rel["sections"]["spine"].values()]


# ------------------------------------------------------------ the faceted reference itself


def test_corners_of_a_ring_skip_the_points_on_its_chords():
    # a hexagon with an extra point in the middle of every side: six corners, not twelve
    a = np.arange(6) * math.pi / 3
    corners = np.column_stack([np.cos(a), np.sin(a)])
    mids = (corners + np.roll(corners, -1, axis=0)) / 2
    ring = np.stack([corners, mids], axis=1).reshape(-1, 2)
    np.testing.assert_allclose(ring_corners(ring), corners, atol=1e-15)


def test_faceted_volume_of_an_uncut_prism_pair_is_the_polygon_area_times_length():
    # no slits: V = L · ½ (R_o² − R_i²) Σ sin Δφ, the area between two regular n-gons
    from shapely.geometry import Polygon

    n, R_o, R_i, L = 12, 1.0, 0.8, 3.0
    a = np.arange(n) * 2 * math.pi / n
    ring_o = np.column_stack([R_o * np.cos(a), R_o * np.sin(a)])
    ring_i = np.column_stack([R_i * np.cos(a), R_i * np.sin(a)])[::-1]
    facets = facets_of_ring([ring_o, ring_i], R_o, R_i, 0.0)
    assert facets.segments_per_turn == n
    area = Polygon(ring_o).area - Polygon(ring_i).area
    assert math.isclose(faceted_volume(R_o, R_i, L, 0, Polygon(), facets), area * L, rel_tol=1e-14)


def test_faceted_reference_tends_to_the_smooth_integrals(paper_robot):
    """The faceted reference of a finer mesh is nearer §2, by ≈ Δφ²: the two references agree
    in the limit, so the faceted one is the same design, not a fit to the mesh."""
    seg = paper_robot.segments[1]
    ref = tube_reference(seg, "inner")
    smooth = ref.analytic()
    gaps = []
    for chord in (4e-3, 1e-3):
        m = tube_mesh(seg, "inner", chord=chord)
        res = inspect_mesh(m.vertices, m.faces, ref, slits=[0])
        fac = res["analytic"]
        gaps.append(abs(fac["sections"]["spine"]["I_bend"] / smooth["sections"]["spine"]["I_bend"] - 1))
        assert res["passed"], res["failures"]
    assert gaps[1] < gaps[0] / 3   # 4× finer chord, 2× finer angle: ≈ 4× closer


# ------------------------------------------------------------ what a user inspects


@pytest.fixture(scope="module")
def shipped(paper_robot, tmp_path_factory):
    """The four paper tubes as the build ships them (binary STL, 1 µm chord), written and read back."""
    folder = tmp_path_factory.mktemp("shipped")
    out = {}
    for seg, which, _tube in paper_robot.tubes():
        m = tube_mesh(seg, which, chord=tolerances.SHIP_CHORD)
        path = folder / f"{seg.name}-{which}.stl"
        path.write_bytes(mesh_bytes("stl", m.vertices, m.faces))
        out[f"{seg.name}-{which}"] = path
    return out


@pytest.mark.parametrize("name", ["proximal-outer", "proximal-inner", "distal-outer", "distal-inner"])
def test_a_shipped_stl_passes_its_own_inspection(shipped, name, capsys):
    assert main(["inspect", str(shipped[name]), "--tube", name, "--strict", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["passed"] is True and res["failures"] == []
    assert res["reference"]["kind"] == "faceted"
    # the chord measured from the file is the one it was built at (no facet misses by more)
    assert 0.9 * tolerances.SHIP_CHORD < res["reference"]["chord"] <= tolerances.SHIP_CHORD * (1 + 1e-6)
    # float32 vertices: far inside the bar, and not zero (the file was measured)
    assert max(abs(e) for e in _errors(res)) < 1e-6
    assert max(abs(e) for e in _errors(res)) > 1e-9


def test_the_same_file_fails_against_the_smooth_integrals(shipped, capsys):
    """The faceting loses ≈ (4/3)·chord/R of the area: the convergence check sees it, as it should."""
    assert main(["inspect", str(shipped["distal-inner"]), "--tube", "distal-inner", "--against", "smooth",
                 "--strict", "--json"]) == 1
    res = json.loads(capsys.readouterr().out)
    assert res["reference"] == {"kind": "smooth"}
    rel = res["relative_error"]
    assert -4e-3 < rel["volume"] < -2e-3 and rel["sections"]["spine"]["I_bend"] < -4e-3
    assert any(f.startswith("spine I_bend") for f in res["failures"])


def test_the_text_output_names_the_reference(shipped, capsys):
    assert main(["inspect", str(shipped["proximal-outer"]), "--tube", "proximal-outer"]) == 0
    text = capsys.readouterr().out
    assert "PASS" in text and "faceted" in text and "segments per turn" in text


def test_a_random_valid_design_passes_strict(paper_robot, tmp_path, capsys):
    """A design unlike the paper's (other radii, spine, slit count and pitch), written to a
    design file, meshed by ``catr-fab mesh`` at the shipped 1 µm and inspected by the CLI."""
    import dataclasses

    from catr_fab.design.model import Robot
    from catr_fab.io.design_toml import dumps_design

    rng = np.random.default_rng(20261222)
    seg = paper_robot.segments[0]
    R_o = float(rng.uniform(0.6, 1.0))
    beta = float(rng.uniform(0.4, 1.2))
    N = int(rng.integers(3, 7))
    d_s, d_h, theta_s, n = 0.05, 0.25, math.radians(float(rng.uniform(35, 55))), 3
    l_s = ((2 * math.pi - beta) * R_o / n + 2 * d_h / math.tan(theta_s)) / 2
    L = N * float(rng.uniform(0.45, 0.6))
    outer = dataclasses.replace(seg.outer, od=2 * R_o, id=2 * (R_o - 0.1), base_length=2.0, tip_length=0.5,
                                slits=dataclasses.replace(seg.outer.slits, beta=beta, l_s=l_s, d_g=L / N - d_s, N=N,
                                                          n=n, d_s=d_s, d_h=d_h, theta_s=theta_s,
                                                          table1_waivers=("l_s", "d_g", "theta_s", "d_h", "d_s")))
    inner = seg.inner
    inner = dataclasses.replace(inner, od=2 * (R_o - 0.1) - 0.1, id=2 * (R_o - 0.1) - 0.3, base_length=2.0,
                                tip_length=0.5, slits=dataclasses.replace(
                                    inner.slits, n=1, N=N, d_g=L / N - inner.slits.d_s, table1_waivers=("l_s", "d_g"),
                                    l_s=((2 * math.pi - inner.slits.beta) * (R_o - 0.15) + 2 * inner.slits.flank_run) / 2))
    seg = dataclasses.replace(seg, length=L, outer=outer, inner=inner, stroke=(-min(2.5, L / 2), min(2.5, L / 2)))
    design = tmp_path / "random.toml"
    design.write_text(dumps_design(Robot(name="random", segments=(seg,))), "utf-8")
    assert main(["mesh", str(design), "-o", str(tmp_path / "m"), "--format", "stl"]) == 0
    capsys.readouterr()
    for which, n_slits in (("outer", N), ("inner", N)):
        path = tmp_path / "m" / f"proximal-{which}.stl"
        assert main(["inspect", str(path), "--design", str(design), "--all-slits", "--strict", "--json"]) == 0
        res = json.loads(capsys.readouterr().out)
        assert res["passed"] is True and res["reference"]["kind"] == "faceted", res["failures"]
        assert res["genus"] == 1 + n_slits and len(res["details"]["slits"]) == n_slits
        assert res["reference"]["chord"] <= tolerances.SHIP_CHORD * (1 + 1e-6)


# ------------------------------------------------------------ wrong meshes still fail


@pytest.fixture(scope="module")
def distal_inner(paper_robot):
    seg = paper_robot.segments[1]
    m = tube_mesh(seg, "inner", chord=tolerances.SHIP_CHORD)
    return seg, tube_reference(seg, "inner"), np.array(m.vertices), np.array(m.faces)


def _strict_json(tmp_path, V, F, capsys) -> tuple[int, dict]:
    path = tmp_path / "wrong.stl"
    path.write_bytes(mesh_bytes("stl", V, F))
    rc = main(["inspect", str(path), "--tube", "distal-inner", "--strict", "--json"])
    return rc, json.loads(capsys.readouterr().out)


def test_a_slit_missing_fails_on_its_genus(distal_inner, tmp_path, capsys):
    """The same tube with its last slit left uncut (one slit fewer, the tip land one pitch longer:
    the same length, every other slit where it was), inspected as the design tube."""
    import dataclasses

    seg, ref, _V, _F = distal_inner
    t = seg.inner
    short = dataclasses.replace(t, tip_length=t.tip_length + t.slits.pitch,
                                slits=dataclasses.replace(t.slits, N=t.slits.N - 1))
    uncut = dataclasses.replace(seg, length=seg.length - t.slits.pitch, inner=short)
    m = tube_mesh(uncut, "inner", chord=tolerances.SHIP_CHORD)
    assert max(m.vertices[:, 2]) == pytest.approx(ref.length, abs=1e-9)
    rc, res = _strict_json(tmp_path, m.vertices, m.faces, capsys)
    assert rc == 1 and res["passed"] is False
    assert res["genus"] == ref.N   # one hole fewer than 1 + N
    assert any(f.startswith(f"genus {ref.N}, expected {ref.N + 1}") for f in res["failures"])
    # and the last slit's band holds the whole ring, not the spine
    assert res["relative_error"]["sections"]["spine"]["area"] > 5


def test_both_radii_0_1_percent_large_fail(distal_inner, tmp_path, capsys):
    _seg, _ref, V, F = distal_inner
    W = V.copy()
    W[:, :2] *= 1.001
    rc, res = _strict_json(tmp_path, W, F, capsys)
    assert rc == 1
    rel = res["relative_error"]
    assert rel["volume"] == pytest.approx(2e-3, rel=0.01)          # area ∝ R²
    assert rel["sections"]["annulus"]["I"] == pytest.approx(4e-3, rel=0.01)   # I ∝ R⁴
    assert any(f.startswith("volume") for f in res["failures"])


def test_a_wall_1_um_thin_fails(distal_inner, tmp_path, capsys):
    seg, _ref, V, F = distal_inner
    tube = seg.inner
    W = V.copy()
    bore = np.hypot(W[:, 0], W[:, 1]) < (tube.R_o + tube.R_i) / 2
    W[bore, :2] *= (tube.R_i + 1e-3) / tube.R_i      # the bore 1 µm larger, its facets still planar
    rc, res = _strict_json(tmp_path, W, F, capsys)
    assert rc == 1
    rel = res["relative_error"]
    # area: −(2 R_i · 1 µm)/(R_o² − R_i²) = −8.6e-3 for R_o 0.4, R_i 0.3
    assert rel["volume"] == pytest.approx(-2 * tube.R_i * 1e-3 / (tube.R_o**2 - tube.R_i**2), rel=0.02)
    assert rel["sections"]["spine"]["I_bend"] < -2e-2
    assert any(f.startswith("spine I_bend") for f in res["failures"])


def test_a_mirrored_spine_fails_on_its_angle(distal_inner, tmp_path, capsys):
    """x → −x puts the inner tube's spine at 0 instead of π: the moments barely change, the angle does."""
    _seg, _ref, V, F = distal_inner
    W = V.copy()
    W[:, 0] *= -1
    rc, res = _strict_json(tmp_path, W, F[:, ::-1], capsys)   # faces reversed: still outward
    assert rc == 1
    assert res["watertight"] is True and res["relative_error"]["sections"]["spine"]["angle"] == pytest.approx(1.0)
    assert any(f.startswith("spine angle") for f in res["failures"])


def test_an_open_mesh_fails_with_its_reason(distal_inner, tmp_path, capsys):
    _seg, _ref, V, F = distal_inner
    rc, res = _strict_json(tmp_path, V, F[:-2], capsys)
    assert rc == 1 and res["passed"] is False and res["failures"][0].startswith("not watertight (closed")


# ------------------------------------------------------------ the build's inspection.json


def test_the_build_inspects_its_shipped_meshes_and_keeps_the_convergence_check(paper_build):
    out, _summary = paper_build
    data = json.loads((out / "inspection.json").read_text("utf-8"))
    assert data["passed"] is True
    for name, t in data["tubes"].items():
        assert t["reference"]["kind"] == "faceted" and t["passed"] is True, name
        assert t["mesh"]["chord"] == tolerances.SHIP_CHORD
        # the mesh files hold these arrays: the reference is theirs to rounding (and to the
        # 1e-8-relative grid of manifold3d's CrossSection booleans in the through-slit section)
        assert max(abs(e) for e in _errors(t)) < 1e-9, name
        assert len(t["details"]["slits"]) == 3        # first, middle, last
    conv = data["convergence"]
    assert conv["against"] == "smooth" and conv["passed"] is True
    for name, t in conv["tubes"].items():
        assert t["reference"] == {"kind": "smooth"}
        errs = [e for e in _errors(t)]
        assert all(-RTOL < e <= 1e-12 for e in errs), (name, errs)   # inscribed facets: small, negative


def test_a_solid_rod_is_not_a_tube_exit_2(tmp_path, capsys):
    """No bore: there are no inner facets to build a reference from, and the CLI says so."""
    import trimesh

    rod = trimesh.creation.cylinder(radius=0.4, height=71.0, sections=45)
    rod.apply_translation((0, 0, 35.5))
    path = tmp_path / "rod.stl"
    rod.export(path)
    assert main(["inspect", str(path), "--tube", "distal-inner", "--json"]) == 2
    err = capsys.readouterr().err
    assert "0 inner facet corners" in err and "not a tube of radii 0.4/0.3 mm" in err
