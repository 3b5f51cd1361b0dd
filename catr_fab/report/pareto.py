"""The front plot: f1 = 1/κ_M against f2 = 1/(I_o + I_i) per segment, as SVG or PNG bytes.

Deterministic: matplotlib's Agg backend, ``svg.hashsalt`` fixed and the ``Date`` metadata
dropped, so the same result gives the same bytes.
"""

from __future__ import annotations

import io
import math

from catr_fab.report.drawing import style
from catr_fab.report.figure_cache import cached

__all__ = ["front_figure", "front_files"]


@cached
def front_figure(result, fmt: str = "svg") -> bytes:
    """Render the fronts of an :class:`~catr_fab.optimise.run.OptimiseResult` (``svg`` | ``png``)."""
    segs = result.segments
    with style("front") as plt:
        fig, axes = plt.subplots(1, len(segs), figsize=(4.2 * len(segs), 3.6), squeeze=False)
        for ax, r in zip(axes[0], segs):
            pts = r.front.points
            f1 = [p.f1 for p in pts]
            f2 = [p.f2 for p in pts]
            ax.plot(f1, f2, "-o", ms=2.5, lw=1.0, color="#1f5fa8",
                    label=f"{result.formulation} front ({len(pts)} points)")
            c = r.chosen
            ax.plot([c.f1], [c.f2], "*", ms=11, color="#d62728",
                    label=(f"chosen: push lock {math.degrees(c.theta_push):.1f}°, "
                           f"pull {math.degrees(c.theta_pull):.1f}°"))
            for t, marker in zip(r.table_iii, ("D", "s")):
                ax.plot([t["f1"]], [t["f2"]], marker, ms=5, mfc="none", color="#2a2a2a",
                        label=f"{t['label']}: push lock {t['theta_push_deg']:.0f}°")
            # Log axes only where the values span more than a decade; else tick labels collide.
            for vals, setter, axis in (([*f1, *(t["f1"] for t in r.table_iii)], ax.set_xscale, ax.xaxis),
                                       ([*f2, *(t["f2"] for t in r.table_iii)], ax.set_yscale, ax.yaxis)):
                if max(vals) > 10.0 * min(vals):
                    setter("log")
            ax.set_xlabel("f1 = 1/κ_M = L/θ_U (mm), θ_U = push lock")
            ax.set_ylabel("f2 = 1/(I_o + I_i) (mm⁻⁴)")
            lim = sorted({f"{x:.2%}" for x in r.form.strain_limit}) if r.form.physical else ["none"]
            mats = "/".join(lim)
            ax.set_title(f"{r.name} — {result.formulation} (strain limit {mats})", fontsize=8)
            ax.grid(True, which="both", lw=0.3, alpha=0.5)
            ax.legend(fontsize=6, loc="best")
        fig.tight_layout()
        buf = io.BytesIO()
        meta = {"Date": None} if fmt == "svg" else {"Software": None}
        fig.savefig(buf, format=fmt, metadata=meta, dpi=120)
        plt.close(fig)
    return buf.getvalue()


def front_files(result, png: bool = True) -> dict[str, bytes]:
    """The plot files of an optimiser run, ``{"front.svg": …, "front.png": …}`` (PNG optional),
    for :func:`catr_fab.pipeline.optimise_files.write_optimise_outputs`."""
    out = {"front.svg": front_figure(result, "svg")}
    if png:
        out["front.png"] = front_figure(result, "png")
    return out
