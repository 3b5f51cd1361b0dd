"""Figures of the design report as deterministic inline SVG strings (matplotlib, Agg).

Every function returns SVG text (no file I/O).  Determinism: a fixed ``svg.hashsalt``, no
``Date`` metadata, and text kept as text (``svg.fonttype = "none"``), so the same design gives
byte-identical figures and the report's hash in ``manifest.json`` is stable.
"""

from __future__ import annotations

import io
import math

import functools

import numpy as np

from catr_fab.report.drawing import pyplot, style
from catr_fab.report.figure_cache import cached

__all__ = ["svg_of", "new_figure", "theta_vs_dp", "bent_assembly", "slit_closeups",
           "sweep_paths", "workspace_projections", "ik_path", "tube_views"]


def _drawn(fn):
    """Draw ``fn``'s figure in the report's style (:func:`catr_fab.report.drawing.style`), or take
    it from the figure cache (:mod:`catr_fab.report.figure_cache`)."""
    @functools.wraps(fn)
    def inner(*args, **kwargs):
        with style("report"):
            return fn(*args, **kwargs)
    return cached(inner)


def new_figure(w: float = 6.4, h: float = 3.6, **kw):
    """A fresh matplotlib figure (inches); draw it inside ``drawing.style("report")`` (:func:`_drawn`)."""
    plt = pyplot()
    kw.setdefault("layout", "constrained")  # one layout pass at draw time (bbox "tight" draws twice)
    return plt.figure(figsize=(w, h), **kw)


def svg_of(fig, dpi: float = 100) -> str:
    """The figure as SVG text without XML prolog or timestamps; closes the figure.

    ``dpi`` sets the resolution of rasterised artists only (vector parts stay vector).
    """
    plt = pyplot()
    buf = io.StringIO()
    fig.savefig(buf, format="svg", dpi=dpi, metadata={"Date": None, "Creator": "catr_fab"})
    plt.close(fig)
    text = buf.getvalue()
    start = text.find("<svg")
    return text[start:] if start >= 0 else text


@_drawn
def theta_vs_dp(curves: list[dict]) -> str:
    """Bending angle vs push/pull distance per segment (Eq. 3), flat beyond the locks (docs/model.md §3.4).

    ``curves``: the ``kinematics`` stage's ``theta_curves``, one dict per segment with ``name``,
    ``stroke``, ``Dp`` (mm), ``theta_free`` and ``theta_bounded`` (signed rad, + pushed),
    ``in_stroke`` (mask) and the lock angles ``theta_push``, ``theta_pull`` (rad).
    """
    fig = new_figure(6.4, 3.4)
    ax = fig.add_subplot(1, 1, 1)
    colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
    for k, s in enumerate(curves):
        c = colors[k % len(colors)]
        dp, in_stroke = s["Dp"], s["in_stroke"]
        ax.plot(dp, np.degrees(s["theta_free"]), color=c, lw=0.8, ls=":", label=f"{s['name']}: Eq. 3 without locks")
        ax.plot(dp[in_stroke], np.degrees(s["theta_bounded"])[in_stroke], color=c, lw=2,
                label=f"{s['name']}: within the stroke, flat beyond a lock")
        ax.axhline(math.degrees(s["theta_push"]), color=c, lw=0.6, ls="--")
        ax.axhline(-math.degrees(s["theta_pull"]), color=c, lw=0.6, ls="--")
    lo, hi = curves[0]["stroke"]
    ax.axvspan(lo, hi, color="0.9", zorder=-1, label="stroke")
    ax.set_xlabel("D_p (mm)  — push > 0, pull < 0")
    ax.set_ylabel("bending angle (°), + toward outer spine")
    ax.legend(fontsize=7, loc="upper left", ncols=1)
    return svg_of(fig)


@_drawn
def bent_assembly(states: list[tuple[str, np.ndarray]], n_segments: int, radius: float) -> str:
    """One 3D picture of the robot in several states (e.g. straight, pushed, pulled).

    ``states``: ``(title, backbone points (m, 3))`` from the ``kinematics`` stage, each
    ``1 + k × n_segments`` points long.  Each state's backbone is a thick line, its distal
    segment dashed; one axes keeps the figure cheap to draw and puts the states side by side in
    the same frame.
    """
    fig = new_figure(5.2, 4.0)
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    colours = ("#455a64", "#1565c0", "#c62828", "#2e7d32")
    every = []
    for k, (title, pts) in enumerate(states):
        every.append(pts)
        per = (len(pts) - 1) // n_segments
        for j in range(n_segments):
            seg = pts[j * per: (j + 1) * per + 1]
            ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=colours[k % len(colours)], lw=2.5,
                    ls="-" if j == 0 else "--", label=title if j == 0 else None)
    allp = np.vstack(every)
    span = max(np.ptp(allp, axis=0).max(), 1.0) / 2 + radius
    mid = (allp.max(axis=0) + allp.min(axis=0)) / 2
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[1] - span, mid[1] + span)
    ax.set_zlim(mid[2] - span, mid[2] + span)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=12, azim=-90)  # look along +y at the x–z bending plane
    ax.set_xlabel("x mm")
    ax.set_zlabel("z mm")
    ax.set_yticks([])
    ax.tick_params(labelsize=6)
    ax.legend(fontsize=7, loc="upper left")
    return svg_of(fig)


def _dim(ax, p0, p1, text, offset=(0.0, 0.0), color="#c62828"):
    """A dimension arrow between two points with a label at its middle (+ offset)."""
    ax.annotate("", xy=p1, xytext=p0, arrowprops=dict(arrowstyle="<->", color=color, lw=0.7,
                                                        shrinkA=0, shrinkB=0))
    mid = ((p0[0] + p1[0]) / 2 + offset[0], (p0[1] + p1[1]) / 2 + offset[1])
    ax.text(mid[0], mid[1], text, color=color, fontsize=7, ha="center", va="center",
            bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8))


@_drawn
def slit_closeups(items: list[tuple[dict, str]]) -> str:
    """Dimensioned close-ups of the first slits of several tubes, one panel each, two per row.

    ``items``: ``(closeup, title)`` with the ``cut`` stage's ``closeups`` entry of a tube
    (``regions``: the removed regions' outlines ``(n, 2)``, ``centreline`` ``(m, 2)``, ``wave``:
    the tube's :class:`~catr_fab.fabrication.pattern.Wave`).
    """
    cols = 2 if len(items) > 1 else 1
    rows_n = (len(items) + cols - 1) // cols
    # Fixed margins, not the constrained layout: with this many annotations it costs 2×.
    fig = new_figure(6.6, 3.0 * rows_n, layout=None)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.95, wspace=0.25, hspace=0.35)
    for k, (closeup, title) in enumerate(items):
        _slit_closeup_axes(fig.add_subplot(rows_n, cols, k + 1), closeup, title)
    return svg_of(fig)


def _slit_closeup_axes(ax, closeup: dict, title: str) -> None:
    """Close-up of the first tenon-mortise slits of a tube with their dimensions (docs/model.md §4).

    Draws the real removed regions of slits 0 and 1 in pattern coordinates ``(u, v)`` near the
    spine edge, the slit-0 centreline, and dimension arrows for the spine half-arc, ``l_s``, the
    neck ``l_s - 2 d_h/tan θ_s``, the period ``p``, ``d_h``, ``d_s``, the pitch and ``θ_s``.
    """
    w = closeup["wave"]
    s = w.slits
    u_hi = w.u0 + w.end + 1.6 * w.slits.period
    for xy in closeup["regions"]:
        ax.fill(xy[:, 0], xy[:, 1], color="#90a4ae", lw=0.6, ec="#37474f")
    c = closeup["centreline"]
    ax.plot(c[:, 0], c[:, 1], color="k", lw=0.5, ls="--", label="slit centreline")
    v0 = (0.5) * w.slits.pitch
    b, t = v0 - w.slits.d_h / 2, v0 + w.slits.d_h / 2
    ax.axvspan(-0.05, w.u0, color="#ffe0b2", zorder=-2, label="spine (uncut)")
    # j = 0 period: bottom plateau middle at base + l_s/2, top plateau from base+l_s/2-a to base+1.5l_s-a
    base = w.u0 + w.end - w.slits.l_s / 2.0
    top0, top1 = base + w.slits.l_s / 2 - w.slits.flank_run, base + 1.5 * w.slits.l_s - w.slits.flank_run
    _dim(ax, (0.0, b - 0.12), (w.u0, b - 0.12), "βR_o/2", (0, -0.04))
    _dim(ax, (top0, t + 0.09), (top1, t + 0.09), f"l_s = {s.l_s:.4f}", (0, 0.04))
    _dim(ax, (base + w.slits.l_s / 2, b - 0.05), (base + 1.5 * w.slits.l_s - 2 * w.slits.flank_run, b - 0.05),
         f"neck {s.neck:.4f}", (0, -0.035))
    _dim(ax, (base + w.slits.l_s / 2, b - 0.2), (base + w.slits.l_s / 2 + w.slits.period, b - 0.2), f"p = {w.slits.period:.4f}", (0, -0.035))
    _dim(ax, (top1 + 0.05, b), (top1 + 0.05, t), f"d_h = {s.d_h:g}", (0.12, 0))
    mid_top = (top0 + top1) / 2
    _dim(ax, (mid_top, t - w.r), (mid_top, t + w.r), f"d_s = {s.d_s:g}", (0.0, -0.07))
    _dim(ax, (u_hi - 0.05, v0), (u_hi - 0.05, v0 + w.slits.pitch), f"pitch {w.slits.pitch:.4f}", (0.11, 0))
    ax.text(base + w.slits.l_s / 2 - w.slits.flank_run / 2 + 0.04, v0, f"θ_s = {math.degrees(s.theta_s):.1f}°", fontsize=7,
            ha="left", va="center", color="#1565c0")
    ax.set_xlim(-0.05, u_hi + 0.1)
    ax.set_ylim(b - 0.3, v0 + w.slits.pitch + w.slits.d_h / 2 + 0.15)
    ax.set_aspect("equal")
    ax.set_xlabel("u = arc from the spine centre (mm)", fontsize=7)
    ax.set_ylabel("v = axial (mm)", fontsize=7)
    ax.set_title(title, fontsize=8)
    ax.legend(fontsize=6, loc="upper right")


@_drawn
def sweep_paths(sweeps: list[tuple[str, np.ndarray, np.ndarray]]) -> str:
    """Expected tip paths of the bench sweep ``D_p: 0 → 2 → -2 → 0`` (docs/model.md §7), x–z plane.

    ``sweeps``: ``(segment name, D_p (r,), tips (r, 3))`` in each segment's base frame.
    """
    fig = new_figure(6.4, 3.4, layout=None)
    fig.subplots_adjust(left=0.09, right=0.86, bottom=0.14, top=0.9, wspace=0.35)
    axes = fig.subplots(1, len(sweeps), squeeze=False)[0]
    for ax, (name, D, P) in zip(axes, sweeps):
        sc = ax.scatter(P[:, 0], P[:, 2], c=D, cmap="coolwarm", s=8, vmin=-2.0, vmax=2.0)
        ax.plot(P[:, 0], P[:, 2], color="0.6", lw=0.5, zorder=-1)
        ax.plot([0], [0], "ks", ms=4)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{name}: expected tip, 0.1 mm steps", fontsize=8)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("z (mm)")
    fig.colorbar(sc, cax=fig.add_axes((0.89, 0.18, 0.02, 0.68)), label="push/pull D_p (mm)")
    return svg_of(fig)


@_drawn
def workspace_projections(points: np.ndarray, volume_cm3: float | None) -> str:
    """Occupancy of sampled tip positions projected on the x–z and x–y planes (cf. Fig. 7(c))."""
    fig = new_figure(6.4, 3.2, layout=None)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.14, top=0.9, wspace=0.3)
    axes = fig.subplots(1, 2)
    m = float(np.abs(points).max()) * 1.02
    for ax, (a, b, la, lb) in zip(axes, ((0, 2, "x", "z"), (0, 1, "x", "y"))):
        H, ea, eb = np.histogram2d(points[:, a], points[:, b], bins=90, range=[(-m, m), (-m, m)])
        ax.imshow(np.log1p(H.T), origin="lower", extent=(ea[0], ea[-1], eb[0], eb[-1]), cmap="Blues",
                  interpolation="nearest")
        ax.set_xlabel(f"{la} (mm)")
        ax.set_ylabel(f"{lb} (mm)")
        ax.grid(False)
    title = f"{len(points):,} sampled tips"
    if volume_cm3 is not None:
        title += f", voxel volume ≈ {volume_cm3:.0f} cm³"
    fig.suptitle(title, fontsize=8)
    return svg_of(fig)


@_drawn
def ik_path(targets: np.ndarray, backbones: list[np.ndarray]) -> str:
    """The robot's shapes solving a path of position targets (cf. Fig. 10): one backbone per target."""
    fig = new_figure(4.8, 4.2)
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    cmap = __import__("matplotlib").colormaps["viridis"]
    for k, pts in enumerate(backbones):
        ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color=cmap(k / max(len(backbones) - 1, 1)), lw=1.4)
    ax.plot(targets[:, 0], targets[:, 1], targets[:, 2], "k--", lw=0.7)
    ax.scatter(targets[:, 0], targets[:, 1], targets[:, 2], color="red", s=10, label="targets")
    ax.set_xlabel("x mm")
    ax.set_ylabel("y mm")
    ax.set_zlabel("z mm")
    ax.view_init(elev=18, azim=-60)
    ax.legend(loc="upper left", fontsize=7)
    return svg_of(fig)


@_drawn
def tube_views(views: list[tuple[str, np.ndarray, np.ndarray]]) -> str:
    """3D pictures of real tube meshes (the start of each pattern), rasterised inside the SVG.

    ``views``: ``(title, vertices (v, 3), faces (f, 3))``; the faces are drawn as given.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    # placed by hand, not by the constrained layout: on 3D axes it draws every triangle once more
    # to measure them (0.6 → 0.26 CPU s for the paper design's four tubes)
    fig = new_figure(2.4 * len(views), 3.6, layout=None)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.92, wspace=0.0)
    for k, (title, V, F) in enumerate(views):
        ax = fig.add_subplot(1, len(views), k + 1, projection="3d")
        tri = V[F]
        # Lambert shading from a fixed light so the slits read as cuts.
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-300
        light = np.array([0.4, -0.8, 0.45]) / np.linalg.norm([0.4, -0.8, 0.45])
        shade = 0.35 + 0.65 * np.clip(n @ light, 0, 1)
        colors = np.column_stack([0.55 * shade, 0.62 * shade, 0.70 * shade, np.ones_like(shade)])
        coll = Poly3DCollection(tri, facecolors=colors, edgecolors="none", rasterized=True)
        ax.add_collection3d(coll)
        lo, hi = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
        mid, span = (lo + hi) / 2, (hi - lo).max() / 2
        ax.set_xlim(mid[0] - span, mid[0] + span)
        ax.set_ylim(mid[1] - span, mid[1] + span)
        ax.set_zlim(mid[2] - span, mid[2] + span)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=10, azim=-70)
        ax.set_axis_off()
        ax.set_title(title, fontsize=8)
    return svg_of(fig, dpi=220)
