"""A tip load on a segment whose actuator holds: what ``catr-fab load`` answers (docs/model.md §3.7).

From a design segment and its two tubes' FE records (plain dicts of
:func:`catr_fab.physics.fe.stiffness.tube_stiffness`) this builds the rod of
:mod:`catr_fab.physics.rod`, solves it unloaded and loaded, and reports the tip deviation, the
tip compliance, the peak strain along the rod, whether a slit closes or a lock engages under the
load, and the pair force the actuator holds.  Pure: no file, no cache.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catr_fab.design.model import Segment
from catr_fab.physics import rod
from catr_fab.physics.sections import annulus_area

__all__ = ["Adjust", "G", "section", "weight_per_length", "load_case", "load_series", "strain_along", "compliance_axes"]

#: Standard gravity (m/s²).
G = 9.80665


@dataclass(frozen=True, slots=True)
class Adjust:
    """Bench parameters the design lacks, fitted by ``catr-fab calibrate`` (docs/model.md §7.4);
    the defaults change nothing.

    lever_scale : × the FE lever ``d_o + d_i``.  length_offset : mm added to the bendable length.
    inplane_compliance, lateral_compliance : × ``1/EI_bend`` and × ``1/EI_lateral``: the
    inter-tube shear and clearance the frictionless model lacks, per direction.
    """

    lever_scale: float = 1.0
    length_offset: float = 0.0
    inplane_compliance: float = 1.0
    lateral_compliance: float = 1.0


def weight_per_length(segment: Segment) -> float | None:
    """The two tubes' weight per length over the pattern (N/mm), ``None`` without densities.

    Each tube's metal area is its annulus less the slits' share, ``d_s / (d_s + d_g)`` of the
    pitch over the cut arc ``(2π − β)``; the tenons and mortises move metal within a slit band
    without changing that share to first order.  At 1.7 mm OD the pair weighs ~0.1 g over 30 mm,
    so the estimate need not be finer.
    """
    total = 0.0
    for which in ("outer", "inner"):
        t = segment.tube(which)
        if t.material.density is None:
            return None
        s = t.slits
        cut = s.d_s / (s.d_s + s.d_g) * (1.0 - s.beta / (2.0 * np.pi))
        area = float(annulus_area(t.R_o, t.R_i)) * (1.0 - cut)  # mm²
        total += area * t.material.density * 1e-9 * G  # mm² · kg/mm³ · m/s² = N/mm
    return total


def section(segment: Segment, outer: dict, inner: dict, adjust: Adjust = Adjust(),
            gravity: bool = False) -> rod.RodSection:
    """The segment as a :class:`~catr_fab.physics.rod.RodSection`: the sums of the FE ``EI_bend``,
    ``EI_lateral``, ``GJ``, each tube's ``EA`` and neutral axis (its ``neutral_axis``), the
    design's transmission compliance, and with ``gravity`` the tubes' weight per length."""
    w = weight_per_length(segment) if gravity else 0.0
    if w is None:
        from catr_fab.errors import InputError

        raise InputError(f"segment {segment.name!r}: gravity on the tubes needs each material's density "
                         "([materials.NAME] density in kg/m³)")
    return rod.RodSection(
        L=segment.length + adjust.length_offset,
        EI_bend=(outer["EI_bend"] + inner["EI_bend"]) / adjust.inplane_compliance,
        EI_lateral=(outer["EI_lateral"] + inner["EI_lateral"]) / adjust.lateral_compliance,
        GJ=outer["GJ"] + inner["GJ"], EA_o=outer["EA"], EA_i=inner["EA"],
        d_o=outer["neutral_axis"] * adjust.lever_scale, d_i=inner["neutral_axis"] * adjust.lever_scale,
        transmission=segment.transmission_compliance, weight=w, name=segment.name)


def strain_along(segment: Segment, outer: dict, inner: dict, state: rod.RodState, N: float) -> dict:
    """Peak strain of each tube along the loaded rod (dimensionless), and where.

    In-plane: the tube's FE strain per unit curvature times ``|u₂|`` (docs/stiffness.md §7).
    Axial: the pair force over the tube's FE ``EA`` (nominal).  Lateral: ``R_o sin(β/2) |u₁|``,
    the spine edge's distance from the lateral neutral axis, a uniform-curvature bound without
    the FE concentration (the FE cell is not solved for it).  ``peak`` is their sum, the largest
    along the rod.
    """
    s = state.s[0]
    u = state.u[0]
    out = {}
    for which, rec in (("outer", outer), ("inner", inner)):
        t = segment.tube(which)
        inplane = rec["strain_per_curvature"] * np.abs(u[:, 1])
        axial = abs(N) / rec["EA"]
        lateral = t.R_o * np.sin(0.5 * t.slits.beta) * np.abs(u[:, 0])
        total = inplane + axial + lateral
        k = int(np.argmax(total))
        out[which] = {"peak": float(total[k]), "s": float(s[k]), "inplane": float(inplane[k]),
                      "axial": float(axial), "lateral_bound": float(lateral[k]),
                      "limit": t.material.strain_limit, "yields": bool(total[k] > t.material.strain_limit)}
    return out


def _locks(segment: Segment, state: rod.RodState, sec: rod.RodSection) -> dict:
    """Whether the load closes slits or engages a lock anywhere: the local in-plane curvature
    against each lock's uniform curvature ``θ_lock / L`` (docs/model.md §3.4)."""
    from catr_fab.physics.slit import segment_locks

    locks = segment_locks(segment)
    u2 = state.u[0][:, 1]
    out = {}
    for direction, lock, extreme in (("push", locks.push, float(u2.max())), ("pull", locks.pull, float(u2.min()))):
        kappa = np.sign(lock.Dp) * lock.theta / sec.L
        out[direction] = {"engaged": bool(extreme / kappa >= 1.0),
                          "curvature": extreme, "lock_curvature": float(kappa), "tube": lock.tube,
                          "mechanism": lock.mechanism}
    return out


def _pose(state: rod.RodState) -> dict:
    R = state.tip_R
    return {"position": state.tip.tolist(), "direction": R[:, 2].tolist(), "R": R.tolist()}


def load_case(segment: Segment, outer: dict, inner: dict, *, D_p: float, theta_M: float = 0.0,
              force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0), held: str = "position", gravity=None,
              adjust: Adjust = Adjust(), warm: dict | None = None) -> dict:
    """One load case on one segment in its own base frame (docs/model.md §3.7).

    ``force`` (N) and ``moment`` (N mm, about the tip axis point) are dead loads at the tip;
    ``gravity`` a direction in units of g (or ``None``) for the tubes' own weight, in the free and
    the loaded state alike.  ``held``: ``"position"`` (the actuator holds ``D_p``) or ``"force"``
    (it holds the unloaded pair force).  Returns plain data: ``free`` and ``loaded`` tip poses,
    ``deviation`` (mm), ``compliance`` (6×6, mm/N, mm/(N mm), rad/N, rad/(N mm)), ``strain`` per
    tube, ``locks`` engaged, the pair force ``N_free``/``N`` (N) and the base reaction.
    ``warm``: see :func:`load_series`.
    """
    return load_series(segment, outer, inner, D_p=D_p, theta_M=theta_M, loads=[(force, moment)], held=held,
                       gravity=gravity, adjust=adjust, warm=warm)[0]


def load_series(segment: Segment, outer: dict, inner: dict, *, D_p: float, loads, theta_M: float = 0.0,
                held: str = "position", gravity=None, adjust: Adjust = Adjust(), warm: dict | None = None) -> list[dict]:
    """:func:`load_case` for each ``(force, moment)`` of ``loads`` at one actuation, each continued
    from the one before (the first from the free state): a growing load follows its branch at
    the cost of one continuation step per load.

    ``warm``: a dict this call reads and fills with the solved unknowns (``"free"``, ``"loaded"``),
    for a later call on a nearby section (a fit changing a stiffness factor): Newton then starts
    from them, and falls back to continuation when it does not converge."""
    sec = section(segment, outer, inner, adjust, gravity is not None)
    warm = {} if warm is None else warm
    free = rod.solve([sec], [rod.Actuation(D_p, theta_M)], gravity=gravity, guess=warm.get("free"))
    act = rod.Actuation(D_p, theta_M, held=held, N=free.N[0] if held == "force" else None)
    out, prev, xs = [], free, []
    old = warm.get("loaded") or []
    for k, (force, moment) in enumerate(loads):
        guess = old[k] if k < len(old) else None
        loaded = rod.solve([sec], [act], force=force, moment=moment, gravity=gravity, start=prev, guess=guess)
        prev = loaded
        xs.append(loaded.x)
        out.append(_case(segment, outer, inner, sec, free, loaded, D_p, theta_M, force, moment, held, gravity))
    warm["free"], warm["loaded"] = free.x, xs
    return out


def _case(segment, outer, inner, sec, free, loaded, D_p, theta_M, force, moment, held, gravity) -> dict:
    C = rod.compliance(loaded)
    return {
        "segment": segment.name, "Dp": float(D_p), "theta_M": float(theta_M), "held": held,
        "force": [float(v) for v in force], "moment": [float(v) for v in moment],
        "gravity": None if gravity is None else [float(v) for v in gravity],
        "free": _pose(free), "loaded": _pose(loaded),
        "deviation": float(np.linalg.norm(loaded.tip - free.tip)),
        "displacement": (loaded.tip - free.tip).tolist(),
        "compliance": C.tolist(),
        "strain": strain_along(segment, outer, inner, loaded, loaded.N[0]),
        "locks": _locks(segment, loaded, sec),
        "N_free": free.N[0], "N": loaded.N[0],
        "base_force": loaded.base_force.tolist(), "base_moment": loaded.base_moment.tolist(),
        "section": sec.as_dict(),
    }


def compliance_axes(C: np.ndarray, tangent, theta_M: float = 0.0) -> dict:
    """The force compliance (3×3 block of ``C``, mm/N) along the tip's own directions: the
    in-plane normal, the ``tangent`` (axial) and the lateral binormal ``b = R_z(θ_M) e_y``, normal
    to the bending plane.  Returns the 2×2 in-plane (normal, tangent) block, the lateral
    compliance and the principal values of the symmetric part."""
    Cf = np.asarray(C, dtype=float)[:3, :3]
    Cs = 0.5 * (Cf + Cf.T)
    t = np.asarray(tangent, dtype=float)
    t = t / np.linalg.norm(t)
    b = np.array([-np.sin(theta_M), np.cos(theta_M), 0.0])
    nrm = np.cross(b, t)
    B = np.column_stack([nrm, t, b])
    local = B.T @ Cs @ B
    return {"inplane": local[:2, :2].tolist(), "lateral": float(local[2, 2]),
            "principal": np.linalg.eigvalsh(Cs).tolist()}
