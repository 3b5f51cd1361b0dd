"""A segment (or a chain of two) as a geometrically exact Kirchhoff rod with its actuator held
(docs/model.md §3.7).

Model
-----
The two tubes of a segment share one centreline (coaxial, Assumption 2), touch without friction
(Assumption 4) and are welded only at the tip.  Their sum is one inextensible, unshearable rod in
3D whose reference line is the **outer tube's neutral fibre** (at ``+d_o`` from the tube axis,
toward the outer spine, body axis ``e1``): that fibre keeps its length ``L`` as the segment bends,
as in Eq. 1, so the tube axis lengthens to ``L_b`` of Eq. 4 by itself.

* Section (body frame ``e1`` toward the outer spine, ``e2 = e3 × e1``, ``e3`` the tangent):
  ``K = diag(EI_lateral, EI_bend, GJ)``, each the sum of the two tubes' FE values
  (docs/stiffness.md); each tube bends about its own neutral axis.
* Actuation: the inner tube carries an axial force ``−N`` (``N > 0`` pushes it) and the outer
  ``+N``, a pair whose lever is ``d = d_o + d_i`` between the two neutral axes.  Frictionless
  contact passes no axial shear, so ``N`` is constant along the segment and its couple ``d N`` is
  constant in the body frame: it acts as a rest curvature ``d N / EI_bend`` about ``e2``.
  Constitutive law: ``K u = Rᵀ m + e2 d N``.  An external axial resultant ``n · e3`` is carried
  along the reference line.  (Shared by ``EA`` it would act ``s_i d`` ≈ 0.63 mm further in on the
  paper segment; with an inextensible reference line that moment would have no reciprocal
  stretch and break the compliance's symmetry, so it is left out: under Table IV's loads it is
  ≤ 3 % of the bending moment, docs/model.md §3.7.)
* Held actuator: the inner tube's neutral fibre is longer than the reference line by
  ``d ∫ u₂ ds`` (first order in the offset) and the pair stretches the tubes apart by
  ``N (L C + c_t)`` with ``C = 1/EA_o + 1/EA_i`` and ``c_t`` the transmission's compliance
  (mm/N), so ``D_p = d ∫₀ᴸ u₂ ds + N (L C + c_t)``.  With ``C = c_t = 0`` this is Eq. 3.
  Force-held: ``N`` is given instead.
* Equilibrium (Kirchhoff): ``p' = R e3``, ``R' = R û``, ``n' = −f``, ``m' = −p' × n`` with ``n``,
  ``m`` the internal force and moment (world frame) about the reference line, ``f`` the tubes'
  weight per length.  Base clamped; at the tip ``n = F`` and ``m = M + (c − p) × F``, the loads
  acting at the tube axis point ``c = p − d_o R e1``.
* A chain: the next segment's base frame is the previous tip's axis point and frame (twist-free,
  as in Eq. 17 with the kept ``R_z(−α)``), advanced ``q`` along its tangent and turned by its own
  ``θ_M``.  What runs through the proximal segment (the distal compliant section) adds no
  stiffness; the distal tip wrench reaches the proximal tip through the rigid advance ``q``.

Solver
------
Shooting: the unknowns are the base force and moment and each segment's ``N``; the residuals the
tip wrench and each segment's held displacement (or given force).  Damped Newton with a central-difference
Jacobian (see :func:`_newton` for why not ``scipy.optimize.root``), with load continuation when
it fails.
The integrator is fixed-step RK4, hand-written and vectorised over the Jacobian's columns: every
column sees the same steps, so the differences are smooth in the unknowns and the compliance
(from the same Jacobian) is symmetric to rounding.  An adaptive integrator picks steps per call,
which makes the residual non-smooth at its tolerance and the Jacobian noisy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from catr_fab.errors import CatrFabError

__all__ = [
    "STEPS",
    "RodSection",
    "Actuation",
    "RodState",
    "free_pair_force",
    "solve",
    "compliance",
]

#: RK4 steps per segment: the paper segment's loaded tip moves < 1e-6 mm from 40 to 400 steps
#: (7e-7 mm at D_p = 1.5 mm under 0.06 N; the compliance by 2e-7 relative).
STEPS = 40

#: Newton iterations before a load step is halved (load continuation).
_ITERATIONS = 25

#: Relative central-difference step of the shooting Jacobian.
_FD = 1e-6

_E1, _E2, _E3 = np.eye(3)


@dataclass(frozen=True, slots=True)
class RodSection:
    """One segment's stiffness and geometry as a rod (N, mm; docs/model.md §3.7).

    L : mm — patterned length (the reference line's length).
    EI_bend, EI_lateral : N mm² — in-plane (about ``e2``) and lateral (about ``e1``) bending.
    GJ : N mm² — torsion.  EA_o, EA_i : N — each tube's axial stiffness.
    d_o, d_i : mm — each tube's neutral axis from the tube axis (magnitudes; outer at ``+e1``).
    transmission : mm/N — the drive's axial compliance between motor and inner tube.
    weight : N/mm — the tubes' weight per length (for gravity).
    """

    L: float
    EI_bend: float
    EI_lateral: float
    GJ: float
    EA_o: float
    EA_i: float
    d_o: float
    d_i: float
    transmission: float = 0.0
    weight: float = 0.0
    name: str = ""

    @property
    def lever(self) -> float:
        """``d = d_o + d_i`` (mm), the pair's lever."""
        return self.d_o + self.d_i

    @property
    def C(self) -> float:
        """``1/EA_o + 1/EA_i`` (1/N), the pair's axial compliance per length."""
        return 1.0 / self.EA_o + 1.0 / self.EA_i

    @property
    def share_i(self) -> float:
        """The inner tube's share of an axial resultant, ``EA_i / (EA_o + EA_i)``."""
        return self.EA_i / (self.EA_o + self.EA_i)

    @property
    def axial_compliance(self) -> float:
        """``L C + c_t`` (mm/N): how far the held ``D_p`` gives per newton of pair force."""
        return self.L * self.C + self.transmission

    @property
    def K(self) -> np.ndarray:
        """``diag(EI_lateral, EI_bend, GJ)`` (N mm²)."""
        return np.array([self.EI_lateral, self.EI_bend, self.GJ], dtype=float)


@dataclass(frozen=True, slots=True)
class Actuation:
    """How one segment of a chain is driven.

    D_p : mm — push (> 0) or pull of the inner tube, held by the actuator.
    theta_M : rad — the segment's rotation about its base axis (the bending plane's azimuth).
    q : mm — the segment's base advance along the previous tip's axis (0 for the first).
    held : ``"position"`` (``D_p`` held, ``N`` solved) or ``"force"`` (``N`` held).
    N : N — the held pair force for ``held="force"``; ``None`` holds the unloaded value.
    """

    D_p: float = 0.0
    theta_M: float = 0.0
    q: float = 0.0
    held: str = "position"
    N: float | None = None

    def __post_init__(self):
        if self.held not in ("position", "force"):
            raise ValueError(f"held = {self.held!r}: expected 'position' or 'force'")


@dataclass(frozen=True)
class RodState:
    """A solved chain.  Per segment ``k`` (lists): ``s[k]`` (n,) mm, ``axis[k]`` (n, 3) mm the tube
    axis points, ``R[k]`` (n, 3, 3) body frames, ``u[k]`` (n, 3) 1/mm body curvatures, and
    ``N[k]`` N the pair force; ``base_force``/``base_moment`` (3,) the reaction at the base (N,
    N mm, about the base axis point).  ``tip`` (3,) mm and ``tip_R`` (3, 3): the last tip in the
    frame of Eq. 17 (``R(L) R_z(−θ_M)``).  ``x`` the solved unknowns, for warm starts."""

    s: list
    axis: list
    R: list
    u: list
    N: list
    base_force: np.ndarray
    base_moment: np.ndarray
    tip: np.ndarray
    tip_R: np.ndarray
    x: np.ndarray = field(repr=False)
    jac: dict = field(repr=False, default_factory=dict)


def free_pair_force(sec: RodSection, D_p: float) -> float:
    """The pair force (N) that holds ``D_p`` with no load: ``m ≡ 0`` so ``u₂ = d N / EI_bend`` and
    ``D_p = N (d² L / EI_bend + L C + c_t)``."""
    return float(D_p) / (sec.lever**2 * sec.L / sec.EI_bend + sec.axial_compliance)


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _skew_cols(R, u):
    """``R û`` for (3, 3, k) frames and (3, k) curvatures."""
    c0 = R[:, 1] * u[2] - R[:, 2] * u[1]
    c1 = R[:, 2] * u[0] - R[:, 0] * u[2]
    c2 = R[:, 0] * u[1] - R[:, 1] * u[0]
    return np.stack([c0, c1, c2], axis=1)


def _curvature(sec: RodSection, R, n, m, N):
    """Body curvature ``u`` (3, k) from the constitutive law of the module docstring."""
    mb = np.einsum("jik,jk->ik", R, m)
    mb[1] += sec.lever * N
    return mb / sec.K[:, None]


def _rhs(sec: RodSection, f, R, n, m, N):
    u = _curvature(sec, R, n, m, N)
    t = R[:, 2]
    return t, _skew_cols(R, u), -f[:, None] * np.ones_like(n), -np.cross(t, n, axis=0), u[1]


def _integrate(sec: RodSection, f, p, R, n, m, N, steps: int, record: bool):
    """RK4 over one segment from its base; arrays carry a trailing column axis ``k``.
    Returns the end state and ``∫ u₂ ds``, and with ``record`` the states at every step."""
    h = sec.L / steps
    a = np.zeros(p.shape[1])
    out = [(p, R, n, m)] if record else None
    for _ in range(steps):
        k1 = _rhs(sec, f, R, n, m, N)
        k2 = _rhs(sec, f, R + 0.5 * h * k1[1], n + 0.5 * h * k1[2], m + 0.5 * h * k1[3], N)
        k3 = _rhs(sec, f, R + 0.5 * h * k2[1], n + 0.5 * h * k2[2], m + 0.5 * h * k2[3], N)
        k4 = _rhs(sec, f, R + h * k3[1], n + h * k3[2], m + h * k3[3], N)
        incr = [h / 6.0 * (w + 2 * x + 2 * y + z) for w, x, y, z in zip(k1, k2, k3, k4)]
        p, R, n, m = p + incr[0], R + incr[1], n + incr[2], m + incr[3]
        a = a + incr[4]
        if record:
            out.append((p, R, n, m))
    return p, R, n, m, a, out


def _shoot(chain, acts, x, force, moment, gravity, steps, record=False):
    """Integrate the chain for the columns of ``x`` (6 + nseg, k).

    Returns ``(residual (6 + nseg, k), tip axis (3, k), tip frame (3, 3, k), records)``."""
    k = x.shape[1]
    R = np.repeat(_rz(acts[0].theta_M)[:, :, None], k, axis=2)
    p = (chain[0].d_o * R[:, 0]).copy()  # the outer neutral fibre at the base
    n, m = x[0:3].copy(), x[3:6].copy()
    m = m - np.cross(p, n, axis=0)  # x holds the base moment about the axis point (origin)
    g = np.zeros(3) if gravity is None else np.asarray(gravity, dtype=float)
    compat, records = [], []
    for j, (sec, act) in enumerate(zip(chain, acts)):
        if j:
            # junction: from the previous reference fibre to its axis point, advance q, turn θ_M,
            # out to this segment's reference fibre; m is carried about the moving point.
            prev = chain[j - 1]
            q = act.q
            axis_pt = p - prev.d_o * R[:, 0]
            R = np.einsum("ijk,jl->ilk", R, _rz(-acts[j - 1].theta_M) @ _rz(act.theta_M))
            new_p = axis_pt + q * R[:, 2] + sec.d_o * R[:, 0]
            m = m - np.cross(new_p - p, n, axis=0)
            p = new_p
        N = x[6 + j]
        p, R, n, m, a, rec = _integrate(sec, sec.weight * g, p, R, n, m, N, steps, record)
        records.append(rec)
        if act.held == "position":
            compat.append(sec.lever * a + sec.axial_compliance * N - act.D_p)
        else:
            compat.append(N - act.N)
    last = chain[-1]
    tip = p - last.d_o * R[:, 0]
    F = np.asarray(force, dtype=float)[:, None]
    M = np.asarray(moment, dtype=float)[:, None]
    r_n = n - F
    r_m = m - (M + np.cross(tip - p, F, axis=0))
    res = np.vstack([r_n, r_m, np.array(compat)])
    tip_R = np.einsum("ijk,jl->ilk", R, _rz(-acts[-1].theta_M))
    return res, tip, tip_R, records


def _columns(x):
    """``x`` and its central-difference perturbations as columns (len x, 1 + 2 len x), steps."""
    h = _FD * (1.0 + np.abs(x))
    cols = np.repeat(x[:, None], 1 + 2 * x.size, axis=1)
    idx = np.arange(x.size)
    cols[idx, 1 + 2 * idx] += h
    cols[idx, 2 + 2 * idx] -= h
    return cols, h


def _jacobian(vals, h):
    """Central differences of ``vals`` (..., 1 + 2 n) against the steps ``h`` (n,)."""
    return (vals[..., 1::2] - vals[..., 2::2]) / (2.0 * h)


def _rotvec(Rs, R0):
    """Small rotation vectors ``vee(R Rᵀ₀)`` (3, k) of frames (3, 3, k) against ``R0`` (3, 3)."""
    D = np.einsum("ijk,lj->ilk", Rs, R0)
    return 0.5 * np.stack([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])


def _prepare(chain, acts, gravity, steps):
    acts = list(acts)
    for j, (sec, act) in enumerate(zip(chain, acts)):
        if act.held == "force" and act.N is None:
            free = solve(chain[: j + 1], [a if a.held == "position" else Actuation(a.D_p, a.theta_M, a.q)
                                          for a in acts[: j + 1]], gravity=gravity, steps=steps)
            acts[j] = Actuation(act.D_p, act.theta_M, act.q, "force", free.N[j])
    return acts


def _guess(chain, acts, force, moment, gravity):
    """Base force and moment of the loads on the straight chain, each ``N`` at its unloaded value."""
    F = np.asarray(force, dtype=float)
    total = F.copy()
    M = np.asarray(moment, dtype=float).copy()
    z = 0.0
    g = np.zeros(3) if gravity is None else np.asarray(gravity, dtype=float)
    for sec, act in zip(chain, acts):
        z += act.q
        w = sec.weight * sec.L * g
        total = total + w
        M = M + np.cross([0.0, 0.0, z + 0.5 * sec.L], w)
        z += sec.L
    M = M + np.cross([0.0, 0.0, z], F)
    N = [free_pair_force(s, a.D_p) if a.held == "position" else a.N for s, a in zip(chain, acts)]
    return np.concatenate([total, M, N])


def solve(chain, acts, *, force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0), gravity=None,
          steps: int = STEPS, guess=None, _depth: int = 0) -> RodState:
    """Equilibrium of the chain ``chain`` (RodSection per segment) driven by ``acts`` (Actuation
    per segment) under a tip force ``force`` (N) and moment ``moment`` (N mm, about the tip axis
    point), both fixed in the first segment's base frame, and the tubes' weight along ``gravity``
    (in the same frame, in units of standard gravity: ``(-1, 0, 0)`` is 1 g along ``−x``; the
    weight per length is ``sec.weight`` times it).  Raises :class:`CatrFabError` if no
    equilibrium is found continuing from the unloaded shape.
    """
    chain, acts = list(chain), _prepare(list(chain), acts, gravity, steps)
    if len(chain) != len(acts) or not chain:
        raise ValueError("one Actuation per RodSection, at least one")
    x0 = _guess(chain, acts, force, moment, gravity) if guess is None else np.asarray(guess, float)
    with np.errstate(over="ignore", invalid="ignore"):  # a rejected Newton trial may blow up; it is damped
        x = _newton(lambda cols: _shoot(chain, acts, cols, force, moment, gravity, steps)[0], x0)
    if x is None:
        if _depth >= 6:
            raise CatrFabError("rod: no equilibrium found continuing from the unloaded shape "
                               "(the load folds the segment over)")
        # load continuation: reach half the load first and continue from there
        half = solve(chain, acts, force=0.5 * np.asarray(force, float), moment=0.5 * np.asarray(moment, float),
                     gravity=gravity, steps=steps, guess=guess, _depth=_depth + 1)
        return solve(chain, acts, force=force, moment=moment, gravity=gravity, steps=steps,
                     guess=half.x, _depth=_depth + 1)
    return _state(chain, acts, x, force, moment, gravity, steps)


def _newton(shoot, x):
    """Damped Newton on the shooting residual; ``None`` if it does not converge.

    Hand-written rather than ``scipy.optimize.root``: every integration carries the Jacobian's
    columns along at almost no cost (numpy's per-call overhead dominates at 15 columns), so a
    full Newton step each time converges in 3–5 integrations where MINPACK's ``hybrj``, which
    also takes the Jacobian at every call, spent 12 on the paper segment."""
    scale = None
    for _ in range(_ITERATIONS):
        cols, h = _columns(x)
        res = shoot(cols)
        r, J = res[:, 0], _jacobian(res, h)
        if scale is None:
            scale = 1.0 / (np.abs(J).max(axis=1) * (1.0 + np.abs(x).max()))
        norm = np.linalg.norm(r * scale)
        try:
            dx = np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(dx)):
            return None
        if np.max(np.abs(dx) / (1.0 + np.abs(x))) < 1e-12 or norm < 1e-15:
            return x - dx
        step = 1.0
        for _ in range(8):
            trial = x - step * dx
            r_t = shoot(trial[:, None])[:, 0]
            if np.all(np.isfinite(r_t)) and np.linalg.norm(r_t * scale) < norm:
                break
            step *= 0.5
        else:
            return None
        x = trial
    return None


def _state(chain, acts, x, force, moment, gravity, steps) -> RodState:
    cols, h = _columns(x)
    res, tip, tip_R, recs = _shoot(chain, acts, cols, force, moment, gravity, steps, record=True)
    s, axis, Rs, us = [], [], [], []
    for sec, act, rec, j in zip(chain, acts, recs, range(len(chain))):
        p = np.stack([r[0][:, 0] for r in rec])
        R = np.stack([r[1][:, :, 0] for r in rec])
        n = np.stack([r[2][:, 0] for r in rec])
        m = np.stack([r[3][:, 0] for r in rec])
        u = _curvature(sec, np.moveaxis(R, 0, -1), n.T, m.T, x[6 + j]).T
        s.append(np.linspace(0.0, sec.L, steps + 1))
        axis.append(p - sec.d_o * R[:, :, 0])
        Rs.append(R)
        us.append(u)
    jac = {"x": _jacobian(res, h), "tip": _jacobian(tip, h),
           "rot": _jacobian(_rotvec(tip_R, tip_R[:, :, 0]), h), "lever": tip[:, 0] - _last_ref(chain, recs)}
    return RodState(s=s, axis=axis, R=Rs, u=us, N=[float(v) for v in x[6:]], base_force=x[0:3].copy(),
                    base_moment=x[3:6].copy(), tip=tip[:, 0].copy(), tip_R=tip_R[:, :, 0].copy(), x=x.copy(),
                    jac=jac)


def _last_ref(chain, recs):
    return recs[-1][-1][0][:, 0]


def compliance(state: RodState) -> np.ndarray:
    """The linearised 6×6 tip compliance at ``state`` (base frame): ``[δc; δψ] = C [δF; δM]`` with
    ``c`` the tip axis point (mm), ``ψ`` the tip rotation vector (rad), ``F`` (N) and ``M`` (N mm,
    about the tip axis point) dead loads.  From the shooting Jacobian ``J``: the residual moves
    with the loads by ``∂r/∂F = [−I; −[c − p]ₓ]`` and ``∂r/∂M = [0; −I]``, so
    ``δx = −J⁻¹ ∂r/∂w δw`` and ``C = [∂c/∂x; ∂ψ/∂x] δx/δw``."""
    J = state.jac["x"]
    nx = J.shape[0]
    lever = state.jac["lever"]  # c − p at the tip
    dr = np.zeros((nx, 6))
    dr[0:3, 0:3] = -np.eye(3)
    lx = np.array([[0.0, -lever[2], lever[1]], [lever[2], 0.0, -lever[0]], [-lever[1], lever[0], 0.0]])
    dr[3:6, 0:3] = -lx
    dr[3:6, 3:6] = -np.eye(3)
    dx = -np.linalg.solve(J, dr)
    return np.vstack([state.jac["tip"], state.jac["rot"]]) @ dx
