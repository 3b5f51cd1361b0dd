"""How far a tube's slits let it bend: travels, closure and the locks (docs/model.md §3.4).

From the slit parameters alone (their derived dimensions are :mod:`catr_fab.design.slit_geometry`):

* the closure across a pair (paper Eq. closure);
* how far a tube's slits let it bend: ``N d_s`` when they close, ``N d_s / cos θ_s`` when they
  open and the dovetail flanks engage (the tenon lock); and from these the **locks** of a
  segment, push and pull (docs/model.md §3.4, with the erratum on the paper's labels).

The functions take scalars or numpy arrays and broadcast, so the optimiser evaluates whole
grids with the same code the checks use on one design.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

__all__ = [
    "closing_travel",
    "opening_travel",
    "closure_sides",
    "closure_mismatch",
    "MECHANISMS",
    "Lock",
    "Locks",
    "lock_angles",
    "reachable_travel",
    "segment_locks",
]

#: What stops a tube bending in one direction: its slits close (plateaus touch after ``d_s``
#: of axial travel per slit) or open until the dovetail flanks engage (``d_s / cos θ_s``).
MECHANISMS = ("slit-closure", "tenon-lock")


def closing_travel(N, d_s):
    """Axial travel a tube's slits absorb before their plateaus touch, ``N d_s`` (mm)."""
    return np.asarray(N, dtype=float) * np.asarray(d_s, dtype=float)


def opening_travel(N, d_s, theta_s):
    """Axial travel a tube's slits give before the dovetail flanks engage, ``N d_s / cos θ_s`` (mm).

    The removed region has constant perpendicular width ``d_s``, so its axial gap on a flank
    inclined at ``θ_s`` is ``d_s / cos θ_s`` (docs/model.md §3.4).
    """
    return closing_travel(N, d_s) / np.cos(theta_s)


def closure_sides(N_o, d_s_o, theta_s_o, N_i, d_s_i):
    """Both sides of the paper's closure rule ``N_o d_s^o / cos θ_s^o = N_i d_s^i`` (mm).

    The rule makes both tubes of a pair lock together when the pair is pushed (docs/model.md §3.4).
    """
    return opening_travel(N_o, d_s_o, theta_s_o), closing_travel(N_i, d_s_i)


def closure_mismatch(N_o, d_s_o, theta_s_o, N_i, d_s_i):
    """Relative mismatch of the closure rule, ``(N_o d_s^o / cos θ_s^o - N_i d_s^i) / N_i d_s^i``."""
    lhs, rhs = closure_sides(N_o, d_s_o, theta_s_o, N_i, d_s_i)
    return (lhs - rhs) / rhs


@dataclass(frozen=True, slots=True)
class Lock:
    """Where one bending direction of a segment stops (docs/model.md §3.4).

    theta : rad — the lock angle ``travel / (d_o + d_i)``.
    Dp : mm — the push/pull that reaches it (``> 0`` push, ``< 0`` pull).
    tube : ``"outer"`` | ``"inner"`` — whose slits stop the bend first.
    mechanism : ``"tenon-lock"`` (its slits open) | ``"slit-closure"`` (its slits close).
    theta_reachable : rad — the lock angle or the stroke's angle, whichever is smaller.
    Dp_reachable : mm — the push/pull that reaches ``theta_reachable``.
    theta_geometric : rad — information only: the same travel closed at the fibre farthest from
        each tube's own neutral layer, lever ``R_o + d`` instead of the paper's ``d_o + d_i``.
    """

    theta: float
    Dp: float
    tube: str
    mechanism: str
    theta_reachable: float
    Dp_reachable: float
    theta_geometric: float

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True, slots=True)
class Locks:
    """The push and pull locks of one segment."""

    push: Lock
    pull: Lock

    def as_dict(self) -> dict:
        return {"push": self.push.as_dict(), "pull": self.pull.as_dict()}

    @property
    def Dp_range(self) -> tuple[float, float]:
        """``(Dp_pull, Dp_push)``: the actuation beyond which the segment stops bending (mm)."""
        return (self.pull.Dp, self.push.Dp)


def reachable_travel(travel, stroke_end):
    """The travel the actuator can give toward a lock: ``min(travel, max(stroke_end, 0))`` (mm).

    ``stroke_end`` is the stroke's magnitude on that side (``stroke_max`` pushing,
    ``-stroke_min`` pulling); vectorised over ``travel``.
    """
    return np.minimum(np.asarray(travel, dtype=float), max(float(stroke_end), 0.0))


def lock_angles(N_o, d_s_o, theta_s_o, N_i, d_s_i, theta_s_i, lever):
    """Push and pull lock angles of a pair, vectorised (rad; docs/model.md §3.4).

    Push (``D_p > 0``, toward the outer spine): the outer's slits open (tenon lock), the inner's
    close: ``θ_push = min(N_o d_s^o / cos θ_s^o, N_i d_s^i) / lever``.  Pull: the outer's close,
    the inner's open: ``θ_pull = min(N_o d_s^o, N_i d_s^i / cos θ_s^i) / lever``.  ``lever`` is
    ``d_o + d_i`` (paper Eq. 3).  Returns ``(theta_push, theta_pull)``.
    """
    push = np.minimum(opening_travel(N_o, d_s_o, theta_s_o), closing_travel(N_i, d_s_i))
    pull = np.minimum(closing_travel(N_o, d_s_o), opening_travel(N_i, d_s_i, theta_s_i))
    return push / lever, pull / lever


def segment_locks(segment) -> Locks:
    """The push and pull locks of a :class:`~catr_fab.design.model.Segment` (docs/model.md §3.4)."""
    from catr_fab.physics.sections import neutral_offset

    o, i = segment.outer, segment.inner
    so, si = o.slits, i.slits
    d = {"outer": float(neutral_offset(o.R_o, o.R_i, so.beta)),
         "inner": float(neutral_offset(i.R_o, i.R_i, si.beta))}
    lever = d["outer"] + d["inner"]
    R = {"outer": o.R_o, "inner": i.R_o}
    lo, hi = segment.stroke
    # (tube, mechanism, travel) of each tube per direction; on ties the outer tube is named.
    sides = {
        "push": (("outer", "tenon-lock", float(opening_travel(so.N, so.d_s, so.theta_s))),
                 ("inner", "slit-closure", float(closing_travel(si.N, si.d_s)))),
        "pull": (("outer", "slit-closure", float(closing_travel(so.N, so.d_s))),
                 ("inner", "tenon-lock", float(opening_travel(si.N, si.d_s, si.theta_s)))),
    }
    out = {}
    for direction, sign, stroke in (("push", 1.0, hi), ("pull", -1.0, -lo)):
        tube, mechanism, travel = min(sides[direction], key=lambda s: s[2])
        theta = travel / lever
        reach = float(reachable_travel(travel, stroke))
        geometric = min(t / (R[name] + d[name]) for name, _, t in sides[direction])
        out[direction] = Lock(theta=theta, Dp=sign * travel, tube=tube, mechanism=mechanism,
                              theta_reachable=reach / lever, Dp_reachable=sign * reach,
                              theta_geometric=geometric)
    return Locks(push=out["push"], pull=out["pull"])
