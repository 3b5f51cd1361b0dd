"""Statics of one segment under actuation force and tip loads (paper Eqs. 6–9; docs/model.md §3).

Model (paper Section II-B, Assumptions 4–6)
--------------------------------------------
Both tubes share one deflection curve (Eq. 8); each spine obeys Euler–Bernoulli,
``M_i = E I_i w''`` and ``M_o = E I_o w''`` (Eq. 7).  Adding the two moment equations of Eq. 6
eliminates the unknown contact load ``ρ``:

    ``(E_o I_o + E_i I_i) w''(s) = F_A (d_o - d_i) + F_ET d_o + F_ER (L_b - s)``.

Sign conventions (the ones this module uses everywhere)
-------------------------------------------------------
* Segment frame: ``s`` arc length from the base of the patterned section, ``z`` along the base
  axis, ``x`` toward the **outer** tube's spine (``θ_M = 0``); ``φ(s)`` is the tangent angle from
  ``z`` toward ``+x`` (a positive rotation about ``+y``, as ``R_y`` in the FK).
* ``d_o > 0`` and ``d_i < 0`` are the **signed** ``x``-coordinates of the outer and inner
  neutral layers (the inner spine lies at ``-x``), so ``d_o - d_i = |d_o| + |d_i|`` is the lever
  of the actuation couple, the same ``d_o + d_i`` of magnitudes as in Eq. 3.  This is how Eq. 6's
  ``-F_A d_i`` (inner) and ``+F_A d_o`` (outer) add up to bend the pair toward the outer spine.
* ``F_A > 0`` pushes the inner tube (bends toward ``+x``, like ``D_p > 0``); ``F_ET`` is the tip
  load along the tip tangent (``+`` = outward), ``F_ER`` along the tip normal toward ``+x``.
  Loads in N, lengths in mm, moments in N mm, ``E`` in MPa = N/mm².
* Stiffness: each tube bends about its own spine centroid, so ``I = I_bend`` of docs/model.md §2
  (``q (β + sin β)/8 - A d²``) — the paper's Eq. 7 with the neutral layers of Eq. 2;
  ``moment="axis"`` uses ``∫ x² dA`` about the tube axis instead (tubes passing shear to each
  other along their whole length, which tip-welded tubes do not: docs/model.md §7.2).
* The paper's third boundary condition ``w''(0) = 0`` contradicts its own constant-curvature
  solution under ``F_A`` alone (``w'' = F_A (d_o - d_i)/EI ≠ 0``) and over-determines the ODE;
  it is not imposed.  The conditions are ``w(0) = w'(0) = 0`` and the tip moment.

Ways to solve
-------------
* :func:`linear_deflection`: the printed small-deflection form, integrated in closed form.
* :func:`solve_deflection`: the same moment balance for large deflection (the planar elastica:
  loads keep their direction and the lever arms come from the deformed shape), solved with
  ``scipy.integrate.solve_bvp``.  ``F_A`` is either given (force-held actuation) or an unknown
  fixed by the tip angle ``φ(L_b) = θ = |D_p| / (d_o - d_i)`` (displacement-held actuation:
  the motor holds ``D_p`` and inextensible spines then fix the total bend, Eq. 3).
* :func:`shoot_tips`: the same boundary-value problem by RK4 shooting on ``M(0)``, numpy only
  and vectorised over load cases (the build's fast path; tested equal to ``solve_bvp``).

Table IV (load-bearing test)
----------------------------
:mod:`catr_fab.validation.table_iv` runs this model at the paper's Table IV cases: the tip
deviation of the proximal segment under 20/30/40 g at ``D_p^p = 0.5, 1, 1.5 mm``.  Assumed set-up (the paper does not state it): base axis horizontal,
bending plane vertical, pushing bends the tip up, the load hangs from the tip (gravity ``-x``,
``g = 9.80665 m/s²``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catr_fab.design.model import Segment
from catr_fab.errors import CatrFabError
from catr_fab.physics.kinetostatics import arc, offsets, one_minus_cos_over, sin_over
from catr_fab.physics.sections import axis_moment_x, bend_moment, lateral_moment

__all__ = [
    "G_N_PER_GRAM",
    "SegmentStatics",
    "Deflection",
    "actuation_force",
    "linear_deflection",
    "solve_deflection",
    "load_deviation",
    "shoot_tips",
]

#: Weight of one gram (N): g = 9.80665 m/s² (standard gravity).
G_N_PER_GRAM = 9.80665e-3


@dataclass(frozen=True, slots=True)
class SegmentStatics:
    """Stiffness and offsets of one segment (N, mm).

    EI : N mm² — ``E_o I_o + E_i I_i``.
    d_o : mm — outer neutral layer ``x`` (> 0).  d_i : mm — inner neutral layer ``x`` (< 0).
    L : mm — patterned length.  moment : which second moment was used.
    """

    EI: float
    d_o: float
    d_i: float
    L: float
    moment: str = "bend"

    @classmethod
    def from_segment(cls, segment: Segment, moment: str = "bend") -> "SegmentStatics":
        """From a design segment: ``E`` from each tube's material, ``I`` per ``moment``."""
        fn = {"bend": bend_moment, "axis": axis_moment_x, "lateral": lateral_moment}.get(moment)
        if fn is None:
            raise ValueError(f"moment = {moment!r}: expected 'bend', 'axis' or 'lateral'")
        EI = 0.0
        for which in ("outer", "inner"):
            t = segment.tube(which)
            EI += t.material.E * float(fn(t.R_o, t.R_i, t.slits.beta))
        d_o, d_i = offsets(segment)
        return cls(EI=EI, d_o=d_o, d_i=-d_i, L=segment.length, moment=moment)

    @property
    def lever(self) -> float:
        """``d_o - d_i`` (mm), the actuation couple's lever."""
        return self.d_o - self.d_i

    def backbone_length(self, D_p: float) -> float:
        """``L_b`` for a push/pull ``D_p`` (Eq. 4), mm."""
        return float(arc(D_p, 0.0, self.d_o, -self.d_i, self.L).L_b)

    def bend_angle(self, D_p: float) -> float:
        """``θ = |D_p| / (d_o - d_i)`` signed like ``D_p`` (Eq. 3), rad."""
        return float(D_p) / self.lever


@dataclass(frozen=True)
class Deflection:
    """A solved deflection curve: ``s, phi, x, z, M, kappa`` are ``(n,)`` arrays.

    mm, rad, mm, mm, N mm, 1/mm (``kappa = M / EI = φ'``); ``F_A`` in N.
    """

    s: np.ndarray
    phi: np.ndarray
    x: np.ndarray
    z: np.ndarray
    M: np.ndarray
    kappa: np.ndarray
    F_A: float

    @property
    def tip(self) -> np.ndarray:
        """Tip ``(x, z)`` in mm."""
        return np.array([self.x[-1], self.z[-1]])


def actuation_force(st: SegmentStatics, L_b: float, theta: float) -> float:
    """``F_A`` (N) that bends the unloaded segment to ``theta`` (rad): ``EI θ / (L_b (d_o - d_i))``."""
    return st.EI * theta / (L_b * st.lever)


def linear_deflection(st: SegmentStatics, s, *, L_b: float, F_A: float = 0.0, F_ER: float = 0.0,
                      F_ET: float = 0.0, moment: float = 0.0):
    """Small-deflection ``w(s)`` (mm) of Eqs. 6–8 with ``w(0) = w'(0) = 0``, in closed form.

    ``EI w'' = M_0 + F_ER (L_b - s)`` with ``M_0 = F_A (d_o - d_i) + F_ET d_o + moment``, so
    ``w = [M_0 s²/2 + F_ER (L_b s²/2 - s³/6)] / EI``.
    """
    s = np.asarray(s, dtype=float)
    M0 = F_A * st.lever + F_ET * st.d_o + moment
    return (M0 * s**2 / 2.0 + F_ER * (L_b * s**2 / 2.0 - s**3 / 6.0)) / st.EI


def solve_deflection(st: SegmentStatics, L_b: float, *, F_A: float | None = None,
                     theta: float | None = None, load=(0.0, 0.0), moment: float = 0.0,
                     nodes: int = 41, tol: float = 1e-6) -> Deflection:
    """Large-deflection moment balance of Eqs. 6–8 (planar elastica) by ``solve_bvp``.

    Parameters
    ----------
    st : SegmentStatics
    L_b : mm — backbone length (Eq. 4 for the commanded ``D_p``).
    F_A : N — actuation force held constant (force control); or
    theta : rad — tip angle held (displacement control; ``F_A`` is solved for).  Exactly one.
    load : ``(F_x, F_z)`` N — tip force in the segment frame, fixed direction (e.g. gravity).
    moment : N mm — an extra pure couple at the tip (positive toward ``+x``).

    States ``(φ, x, z, M)``: ``φ' = M/EI``, ``x' = sin φ``, ``z' = cos φ``,
    ``M' = -F_x cos φ + F_z sin φ``; ``φ = x = z = 0`` at ``s = 0`` and
    ``M(L_b) = F_A (d_o - d_i) + F_ET d_o + moment`` with ``F_ET = F · t(L_b)``.
    ``tol`` is solve_bvp's relative residual tolerance: 1e-6 moves the paper-design tip by
    < 1e-6 mm against 1e-8 and is ~80× faster.  The initial guess is the unloaded arc, so under
    large loads the equilibrium found is the one continued from the unloaded shape.
    """
    from scipy.integrate import solve_bvp

    if (F_A is None) == (theta is None):
        raise ValueError("give exactly one of F_A (force-held) or theta (displacement-held)")
    Fx, Fz = map(float, load)
    EI, lev, d_o = st.EI, st.lever, st.d_o
    s = np.linspace(0.0, L_b, nodes)
    if theta is not None:
        FA0 = actuation_force(st, L_b, theta)
        kappa0 = theta / L_b
    else:
        FA0 = F_A
        kappa0 = (F_A * lev + moment) / EI
    phi0 = kappa0 * s
    guess = np.vstack([phi0, np.where(abs(kappa0) > 1e-12, (1 - np.cos(phi0)) / (kappa0 or 1.0), 0.0),
                       np.where(abs(kappa0) > 1e-12, np.sin(phi0) / (kappa0 or 1.0), s),
                       np.full_like(s, kappa0 * EI)])

    def fun(_s, y, p=None):
        phi, M = y[0], y[3]
        return np.vstack([M / EI, np.sin(phi), np.cos(phi), -Fx * np.cos(phi) + Fz * np.sin(phi)])

    def tip_moment(yb, fa):
        F_ET = Fx * np.sin(yb[0]) + Fz * np.cos(yb[0])
        return fa * lev + F_ET * d_o + moment

    if theta is None:
        def bc(ya, yb):
            return np.array([ya[0], ya[1], ya[2], yb[3] - tip_moment(yb, F_A)])

        sol = solve_bvp(fun, bc, s, guess, tol=tol, max_nodes=20000)
        fa = float(F_A)
    else:
        def bc(ya, yb, p):
            return np.array([ya[0], ya[1], ya[2], yb[3] - tip_moment(yb, p[0]), yb[0] - theta])

        sol = solve_bvp(fun, bc, s, guess, p=[FA0], tol=tol, max_nodes=20000)
        fa = float(sol.p[0])
    if not sol.success:
        raise CatrFabError(f"statics: solve_bvp did not converge ({sol.message})")
    ss = np.linspace(0.0, L_b, nodes)
    y = sol.sol(ss)
    return Deflection(s=ss, phi=y[0], x=y[1], z=y[2], M=y[3], kappa=y[3] / EI, F_A=fa)


def _rk4(EI, Fx, Fz, L_b, m0, steps):
    """Integrate ``(φ, x, z, M)`` from ``s = 0`` (all zero but ``M = m0``) to ``L_b``; arrays."""
    h = L_b / steps
    phi = np.zeros_like(m0)
    x = np.zeros_like(m0)
    z = np.zeros_like(m0)
    M = np.array(m0, dtype=float)

    def f(phi, M):
        c, s = np.cos(phi), np.sin(phi)
        return M / EI, s, c, -Fx * c + Fz * s

    for _ in range(steps):
        k1 = f(phi, M)
        k2 = f(phi + 0.5 * h * k1[0], M + 0.5 * h * k1[3])
        k3 = f(phi + 0.5 * h * k2[0], M + 0.5 * h * k2[3])
        k4 = f(phi + h * k3[0], M + h * k3[3])
        phi, x, z, M = (v + h / 6.0 * (a + 2 * b + 2 * c + d)
                        for v, a, b, c, d in zip((phi, x, z, M), k1, k2, k3, k4))
    return phi, x, z, M


def shoot_tips(st: SegmentStatics, L_b, *, F_A=None, theta=None, load=(0.0, 0.0), moment=0.0,
               steps: int = 100, iterations: int = 30):
    """Tip ``(x, z)`` and ``F_A`` of the same BVP as :func:`solve_deflection`, vectorised over
    cases by shooting on ``M(0)`` with fixed-step RK4 and secant iterations (numpy only).

    ``L_b``, ``F_A`` / ``theta``, ``load = (F_x, F_z)`` broadcast to ``(c,)``.  The first guess
    is the base moment of the loads on the unloaded arc, so the equilibrium found is the one
    continued from the unloaded shape, like :func:`solve_deflection`'s.  RK4 with 100 steps on
    this smooth problem is good to ~1e-7 mm (against 400 steps) on the paper's segment.  Returns ``(tips (c, 2), F_A (c,))``.
    """
    if (F_A is None) == (theta is None):
        raise ValueError("give exactly one of F_A (force-held) or theta (displacement-held)")
    Fx, Fz = (np.asarray(v, dtype=float) for v in load)
    L_b = np.asarray(L_b, dtype=float)
    EI, lev, d_o = st.EI, st.lever, st.d_o
    if theta is not None:
        theta = np.asarray(theta, dtype=float)
        kappa = theta / L_b
    else:
        F_A = np.asarray(F_A, dtype=float)
        kappa = (F_A * lev + moment) / EI
    Lb, Fx, Fz, kappa = np.broadcast_arrays(L_b, Fx, Fz, kappa)
    # The unloaded arc's tip, Eq. 5 in the bending plane, through its one home (exact at κ = 0).
    xL = Lb * one_minus_cos_over(kappa * Lb)
    zL = Lb * sin_over(kappa * Lb)

    def residual(m0):
        phi, x, z, M = _rk4(EI, Fx, Fz, Lb, m0, steps)
        if theta is not None:
            return phi - theta, (phi, x, z, M)
        F_ET = Fx * np.sin(phi) + Fz * np.cos(phi)
        return M - (F_A * lev + F_ET * d_o + moment), (phi, x, z, M)

    m_a = kappa * EI + Fx * zL - Fz * xL  # the loads' base moment on the unloaded arc
    m_b = m_a + 1e-3 * (np.abs(m_a) + 1e-3)
    r_a, _ = residual(m_a)
    r_b, state = residual(m_b)
    for _ in range(iterations):
        denom = r_b - r_a
        ok = np.abs(denom) > 1e-300
        m_n = np.where(ok, m_b - r_b * (m_b - m_a) / np.where(ok, denom, 1.0), m_b)
        m_a, r_a = m_b, r_b
        m_b = m_n
        r_b, state = residual(m_b)
        if np.all(np.abs(r_b) < 1e-11 * (1.0 + np.abs(m_b))):
            break
    else:
        raise CatrFabError("statics: shooting did not converge")
    phi, x, z, M = state
    if theta is not None:
        F_ET = Fx * np.sin(phi) + Fz * np.cos(phi)
        F_A = (M - F_ET * d_o - moment) / lev
    return np.stack([x, z], axis=-1), np.broadcast_to(F_A, x.shape).astype(float)


def load_deviation(st: SegmentStatics, D_p: float, mass_g: float, *, mode: str = "displacement") -> float:
    """Tip deviation ``|P_free - P_load|`` (mm) under a hanging mass (Table IV set-up, see module doc).

    ``mode = "displacement"``: ``D_p`` held, ``F_A`` re-solved; ``"force"``: the unloaded ``F_A``
    held.
    """
    L_b = st.backbone_length(D_p)
    theta = st.bend_angle(D_p)
    free = solve_deflection(st, L_b, theta=theta)
    load = (-mass_g * G_N_PER_GRAM, 0.0)
    if mode == "displacement":
        loaded = solve_deflection(st, L_b, theta=theta, load=load)
    elif mode == "force":
        loaded = solve_deflection(st, L_b, F_A=free.F_A, load=load)
    else:
        raise ValueError(f"mode = {mode!r}: expected 'displacement' or 'force'")
    return float(np.linalg.norm(free.tip - loaded.tip))
