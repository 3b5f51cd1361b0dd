"""Load a design TOML file into an immutable :class:`~catr_fab.design.model.Robot` (docs/model.md §8).

Every problem is collected, not just the first: unknown keys (a typo must not pass silently),
missing keys, wrong types, then the design rules of :func:`catr_fab.design.model.validate_robot`.
They are raised together as one :class:`~catr_fab.errors.DesignError` whose message is one line.

``d_g`` is optional: when omitted it is derived as ``L/N - d_s`` so that ``N (d_s + d_g) = L``
holds exactly (docs/model.md §4, §8).
"""

from __future__ import annotations


import math
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from catr_fab.design import limits
from catr_fab.design.model import MATERIALS, Material, Robot, Rules, Segment, Slits, Tube
from catr_fab.io.textfile import read_user_text
from catr_fab.errors import DesignError

__all__ = ["load_design", "loads_design", "default_design_text", "DEFAULT_DESIGN_NAME", "dumps_design", "toml_value"]

DEFAULT_DESIGN_NAME = "paper-dual-segment"

_TOP = {"name", "segments", "rules", "materials"}
_SEGMENT = {"name", "length", "stroke", "translation", "rotation", "compliant_length", "transmission_compliance",
            "outer", "inner"}
_TUBE = {"od", "id", "material", "base_length", "tip_length", "slits"}
_SLITS = {"beta", "l_s", "d_g", "N", "n", "d_s", "d_h", "theta_s", "table1_waivers"}
_RULES = {"radial_gap", "min_feature"}
_MATERIAL = {"E", "strain_limit", "density", "description"}

_SEGMENT_DEFAULTS = {"translation": [0.0, 0.0], "rotation": [0.0, 2.0 * math.pi], "compliant_length": 0.0}
_TUBE_DEFAULTS = {"base_length": 20.0, "tip_length": 1.0}


def default_design_text() -> str:
    """The embedded default design (the paper's Table II/III design), as TOML text."""
    return resources.files("catr_fab").joinpath(f"designs/{DEFAULT_DESIGN_NAME}.toml").read_text("utf-8")


def load_design(path: str | Path | None = None) -> Robot:
    """Load a design file; ``None`` loads the embedded default design.

    Raises
    ------
    InputError
        The file cannot be read.
    DesignError
        The file is not valid TOML or breaks a rule (message names field, value and rule).
    """
    if path is None:
        return loads_design(default_design_text(), source=f"<embedded {DEFAULT_DESIGN_NAME}>")
    p = Path(path)
    text = read_user_text(p, "design")
    return loads_design(text, source=str(p))


class _Collector:
    def __init__(self) -> None:
        self.problems: list[str] = []

    def add(self, message: str) -> None:
        self.problems.append(message)

    def table(self, data: Any, path: str, allowed: set[str], required: set[str]) -> dict | None:
        if not isinstance(data, dict):
            self.add(f"{path} = {_show(data)}: must be a table")
            return None
        for key in sorted(set(data) - allowed):
            self.add(f"{path}.{_key(key)} = {_show(data[key])}: unknown key (allowed: {', '.join(sorted(allowed))})")
        for key in sorted(required - set(data)):
            self.add(f"{path}.{key}: missing (required)")
        return data

    def number(self, data: dict, key: str, path: str, unit: str, default=None) -> float:
        if key not in data:
            return math.nan if default is None else float(default)
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.add(f"{path}.{key} = {_show(value)}: must be a number in {unit}")
            return math.nan
        return self._float(value, f"{path}.{key}", unit)

    def _float(self, value: float, path: str, unit: str) -> float:
        # A TOML integer has no size limit in tomllib; one past 1.8e308 does not fit a float.
        try:
            return float(value)
        except OverflowError:
            self.add(f"{path} = {_show(value)}: too large for a number in {unit}")
            return math.nan

    def integer(self, data: dict, key: str, path: str) -> int:
        if key not in data:
            return -1
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.add(f"{path}.{key} = {_show(value)}: must be an integer")
            return -1
        if isinstance(value, float):
            hint = f" (round it: {value:g} → {round(value)}, docs/model.md §4.4)" if math.isfinite(value) else ""
            self.add(f"{path}.{key} = {value:g}: must be an integer{hint}")
            return -1
        return int(value)  # its size is a rule of the model (catr_fab.design.limits.N_MAX)

    def pair(self, data: dict, key: str, path: str, unit: str, default=None) -> tuple[float, float]:
        value = data.get(key, default)
        if value is None:
            return (math.nan, math.nan)
        if (not isinstance(value, list) or len(value) != 2
                or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in value)):
            self.add(f"{path}.{key} = {_show(value)}: must be [min, max] in {unit}")
            return (math.nan, math.nan)
        return (self._float(value[0], f"{path}.{key}[0]", unit), self._float(value[1], f"{path}.{key}[1]", unit))

    def string(self, data: dict, key: str, path: str) -> str:
        value = data.get(key)
        if value is None:
            return ""
        if not isinstance(value, str):
            self.add(f"{path}.{key} = {_show(value)}: must be a string")
            return ""
        return value


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(key: str) -> str:
    """A key as TOML would spell it: quoted (escapes visible) unless bare, so a message stays one line."""
    return key if _BARE_KEY.match(key) else _toml_value(key)


def _show(value: Any) -> str:
    text = repr(value) if isinstance(value, str) else str(value)
    if isinstance(value, dict):
        text = "{…}"
    return text if len(text) <= 40 else text[:37] + "…"


def _materials(data: Any, c: _Collector) -> dict[str, Material]:
    table = dict(MATERIALS)
    if data is None:
        return table
    if not isinstance(data, dict):
        c.add(f"materials = {_show(data)}: must be a table of [materials.NAME] tables")
        return table
    for name, entry in data.items():
        path = f"materials.{_key(name)}"
        entry = c.table(entry, path, _MATERIAL, {"E", "strain_limit"})
        if entry is None:
            continue
        E = c.number(entry, "E", path, "MPa")
        eps = c.number(entry, "strain_limit", path, "(dimensionless)")
        if not (0 < E <= limits.MODULUS_MAX):
            c.add(f"{path}.E = {E:g} MPa: must be a positive Young's modulus ≤ {limits.MODULUS_MAX:g} MPa "
                  "(diamond's; catr_fab.design.limits)")
        if not (0 < eps < 0.2):
            c.add(f"{path}.strain_limit = {eps:g}: must lie in (0, 0.2) (dimensionless strain, not %)")
        density = c.number(entry, "density", path, "kg/m³", None) if "density" in entry else None
        if density is not None and not (0 < density <= limits.DENSITY_MAX):
            c.add(f"{path}.density = {density:g} kg/m³: must be a positive density ≤ {limits.DENSITY_MAX:g} kg/m³ "
                  "(osmium's; catr_fab.design.limits)")
            density = None
        table[name] = Material(name, E, eps, c.string(entry, "description", path), density)
    return table


def _slits(data: Any, path: str, length: float, c: _Collector) -> Slits | None:
    d = c.table(data, path, _SLITS, _SLITS - {"d_g", "table1_waivers"})
    if d is None:
        return None
    N = c.integer(d, "N", path)
    n = c.integer(d, "n", path)
    d_s = c.number(d, "d_s", path, "mm")
    if "d_g" in d:
        d_g = c.number(d, "d_g", path, "mm")
    else:
        # Derived only from a plausible N, L and d_s: otherwise the model names the bad one
        # itself, where "N leaves no gap" would blame N (and L/N overflows past 1.8e308).
        plausible = 1 <= N <= limits.N_MAX and 0 < length < math.inf and 0 < d_s <= limits.SLIT_FEATURE_MAX
        d_g = length / N - d_s if plausible else math.nan
        if plausible and d_g <= 0:
            # The user did not write d_g: name the N that made it impossible.
            c.add(f"{path}.N = {N}: leaves no gap between slits, d_g = L/N - d_s = {d_g:.4g} mm ≤ 0 "
                  f"(d_g omitted, so derived; docs/model.md §8)")
    waivers = d.get("table1_waivers", [])
    if not isinstance(waivers, list) or not all(isinstance(w, str) for w in waivers):
        c.add(f"{path}.table1_waivers = {_show(waivers)}: must be a list of parameter names")
        waivers = []
    return Slits(
        beta=c.number(d, "beta", path, "rad"),
        l_s=c.number(d, "l_s", path, "mm"),
        d_g=d_g,
        N=N,
        n=n,
        d_s=d_s,
        d_h=c.number(d, "d_h", path, "mm"),
        theta_s=c.number(d, "theta_s", path, "rad"),
        table1_waivers=tuple(waivers),
    )


def _tube(data: Any, path: str, length: float, materials: dict, c: _Collector) -> Tube | None:
    d = c.table(data, path, _TUBE, {"od", "id", "material", "slits"})
    if d is None:
        return None
    mat_name = c.string(d, "material", path)
    material = materials.get(mat_name)
    if material is None and "material" in d and isinstance(d["material"], str):
        c.add(f"{path}.material = {mat_name!r}: unknown material (known: {', '.join(sorted(materials))}; "
              f"add one with [materials.NAME])")
    slits = _slits(d.get("slits"), f"{path}.slits", length, c) if "slits" in d else None
    if material is None or slits is None:
        return None
    return Tube(
        od=c.number(d, "od", path, "mm"),
        id=c.number(d, "id", path, "mm"),
        material=material,
        base_length=c.number(d, "base_length", path, "mm", _TUBE_DEFAULTS["base_length"]),
        tip_length=c.number(d, "tip_length", path, "mm", _TUBE_DEFAULTS["tip_length"]),
        slits=slits,
    )


def _segment(data: Any, path: str, materials: dict, c: _Collector) -> Segment | None:
    d = c.table(data, path, _SEGMENT, {"name", "length", "stroke", "outer", "inner"})
    if d is None:
        return None
    length = c.number(d, "length", path, "mm")
    outer = _tube(d["outer"], f"{path}.outer", length, materials, c) if "outer" in d else None
    inner = _tube(d["inner"], f"{path}.inner", length, materials, c) if "inner" in d else None
    if outer is None or inner is None:
        return None
    return Segment(
        name=c.string(d, "name", path),
        length=length,
        stroke=c.pair(d, "stroke", path, "mm"),
        translation=c.pair(d, "translation", path, "mm", _SEGMENT_DEFAULTS["translation"]),
        rotation=c.pair(d, "rotation", path, "rad", _SEGMENT_DEFAULTS["rotation"]),
        compliant_length=c.number(d, "compliant_length", path, "mm", _SEGMENT_DEFAULTS["compliant_length"]),
        outer=outer,
        inner=inner,
        transmission_compliance=c.number(d, "transmission_compliance", path, "mm/N", 0.0),
    )


def loads_design(text: str, source: str = "<design>") -> Robot:
    """Parse design TOML text into a validated :class:`Robot` (docs/model.md §8)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"{source}: not valid TOML: {exc}") from None
    c = _Collector()
    c.table(data, "design", _TOP, {"name", "segments"})
    # Top-level keys are reported without the "design." prefix: rewrite the collector's lines.
    c.problems = [m.replace("design.", "", 1) if m.startswith("design.") else m for m in c.problems]
    materials = _materials(data.get("materials"), c)
    rules_data = data.get("rules", {})
    rules = Rules()
    if c.table(rules_data, "rules", _RULES, set()) is not None:
        rules = Rules(
            radial_gap=c.number(rules_data, "radial_gap", "rules", "mm", rules.radial_gap),
            min_feature=c.number(rules_data, "min_feature", "rules", "mm", rules.min_feature),
        )
    segs_data = data.get("segments", [])
    segments = []
    if not isinstance(segs_data, list):
        c.add(f"segments = {_show(segs_data)}: must be an array of [[segments]] tables")
        segs_data = []
    for k, s in enumerate(segs_data):
        seg = _segment(s, f"segments[{k}]", materials, c)
        if seg is not None:
            segments.append(seg)
    name = data.get("name", "")
    if not isinstance(name, str):
        c.add(f"name = {_show(name)}: must be a string matching [a-z0-9-]+")
        name = "invalid"
    if c.problems:
        raise DesignError(c.problems)
    if not segments and "segments" in data:
        raise DesignError("segments = []: a design needs at least one [[segments]] block")
    return Robot(name=name, segments=tuple(segments), rules=rules, materials=materials)


_ESCAPES = {"\n": "\\n", "\t": "\\t", "\r": "\\r", "\b": "\\b", "\f": "\\f"}


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        # TOML basic string: escape backslash, quote and every control character (a raw newline
        # or tab in a description would otherwise make the written file unreadable).
        out = []
        for ch in value:
            if ch in ('"', "\\"):
                out.append("\\" + ch)
            elif ch in _ESCAPES:
                out.append(_ESCAPES[ch])
            elif ord(ch) < 0x20 or ord(ch) == 0x7F:
                out.append(f"\\u{ord(ch):04X}")
            else:
                out.append(ch)
        return '"' + "".join(out) + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(type(value))


#: A value (bool, int, float, str or a list of them) as TOML text, for the other TOML writers.
toml_value = _toml_value


def dumps_design(robot: Robot) -> str:
    """Serialise a robot as design TOML that :func:`loads_design` reads back to an equal robot.

    Floats are written with ``repr`` (shortest round-trip form), so the text is deterministic.
    """
    lines = [f"name = {_toml_value(robot.name)}", ""]
    custom = {k: m for k, m in robot.materials.items() if MATERIALS.get(k) != m}
    if robot.rules != Rules():
        lines += ["[rules]", f"radial_gap = {robot.rules.radial_gap!r}",
                  f"min_feature = {robot.rules.min_feature!r}", ""]
    for key, m in sorted(custom.items()):
        lines += [f"[materials.{_key(key)}]", f"E = {m.E!r}", f"strain_limit = {m.strain_limit!r}"]
        lines += [f"density = {m.density!r}"] if m.density is not None else []
        lines += [f"description = {_toml_value(m.description)}", ""]
    for seg in robot.segments:
        lines += ["[[segments]]", f"name = {_toml_value(seg.name)}", f"length = {seg.length!r}",
                  f"stroke = {_toml_value(seg.stroke)}", f"translation = {_toml_value(seg.translation)}",
                  f"rotation = {_toml_value(seg.rotation)}", f"compliant_length = {seg.compliant_length!r}"]
        if seg.transmission_compliance:  # written only when set, so older designs keep their bytes
            lines += [f"transmission_compliance = {seg.transmission_compliance!r}"]
        lines += [""]
        for which in ("outer", "inner"):
            t = seg.tube(which)
            s = t.slits
            lines += [f"[segments.{which}]", f"od = {t.od!r}", f"id = {t.id!r}",
                      f"material = {_toml_value(t.material.name)}", f"base_length = {t.base_length!r}",
                      f"tip_length = {t.tip_length!r}", "",
                      f"[segments.{which}.slits]", f"beta = {s.beta!r}", f"l_s = {s.l_s!r}", f"d_g = {s.d_g!r}",
                      f"N = {s.N}", f"n = {s.n}", f"d_s = {s.d_s!r}", f"d_h = {s.d_h!r}",
                      f"theta_s = {s.theta_s!r}"]
            if s.table1_waivers:
                lines.append(f"table1_waivers = {_toml_value(s.table1_waivers)}")
            lines.append("")
    return "\n".join(lines)
