"""Tube materials as a shop buys them: alloy and temper, modulus and elastic-strain limit (docs/model.md §9).

A patterned tube bends on its spine, so what matters is how far the spine fibre may strain and
still spring back: for stainless steel the 0.2 % proof stress over the modulus, ``σ_0.2 / E``;
for superelastic nitinol the recoverable strain of its plateau.  Both depend on the **temper**
far more than on the alloy: small-bore 304 tubing ("hypodermic" or needle tubing) is drawn
through dies and sold as drawn, hard; annealed tube is the exception one orders specially.

Each entry says which figure comes from where.  A standard's figure is its *minimum*; a figure
called *typical* is a catalogue value for the temper, not a guaranteed one.  A design whose
feasibility hangs on these numbers should carry the tube supplier's certificate values as its
own ``[materials.NAME]`` table (``E`` in MPa, ``strain_limit`` dimensionless).

Built-in names
--------------
``SS304``            304 stainless, hard-drawn (as drawn / full hard): what "raw 304 stainless
                     steel tubes" of 1.7 mm OD and 0.1 mm wall are when they arrive; the paper's
                     material and the default of the embedded design.
``SS304-annealed``   the same tube solution-annealed (soft): the exception.
``SS304-spring``     304 drawn to spring temper (harder than full hard).
``NiTi``             superelastic nitinol tube (austenitic at body/room temperature).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from collections.abc import Mapping

__all__ = ["Material", "MATERIALS", "DEFAULT_MATERIAL", "elastic_strain"]


@dataclass(frozen=True, slots=True)
class Material:
    """A tube material (docs/model.md §9).

    Parameters
    ----------
    name : str
    E : float, MPa (= N/mm²) — Young's modulus.
    strain_limit : float — recoverable (elastic or superelastic) strain, dimensionless.
    description : str — temper and where each number comes from.
    density : float, kg/m³ — for the tubes' weight in the rod model (docs/model.md §3.7);
        ``None`` when not given (gravity on the tubes then cannot be applied).
    """

    name: str
    E: float
    strain_limit: float
    description: str = ""
    density: float | None = None


def elastic_strain(proof_stress: float, E: float) -> float:
    """Elastic-strain limit ``σ_0.2 / E`` of a metal that yields (dimensionless; MPa / MPa)."""
    return proof_stress / E


#: Young's modulus of 304 stainless (MPa): 193 GPa, the handbook value for the annealed alloy
#: (ASM / AISI data).  Cold drawing lowers it by a few per cent at most; it is used for every
#: temper (typical).
E_304 = 193_000.0

#: Densities (kg/m³, typical handbook values; not in the descriptions, which the drawings print):
#: 304 stainless 8.00 g/cm³; superelastic NiTi 6.45 g/cm³ (below, in its entry).
RHO_304 = 8000.0

#: 0.2 % proof stresses (MPa) of the 304 tempers; see each entry's description for the source.
PROOF_304 = MappingProxyType({
    "annealed": 205.0,     # ASTM A213 / A249, TP304 annealed tube: 0.2 % proof ≥ 205 MPa (30 ksi), UTS ≥ 515 MPa
    "hard-drawn": 760.0,   # typical full-hard tube: ≥ 110 ksi (760 MPa) proof at ≥ 140 ksi UTS
    "spring": 965.0,       # typical spring temper: ≥ 140 ksi (965 MPa), the ASTM A666 full-hard minimum of 301 strip
})

#: Built-in materials.  Figures are a standard's minimum or a temper's typical catalogue value
#: (each description says which), not certificates.
MATERIALS: Mapping[str, Material] = MappingProxyType(
    {
        "SS304": Material(
            "SS304", E_304, elastic_strain(PROOF_304["hard-drawn"], E_304),
            "304 stainless tube, hard-drawn (as drawn / full hard), the temper small-bore 304 tubing ships in "
            "(ASTM A908 needle tubing is furnished hard-drawn): E 193 GPa (handbook, typical); 0.2 % proof "
            "≈ 760 MPa (110 ksi, typical minimum quoted for full-hard tube at ≥ 140 ksi UTS) → elastic strain "
            "≈ 0.39 %",
            RHO_304,
        ),
        "SS304-annealed": Material(
            "SS304-annealed", E_304, elastic_strain(PROOF_304["annealed"], E_304),
            "304 stainless tube, solution-annealed (soft; ordered specially): E 193 GPa (handbook, typical); "
            "0.2 % proof ≥ 205 MPa (30 ksi; ASTM A213 / A249 minimum for annealed TP304 tube, UTS ≥ 515 MPa) "
            "→ elastic strain ≈ 0.11 %",
            RHO_304,
        ),
        "SS304-spring": Material(
            "SS304-spring", E_304, elastic_strain(PROOF_304["spring"], E_304),
            "304 stainless tube, spring temper (drawn harder than full hard): E 193 GPa (handbook, typical); "
            "0.2 % proof ≈ 965 MPa (140 ksi, typical; the ASTM A666 full-hard minimum for 301 strip) → "
            "elastic strain ≈ 0.50 %",
            RHO_304,
        ),
        "NiTi": Material(
            "NiTi", 75_000.0, 0.06,
            "superelastic nitinol tube (alloy per ASTM F2063, which sets composition and transformation, not "
            "strain): austenite E ≈ 75 GPa (typical, 70–80 GPa quoted); recoverable strain 6 % (typical of "
            "manufacturers' superelastic tube data, which quote 6–8 %; the lower figure is used)",
            6450.0,
        ),
    }
)

#: The embedded paper design's material: the paper's "raw 304 stainless steel tubes" (as drawn).
DEFAULT_MATERIAL = "SS304"
