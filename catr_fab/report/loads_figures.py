"""The report's figure of the rod's tip compliance over each segment's ``D_p`` (docs/model.md §3.7)."""

from __future__ import annotations

import numpy as np

from catr_fab.report.drawing import style
from catr_fab.report.figure_cache import cached
from catr_fab.report.figures import new_figure, svg_of

__all__ = ["LOAD_N", "compliance_ellipses"]

#: The load whose deflections the figure draws: 1 g (N).  The compliance is linearised, so the
#: ellipses scale with the load; at Table IV's 20–40 g the tip deflects tens of millimetres and
#: the linear picture no longer holds (the report's Table IV solves those loads in full).
LOAD_N = 1.0 * 9.80665e-3


@cached
def compliance_ellipses(segments: list) -> str:
    """Per segment (a row): left, the free tip along its bending range in the bending plane with,
    at each ``D_p``, the ellipse its tip sweeps under a 1 g load (:data:`LOAD_N`) turning through
    that plane (actuator held in force: dashed, drawn first; in position: solid); right, the
    lateral deflection under the same load against ``D_p`` (the same for both holds: a lateral
    load does not work on the pair to first order).  ``segments``: the ``segments`` of ``loads.json``."""
    with style("report"):
        return _draw(segments)


def _draw(segments: list) -> str:
    fig = new_figure(7.2, 3.0 * len(segments))
    axes = fig.subplots(len(segments), 2, squeeze=False, gridspec_kw={"width_ratios": [1.3, 1.0]})
    phi = np.linspace(0.0, 2.0 * np.pi, 73)
    circle = np.stack([np.cos(phi), np.sin(phi)])
    for (ax, lat), seg in zip(axes, segments):
        rows = seg["rows"]
        tips = np.array([r["position"]["tip"] for r in rows])
        ax.plot(tips[:, 0], tips[:, 2], color="0.6", lw=0.8, label="free tip")
        for held, dash in (("force", "--"), ("position", "-")):
            for r in rows:
                C = np.asarray(r[held]["compliance"])[np.ix_([0, 2], [0, 2])]
                Cs = 0.5 * (C + C.T)
                d = (Cs @ circle) * LOAD_N
                tip = r[held]["tip"]
                ax.plot(tip[0] + d[0], tip[2] + d[1], dash, lw=0.8, color="C0" if held == "position" else "C3")
        lat.plot([r["Dp"] for r in rows], [r["position"]["lateral"] * LOAD_N for r in rows], "-", color="C0")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x mm (toward the outer spine)")
        ax.set_ylabel("z mm")
        ax.set_title(f"{seg['segment']}: in-plane, 1 g in every direction", fontsize=9)
        lat.set_xlabel("D_p mm")
        lat.set_ylabel("lateral deflection mm")
        lat.set_title("across the bending plane, 1 g (either hold)", fontsize=9)
    return svg_of(fig)
