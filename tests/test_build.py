"""`catr-fab build`: the pipeline's contract (issue 7, docs/model.md §8).

Every file listed in manifest.json with its true sha256; two builds identical; kinematics.json
loads back into the same model; a failing stage leaves the previous complete output untouched
and no temporary folder behind.
"""

from __future__ import annotations

import hashlib
import json

import pytest

from catr_fab import pipeline as build
from catr_fab.pipeline import run_build
from catr_fab.cli import main
from catr_fab.io.design_toml import load_design
from catr_fab.kinematics.fk import RobotModel


@pytest.fixture(scope="module")
def built(paper_build):
    return paper_build


def test_manifest_lists_every_file_with_its_sha256(built):
    out, _ = built
    manifest = json.loads((out / "manifest.json").read_text())
    on_disk = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file() and p.name != "manifest.json")
    assert [f["path"] for f in manifest["files"]] == on_disk
    for f in manifest["files"]:
        data = (out / f["path"]).read_bytes()
        assert hashlib.sha256(data).hexdigest() == f["sha256"]
        assert len(data) == f["bytes"]
    assert manifest["design"] == "paper-dual-segment"
    assert "catr_fab_version" in manifest
    # the resolved design in the manifest loads back to the same robot
    from catr_fab.io.design_toml import loads_design

    assert loads_design(manifest["resolved_design"]) == load_design(None)


def test_expected_files_exist(built):
    out, summary = built
    names = ["analysis.json", "design.toml", "kinematics.json", "report.html", "manifest.json",
             "cutlist.json", "inspection.json", "verification.json", "ik.json", "assembly.glb",
             "optimise/pareto.csv", "optimise/design.toml", "job.json", "stiffness.json",
             "tolerance/sweep.csv", "tolerance/sweep.json", "loads.json"]
    for seg in ("proximal", "distal"):
        for tube in ("outer", "inner"):
            names += [f"{seg}-{tube}.{ext}" for ext in ("dxf", "svg", "stl", "3mf", "glb", "nc")]
        names.append(f"sweep-{seg}.csv")
    for name in names:
        assert (out / name).is_file(), name
    assert [s["stage"] for s in summary["stages"]][-1] == "report"


def test_report_shows_each_tube_program_order_and_time(built):
    import json
    import re

    out, _ = built
    job = json.loads((out / "job.json").read_text())
    html = (out / "report.html").read_text()
    from html import unescape

    section = unescape(re.sub(r"<[^>]+>", " ", html[html.index('<section id="job">'):html.index('<section id="mesh">')]))
    for tube in job["tubes"]:
        assert tube["file"] in section and tube["order_text"] in section
        assert f'{tube["total_seconds"]:.1f}' in section


def test_kinematics_json_loads_back_into_the_same_model(built):
    out, _ = built
    data = json.loads((out / "kinematics.json").read_text())
    model = RobotModel.loads(json.dumps(data))
    # the design's model with the elastic strokes of the build's FE, under the elastic limit
    strokes = {name: {"pull": {"Dp": es["pull"]["Dp"]}, "push": {"Dp": es["push"]["Dp"]}}
               for name, es in data["elastic_stroke"].items()}
    assert model == RobotModel.from_design(load_design(None)).with_elastic(strokes, "elastic")
    assert 0.4 < model.segments[0].Dp_elastic[1] < 0.7


@pytest.mark.parametrize("workers", [1, 4])
def test_builds_on_any_number_of_processes_give_identical_files(built, tmp_path, workers):
    """The shared build ran one process per core (two on CI); one and four give the same bytes."""
    out, summary = built
    again = run_build(load_design(None), tmp_path / "again", {"workers": workers})
    a = json.loads((out / "manifest.json").read_text())["files"]
    b = json.loads((tmp_path / "again" / "manifest.json").read_text())["files"]
    assert a == b
    assert [s["stage"] for s in again["stages"]] == [s["stage"] for s in summary["stages"]]


def test_a_build_with_every_figure_drawn_afresh_gives_the_same_files(built, tmp_path, monkeypatch):
    """The other builds of the session take the report's figures from the figure cache; one with
    an empty figure cache (the FE cache shared) draws them all and writes the same bytes."""
    from catr_fab.io.cache import cache_dir
    from catr_fab.report.figure_cache import KIND

    out, _ = built
    warm = cache_dir(KIND)
    assert any(p.is_file() for p in warm.rglob("*"))        # the shared build filled it
    root = tmp_path / "cache"
    root.mkdir()
    for kind in ("stiffness", "step"):
        if cache_dir(kind).exists():
            (root / kind).symlink_to(cache_dir(kind), target_is_directory=True)
    monkeypatch.setenv("CATR_FAB_CACHE", str(root))
    run_build(load_design(None), tmp_path / "fresh")
    drawn = [p for p in (root / KIND).rglob("*") if p.is_file()]
    assert len(drawn) >= 10                                  # every figure was drawn here
    a = json.loads((out / "manifest.json").read_text())["files"]
    b = json.loads((tmp_path / "fresh" / "manifest.json").read_text())["files"]
    assert a == b


def test_the_layout_keeps_linked_stages_together_and_balances_the_rest():
    from catr_fab.pipeline.layout import plan

    one = plan(build.STAGES, 1)
    assert one.away == () and [s.name for s in one.home] == [s.name for s in build.STAGES]
    for workers in (2, 3, 4, 8):
        layout = plan(build.STAGES, workers)
        processes = [layout.home, *layout.away]
        assert len(processes) <= workers
        assert sorted(s.name for p in processes for s in p) == sorted(s.name for s in build.STAGES)
        where = {s.name: k for k, p in enumerate(processes) for s in p}
        for s in build.STAGES:      # a stage runs where the stages whose results it reads run
            for key in s.reads:
                writer = next(w for w in build.STAGES if key in w.writes)
                assert where[writer.name] == where[s.name], (s.name, key, workers)
        assert where["analyse"] == where["report-parts"] == 0
        assert where["mesh"] == where["inspect"]
    two = plan(build.STAGES, 2)
    loads = [sum(s.cost for s in p) for p in (two.home, *two.away)]
    total = sum(s.cost for s in build.STAGES)
    # longest-processing-time placement: with two processes the busier one carries less than 60 % of all
    assert max(loads) < 0.6 * total


def test_a_cold_stiffness_cache_gives_the_solves_a_process_of_their_own():
    """With the FE to solve (its cold cost, 13 CPU s), the stiffness stage is alone in its process
    with the loads stage that reads it, and the stages that shared it move beside the figures;
    warm, it shares one as before."""
    from catr_fab.pipeline.layout import plan

    cold = plan(build.STAGES, 2, {"stiffness_cold": True, "loads_cold": True})
    assert [[s.name for s in p] for p in cold.away] == [["stiffness", "loads"]]
    warm = plan(build.STAGES, 2, {"stiffness_cold": False})
    assert any("stiffness" in [s.name for s in p] and len(p) > 1 for p in (warm.home, *warm.away))


def test_a_stage_that_writes_what_it_did_not_declare_fails():
    from catr_fab.pipeline.layout import Stage, check_declarations

    stage = Stage("sneaky", lambda ctx: [], writes=("kinematics",))
    with pytest.raises(AssertionError, match=r"'sneaky' declares writing \['kinematics'\] but changed \['extra', 'kinematics'\]"):
        check_declarations(stage, {}, {"kinematics": {}, "extra": 1})
    ok = Stage("ok", lambda ctx: [], reads=("analyse",), writes=("analyse",))
    check_declarations(ok, {"analyse": 1}, {"analyse": 1})       # reading and leaving a key is fine
    with pytest.raises(AssertionError, match=r"did not leave \['x'\]"):
        check_declarations(Stage("lazy", ok.run, writes=("x",)), {}, {})
    with pytest.raises(AssertionError, match=r"dropped \['analyse'\]"):
        check_declarations(ok, {"analyse": 1}, {})


def test_every_stage_keeps_to_its_declared_reads_and_writes(built):
    # the shared build ran every stage through check_declarations: it would have raised
    out, summary = built
    assert {s["stage"] for s in summary["stages"]} == {s.name for s in build.STAGES + build.FINAL_STAGES}
    from catr_fab.report.result import BuildResult
    from dataclasses import fields

    reads = set().union(*(s.reads for s in build.FINAL_STAGES if s.name == "report"))
    assert reads == set(build.RESULTS) == {s for st in build.STAGES + build.FINAL_STAGES for s in st.writes}
    assert {f.name for f in fields(BuildResult)} - {"robot", "analysis", "parts"} <= set(build.RESULTS)


def test_failing_stage_leaves_previous_output_untouched(tmp_path, monkeypatch):
    # The swap logic does not depend on which stages run: use the cheap ones to stay fast.
    monkeypatch.setattr(build, "STAGES", [s for s in build.STAGES if s.name == "analyse"])
    monkeypatch.setattr(build, "FINAL_STAGES", [])
    dest = tmp_path / "paper"
    run_build(load_design(None), dest)
    before = {p.name: p.read_bytes() for p in dest.iterdir()}

    def broken(ctx):
        (ctx.out / "half-written.dat").write_bytes(b"x")
        raise RuntimeError("stage exploded")

    monkeypatch.setattr(build, "STAGES", build.STAGES + [build.Stage("broken", broken)])
    with pytest.raises(RuntimeError):
        run_build(load_design(None), dest)
    after = {p.name: p.read_bytes() for p in dest.iterdir()}
    assert after == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paper"]  # no temporary folder left

    # through the CLI: exit 1 with a one-line reason, output still untouched
    code = main(["build", "-o", str(dest), "--quiet"])
    assert code == 1
    assert {p.name: p.read_bytes() for p in dest.iterdir()} == before


def test_stiffness_json_has_the_public_keys_and_the_report_shows_it(built):
    import json

    out, _ = built
    data = json.loads((out / "stiffness.json").read_text())
    assert {"method", "tubes", "segments"} <= set(data)
    for t in data["tubes"]:
        assert {"name", "EI_bend", "EI_lateral", "EA", "GJ", "strain_per_curvature", "levels", "observed_order",
                "extrapolated"} <= set(t)
        # the build solves each tube's finest mesh alone (docs/stiffness.md §4)
        assert t["meshes"] == 1 and len(t["levels"]) == 1 and "seconds" not in json.dumps(t)
        assert t["observed_order"] is None
    for s in data["segments"]:
        assert {"name", "EI_bend", "EI_lateral", "strain_at_lock"} <= set(s)
        assert set(s["strain_at_lock"]) >= {"push", "pull"}
    html = (out / "report.html").read_text()
    section = html[html.index('<section id="stiffness">'):]
    assert "FE (this model, no fitting)" in section and "Strain map of one cell" in section
    assert "Not measured in this build" in section and "catr-fab build --convergence" in section

