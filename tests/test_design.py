"""Design model, TOML loader and validation rules (docs/model.md §8; issue 2 items 3 and 7).

The broken-design cases run through ``catr_fab.cli.main`` exactly as a user would: exit status
2, one line on stderr naming the field and the rule, no traceback, and no output folder left
behind by ``build``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
from pathlib import Path

import pytest

from catr_fab import cli
from catr_fab.validation.design_checks import design_checks
from catr_fab.design.model import MATERIALS, TABLE1_BOUNDS, Robot, validate_robot
from catr_fab.errors import DesignError, InputError
from catr_fab.io.design_toml import dumps_design, load_design, loads_design

TEMPLATES = Path(__file__).resolve().parent.parent / "templates"


# ------------------------------------------------------------------ a tiny TOML writer


def _val(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if not (isinstance(v, float) and math.isnan(v)) else "nan"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    raise TypeError(v)


def to_toml(data: dict, prefix: str = "") -> str:
    """Write nested dicts / arrays of tables as TOML (enough for design files)."""
    lines, subs = [], []
    for k, v in data.items():
        if isinstance(v, dict):
            subs.append((k, v, False))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            subs.append((k, v, True))
        else:
            lines.append(f"{k} = {_val(v)}")
    out = "\n".join(lines) + "\n"
    for k, v, is_array in subs:
        name = f"{prefix}{k}"
        if is_array:
            for item in v:
                out += f"\n[[{name}]]\n" + to_toml(item, name + ".")
        else:
            out += f"\n[{name}]\n" + to_toml(v, name + ".")
    return out


@pytest.fixture(scope="module")
def paper_data(paper_toml_text):
    return tomllib.loads(paper_toml_text)


def test_writer_roundtrip(paper_data, paper_robot):
    assert loads_design(to_toml(paper_data)) == paper_robot


# -------------------------------------------------------------------- broken designs

S0, S1 = ("segments", 0), ("segments", 1)


def _set(path, value):
    def f(d):
        node = d
        for p in path[:-1]:
            node = node[p]
        node[path[-1]] = value
    return f


def _del(path):
    def f(d):
        node = d
        for p in path[:-1]:
            node = node[p]
        del node[path[-1]]
    return f


def _both(*fs):
    def f(d):
        for g in fs:
            g(d)
    return f


def _prox_outer_slits(key):
    return (*S0, "outer", "slits", key)


# (id, mutation of the parsed paper design, substrings the one stderr line must contain)
CASES = [
    ("unknown-top-key", _set(("nmae",), "x"), ["nmae", "unknown key"]),
    ("unknown-segment-key", _set((*S0, "lenght"), 30.0), ["segments[0].lenght", "unknown key"]),
    ("unknown-tube-key", _set((*S1, "inner", "odd"), 0.8), ["segments[1].inner.odd", "unknown key"]),
    ("unknown-slits-key", _set(_prox_outer_slits("beta2"), 0.5), ["segments[0].outer.slits.beta2", "unknown key"]),
    ("unknown-rules-key", _set(("rules",), {"radial_gaps": 0.05}), ["rules.radial_gaps", "unknown key"]),
    ("unknown-material-key", _set(("materials",), {"ti": {"E": 1e5, "strain_limit": 0.01, "colour": "grey"}}),
     ["materials.ti.colour", "unknown key"]),
    ("missing-length", _del((*S0, "length")), ["segments[0].length", "missing"]),
    ("missing-d_s", _del(_prox_outer_slits("d_s")), ["segments[0].outer.slits.d_s", "missing"]),
    ("missing-name", _del(("name",)), ["name", "missing"]),
    ("missing-inner", _del((*S1, "inner")), ["segments[1].inner", "missing"]),
    ("length-string", _set((*S0, "length"), "30"), ["segments[0].length", "must be a number"]),
    ("stroke-scalar", _set((*S0, "stroke"), 2.5), ["segments[0].stroke", "[min, max]"]),
    ("N-string", _set(_prox_outer_slits("N"), "60"), ["segments[0].outer.slits.N", "integer"]),
    ("N-bool", _set(_prox_outer_slits("N"), True), ["segments[0].outer.slits.N", "integer"]),
    ("tube-not-table", _set((*S0, "outer"), 1.7), ["segments[0].outer", "must be a table"]),
    ("od-zero", _set((*S0, "outer", "od"), 0.0), ["segments[0].outer.od", "positive"]),
    ("od-nan", _set((*S0, "outer", "od"), float("nan")), ["segments[0].outer.od", "positive finite"]),
    ("id-ge-od", _set((*S1, "inner", "id"), 0.8), ["segments[1].inner.id", "smaller than od"]),
    ("gap-small", _set((*S0, "inner", "od"), 1.45), ["segments[0].inner.od", "radial gap", "0.05"]),
    ("segments-not-nesting", _set((*S1, "outer", "od"), 1.15), ["segments[1].outer.od", "segments[0].inner", "gap"]),
    ("n-even", _set(_prox_outer_slits("n"), 4), ["segments[0].outer.slits.n", "odd"]),
    ("n-7", _set(_prox_outer_slits("n"), 7), ["segments[0].outer.slits.n = 7", "1, 3 or 5"]),
    ("N-float", _set(_prox_outer_slits("N"), 59.8), ["segments[0].outer.slits.N = 59.8", "integer", "60"]),
    ("N-zero", _set(_prox_outer_slits("N"), 0), ["segments[0].outer.slits.N = 0", "≥ 1"]),
    ("N-over-table1", _both(_set(_prox_outer_slits("N"), 1200), _set(_prox_outer_slits("d_g"), 0.3)),
     ["segments[0].outer.slits.N = 1200", "outside 1–1000 (Table I)"]),
    ("N-leaves-no-gap", _set(_prox_outer_slits("N"), 1000), ["segments[0].outer.slits.N = 1000", "d_g = L/N - d_s"]),
    ("d_s-table1", _set(_prox_outer_slits("d_s"), 0.08),
     ["segments[0].outer.slits.d_s = 0.08 mm: outside 0.03–0.06 mm (Table I)"]),
    ("theta_s-no-waiver", _del(_prox_outer_slits("table1_waivers")),
     ["segments[0].outer.slits.theta_s = 1.1238 rad", "outside 25–60° (Table I)", "table1_waivers"]),
    ("theta_s-right-angle", _set(_prox_outer_slits("theta_s"), 1.6), ["segments[0].outer.slits.theta_s", "π/2"]),
    ("bad-waiver-name", _set(_prox_outer_slits("table1_waivers"), ["theta"]),
     ["segments[0].outer.slits.table1_waivers", "'theta'", "unknown parameter"]),
    ("waiver-not-list", _set(_prox_outer_slits("table1_waivers"), "theta_s"),
     ["segments[0].outer.slits.table1_waivers", "list"]),
    ("beta-zero", _set(_prox_outer_slits("beta"), 0.0), ["segments[0].outer.slits.beta = 0", "2π"]),
    ("beta-2pi", _set(_prox_outer_slits("beta"), 2 * math.pi), ["segments[0].outer.slits.beta", "2π"]),
    ("beta-over-2pi", _set(_prox_outer_slits("beta"), 7.0), ["segments[0].outer.slits.beta = 7", "2π"]),
    ("d_g-negative", _set(_prox_outer_slits("d_g"), -0.1), ["segments[0].outer.slits.d_g", "positive"]),
    ("unknown-material", _set((*S0, "outer", "material"), "SS316"),
     ["segments[0].outer.material = 'SS316'", "unknown material"]),
    ("material-not-string", _set((*S0, "outer", "material"), 304), ["segments[0].outer.material", "string"]),
    ("custom-material-E", _both(_set(("materials",), {"ti": {"E": -5.0, "strain_limit": 0.01}}),
                                _set((*S0, "outer", "material"), "ti")), ["materials.ti.E", "positive"]),
    ("custom-material-percent", _set(("materials",), {"ti": {"E": 1e5, "strain_limit": 6.0}}),
     ["materials.ti.strain_limit = 6", "not %"]),
    ("custom-material-missing-E", _set(("materials",), {"ti": {"strain_limit": 0.01}}), ["materials.ti.E", "missing"]),
    ("bad-name", _set(("name",), "Paper Design"), ["name = 'Paper Design'", "[a-z0-9-]+"]),
    ("name-not-string", _set(("name",), 3), ["name = 3", "string"]),
    ("bad-segment-name", _set((*S1, "name"), "Distal_1"), ["segments[1].name = 'Distal_1'", "[a-z0-9-]+"]),
    ("duplicate-segment-names", _set((*S1, "name"), "proximal"), ["segments[1].name = 'proximal'", "duplicates"]),
    ("stroke-without-zero", _set((*S0, "stroke"), [0.5, 2.5]), ["segments[0].stroke", "must contain 0"]),
    ("stroke-reversed", _set((*S0, "stroke"), [2.5, -2.5]), ["segments[0].stroke", "min ≤ max"]),
    ("stroke-beyond-length", _set((*S0, "stroke"), [-31.0, 2.5]), ["segments[0].stroke", "patterned length"]),
    ("rotation-over-2pi", _set((*S0, "rotation"), [0.0, 7.0]), ["segments[0].rotation", "2π"]),
    ("radial-gap-negative", _set(("rules",), {"radial_gap": -0.01}), ["rules.radial_gap", "non-negative"]),
    ("radial-gap-raised", _set(("rules",), {"radial_gap": 0.06}), ["segments[0].inner.od", "rules.radial_gap"]),
    ("base-length-negative", _set((*S0, "inner", "base_length"), -1.0), ["segments[0].inner.base_length", "non-negative"]),
    ("no-segments", _set(("segments",), []), ["segments", "at least one"]),
    ("segments-table", _set(("segments",), {"name": "x"}), ["segments", "array"]),
]


def _broken_file(paper_data, mutate, tmp_path):
    d = copy.deepcopy(paper_data)
    mutate(d)
    path = tmp_path / "broken.toml"
    path.write_text(to_toml(d), "utf-8")
    return path


RAW_CASES = [
    ("invalid-toml", lambda p: p.write_text('name = "x"\n[[segments]\nname = 1\n', "utf-8"), ["not valid TOML"]),
    ("empty-file", lambda p: p.write_text("", "utf-8"), ["name", "missing"]),
    ("not-utf8", lambda p: p.write_bytes(b'name = "caf\xe9"\n'), ["not UTF-8"]),
    ("not-a-file", lambda p: p.mkdir(), ["is a directory"]),
    ("missing-file", lambda p: None, ["not found"]),
    ("key-with-newline", lambda p: p.write_text('"a\\nb" = 1\nname = "x"\n', "utf-8"), ["unknown key"]),
]


def _check_one_line(capsys, rc, must):
    out, err = capsys.readouterr()
    assert rc == 2, (rc, err)
    assert "Traceback" not in err and "Traceback" not in out
    assert err.endswith("\n") and err.count("\n") == 1, repr(err)
    for m in must:
        assert m in err, (m, err)
    return err


@pytest.mark.parametrize("case_id, mutate, must", CASES, ids=[c[0] for c in CASES])
def test_broken_design_analyse(paper_data, tmp_path, capsys, case_id, mutate, must):
    path = _broken_file(paper_data, mutate, tmp_path)
    rc = cli.main(["analyse", str(path), "--json"])
    _check_one_line(capsys, rc, must)


@pytest.mark.parametrize("case_id, make, must", RAW_CASES, ids=[c[0] for c in RAW_CASES])
def test_broken_file_analyse(tmp_path, capsys, case_id, make, must):
    path = tmp_path / "broken.toml"
    make(path)
    rc = cli.main(["analyse", str(path)])
    _check_one_line(capsys, rc, must)


@pytest.mark.parametrize("case_id, mutate, must", CASES, ids=[c[0] for c in CASES])
def test_broken_design_build_leaves_nothing(paper_data, tmp_path, capsys, case_id, mutate, must):
    path = _broken_file(paper_data, mutate, tmp_path)
    out = tmp_path / "out" / "robot"
    rc = cli.main(["build", str(path), "-o", str(out), "--quiet"])
    _check_one_line(capsys, rc, must)
    assert not (tmp_path / "out").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["broken.toml"]


@pytest.mark.parametrize("case_id, make, must", RAW_CASES, ids=[c[0] for c in RAW_CASES])
def test_broken_file_build_leaves_nothing(tmp_path, capsys, case_id, make, must):
    path = tmp_path / "broken.toml"
    make(path)
    out = tmp_path / "out"
    rc = cli.main(["build", str(path), "-o", str(out), "--quiet"])
    _check_one_line(capsys, rc, must)
    assert not out.exists()


@pytest.mark.parametrize("case_id, mutate, must", CASES[1::9], ids=[c[0] for c in CASES[1::9]])
def test_broken_design_fk(paper_data, tmp_path, capsys, case_id, mutate, must):
    path = _broken_file(paper_data, mutate, tmp_path)
    csv = tmp_path / "a.csv"
    csv.write_text("q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n0,0,0,0,0,0\n", "utf-8")
    rc = cli.main(["fk", str(path), "--inputs", str(csv), "--json"])
    _check_one_line(capsys, rc, must)


def test_at_least_thirty_kinds():
    assert len(CASES) + len(RAW_CASES) >= 30


def test_every_violation_collected(paper_data):
    d = copy.deepcopy(paper_data)
    d["segments"][0]["outer"]["slits"]["d_s"] = 0.08
    d["segments"][1]["inner"]["id"] = 0.9
    d["segments"][0]["lenght"] = 1
    with pytest.raises(DesignError) as e:
        loads_design(to_toml(d))
    # Loader problems (unknown key) come first and stop before the rules are checked.
    assert any("lenght" in v for v in e.value.violations)
    del d["segments"][0]["lenght"]
    with pytest.raises(DesignError) as e:
        loads_design(to_toml(d))
    assert len(e.value.violations) == 2
    assert "(and 1 more violation)" in str(e.value)
    assert isinstance(e.value, ValueError) and isinstance(e.value, InputError)


# --------------------------------------------------------------------- model and loader


def test_default_is_the_template(paper_robot, repo_root):
    assert load_design(TEMPLATES / "paper-dual-segment.toml") == paper_robot
    embedded = repo_root / "catr_fab" / "designs" / "paper-dual-segment.toml"
    assert embedded.read_bytes() == (TEMPLATES / "paper-dual-segment.toml").read_bytes()


def test_paper_design_values(paper_robot):
    """docs/model.md §1 / §8: Table II tubes as OD/ID, N rounded 60/74, d_g = L/N - d_s."""
    prox, dist = paper_robot.segments
    assert [t.od for _, _, t in paper_robot.tubes()] == [1.7, 1.4, 1.1, 0.8]
    assert [t.id for _, _, t in paper_robot.tubes()] == [1.5, 1.2, 0.9, 0.6]
    assert [t.slits.N for _, _, t in paper_robot.tubes()] == [60, 74, 60, 74]
    for seg, _, t in paper_robot.tubes():
        assert math.isclose(t.slits.d_g, seg.length / t.slits.N - t.slits.d_s, rel_tol=1e-15)
    assert prox.translation == (0.0, 0.0) and dist.translation == (-30.0, 10.0)
    assert dist.compliant_length == 40.0 and prox.stroke == dist.stroke == (-2.5, 2.5)
    assert prox.rotation == dist.rotation == (0.0, 2 * math.pi)
    assert prox.outer.slits.table1_waivers == ("theta_s",)


def test_dumps_roundtrip(paper_robot, single_robot):
    for robot in (paper_robot, single_robot):
        text = dumps_design(robot)
        assert loads_design(text) == robot
        assert dumps_design(loads_design(text)) == text  # deterministic, a fixed point


def test_dumps_roundtrip_custom_material_and_rules(paper_robot):
    from catr_fab.design.model import Material, Rules

    ti = Material("Ti 6Al-4V grade 5", 114_000.0, 0.008, 'Ti-6Al-4V, "annealed"\nsecond line\tand a tab')
    mats = {**MATERIALS, ti.name: ti}
    seg = paper_robot.segments[0]
    seg = dataclasses.replace(seg, outer=dataclasses.replace(seg.outer, material=ti))
    robot = Robot(name="custom", segments=(seg,), rules=Rules(radial_gap=0.04, min_feature=0.03), materials=mats)
    again = loads_design(dumps_design(robot))
    assert again == robot
    assert again.segments[0].outer.material.description == ti.description


def test_robot_is_immutable_and_validates(paper_robot):
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper_robot.name = "other"
    seg = paper_robot.segments[0]
    bad = dataclasses.replace(seg.outer.slits, d_s=0.08)
    with pytest.raises(DesignError, match=r"segments\[0\]\.outer\.slits\.d_s = 0\.08 mm: outside 0\.03–0\.06 mm"):
        Robot(name="x", segments=(dataclasses.replace(seg, outer=dataclasses.replace(seg.outer, slits=bad)),))
    assert validate_robot(paper_robot) == []


def test_waiver_allows_any_table1_parameter(paper_data):
    d = copy.deepcopy(paper_data)
    sl = d["segments"][0]["inner"]["slits"]
    sl["d_h"] = 0.35
    with pytest.raises(DesignError, match="d_h = 0.35 mm: outside 0.25–0.3 mm"):
        loads_design(to_toml(d))
    sl["table1_waivers"] = ["d_h"]
    robot = loads_design(to_toml(d))
    found = [c for c in design_checks(robot) if c.id == "table1-bound" and "d_h" in c.message]
    assert len(found) == 1 and found[0].level == "warning"
    assert set(TABLE1_BOUNDS) >= {"d_s", "d_h", "l_s", "d_g", "theta_s", "N", "n"}


def test_d_g_explicit_is_kept(paper_data):
    d = copy.deepcopy(paper_data)
    d["segments"][0]["outer"]["slits"]["d_g"] = 0.4697  # Table III as printed
    robot = loads_design(to_toml(d))
    assert robot.segments[0].outer.slits.d_g == 0.4697
    pitch = [c for c in design_checks(robot) if c.id == "pitch-residual" and c.subject == "proximal.outer"][0]
    # 60 (0.0317 + 0.4697) - 30 = +0.084 mm (2.8e-3 of L > 1e-3): flagged.
    assert math.isclose(pitch.value, 60 * (0.0317 + 0.4697) - 30, rel_tol=1e-9)
    assert pitch.level == "warning"


# --------------------------------------------------------------------------- checks


def test_paper_design_checks(paper_robot):
    checks = design_checks(paper_robot)
    assert not [c for c in checks if c.level == "error"]
    warn = {(c.id, c.subject) for c in checks if c.level == "warning"}
    # The push locks (175°, 298°) lie beyond the +2.5 mm stroke; the pull locks (76°, 138°) inside -2.5 mm.
    assert ("lock-push-stroke", "proximal") in warn and ("lock-push-stroke", "distal") in warn
    assert ("table1-bound", "proximal.outer") in warn and ("table1-bound", "distal.outer") in warn
    # Hard-drawn SS304 (0.39 %): the proximal spines (0.385 % / 0.366 % at the stroke-limited 99.7°)
    # stay within it, the distal ones (0.60 % / 0.57 % at 169.5°) do not.
    for which in ("outer", "inner"):
        assert ("spine-strain", f"distal.{which}") in warn
        assert ("spine-strain", f"proximal.{which}") not in warn
    # The distal push lock (≈ 298°) is beyond a half turn: a model limit is flagged.
    assert ("lock-model", "distal") in warn
    # The pull locks are within the stroke for both (1.90 and 2.03 mm < 2.5 mm).
    assert ("lock-pull-stroke", "proximal") not in warn and ("lock-pull-stroke", "distal") not in warn
    # The strain message states the flexure-length assumption.
    strain = [c for c in checks if c.id == "spine-strain"][0]
    assert "uniform curvature" in strain.message
    for c in checks:
        assert c.level in ("error", "warning", "info") and "\n" not in c.message


def test_coupling_and_closure_values(paper_robot):
    """Check values equal the residuals computed here from the design parameters."""
    checks = {(c.id, c.subject): c for c in design_checks(paper_robot)}
    for seg, which, t in paper_robot.tubes():
        s = t.slits
        res = (2 * s.l_s - 2 * s.d_h / math.tan(s.theta_s)) * s.n - (2 * math.pi - s.beta) * t.R_o
        assert math.isclose(checks[("coupling-residual", f"{seg.name}.{which}")].value, res, rel_tol=1e-9)
        assert abs(res) < 1e-3 * (2 * math.pi - s.beta) * t.R_o  # docs/model.md §1: better than 0.1 %
    for seg in paper_robot.segments:
        o, i = seg.outer.slits, seg.inner.slits
        rel = (o.N * o.d_s / math.cos(o.theta_s) - i.N * i.d_s) / (i.N * i.d_s)
        assert math.isclose(checks[("closure-mismatch", seg.name)].value, rel, rel_tol=1e-9)
        assert abs(rel) < 0.02  # ~1 % once N is rounded (docs/model.md §4)


def test_neck_and_web_errors(paper_data):
    d = copy.deepcopy(paper_data)
    sl = d["segments"][0]["outer"]["slits"]
    # Tenon neck l_s - 2 d_h/tan θ_s ≤ 0 with θ_s = 25° (in Table I): 0.6348 - 2·0.3/tan 25° < 0.
    sl["theta_s"] = math.radians(25.0) + 1e-6
    del sl["table1_waivers"]
    robot = loads_design(to_toml(d))
    neck = [c for c in design_checks(robot) if c.id == "tenon-neck" and c.subject == "proximal.outer"][0]
    assert neck.level == "error" and neck.value < 0


# ------------------------------------------------------------- property: valid designs analyse


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(beta=st.floats(0.05, 6.2), d_s=st.floats(0.03, 0.06), d_h=st.floats(0.25, 0.3), l_s=st.floats(0.1, 0.7),
       theta_s=st.floats(math.radians(25), math.radians(60)), N=st.integers(20, 80), n=st.sampled_from([1, 3, 5]),
       which=st.sampled_from(["outer", "inner"]), k=st.sampled_from([0, 1]))
def test_any_table1_slits_load_and_analyse(paper_data, beta, d_s, d_h, l_s, theta_s, N, n, which, k):
    """Every design inside Table I loads, and analyse returns finite, strict-JSON data (checks never raise)."""
    import json

    from catr_fab.validation.analyse import analyse

    d = copy.deepcopy(paper_data)
    sl = d["segments"][k][which]["slits"]
    sl.update(beta=beta, d_s=d_s, d_h=d_h, l_s=l_s, theta_s=theta_s, N=N, n=n)
    sl.pop("table1_waivers", None)
    try:
        robot = loads_design(to_toml(d))
    except DesignError as e:
        # The only rule Table I does not imply: the derived d_g = L/N - d_s must itself lie in Table I.
        assert "d_g" in str(e) and "\n" not in str(e), str(e)
        return
    result = analyse(robot)
    json.dumps(result, allow_nan=False)
    assert all(c["level"] in ("error", "warning", "info") for c in result["checks"])
