"""Design checks collected as data (docs/model.md §3–§5).

Each finding is a :class:`~catr_fab.check.Check`.  Checks never raise: a design that loads is always analysable, and the checks say what is wrong with it.
Fabrication checks measured on the cut geometry live with the pattern; these are the checks
that follow from the parameters alone.
"""

from __future__ import annotations

import math

from catr_fab import tolerances
from catr_fab.check import Check
from catr_fab.design.model import Robot, Segment, Tube, table1_violations
from catr_fab.design import slit_geometry
from catr_fab.physics import slit
from catr_fab.physics.kinetostatics import max_angles, offsets, spine_strain

__all__ = ["design_checks"]


def _level(bad: bool, level: str = "warning") -> str:
    return level if bad else "info"


def _tube_checks(seg: Segment, which: str, tube: Tube, min_feature: float) -> list[Check]:
    s = tube.slits
    subject = f"{seg.name}.{which}"
    out: list[Check] = []

    have = float(slit_geometry.cut_arc(tube.R_o, s.beta))
    res = float(slit_geometry.coupling_residual(tube.R_o, s.beta, s.l_s, s.d_h, s.theta_s, s.n))
    rel = res / have
    out.append(Check(
        "coupling-residual", _level(abs(rel) > tolerances.COUPLING_REL), subject=subject,
        message=(f"{subject}: n·(2 l_s - 2 d_h/tan θ_s) = {have + res:.6f} mm vs (2π - β) R_o = {have:.6f} mm, "
                 f"residual {res * 1000:+.3f} µm ({rel:+.2e} relative; limit ±{tolerances.COUPLING_REL:g}) "
                 "— Eq. coupling, 1st line"),
        value=res, limit=tolerances.COUPLING_REL * have, unit="mm"))

    res = float(slit_geometry.pitch_residual(s.N, s.d_s, s.d_g, seg.length))
    rel = res / seg.length
    out.append(Check(
        "pitch-residual", _level(abs(rel) > tolerances.PITCH_REL), subject=subject,
        message=(f"{subject}: N (d_s + d_g) = {seg.length + res:.6f} mm vs L = {seg.length:g} mm, residual "
                 f"{res * 1000:+.3f} µm ({rel:+.2e} relative) — Eq. coupling, 2nd line"),
        value=res, limit=tolerances.PITCH_REL * seg.length, unit="mm"))

    neck = s.neck
    lvl = "error" if neck <= 0 else _level(neck < min_feature)
    out.append(Check(
        "tenon-neck", lvl, subject=subject,
        message=(f"{subject}: tenon neck l_s - 2 d_h/tan θ_s = {neck:.4f} mm on the slit centreline "
                 + ("≤ 0: the tenon has no neck, the dovetail cannot be cut" if neck <= 0 else
                    f"(minimum feature {min_feature:g} mm); the material left after the cut is d_s narrower, "
                    f"{s.material_neck:.4f} mm (fabrication check fab-neck)")),
        value=neck, limit=min_feature, unit="mm"))

    # The undercut overhangs, so the thinnest material between slits is not d_g (docs/model.md §4.3).
    web = s.web
    lvl = "error" if web <= 0 else _level(web < min_feature)
    out.append(Check(
        "web", lvl, subject=subject,
        message=(f"{subject}: web between adjacent slits (d_s + d_g) - d_h - d_s = {web:.4f} mm "
                 + ("≤ 0: neighbouring slits overlap" if web <= 0 else f"(minimum feature {min_feature:g} mm)")),
        value=web, limit=min_feature, unit="mm"))

    spine = float(slit_geometry.spine_arc(tube.R_i, s.beta))
    out.append(Check(
        "spine-width", _level(spine < min_feature, "error"), subject=subject,
        message=f"{subject}: spine arc β R_i = {spine:.4f} mm (minimum feature {min_feature:g} mm)",
        value=spine, limit=min_feature, unit="mm"))

    for name, msg in table1_violations(s, f"{subject}.slits"):
        level = "warning" if name in s.table1_waivers else "error"
        out.append(Check("table1-bound", level, subject=subject,
                         message=msg + (" — waived by table1_waivers" if level == "warning" else ""),
                         value=float(getattr(s, name)), limit=None, unit=""))
    return out


def _deg(theta: float) -> str:
    return f"{math.degrees(theta):.1f}°"


def _segment_checks(seg: Segment, robot: Robot) -> list[Check]:
    out: list[Check] = []
    ma = max_angles(seg)
    locks = ma.locks
    so, si = seg.outer.slits, seg.inner.slits
    lhs, rhs = (float(x) for x in slit.closure_sides(so.N, so.d_s, so.theta_s, si.N, si.d_s))
    rel = (lhs - rhs) / rhs
    d_o, d_i = offsets(seg)
    lever = d_o + d_i
    out.append(Check(
        "closure-mismatch", _level(abs(rel) > tolerances.CLOSURE_REL), subject=seg.name,
        message=(f"{seg.name}: N_o d_s^o / cos θ_s^o = {lhs:.4f} mm vs N_i d_s^i = {rhs:.4f} mm "
                 f"({rel:+.2%}): pushed, the outer's tenons lock at {_deg(lhs / lever)} and the inner's "
                 f"slits close at {_deg(rhs / lever)} (the closure rule makes them equal)"),
        value=rel, limit=tolerances.CLOSURE_REL, unit=""))

    lo, hi = seg.stroke
    for direction, lock, avail in (("push", locks.push, hi), ("pull", locks.pull, lo)):
        beyond = abs(lock.Dp) > abs(avail) + 1e-12
        out.append(Check(
            f"lock-{direction}-stroke", _level(beyond), subject=seg.name,
            message=(f"{seg.name}: {direction} lock {_deg(lock.theta)} ({lock.tube} tube, {lock.mechanism}) "
                     f"at D_p = {lock.Dp:+.3f} mm"
                     + (f", beyond the stroke limit {avail:+g} mm: stroke-limited to {_deg(lock.theta_reachable)}"
                        if beyond else f", within the stroke limit {avail:+g} mm: the lock bounds the motion")),
            value=lock.Dp, limit=avail, unit="mm"))
        if lock.theta > math.pi:
            out.append(Check(
                "lock-model", "warning", subject=seg.name,
                message=(f"{seg.name}: the slit model puts the {direction} lock at {_deg(lock.theta)}, more than "
                         "a half turn; the constant-curvature and locking model is unverified there — treat it as "
                         "a model limit, not a capability"),
                value=lock.theta, limit=math.pi, unit="rad"))

    theta = max(ma.theta_stroke_limited, 0.0)
    for which in ("outer", "inner"):
        tube = seg.tube(which)
        eps = spine_strain(tube, theta, seg.length)
        eps_push = spine_strain(tube, locks.push.theta, seg.length)
        eps_pull = spine_strain(tube, locks.pull.theta, seg.length)
        lim = tube.material.strain_limit
        out.append(Check(
            "spine-strain", _level(eps > lim), subject=f"{seg.name}.{which}",
            message=(f"{seg.name}.{which}: peak spine strain {eps:.3%} at the largest reachable bend "
                     f"{_deg(theta)} ({eps_push:.3%} at the push lock, {eps_pull:.3%} at the pull lock) vs "
                     f"{tube.material.name} limit {lim:.2%} — assumes uniform curvature over L (Assumption 1), "
                     "a lower bound if bending concentrates at the slits"),
            value=eps, limit=lim, unit=""))
    return out


def design_checks(robot: Robot) -> list[Check]:
    """All parameter-level design checks of a robot, in a stable order (proximal first)."""
    out: list[Check] = []
    for seg in robot.segments:
        for which in ("outer", "inner"):
            out += _tube_checks(seg, which, seg.tube(which), robot.rules.min_feature)
        out += _segment_checks(seg, robot)
    return out
