"""The shop package of a build (docs/drawing.md §4): ``shop/`` and ``shop-<design>.zip``.

* per tube the DXF, the PDF drawing and the program (and the STEP solid when built), byte for
  byte the build's files, and ``rfq.csv`` / ``rfq.md`` with one row per tube whose numbers are
  the design's and ``job.json``'s;
* the zip holds exactly the folder, sorted, with fixed dates, and is the same bytes for the same
  entries in any order.
"""

from __future__ import annotations

import csv
import io
import json
import math
import shutil
import subprocess
import zipfile

import pytest

from catr_fab.pipeline.drawing_files import revision
from catr_fab.pipeline.shop_files import RFQ_COLUMNS, ZIP_DATE, zip_bytes


def test_the_zip_is_the_same_bytes_for_the_same_entries_in_any_order():
    a = zip_bytes({"b.txt": b"two", "a.txt": b"one" * 100})
    b = zip_bytes({"a.txt": b"one" * 100, "b.txt": b"two"})
    assert a == b
    with zipfile.ZipFile(io.BytesIO(a)) as zf:
        assert zf.namelist() == ["a.txt", "b.txt"] and zf.testzip() is None
        assert all(i.date_time == ZIP_DATE and (i.external_attr >> 16) & 0o777 == 0o644 for i in zf.infolist())
        assert zf.read("a.txt") == b"one" * 100


def test_the_build_writes_the_shop_package(paper_build, paper_robot):
    out, _ = paper_build
    shop = out / "shop"
    tubes = [f"{seg.name}-{which}" for seg, which, _ in paper_robot.tubes()]
    expected = sorted([f"{t}{ext}" for t in tubes for ext in (".dxf", ".pdf", ".nc")] + ["rfq.csv", "rfq.md"])
    assert sorted(p.name for p in shop.iterdir()) == expected
    for name in expected:
        if not name.startswith("rfq"):
            assert (shop / name).read_bytes() == (out / name).read_bytes()
    with zipfile.ZipFile(out / f"shop-{paper_robot.name}.zip") as zf:
        assert zf.testzip() is None
        assert zf.namelist() == [f"shop-{paper_robot.name}/{n}" for n in expected]
        for n in expected:
            assert zf.read(f"shop-{paper_robot.name}/{n}") == (shop / n).read_bytes()
    # an independent reader: Info-ZIP's unzip tests every entry's CRC
    if shutil.which("unzip"):
        res = subprocess.run(["unzip", "-tq", str(out / f"shop-{paper_robot.name}.zip")], capture_output=True, text=True)
        assert res.returncode == 0, res.stdout + res.stderr
    # the manifest lists the package like every other file
    listed = {f["path"] for f in json.loads((out / "manifest.json").read_text())["files"]}
    assert {f"shop/{n}" for n in expected} | {f"shop-{paper_robot.name}.zip"} <= listed


def test_the_rfq_rows_are_the_designs_and_the_jobs(paper_build, paper_robot):
    out, _ = paper_build
    job = {t["name"]: t for t in json.loads((out / "job.json").read_text())["tubes"]}
    rows = list(csv.DictReader(io.StringIO((out / "shop" / "rfq.csv").read_text("utf-8"))))
    assert tuple(rows[0]) == RFQ_COLUMNS
    assert [r["part"] for r in rows] == [f"{s.name}-{w}" for s, w, _ in paper_robot.tubes()]
    for r, (seg, which, tube) in zip(rows, paper_robot.tubes()):
        j = job[r["part"]]
        assert r["design"] == paper_robot.name and r["revision"] == revision(paper_robot)
        assert r["material"] == tube.material.name and r["temper"] == tube.material.description
        assert float(r["stock_od_mm"]) == pytest.approx(tube.od, rel=1e-6)
        assert float(r["stock_wall_mm"]) == pytest.approx((tube.od - tube.id) / 2, rel=1e-6)
        assert float(r["cut_length_mm"]) == pytest.approx(tube.base_length + seg.length + tube.tip_length, rel=1e-6)
        assert int(r["quantity"]) == 1 and int(r["pierces"]) == j["pierces"]
        assert float(r["laser_path_mm"]) == pytest.approx(j["cut_length"], rel=1e-6)
        assert float(r["machine_seconds_each"]) == pytest.approx(j["total_seconds"], rel=1e-6)
        assert float(r["cost_each"]) == pytest.approx(j["cost"], rel=1e-6) and r["currency"] == j["currency"]
        assert float(r["tol_kerf_mm"]) == 0.005 and float(r["tol_beta_deg"]) == pytest.approx(math.degrees(0.01))
        assert r["files"].split() == [f"{r['part']}{ext}" for ext in (".dxf", ".pdf", ".nc")]
    md = (out / "shop" / "rfq.md").read_text("utf-8")
    assert all(f"| {r['part']} |" in md for r in rows) and revision(paper_robot) in md
