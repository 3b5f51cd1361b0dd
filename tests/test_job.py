"""Rotary tube-laser programs (issue 12): replayed by an independent G-code reader.

The programs are parsed with ``gcodeparser`` (PyPI), not with our writer's code, and replayed
here with LinuxCNC's semantics (modal G90/G20/G21/G93/G94, F of a move with an axial component in
axial units per minute, of a rotary-only move in deg/min; M3/M5/M64/M65/M68 at once, M62/M63/M67
at the start of the next move; G4 P in seconds).  The rotary axis is unwrapped back to arc
length and the laser-on path compared with the exact slit geometry of
:mod:`catr_fab.fabrication.pattern` (contours flattened at a 1 nm chord, shapely distances).
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from catr_fab import cli
from catr_fab.design.model import Robot
from catr_fab.errors import DesignError, InputError
from catr_fab.fabrication.job import plan_tube
from catr_fab.report.render import job_rows
from catr_fab.fabrication.machine import Machine
from catr_fab.fabrication.pattern import PatternError, flatten, slit_centreline, slit_contour
from catr_fab.io.gcode import program_text
from catr_fab.pipeline.job_files import write_job
from catr_fab.io.machine_toml import MachineError, load_machine, loads_machine

gcodeparser = pytest.importorskip("gcodeparser")

MACHINES = resources.files("catr_fab").joinpath("machines")
DEFAULT = Path(str(MACHINES.joinpath("linuxcnc-fibre.toml")))
SECOND = Path(str(MACHINES.joinpath("linuxcnc-sync-g93.toml")))

#: The issue's bar: the laser-on path within 1 µm of the geometry it should cut (mm).
PATH_TOL = 1e-3
#: Flattening chord of the reference contours: 1 nm, a thousandth of PATH_TOL.
REF_CHORD = 1e-6
#: The time estimate against the replayed program: 1 % (the issue's bar).
TIME_REL = 1e-2


# ----------------------------------------------------------------------------- the replay


@dataclasses.dataclass
class Replayed:
    moves: list          # (kind "G0"/"G1", start (2,), end (2,), laser on, seconds, run index or None)
    runs: list           # laser-on passes: dict(points [(ax, rot)], power, pierce dwell, start index)
    dwell: float
    seconds: float
    laser_on_seconds: float
    units_mm: float


def replay(text: str, prof: dict) -> Replayed:
    """Replay a program with LinuxCNC's modal semantics; positions in program units and degrees."""
    ax = prof["axes"]["axial"]
    ro = prof["axes"]["rotary"]
    rapid_ax = prof["feeds"]["rapid_axial"]
    rapid_ro = prof["feeds"]["rapid_rotary"]
    units = None
    feed_mode = None
    pos = [None, None]
    F = None
    laser, power = False, 0.0
    pending_laser, pending_power = None, None
    moves, runs = [], []
    current = None
    dwell_total = seconds = on_seconds = 0.0
    ended = False

    def start_motion():
        nonlocal laser, power, pending_laser, pending_power
        if pending_power is not None:
            power, pending_power = pending_power, None
        if pending_laser is not None:
            set_laser(pending_laser)
            pending_laser = None

    def set_laser(on):
        nonlocal laser, current
        if on and not laser:
            current = {"points": [tuple(pos)], "power": power, "dwell": 0.0}
            runs.append(current)
        if not on:
            current = None
        laser = on

    for line in gcodeparser.parse_gcode_lines(text):
        assert not ended, "words after the program end"
        letter, number = line.command
        p = line.params
        code = f"{letter}{number}"
        if code in ("G20", "G21"):
            units = 25.4 if code == "G20" else 1.0
        elif code == "G91":
            pytest.fail("incremental distance mode is not expected")
        elif code in ("G93", "G94"):
            feed_mode = code
        elif code in ("G90", "G40", "G49", "G80", "G54", "G61", "G64"):
            pass
        elif code in ("G0", "G1"):
            assert units is not None and feed_mode is not None, "motion before units and feed mode"
            assert set(p) <= {ax, ro, "F"}, f"unexpected words {p} (no other axis may move)"
            if "F" in p:
                F = float(p["F"])
            end = [float(p.get(ax, pos[0] if pos[0] is not None else math.nan)),
                   float(p.get(ro, pos[1] if pos[1] is not None else math.nan))]
            assert not any(math.isnan(v) for v in end), "first move must name both axes"
            start_motion()
            if pos[0] is None:
                pos = end
                continue
            dax, dro = abs(end[0] - pos[0]), abs(end[1] - pos[1])
            if code == "G0":
                t = 60.0 * max(dax * units / rapid_ax, dro / rapid_ro)
            else:
                assert F is not None and F > 0, "feed move without a feed"
                if feed_mode == "G93":
                    assert "F" in p, "G93 needs F on every feed move"
                    t = 60.0 / F
                else:
                    t = 60.0 * (dax / F if dax > 0 else dro / F)
            moves.append((code, np.array(pos), np.array(end), laser, t, len(runs) - 1 if laser else None))
            seconds += t
            if laser:
                on_seconds += t
                current["points"].append(tuple(end))
            pos = end
        elif code == "G4":
            dwell = float(p["P"])
            dwell_total += dwell
            seconds += dwell
            if laser:
                on_seconds += dwell
                current["dwell"] += dwell
        elif code == "M3":
            power = float(p.get("S", power))
            set_laser(True)
        elif code == "M5":
            set_laser(False)
        elif code in ("M62", "M63", "M64", "M65"):
            assert int(p["P"]) == 0
            if code == "M62":
                pending_laser = True
            elif code == "M63":
                pending_laser = False
            else:
                set_laser(code == "M64")
        elif code in ("M67", "M68"):
            assert int(p["E"]) == 0
            if code == "M67":
                pending_power = float(p["Q"])
            else:
                power = float(p["Q"])
                if current is not None and len(current["points"]) == 1:
                    current["power"] = power
        elif code in ("M2", "M30"):
            assert not laser, "program ends with the beam on"
            ended = True
        else:
            pytest.fail(f"unexpected word {code} on line {line.line_index + 1}")
    assert ended, "no program end"
    return Replayed(moves, runs, dwell_total, seconds, on_seconds, units)


def _profile(path: Path) -> dict:
    return tomllib.loads(path.read_text("utf-8"))


def _unwrap(points, prof: dict, od: float, units_mm: float) -> np.ndarray:
    """(axial, rotary deg) → (X mm, Y mm arc length from the spine centreline)."""
    a = np.asarray(points, float)
    sign = prof["axes"].get("rotary_sign", 1)
    zero = prof["axes"].get("rotary_zero", 0.0)
    return np.column_stack([a[:, 0] * units_mm, (a[:, 1] - zero) * sign * math.pi * od / 360.0])


def _xy(uv: np.ndarray, xb: float) -> np.ndarray:
    return np.column_stack([uv[:, 1] + xb, uv[:, 0]])


def _length(p: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(p, axis=0).T)))


# ------------------------------------------------------------------------ the checks


def check_tube(text: str, summary: dict, segment, which: str, prof: dict, mode: str, kerf: float) -> dict:
    """Every "Done when" check of issue 12 on one replayed program; returns what was measured."""
    tube = segment.tube(which)
    s = tube.slits
    L = segment.length
    xb = tube.base_length
    W = xb + L + tube.tip_length
    circ = math.pi * tube.od
    rep = replay(text, prof)
    measured = {}
    # two quanta of the program's numbers: the axial one dominates (1 nm in mm, 2.5 nm in inch)
    quantum = 2 * 10.0 ** -prof.get("path", {}).get("decimals", 6) * rep.units_mm

    # the beam is off for every rapid, and no programmed point leaves the tube (+ the parting half-kerf)
    assert all(not mv[3] for mv in rep.moves if mv[0] == "G0"), "laser-on rapid"
    ends = np.array([m[2] for m in rep.moves])
    x = ends[:, 0] * rep.units_mm
    assert x.min() >= 0.0 and x.max() <= W + kerf / 2 + quantum, (x.min(), x.max(), W)

    # exactly: the fiducial, N slit loops, the parting cut — in that order
    runs = rep.runs
    assert len(runs) == s.N + 2
    cut_power = prof["laser"]["cut_power"]
    eng_power = prof["laser"]["engrave_power"]
    fid, slits, part = runs[0], runs[1:-1], runs[-1]
    assert fid["power"] == pytest.approx(eng_power) and fid["dwell"] == 0.0
    assert all(r["power"] == pytest.approx(cut_power) and r["dwell"] > 0 for r in slits + [part])
    fxy = _unwrap(fid["points"], prof, tube.od, rep.units_mm)
    assert np.allclose(fxy[:, 0], xb / 2, atol=quantum)                  # the middle of the rigid base
    assert fxy[0, 1] < 0 < fxy[-1, 1]                                   # across the spine centreline

    # the parting cut: one full turn at W + kerf/2, closed exactly once
    pxy = _unwrap(part["points"], prof, tube.od, rep.units_mm)
    assert np.allclose(pxy[:, 0], W + kerf / 2, atol=quantum)
    turned = float(np.sum(np.diff(pxy[:, 1])))
    assert abs(abs(turned) - circ) < quantum and np.all(np.sign(np.diff(pxy[:, 1])) == np.sign(turned))

    # each slit: which one it is (from its pierce), pierce inside the removed region, path on the geometry
    region0 = shapely.Polygon(_xy(flatten(slit_contour(tube, L, 0, 0.0), REF_CHORD), xb))
    boundary0 = region0.exterior
    if mode == "outline":
        target0 = shapely.LinearRing(_xy(flatten(slit_contour(tube, L, 0, kerf), REF_CHORD), xb))
    else:
        target0 = shapely.LineString(_xy(slit_centreline(tube, L, 0), xb))
    ks, paths = [], []
    for r in slits:
        xy = _unwrap(r["points"], prof, tube.od, rep.units_mm)
        k = int(math.floor((xy[0, 0] - xb) / s.pitch))
        ks.append(k)
        paths.append(xy - np.array([k * s.pitch, 0.0]))                # into slit 0's place
    assert ks == list(range(s.N)), "slits must be cut once each, base to tip"
    pierces = shapely.points(np.array([p[0] for p in paths]))
    assert np.all(shapely.contains(region0, pierces)), "a pierce outside the removed region"
    pierce_clear = shapely.distance(pierces, boundary0)
    measured["pierce_clearance_min"] = float(pierce_clear.min())
    assert pierce_clear.min() >= s.d_s / 2 - PATH_TOL
    # slits are congruent: every path is slit 0's, translated (within two coordinate quanta); a
    # centreline may be run from either end
    for p in paths[1:]:
        same = [q for q in (paths[0], paths[0][::-1]) if q.shape == p.shape]
        assert min(np.abs(p - q).max() for q in same) <= quantum + 1e-12
        if mode == "outline":
            assert np.abs(p - paths[0]).max() <= quantum + 1e-12
    worst = 0.0
    for i in sorted({0, s.N // 2, s.N - 1}):                             # measured in full on three
        p = paths[i]
        if mode == "outline":
            d = shapely.distance(shapely.points(p), target0)
            # the loop ends where it entered the contour: that point splits lead-in and loop
            entry = int(np.argmax(np.hypot(*(p - p[-1]).T) <= 1e-9))
            lead, loop = p[:entry + 1], p[entry:]
            assert 1 <= entry < len(p) - 1, "no lead-in, or no closed loop"
            assert d[0] > PATH_TOL, "the pierce is on the contour"
            # the lead-in never brings the beam onto kept material
            lead_clear = boundary0.distance(shapely.LineString(lead))
            assert lead_clear >= kerf / 2 - PATH_TOL, lead_clear
            assert region0.contains(shapely.LineString(lead))
            # the contour, closed exactly once (its length), no lead-out (the loop ends at its entry)
            # chords are shorter than their arcs (≈ sagitta / 3R relative on the r = kerf/2 fillets), so
            # "once" is 1 within 1 %, far from the 2 of a loop cut twice
            assert abs(_length(loop) / target0.length - 1) < 1e-2
            covered = shapely.distance(shapely.points(np.asarray(target0.coords)), shapely.LineString(loop))
            worst = max(worst, float(d[entry:].max()), float(covered.max()))
            measured["lead_in_clearance"] = float(lead_clear)
            measured["lead_in_length"] = _length(lead)
        else:
            d = shapely.distance(shapely.points(p), target0)
            covered = shapely.distance(shapely.points(np.asarray(target0.coords)), shapely.LineString(p))
            # once (not twice), within the rounding of the numbers (2.5 nm steps in inch on 4n+1 moves)
            assert abs(_length(p) / target0.length - 1) < 1e-4, "the centreline run once"
            c = np.asarray(target0.coords)
            assert min(np.hypot(*(p[0] - c[0])), np.hypot(*(p[0] - c[-1]))) <= quantum, "pierce at a round end"
            worst = max(worst, float(d.max()), float(covered.max()))
    measured["path_deviation_max"] = worst
    assert worst <= PATH_TOL, worst

    # the time estimate against the replay (path / feeds + dwells), and the surface speed held
    assert summary["total_seconds"] == pytest.approx(rep.seconds, rel=TIME_REL)
    assert summary["laser_on_seconds"] == pytest.approx(rep.laser_on_seconds, rel=TIME_REL)
    measured["time_rel_error"] = abs(summary["total_seconds"] / rep.seconds - 1)
    measured["laser_on_rel_error"] = abs(summary["laser_on_seconds"] / rep.laser_on_seconds - 1)
    assert summary["pierces"] == s.N + 1
    feed_moves = [mv for mv in rep.moves if mv[0] == "G1"]
    assert all(mv[3] for mv in feed_moves), "a feed move with the beam off"
    a = _unwrap([mv[1] for mv in feed_moves], prof, tube.od, rep.units_mm)
    b = _unwrap([mv[2] for mv in feed_moves], prof, tube.od, rep.units_mm)
    ell = np.hypot(*(b - a).T)
    t = np.array([mv[4] for mv in feed_moves])
    feed = np.where(np.array([mv[5] for mv in feed_moves]) == 0, prof["feeds"]["engrave"], prof["feeds"]["cut"])
    speed_err = np.abs(ell / t * 60 / feed - 1)
    measured["surface_speed_rel_error_max"] = float(speed_err.max())
    assert speed_err.max() < 1e-5                                        # the surface speed held
    on_len = float(ell.sum())
    assert summary["cut_length"] == pytest.approx(on_len, rel=1e-9)
    return measured


# ------------------------------------------------------------------ the paper's tubes


@pytest.fixture(scope="module")
def paper_jobs(tmp_path_factory, paper_robot):
    out = {}
    for key, machine, mode in (("default-outline", None, "outline"), ("default-centreline", None, "centreline"),
                               ("second-outline", SECOND, "outline")):
        d = tmp_path_factory.mktemp(key)
        files, data = write_job(paper_robot, d, machine=machine, mode=mode)
        out[key] = (d, files, data, _profile(SECOND if machine else DEFAULT), mode)
    return out


@pytest.mark.parametrize("key", ["default-outline", "default-centreline", "second-outline"])
def test_replay_of_every_paper_tube(paper_robot, paper_jobs, key):
    d, files, data, prof, mode = paper_jobs[key]
    assert [f.name for f in files] == [f"{seg.name}-{w}.nc" for seg, w, _t in paper_robot.tubes()] + ["job.json"]
    on_disk = json.loads((d / "job.json").read_text())
    assert on_disk["machine"]["name"] == prof["name"]
    for t in on_disk["tubes"]:
        assert {"name", "file", "mode", "kerf", "pierces", "cut_length", "laser_on_seconds", "total_seconds",
                "order"} <= set(t)
        seg = paper_robot.segment(t["segment"])
        kerf = t["kerf"]
        if mode == "outline":
            assert kerf == prof["laser"]["kerf"]
        else:
            assert kerf == seg.tube(t["tube"]).slits.d_s
        text = (d / t["file"]).read_text("ascii")
        assert max(len(line) for line in text.splitlines()) <= 256          # LinuxCNC's line limit
        m = check_tube(text, t, seg, t["tube"], prof, mode, kerf)
        assert t["order"] == ["fiducial"] + [f"slit {k}" for k in range(seg.tube(t["tube"]).slits.N)] + ["parting"]
        if mode == "outline":
            # the lead-in measured on the replay: as long as the profile asks, clear of kept material
            assert m["lead_in_length"] == pytest.approx(prof["lead_in"]["length"], rel=1e-3)
            assert m["lead_in_clearance"] >= kerf / 2 - PATH_TOL


def test_header_states_every_rule(paper_jobs):
    d, _files, data, _prof, _mode = paper_jobs["default-outline"]
    text = (d / "proximal-outer.nc").read_text("ascii")
    header = "\n".join(line for line in text.splitlines() if line.startswith(";"))
    for phrase in ("offset by kerf/2 = 0.01 mm into the removed", "pierce on the slit centreline",
                   "never touches kept material", "sagitta <= 0.0001 mm", "before the wrap",
                   "fiducial engraved first", "base end to the tip", "parting cut last",
                   "beam off for every rapid", "X 0..51.01 mm", "G94 with F set per move", "OPERATOR SETS"):
        assert phrase in " ".join(header.replace("\n;", " ").split()), phrase
    tube = data["tubes"][0]
    assert len(tube["rules"]) == 8 and any("parting" in r for r in tube["rules"])


def test_second_profile_words(paper_jobs):
    d, _files, _data, _prof, _mode = paper_jobs["second-outline"]
    lines = [line for line in (d / "distal-inner.nc").read_text("ascii").splitlines() if not line.startswith(";")]
    codes = {w for line in lines for w in line.split() if w[0] in "GM"}
    axes = {w[0] for line in lines for w in line.split() if w[0] in "XYZABCUVW"}
    assert {"G20", "G93", "M62", "M63", "M64", "M65", "M67", "M68", "M2"} <= codes
    assert not {"G21", "G94", "M3", "M5", "M30"} & codes
    assert axes == {"Z", "C"}
    assert all(" F" in line for line in lines if line.startswith("G1"))   # G93: every feed move its own F


def test_paper_times_are_reported(paper_jobs, paper_robot):
    _d, _files, data, _prof, _mode = paper_jobs["default-outline"]
    rows = job_rows(data)
    assert [r["name"] for r in rows] == [f"{seg.name}-{w}" for seg, w, _t in paper_robot.tubes()]
    for r, t in zip(rows, data["tubes"]):
        assert r["total_seconds"] == t["total_seconds"] > r["laser_on_seconds"] > 0
        assert r["cost"] == pytest.approx(t["total_seconds"] / 3600 * 120.0)
        assert "base to tip" in r["order"]


# -------------------------------------------------------------- random valid designs


def _robot(paper_robot, Ro, beta, d_s, theta_s, n, N, pitch):
    """A one-segment robot with random outer slits and an always-cuttable inner tube (cf. test_fabrication)."""
    seg = paper_robot.segments[0]
    d_h = 0.25
    a = d_h / math.tan(theta_s)
    l_s = ((2 * math.pi - beta) * Ro / n + 2 * a) / 2
    L = N * pitch
    outer = dataclasses.replace(seg.outer, od=2 * Ro, id=2 * (Ro - 0.1), base_length=2.0, tip_length=0.5,
                                slits=dataclasses.replace(seg.outer.slits, beta=beta, l_s=l_s, d_g=L / N - d_s, N=N,
                                                          n=n, d_s=d_s, d_h=d_h, theta_s=theta_s,
                                                          table1_waivers=("l_s", "d_g", "theta_s", "d_h", "d_s")))
    inner = dataclasses.replace(seg.inner, od=2 * (Ro - 0.1) - 0.1, id=2 * (Ro - 0.1) - 0.3, base_length=2.0,
                                tip_length=0.5)
    inner = dataclasses.replace(inner, slits=dataclasses.replace(
        inner.slits, n=1, l_s=((2 * math.pi - inner.slits.beta) * inner.od / 2 + 2 * inner.slits.flank_run) / 2,
        N=N, d_g=L / N - inner.slits.d_s, table1_waivers=("l_s", "d_g")))
    seg = dataclasses.replace(seg, length=L, outer=outer, inner=inner, stroke=(-min(2.5, L / 2), min(2.5, L / 2)))
    return Robot(name="prop", segments=(seg,))


designs = st.fixed_dictionaries({
    "Ro": st.floats(0.6, 1.0), "beta": st.floats(0.3, 1.5), "d_s": st.floats(0.03, 0.06),
    "theta_s": st.floats(math.radians(30), math.radians(60)), "n": st.sampled_from([1, 3, 5]),
    "N": st.integers(2, 5), "pitch": st.floats(0.4, 0.6),
    "machine": st.sampled_from(["default", "second"]), "mode": st.sampled_from(["outline", "centreline"]),
})


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(p=designs)
def test_property_random_designs_replay(paper_robot, tmp_path_factory, p):
    try:
        robot = _robot(paper_robot, p["Ro"], p["beta"], p["d_s"], p["theta_s"], p["n"], p["N"], p["pitch"])
        path = SECOND if p["machine"] == "second" else DEFAULT
        files, data = write_job(robot, tmp_path_factory.mktemp("prop"), machine=path, mode=p["mode"])
    except (DesignError, PatternError):
        assume(False)
    prof = _profile(path)
    seg = robot.segments[0]
    for t in data["tubes"]:
        text = Path(files[0].parent / t["file"]).read_text("ascii")
        check_tube(text, t, seg, t["tube"], prof, p["mode"], t["kerf"])


# ------------------------------------------------------------------ profiles and CLI


def test_default_profile_is_the_dataclass_default():
    loaded = load_machine()
    assert dataclasses.replace(loaded, source="") == dataclasses.replace(Machine(), source="")


@pytest.mark.parametrize("edit, must", [
    (("[feeds]\nmode = \"G94\"", "[feeds]\nmode = \"G95\""), "feeds.mode = 'G95'"),
    (("cut = 180.0", "cut = -1.0"), "feeds.cut = -1.0: must be positive"),
    (("axial = \"X\"", "axial = \"B\""), "axes.axial = 'B': must be a linear axis letter"),
    (("rotary = \"A\"", "rotary = \"Y\""), "axes.rotary = 'Y'"),
    (("rotary_sign = 1 ", "rotary_sign = 2 "), "axes.rotary_sign = 2"),
    (("kerf = 0.020", "kerf = \"thin\""), "laser.kerf = 'thin'"),
    (("[cost]", "[cost]\ncolour = 1"), "unknown key 'colour' in [cost]"),
    (("on = \"M3 S{power}\"", "on = \"M3 S{power} (on)\""), "laser.on = 'M3 S{power} (on)'"),
    (("pierce_on = \"M3 S{power}\"", "pierce_on = \"M62 P0\""), "synchronised output"),
    (("final_off = \"M5\"", "final_off = \"M63 P0\""), "would never switch"),
    (("decimals = 6", "decimals = 3"), "path.decimals = 3"),
    (("name = \"linuxcnc-fibre\"", "name = \"a b\""), "name = 'a b'"),
    (("[axes]", "[axes"), "not valid TOML"),
])
def test_bad_profiles_are_one_line_input_errors(edit, must):
    text = DEFAULT.read_text("utf-8")
    assert edit[0] in text
    with pytest.raises(MachineError) as exc:
        loads_machine(text.replace(edit[0], edit[1], 1), source="p.toml")
    assert isinstance(exc.value, InputError) and must in str(exc.value) and "\n" not in str(exc.value)


def test_cli_job_writes_programs_and_exit_2_on_bad_input(tmp_path, capsys):
    out = tmp_path / "job"
    assert cli.main(["job", "-o", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [Path(f).name for f in data["files"]][-1] == "job.json" and len(data["tubes"]) == 4
    bad = tmp_path / "bad.toml"
    bad.write_text(DEFAULT.read_text().replace("cut = 180.0", "cut = 0"))
    for argv, must in ((["--machine", str(bad)], "feeds.cut = 0"), (["--machine", str(tmp_path / "none.toml")],
                                                                   "not found"),
                       (["--kerf", "0.05"], "not wider than the kerf"), (["--kerf", "nan"], "--kerf"),
                       (["--mode", "centreline", "--kerf", "0.02"], "centreline mode needs kerf = d_s")):
        assert cli.main(["job", "-o", str(tmp_path / "x")] + argv) == 2
        err = capsys.readouterr().err.strip()
        assert must in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "x").exists()


def test_program_text_in_memory_matches_plan(paper_robot):
    seg = paper_robot.segments[1]
    job = plan_tube(seg, "outer", load_machine(SECOND))
    text = program_text(job, paper_robot.name)
    rep = replay(text, _profile(SECOND))
    assert rep.seconds == pytest.approx(job.seconds["total"], rel=1e-6)
    assert rep.dwell == pytest.approx(job.seconds["dwell"], rel=1e-12)
    assert rep.units_mm == 25.4


def test_cutlist_carries_the_job_time_and_cost(tmp_path, paper_robot, paper_jobs):
    from catr_fab.pipeline.cut_files import write_cut

    _files, data, _plan = write_cut(paper_robot, tmp_path / "cut", formats=("dxf",))
    _d, _f, job, _prof, _mode = paper_jobs["default-outline"]
    for entry, t in zip(data["tubes"], job["tubes"]):
        assert entry["job"]["machine"] == "linuxcnc-fibre"
        for key in ("pierces", "cut_length", "laser_on_seconds", "total_seconds", "cost"):
            assert entry["job"][key] == t[key]
