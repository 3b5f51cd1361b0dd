"""Write rotary tube-laser programs: ``<segment>-<tube>.nc`` and ``job.json`` (docs/job.md).

:func:`program_text` serialises one planned :class:`~catr_fab.fabrication.job.TubeJob` in its
profile's dialect (RS-274/NGC as LinuxCNC reads it): a header of ``;`` comments stating every
toolpath rule, the time estimate and what the operator must still set, then only ``G0``/``G1``
moves, ``G4`` dwells and the profile's laser words.  Every number is written with the profile's
decimals, exactly the quantised values the plan timed.  :func:`catr_fab.pipeline.job_files.write_job`
plans every tube of a design first (a tube that cannot be cut leaves the folder untouched), then
writes the files atomically.
"""

from __future__ import annotations

import textwrap

from catr_fab.fabrication.job import OPERATOR_SETS, TubeJob, job_summary
from catr_fab.fabrication.machine import Machine
from catr_fab.io.jsonio import dumps

__all__ = ["program_text", "job_json", "TIME_MODEL"]

#: LinuxCNC reads at most 256 characters a line; comments are wrapped well inside that.
COMMENT_WIDTH = 110

TIME_MODEL = ("feed moves: surface length / the profile's surface feed (the F words are chosen so); rapids: "
              "max(|d axial| / rapid_axial, |d rotary| / rapid_rotary), coordinated, no acceleration modelled; "
              "plus each pierce dwell; from the program's first point (axial 0, rotary on the spine). A real "
              "machine takes longer where it slows for the 2-3 um chords of the slit ends (acceleration limits)")


def _comment(text: str, prefix: str = "") -> list[str]:
    ascii_text = text.encode("ascii", "replace").decode("ascii").replace("(", "[").replace(")", "]")
    lines = textwrap.wrap(ascii_text, COMMENT_WIDTH - len(prefix) - 2, break_on_hyphens=False)
    return [f"; {prefix}{lines[0]}"] + [f"; {' ' * len(prefix)}{ln}" for ln in lines[1:]]


def _words(lines, power: float) -> list[str]:
    return [w.replace("{power}", f"{power:g}") for w in lines]


def _header(job: TubeJob, design: str) -> list[str]:
    m = job.machine
    sm = job_summary(job)
    out = _comment(f"catr-fab job: {job.name} of design {design}; machine profile {m.name} ({m.source}): "
                   f"{m.description}")
    out += _comment(f"tube OD {job.od:g} mm, length W {job.total_length:g} mm; {sm['slits']} slits, mode "
                    f"{job.mode}, kerf {job.kerf:g} mm; dialect RS-274/NGC as LinuxCNC reads it")
    for i, rule in enumerate(job.rules, 1):
        out += _comment(rule, f"RULE {i}: ")
    s = job.seconds
    cost = f"; cost {sm['cost']:.2f} {sm['currency']} at {m.rate_per_hour:g}/h" if sm["cost"] is not None else ""
    out += _comment(f"laser-on path {sm['cut_length']:.3f} mm, {sm['pierces']} pierces; time: laser on "
                    f"{s['laser_on']:.2f} s (cutting {s['cut']:.2f}, engraving {s['engrave']:.3f}, pierce dwells "
                    f"{s['dwell']:.2f}), rapids {s['rapid']:.2f} s, total {s['total']:.2f} s{cost}", "TIME: ")
    out += _comment(TIME_MODEL, "TIME MODEL: ")
    out += _comment(sm["order_text"], "ORDER: ")
    for item in OPERATOR_SETS:
        out += _comment(item, "OPERATOR SETS: ")
    return out


def _preamble(m: Machine) -> list[str]:
    return ["G21" if m.units == "mm" else "G20", "G90", m.feed_mode, "G40", "G49", "G80", "G54",
            *m.path_control, *_words(m.final_off, 0.0)]


def program_text(job: TubeJob, design: str = "") -> str:
    """The whole program of one tube as text (``\\n`` line ends, ASCII)."""
    m = job.machine
    d = m.decimals
    ax, ro = m.axial, m.rotary
    g93 = m.feed_mode == "G93"
    lines = _header(job, design)
    lines += _preamble(m)
    at = job.home
    lines.append(f"G0 {ax}{at[0]:.{d}f} {ro}{at[1]:.{d}f}")
    last_f = None
    for run, F in zip(job.runs, job.feeds):
        P = run.prog
        x0, a0 = float(P[0, 0]), float(P[0, 1])
        lines.append(f"; {run.label}")
        move = ["G0"]
        if x0 != at[0]:
            move.append(f"{ax}{x0:.{d}f}")
        if a0 != at[1]:
            move.append(f"{ro}{a0:.{d}f}")
        if len(move) > 1:
            lines.append(" ".join(move))
        if run.pierce:
            lines += _words(m.pierce_on, run.power)
            lines.append(f"G4 P{m.pierce_dwell:g}")
        else:
            lines += _words(m.laser_on, run.power)
        xs, as_ = P[:, 0].tolist(), P[:, 1].tolist()
        fs = F.tolist()
        px, pa = x0, a0
        for i in range(1, len(xs)):
            x, a, f = xs[i], as_[i], fs[i - 1]
            w = "G1"
            if x != px:
                w += f" {ax}{x:.{d}f}"
            if a != pa:
                w += f" {ro}{a:.{d}f}"
            if g93 or f != last_f:
                w += f" F{f:.{d}f}"
                last_f = f
            lines.append(w)
            px, pa = x, a
        at = (px, pa)
        lines += _words(m.laser_off, 0.0)
    lines += _words(m.final_off, 0.0)
    lines.append(m.program_end)
    return "\n".join(lines) + "\n"


def job_json(data: dict) -> str:
    return dumps(data)
