"""Algorithm 1 of the paper and the ε-constraint Pareto front (paper Sec. III-(3); docs/model.md §5).

Stage 1 finds each objective's own optimum, ``S_1m = argmin f1`` and ``S_2m = argmin f2``
(lexicographic: ties in one objective are broken by the other, so both are Pareto-optimal).
Stage 2 minimises ``f1`` subject to ``f2 ≤ ε f2m`` while ``ε`` is tightened by 0.01 per step
from ``ε_0 = f2(S_1m) / f2m`` (where the constraint starts to bite) to 1; the solutions, with the
two stage-1 optima, trace the front.  When the paper's 0.01 steps would need more than
``max_points`` solves, ``ε`` is spaced geometrically instead (the summary says which).

Each ε-problem is a two-variable problem in ``(β_o, β_i)``: :class:`~catr_fab.optimise.model.PairModel`
has already resolved ``N`` (integer), ``n`` (odd) and every other variable exactly for each
``(β_o, β_i)``.  It is solved globally on a grid (two passes: the whole β box, then the feasible
box) and polished by a nested zoom to :data:`~catr_fab.tolerances.OPTIMISE_BETA` rad.

The only continuous relaxation in the problem, the closure term ``N d_s = L d_s / (d_s + d_g)``
with ``N`` free, is a linear-fractional program: :func:`relaxation_bound` solves it as a
Charnes–Cooper LP with cvxpy, which bounds what integrality of ``N`` costs (the
``integrality_gap`` of the summary).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from catr_fab import tolerances
from catr_fab.optimise.model import PairModel, PairPoint
from catr_fab.design import slit_geometry

__all__ = ["Solution", "Front", "Search", "trace_front", "pick_knee", "relaxation_bound", "diagnose",
           "nondominated"]

_GRID = 201
_ZOOM = 17  # points per axis and level; the box shrinks 8× per level


@dataclass(frozen=True, slots=True)
class Solution:
    """A solved point: spine angles (rad), objectives, the ε it answers (``None`` for stage 1)."""

    beta_o: float
    beta_i: float
    f1: float
    f2: float
    eps: float | None = None


@dataclass
class Front:
    """The traced front of one pair.

    points : Pareto designs sorted by ``f1`` (ascending); eps : the ε of each (``None`` for the
        stage-1 optimum S_1m, which answers no ε; 1.0 for S_2m).
    s1m, s2m : stage-1 optima; f1m, f2m : their objective values.
    schedule : how ε was stepped; degenerate : the front is a single point.
    """

    points: list[PairPoint]
    eps: list[float | None]
    s1m: PairPoint
    s2m: PairPoint
    f1m: float
    f2m: float
    eps0: float
    schedule: str
    degenerate: bool
    solves: int = 0
    notes: list[str] = field(default_factory=list)


def _lex(primary, secondary):
    """Index of the lexicographic minimum of two same-shape arrays (``inf`` excluded by caller)."""
    flat_p = primary.ravel()
    best = flat_p.min()
    if not np.isfinite(best):
        return None
    ties = np.flatnonzero(flat_p == best)
    return int(ties[np.argmin(secondary.ravel()[ties])])


class Search:
    """Global grid plus zoom for the ε-problems of one :class:`PairModel`."""

    def __init__(self, pm: PairModel, grid: int = _GRID):
        self.pm = pm
        lo_o, hi_o = pm.outer.beta_lo, pm.outer.beta_hi
        lo_i, hi_i = pm.inner.beta_lo, pm.inner.beta_hi
        self.box = (lo_o, hi_o, lo_i, hi_i)
        bo = np.linspace(lo_o, hi_o, grid)
        bi = np.linspace(lo_i, hi_i, grid)
        F1, F2, _ = pm.evaluate(bo, bi)
        self.evaluations = bo.size * bi.size
        feas = np.isfinite(F1)
        self.feasible = bool(feas.any())
        if self.feasible:
            # Second pass on the feasible box, one coarse step wider on each side.
            io = np.flatnonzero(feas.any(axis=1))
            ii = np.flatnonzero(feas.any(axis=0))
            so, si = bo[1] - bo[0], bi[1] - bi[0]
            a_o, b_o = max(lo_o, bo[io[0]] - so), min(hi_o, bo[io[-1]] + so)
            a_i, b_i = max(lo_i, bi[ii[0]] - si), min(hi_i, bi[ii[-1]] + si)
            bo = np.linspace(a_o, b_o, grid)
            bi = np.linspace(a_i, b_i, grid)
            F1, F2, _ = pm.evaluate(bo, bi)
            self.evaluations += bo.size * bi.size
        self.bo, self.bi, self.F1, self.F2 = bo, bi, F1, F2
        self.seeds: list[tuple[float, float]] = []
        self.step = (bo[1] - bo[0] if bo.size > 1 else 1.0, bi[1] - bi[0] if bi.size > 1 else 1.0)

    def _masked(self, F1, F2, objective, f1_max, f2_max):
        ok = np.isfinite(F1) & (F2 <= f2_max) & (F1 <= f1_max)
        if objective == "f1":
            return np.where(ok, F1, np.inf), np.where(ok, F2, np.inf)
        return np.where(ok, F2, np.inf), np.where(ok, F1, np.inf)

    def solve(self, objective: str = "f1", f1_max: float = math.inf, f2_max: float = math.inf,
              eps: float | None = None) -> Solution | None:
        """``argmin`` of ``objective`` subject to ``f1 ≤ f1_max`` and ``f2 ≤ f2_max`` (lexicographic)."""
        P, S = self._masked(self.F1, self.F2, objective, f1_max, f2_max)
        k = _lex(P, S)
        best = (math.inf, math.inf, math.nan, math.nan)
        if k is not None:
            i, j = np.unravel_index(k, P.shape)
            best = (P[i, j], S[i, j], float(self.bo[i]), float(self.bi[j]))
        # Earlier solutions are starting points too: near ε = 1 no grid point may satisfy
        # f2 ≤ ε f2m, while the stage-1 optimum S_2m does.
        for so, si in self.seeds:
            F1, F2, _ = self.pm.evaluate([so], [si])
            P1, S1 = self._masked(F1, F2, objective, f1_max, f2_max)
            if (P1[0, 0], S1[0, 0]) < best[:2]:
                best = (P1[0, 0], S1[0, 0], so, si)
        if not np.isfinite(best[0]):
            return None
        lo_o, hi_o, lo_i, hi_i = self.box
        ho, hi = 2.0 * self.step[0], 2.0 * self.step[1]
        pm = self.pm
        while max(ho, hi) > tolerances.OPTIMISE_BETA:
            bo = np.unique(np.clip(best[2] + np.linspace(-ho, ho, _ZOOM), lo_o, hi_o))
            bi = np.unique(np.clip(best[3] + np.linspace(-hi, hi, _ZOOM), lo_i, hi_i))
            F1, F2, _ = pm.evaluate(bo, bi)
            self.evaluations += bo.size * bi.size
            P, S = self._masked(F1, F2, objective, f1_max, f2_max)
            k = _lex(P, S)
            if k is not None:
                i, j = np.unravel_index(k, P.shape)
                if (P[i, j], S[i, j]) < best[:2]:
                    best = (P[i, j], S[i, j], float(bo[i]), float(bi[j]))
            ho /= 8.0
            hi /= 8.0
        f1, f2 = (best[0], best[1]) if objective == "f1" else (best[1], best[0])
        # Keep the stage-1 optima and the latest solution (a warm start for the next ε).
        self.seeds = self.seeds[:2] + [(best[2], best[3])]
        return Solution(best[2], best[3], float(f1), float(f2), eps)


def nondominated(points: list, key=lambda p: (p.f1, p.f2)) -> list[int]:
    """Indices of the non-dominated items (minimising both keys), sorted by the first key."""
    vals = [key(p) for p in points]
    order = sorted(range(len(points)), key=lambda k: vals[k])
    out, best2 = [], math.inf
    for k in order:
        if vals[k][1] < best2 * (1.0 - 1e-12):
            out.append(k)
            best2 = vals[k][1]
    return out


def _schedule(eps0: float, step: float, min_points: int, max_points: int, i_max: int) -> tuple[list[float], str]:
    """The ε values of stage 2 and a sentence saying how they were chosen."""
    n_paper = int(math.floor((eps0 - 1.0) / step + 1e-9))
    cap = min(max_points, i_max)
    if n_paper > cap:
        eps = list(np.exp(np.linspace(math.log(eps0), 0.0, cap + 1))[1:])
        return eps, (f"geometric: {cap} steps of ε from {eps0:.4f} to 1 (the paper's {step:g} steps "
                     f"would need {n_paper} solves, more than the {cap} allowed)")
    if n_paper < min_points:
        fine = (eps0 - 1.0) / min_points
        eps = [eps0 - fine * (k + 1) for k in range(min_points)]
        return eps, (f"linear: ε from {eps0:.4f} to 1 in {min_points} steps of {fine:.3g} (finer than "
                     f"the paper's {step:g}, which gives only {n_paper} points on this front)")
    eps = [eps0 - step * (k + 1) for k in range(n_paper)] + [1.0]
    return [e for e in eps if e >= 1.0], f"paper: ε from {eps0:.4f} tightened by {step:g} per step to 1"


def trace_front(pm: PairModel, eps_step: float = 0.01, min_points: int = 25, max_points: int = 120,
                i_max: int = 1000, progress=None, search: Search | None = None) -> Front | None:
    """Algorithm 1 (stage 1, then stage 2 swept over ε) for one pair; ``None`` if infeasible.

    Parameters
    ----------
    pm : the pair model.  eps_step : the paper's ε decrement (0.01).
    min_points, max_points : fewest / most stage-2 solves; outside them ε is spaced linearly
        finer than the paper's step, or geometrically.
    i_max : the paper's iteration cap.
    progress : optional ``callable(done, total)``.
    """
    search = search or Search(pm)
    if not search.feasible:
        return None
    s1 = search.solve("f1")
    s2 = search.solve("f2")
    p1, p2 = pm.point(s1.beta_o, s1.beta_i), pm.point(s2.beta_o, s2.beta_i)
    f1m, f2m = p1.f1, p2.f2
    eps0 = p1.f2 / f2m
    notes = []
    if eps0 <= 1.0 + 1e-9:
        degenerate = True
        eps_list, schedule = [], "none: f2(S_1m) = f2m, both objectives share one optimum"
        notes.append("degenerate: the stage-1 optima coincide, so no ε constrains anything and the "
                     "front is one point")
    else:
        degenerate = False
        eps_list, schedule = _schedule(eps0, eps_step, min_points, max_points, i_max)
    sols = [(p1, None), (p2, 1.0)]
    total = len(eps_list)
    lost = 0
    for k, e in enumerate(eps_list):
        s = search.solve("f1", f2_max=e * f2m * (1.0 + 1e-12), eps=e)
        p = pm.point(s.beta_o, s.beta_i) if s is not None else None
        if p is not None:
            sols.append((p, e))
        else:
            lost += 1
        if progress is not None:
            progress(k + 1, total)
    if lost:
        notes.append(f"{lost} of {total} ε-problems returned no realisable design (left out of the front)")
    keep = nondominated([s[0] for s in sols])
    points = [sols[k][0] for k in keep]
    eps = [sols[k][1] for k in keep]
    return Front(points=points, eps=eps, s1m=p1, s2m=p2, f1m=f1m, f2m=f2m, eps0=eps0,
                 schedule=schedule, degenerate=degenerate or len(points) == 1,
                 solves=2 + total, notes=notes)


def pick_knee(points: list[PairPoint]) -> int:
    """Knee of a front: the point farthest below the chord joining its ends in (log f1, log f2).

    Both objectives are reciprocals spanning decades, so the chord is drawn in log space after
    scaling each axis to [0, 1].  One point: itself; two: the first (lower ``f1``).
    """
    if len(points) <= 2:
        return 0
    x = np.log([p.f1 for p in points])
    y = np.log([p.f2 for p in points])
    x = (x - x.min()) / (np.ptp(x) or 1.0)
    y = (y - y.min()) / (np.ptp(y) or 1.0)
    # The chord runs from (0, 1) to (1, 0): distance below it is (1 - x - y) / sqrt 2.
    return int(np.argmax(1.0 - x - y))


def relaxation_bound(pm: PairModel, beta_o: float, beta_i: float) -> dict:
    """Upper bound on the closure value ``K`` with ``N`` continuous (Charnes–Cooper LP, cvxpy).

    For each tube and odd ``n`` the slit density ``N d_s = L d_s / (d_s + d_g)`` is
    linear-fractional in ``(d_s, d_g)``; with ``t = 1/(d_s + d_g)``, ``y = t d_s``, ``z = t d_g``
    it becomes the LP ``max L y`` s.t. ``y + z = 1``, ``t·lo ≤ y ≤ t·hi``, the ``d_g`` bounds,
    the web ``t·web = z - t d_h ≥ t m`` and ``N = L t`` within Table I.  ``hi`` is the largest
    ``d_s`` at ``θ_s,max`` (widest necks): the end clearance ``centreline_neck ≥ d_s`` and the
    material neck ``centreline_neck - d_s ≥ m`` (:func:`catr_fab.design.slit_geometry.material_neck`,
    ``l_s - 2a - d_s``, the same function the search and the fabrication check use).  The outer
    tube's density becomes its opening travel at ``θ_s,max`` (the largest ``1/cos θ_s``), the
    inner's its closing travel.  ``K ≤ min(outer, inner, caps)``; the integer optimum is compared
    with it.

    Returns ``{"K_relaxed", "K_integer", "integrality_gap", "tube_density_relaxed", "solver"}``;
    ``integrality_gap`` is ``None`` when there is no feasible relaxed point.
    """
    import cvxpy as cp

    f = pm.form
    values = {}
    for tm, beta in ((pm.outer, beta_o), (pm.inner, beta_i)):
        best = -math.inf
        th = tm.th_max
        for n in tm.ns:
            ls = float(tm.half_period(beta, n) + slit_geometry.flank_run(tm.dh, th))
            if not (tm.ls_min <= ls <= tm.ls_max):
                continue
            ds_hi = tm.ds_max
            if f.physical:
                neck = float(slit_geometry.centreline_neck(ls, tm.dh, th))
                ds_hi = min(ds_hi, neck - f.margin, float(slit_geometry.material_neck(ls, tm.dh, th, 0.0)) - tm.m)
            ds_lo = max(tm.ds_min, tm.kerf)
            if ds_hi < ds_lo:
                continue
            y, z, t = cp.Variable(), cp.Variable(), cp.Variable(nonneg=True)
            cons = [y + z == 1, y >= t * ds_lo, y <= t * ds_hi, z >= t * tm.dg_min, z <= t * tm.dg_max,
                    tm.L * t >= f.bounds["N"][0], tm.L * t <= f.bounds["N"][1]]
            if f.physical:
                cons.append(z - t * tm.dh >= t * tm.m)
            prob = cp.Problem(cp.Maximize(tm.L * y), cons)
            prob.solve(solver=cp.CLARABEL)
            if prob.status in ("optimal", "optimal_inaccurate"):
                best = max(best, float(tm.travel(1.0, float(prob.value), th)))
        values[tm.role] = best
    _, _, _, _, d_o, d_i, _, _, s_o, s_i = pm.tube_data([beta_o], [beta_i])
    _, cap = pm.caps(d_o, d_i, s_o, s_i)
    K_rel = min(values["outer"], values["inner"], float(cap[0, 0]))
    _, _, K = pm.evaluate([beta_o], [beta_i])
    K_int = float(K[0, 0])
    finite = math.isfinite(K_rel) and K_rel > 0
    return {"K_relaxed": K_rel if finite else None, "K_integer": K_int if math.isfinite(K_int) else None,
            "integrality_gap": (K_rel - K_int) / K_rel if finite and math.isfinite(K_int) else None,
            "tube_density_relaxed": {k: (v if math.isfinite(v) else None) for k, v in values.items()},
            "solver": "cvxpy CLARABEL (Charnes–Cooper LP)"}


def diagnose(pm: PairModel, grid: int = 121) -> dict:
    """Why a physical problem has no feasible design: the limits each requirement sets.

    Returns the least reachable push lock ``θ_U`` (the paper's ``θ_o^U``) and spine strain over
    all geometrically feasible designs (slit bounds, necks, web), ignoring stroke and strain.
    """
    bo = np.linspace(pm.outer.beta_lo, pm.outer.beta_hi, grid)
    bi = np.linspace(pm.inner.beta_lo, pm.inner.beta_hi, grid)
    K = pm.lowest_K(bo, bi)
    _, _, _, _, d_o, d_i, _, _, s_o, s_i = pm.tube_data(bo, bi)
    dd = d_o[:, None] + d_i[None, :]
    ok = np.isfinite(K)
    out = {"geometric": bool(ok.any())}
    if not ok.any():
        out["message"] = "no (N, n, d_s, d_h, θ_s) satisfies Table I with the neck, web and spine rules"
        return out
    f = pm.form
    theta = np.where(ok, K / dd, np.inf)
    eps_o = theta * s_o[:, None]
    eps_i = theta * s_i[None, :]
    ratio = np.maximum(eps_o / f.strain_limit[0], eps_i / f.strain_limit[1])
    k = int(np.argmin(np.where(ok, ratio, np.inf)))
    i, j = np.unravel_index(k, ratio.shape)
    Kmin = float(np.min(np.where(ok, K, np.inf)))
    th_min = float(theta.min())
    out.update({
        "K_min": Kmin,
        "stroke_push": f.stroke_push,
        "theta_push_min": th_min,
        "least_strain_ratio": float(ratio[i, j]),
        "least_strain": (float(eps_o[i, j]), float(eps_i[i, j])),
        "at_beta": (float(bo[i]), float(bi[j])),
    })
    reasons = []
    if Kmin > f.stroke_push:
        reasons.append(f"Table I puts the push lock at D_p ≥ +{Kmin:.3f} mm on every design, beyond the "
                       f"+{f.stroke_push:g} mm push stroke")
    if ratio[i, j] > 1.0:
        k = f.strain_factor
        model = ("spine strain" if k == (1.0, 1.0) else
                 f"FE peak strain (the uniform-curvature bound times the FE concentration k = {k[0]:.3g} outer, "
                 f"{k[1]:.3g} inner, of the design the FE solved last)")
        reasons.append(
            f"the least {model} any design reaches at its push lock is {eps_o[i, j]:.3%} (outer) / "
            f"{eps_i[i, j]:.3%} (inner) against limits {f.strain_limit[0]:.2%} / {f.strain_limit[1]:.2%}: "
            f"Table I (d_s ≥ {pm.inner.ds_min:g} mm, d_g ≤ {pm.inner.dg_max:g} mm, l_s ≤ {pm.inner.ls_max:g} mm, "
            f"θ_s ≥ {math.degrees(pm.inner.th_min):.0f}°) and the neck rules keep the closure value "
            f"N_o d_s^o / cos θ_s^o = N_i d_s^i ≥ {Kmin:.3f} mm, so the push lock is ≥ "
            f"{math.degrees(th_min):.0f}° on every design")
    if math.isfinite(f.theta_max) and th_min > f.theta_max:
        reasons.append(f"the least push lock any design reaches is {math.degrees(th_min):.1f}°, above the "
                       f"θ_up cap {math.degrees(f.theta_max):.1f}°")
    out["message"] = "; ".join(reasons) or "no design meets the push stroke, strain and θ_up limits together"
    return out
