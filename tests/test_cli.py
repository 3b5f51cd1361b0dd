"""The ``catr-fab`` command line: analyse, fk, build; exit codes and one-line errors (docs/model.md §8)."""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from catr_fab import __version__, cli
from catr_fab.kinematics.fk import RobotModel, forward

TEMPLATES = Path(__file__).resolve().parent.parent / "templates"


def _exe() -> list[str]:
    """The installed console script next to this interpreter (fallback: ``python -m``)."""
    script = Path(sys.executable).with_name("catr-fab")
    if script.exists():
        return [str(script)]
    found = shutil.which("catr-fab")
    return [found] if found else [sys.executable, "-m", "catr_fab.cli"]


def run(args, **kw):
    return subprocess.run(_exe() + list(args), capture_output=True, text=True, timeout=120, **kw)


def main_json(capsys, args):
    rc = cli.main(args)
    out, err = capsys.readouterr()
    assert rc == 0, err
    return json.loads(out)


# ---------------------------------------------------------------------------- analyse


def test_analyse_json_keys(capsys):
    data = main_json(capsys, ["analyse", "--json"])
    assert data["design"] == "paper-dual-segment"
    assert [s["name"] for s in data["segments"]] == ["proximal", "distal"]
    for seg in data["segments"]:
        assert {"name", "tubes", "theta_up", "theta_down", "Dp_for_theta_up", "Dp_for_theta_down",
                "theta_stroke_limited"} <= set(seg)
        assert set(seg["tubes"]) == {"outer", "inner"}
        for tube in seg["tubes"].values():
            assert {"area", "neutral_offset", "I_lateral", "I_bend", "I_annulus"} <= set(tube)
            assert all(isinstance(v, float) and math.isfinite(v) for v in tube.values())
    assert data["checks"]
    for c in data["checks"]:
        assert {"id", "level", "message"} <= set(c) and c["level"] in ("error", "warning", "info")


def test_analyse_reproduces_spec_figures(capsys):
    """docs/model.md §3: θ_up ≈ 175° (proximal), ≈ 298° (distal); |D_p| ≈ 4.4 mm, beyond the 2.5 mm stroke."""
    prox, dist = main_json(capsys, ["analyse", "--json"])["segments"]
    assert abs(math.degrees(prox["theta_up"]) - 175) < 1
    assert abs(math.degrees(dist["theta_up"]) - 298) < 1
    for seg in (prox, dist):
        assert abs(abs(seg["Dp_for_theta_up"]) - 4.4) < 0.05
        assert seg["theta_stroke_limited"] < seg["theta_up"]
        assert seg["Dp_for_theta_up"] > 0 and seg["locks"]["push"]["Dp"] > 0 > seg["locks"]["pull"]["Dp"]


def test_analyse_flags_paper_inconsistencies(capsys):
    checks = main_json(capsys, ["analyse", "--json"])["checks"]
    assert not [c for c in checks if c["level"] == "error"], [c["message"] for c in checks if c["level"] == "error"]
    warned = {c["id"] for c in checks if c["level"] == "warning"}
    assert {"lock-push-stroke", "table1-bound", "spine-strain"} <= warned


def test_analyse_single_template_and_table(capsys):
    data = main_json(capsys, ["analyse", str(TEMPLATES / "paper-single-segment.toml"), "--json"])
    assert len(data["segments"]) == 1
    rc = cli.main(["analyse", str(TEMPLATES / "paper-single-segment.toml")])
    out, err = capsys.readouterr()
    assert rc == 0 and "push lock" in out and "lock-push-stroke" in out


# --------------------------------------------------------------------------------- fk


def test_fk_csv(tmp_path, capsys, paper_robot):
    A = np.array([[0, 0, 0, 0, 0, 0], [0, 1.2, 0.3, 5, -2.0, 4.0], [0, -2.5, 6.0, -10, 1.0, 1.0]], dtype=float)
    csv = tmp_path / "a.csv"
    csv.write_text("q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n" + "\n".join(",".join(repr(float(x)) for x in r) for r in A) + "\n")
    data = main_json(capsys, ["fk", "--inputs", str(csv), "--json", "--limit", "lock"])
    assert len(data["poses"]) == 3
    poses = forward(RobotModel.from_design(paper_robot), A)
    for row, p, n in zip(data["poses"], poses.positions, poses.directions):
        assert set(row) >= {"x", "y", "z", "nx", "ny", "nz"}
        np.testing.assert_allclose([row["x"], row["y"], row["z"]], p, rtol=0, atol=1e-12)
        np.testing.assert_allclose([row["nx"], row["ny"], row["nz"]], n, rtol=0, atol=1e-15)
    # Straight robot: (0, 0, ΣL) with q = 0.
    np.testing.assert_allclose([data["poses"][0][k] for k in "xyz"], [0, 0, 60.0], atol=1e-12)
    rc = cli.main(["fk", "--inputs", str(csv), "--limit", "lock"])
    out, _ = capsys.readouterr()
    assert rc == 0 and out.splitlines()[0] == "x,y,z,nx,ny,nz" and len(out.splitlines()) == 4


def test_fk_single_segment(tmp_path, capsys):
    csv = tmp_path / "a.csv"
    csv.write_text("q_p,Dp_p,thetaM_p\n0,0,0\n0,1.0,0\n")
    data = main_json(capsys, ["fk", str(TEMPLATES / "paper-single-segment.toml"), "--inputs", str(csv), "--json"])
    assert len(data["poses"]) == 2 and data["poses"][1]["x"] > 0  # pushed: toward the outer spine (+x)


@pytest.mark.parametrize("text, must", [
    ("q_p,Dp_p\n0,0\n", "lacks column(s) thetaM_p"),
    ("q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n0,x,0,0,0,0\n", "line 2, column Dp_p = 'x': not a number"),
    ("q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n0,nan,0,0,0,0\n", "not finite"),
    ("q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n", "no data rows"),
    ("", "empty CSV"),
    ("q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d,foo\n0,0,0,0,0,0,1\n", "unknown column(s) foo"),
    ("q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n0,0,0\n", "line 2 has 3 fields"),
])
def test_fk_bad_csv(tmp_path, capsys, text, must):
    csv = tmp_path / "a.csv"
    csv.write_text(text)
    rc = cli.main(["fk", "--inputs", str(csv), "--json"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and err.count("\n") == 1 and must in err, err


def test_fk_missing_csv_and_args(tmp_path, capsys):
    assert cli.main(["fk", "--inputs", str(tmp_path / "nope.csv")]) == 2
    assert "not found" in capsys.readouterr().err
    assert cli.main(["fk"]) == 2  # --inputs is required
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--inputs" in err


# ------------------------------------------------------------------ arguments, help, version


def test_bad_arguments(capsys):
    for argv in (["analyse", "--nope"], ["frobnicate"], []):
        rc = cli.main(argv)
        _, err = capsys.readouterr()
        assert rc == 2 and "Traceback" not in err
        if argv:
            assert err.count("\n") == 1, err


@pytest.mark.parametrize("flag", ["--help", "--version"])
def test_help_and_version_are_fast(flag):
    t0 = time.perf_counter()
    r = run([flag])
    dt = time.perf_counter() - t0
    assert r.returncode == 0, r.stderr
    if flag == "--version":
        assert __version__ in r.stdout
    else:
        for cmd in ("build", "analyse", "fk"):
            assert cmd in r.stdout
    # Measured ≈ 0.1–0.2 s here; the limit is generous because the two cores are shared.
    assert dt < 3.0, dt


def test_help_does_not_import_numpy():
    """--help stays instant because heavy modules are imported inside the subcommands."""
    code = ("import sys; from catr_fab import cli\n"
            "try:\n    cli.main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('numpy', 'scipy', 'rich', 'trimesh') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip().splitlines()[-1] == "[]", r.stdout + r.stderr


# -------------------------------------------------------------------- broken designs, real process


@pytest.mark.parametrize("text, must", [
    ("name = 'x'\n[[segments]\n", "not valid TOML"),
    ("", "name: missing"),
    ('name = "paper-dual-segment"\nfoo = 1\n', "foo = 1: unknown key"),
])
def test_subprocess_broken_design(tmp_path, text, must):
    f = tmp_path / "d.toml"
    f.write_text(text)
    r = run(["analyse", str(f), "--json"])
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and must in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_subprocess_d_s_outside_table1(tmp_path):
    text = (TEMPLATES / "paper-dual-segment.toml").read_text().replace("d_s = 0.0317", "d_s = 0.08", 1)
    f = tmp_path / "d.toml"
    f.write_text(text)
    r = run(["analyse", str(f)])
    assert r.returncode == 2 and "Traceback" not in r.stderr + r.stdout
    assert r.stderr.strip().startswith(
        "catr-fab analyse: segments[0].outer.slits.d_s = 0.08 mm: outside 0.03–0.06 mm (Table I)")
    assert r.stderr.count("\n") == 1
    out = tmp_path / "out"
    r = run(["build", str(f), "-o", str(out)])
    assert r.returncode == 2 and not out.exists() and list(tmp_path.iterdir()) == [f]


def test_subprocess_analyse_default_ok():
    r = run(["analyse", "--json"])
    assert r.returncode == 0 and json.loads(r.stdout)["design"] == "paper-dual-segment"


# ------------------------------------------------------------------------------ build


@pytest.fixture
def foundation_stages(monkeypatch):
    """Only the foundation's stages (analyse, kinematics), so these tests stay fast and test
    what they name while other stages (pattern, mesh, report) are added to the pipeline."""
    from catr_fab import pipeline as build

    monkeypatch.setattr(build, "STAGES", [s for s in build.STAGES if s.name in ("analyse", "kinematics")])


FOUNDATION_ONLY = ("import sys; from catr_fab import pipeline as build, cli; "
                   "build.STAGES[:] = [s for s in build.STAGES if s.name in ('analyse', 'kinematics')]; "
                   "sys.exit(cli.main(sys.argv[1:]))")


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def test_build_writes_files_with_sha256(tmp_path, capsys, foundation_stages):
    out = tmp_path / "b1"
    rc = cli.main(["build", "-o", str(out), "--quiet"])
    stdout, err = capsys.readouterr()
    assert rc == 0, err
    assert "stages run" in stdout and "analyse" in stdout and "kinematics" in stdout
    for name in ("analysis.json", "kinematics.json", "manifest.json"):
        assert (out / name).is_file()
    manifest = json.loads((out / "manifest.json").read_text())
    listed = {f["path"]: f for f in manifest["files"]}
    assert {"analysis.json", "kinematics.json"} <= set(listed)
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()} - {"manifest.json"}
    assert set(listed) == on_disk
    for path, f in listed.items():
        assert f["sha256"] == _sha(out / path) and f["bytes"] == (out / path).stat().st_size
    assert manifest["design"] == "paper-dual-segment"
    # analysis.json is the analyse --json result, without the command's elastic stroke (from the FE cache)
    command = main_json(capsys, ["analyse", "--json"])
    for seg in command["segments"]:
        seg.pop("elastic_stroke")
    assert json.loads((out / "analysis.json").read_text()) == command
    # kinematics.json carries a model that rebuilds the same FK.
    model = RobotModel.from_dict(json.loads((out / "kinematics.json").read_text())["model"])
    assert len(model.segments) == 2
    # Nothing but the destination is left next to it (no temporary folders).
    assert [p.name for p in tmp_path.iterdir()] == ["b1"]


def test_two_builds_identical(tmp_path, capsys, foundation_stages):
    a, b = tmp_path / "a", tmp_path / "b"
    assert cli.main(["build", "-o", str(a), "--quiet"]) == 0
    assert cli.main(["build", "-o", str(b), "--quiet"]) == 0
    capsys.readouterr()
    assert (a / "manifest.json").read_bytes() == (b / "manifest.json").read_bytes()
    # Building again over an existing output replaces it completely.
    (a / "stale.txt").write_text("old")
    assert cli.main(["build", "-o", str(a), "--quiet"]) == 0
    assert not (a / "stale.txt").exists()
    assert (a / "manifest.json").read_bytes() == (b / "manifest.json").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b"]


def test_build_default_folder_and_json(tmp_path, capsys, monkeypatch, foundation_stages):
    monkeypatch.chdir(tmp_path)
    data = main_json(capsys, ["build", str(TEMPLATES / "paper-single-segment.toml"), "--json"])
    out = tmp_path / "outputs" / "paper-single-segment"
    assert Path(data["output"]).resolve() == out.resolve() and (out / "manifest.json").is_file()
    assert [s["stage"] for s in data["stages"]][:2] == ["analyse", "kinematics"]


def test_build_subprocess_identical_bytes(tmp_path):
    """Determinism across processes (hash seeds, dict order): same design, same bytes."""
    def build(dest, seed):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        return subprocess.run([sys.executable, "-c", FOUNDATION_ONLY, "build", "-o", str(dest), "--quiet"],
                              capture_output=True, text=True, timeout=120, env=env)

    r1 = build(tmp_path / "x", "1")
    r2 = build(tmp_path / "y", "2")
    assert r1.returncode == 0 and r2.returncode == 0, r1.stderr + r2.stderr
    fx = sorted(p.relative_to(tmp_path / "x") for p in (tmp_path / "x").rglob("*") if p.is_file())
    fy = sorted(p.relative_to(tmp_path / "y") for p in (tmp_path / "y").rglob("*") if p.is_file())
    assert fx == fy
    for rel in fx:
        assert (tmp_path / "x" / rel).read_bytes() == (tmp_path / "y" / rel).read_bytes(), rel


@pytest.mark.paper_build_group   # the paper design's FE: solved once, beside the build that needs it too
def test_fk_bounds_the_paper_design_by_its_elastic_stroke(tmp_path, capsys, paper_robot):
    """``fk`` at D_p = 2.5 mm on the proximal segment of the paper design (304): under the default
    ``--limit elastic`` the pose at the elastic stroke and ``yields``; under ``--limit lock`` the
    pose at 2.5 mm (within the 4.40 mm push lock) and ``yields`` still."""
    csv = tmp_path / "a.csv"
    csv.write_text("q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n0,2.5,0,0,0,0\n0,0.1,0,0,0,0\n")
    el = main_json(capsys, ["fk", "--inputs", str(csv), "--json"])
    lk = main_json(capsys, ["fk", "--inputs", str(csv), "--json", "--limit", "lock"])
    assert el["limit"] == "elastic" and lk["limit"] == "lock"
    pull, push = el["elastic_stroke"]["proximal"]
    assert 0.4 < push < 0.7 and pull == -push
    assert [p["yields"] for p in el["poses"]] == [True, False] == [p["yields"] for p in lk["poses"]]
    assert not any(p["locked"] for p in el["poses"] + lk["poses"])
    model = RobotModel.from_design(paper_robot)
    at_stroke = forward(model, [0, push, 0, 0, 0, 0]).positions[0]
    asked = forward(model, [0, 2.5, 0, 0, 0, 0]).positions[0]
    np.testing.assert_allclose([el["poses"][0][k] for k in "xyz"], at_stroke, atol=1e-12)
    np.testing.assert_allclose([lk["poses"][0][k] for k in "xyz"], asked, atol=1e-12)
