"""The one matplotlib set-up of the report's drawing modules (docs/architecture.md, report).

Every figure is drawn inside :func:`style`: matplotlib's defaults (a user's ``matplotlibrc`` and
whatever another figure set are ignored), the display-free Agg backend, and one named set of
settings.  Nothing is set globally, so a figure's bytes do not depend on which figures the same
process drew before it (the build runs its stages in one process or several, and must give the
same bytes either way).  Every style fixes ``svg.hashsalt`` (SVG ids do not change from run to
run); the drawing modules drop the ``Date`` metadata when they save.
"""

from __future__ import annotations

import contextlib

__all__ = ["STYLES", "style", "pyplot"]

_BASE = {"svg.hashsalt": "catr-fab", "svg.fonttype": "none", "font.size": 8}

#: The named settings: ``report`` for the report's own figures (:mod:`catr_fab.report.figures`),
#: ``fe`` for the strain map, ``front`` for the optimiser's front, ``sweep`` for the sweep's
#: histograms and rankings, ``shop`` for the shop drawing (:mod:`catr_fab.report.shop_drawing`).
STYLES: dict[str, dict] = {
    "report": {**_BASE, "font.size": 9, "axes.grid": True, "grid.alpha": 0.3, "figure.dpi": 100},
    "fe": dict(_BASE),
    "front": {**_BASE, "path.simplify": False},
    "sweep": {**_BASE, "svg.hashsalt": "catr-fab-sweep", "axes.grid": True, "grid.alpha": 0.3, "figure.dpi": 100},
    # the shop drawing (PDF): Type 3 fonts with glyph names, which pdftotext maps back to text,
    # drawn in a third of the time TrueType subsetting (fonttype 42) takes
    "shop": {**_BASE, "pdf.fonttype": 3, "pdf.compression": 6, "hatch.linewidth": 0.25},
}


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


@contextlib.contextmanager
def style(name: str):
    """Draw inside this: matplotlib's defaults with :data:`STYLES` ``[name]`` on top, undone after."""
    plt = pyplot()
    with plt.style.context(STYLES[name], after_reset=True):
        yield plt
