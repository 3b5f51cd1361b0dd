"""Named numerical tolerances, each with the reason for its value (STYLE: named tolerances).

They are passed explicitly to the functions that use them; nothing mutates them globally.
"""

from __future__ import annotations

__all__ = [
    "SMALL_ANGLE",
    "COUPLING_REL",
    "PITCH_REL",
    "CLOSURE_REL",
    "RADIAL_GAP_MIN",
    "MIN_FEATURE",
    "GEOMETRY_ABS",
]

#: Below this bending angle (rad) the arc formulas switch to their series; the series to the
#: orders used are exact to double precision there, and the closed forms lose digits below it.
SMALL_ANGLE = 1e-4

#: Relative mismatch of the slit coupling equation ``(2 l_s - 2 d_h/tan θ_s) n = (2π-β) R_o``
#: tolerated before a warning: 1e-3 of the cut arc is ≈ 5 µm on the paper's tubes, the order of
#: a fibre laser's kerf tolerance.  The paper's own design leaves -0.18 µm (3.7e-5).
COUPLING_REL = 1e-3

#: Relative mismatch of ``N (d_s + d_g) = L`` tolerated before a warning (SPEC §1: Table III
#: satisfies it to better than 0.1 %).
PITCH_REL = 1e-3

#: Relative mismatch of the closure ``N_o d_s^o / cos θ_s^o = N_i d_s^i`` tolerated before a
#: warning; with N rounded to an integer (SPEC §4) the paper's pairs miss it by ≈ 1 %, so the
#: threshold is set at 2 % to flag designs whose tubes lock at visibly different angles.
CLOSURE_REL = 2e-2

#: Minimum radial gap between nested tubes (mm): the paper's Assumption 2 and Section V (≥ 0.05).
RADIAL_GAP_MIN = 0.05

#: Smallest web, neck or spine a tube-laser shop will hold on 0.1 mm wall stainless (mm);
#: about twice a fibre laser's kerf on thin wall.
MIN_FEATURE = 0.02

#: Absolute tolerance for geometric identities in mm (1 nm): far below any manufacturing
#: tolerance, far above double-precision round-off on millimetre coordinates.
GEOMETRY_ABS = 1e-6
