"""Immutable design model: materials, slit parameters, tubes, segments, robot (docs/model.md §1, §8).

The objects are frozen dataclasses validated at construction by :func:`validate_robot`, which
returns *every* violated rule as a one-line message naming the field path, the value with its
unit and the rule (``segments[0].outer.slits.d_s = 0.08 mm: outside 0.03–0.06 mm (Table I)``).
Building a :class:`Robot` with a violated rule raises :class:`~catr_fab.errors.DesignError`.

Table I bounds and waivers
--------------------------
Table I of the paper bounds the slit parameters of the *optimiser's* design space.  The paper's
own Table III design leaves it (outer-tube ``theta_s`` = 64.4° and 62.4° > 60°).  A design file
may therefore waive a Table I bound for a named slit parameter with
``table1_waivers = ["theta_s"]`` inside that tube's ``[...slits]`` table.  A waived bound is
still checked, and a violation is reported by :func:`catr_fab.validation.design_checks.design_checks` as a
``warning`` (check id ``table1-bound``) instead of refusing the file.  Physical rules (positive
dimensions, ``0 < beta < 2π``, ``0 < theta_s < π/2``, nesting, ``N`` integer ≥ 1, ``n`` ∈ {1, 3, 5}) can
never be waived.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

from catr_fab import tolerances
from catr_fab.design import limits
from catr_fab.design.frozen import FrozenMap
from catr_fab.design.materials import MATERIALS, Material
from catr_fab.design.nesting import gap_too_small, radial_gap
from catr_fab.errors import DesignError

__all__ = [
    "Material",
    "MATERIALS",
    "Slits",
    "Tube",
    "Segment",
    "Rules",
    "Robot",
    "TABLE1_BOUNDS",
    "validate_robot",
    "table1_violations",
]

TWO_PI = 2.0 * math.pi


#: Table I bounds of the paper (mm and rad); ``beta``'s 0–2π is physical and not listed here.
TABLE1_BOUNDS: Mapping[str, tuple[float, float]] = MappingProxyType(
    {
        "N": (1, 1000),
        "n": (1, 5),
        "d_s": (0.03, 0.06),
        "d_h": (0.25, 0.3),
        "l_s": (0.1, 0.7),
        "d_g": (0.3, 0.6),
        "theta_s": (math.radians(25.0), math.radians(60.0)),
    }
)

_NAME_RE = re.compile(r"^[a-z0-9-]+$")


@dataclass(frozen=True, slots=True)
class Slits:
    """Tenon-mortise slit parameters of one tube (paper Table I/III; docs/model.md §4).

    beta : rad — central angle of the uncut spine.
    l_s : mm — tenon length (plateau of the dovetail wave).
    d_g : mm — gap between adjacent slits (material between slit bands, axially).
    N : int — number of slits along the pattern.
    n : int — tenon-mortise periods across one slit (odd).
    d_s : mm — slit width (perpendicular to the slit centreline).
    d_h : mm — height of the dovetail (axial rise of the centreline).
    theta_s : rad — flank angle of the tenon.
    table1_waivers : parameter names whose Table I bound is reported as a warning.
    """

    beta: float
    l_s: float
    d_g: float
    N: int
    n: int
    d_s: float
    d_h: float
    theta_s: float
    table1_waivers: tuple[str, ...] = ()

    # The formulas live in catr_fab.design.slit_geometry (their one home); these are accessors.  It is
    # imported when first used so that loading a design (and `catr-fab --help`) needs no numpy.
    @property
    def pitch(self) -> float:
        """Axial slit pitch ``d_s + d_g`` (mm; :func:`catr_fab.design.slit_geometry.pitch`)."""
        from catr_fab.design import slit_geometry

        return float(slit_geometry.pitch(self.d_s, self.d_g))

    @property
    def flank_run(self) -> float:
        """Undercut run of one flank ``a = d_h / tan θ_s`` (mm; :func:`catr_fab.design.slit_geometry.flank_run`)."""
        from catr_fab.design import slit_geometry

        return float(slit_geometry.flank_run(self.d_h, self.theta_s))

    @property
    def period(self) -> float:
        """One dovetail period ``2 l_s - 2a`` (mm; :func:`catr_fab.design.slit_geometry.period`)."""
        from catr_fab.design import slit_geometry

        return float(slit_geometry.period(self.l_s, self.d_h, self.theta_s))

    @property
    def neck(self) -> float:
        """Tenon neck on the centreline ``l_s - 2a`` (mm; :func:`catr_fab.design.slit_geometry.centreline_neck`)."""
        from catr_fab.design import slit_geometry

        return float(slit_geometry.centreline_neck(self.l_s, self.d_h, self.theta_s))

    @property
    def material_neck(self) -> float:
        """Neck left once the slit is cut ``l_s - 2a - d_s`` (mm; :func:`catr_fab.design.slit_geometry.material_neck`)."""
        from catr_fab.design import slit_geometry

        return float(slit_geometry.material_neck(self.l_s, self.d_h, self.theta_s, self.d_s))

    @property
    def web(self) -> float:
        """Thinnest material between neighbouring slits (mm; :func:`catr_fab.design.slit_geometry.web`)."""
        from catr_fab.design import slit_geometry

        return float(slit_geometry.web(self.d_s, self.d_g, self.d_h))


@dataclass(frozen=True, slots=True)
class Tube:
    """One patterned tube (docs/model.md §8 ``[segments.outer]`` / ``[segments.inner]``).

    od, id : mm — outer and inner diameter (formulas use radii ``R_o = od/2``, ``R_i = id/2``).
    material : Material.
    base_length : mm — uncut rigid section behind the pattern.
    tip_length : mm — uncut land at the tip for the weld.
    slits : Slits.
    """

    od: float
    id: float
    material: Material
    base_length: float
    tip_length: float
    slits: Slits

    @property
    def R_o(self) -> float:
        return self.od / 2.0

    @property
    def R_i(self) -> float:
        return self.id / 2.0


@dataclass(frozen=True, slots=True)
class Segment:
    """One CATR segment: an outer and an inner tube welded at the tip (docs/model.md §1, §8).

    length : mm — patterned (steerable) length ``L``, common to both tubes.
    stroke : (min, max) mm — push/pull range of ``D_p``.
    translation : (min, max) mm — range of the segment's advance ``q``.
    rotation : (min, max) rad — range of the base rotation ``theta_M``.
    compliant_length : mm — passive section behind the pattern (distal: 40).
    transmission_compliance : mm/N — axial give of the drive between motor and inner tube
        (lead screw, couplings), which the held actuator of the rod model yields by under its
        pair force (docs/model.md §3.7); default 0, a rigid drive.
    """

    name: str
    length: float
    stroke: tuple[float, float]
    translation: tuple[float, float]
    rotation: tuple[float, float]
    compliant_length: float
    outer: Tube
    inner: Tube
    transmission_compliance: float = 0.0

    def tube(self, which: str) -> Tube:
        """The ``"outer"`` or ``"inner"`` tube."""
        if which not in ("outer", "inner"):
            raise KeyError(which)
        return self.outer if which == "outer" else self.inner


@dataclass(frozen=True, slots=True)
class Rules:
    """Design-wide rule parameters (``[rules]`` in the design file; all optional).

    radial_gap : mm — minimum radial gap between nested tubes (default 0.05, paper Section V).
    min_feature : mm — smallest web, neck or spine the shop holds (default 0.02).
    """

    radial_gap: float = tolerances.RADIAL_GAP_MIN
    min_feature: float = tolerances.MIN_FEATURE


@dataclass(frozen=True, slots=True)
class Robot:
    """A whole design: one or more nested segments, proximal first (docs/model.md §8).

    Construction validates every rule and raises :class:`DesignError` listing all violations.
    """

    name: str
    segments: tuple[Segment, ...]
    rules: Rules = field(default_factory=Rules)
    materials: Mapping[str, Material] = field(default_factory=lambda: MATERIALS)

    def __post_init__(self) -> None:
        if not isinstance(self.materials, FrozenMap):
            object.__setattr__(self, "materials", FrozenMap(self.materials))
        problems = validate_robot(self)
        if problems:
            raise DesignError(problems)

    def segment(self, name: str) -> Segment:
        for seg in self.segments:
            if seg.name == name:
                return seg
        raise KeyError(name)

    def tubes(self):
        """Yield ``(segment, which, tube)`` for every tube, proximal outer first."""
        for seg in self.segments:
            yield seg, "outer", seg.outer
            yield seg, "inner", seg.inner


# ----------------------------------------------------------------------------------- rules


class _Range(str):
    """A ``[min, max]`` already formatted: shown as is, not quoted like a name."""


def _fmt(value, unit: str) -> str:
    if isinstance(value, _Range):
        return f"{value} {unit}".rstrip()
    if isinstance(value, float):
        text = f"{value:.6g}"
    else:
        text = repr(value) if isinstance(value, str) else str(value)
    if unit == "rad" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return f"{text} rad ({math.degrees(value):.4g}°)"
    return f"{text} {unit}".rstrip()


def _v(path: str, value, unit: str, rule: str) -> str:
    """One violation line: ``path = value unit: rule``."""
    return f"{path} = {_fmt(value, unit)}: {rule}"


def _bound_text(name: str, lo: float, hi: float) -> str:
    if name == "theta_s":
        return f"outside {math.degrees(lo):.4g}–{math.degrees(hi):.4g}° (Table I)"
    if name in ("N", "n"):
        return f"outside {lo:g}–{hi:g} (Table I)"
    return f"outside {lo:g}–{hi:g} mm (Table I)"


_SLIT_UNITS = {"beta": "rad", "l_s": "mm", "d_g": "mm", "N": "", "n": "", "d_s": "mm",
               "d_h": "mm", "theta_s": "rad"}


def table1_violations(slits: Slits, path: str) -> list[tuple[str, str]]:
    """Table I bound violations of one tube's slits as ``(parameter, message)`` pairs.

    Paper Table I; waived parameters are included too (the caller decides the level).
    """
    out = []
    for name, (lo, hi) in TABLE1_BOUNDS.items():
        value = getattr(slits, name)
        # A relative slack of 1e-9 keeps bounds that are typed exactly (0.06) from failing on
        # the float of a derived value (30/74 - 0.06).
        slack = 1e-9 * max(abs(lo), abs(hi))
        if value < lo - slack or value > hi + slack:
            out.append((name, _v(f"{path}.{name}", value, _SLIT_UNITS[name], _bound_text(name, lo, hi))))
    return out


def _shown_int(value):
    """An integer as a message shows it: a 400-digit slip is cut to its first digits and length."""
    text = str(value)
    return value if len(text) <= 15 else _Range(f"{text[:6]}…({len(text)} digits)")


def _validate_size(value: float, path: str, unit: str, hi: float, what: str, zero_ok: bool = False) -> list[str]:
    """Plausibility of a finite dimension: within :mod:`catr_fab.design.limits` (never waivable).

    ``zero_ok`` for lengths that may be 0 (base, tip and compliant lengths): no lower limit then;
    otherwise the value must be at least :data:`~catr_fab.design.limits.SIZE_MIN`.
    """
    if value > hi:
        rule = f"above {hi:g} {unit}, the plausible maximum of {what}"
    elif not zero_ok and value < limits.SIZE_MIN:
        rule = f"below {limits.SIZE_MIN:g} {unit}, the plausible minimum of {what}"
    else:
        return []
    return [_v(path, value, unit, rule + " (catr_fab.design.limits; a slip of units?)")]


#: Slit dimensions, their plausibility limit (mm) and what they are, in the order they are
#: checked: d_s first, so that the first line names it when a derived d_g = L/N - d_s is off too.
_SLIT_SIZES = (("d_s", limits.SLIT_FEATURE_MAX, "a slit width"), ("d_h", limits.SLIT_FEATURE_MAX, "a dovetail height"),
               ("l_s", limits.SLIT_FEATURE_MAX, "a tenon length"), ("d_g", limits.LENGTH_MAX, "a gap between slits"))


def _validate_slits(s: Slits, path: str) -> list[str]:
    p: list[str] = []
    # N and n first: a derived d_g (L/N - d_s) is only meaningful once N is, so the first line
    # of the error names the cause.
    if isinstance(s.N, bool) or not isinstance(s.N, int) or s.N < 1:
        p.append(_v(f"{path}.N", s.N, "", "must be an integer ≥ 1 (round it; docs/model.md §4.4)"))
    elif s.N > limits.N_MAX:
        p.append(_v(f"{path}.N", _shown_int(s.N), "",
                    f"above {limits.N_MAX}, the plausible number of slits on one tube (catr_fab.design.limits)"))
    # n ∈ {1, 3, 5} is a hard rule (docs/model.md §4.2: "odd, 1–5"), not a waivable Table I bound.
    if isinstance(s.n, bool) or not isinstance(s.n, int) or s.n not in (1, 3, 5):
        p.append(_v(f"{path}.n", _shown_int(s.n) if isinstance(s.n, int) else s.n, "",
                    "must be an odd integer 1, 3 or 5 (Table I)"))
    for name, hi, what in _SLIT_SIZES:
        value = getattr(s, name)
        if not (value > 0 and math.isfinite(value)):
            p.append(_v(f"{path}.{name}", value, "mm", "must be a positive finite length"))
        else:
            p += _validate_size(value, f"{path}.{name}", "mm", hi, what)
    if not (0.0 < s.beta < TWO_PI):
        p.append(_v(f"{path}.beta", s.beta, "rad",
                    "must lie strictly between 0 (no spine) and 2π (no cut)"))
    if not (0.0 < s.theta_s < math.pi / 2):
        p.append(_v(f"{path}.theta_s", s.theta_s, "rad", "must lie strictly between 0 and π/2"))
    for name in s.table1_waivers:
        if name not in TABLE1_BOUNDS:
            p.append(_v(f"{path}.table1_waivers", name, "",
                        f"unknown parameter; Table I bounds exist for {', '.join(TABLE1_BOUNDS)}"))
    if not p:
        for name, message in table1_violations(s, path):
            if name not in s.table1_waivers:
                p.append(message + f"; waive with table1_waivers = [\"{name}\"] to reproduce a published design")
    return p


def _validate_material(m: Material, path: str) -> list[str]:
    """A tube's material: ``0 < E ≤`` :data:`~catr_fab.design.limits.MODULUS_MAX`, ``0 < strain_limit < 0.2``.

    The loader checks every ``[materials.NAME]`` the same way; this covers a :class:`Material`
    built in Python.
    """
    p: list[str] = []
    if not (0.0 < m.E <= limits.MODULUS_MAX):
        p.append(_v(f"{path}.E", m.E, "MPa", f"must be a positive Young's modulus ≤ {limits.MODULUS_MAX:g} MPa "
                                               "(diamond's; catr_fab.design.limits)"))
    if not (0.0 < m.strain_limit < 0.2):
        p.append(_v(f"{path}.strain_limit", m.strain_limit, "", "must lie in (0, 0.2) (dimensionless strain, not %)"))
    return p


def _validate_non_negative(value, path: str, maximum: float, what: str) -> list[str]:
    """A length that may be zero: non-negative, finite and plausible (mm)."""
    if not (value >= 0 and math.isfinite(value)):
        return [_v(path, value, "mm", "must be a non-negative finite length")]
    return _validate_size(value, path, "mm", maximum, what, zero_ok=True)


def _validate_tube(t: Tube, path: str) -> list[str]:
    p: list[str] = []
    ok = True
    for name in ("od", "id"):
        value = getattr(t, name)
        if not (value > 0 and math.isfinite(value)):
            p.append(_v(f"{path}.{name}", value, "mm", "must be a positive finite diameter"))
            ok = False
        else:
            p += _validate_size(value, f"{path}.{name}", "mm", limits.DIAMETER_MAX, "a tube diameter")
    if ok and not t.id < t.od:
        p.append(_v(f"{path}.id", t.id, "mm", f"must be smaller than od = {t.od:g} mm"))
    for name in ("base_length", "tip_length"):
        p += _validate_non_negative(getattr(t, name), f"{path}.{name}", limits.LENGTH_MAX, "a length")
    p += _validate_material(t.material, f"{path}.material")
    p += _validate_slits(t.slits, f"{path}.slits")
    return p


def _validate_range(value, path: str, unit: str, limit: float, limit_text: str) -> list[str]:
    """``[min, max]`` finite, ordered, and both ends within ``±limit`` (catr_fab.design.limits)."""
    lo, hi = value
    shown = _Range(f"[{lo:g}, {hi:g}]")
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        return [_v(path, shown, unit, "must be [min, max] with finite min ≤ max")]
    # 1e-9 relative: the written 6.283185307179586 is 2π to the last bit, but a derived bound may not be.
    if max(-lo, hi) > limit * (1.0 + 1e-9):
        return [_v(path, shown, unit, f"ends must lie within ±{limit_text}, the plausible range "
                                      "(catr_fab.design.limits)")]
    return []


def _validate_segment(seg: Segment, path: str, rules: Rules) -> list[str]:
    p: list[str] = []
    if not _NAME_RE.match(seg.name):
        p.append(_v(f"{path}.name", seg.name, "", "must match [a-z0-9-]+ (used in file names)"))
    if not (seg.length > 0 and math.isfinite(seg.length)):
        p.append(_v(f"{path}.length", seg.length, "mm", "must be a positive finite length"))
    else:
        p += _validate_size(seg.length, f"{path}.length", "mm", limits.LENGTH_MAX, "a patterned length")
    length_text = f"{limits.LENGTH_MAX:g} mm"
    p += _validate_range(seg.stroke, f"{path}.stroke", "mm", limits.LENGTH_MAX, length_text)
    p += _validate_range(seg.translation, f"{path}.translation", "mm", limits.LENGTH_MAX, length_text)
    p += _validate_range(seg.rotation, f"{path}.rotation", "rad", limits.ROTATION_MAX, "2π rad (one turn)")
    if not p:
        lo, hi = seg.stroke
        if not lo <= 0.0 <= hi:
            p.append(_v(f"{path}.stroke", _Range(f"[{lo:g}, {hi:g}]"), "mm", "must contain 0 (the straight rest state)"))
        if max(-lo, hi) >= seg.length:
            p.append(_v(f"{path}.stroke", _Range(f"[{lo:g}, {hi:g}]"), "mm",
                        f"|D_p| must stay below the patterned length {seg.length:g} mm (Eq. 1)"))
        rlo, rhi = seg.rotation
        if rhi - rlo > TWO_PI + 1e-9:
            p.append(_v(f"{path}.rotation", _Range(f"[{rlo:g}, {rhi:g}]"), "rad", "must span at most 2π"))
    if not (seg.compliant_length >= 0 and math.isfinite(seg.compliant_length)):
        p.append(_v(f"{path}.compliant_length", seg.compliant_length, "mm", "must be a non-negative finite length"))
    else:
        p += _validate_size(seg.compliant_length, f"{path}.compliant_length", "mm", limits.LENGTH_MAX, "a length",
                            zero_ok=True)
    c_t = seg.transmission_compliance
    if not (c_t >= 0 and math.isfinite(c_t)):
        p.append(_v(f"{path}.transmission_compliance", c_t, "mm/N", "must be a non-negative finite compliance"))
    p += _validate_tube(seg.outer, f"{path}.outer")
    p += _validate_tube(seg.inner, f"{path}.inner")
    o, i = seg.outer, seg.inner
    if o.id > 0 and i.od > 0:
        gap = radial_gap(o.id, i.od)
        if gap_too_small(gap, rules.radial_gap):
            p.append(_v(f"{path}.inner.od", i.od, "mm",
                        f"radial gap to the outer tube (id {o.id:g} mm) is {gap:.4g} mm, "
                        f"below the minimum {rules.radial_gap:g} mm (rules.radial_gap)"))
    return p


def validate_robot(robot: Robot) -> list[str]:
    """Every violated rule of a robot design, as one-line messages (empty when valid).

    Rules: docs/model.md §8.1 — positive dimensions, ``id < od``, tubes of a segment nest
    with a radial gap ≥ ``rules.radial_gap``, segments nest (distal outer OD fits inside the
    proximal inner ID with the same gap), ``n`` odd 1..5, ``N`` integer ≥ 1, Table I bounds
    (unless waived), material known; and the plausibility limits of
    :mod:`catr_fab.design.limits` (sizes a tube laser could ever see; never waivable).
    """
    p: list[str] = []
    if not _NAME_RE.match(robot.name or ""):
        p.append(_v("name", robot.name, "", "must match [a-z0-9-]+ (it names the output folder)"))
    r = robot.rules
    for name in ("radial_gap", "min_feature"):
        p += _validate_non_negative(getattr(r, name), f"rules.{name}", limits.DIAMETER_MAX, "a rule length")
    if not robot.segments:
        p.append("segments = []: a design needs at least one [[segments]] block")
    elif len(robot.segments) > 2:
        p.append(f"segments = {len(robot.segments)} blocks: catr_fab models one or two segments "
                 "(the paper's kinematics and the docs/model.md §8 actuation columns q_p…thetaM_d)")
    seen = set()
    for k, seg in enumerate(robot.segments):
        if seg.name in seen:
            p.append(_v(f"segments[{k}].name", seg.name, "", "duplicates an earlier segment's name"))
        seen.add(seg.name)
        p += _validate_segment(seg, f"segments[{k}]", r)
    for k in range(1, len(robot.segments)):
        prox, dist = robot.segments[k - 1], robot.segments[k]
        if prox.inner.id > 0 and dist.outer.od > 0:
            gap = radial_gap(prox.inner.id, dist.outer.od)
            if gap_too_small(gap, r.radial_gap):
                p.append(_v(f"segments[{k}].outer.od", dist.outer.od, "mm",
                            f"must pass through segments[{k-1}].inner (id {prox.inner.id:g} mm) with a radial "
                            f"gap ≥ {r.radial_gap:g} mm, the gap is {gap:.4g} mm"))
    return p
