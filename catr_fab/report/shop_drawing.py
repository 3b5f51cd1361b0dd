"""A dimensioned shop drawing of one tube as PDF bytes (docs/drawing.md).

One A3 landscape sheet in millimetres, drawn with matplotlib's PDF backend on one set of axes
whose data units are millimetres of paper: the border, the whole tube unrolled with every slit
(the pattern's start, length, pitch and count dimensioned), a detail of the first two slits at a
stated scale (``d_s``, ``l_s``, ``θ_s``, ``d_h``, the end radius and the spine arc dimensioned), a
section with the spine angle ``β`` and the wall, the notes, the general tolerances and the title
block with the third-angle projection symbol.

The data comes from :func:`catr_fab.pipeline.drawing_files.drawing_data`; nothing is computed
here beyond placing it on the sheet.  Deterministic bytes: matplotlib's Type 3 fonts (their glyph
names map back to text, so ``pdftotext`` reads every number; a third of the time of TrueType
subsets), no creation date, the producer fixed; the revision on the sheet is the design's
content hash.
"""

from __future__ import annotations

import io
import math

import numpy as np

from catr_fab.report.drawing import style
from catr_fab.report.figure_cache import cached

__all__ = ["SHEET", "STANDARD_SCALES", "drawing_pdf", "mm", "deg", "fit_scale"]

#: The sheet: ISO A3 landscape, mm.
SHEET = (420.0, 297.0)
MARGIN = 10.0
#: Scales a view may take (enlargements, ISO 5455), largest first.
STANDARD_SCALES = (100, 50, 40, 20, 10, 5, 2, 1)
INK = "#000000"
THIN, THICK = 0.25, 0.5     # line widths, points


def mm(value: float) -> str:
    """A length as the drawing prints it: four decimals at most, trailing zeros dropped."""
    text = f"{value:.4f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def deg(radians: float) -> str:
    """An angle in degrees to two decimals (the drawing's angular precision)."""
    return f"{math.degrees(radians):.2f}°"


def fit_scale(width: float, height: float, box_w: float, box_h: float) -> int:
    """The largest standard enlargement at which ``width × height`` mm fits a ``box_w × box_h`` box."""
    for s in STANDARD_SCALES:
        if width * s <= box_w and height * s <= box_h:
            return s
    return STANDARD_SCALES[-1]


def _text(ax, x, y, s, size=2.5, **kw):
    """Text ``size`` mm high at sheet position ``(x, y)`` mm."""
    ax.text(x, y, s, fontsize=size * 72.0 / 25.4, color=INK, **kw)


def _dim(ax, p0, p1, label, offset, size=2.5, text_side=1.0):
    """A linear dimension between sheet points ``p0`` and ``p1``: extension lines ``offset`` (mm,
    perpendicular), a dimension line with arrows, and ``label`` beside its middle."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    n = np.array([-d[1], d[0]]) / (np.hypot(*d) or 1.0)
    q0, q1 = p0 + offset * n, p1 + offset * n
    for p, q in ((p0, q0), (p1, q1)):
        ax.plot(*np.column_stack([p + 0.5 * np.sign(offset) * n, q + 1.0 * np.sign(offset) * n]), color=INK, lw=THIN)
    ax.annotate("", q1, q0, arrowprops={"arrowstyle": "<|-|>", "lw": THIN, "color": INK,
                                        "shrinkA": 0, "shrinkB": 0, "mutation_scale": 5})
    mid = 0.5 * (q0 + q1) + text_side * (0.4 * size + 1.0) * np.sign(offset or 1.0) * n
    angle = math.degrees(math.atan2(d[1], d[0]))
    if angle > 90 or angle < -90:
        angle -= 180 * np.sign(angle)
    _text(ax, mid[0], mid[1], label, size, ha="center", va="center", rotation=angle, rotation_mode="anchor")


def _leader(ax, at, to, label, size=2.5):
    """A leader from sheet point ``at`` to the label at ``to``."""
    ax.annotate(label, at, to, fontsize=size * 72.0 / 25.4, color=INK, ha="left", va="center",
                arrowprops={"arrowstyle": "-|>", "lw": THIN, "color": INK, "mutation_scale": 5,
                            "shrinkA": 0, "shrinkB": 0})


def _frame(ax, x, y, w, h, lw=THIN):
    ax.add_patch(_rect(x, y, w, h, lw))


def _rect(x, y, w, h, lw=THIN):
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), w, h, fill=False, lw=lw, ec=INK)


def _pattern_view(ax, d: dict, box) -> int:
    """The whole tube unrolled (axial ``X`` to the right, arc length ``u`` up) with every slit."""
    x0, y0, bw, bh = box
    p, st = d["pattern"], d["stock"]
    total, circ = st["length"], p["circumference"]
    s = fit_scale(total, circ, bw, bh - 30.0)
    ox, oy = x0 + (bw - total * s) / 2.0, y0 + 16.0
    _frame(ax, ox, oy, total * s, circ * s, THICK)
    # the spine centre line runs along u = 0 (the bottom and top edges are the same spine)
    region = p["region"]
    v_of = lambda v: ox + (p["start"] + v) * s      # noqa: E731  axial mm → sheet
    u_of = lambda u: oy + u * s                      # noqa: E731
    from matplotlib.collections import PolyCollection

    polys = [np.column_stack([v_of(region[:, 1] + k * p["pitch"]), u_of(region[:, 0])]) for k in range(p["N"])]
    ax.add_collection(PolyCollection(polys, facecolors="#9e9e9e", edgecolors=INK, linewidths=0.1))
    # dimensions: the pattern's start, its length, the whole length, the circumference, one pitch
    top = oy + circ * s
    _dim(ax, (ox, top), (v_of(0.0), top), f"pattern start {mm(p['start'])}", 5.0)
    _dim(ax, (v_of(0.0), top), (v_of(p["length"]), top), f"pattern {mm(p['length'])} = {p['N']} × pitch", 5.0)
    _dim(ax, (ox, oy), (ox + total * s, oy), f"cut length {mm(total)}", -8.0)
    _dim(ax, (ox + total * s, oy), (ox + total * s, top), f"π·OD {mm(circ)}", -6.0)
    k = p["N"] // 2
    _dim(ax, (v_of(k * p["pitch"]), oy), (v_of((k + 1) * p["pitch"]), oy), f"pitch {mm(p['pitch'])}", -3.0, 2.0)
    _text(ax, x0, y0 + bh - 4.0, f"UNROLLED PATTERN  {p['N']} SLITS  scale {s}:1  (X axial from the base end, "
          "up: arc length from the spine centre)", 3.0, va="top")
    _text(ax, v_of(p["length"] + p["tip"]) + 1.0, top - 2.0, f"N = {p['N']}", 2.5, va="top")
    return s


def _detail_view(ax, d: dict, box) -> int:
    """Slits 0 and 1 near the spine edge, enlarged, with the slit's dimensions."""
    x0, y0, bw, bh = box
    sl, p = d["slit"], d["pattern"]
    u_hi = sl["u0"] + sl["end"] + 1.6 * sl["period"]
    v0 = 0.5 * p["pitch"]                            # slit 0's axial centre (docs/model.md §4)
    half = 0.5 * (sl["d_h"] + sl["d_s"])
    v_lo, v_hi = v0 - half, v0 + p["pitch"] + half
    s = fit_scale(u_hi, v_hi - v_lo, bw - 20.0, bh - 40.0)
    ox, oy = x0 + 10.0, y0 + 22.0
    X = lambda u: ox + u * s                         # noqa: E731  arc length → sheet (to the right)
    Y = lambda v: oy + (v - v_lo) * s                # noqa: E731  axial → sheet (up)
    from matplotlib.patches import Polygon as Poly

    for xy in sl["regions"]:
        keep = xy[:, 0] <= u_hi
        pts = np.column_stack([X(np.minimum(xy[:, 0], u_hi)), Y(xy[:, 1])])
        ax.add_patch(Poly(pts if keep.any() else pts, closed=True, fc="#bdbdbd", ec=INK, lw=THIN))
    ax.add_patch(_rect(X(u_hi) + 0.3, Y(v_lo) - 1.0, bw, (v_hi - v_lo) * s + 2.0, 0.0))
    from matplotlib.patches import Rectangle

    ax.add_patch(Rectangle((X(u_hi), Y(v_lo) - 2.0), x0 + bw - X(u_hi), (v_hi - v_lo) * s + 4.0,
                           fc="white", ec="none", zorder=3))     # the view ends here
    c = sl["centreline"]
    c = c[c[:, 0] <= u_hi]
    ax.plot(X(c[:, 0]), Y(c[:, 1]), color=INK, lw=THIN, ls=(0, (6, 2, 1, 2)))
    ax.plot([X(0), X(0)], [Y(v_lo) - 2, Y(v_hi) + 2], color=INK, lw=THIN, ls=(0, (6, 2, 1, 2)))
    # the plateaus of slit 0 (docs/model.md §4): bottom at v0 - d_h/2, top at v0 + d_h/2; the
    # first rising flank leaves the bottom plateau at ``foot`` and leans back over it (a dovetail)
    b, t = v0 - sl["d_h"] / 2.0, v0 + sl["d_h"] / 2.0
    base = sl["u0"] + sl["end"] - sl["l_s"] / 2.0
    top0, top1 = base + sl["l_s"] / 2.0 - sl["flank_run"], base + 1.5 * sl["l_s"] - sl["flank_run"]
    t1 = t + p["pitch"] + sl["d_s"] / 2.0            # the top edge of slit 1's top plateau
    _dim(ax, (X(top0), Y(t1)), (X(top1), Y(t1)), f"l_s = {mm(sl['l_s'])}", Y(v_hi) - Y(t1) + 5.0)
    _dim(ax, (X(0.0), Y(v_lo)), (X(sl["u0"]), Y(v_lo)), f"½ spine arc {mm(sl['spine_arc'] / 2)}", -7.0)
    _dim(ax, (X(top0), Y(b)), (X(top0), Y(t)), f"d_h = {mm(sl['d_h'])}", 4.0)
    _dim(ax, (X(u_hi) - 3.0, Y(v0)), (X(u_hi) - 3.0, Y(v0 + p["pitch"])), f"pitch {mm(p['pitch'])}", 5.0)
    plateau = np.array([X(base + sl["l_s"]), Y(b - sl["d_s"] / 2.0)])
    ax.plot([plateau[0] - 2.0, plateau[0] + 2.0], [plateau[1]] * 2, color=INK, lw=THIN)
    ax.plot([plateau[0] - 2.0, plateau[0] + 2.0], [plateau[1] + sl["d_s"] * s] * 2, color=INK, lw=THIN)
    _leader(ax, plateau, (plateau[0] + 12.0, Y(v_lo) - 14.0), f"d_s = {mm(sl['d_s'])} slit width")
    # the flank angle θ_s, between the flank and the plateau line at the foot
    from matplotlib.patches import Arc

    foot = np.array([X(base + sl["l_s"] / 2.0), Y(b)])
    rise = np.array([X(top0), Y(t)])
    r = 0.6 * float(np.hypot(*(rise - foot)))
    ang = math.degrees(math.atan2(rise[1] - foot[1], rise[0] - foot[0]))
    ax.add_patch(Arc(foot, 2 * r, 2 * r, theta1=ang, theta2=180.0, lw=THIN, ec=INK))
    mid = math.radians(0.5 * (ang + 180.0))
    _leader(ax, foot + r * np.array([math.cos(mid), math.sin(mid)]), (X(0.0) - 6.0, Y(v_lo) - 14.0),
            f"θ_s = {deg(sl['theta_s'])} ({mm(sl['theta_s'])} rad)")
    end = np.array([X(sl["u0"]), Y(v0 + p["pitch"] - sl["d_h"] / 2)])
    _leader(ax, end, (X(0.0) - 6.0, Y(v_hi) + 12.0), f"R {mm(sl['end_radius'])}: round ends and outer joins; "
            "inner corners sharp (R = kerf/2 as cut)")
    _text(ax, x0, y0 + bh - 4.0, f"DETAIL A  slits 1 and 2 at the spine edge  scale {s}:1  (right: arc length, "
          "up: axial)", 3.0, va="top")
    _text(ax, x0, y0 + 4.0, f"n = {sl['n']} periods round the cut arc; period {mm(sl['period'])}, neck "
          f"{mm(sl['neck'])}, gap d_g = {mm(sl['d_g'])}", 2.5)
    return s


def _section_view(ax, d: dict, box) -> int:
    """Section through a slit: the wall ring, the uncut spine of angle ``β`` at the bottom."""
    x0, y0, bw, bh = box
    st, sl = d["stock"], d["slit"]
    R_o, R_i = st["od"] / 2.0, st["id"] / 2.0
    s = fit_scale(2 * R_o, 2 * R_o, bw - 30.0, bh - 30.0)
    cx, cy = x0 + bw / 2.0, y0 + bh / 2.0 - 2.0
    from matplotlib.patches import Circle, Wedge

    half = math.degrees(sl["beta"]) / 2.0
    ax.add_patch(Wedge((cx, cy), R_o * s, -90 - half, -90 + half, width=(R_o - R_i) * s, fc="#757575", ec=INK,
                       lw=THIN))
    ax.add_patch(Wedge((cx, cy), R_o * s, -90 + half, 270 - half, width=(R_o - R_i) * s, fc="none", ec=INK,
                       lw=THIN, hatch="////"))
    ax.add_patch(Circle((cx, cy), R_o * s, fill=False, ec=INK, lw=THICK))
    ax.add_patch(Circle((cx, cy), R_i * s, fill=False, ec=INK, lw=THICK))
    for a in (-90 - half, -90 + half):
        ax.plot([cx, cx + 1.25 * R_o * s * math.cos(math.radians(a))],
                [cy, cy + 1.25 * R_o * s * math.sin(math.radians(a))], color=INK, lw=THIN, ls=(0, (6, 2, 1, 2)))
    _dim(ax, (cx - R_o * s, cy + R_o * s), (cx + R_o * s, cy + R_o * s), f"OD {mm(st['od'])}", 5.0)
    _dim(ax, (cx - R_i * s, cy), (cx + R_i * s, cy), f"ID {mm(st['id'])}", 0.0001)
    _leader(ax, (cx + 0.5 * (R_i + R_o) * s, cy), (cx + R_o * s + 3.0, cy + 8.0), f"wall {mm(st['wall'])}")
    _leader(ax, (cx, cy - R_o * s), (x0, y0 + 4.0),
            f"β = {deg(sl['beta'])} ({mm(sl['beta'])} rad): uncut spine, arc {mm(sl['spine_arc'])} outside")
    _text(ax, x0, y0 + bh - 4.0, f"SECTION B-B  through a slit  scale {s}:1", 3.0, va="top")
    return s


def _projection_symbol(ax, x, y, h=6.0):
    """ISO 128 third-angle projection symbol, ``h`` mm high, lower left at ``(x, y)``."""
    from matplotlib.patches import Circle, Polygon as Poly

    ax.add_patch(Poly([(x, y + 0.25 * h), (x + 1.2 * h, y), (x + 1.2 * h, y + h), (x, y + 0.75 * h)], closed=True,
                      fill=False, ec=INK, lw=THIN))
    cx = x + 1.2 * h + 0.6 * h + 0.5 * h
    ax.add_patch(Circle((cx, y + h / 2), h / 2, fill=False, ec=INK, lw=THIN))
    ax.add_patch(Circle((cx, y + h / 2), h / 4, fill=False, ec=INK, lw=THIN))
    ax.plot([x - 0.5, cx + h / 2 + 0.5], [y + h / 2, y + h / 2], color=INK, lw=THIN, ls=(0, (4, 1, 1, 1)))


def _title_block(ax, d: dict, scales: dict, box) -> None:
    """Title block: part, design, revision, material, stock, quantity, units, scales, tolerances."""
    x0, y0, bw, bh = box
    _frame(ax, x0, y0, bw, bh, THICK)
    st, m = d["stock"], d["material"]
    rows = [
        ("PART", d["part"]), ("DESIGN", d["design"]), ("REVISION", d["revision"] + " (design content sha256)"),
        ("MATERIAL", m["name"]), ("TEMPER / SOURCE", m["description"] or "as the design file states"),
        ("STOCK", f"tube OD {mm(st['od'])} × wall {mm(st['wall'])} (ID {mm(st['id'])}), cut length {mm(st['length'])}"),
        ("QUANTITY", f"{d['quantity']}"), ("UNITS", "mm, angles in degrees (radians as in the design file)"),
        ("SCALES", f"pattern {scales['pattern']}:1, detail A {scales['detail']}:1, section B-B {scales['section']}:1"),
    ]
    row_h = bh / (len(rows) + 1)
    for k, (key, value) in enumerate(rows):
        y = y0 + bh - (k + 1) * row_h
        ax.plot([x0, x0 + bw], [y, y], color=INK, lw=THIN)
        _text(ax, x0 + 1.5, y + row_h / 2, key, 2.0, va="center")
        if len(value) > 70:      # the temper and its source: two lines, smaller
            _text(ax, x0 + 32.0, y + row_h / 2, "\n".join(_wrap(value, 100, 2)), 1.7, va="center", linespacing=1.1)
        else:
            _text(ax, x0 + 32.0, y + row_h / 2, value, 2.5, va="center")
    ax.plot([x0 + 30.0, x0 + 30.0], [y0 + row_h, y0 + bh], color=INK, lw=THIN)
    _text(ax, x0 + 1.5, y0 + row_h / 2, "THIRD-ANGLE PROJECTION", 2.0, va="center")
    _projection_symbol(ax, x0 + 40.0, y0 + row_h / 2 - 3.0)
    _text(ax, x0 + bw - 1.5, y0 + row_h / 2, "catr_fab", 2.0, va="center", ha="right")


def _wrap(text: str, width: int, lines: int) -> list[str]:
    """``text`` in at most ``lines`` lines of ``width`` characters, the last cut with "…" if needed."""
    import textwrap

    out = textwrap.wrap(text, width)
    if len(out) > lines:
        out = out[:lines]
        out[-1] = out[-1][: width - 2].rsplit(" ", 1)[0] + " …"
    return out


def _notes(ax, d: dict, box) -> None:
    """The general tolerances and the shop notes."""
    x0, y0, bw, bh = box
    names = {"od": "OD", "wall": "wall", "kerf": "kerf (slit width d_s)", "beta": "spine angle β", "d_h": "rise d_h"}
    lines = ["GENERAL TOLERANCES (" + d["tolerance_source"] + ")"]
    for t in d["tolerances"]:
        if t["dist"] == "fixed":
            band = "as drawn"
        elif t["unit"] == "rad":
            band = f"±{math.degrees(t['width']):.2f}° (±{mm(t['width'])} rad)"
        else:
            band = f"±{mm(t['width'])} mm"
        extra = {"normal": " (3σ)", "uniform": " (uniform)", "triangular": " (triangular)"}.get(t["dist"], "")
        lines.append(f"  {names[t['parameter']]}: {band}{extra}" + (f", bias {t['bias']:+g}" if t["bias"] else ""))
    lines.append(f"  nominal kerf of the tolerance file (the laser's expected kerf): {mm(d['kerf_nominal'])} mm")
    cut = d["cut"]
    comp = ("the DXF holds the removed regions themselves: compensate the kerf at the machine"
            if cut["mode"] == "outline" and not cut["kerf"] else
            f"the DXF paths are kerf-compensated for {mm(cut['kerf'])} mm" if cut["mode"] == "outline" else
            "centreline cut: one pass, kerf = d_s")
    lines += ["NOTES",
              "  1. Laser cut normal to the tube surface (rotary axis), every slit through the wall.",
              f"  2. Kerf compensation: {comp}.",
              "  3. Deburr inside and outside; clean (ultrasonic) and passivate; no burr in the slits.",
              f"  4. Weld zone: the uncut tip land ({mm(d['pattern']['tip'])} mm) is welded to the mating tube; keep it clean.",
              "  5. Fiducial: the MARK layer's engraved line on the spine centre at the base end sets the spine's angle.",
              "  6. Dimensions are of the finished part; the DXF/STEP of the same revision govern the slit contour."]
    for k, line in enumerate(lines):
        _text(ax, x0, y0 + bh - 4.5 * k, line, 2.5 if not line.startswith("  ") else 2.3, va="top")


@cached
def drawing_pdf(d: dict) -> bytes:
    """The PDF bytes of one tube's drawing from :func:`catr_fab.pipeline.drawing_files.drawing_data`
    (drawn, or from the figure cache: :mod:`catr_fab.report.figure_cache`)."""
    with style("shop") as plt:
        W, H = SHEET
        fig = plt.figure(figsize=(W / 25.4, H / 25.4))
        ax = fig.add_axes((0, 0, 1, 1))
        ax.set_xlim(0, W)
        ax.set_ylim(0, H)
        ax.set_axis_off()
        _frame(ax, MARGIN, MARGIN, W - 2 * MARGIN, H - 2 * MARGIN, THICK)
        scales = {"pattern": _pattern_view(ax, d, (MARGIN + 5, 200.0, W - 2 * MARGIN - 10, 85.0)),
                  "detail": _detail_view(ax, d, (MARGIN + 5, 95.0, 240.0, 100.0)),
                  "section": _section_view(ax, d, (265.0, 95.0, 140.0, 100.0))}
        _notes(ax, d, (MARGIN + 5, 15.0, 240.0, 75.0))
        _title_block(ax, d, scales, (260.0, MARGIN + 2.0, W - MARGIN - 260.0 - 2.0, 78.0))
        buf = io.BytesIO()
        fig.savefig(buf, format="pdf", metadata={"CreationDate": None, "ModDate": None, "Producer": "catr_fab",
                                                 "Creator": "catr_fab", "Title": f"{d['part']} rev {d['revision']}"})
        plt.close(fig)
    return buf.getvalue()
