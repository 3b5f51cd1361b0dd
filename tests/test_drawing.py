"""The shop drawing of each tube (docs/drawing.md), read back by poppler, not by us.

* ``pdfinfo``: one page, ISO A3 landscape;
* ``pdftotext``: the stock (OD, wall, cut length), the slit count and every slit dimension the
  issue names (``d_s``, ``l_s``, ``θ_s`` and ``β`` in degrees), each equal to the design to the
  printed precision; the revision is the design's content hash;
* the same design gives the same bytes, and no creation date is written;
* bad input exits 2 and writes nothing; the build writes one PDF per tube.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess

import pytest

from catr_fab.cli import main
from catr_fab.pipeline.drawing_files import revision

PDFTOTEXT = shutil.which("pdftotext")
PDFINFO = shutil.which("pdfinfo")
needs_poppler = pytest.mark.skipif(PDFTOTEXT is None or PDFINFO is None,
                                   reason="poppler-utils not installed (apt-get install poppler-utils; .ci/run does)")

#: ISO A3 landscape in PostScript points (420 × 297 mm).
A3_POINTS = (420 / 25.4 * 72, 297 / 25.4 * 72)


@pytest.fixture(scope="module")
def drawings(tmp_path_factory):
    out = tmp_path_factory.mktemp("drawings")
    assert main(["drawing", "-o", str(out), "--quantity", "3"]) == 0
    return out


def _text(pdf) -> str:
    return subprocess.run([PDFTOTEXT, str(pdf), "-"], check=True, capture_output=True, text=True).stdout


def _number(text: str, label: str) -> tuple[float, int]:
    """The number printed after ``label`` and its number of decimals."""
    m = re.search(r"(?:^|[\s(])" + re.escape(label) + r"\s*(-?\d+(?:\.(\d+))?)", text, re.M)
    assert m, f"{label!r} not in the drawing's text"
    return float(m.group(1)), len(m.group(2) or "")


def _printed_equal(text: str, label: str, value: float) -> None:
    got, decimals = _number(text, label)
    assert abs(got - value) <= 0.5 * 10.0 ** -decimals + 1e-12, (label, got, value)


@needs_poppler
def test_one_a3_landscape_page_per_tube(drawings, paper_robot):
    for seg, which, _ in paper_robot.tubes():
        info = subprocess.run([PDFINFO, str(drawings / f"{seg.name}-{which}.pdf")], check=True,
                              capture_output=True, text=True).stdout
        fields = dict(line.split(":", 1) for line in info.splitlines() if ":" in line)
        assert int(fields["Pages"]) == 1
        w, h = map(float, re.match(r"\s*([\d.]+) x ([\d.]+) pts", fields["Page size"]).groups())
        assert w == pytest.approx(A3_POINTS[0], abs=0.05) and h == pytest.approx(A3_POINTS[1], abs=0.05)
        assert "CreationDate" not in fields and fields["Producer"].strip() == "catr_fab"


@needs_poppler
def test_every_dimension_is_the_designs(drawings, paper_robot):
    for seg, which, tube in paper_robot.tubes():
        text = _text(drawings / f"{seg.name}-{which}.pdf")
        s = tube.slits
        _printed_equal(text, "OD", tube.od)
        _printed_equal(text, "ID", tube.id)
        _printed_equal(text, "wall", (tube.od - tube.id) / 2)
        _printed_equal(text, "cut length", tube.base_length + seg.length + tube.tip_length)
        _printed_equal(text, "pattern start", tube.base_length)
        assert _number(text, "N =")[0] == s.N and f"{s.N} SLITS" in text
        _printed_equal(text, "pitch", s.d_s + s.d_g)
        _printed_equal(text, "d_s =", s.d_s)
        _printed_equal(text, "l_s =", s.l_s)
        _printed_equal(text, "d_h =", s.d_h)
        _printed_equal(text, "θ_s =", math.degrees(s.theta_s))
        _printed_equal(text, "β =", math.degrees(s.beta))
        _printed_equal(text, "R", s.d_s / 2)
        # the radians as the design file has them
        assert f"({s.theta_s!r} rad)" in text and f"({s.beta!r} rad)" in text
        # the title block
        assert f"{seg.name}-{which}" in text and paper_robot.name in text and revision(paper_robot) in text
        assert tube.material.name in text and "THIRD-ANGLE PROJECTION" in text
        assert re.search(r"QUANTITY\s+3", text)
        # the general tolerances of the default tolerance file (docs/sweep.md §1)
        assert "OD: ±0.005 mm (3σ)" in text and "kerf (slit width d_s): ±0.005 mm (uniform)" in text
        for note in ("normal to the tube surface", "Kerf compensation", "Deburr", "Weld zone", "Fiducial"):
            assert note in text


def test_the_same_design_gives_the_same_bytes_and_another_another_revision(drawings, tmp_path, single_robot,
                                                                           paper_robot, monkeypatch):
    again = tmp_path / "again"
    monkeypatch.setenv("CATR_FAB_CACHE", str(tmp_path / "empty-cache"))   # drawn afresh, not read back
    assert main(["drawing", "-o", str(again), "--quantity", "3"]) == 0
    assert any((tmp_path / "empty-cache" / "figures").rglob("*"))
    for pdf in drawings.glob("*.pdf"):
        data = pdf.read_bytes()
        assert data == (again / pdf.name).read_bytes()
        assert b"CreationDate" not in data and data.startswith(b"%PDF-")
    assert revision(single_robot) != revision(paper_robot)
    assert re.fullmatch(r"[0-9a-f]{12}", revision(paper_robot))


@pytest.mark.parametrize("args, needle", [
    (["--quantity", "0"], "--quantity = 0: must be a whole number of parts, at least 1"),
    (["--tolerances", "/nonexistent/tol.toml"], "tol.toml"),
    (["--kerf", "-1"], "kerf = -1.0 mm: must be a non-negative finite width"),
    (["--kerf", "nan"], "kerf = nan mm: must be a non-negative finite width"),
    (["--mode", "centreline", "--kerf", "0.3"], "centreline mode needs kerf = d_s"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, args, needle):
    out = tmp_path / "out"
    assert main(["drawing", "-o", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert not out.exists() or not any(out.iterdir())


def test_the_build_writes_one_drawing_per_tube(paper_build, paper_robot):
    out, _ = paper_build
    names = {f"{seg.name}-{which}.pdf" for seg, which, _ in paper_robot.tubes()}
    assert names <= {p.name for p in out.glob("*.pdf")}
    for name in names:
        assert (out / name).read_bytes().startswith(b"%PDF-")
