"""A segment (or a chain of two) as a geometrically exact Kirchhoff rod with its actuator held
(docs/model.md §3.7).

Model
-----
The two tubes of a segment share one centreline (coaxial, Assumption 2), touch without friction
(Assumption 4) and are welded only at the tip.  Their sum is one unshearable rod in 3D along the
**tube axis** ``p(s)``, ``s ∈ [0, L]`` the arc length of the **outer tube's neutral fibre**, which
keeps its length ``L`` as the segment bends (as in Eq. 1).  Nested tubes twist together about
their common axis, so the axis is also the torsion axis.

* Section (body frame ``e1`` toward the outer spine, ``e2 = e3 × e1``, ``e3`` the tangent):
  ``K = diag(EI_lateral, EI_bend, GJ)``, each the sum of the two tubes' FE values
  (docs/stiffness.md); each tube bends about its own neutral axis.
* Kinematics: the outer fibre at ``+d_o e1`` is inextensible, so the axis stretches by
  ``d_o u₂``: ``p' = (1 + d_o u₂) R e3`` and ``R' = R û`` (Eq. 4's ``L_b = L + d_o θ`` on an arc).
* Actuation: the inner tube carries an axial force ``−N`` (``N > 0`` pushes it), a pair with the
  outer tube whose lever is ``d = d_o + d_i`` between the two neutral axes.  Frictionless
  contact passes no axial shear, so ``N`` is constant along the segment and its couple ``d N`` is
  constant in the body frame: a rest curvature ``d N / EI_bend`` about ``e2``.  An external axial
  resultant ``n_t = (Rᵀ n)₃`` is carried by the inextensible outer fibre, at ``d_o`` from the
  axis (the reaction whose work is the axis's stretch ``d_o u₂``, so the model stays
  reciprocal).  Constitutive law: ``K u = Rᵀ m + e2 (d N + d_o n_t)``.
* Held actuator: the inner tube's neutral fibre is longer than the outer's by ``d ∫ u₂ ds``
  (first order in the offsets) and the pair stretches the tubes apart by ``N (L C + c_t)`` with
  ``C = 1/EA_o + 1/EA_i`` and ``c_t`` the transmission's compliance (mm/N), so
  ``D_p = d ∫₀ᴸ u₂ ds + N (L C + c_t)``.  With ``C = c_t = 0`` this is Eq. 3.  Force-held: ``N``
  is given instead.
* Equilibrium (Kirchhoff): ``n' = −f``, ``m' = −p' × n`` with ``n``, ``m`` the internal force and
  moment (world frame) about the axis, ``f`` the tubes' weight per length.  Base clamped at the
  axis; at the tip ``n = F`` and ``m = M``, the loads acting at the tip's axis point.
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

#: RK4 steps per segment: the paper segment's loaded tip moves 6e-6 mm from 24 to 400 steps
#: (at D_p = 1.5 mm under 0.06 N; 7e-7 mm at 40 steps; the compliance by 1e-6 relative), and
#: Table IV's rms under every set-up by ≤ 1e-3 mm, for 0.6× the time of 40 steps.
STEPS = 24

#: Newton iterations allowed from a warm start, and within one continuation step (where a step
#: that needs more, or any damping, is halved so that the branch is followed).
_ITERATIONS = 25
_CLEAN_ITERATIONS = 8

#: Newton stops when its step is below this (relative): convergence is quadratic, so the step
#: it then takes leaves an error of the order of its square, at rounding.
_STEP_TOL = 1e-9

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
    def axial_compliance(self) -> float:
        """``L C + c_t`` (mm/N): how far the held ``D_p`` gives per newton of pair force."""
        return self.L * self.C + self.transmission

    def as_dict(self) -> dict:
        """The section's numbers for a JSON file (N, mm)."""
        return {"EI_bend": self.EI_bend, "EI_lateral": self.EI_lateral, "GJ": self.GJ, "EA_o": self.EA_o,
                "EA_i": self.EA_i, "d_o": self.d_o, "d_i": self.d_i, "L": self.L,
                "transmission": self.transmission, "weight": self.weight}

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
    frame of Eq. 17 (``R(L) R_z(−θ_M)``).  ``x`` the solved unknowns and ``loads`` the
    ``(force, moment, gravity)`` they balance, for continuing to other loads (``solve(start=)``)."""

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
    loads: tuple = field(repr=False, default=())


def free_pair_force(sec: RodSection, D_p: float) -> float:
    """The pair force (N) that holds ``D_p`` with no load: ``m ≡ 0`` so ``u₂ = d N / EI_bend`` and
    ``D_p = N (d² L / EI_bend + L C + c_t)``."""
    return float(D_p) / (sec.lever**2 * sec.L / sec.EI_bend + sec.axial_compliance)


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _curvature(sec: RodSection, R, n, m, N):
    """Body curvature ``u`` (3, k) from the constitutive law of the module docstring, for frames
    ``R`` (3, 3, k), internal forces ``n`` and moments ``m`` (3, k) and pair forces ``N`` (k,)."""
    return _curvature_with(sec.lever, sec.d_o, sec.K[:, None], R, n, m, N)


def _curvature_with(lever, d_o, K, R, n, m, N):
    """:func:`_curvature` with the section's ``lever``, ``d_o`` and ``K`` (3, 1) given (the
    integration reads them once, not at each of its hundreds of calls)."""
    mb = np.add.reduce(R * m[:, None, :], axis=0)  # Rᵀ m (ndarray.sum without its Python wrapper)
    mb[1] += lever * N + d_o * np.add.reduce(R[:, 2] * n, axis=0)
    return mb / K


#: Index orders of the cross products in :func:`_rhs`: ``(a × b)_i = a_{i+1} b_{i+2} − a_{i+2} b_{i+1}``.
_NEXT, _AFTER = np.array([1, 2, 0]), np.array([2, 0, 1])


def _rhs(consts, y, N):
    """``y'`` for the flat state ``y`` (19, k): rows ``p`` 0–2, ``R`` 3–11 (row-major), ``n`` 12–14,
    ``m`` 15–17, ``∫u₂`` 18; ``consts`` = ``(lever, d_o, K (3, 1), −f (3, 1))`` of the section and
    its distributed load ``f`` (N/mm).

    Written for numpy's per-call cost, which dominates at 15 columns (1–2 µs a call against
    nanoseconds of arithmetic): each cross product (``R' = R [u]ₓ`` column by column, ``m' = n ×
    p'``) is one pair of gathered products (``take``, a third of the cost of fancy indexing here)
    and one difference, instead of a line per component, and the section's constants come
    computed.  Each entry is the same two products and one difference as a component-by-component
    line, so the result is the same to the bit; 30 µs a call, and the build's rod load cases
    2.75 CPU s instead of 3.6 (benchmarks/README.md "Rod load cases")."""
    lever, d_o, K, minus_f = consts
    k = y.shape[1]
    R = y[3:12].reshape(3, 3, k)
    n, m = y[12:15], y[15:18]
    u = _curvature_with(lever, d_o, K, R, n, m, N)
    dy = np.empty_like(y)
    t = R[:, 2]
    stretch = 1.0 + d_o * u[1]  # the axis lengthens as the outer neutral fibre keeps its length
    np.multiply(t, stretch, out=dy[0:3])
    # column j of R' = R [u]ₓ is R_{j+1} u_{j+2} − R_{j+2} u_{j+1} (R_j the j-th column)
    np.subtract(R.take(_NEXT, axis=1) * u.take(_AFTER, axis=0), R.take(_AFTER, axis=1) * u.take(_NEXT, axis=0),
                out=dy[3:12].reshape(3, 3, k))
    dy[12:15] = minus_f
    # m' = −p' × n = (n × t) stretch
    np.multiply(n.take(_NEXT, axis=0) * t.take(_AFTER, axis=0) - n.take(_AFTER, axis=0) * t.take(_NEXT, axis=0),
                stretch, out=dy[15:18])
    dy[18] = u[1]
    return dy


def _integrate(sec: RodSection, f, y, N, steps: int, record: bool):
    """RK4 over one segment from its base for the flat states ``y`` (19, k); returns the end state
    and, with ``record``, the states at every step (steps + 1, 19, k)."""
    h = sec.L / steps
    consts = (sec.lever, sec.d_o, sec.K[:, None], -f[:, None])
    out = [y] if record else None
    for _ in range(steps):
        k1 = _rhs(consts, y, N)
        k2 = _rhs(consts, y + (0.5 * h) * k1, N)
        k3 = _rhs(consts, y + (0.5 * h) * k2, N)
        k4 = _rhs(consts, y + h * k3, N)
        y = y + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        if record:
            out.append(y)
    return y, out


def _shoot(chain, acts, x, force, moment, gravity, steps, record=False):
    """Integrate the chain for the columns of ``x`` (6 + nseg, k).

    Returns ``(residual (6 + nseg, k), tip axis (3, k), tip frame (3, 3, k), records)``."""
    k = x.shape[1]
    R = np.repeat(_rz(acts[0].theta_M)[:, :, None], k, axis=2)
    p = np.zeros((3, k))
    n, m = x[0:3].copy(), x[3:6].copy()
    g = np.zeros(3) if gravity is None else np.asarray(gravity, dtype=float)
    compat, records = [], []
    for j, (sec, act) in enumerate(zip(chain, acts)):
        if j:
            # junction: advance q along the tip's axis (rigid), turn by this segment's θ_M
            # against the previous one's (Eq. 17's R_z(−α) R_z(α)); m is carried to the new point.
            R = np.einsum("ijk,jl->ilk", R, _rz(-acts[j - 1].theta_M) @ _rz(act.theta_M))
            step = act.q * R[:, 2]
            m = m - np.cross(step, n, axis=0)
            p = p + step
        N = x[6 + j]
        y = np.vstack([p, R.reshape(9, k), n, m, np.zeros((1, k))])
        y, rec = _integrate(sec, sec.weight * g, y, N, steps, record)
        p, R, n, m, a = y[0:3], y[3:12].reshape(3, 3, k), y[12:15], y[15:18], y[18]
        records.append(rec)
        if act.held == "position":
            compat.append(sec.lever * a + sec.axial_compliance * N - act.D_p)
        else:
            compat.append(N - act.N)
    tip = p
    F = np.asarray(force, dtype=float)[:, None]
    M = np.asarray(moment, dtype=float)[:, None]
    res = np.vstack([n - F, m - M, np.array(compat)])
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


def _unloaded(chain, acts):
    """The exact state without loads: no internal force or moment, each ``N`` at its unloaded
    value (held position) or the held one (:func:`free_pair_force`)."""
    N = [free_pair_force(s, a.D_p) if a.held == "position" else a.N for s, a in zip(chain, acts)]
    return np.concatenate([np.zeros(6), N])


def solve(chain, acts, *, force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0), gravity=None,
          steps: int = STEPS, guess=None, start: RodState | None = None) -> RodState:
    """Equilibrium of the chain ``chain`` (RodSection per segment) driven by ``acts`` (Actuation
    per segment) under a tip force ``force`` (N) and moment ``moment`` (N mm, about the tip axis
    point), both fixed in the first segment's base frame, and the tubes' weight along ``gravity``
    (in the same frame, in units of standard gravity: ``(-1, 0, 0)`` is 1 g along ``−x``; the
    weight per length is ``sec.weight`` times it).

    The equilibrium is the one **continued from the unloaded shape**: all loads are scaled by
    ``λ`` from 0 (where the state is known exactly: no internal force or moment, each ``N`` at its
    unloaded value) to 1, in steps that halve until Newton converges in a few undamped
    iterations, so that a large load follows its branch rather than jumping to another
    equilibrium (a folded-over one).  ``start``, a state of the same chain and actuation solved
    under other loads, is continued from instead (its loads to these).  ``guess`` (a
    :attr:`RodState.x`) is tried first at λ = 1 without continuation.
    Raises :class:`CatrFabError` if the branch cannot be followed to λ = 1 (a limit point: the
    load folds the segment over).
    """
    chain, acts = list(chain), _prepare(list(chain), acts, gravity, steps)
    if len(chain) != len(acts) or not chain:
        raise ValueError("one Actuation per RodSection, at least one")
    F, M = np.asarray(force, dtype=float), np.asarray(moment, dtype=float)
    g = None if gravity is None else np.asarray(gravity, dtype=float)
    if start is not None:
        F0, M0, g0 = (np.asarray(v, dtype=float) for v in start.loads)
        x_start = start.x
    else:
        F0, M0, g0, x_start = 0.0 * F, 0.0 * M, np.zeros(3), None
    g1 = np.zeros(3) if g is None else g

    def shooter(lam):
        gl = g0 + lam * (g1 - g0)
        return lambda cols: _shoot(chain, acts, cols, F0 + lam * (F - F0), M0 + lam * (M - M0),
                                   gl if np.any(gl) else None, steps)[0]

    with np.errstate(over="ignore", invalid="ignore"):  # a rejected Newton trial may blow up; it is damped
        x = None
        if guess is not None:
            x, _clean = _newton(shooter(1.0), np.asarray(guess, dtype=float))
        if x is None:
            # along a path that changes only the tip loads, dr/dλ = −[ΔF; ΔM; 0] is known: the
            # continuation then predicts each step along the tangent J⁻¹ [ΔF; ΔM; 0]
            tangent = np.concatenate([F - F0, M - M0, np.zeros(len(chain))]) if np.array_equal(g0, g1) else None
            x = _continue(shooter, _unloaded(chain, acts) if x_start is None else x_start, tangent)
    return _state(chain, acts, x, F, M, g, steps)


def _continue(shooter, x, tangent=None):
    """Continuation in the load factor λ from the exact state ``x`` at λ = 0; with ``tangent``
    (``−∂r/∂λ``) each step starts from the Euler predictor ``x + J⁻¹ tangent Δλ``, ``J`` the
    Jacobian at the last equilibrium, else from that equilibrium itself."""
    lam, step, J = 0.0, 1.0, None
    while lam < 1.0:
        step = min(step, 1.0 - lam)
        start = x
        if tangent is not None:
            if J is None:
                cols, h = _columns(x)
                J = _jacobian(shooter(lam)(cols), h)
            try:
                start = x + step * np.linalg.solve(J, tangent)
            except np.linalg.LinAlgError:
                start = x
        trial, clean, J_new = _newton(shooter(lam + step), start, _CLEAN_ITERATIONS, jacobian=True)
        if trial is not None and clean:
            x, lam, J = trial, lam + step, J_new
            step *= 2.0
            continue
        step *= 0.5
        if step < 1e-4:
            raise CatrFabError(f"rod: the equilibrium cannot be followed beyond {lam:.1%} of the load "
                               "from the unloaded shape (a limit point: the load folds the segment over)")
    return x


def _newton(shoot, x, iterations: int = _ITERATIONS, jacobian: bool = False):
    """Damped Newton on the shooting residual: ``(x, clean)``, ``clean`` when no step was damped;
    ``(None, False)`` if it does not converge in ``iterations``.  With ``jacobian`` a third item,
    the Jacobian at the last iterate (``None`` on failure).

    Hand-written rather than ``scipy.optimize.root``: every integration carries the Jacobian's
    columns along at almost no cost (numpy's per-call overhead dominates at 15 columns), so a
    full Newton step each time converges in 3–5 integrations where MINPACK's ``hybrj``, which
    also takes the Jacobian at every call, spent 12 on the paper segment.  A trial step is judged
    by the residual of the same integration that gives the next Jacobian."""
    scale, clean, step, dx, norm = None, True, 1.0, None, np.inf
    base = x
    for _ in range(iterations):
        trial = base if dx is None else base - step * dx
        cols, h = _columns(trial)
        res = shoot(cols)
        r = res[:, 0]
        if scale is None:
            J0 = _jacobian(res, h)
            scale = 1.0 / (np.abs(J0).max(axis=1) * (1.0 + np.abs(trial).max()))
        n_t = np.linalg.norm(r * scale)
        if dx is not None and not (np.isfinite(n_t) and n_t < norm):
            step *= 0.5  # damp: retry a shorter step from the same point
            clean = False
            if step < 1.0 / 256:
                return (None, False, None) if jacobian else (None, False)
            continue
        base, norm, step = trial, n_t, 1.0
        J = _jacobian(res, h)
        try:
            dx = np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            return (None, False, None) if jacobian else (None, False)
        if not np.all(np.isfinite(dx)):
            return (None, False, None) if jacobian else (None, False)
        if np.max(np.abs(dx) / (1.0 + np.abs(base))) < _STEP_TOL or norm < 1e-15:
            return (base - dx, clean, J) if jacobian else (base - dx, clean)
    return (None, False, None) if jacobian else (None, False)


def _state(chain, acts, x, force, moment, gravity, steps) -> RodState:
    cols, h = _columns(x)
    res, tip, tip_R, recs = _shoot(chain, acts, cols, force, moment, gravity, steps, record=True)
    s, axis, Rs, us = [], [], [], []
    for j, (sec, rec) in enumerate(zip(chain, recs)):
        y = np.stack([r[:, 0] for r in rec])  # (steps + 1, 19)
        p, R, n, m = y[:, 0:3], y[:, 3:12].reshape(-1, 3, 3), y[:, 12:15], y[:, 15:18]
        u = _curvature(sec, np.moveaxis(R, 0, -1), n.T, m.T, x[6 + j]).T
        s.append(np.linspace(0.0, sec.L, steps + 1))
        axis.append(p)
        Rs.append(R)
        us.append(u)
    jac = {"x": _jacobian(res, h), "tip": _jacobian(tip, h),
           "rot": _jacobian(_rotvec(tip_R, tip_R[:, :, 0]), h)}
    loads = (np.asarray(force, dtype=float).copy(), np.asarray(moment, dtype=float).copy(),
             np.zeros(3) if gravity is None else np.asarray(gravity, dtype=float).copy())
    return RodState(s=s, axis=axis, R=Rs, u=us, N=[float(v) for v in x[6:]], base_force=x[0:3].copy(),
                    base_moment=x[3:6].copy(), tip=tip[:, 0].copy(), tip_R=tip_R[:, :, 0].copy(), x=x.copy(),
                    jac=jac, loads=loads)


def compliance(state: RodState, force_held=()) -> np.ndarray:
    """The linearised 6×6 tip compliance at ``state`` (base frame): ``[δc; δψ] = C [δF; δM]`` with
    ``c`` the tip axis point (mm), ``ψ`` the tip rotation vector (rad), ``F`` (N) and ``M`` (N mm,
    about the tip axis point) dead loads.  From the shooting Jacobian ``J``: the tip residuals
    move with the loads by ``∂r/∂(F, M) = −I``, so ``δx = −J⁻¹ ∂r/∂w δw`` and
    ``C = [∂c/∂x; ∂ψ/∂x] δx/δw``.

    ``force_held``: segments (indices) whose actuator is taken as holding its force for this
    linearisation, whatever held it in the solve: their row of ``J`` becomes ``δN = 0``.  At an
    equilibrium both holds share the state, so one solve gives both compliances."""
    J = state.jac["x"].copy()
    for j in force_held:
        J[6 + j] = 0.0
        J[6 + j, 6 + j] = 1.0
    dr = np.zeros((J.shape[0], 6))
    dr[0:6, 0:6] = -np.eye(6)
    dx = -np.linalg.solve(J, dr)
    return np.vstack([state.jac["tip"], state.jac["rot"]]) @ dx
