"""A rotary tube-laser machine profile as plain, immutable data (docs/job.md).

What :mod:`catr_fab.fabrication.job` plans against; :mod:`catr_fab.io.machine_toml` reads it from a
TOML file and checks every key.  The defaults here are the shipped default profile
(``catr_fab/machines/linuxcnc-fibre.toml``).
"""

from __future__ import annotations

from dataclasses import dataclass

from catr_fab import tolerances

__all__ = ["Machine", "AXIAL_LETTERS", "ROTARY_LETTERS", "FEED_MODES", "LEAD_SHAPES", "MM_PER_INCH"]

AXIAL_LETTERS = ("X", "Y", "Z", "U", "V", "W")
ROTARY_LETTERS = ("A", "B", "C")
FEED_MODES = ("G94", "G93")
LEAD_SHAPES = ("arc", "line")
MM_PER_INCH = 25.4


@dataclass(frozen=True)
class Machine:
    """A rotary tube-laser profile (docs/job.md): dialect, axes, feeds, laser words, lead-ins.

    Lengths in mm and feeds in mm/min on the tube's outer surface whatever ``units`` the program
    uses; rotary rapid in deg/min; dwell in s.  Built and checked by :mod:`catr_fab.io.machine_toml`.

    name, description : str.  dialect : ``"linuxcnc"`` (RS-274/NGC as LinuxCNC reads it).
    axial, rotary : axis letters (``X`` / ``A`` by default).
    rotary_sign : +1 or -1 (machine ``A`` grows with ``Y`` when +1).  rotary_zero : deg.
    units : ``"mm"`` (G21) or ``"inch"`` (G20) for the axial axis and the feed words.
    feed_mode : ``"G94"`` (units per minute, F computed per move so the surface speed is held) or
        ``"G93"`` (inverse time, F = 1 / minutes of each move).
    cut_feed, engrave_feed : mm/min.  rapid_axial : mm/min.  rapid_rotary : deg/min.
    cut_power, engrave_power : the numbers put into ``{power}`` of the laser words.
    laser_on, pierce_on, laser_off, final_off : tuples of program lines; ``{power}`` is replaced
        (``final_off`` ends the program: it must act at once, no move follows it).
    sync_on, sync_off : the on / off words take effect at the start of the next motion
        (LinuxCNC M62/M63/M67), not at once (M3/M5/M64/M65/M68).
    pierce_dwell : s.  kerf : mm (outline mode; centreline mode uses ``d_s``).
    lead_shape : ``"arc"`` | ``"line"``.  lead_length : mm.
    sagitta : mm, largest chord error of a linearised arc, measured on the unrolled surface.
    decimals : digits after the point of every coordinate and feed word.
    path_control : program lines setting the path control mode (e.g. ``("G61",)``).
    program_end : the closing word (``M2`` or ``M30``).
    rate_per_hour, currency : machine-hour rate for the cost estimate (None: no cost).
    source : where the profile was read from.
    """

    name: str = "linuxcnc-fibre"
    description: str = "LinuxCNC fibre laser, X axial + A rotary, M3/M5 gate, G94 with the surface speed held"
    dialect: str = "linuxcnc"
    axial: str = "X"
    rotary: str = "A"
    rotary_sign: int = 1
    rotary_zero: float = 0.0
    units: str = "mm"
    feed_mode: str = "G94"
    cut_feed: float = 180.0
    engrave_feed: float = 600.0
    rapid_axial: float = 3000.0
    rapid_rotary: float = 36000.0
    cut_power: float = 100.0
    engrave_power: float = 20.0
    laser_on: tuple = ("M3 S{power}",)
    pierce_on: tuple = ("M3 S{power}",)
    laser_off: tuple = ("M5",)
    final_off: tuple = ("M5",)
    sync_on: bool = False
    sync_off: bool = False
    pierce_dwell: float = 0.03
    kerf: float = 0.02
    lead_shape: str = "arc"
    lead_length: float = 0.1
    sagitta: float = tolerances.ROTARY_CHORD
    decimals: int = 6
    path_control: tuple = ("G61",)
    program_end: str = "M30"
    rate_per_hour: float | None = 120.0
    currency: str = "EUR"
    source: str = "<built-in defaults>"

    @property
    def unit_mm(self) -> float:
        """Millimetres per program length unit."""
        return MM_PER_INCH if self.units == "inch" else 1.0

    def as_dict(self) -> dict:
        return {
            "name": self.name, "description": self.description, "source": self.source, "dialect": self.dialect,
            "axes": {"axial": self.axial, "rotary": self.rotary, "rotary_sign": self.rotary_sign,
                     "rotary_zero": self.rotary_zero, "units": self.units},
            "feeds": {"mode": self.feed_mode, "cut": self.cut_feed, "engrave": self.engrave_feed,
                      "rapid_axial": self.rapid_axial, "rapid_rotary": self.rapid_rotary,
                      "units": "mm/min on the outer surface; rapid_rotary deg/min"},
            "laser": {"cut_power": self.cut_power, "engrave_power": self.engrave_power, "on": list(self.laser_on),
                      "pierce_on": list(self.pierce_on), "off": list(self.laser_off),
                      "final_off": list(self.final_off), "sync_on": self.sync_on,
                      "sync_off": self.sync_off, "pierce_dwell": self.pierce_dwell, "kerf": self.kerf},
            "lead_in": {"shape": self.lead_shape, "length": self.lead_length},
            "path": {"sagitta": self.sagitta, "decimals": self.decimals, "control": list(self.path_control),
                     "end": self.program_end},
            "cost": {"rate_per_hour": self.rate_per_hour, "currency": self.currency},
        }
