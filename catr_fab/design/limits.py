"""Plausibility limits: the sizes a continuum-robot tube laser could ever see (docs/model.md §8).

These are not design rules of the paper (Table I and the physical rules are in
:mod:`catr_fab.design.model`) and cannot be waived.  They catch a slip of units or of the keyboard
(``od = 1.7e3`` typed in µm, ``N = 600000`` for ``60``, a stroke in µm) at load, with one line
naming the field, the value and the limit, before a number far outside anything buildable reaches
arrays, meshes and solvers sized by it.  Each limit is generous by an order of magnitude or more
over the largest real case, so that no design a laser could cut is refused.
"""

from __future__ import annotations

import math

__all__ = [
    "DIAMETER_MAX",
    "SLIT_FEATURE_MAX",
    "LENGTH_MAX",
    "SIZE_MIN",
    "N_MAX",
    "ROTATION_MAX",
    "MODULUS_MAX",
    "DENSITY_MAX",
]

#: Largest tube diameter (mm), also the bound of ``rules.radial_gap`` and ``rules.min_feature``:
#: continuum and concentric-tube robots use 0.3–12 mm tubes (a laparoscopic port is 5–12 mm) and
#: the chucks of tube-cutting lasers for medical tubing hold at most about 50 mm.
DIAMETER_MAX = 50.0

#: Largest slit dimension ``l_s``, ``d_s`` or ``d_h`` (mm): the circumference of the largest tube,
#: π · DIAMETER_MAX ≈ 157 mm; a tenon, a slit width or a dovetail rise larger than the tube's
#: circumference cannot be cut on it.
SLIT_FEATURE_MAX = math.pi * DIAMETER_MAX

#: Largest length (mm): the patterned length, base, tip and compliant lengths, the gap ``d_g``,
#: and each end of the stroke and translation ranges.  10 m is beyond any tube stock a tube laser
#: loads (3–6 m bars) and any continuum robot (endoscopes ≤ 2 m).
LENGTH_MAX = 10_000.0

#: Smallest positive dimension (mm; 1 µm): diameters, slit dimensions and the patterned length.
#: A fibre laser's kerf is 10–25 µm, so nothing below 1 µm can be cut; a smaller number is a
#: slip of units (metres typed for millimetres: 0.0317 mm written as 3.17e-5).
SIZE_MIN = 1e-3

#: Largest number of slits ``N`` on one tube: the longest tube (LENGTH_MAX) at the finest pitch a
#: fibre laser can cut (≈ 0.1 mm: a 20 µm slit beside an 80 µm bar) holds 100 000.  The paper
#: cuts 60 and 74, Table I stops at 1000 (waivable); run time and mesh size grow with N.
N_MAX = 100_000

#: Largest magnitude of either end of a segment's ``rotation`` range (rad): ``θ_M`` is the angle
#: of the base rotation and its range spans at most one turn, so its ends lie in ``[-2π, 2π]``.
ROTATION_MAX = 2.0 * math.pi

#: Largest Young's modulus of a material (MPa): diamond's ≈ 1.2 × 10⁶ MPa (1 200 GPa), the
#: stiffest solid known; a larger number is a modulus typed in Pa (193e9 for 193 GPa).
MODULUS_MAX = 1.2e6

#: Densest element, osmium, 22,590 kg/m³: a tube material's density above it is a typo (a
#: value in kg/mm³ or g/cm³ read as kg/m³ errs the other way and is caught by being tiny only
#: when it weighs on a result: the rod model's gravity, docs/model.md §3.7).
DENSITY_MAX = 22_590.0
