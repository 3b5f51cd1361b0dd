"""The slit's derived dimensions, each formula in one place (docs/model.md §4).

Everything the design, the checks, the pattern, the optimiser, the sweeps and the analysis know
about the *shape* of a tenon-mortise slit is computed here, from the slit parameters alone:

* the dovetail wave: flank run ``a = d_h / tan θ_s``, period ``p = 2 l_s - 2a``, the tenon neck
  on the centreline ``l_s - 2a`` and the material neck once the slit is cut ``l_s - 2a - d_s``;
* the pitch ``d_s + d_g`` and the web between neighbouring slits ``pitch - d_h - d_s``;
* the arcs: cut region ``(2π - β) R_o``, spine ``β R_i`` (the narrower, inner-surface arc);
* the residuals of the two coupling equations (paper Eq. coupling).

How far the slits let a tube bend (the locks) is mechanics: :mod:`catr_fab.physics.slit`.  The
functions take scalars or numpy arrays and broadcast, so the optimiser evaluates whole grids with
the same code the checks use on one design.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "flank_run",
    "period",
    "centreline_neck",
    "material_neck",
    "pitch",
    "web",
    "cut_arc",
    "spine_arc",
    "coupling_residual",
    "pitch_residual",
]

TWO_PI = 2.0 * math.pi


def flank_run(d_h, theta_s):
    """Undercut run of one dovetail flank ``a = d_h / tan θ_s`` (mm; docs/model.md §4)."""
    return np.asarray(d_h, dtype=float) / np.tan(theta_s)

def period(l_s, d_h, theta_s):
    """Length of one dovetail period ``p = 2 l_s - 2 d_h / tan θ_s`` (mm; docs/model.md §4)."""
    return 2.0 * np.asarray(l_s, dtype=float) - 2.0 * flank_run(d_h, theta_s)

def centreline_neck(l_s, d_h, theta_s):
    """Tenon neck on the slit centreline ``l_s - 2 d_h / tan θ_s`` (mm; docs/model.md §4).

    The tenon is ``l_s`` wide at its tip and this wide at its neck; the neck must be positive
    for the dovetail to exist at all.
    """
    return np.asarray(l_s, dtype=float) - 2.0 * flank_run(d_h, theta_s)

def material_neck(l_s, d_h, theta_s, d_s):
    """Material left at the tenon's neck once the slit is cut, ``l_s - 2a - d_s`` (mm).

    The slit of width ``d_s`` removes ``d_s/2`` on each side of the centreline at the feet of the
    two flanks (docs/model.md §4.3); this is what the fabrication check measures on the cut
    geometry and what the physical optimiser bounds.
    """
    return centreline_neck(l_s, d_h, theta_s) - np.asarray(d_s, dtype=float)

def pitch(d_s, d_g):
    """Axial slit pitch ``d_s + d_g`` (mm)."""
    return np.asarray(d_s, dtype=float) + np.asarray(d_g, dtype=float)

def web(d_s, d_g, d_h):
    """Thinnest material between neighbouring slits ``(d_s + d_g) - d_h - d_s`` (mm).

    Not ``d_g``: the undercut plateaus of neighbouring slits overlap in ``u``, so the material
    between them is one pitch less the wave's height ``d_h`` and one slit width (docs/model.md §4.3).
    """
    return pitch(d_s, d_g) - np.asarray(d_h, dtype=float) - np.asarray(d_s, dtype=float)

def cut_arc(R_o, beta):
    """Arc of the cut region on the outer surface ``(2π - β) R_o`` (mm; docs/model.md §4.1)."""
    return (TWO_PI - np.asarray(beta, dtype=float)) * np.asarray(R_o, dtype=float)

def spine_arc(R_i, beta):
    """Spine arc on the inner surface ``β R_i`` (mm), the narrower side of the spine."""
    return np.asarray(beta, dtype=float) * np.asarray(R_i, dtype=float)

def coupling_residual(R_o, beta, l_s, d_h, theta_s, n):
    """First coupling equation's residual ``n (2 l_s - 2 d_h/tan θ_s) - (2π - β) R_o`` (mm).

    Paper Eq. coupling, 1st line (docs/model.md §5): ``n`` periods fill the cut region.
    """
    return np.asarray(n, dtype=float) * period(l_s, d_h, theta_s) - cut_arc(R_o, beta)

def pitch_residual(N, d_s, d_g, L):
    """Second coupling equation's residual ``N (d_s + d_g) - L`` (mm; paper Eq. coupling, 2nd line)."""
    return np.asarray(N, dtype=float) * pitch(d_s, d_g) - np.asarray(L, dtype=float)
