"""The package to send to the shop: ``shop/`` and ``shop-<design>.zip`` (docs/drawing.md §4).

A build writes some forty files; a shop needs, per tube, the laser file, the drawing, the program
and (when built) the STEP solid, and one sheet saying what to quote.  :func:`write_shop` copies
those files of a finished build into ``shop/``, writes the request for quotation ``rfq.csv`` and
``rfq.md`` (one row per tube: material, stock, length, quantity, the laser path, pierces,
machine time and cost from ``job.json``, the general tolerances, the files), and zips the folder
deterministically: entries sorted, every date 1980-01-01, one file mode, one compression level,
so the same build gives the same zip bytes.
"""

from __future__ import annotations

import csv
import io
import math
import zipfile
from pathlib import Path

from catr_fab.design.model import Robot
from catr_fab.io.atomic import write_bytes

__all__ = ["SHOP_DIR", "TUBE_FILES", "RFQ_COLUMNS", "rfq_rows", "rfq_csv", "rfq_md", "zip_bytes", "write_shop",
           "stage_shop"]

SHOP_DIR = "shop"
#: The files of each tube the package carries, in this order (``.step`` only when it was built).
TUBE_FILES = (".dxf", ".pdf", ".nc", ".step")
#: Columns of ``rfq.csv`` (mm, s, the job's currency).
RFQ_COLUMNS = ("part", "design", "revision", "material", "temper", "stock_od_mm", "stock_wall_mm",
               "stock_id_mm", "cut_length_mm", "quantity", "laser_path_mm", "pierces", "machine_seconds_each",
               "cost_each", "currency", "tol_od_mm", "tol_wall_mm", "tol_kerf_mm", "tol_beta_deg", "tol_d_h_mm",
               "files")
#: A fixed zip entry date (the earliest the format holds) and file mode.
ZIP_DATE = (1980, 1, 1, 0, 0, 0)
ZIP_MODE = 0o644


def rfq_rows(robot: Robot, job: dict, files: dict[str, list[str]], tolerance=None, quantity: int = 1) -> list[dict]:
    """One row per tube (:data:`RFQ_COLUMNS`); ``job`` the content of ``job.json``, ``files`` the
    package's file names per tube."""
    from catr_fab.io.sweep_toml import load_tolerances
    from catr_fab.pipeline.drawing_files import revision

    spec = load_tolerances(None) if tolerance is None else tolerance
    rev = revision(robot)
    jobs = {t["name"]: t for t in job["tubes"]}
    rows = []
    for seg, which, tube in robot.tubes():
        name = f"{seg.name}-{which}"
        j = jobs[name]
        key = f"{seg.name}.{which}"
        tol = {p: spec.tol(key, p).width if spec.tol(key, p).varies else 0.0
               for p in ("od", "wall", "kerf", "beta", "d_h")}
        rows.append({
            "part": name, "design": robot.name, "revision": rev, "material": tube.material.name,
            "temper": tube.material.description, "stock_od_mm": tube.od, "stock_wall_mm": (tube.od - tube.id) / 2.0,
            "stock_id_mm": tube.id, "cut_length_mm": j["total_length"], "quantity": int(quantity),
            "laser_path_mm": j["cut_length"], "pierces": j["pierces"], "machine_seconds_each": j["total_seconds"],
            "cost_each": j.get("cost"), "currency": j.get("currency") or "",
            "tol_od_mm": tol["od"], "tol_wall_mm": tol["wall"], "tol_kerf_mm": tol["kerf"],
            "tol_beta_deg": math.degrees(tol["beta"]), "tol_d_h_mm": tol["d_h"], "files": " ".join(files[name]),
        })
    return rows


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.12g}"
    return str(value)


def rfq_csv(rows: list[dict]) -> str:
    """``rfq.csv``: a header of :data:`RFQ_COLUMNS`, one row per tube, ``\\n`` line ends."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(RFQ_COLUMNS)
    for r in rows:
        w.writerow([_cell(r[c]) for c in RFQ_COLUMNS])
    return buf.getvalue()


def rfq_md(rows: list[dict], job: dict) -> str:
    """``rfq.md``: the same rows for a person, with what to send back and how the times were made."""
    from catr_fab.report.shop_drawing import mm

    cur = rows[0]["currency"] if rows else ""
    lines = [f"# Request for quotation: {rows[0]['design']} (revision {rows[0]['revision']})" if rows else "# Request",
             "",
             "Laser-cut tubes, one row per part. Lengths in mm; machine time and cost per part as estimated "
             "by catr_fab's time model for the machine profile below (an estimate for the quote, not a "
             "price). Please quote per part and for the quantity.",
             "",
             "| part | material | stock OD × wall | cut length | qty | laser path | pierces | machine time | est. cost "
             "| files |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cost = "" if r["cost_each"] is None else f"{r['cost_each']:.2f} {cur}"
        lines.append(f"| {r['part']} | {r['material']} | {mm(r['stock_od_mm'])} × {mm(r['stock_wall_mm'])} "
                     f"| {mm(r['cut_length_mm'])} | {r['quantity']} | {r['laser_path_mm']:.0f} | {r['pierces']} "
                     f"| {r['machine_seconds_each'] / 60:.1f} min | {cost} | {r['files']} |")
    lines += ["", "## Materials", ""]
    for name, temper in sorted({(r["material"], r["temper"]) for r in rows}):
        lines.append(f"- **{name}**: {temper}")
    lines += ["", "## General tolerances", ""]
    for r in rows:
        lines.append(f"- {r['part']}: OD ±{mm(r['tol_od_mm'])} mm, wall ±{mm(r['tol_wall_mm'])} mm, slit width "
                     f"(kerf) ±{mm(r['tol_kerf_mm'])} mm, spine angle ±{r['tol_beta_deg']:.2f}°, "
                     f"dovetail rise ±{mm(r['tol_d_h_mm'])} mm")
    m = job.get("machine", {})
    lines += ["", "## Machine and time model", "",
              f"- machine profile: {m.get('name', '')}", f"- {job.get('time_model', '')}", "",
              "Each part's `.pdf` is its drawing (material, stock, tolerances, notes); the `.dxf` the unrolled "
              "cut contour (layer CUT; ANNOTATION is notes, not to be cut); the `.nc` a rotary-laser program "
              "for the profile above; the `.step`, when present, the exact solid.", ""]
    return "\n".join(lines)


def zip_bytes(entries: dict[str, bytes]) -> bytes:
    """A deterministic zip of ``entries`` (archive name → bytes): sorted, fixed dates and modes."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=6) as zf:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o100000 | ZIP_MODE) << 16
            info.create_system = 3          # Unix, whatever makes it
            zf.writestr(info, entries[name], compress_type=zipfile.ZIP_DEFLATED, compresslevel=6)
    return buf.getvalue()


def write_shop(robot: Robot, build_dir: str | Path, job: dict, tolerance=None, quantity: int = 1,
               durable: bool = True) -> list[Path]:
    """``shop/`` and ``shop-<design>.zip`` from the files of a build in ``build_dir`` (module docstring)."""
    root = Path(build_dir)
    shop = root / SHOP_DIR
    entries: dict[str, bytes] = {}
    files: dict[str, list[str]] = {}
    for seg, which, _ in robot.tubes():
        name = f"{seg.name}-{which}"
        files[name] = [name + ext for ext in TUBE_FILES if (root / (name + ext)).exists()]
        for f in files[name]:
            entries[f] = (root / f).read_bytes()
    rows = rfq_rows(robot, job, files, tolerance, quantity)
    entries["rfq.csv"] = rfq_csv(rows).encode("utf-8")
    entries["rfq.md"] = rfq_md(rows, job).encode("utf-8")
    written = [write_bytes(shop / n, data, durable) for n, data in sorted(entries.items())]
    zip_name = f"shop-{robot.name}.zip"
    archive = {f"shop-{robot.name}/{n}": data for n, data in entries.items()}
    written.append(write_bytes(root / zip_name, zip_bytes(archive), durable))
    return written


def stage_shop(ctx) -> list[Path]:
    """The build's ``shop`` stage (final: it packs the files other stages wrote).  Nothing when
    the ``job`` stage did not run (a build of fewer stages)."""
    if ctx.results.get("job") is None:
        return []
    return write_shop(ctx.robot, ctx.out, ctx.results["job"], durable=False)
