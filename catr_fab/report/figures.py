"""Figures of the design report as deterministic inline SVG strings (matplotlib, Agg).

Every function returns SVG text (no file I/O).  Determinism: a fixed ``svg.hashsalt``, no
``Date`` metadata, and text kept as text (``svg.fonttype = "none"``), so the same design gives
byte-identical figures and the report's hash in ``manifest.json`` is stable.
"""

from __future__ import annotations

import io
import math

import numpy as np

__all__ = ["svg_of", "theta_vs_dp", "bent_assembly", "new_figure"]


def _mpl():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    matplotlib.rcParams.update({
        "svg.hashsalt": "catr-fab",
        "svg.fonttype": "none",
        "font.size": 9,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "figure.dpi": 100,
    })
    return plt


def new_figure(w: float = 6.4, h: float = 3.6, **kw):
    """A fresh matplotlib figure (inches) with the report's deterministic settings."""
    plt = _mpl()
    return plt.figure(figsize=(w, h), **kw)


def svg_of(fig) -> str:
    """The figure as SVG text without XML prolog or timestamps; closes the figure."""
    plt = _mpl()
    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight", metadata={"Date": None, "Creator": "catr_fab"})
    plt.close(fig)
    text = buf.getvalue()
    start = text.find("<svg")
    return text[start:] if start >= 0 else text


def theta_vs_dp(segments: list[dict]) -> str:
    """Bending angle vs push/pull distance per segment (Eq. 3), with slit and stroke limits.

    ``segments``: dicts with ``name``, ``d_o``, ``d_i``, ``stroke``, ``theta_up``, ``theta_down``.
    """
    fig = new_figure(6.4, 3.4)
    ax = fig.add_subplot(1, 1, 1)
    colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
    for k, s in enumerate(segments):
        c = colors[k % len(colors)]
        dd = s["d_o"] + s["d_i"]
        lo, hi = s["stroke"]
        dmax = max(abs(s["theta_up"] * dd), abs(s["theta_down"] * dd), abs(lo), abs(hi))
        dp = np.linspace(-dmax, dmax, 401)
        theta = np.abs(dp) / dd
        # Signed angle: + pushed (toward the outer spine), - pulled.
        signed = np.sign(dp) * theta
        ax.plot(dp, np.degrees(signed), color=c, lw=0.8, ls=":", label=f"{s['name']}: Eq. 3 unclamped")
        clamp = np.where(dp >= 0, np.minimum(theta, s["theta_down"]), np.minimum(theta, s["theta_up"]))
        in_stroke = (dp >= lo) & (dp <= hi)
        ax.plot(dp[in_stroke], np.degrees(np.sign(dp) * clamp)[in_stroke], color=c, lw=2,
                label=f"{s['name']}: within stroke, slit-limited")
        ax.axhline(math.degrees(s["theta_down"]), color=c, lw=0.6, ls="--")
        ax.axhline(-math.degrees(s["theta_up"]), color=c, lw=0.6, ls="--")
    lo, hi = segments[0]["stroke"]
    ax.axvspan(lo, hi, color="0.9", zorder=-1, label="stroke")
    ax.set_xlabel("D_p (mm)  — push > 0, pull < 0")
    ax.set_ylabel("bending angle (°), + toward outer spine")
    ax.legend(fontsize=7, loc="upper left", ncols=1)
    return svg_of(fig)


def _tube_surface(centres: np.ndarray, frames: np.ndarray, radius: float, n_around: int = 12):
    """Surface grid of a tube of ``radius`` around a polyline with per-point frames (m,3,3)."""
    phi = np.linspace(0, 2 * np.pi, n_around)
    ex = frames[:, :, 0]
    ey = frames[:, :, 1]
    pts = (centres[:, None, :] + radius * (np.cos(phi)[None, :, None] * ex[:, None, :]
                                           + np.sin(phi)[None, :, None] * ey[:, None, :]))
    return pts[..., 0], pts[..., 1], pts[..., 2]


def backbone(model, row: np.ndarray, samples_per_segment: int = 24):
    """Backbone points ``(m, 3)`` and frames ``(m, 3, 3)`` of a robot for one actuation row.

    Each segment is sampled by evaluating its transform (SPEC §6 chain) at fractions ``s`` of
    its arc (``theta s``, ``L_b s``), after its straight advance ``q``.
    """
    from ..kinematics import segment_states, segment_transform

    states = segment_states(model, np.asarray(row, dtype=float)[None, :])
    R_tot = np.eye(3)
    p_tot = np.zeros(3)
    pts, frames = [p_tot], [R_tot]
    s = np.linspace(0.0, 1.0, samples_per_segment)
    for q, theta, alpha, L_b in states:
        R, p = segment_transform(np.full_like(s, q[0]), theta[0] * s, np.full_like(s, alpha[0]), L_b[0] * s)
        seg_pts = p_tot + np.einsum("ij,mj->mi", R_tot, p)
        seg_frames = np.einsum("ij,mjk->mik", R_tot, R)
        pts.extend(seg_pts)
        frames.extend(seg_frames)
        p_tot, R_tot = seg_pts[-1], seg_frames[-1]
    return np.array(pts), np.array(frames)


def bent_assembly(model, rows: list[tuple[str, np.ndarray]], radius: float) -> str:
    """3D pictures of the robot bent at the given actuation rows (one panel per row)."""
    fig = new_figure(3.2 * len(rows), 3.4)
    for k, (title, row) in enumerate(rows):
        ax = fig.add_subplot(1, len(rows), k + 1, projection="3d")
        pts, frames = backbone(model, np.asarray(row, dtype=float))
        X, Y, Z = _tube_surface(pts, frames, radius)
        ax.plot_surface(X, Y, Z, color="#8899aa", linewidth=0, antialiased=False, shade=True)
        ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color="k", lw=0.6)
        span = max(np.ptp(pts, axis=0).max(), 1.0) / 2 + radius
        mid = (pts.max(axis=0) + pts.min(axis=0)) / 2
        ax.set_xlim(mid[0] - span, mid[0] + span)
        ax.set_ylim(mid[1] - span, mid[1] + span)
        ax.set_zlim(mid[2] - span, mid[2] + span)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=12, azim=-90)  # look along +y at the x–z bending plane
        ax.set_title(title, fontsize=8)
        ax.set_xlabel("x mm")
        ax.set_ylabel("y mm")
        ax.set_zlabel("z mm")
        ax.tick_params(labelsize=6)
    return svg_of(fig)
