"""Read a rotary tube-laser machine profile (TOML) into a :class:`~catr_fab.fabrication.job.Machine` (docs/job.md).

Every key is checked: unknown keys, wrong types and out-of-range values are
:class:`~catr_fab.errors.InputError` (exit status 2) with one line naming the file, the key, the
value and the rule.  The default profile ships with the package
(``catr_fab/machines/linuxcnc-fibre.toml``).
"""

from __future__ import annotations

import math
import re
import tomllib
from importlib import resources
from pathlib import Path

from catr_fab.io.textfile import read_user_text
from catr_fab.errors import InputError
from catr_fab.fabrication.machine import AXIAL_LETTERS, FEED_MODES, LEAD_SHAPES, ROTARY_LETTERS, Machine

__all__ = ["load_machine", "loads_machine", "default_machine_text", "DEFAULT_MACHINE", "MachineError"]

DEFAULT_MACHINE = "linuxcnc-fibre"

_SCHEMA = {
    "": {"name", "description", "dialect", "axes", "feeds", "laser", "lead_in", "path", "cost"},
    "axes": {"axial", "rotary", "rotary_sign", "rotary_zero", "units"},
    "feeds": {"mode", "cut", "engrave", "rapid_axial", "rapid_rotary"},
    "laser": {"cut_power", "engrave_power", "on", "pierce_on", "off", "final_off", "pierce_dwell", "kerf"},
    "lead_in": {"shape", "length"},
    "path": {"sagitta", "decimals", "control", "end"},
    "cost": {"rate_per_hour", "currency"},
}
_REQUIRED = {"": {"name", "axes", "feeds", "laser"}, "axes": {"axial", "rotary"},
             "feeds": {"cut", "engrave", "rapid_axial", "rapid_rotary"}, "laser": {"on", "off", "kerf"}}

# A program line the writer may emit from a profile: G/M words with numbers, and {power}.
_SYNC = re.compile(r"^\s*M\s*6[237]\b", re.IGNORECASE)
_WORDS = re.compile(r"^(?:\s*[GMSPQEFL]\s*(?:\{power\}|[-+]?\d+(?:\.\d+)?))+\s*$", re.IGNORECASE)


class MachineError(InputError):
    """A machine profile that cannot be used (exit status 2)."""


def default_machine_text() -> str:
    """The default profile's TOML text (a LinuxCNC-driven fibre laser with a rotary axis)."""
    return resources.files("catr_fab").joinpath(f"machines/{DEFAULT_MACHINE}.toml").read_text("utf-8")


def load_machine(path: str | Path | None = None) -> Machine:
    """Read a profile file; ``None`` reads the default profile.  Raises :class:`MachineError`."""
    if path is None:
        return loads_machine(default_machine_text(), source=f"<default {DEFAULT_MACHINE}>")
    p = Path(path)
    text = read_user_text(p, "machine profile", label=f"--machine {p}", error=MachineError)
    return loads_machine(text, source=str(p))


def _show(value) -> str:
    return repr(value) if isinstance(value, str) else str(value).lower() if isinstance(value, bool) else str(value)


class _Reader:
    def __init__(self, data: dict, source: str):
        self.data, self.source = data, source

    def fail(self, key: str, value, rule: str):
        raise MachineError(f"{self.source}: {key} = {_show(value)}: {rule}")

    def table(self, name: str) -> dict:
        t = self.data if name == "" else self.data.get(name, {})
        label = name or "top level"
        if not isinstance(t, dict):
            raise MachineError(f"{self.source}: [{name}] must be a table")
        unknown = sorted(set(t) - _SCHEMA[name])
        if unknown:
            raise MachineError(f"{self.source}: unknown key {unknown[0]!r} in [{label}] "
                               f"(known: {', '.join(sorted(_SCHEMA[name]))})")
        missing = sorted(_REQUIRED.get(name, set()) - set(t))
        if missing:
            raise MachineError(f"{self.source}: [{label}] needs the key {missing[0]!r}")
        return t

    def number(self, t: dict, table: str, key: str, default, lo: float, hi: float, unit: str,
               positive: bool = True):
        key_path = f"{table}.{key}" if table else key
        if key not in t:
            return default
        v = t[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(key_path, v, f"must be a finite number ({unit})")
        if positive and not v > 0:
            self.fail(key_path, v, f"must be positive ({unit})")
        if not lo <= v <= hi:
            self.fail(key_path, v, f"must lie in {lo:g}..{hi:g} {unit}")
        return float(v)

    def choice(self, t: dict, table: str, key: str, default, options):
        v = t.get(key, default)
        if v not in options:
            self.fail(f"{table}.{key}", v, f"must be one of {', '.join(map(repr, options))}")
        return v

    def text(self, t: dict, table: str, key: str, default: str) -> str:
        v = t.get(key, default)
        if not isinstance(v, str) or "\n" in v:
            self.fail(f"{table}.{key}" if table else key, v, "must be a one-line string")
        return v

    def words(self, t: dict, table: str, key: str, default) -> tuple[str, ...]:
        v = t.get(key, default)
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):
            self.fail(f"{table}.{key}", v, "must be a program line or a non-empty list of them")
        for line in v:
            if not _WORDS.match(line):
                self.fail(f"{table}.{key}", line, "must be G/M words with numbers (S, P, Q, E, F, L) or {power}, "
                          "no comments or axis words")
        return tuple(x.strip().upper().replace("{POWER}", "{power}") for x in v)


def loads_machine(text: str, source: str = "<machine>") -> Machine:
    """Parse profile TOML ``text``; ``source`` names it in messages.  Raises :class:`MachineError`."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MachineError(f"{source}: not valid TOML ({' '.join(str(exc).split())})") from None
    r = _Reader(data, source)
    top = r.table("")
    name = r.text(top, "", "name", "")
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]*", name):
        r.fail("name", name, "must be letters, digits, '.', '_' or '-'")
    dialect = r.choice(top, "", "dialect", "linuxcnc", ("linuxcnc",))
    ax = r.table("axes")
    axial = r.text(ax, "axes", "axial", "X").upper()
    rotary = r.text(ax, "axes", "rotary", "A").upper()
    if axial not in AXIAL_LETTERS:
        r.fail("axes.axial", axial, f"must be a linear axis letter ({', '.join(AXIAL_LETTERS)})")
    if rotary not in ROTARY_LETTERS:
        r.fail("axes.rotary", rotary, f"must be a rotary axis letter ({', '.join(ROTARY_LETTERS)})")
    sign = ax.get("rotary_sign", 1)
    if isinstance(sign, bool) or sign not in (1, -1):
        r.fail("axes.rotary_sign", sign, "must be 1 or -1")
    zero = r.number(ax, "axes", "rotary_zero", 0.0, -360.0, 360.0, "deg", positive=False)
    units = r.choice(ax, "axes", "units", "mm", ("mm", "inch"))
    fd = r.table("feeds")
    mode = r.choice(fd, "feeds", "mode", "G94", FEED_MODES)
    cut = r.number(fd, "feeds", "cut", None, 1e-3, 1e5, "mm/min")
    engrave = r.number(fd, "feeds", "engrave", None, 1e-3, 1e5, "mm/min")
    rapid_ax = r.number(fd, "feeds", "rapid_axial", None, 1e-3, 1e6, "mm/min")
    rapid_ro = r.number(fd, "feeds", "rapid_rotary", None, 1e-3, 1e7, "deg/min")
    la = r.table("laser")
    kerf = r.number(la, "laser", "kerf", None, 0.0, 1.0, "mm", positive=False)
    dwell = r.number(la, "laser", "pierce_dwell", 0.0, 0.0, 60.0, "s", positive=False)
    cut_power = r.number(la, "laser", "cut_power", 100.0, 0.0, 1e6, "power units", positive=False)
    eng_power = r.number(la, "laser", "engrave_power", cut_power, 0.0, 1e6, "power units", positive=False)
    on = r.words(la, "laser", "on", None)
    pierce_on = r.words(la, "laser", "pierce_on", list(on))
    off = r.words(la, "laser", "off", None)
    final_off = r.words(la, "laser", "final_off", list(off))
    # LinuxCNC: M62/M63 (digital) and M67 (analog) take effect at the start of the next move;
    # M3/M5, M64/M65 and M68 at once, after the moves before them have finished.
    sync_on = any(_SYNC.match(w) for w in on)
    sync_off = any(_SYNC.match(w) for w in off)
    if dwell > 0 and any(_SYNC.match(w) for w in pierce_on):
        r.fail("laser.pierce_on", " / ".join(pierce_on), "a synchronised output (M62, M67) switches only at the "
               "next move, so the beam would be off during the pierce dwell; use M64 / M68 or M3")
    if any(_SYNC.match(w) for w in final_off):
        r.fail("laser.final_off", " / ".join(final_off), "no move follows the last one, so a synchronised output "
               "(M63, M67) would never switch; use M65 / M68 or M5")
    ld = r.table("lead_in")
    shape = r.choice(ld, "lead_in", "shape", "arc", LEAD_SHAPES)
    lead_len = r.number(ld, "lead_in", "length", 0.1, 0.0, 10.0, "mm", positive=False)
    pa = r.table("path")
    sagitta = r.number(pa, "path", "sagitta", 1e-4, 1e-7, 1e-3, "mm")
    decimals = pa.get("decimals", 6)
    if isinstance(decimals, bool) or not isinstance(decimals, int) or not 4 <= decimals <= 9:
        r.fail("path.decimals", decimals, "must be an integer in 4..9")
    control = r.words(pa, "path", "control", ["G61"])
    end = r.choice(pa, "path", "end", "M30", ("M2", "M30"))
    co = r.table("cost")
    rate = r.number(co, "cost", "rate_per_hour", None, 0.0, 1e6, "currency/h", positive=False)
    currency = r.text(co, "cost", "currency", "")
    # The quantum of a coordinate must be far below the 1 µm the cut is held to.
    quantum = 10.0 ** -decimals * (25.4 if units == "inch" else 1.0)
    if quantum > 1e-4:
        r.fail("path.decimals", decimals, f"gives {quantum * 1000:.3g} µm steps in {units}; need ≤ 0.1 µm")
    return Machine(name=name, description=r.text(top, "", "description", ""), dialect=dialect, axial=axial,
                   rotary=rotary, rotary_sign=int(sign), rotary_zero=zero, units=units, feed_mode=mode,
                   cut_feed=cut, engrave_feed=engrave, rapid_axial=rapid_ax, rapid_rotary=rapid_ro,
                   cut_power=cut_power, engrave_power=eng_power, laser_on=on, pierce_on=pierce_on, laser_off=off,
                   final_off=final_off, sync_on=sync_on, sync_off=sync_off, pierce_dwell=dwell, kerf=kerf, lead_shape=shape,
                   lead_length=lead_len, sagitta=sagitta, decimals=decimals, path_control=control,
                   program_end=end, rate_per_hour=rate, currency=currency, source=source)
