"""The finite-element figure of the report: the strain over one cell, unrolled (docs/stiffness.md §7).

Drawn with matplotlib from the data :func:`catr_fab.validation.fe_comparison.report_data`
chose (which tube, at which curvature, against which limit) and the strain map of the finest
mesh; fixed SVG hash salt and no date, so the same data gives the same bytes.
"""

from __future__ import annotations

import io

import numpy as np

from catr_fab.report.drawing import style
from catr_fab.report.figure_cache import cached

__all__ = ["strain_map_svg", "prepare_strain_map"]


def prepare_strain_map() -> None:
    """Load what :func:`strain_map_svg` needs (matplotlib, 0.4 s of CPU, and the figure cache's
    digest of the code) ahead of drawing: the build's stiffness stage does it while its tubes are
    solved.  It changes no byte of the figure."""
    import matplotlib.tri  # noqa: F401 - the strain map's triangulation

    from catr_fab.report.drawing import pyplot
    from catr_fab.report.figure_cache import code_digest

    pyplot()
    code_digest()


@cached
def strain_map_svg(strain_map: dict, tube: dict, kappa: float, limit: float, title: str) -> str:
    """SVG of the equivalent strain over one cell, unrolled, at curvature ``kappa`` (1/mm).

    ``strain_map``: the finest mesh's ``u, v, triangles, value`` (strain per unit curvature, the
    largest through the wall) of the half cell; it is mirrored about the spine centre to show the
    whole circumference, spine in the middle.  A second panel zooms on the peak; the white line
    is the material limit ``limit``.  Deterministic (fixed hash salt, no date).
    """
    with style("fe") as plt:
        from matplotlib.tri import Triangulation

        u, v, tri = np.asarray(strain_map["u"]), np.asarray(strain_map["v"]), np.asarray(strain_map["triangles"])
        val = np.asarray(strain_map["value"]) * kappa * 100.0
        n = len(u)
        U = np.concatenate([u, -u])
        V = np.concatenate([v, v])
        T = np.vstack([tri, tri[:, [0, 2, 1]] + n])
        Z = np.concatenate([val, val])
        tr = Triangulation(U, V, T)
        fig, (ax, az) = plt.subplots(1, 2, figsize=(7.2, 2.7), gridspec_kw={"width_ratios": [3.2, 1]},
                                     layout="constrained")
        vmax = float(Z.max())
        pk = tube["peak"]
        for a in (ax, az):
            pc = a.tripcolor(tr, Z, shading="gouraud", cmap="viridis", vmin=0.0, vmax=vmax, rasterized=True)
            if 0.0 < limit * 100.0 < vmax:
                a.tricontour(tr, Z, levels=[limit * 100.0], colors="white", linewidths=0.8)
            a.plot([pk["u"], -pk["u"]], [pk["v"], pk["v"]], "r+", ms=8)
            a.set_aspect("equal")
        v0, v1 = float(v.min()), float(v.max())
        half = 0.3 * (v1 - v0)
        az.set_xlim(pk["u"] - half, pk["u"] + half)
        az.set_ylim(max(v0, pk["v"] - half), min(v1, pk["v"] + half))
        ax.set_xlabel("u (mm): arc length on the outer surface from the spine centre")
        ax.set_ylabel("v (mm): axial")
        az.set_xlabel(f"zoom: peak at the {pk['feature']}, {pk['surface']} surface")
        fig.suptitle(title, fontsize=8)
        fig.colorbar(pc, ax=[ax, az], label="equivalent strain (%)", shrink=0.9)
        buf = io.StringIO()
        fig.savefig(buf, format="svg", dpi=150, metadata={"Date": None, "Creator": "catr_fab"})
        plt.close(fig)
    text = buf.getvalue()
    return text[text.find("<svg"):]
