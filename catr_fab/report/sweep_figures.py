"""The sweep's report section: plain data and one SVG (histograms, sensitivity ranking).

:func:`report_section` needs only the summary that :func:`catr_fab.sweep.run.summarise` returns
(the contents of ``sweep.json``), so a report can be drawn from a finished sweep's folder.
"""

from __future__ import annotations

import io
import math

from catr_fab.report.drawing import style
from catr_fab.report.figure_cache import cached

__all__ = ["report_section", "TOP"]

#: Parameters shown in the ranking bar chart.
TOP = 10


def _section_data(summary: dict) -> dict:
    m = summary["metrics"]
    locks = []
    for name in summary["histograms"]:
        if ".theta_" in name and name in m:
            s = m[name]
            locks.append({"output": name, **{k: math.degrees(s[k]) for k in ("mean", "std", "p01", "p50", "p99")}})
    failing = {k: v for k, v in summary["checks"]["errors"].items() if v > 0}
    return {
        "kind": summary["kind"],
        "design": summary["design"],
        "samples": summary["samples"],
        "seed": summary["seed"],
        "yield": summary["yield"],
        "lock_angles_deg": locks,
        "failing_rules": dict(sorted(failing.items(), key=lambda kv: -kv[1])),
        "ranking": summary["ranking"][:TOP],
        "yield_ranking": summary["yield_ranking"][:TOP],
        "sensitivity_method": summary["sensitivity"]["method"],
    }


def report_section(summary: dict) -> tuple[dict, str]:
    """``(data, svg)`` for the design report: headline numbers and a self-contained SVG string.

    The SVG holds a histogram of every segment's push and pull lock angle (degrees) and of the
    closure mismatch, and the sensitivity ranking (largest ``|SRC|`` over the lock angles, and
    the ``|SRC|`` on pass/fail).  Deterministic (fixed hash salt, no date).
    """
    return _section_data(summary), _section_svg(summary)


@cached
def _section_svg(summary: dict) -> str:
    """The SVG of :func:`report_section` (drawn, or from the figure cache)."""
    from matplotlib.backends.backend_svg import FigureCanvasSVG
    from matplotlib.figure import Figure

    hists = summary["histograms"]
    n_hist = len(hists)
    cols = 3
    rows = math.ceil(n_hist / cols) + 1
    with style("sweep"):
        fig = Figure(figsize=(3.2 * cols, 2.3 * rows), layout="constrained")
        FigureCanvasSVG(fig)
        grid = fig.add_gridspec(rows, 2 * cols)  # histograms two columns wide, the rankings three
        for j, (name, h) in enumerate(hists.items()):
            r, c = divmod(j, cols)
            ax = fig.add_subplot(grid[r, 2 * c:2 * c + 2])
            scale, unit = (180.0 / math.pi, "°") if ".theta_" in name else (100.0, "%")
            edges = [e * scale for e in h["edges"]]
            ax.stairs(h["counts"], edges, fill=True, color="#4477aa")
            ax.set_title(name, fontsize=8)
            ax.set_xlabel(unit)
            ax.set_yticks([])
        for k, (key, title) in enumerate((("ranking", "lock angles: largest |SRC|"),
                                          ("yield_ranking", "pass/fail: |SRC|"))):
            ax = fig.add_subplot(grid[rows - 1, cols * k:cols * (k + 1)])
            top = summary[key][:TOP][::-1]
            ax.barh([t["parameter"] for t in top], [abs(t["score"]) for t in top], color="#cc6677")
            ax.set_title(title, fontsize=8)
            ax.set_xlim(0, 1)
            ax.tick_params(axis="y", labelsize=6)
        fig.suptitle(f"{summary['design']}: {summary['kind']} sweep, {summary['samples']:,} samples, "
                     f"yield {summary['yield']:.1%}", fontsize=9)
        buf = io.StringIO()
        fig.savefig(buf, format="svg", metadata={"Date": None})
    return buf.getvalue()
