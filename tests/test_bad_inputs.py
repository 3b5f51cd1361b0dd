"""Every bad input is exit status 2 (issue 10 item 4): one stderr line, no traceback, no file.

A corpus of bad designs and bad arguments, each run through ``catr_fab.cli.main`` as a user
would, asserting exit status 2, exactly one line on stderr naming the field or argument and the
rule, no ``Traceback`` and nothing written (the test folder is snapshotted byte for byte before
and after; the working directory is that folder, so a default ``outputs/`` would show too).
A few cases run in a real process to prove no traceback escapes.

tests/test_design.py holds the loader's and the rules' corpus (59 broken designs through
``analyse``, ``build`` and ``fk``); this one adds the plausibility limits of
:mod:`catr_fab.design.limits`, non-finite TOML values, the other commands, and the arguments
and input files of every command.  The last tests check that no ``--json`` output or JSON file
holds ``NaN`` or ``Infinity`` (:mod:`catr_fab.io.jsonio`).
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from catr_fab import cli
from catr_fab.design import limits
from catr_fab.io.design_toml import default_design_text, loads_design
from catr_fab.io.jsonio import dumps, to_jsonable

PAPER = default_design_text()
TEMPLATES = Path(__file__).resolve().parent.parent / "templates"


def edit(key: str, value: str, nth: int = 0, text: str = PAPER) -> str:
    """``text`` with the ``nth`` line ``key = …`` (in file order) replaced by ``key = value``."""
    lines = text.splitlines()
    hits = [k for k, line in enumerate(lines) if line.split("=")[0].strip() == key and "=" in line]
    lines[hits[nth]] = f"{key} = {value}"
    return "\n".join(lines) + "\n"


def with_material(E: str, strain: str = "0.0011") -> str:
    """The paper design with a ``[materials.ss]`` table (TOML allows it after the segments)."""
    return PAPER + f"\n[materials.ss]\nE = {E}\nstrain_limit = {strain}\n"


def with_rules(body: str) -> str:
    return PAPER + f"\n[rules]\n{body}\n"


def top(line: str) -> str:
    """The paper design with ``line`` among its top-level keys."""
    return PAPER.replace('name = "paper-dual-segment"', f'name = "paper-dual-segment"\n{line}', 1)


THREE_SEGMENTS = PAPER + PAPER[PAPER.index('[[segments]]\nname = "distal"'):].replace('"distal"', '"third"', 1)
BIG = "1" + "0" * 400  # a TOML integer past the largest float

# (id, design text, substrings the one stderr line must contain).  Text None: no file at all.
DESIGNS = [
    # plausibility limits (catr_fab.design.limits): never waivable
    ("od-1e300", edit("od", "1e300"), ["segments[0].outer.od = 1e+300 mm", "above 50 mm", "tube diameter"]),
    ("od-in-micrometres", edit("od", "1700.0"), ["segments[0].outer.od = 1700 mm", "above 50 mm"]),
    ("id-in-metres", edit("id", "0.0006", 3), ["segments[1].inner.id = 0.0006 mm", "below 0.001 mm"]),
    ("od-integer-past-float", edit("od", BIG), ["segments[0].outer.od = 1000", "too large"]),
    ("length-1e9", edit("length", "1e9"), ["segments[0].length = 1e+09 mm", "above 10000 mm"]),
    ("base-length-1e9", edit("base_length", "1e9"), ["segments[0].outer.base_length = 1e+09 mm", "above 10000 mm"]),
    ("tip-length-1e5", edit("tip_length", "1e5", 3), ["segments[1].inner.tip_length = 100000 mm", "above 10000"]),
    ("compliant-length-1e7", edit("compliant_length", "1e7", 1), ["segments[1].compliant_length = 1e+07 mm", "above"]),
    ("N-1e9", edit("N", "1000000000"), ["segments[0].outer.slits.N = 1000000000", f"above {limits.N_MAX}"]),
    ("N-401-digits", edit("N", BIG), ["segments[0].outer.slits.N = 100000…(401 digits)", f"above {limits.N_MAX}"]),
    ("stroke-1e6", edit("stroke", "[-1e6, 1e6]"), ["segments[0].stroke = [-1e+06, 1e+06] mm", "±10000 mm"]),
    ("translation-1e9", edit("translation", "[-1e9, 10.0]", 1), ["segments[1].translation = [-1e+09, 10] mm", "±10000"]),
    ("rotation-in-degrees", edit("rotation", "[0.0, 360.0]"), ["segments[0].rotation = [0, 360] rad", "±2π"]),
    ("d_s-in-metres", edit("d_s", "3.17e-5"), ["segments[0].outer.slits.d_s = 3.17e-05 mm", "below 0.001 mm"]),
    ("d_h-1e9", edit("d_h", "1e9"), ["segments[0].outer.slits.d_h = 1e+09 mm", "above 157.08 mm"]),
    ("l_s-1000", edit("l_s", "1000.0", 1), ["segments[0].inner.slits.l_s = 1000 mm", "above 157.08 mm"]),
    ("d_g-2e4", edit("N", "60\nd_g = 20000.0"), ["segments[0].outer.slits.d_g = 20000 mm", "above 10000 mm"]),
    ("E-in-pascal", with_material("193e9"), ["materials.ss.E = 1.93e+11 MPa", "≤ 1.2e+06 MPa"]),
    ("radial-gap-100", with_rules("radial_gap = 100.0"), ["rules.radial_gap = 100 mm", "above 50 mm"]),
    ("min-feature-60", with_rules("min_feature = 60.0"), ["rules.min_feature = 60 mm", "above 50 mm"]),
    # NaN and infinities (TOML has nan and inf)
    ("length-inf", edit("length", "inf"), ["segments[0].length = inf mm", "positive finite"]),
    ("beta-nan", edit("beta", "nan"), ["segments[0].outer.slits.beta = nan rad", "strictly between 0"]),
    ("theta_s-minus-inf", edit("theta_s", "-inf", 1), ["segments[0].inner.slits.theta_s = -inf rad", "π/2"]),
    ("stroke-nan", edit("stroke", "[nan, 2.5]"), ["segments[0].stroke = [nan, 2.5] mm", "finite min ≤ max"]),
    ("E-nan", with_material("nan"), ["materials.ss.E = nan MPa", "Young's modulus"]),
    ("d_s-inf", edit("d_s", "inf", 2), ["segments[1].outer.slits.d_s = inf mm", "positive finite"]),
    ("N-inf", edit("N", "inf"), ["segments[0].outer.slits.N = inf", "must be an integer"]),
    ("radial-gap-nan", with_rules("radial_gap = nan"), ["rules.radial_gap = nan mm", "non-negative finite"]),
    # negative lengths
    ("length-negative", edit("length", "-30.0", 1), ["segments[1].length = -30 mm", "positive"]),
    ("tip-length-negative", edit("tip_length", "-1.0"), ["segments[0].outer.tip_length = -1 mm", "non-negative"]),
    ("compliant-negative", edit("compliant_length", "-40.0", 1), ["segments[1].compliant_length = -40 mm", "non-neg"]),
    ("d_h-negative", edit("d_h", "-0.25", 3), ["segments[1].inner.slits.d_h = -0.25 mm", "positive"]),
    # integers, angles, nesting
    ("N-exponent-float", edit("N", "6e1"), ["segments[0].outer.slits.N = 60", "must be an integer", "round it"]),
    ("n-2", edit("n", "2", 2), ["segments[1].outer.slits.n = 2", "odd"]),
    ("n-0", edit("n", "0"), ["segments[0].outer.slits.n = 0", "1, 3 or 5"]),
    ("beta-negative", edit("beta", "-0.5", 1), ["segments[0].inner.slits.beta = -0.5 rad", "strictly between 0"]),
    ("beta-in-degrees", edit("beta", "29.0"), ["segments[0].outer.slits.beta = 29 rad", "2π"]),
    ("inner-touches-outer", edit("od", "1.5", 1), ["segments[0].inner.od = 1.5 mm", "radial gap"]),
    ("distal-wider-than-proximal", edit("od", "1.3", 2), ["segments[1].outer.od = 1.3 mm", "segments[0].inner"]),
    ("id-above-od", edit("id", "1.8"), ["segments[0].outer.id = 1.8 mm", "smaller than od"]),
    # wrong types and structure
    ("od-with-unit", edit("od", '"1.7 mm"'), ["segments[0].outer.od = '1.7 mm'", "must be a number"]),
    ("od-date", edit("od", "1979-05-27"), ["segments[0].outer.od = 1979-05-27", "must be a number"]),
    ("stroke-three-values", edit("stroke", "[-2.5, 0.0, 2.5]"), ["segments[0].stroke", "[min, max]"]),
    ("waivers-numbers", edit("table1_waivers", "[1]"), ["segments[0].outer.slits.table1_waivers", "list"]),
    ("rules-scalar", top("rules = 3"), ["rules = 3", "must be a table"]),
    ("materials-array", top("materials = [1]"), ["materials = [1]", "must be a table"]),
    ("unknown-slit-key", edit("d_s", "0.0339\nNn = 60", 2), ["segments[1].outer.slits.Nn = 60", "unknown key"]),
    ("three-segments", THREE_SEGMENTS, ["segments = 3 blocks", "one or two segments"]),
    ("unknown-material", edit("material", '"SS316L"', 3), ["segments[1].inner.material = 'SS316L'", "unknown"]),
    # not a design at all
    ("toml-unterminated-string", 'name = "paper\n', ["not valid TOML"]),
    ("toml-duplicate-key", 'name = "a"\nname = "b"\n', ["not valid TOML"]),
    ("comments-only", "# a design, one day\n", ["name: missing"]),
    ("name-only", 'name = "x"\n', ["segments: missing"]),
    ("segments-empty", 'name = "x"\nsegments = []\n', ["segments = []", "at least one"]),
    ("not-utf8", b'name = "caf\xe9"\n', ["not UTF-8"]),
    ("missing-file", None, ["design file not found"]),
    ("directory", "DIR", ["is a directory"]),
]


# --------------------------------------------------------------------- the check


def _snapshot(root: Path) -> dict[str, bytes | None]:
    return {p.relative_to(root).as_posix(): (p.read_bytes() if p.is_file() else None)
            for p in sorted(root.rglob("*"))}


def _run_bad(argv: list[str], root: Path, capsys, must) -> str:
    """Run ``argv``; exit 2, one stderr line with every ``must``, no traceback, ``root`` unchanged."""
    before = _snapshot(root)
    rc = cli.main(argv)
    out, err = capsys.readouterr()
    assert rc == 2, (rc, err)
    assert "Traceback" not in err + out
    assert err.endswith("\n") and err.count("\n") == 1, repr(err)
    for m in must:
        assert m in err, (m, err)
    assert _snapshot(root) == before, "a bad input wrote or changed a file"
    return err


@pytest.fixture(scope="module")
def aux(tmp_path_factory) -> dict[str, str]:
    """Valid inputs for every command, outside the snapshotted test folder."""
    import trimesh

    d = tmp_path_factory.mktemp("aux")
    (d / "fk.csv").write_text("q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n0,1,0,0,0,0\n", "utf-8")
    (d / "ik.csv").write_text("x,y,z\n5,0,58\n", "utf-8")
    trimesh.creation.box(extents=(1.0, 1.0, 1.0)).export(d / "proximal-outer.stl")
    # The paper's proximal outer tube as a plain annulus over its 51 mm, turned inside out.
    tube = trimesh.creation.annulus(r_min=0.75, r_max=0.85, height=51.0)
    tube.apply_translation([0.0, 0.0, 25.5])
    tube.invert()
    tube.export(d / "inside-out.stl")
    rc = cli.main(["verify", "--write-expected", str(d / "expected.csv")])
    assert rc == 0
    return {"fk": str(d / "fk.csv"), "ik": str(d / "ik.csv"), "mesh": str(d / "proximal-outer.stl"),
            "measured": str(d / "expected.csv"), "inside_out": str(d / "inside-out.stl")}


@pytest.fixture
def here(tmp_path, monkeypatch) -> Path:
    """The test's folder, also the working directory (a default outputs/ would land in it)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


#: Every command, given a design path: how it is called (outputs inside the test folder).
COMMANDS = {
    "analyse": lambda d, t, a: ["analyse", d, "--json"],
    "build": lambda d, t, a: ["build", d, "-o", str(t / "out" / "robot"), "--quiet"],
    "cut": lambda d, t, a: ["cut", d, "-o", str(t / "out")],
    "mesh": lambda d, t, a: ["mesh", d, "-o", str(t / "out"), "--format", "stl"],
    "fk": lambda d, t, a: ["fk", d, "--inputs", a["fk"], "--json"],
    "ik": lambda d, t, a: ["ik", d, "--targets", a["ik"]],
    "verify": lambda d, t, a: ["verify", d, "--measured", a["measured"], "--write-expected", str(t / "e.csv")],
    "optimise": lambda d, t, a: ["optimise", d, "-o", str(t / "out"), "--points", "2", "--quiet"],
    "report": lambda d, t, a: ["report", d, "-o", str(t / "out")],
    "inspect": lambda d, t, a: ["inspect", a["mesh"], "--design", d, "--tube", "proximal-outer"],
}
_OTHERS = [c for c in COMMANDS if c != "analyse"]
#: Each bad design through analyse and through one more command in turn: every command sees
#: at least five kinds.
DESIGN_RUNS = [(case, cmd) for k, case in enumerate(DESIGNS) for cmd in ("analyse", _OTHERS[k % len(_OTHERS)])]


def _design_file(root: Path, text) -> str:
    path = root / "design.toml"
    if text == "DIR":
        path.mkdir()
    elif isinstance(text, bytes):
        path.write_bytes(text)
    elif text is not None:
        path.write_text(text, "utf-8")
    return str(path)


@pytest.mark.parametrize("case, command", DESIGN_RUNS, ids=[f"{c[0]}-{cmd}" for c, cmd in DESIGN_RUNS])
def test_bad_design(here, aux, capsys, case, command):
    _id, text, must = case
    argv = COMMANDS[command](_design_file(here, text), here, aux)
    err = _run_bad(argv, here, capsys, must)
    assert err.startswith(f"catr-fab {command}: "), err


def test_every_command_sees_bad_designs():
    seen = {cmd for _, cmd in DESIGN_RUNS}
    assert seen == set(COMMANDS)
    assert min(sum(1 for _, c in DESIGN_RUNS if c == cmd) for cmd in COMMANDS) >= 5


def test_plausible_extremes_still_load():
    """The limits refuse slips, not designs: a tube at every limit loads (docs/model.md §8)."""
    text = edit("od", repr(limits.DIAMETER_MAX), 0)
    text = edit("id", repr(limits.DIAMETER_MAX - 0.2), 0, text)
    text = edit("base_length", repr(limits.LENGTH_MAX), 0, text)
    text = edit("compliant_length", repr(limits.LENGTH_MAX), 1, text)
    text = edit("translation", f"[{-limits.LENGTH_MAX!r}, {limits.LENGTH_MAX!r}]", 1, text)
    text = edit("rotation", f"[{-math.pi!r}, {math.pi!r}]", 0, text)
    robot = loads_design(text)
    assert robot.segments[0].outer.od == limits.DIAMETER_MAX
    assert robot.segments[1].translation == (-limits.LENGTH_MAX, limits.LENGTH_MAX)


# --------------------------------------------------------------------- bad arguments and input files

FK_HEAD = "q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n"
IK_HEAD = "x,y,z\n"
SWEEP_HEAD = "segment,Dp,x,y,z\n"


def _file(name: str, content: str | bytes | None):
    """A setup step: write ``content`` to ``name`` in the test folder (a folder for ``"DIR"``)."""
    def make(root: Path) -> str:
        path = root / name
        if content == "DIR":
            path.mkdir(parents=True)
        elif isinstance(content, bytes):
            path.write_bytes(content)
        elif content is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(content, "utf-8")
        return str(path)
    return make


def _args(*parts):
    """argv from strings, ``{aux key}`` placeholders and setup steps (called with the test folder)."""
    def build(root: Path, a: dict) -> list[str]:
        out = []
        for p in parts:
            if callable(p):
                out.append(p(root))
            elif p.startswith("{") and p.endswith("}"):
                out.append(a[p[1:-1]])
            elif p.startswith("@"):
                out.append(str(root / p[1:]))
            else:
                out.append(p)
        return out
    return build


A_FILE = _file("a-file.txt", "not a folder\n")

ARGUMENTS = [
    # fk: the actuation CSV
    ("fk-inf", _args("fk", "--inputs", _file("a.csv", FK_HEAD + "0,inf,0,0,0,0\n")), ["column Dp_p", "not finite"]),
    ("fk-absurd-stroke", _args("fk", "--inputs", _file("a.csv", FK_HEAD + "0,1e300,0,0,0,0\n")),
     ["line 2, column Dp_p = 1e300 mm", "beyond ±10000 mm"]),
    ("fk-absurd-advance", _args("fk", "--inputs", _file("a.csv", FK_HEAD + "0,0,0,-2e4,0,0\n")),
     ["column q_d = -2e4 mm", "beyond ±10000 mm"]),
    ("fk-repeated-column", _args("fk", "--inputs", _file("a.csv", "q_p,q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n"
                                                                  "0,0,0,0,0,0,0\n")), ["q_p appear more than once"]),
    ("fk-single-segment-columns", _args("fk", "--inputs", _file("a.csv", "q_p,Dp_p,thetaM_p\n0,0,0\n")),
     ["lacks column(s) q_d,Dp_d,thetaM_d"]),
    ("fk-csv-is-folder", _args("fk", "--inputs", _file("a.csv", "DIR")), ["cannot read CSV"]),
    ("fk-csv-binary", _args("fk", "--inputs", _file("a.csv", b"\xff\xfe\x00\x81")), ["cannot read CSV"]),
    ("fk-no-inputs", _args("fk"), ["--inputs"]),
    # ik: the targets CSV
    ("ik-missing-z", _args("ik", "--targets", _file("t.csv", "x,y\n1,2\n")), ["lacks column(s) z"]),
    ("ik-not-a-number", _args("ik", "--targets", _file("t.csv", IK_HEAD + "1,2,abc\n")),
     ["line 2, column z = 'abc': not a number"]),
    ("ik-nan", _args("ik", "--targets", _file("t.csv", IK_HEAD + "1,nan,30\n")), ["column y = 'nan': not finite"]),
    ("ik-absurd-target", _args("ik", "--targets", _file("t.csv", IK_HEAD + "1e300,0,40\n")),
     ["column x = 1e300 mm", "beyond ±10000 mm"]),
    ("ik-partial-direction", _args("ik", "--targets", _file("t.csv", "x,y,z,nx\n0,0,30,1\n")),
     ["nx,ny,nz must be given together"]),
    ("ik-direction-not-unit", _args("ik", "--targets", _file("t.csv", "x,y,z,nx,ny,nz\n25,0,40,1,1,1\n")),
     ["target 0", "unit vector"]),
    ("ik-direction-zero", _args("ik", "--targets", _file("t.csv", "x,y,z,nx,ny,nz\n25,0,40,0,0,0\n")),
     ["has length 0"]),
    ("ik-header-only", _args("ik", "--targets", _file("t.csv", IK_HEAD)), ["no data rows"]),
    ("ik-missing-file", _args("ik", "--targets", "@nope.csv"), ["CSV file not found"]),
    ("ik-bad-method", _args("ik", "--targets", "{ik}", "--method", "newton"), ["invalid choice: 'newton'"]),
    # verify: the measured sweep and the expected file
    ("verify-nothing-to-do", _args("verify"), ["needs --measured CSV and/or --write-expected CSV"]),
    ("verify-missing-z", _args("verify", "--measured", _file("m.csv", "segment,Dp,x,y\n0,0,0,0\n")),
     ["lacks column(s) z"]),
    ("verify-not-a-number", _args("verify", "--measured", _file("m.csv", SWEEP_HEAD + "0,zero,0,0,30\n")),
     ["column Dp = 'zero': not a number"]),
    ("verify-nan", _args("verify", "--measured", _file("m.csv", SWEEP_HEAD + "0,0,nan,0,30\n")), ["not finite"]),
    ("verify-segment-index", _args("verify", "--measured", _file("m.csv", SWEEP_HEAD + "5,0,0,0,30\n")),
     ["segment = 5 is not a segment index"]),
    ("verify-short-sweep", _args("verify", "--measured", _file("m.csv", SWEEP_HEAD + "0,0,0,0,30\n")),
     ["the sweep has 81"]),
    ("verify-absurd-position", _args("verify", "--measured", _file("m.csv", SWEEP_HEAD + "0,0,0,0,1e300\n")),
     ["column z = 1e300 mm", "beyond ±10000 mm"]),
    ("verify-expected-is-folder", _args("verify", "--write-expected", _file("out", "DIR")), ["is a folder"]),
    ("verify-expected-under-a-file", _args("verify", "--write-expected", lambda r: str(Path(A_FILE(r)) / "e.csv")),
     ["a-file.txt is a file, not a folder"]),
    ("verify-bad-measured-writes-nothing",
     _args("verify", "--measured", _file("m.csv", SWEEP_HEAD + "0,0,0,0\n"), "--write-expected", "@expected.csv"),
     ["line 2 has 4 fields"]),
    # cut
    ("cut-format-pdf", _args("cut", "-o", "@out", "--format", "pdf"), ["--format 'pdf'", "dxf, svg"]),
    ("cut-format-empty", _args("cut", "-o", "@out", "--format", ","), ["give at least one of dxf, svg"]),
    ("cut-kerf-negative", _args("cut", "-o", "@out", "--kerf", "-0.01"), ["--kerf = -0.01 mm", "non-negative"]),
    ("cut-kerf-nan", _args("cut", "-o", "@out", "--kerf", "nan"), ["--kerf = nan mm", "finite"]),
    ("cut-kerf-inf", _args("cut", "-o", "@out", "--kerf", "inf"), ["--kerf = inf mm", "finite"]),
    ("cut-kerf-wider-than-slit", _args("cut", "-o", "@out", "--kerf", "0.5"), ["not wider than the kerf 0.5 mm"]),
    ("cut-centreline-kerf", _args("cut", "-o", "@out", "--mode", "centreline", "--kerf", "0.01"),
     ["centreline mode needs kerf = d_s"]),
    ("cut-bad-mode", _args("cut", "-o", "@out", "--mode", "engrave"), ["invalid choice: 'engrave'"]),
    ("cut-kerf-text", _args("cut", "-o", "@out", "--kerf", "thin"), ["invalid float value: 'thin'"]),
    ("cut-output-is-a-file", _args("cut", "-o", A_FILE), ["a-file.txt: exists and is not a folder"]),
    ("cut-output-under-a-file", _args("cut", "-o", lambda r: str(Path(A_FILE(r)) / "sub")),
     ["a-file.txt is a file, not a folder"]),
    ("cut-no-output", _args("cut"), ["-o/--output"]),
    # mesh
    ("mesh-chord-zero", _args("mesh", "-o", "@out", "--chord", "0"), ["--chord = 0.0 mm", "[1e-06, 0.1) mm"]),
    ("mesh-chord-negative", _args("mesh", "-o", "@out", "--chord", "-0.001"), ["--chord = -0.001 mm"]),
    ("mesh-chord-nan", _args("mesh", "-o", "@out", "--chord", "nan"), ["--chord = nan mm"]),
    ("mesh-chord-inf", _args("mesh", "-o", "@out", "--chord", "inf"), ["--chord = inf mm"]),
    ("mesh-chord-1e-12", _args("mesh", "-o", "@out", "--chord", "1e-12"), ["--chord = 1e-12 mm", "not accuracy"]),
    ("mesh-chord-coarse", _args("mesh", "-o", "@out", "--chord", "0.5"), ["--chord = 0.5 mm"]),
    ("mesh-format-obj", _args("mesh", "-o", "@out", "--format", "obj"), ["--format 'obj'", "stl, 3mf, glb"]),
    ("mesh-format-empty", _args("mesh", "-o", "@out", "--format", ""), ["--format ''"]),
    ("mesh-output-is-a-file", _args("mesh", "-o", A_FILE), ["exists and is not a folder"]),
    # build
    ("build-chord-zero", _args("build", "-o", "@out/robot", "--chord", "0", "--quiet"), ["--chord = 0.0 mm"]),
    ("build-chord-nan", _args("build", "-o", "@out/robot", "--chord", "nan", "--quiet"), ["--chord = nan mm"]),
    ("build-chord-1e-12", _args("build", "-o", "@out/robot", "--chord", "1e-12", "--quiet"), ["--chord = 1e-12"]),
    ("build-output-is-a-file", _args("build", "-o", A_FILE, "--quiet"), ["exists and is not a folder"]),
    ("build-over-a-foreign-folder", _args("build", "-o", lambda r: str(Path(_file("mine/notes.txt", "keep me\n")(r))
                                                                         .parent), "--quiet"),
     ["not a catr-fab build output (no manifest.json)"]),
    ("build-output-under-a-file", _args("build", "-o", lambda r: str(Path(A_FILE(r)) / "robot"), "--quiet"),
     ["a-file.txt is a file, not a folder"]),
    # optimise
    ("optimise-pick-unknown", _args("optimise", "-o", "@out", "--pick", "best"), ["--pick 'best'", "knee"]),
    ("optimise-pick-angle-text", _args("optimise", "-o", "@out", "--pick", "angle:wide"), ["angle needs a number"]),
    ("optimise-pick-eps-below-1", _args("optimise", "-o", "@out", "--pick", "eps:0.5"), ["eps needs a number"]),
    ("optimise-pick-angle-negative", _args("optimise", "-o", "@out", "--pick", "angle:-5"), ["--pick 'angle:-5'"]),
    ("optimise-kerf-negative", _args("optimise", "-o", "@out", "--kerf", "-1"), ["--kerf -1.0 mm"]),
    ("optimise-kerf-nan", _args("optimise", "-o", "@out", "--kerf", "nan"), ["--kerf nan mm"]),
    ("optimise-points-zero", _args("optimise", "-o", "@out", "--points", "0"), ["--points 0"]),
    ("optimise-points-text", _args("optimise", "-o", "@out", "--points", "many"), ["invalid int value: 'many'"]),
    ("optimise-theta-max-nan", _args("optimise", "-o", "@out", "--theta-max", "nan"), ["--theta-max nan°"]),
    ("optimise-theta-max-negative", _args("optimise", "-o", "@out", "--theta-max", "-10"), ["--theta-max -10.0°"]),
    ("optimise-material-unknown", _args("optimise", "-o", "@out", "--material", "unobtainium"),
     ["--material 'unobtainium'", "unknown material"]),
    ("optimise-formulation-bogus", _args("optimise", "-o", "@out", "--formulation", "exact"),
     ["invalid choice: 'exact'"]),
    ("optimise-output-is-a-file", _args("optimise", "-o", A_FILE), ["exists and is not a folder"]),
    # inspect
    ("inspect-missing-mesh", _args("inspect", "@nope.stl"), ["no such file"]),
    ("inspect-csv-as-mesh", _args("inspect", _file("m.csv", "x,y,z\n0,0,0\n")), ["cannot be read"]),
    ("inspect-unknown-segment", _args("inspect", "{mesh}", "--tube", "elbow-outer"),
     ["--tube 'elbow-outer': not a tube of design"]),
    ("inspect-unknown-tube", _args("inspect", "{mesh}", "--tube", "proximal-middle"), ["not a tube of design"]),
    ("inspect-tube-without-dash", _args("inspect", "{mesh}", "--tube", "proximal"), ["not a tube of design"]),
    ("inspect-design-missing", _args("inspect", "{mesh}", "--design", "@nope.toml"), ["design file not found"]),
    ("inspect-box-as-tube", _args("inspect", "{mesh}", "--tube", "proximal-outer"), ["has no material at z"]),
    ("inspect-inside-out-tube", _args("inspect", "{inside_out}", "--tube", "proximal-outer"),
     ["inside-out.stl", "signed area", "not positive"]),
    # report
    ("report-output-is-a-file", _args("report", "-o", A_FILE), ["exists and is not a folder"]),
    ("report-html-is-a-folder", _args("report", "-o", lambda r: str(Path(_file("rep/report.html", "DIR")(r)).parent)),
     ["report.html is a folder"]),
    # the parser
    ("analyse-two-designs", _args("analyse", "{mesh}", "{mesh}"), ["unrecognized arguments"]),
]


@pytest.mark.parametrize("case_id, make, must", ARGUMENTS, ids=[c[0] for c in ARGUMENTS])
def test_bad_argument(here, aux, capsys, case_id, make, must):
    argv = make(here, aux)
    err = _run_bad(argv, here, capsys, must)
    assert err.startswith("catr-fab") and ": " in err, err


def test_corpus_size():
    """Issue 10 item 4 asks for ≥ 40 kinds of bad design and bad argument."""
    assert len(DESIGNS) + len(ARGUMENTS) >= 40
    assert len({c[0] for c in DESIGNS}) == len(DESIGNS) and len({c[0] for c in ARGUMENTS}) == len(ARGUMENTS)


# --------------------------------------------------------------------- in a real process


PROCESS_CASES = [
    ("od-1e300", lambda r: ["analyse", _design_file(r, edit("od", "1e300"))], "above 50 mm"),
    ("ik-absurd-target", lambda r: ["ik", "--targets", _file("t.csv", IK_HEAD + "1e300,0,40\n")(r)], "±10000 mm"),
    ("mesh-chord-nan", lambda r: ["mesh", "-o", str(r / "out"), "--chord", "nan"], "--chord = nan mm"),
    ("build-over-a-foreign-folder", lambda r: ["build", "-o", str(Path(_file("mine/x.txt", "keep\n")(r)).parent)],
     "no manifest.json"),
    ("toml-binary", lambda r: ["cut", _design_file(r, b"\x00\x01name"), "-o", str(r / "out")], "not valid TOML"),
]


@pytest.mark.parametrize("case_id, make, must", PROCESS_CASES, ids=[c[0] for c in PROCESS_CASES])
def test_bad_input_in_a_process(tmp_path, case_id, make, must):
    argv = make(tmp_path)
    before = _snapshot(tmp_path)
    r = subprocess.run([sys.executable, "-m", "catr_fab.cli", *argv], capture_output=True, text=True,
                       timeout=120, cwd=tmp_path, check=False)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr + r.stdout and r.stdout == ""
    assert r.stderr.count("\n") == 1 and must in r.stderr, r.stderr
    assert _snapshot(tmp_path) == before


# --------------------------------------------------------------------- strict JSON everywhere


def test_dumps_writes_null_for_non_finite_and_plain_numbers():
    data = {"b": float("nan"), "a": [np.float64(np.inf), -math.inf, np.float32(0.5)], "k": np.int64(7),
            "arr": np.array([[1.0, np.nan]]), "t": (np.bool_(True), None), "p": Path("x/y.csv")}
    text = dumps(data)
    assert text.endswith("}\n") and text.count("\n") > 1          # indented, one trailing newline
    assert list(json.loads(text)) == ["b", "a", "k", "arr", "t", "p"]  # the producer's key order
    assert json.loads(text) == {"b": None, "a": [None, None, 0.5], "k": 7, "arr": [[1.0, None]],
                                "t": [True, None], "p": "x/y.csv"}
    assert to_jsonable({"x": [float("inf")]}) == {"x": [None]}
    assert json.loads(dumps({"θ": "°"})) == {"θ": "°"} and "θ" in dumps({"θ": 1})  # UTF-8, not \\u escapes
    with pytest.raises(TypeError):
        dumps({"x": object()})


def _strict(text: str):
    """Parse ``text`` as strict JSON: the non-standard NaN / Infinity tokens are refused."""
    def refuse(token):
        raise AssertionError(f"non-finite JSON token {token}")
    assert not re.search(r"\b(NaN|-?Infinity)\b", text)
    return json.loads(text, parse_constant=refuse)


#: A degenerate but valid design: one segment that neither bends, turns nor advances, and has no
#: uncut base (only a tip land), so that every ratio and range the outputs hold is at an edge.
DEGENERATE = edit("stroke", "[0.0, 0.0]", 0, (TEMPLATES / "paper-single-segment.toml").read_text("utf-8"))
DEGENERATE = edit("rotation", "[0.0, 0.0]", 0, DEGENERATE)
DEGENERATE = edit("base_length", "0.0", 0, DEGENERATE)
DEGENERATE = edit("base_length", "0.0", 1, DEGENERATE)


@pytest.mark.parametrize("which", ["paper", "degenerate"])
def test_no_json_output_holds_nan_or_infinity(tmp_path, capsys, monkeypatch, which):
    from catr_fab import pipeline

    monkeypatch.setattr(pipeline, "STAGES", [s for s in pipeline.STAGES if s.name in ("analyse", "kinematics")])
    if which == "paper":
        design = []  # the embedded paper design
        fk = "q_p,Dp_p,thetaM_p,q_d,Dp_d,thetaM_d\n0,0,0,0,0,0\n0,4,1,5,-2,2\n0,-2.5,3,-10,2.5,0\n"
        ik = "x,y,z,nx,ny,nz\n0,0,70,0,0,1\n10,5,55,0.6,0,0.8\n1000,0,0,1,0,0\n"
        optimise = ["--points", "8", "--strain", "uniform"]   # 304: no design survives the FE strain loop
    else:
        path = tmp_path / "degenerate.toml"
        path.write_text(DEGENERATE, "utf-8")
        loads_design(DEGENERATE)  # valid
        design = [str(path)]
        fk = "q_p,Dp_p,thetaM_p\n0,0,0\n0,2,1\n0,-2,3\n"
        ik = "x,y,z,nx,ny,nz\n0,0,30,0,0,1\n5,5,25,0.6,0,0.8\n"
        optimise = ["--points", "8", "--formulation", "paper"]  # the physical one has no design at stroke 0
    (tmp_path / "fk.csv").write_text(fk, "utf-8")
    (tmp_path / "ik.csv").write_text(ik, "utf-8")

    def run(*argv):
        rc = cli.main(list(argv))
        out, err = capsys.readouterr()
        assert rc == 0, (argv, err)
        return _strict(out)

    run("analyse", *design, "--json")
    run("fk", *design, "--inputs", str(tmp_path / "fk.csv"), "--json")
    run("ik", *design, "--targets", str(tmp_path / "ik.csv"), "--json")
    run("optimise", *design, "-o", str(tmp_path / "opt"), "--json", "--quiet", *optimise)
    run("cut", *design, "-o", str(tmp_path / "cut"), "--json")
    mesh = run("mesh", *design, "-o", str(tmp_path / "mesh"), "--format", "stl", "--chord", "0.05", "--json")
    stl = next(f for f in mesh["files"] if f.endswith("proximal-outer.stl"))
    run("inspect", stl, *(["--design", design[0]] if design else ["--tube", "proximal-outer"]), "--json")
    if which == "paper":  # the bench protocol sweeps D_p to ±2 mm: the degenerate stroke refuses it
        assert cli.main(["verify", "--write-expected", str(tmp_path / "sweep.csv")]) == 0
        capsys.readouterr()
        run("verify", "--measured", str(tmp_path / "sweep.csv"), "--json")
    run("build", *design, "-o", str(tmp_path / "build"), "--json")
    files = sorted(tmp_path.rglob("*.json"))
    assert {f.name for f in files} >= {"summary.json", "cutlist.json", "analysis.json", "kinematics.json",
                                       "manifest.json"}
    for f in files:
        _strict(f.read_text("utf-8"))
