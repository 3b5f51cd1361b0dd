"""Inverse kinematics: a fast bounded Levenberg–Marquardt solver and the paper's GA baseline.

docs/model.md §6, paper Eq. (IK_Con_Op) and the ``ω_D`` smoothing term of Section IV.

Target and error weighting
--------------------------
A target is a tip position ``P* (mm)`` and, optionally, a unit pointing direction ``n*``
(``O3Z3``, the third column of the tip rotation).  Both solvers minimise the residual
``r = [P - P*, ℓ (n - n*)]`` where ``ℓ = direction_weight`` (default
:data:`DIRECTION_WEIGHT` = 10 mm): a chordal direction error of 1 rad costs as much as 10 mm of
position error, i.e. 1° ≈ 0.17 mm.  For a reachable target both parts go to zero and ``ℓ`` only
shapes the path of the iterations; for an unreachable one it decides the compromise returned.
Reported errors are separate: ``position_error = |P - P*|`` (mm) and
``direction_error = angle(n, n*)`` (rad; ``nan`` without a direction).

Fast solver (:class:`FastIK`)
-----------------------------
* analytic Jacobian (:mod:`catr_fab.kinematics.jacobian`), Levenberg–Marquardt on the normal equations with
  Marquardt scaling, steps projected onto the bounds (``q``, ``D_p``; a full-turn ``θ_M`` range
  is treated as periodic and wrapped into range at the end).  The ``D_p`` bounds are the stroke
  cut by the segment locks (:meth:`RobotModel.bounds`, docs/model.md §3.4): no solution of
  either solver lies past a lock, where the pose would no longer move with ``D_p``;
* one branch per solve: a segment ``j ≥ 1`` is either retracted (``q_j < 0``, ``α_j = α_{j-1}``)
  or extended (``q_j ≥ 0``) for the whole solve, because ``α_j`` jumps at ``q_j = 0``;
* **cold start, global over branches**: a seeded table of FK samples covering every branch
  (both push/pull signs of every ``D_p``, retracted and extended distal, stratified so each
  branch gets half the samples of ``q_j``) is searched with a k-d tree in rotation-invariant
  features (with a full-turn ``θ_M`` the pose rotates rigidly with a common ``θ_M`` offset, so
  the table fixes ``θ_M^1 = 0`` and each candidate is turned to the target's azimuth).  The
  ``k`` nearest candidates are refined in order until one converges; the ``(θ_M, D_p)`` ↔
  ``(θ_M + π, -D_p)`` twins are distinct table entries, so both are tried;
* **warm start along a path**: each target starts from the previous solution on the same
  branch; if that fails, the other branch of ``q_j`` and then the cold start are tried, and the
  converged solution closest to the previous one is kept;
* unreachable targets return the closest pose found (smallest weighted residual) with
  ``reachable = False``.

The paper's GA baseline lives in :mod:`catr_fab.kinematics.ga`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from catr_fab import tolerances
from catr_fab.errors import InputError
from catr_fab.kinematics.jacobian import VectorOps, chain_constants, kernel, kernel_scalar
from catr_fab.kinematics.fk import RobotModel, forward

__all__ = [
    "DIRECTION_WEIGHT",
    "IKResult",
    "FastIK",
    "solve_fast",
    "check_targets",
    "pose_errors",
    "line_path",
]

#: Weight ``ℓ`` (mm) of the chordal direction error against the position error (see module doc).
DIRECTION_WEIGHT = 10.0

TWO_PI = 2.0 * math.pi

#: A cold target none of whose ``candidates`` nearest table entries converges is retried from
#: the next ``(_FALLBACK - 1) × candidates``: rare (≈ 1 in 1,000 random targets, near a stroke
#: limit where the table is thin), so it costs time only there and on unreachable targets.
_FALLBACK = 4
#: Largest feature (mm) a cold start looks up: see ``FastIK._cold_starts``.
_FAR = 1e6


@dataclass
class IKResult:
    """Solutions for ``m`` targets.

    A : (m, 3k) float — actuation rows ``(q, D_p, θ_M)`` per segment (mm, rad), ``θ_M`` in range.
    position_error : (m,) float, mm.
    direction_error : (m,) float, rad (``nan`` when no direction was given).
    reachable : (m,) bool — both errors within :data:`~catr_fab.tolerances.IK_POSITION` and
        :data:`~catr_fab.tolerances.IK_DIRECTION`.
    seconds : (m,) float — wall time of each target (amortised over the batch in
        :meth:`FastIK.solve_batch`).
    iterations : (m,) int — solver iterations (LM steps, or GA generations × population).
    method : "fast" or "ga".
    """

    A: np.ndarray
    position_error: np.ndarray
    direction_error: np.ndarray
    reachable: np.ndarray
    seconds: np.ndarray
    iterations: np.ndarray
    method: str
    columns: tuple[str, ...] = field(default=())

    def rows(self) -> list[dict]:
        """docs/model.md §8 ``ik`` solution dicts (plus ``reachable``)."""
        out = []
        for k in range(self.A.shape[0]):
            d = {c: float(v) for c, v in zip(self.columns, self.A[k])}
            de = float(self.direction_error[k])
            d.update(position_error=float(self.position_error[k]),
                     direction_error=None if math.isnan(de) else de,
                     seconds=float(self.seconds[k]), reachable=bool(self.reachable[k]))
            out.append(d)
        return out


def check_targets(model: RobotModel, positions, directions):
    P = np.asarray(positions, dtype=float)
    if P.ndim == 1:
        P = P[None, :]
    if P.ndim != 2 or P.shape[1] != 3 or not np.all(np.isfinite(P)):
        raise InputError(f"IK targets must be finite (m, 3) positions in mm, got shape {P.shape}")
    N = None
    if directions is not None:
        N = np.asarray(directions, dtype=float)
        if N.ndim == 1:
            N = N[None, :]
        if N.shape != P.shape or not np.all(np.isfinite(N)):
            raise InputError(f"IK directions must be finite (m, 3) like the positions, got shape {N.shape}")
        norm = np.linalg.norm(N, axis=1)
        bad = np.flatnonzero(np.abs(norm - 1.0) > tolerances.UNIT_VECTOR)
        if bad.size:
            k = int(bad[0])
            raise InputError(f"target {k}: direction (nx, ny, nz) has length {norm[k]:.6g}, "
                             f"expected a unit vector (±{tolerances.UNIT_VECTOR})")
        N = N / norm[:, None]
    return P, N


def pose_errors(P, n, Pt, Nt):
    pe = np.linalg.norm(P - Pt, axis=-1)
    if Nt is None:
        de = np.full(pe.shape, np.nan)
    else:
        de = 2.0 * np.arcsin(np.clip(0.5 * np.linalg.norm(n - Nt, axis=-1), 0.0, 1.0))
    return pe, de


def _solve_small(Am, b):
    """Solve the small SPD system ``Am x = b`` (lists) by Cholesky; ``None`` if not SPD."""
    n = len(b)
    Lm = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = Am[i][j]
            for k in range(j):
                s -= Lm[i][k] * Lm[j][k]
            if i == j:
                if s <= 0.0:
                    return None
                Lm[i][i] = math.sqrt(s)
            else:
                Lm[i][j] = s / Lm[j][j]
    y = [0.0] * n
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= Lm[i][k] * y[k]
        y[i] = s / Lm[i][i]
    x = [0.0] * n
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= Lm[k][i] * x[k]
        x[i] = s / Lm[i][i]
    return x


class FastIK:
    """Bounded LM inverse kinematics with a global cold start (see the module docstring).

    Parameters
    ----------
    model : RobotModel
    direction_weight : float, mm — ``ℓ`` of the residual.
    table_size : int — FK samples of the cold-start table.
    candidates : int — nearest table entries tried per cold target (then up to 4× as many).
    max_iter : int — LM iterations per start.
    seed : int — the table is reproducible.
    """

    def __init__(self, model: RobotModel, *, direction_weight: float = DIRECTION_WEIGHT,
                 table_size: int = 20000, candidates: int = 12, max_iter: int = 40, seed: int = 0):
        from scipy.spatial import cKDTree

        self.model = model
        self.w = float(direction_weight)
        self.max_iter = int(max_iter)
        self.candidates = int(candidates)
        self.consts = chain_constants(model)
        lo, hi = model.bounds()
        self.lo, self.hi = lo, hi
        k = len(model.segments)
        self.k = k
        self.periodic = np.zeros(3 * k, bool)
        self.free = hi > lo
        for j, s in enumerate(model.segments):
            self.periodic[3 * j + 2] = (s.rotation[1] - s.rotation[0]) >= TWO_PI - 1e-9
        #: Common θ_M offset turns the pose rigidly only if every θ_M is a full turn.
        self.symmetric = bool(np.all(self.periodic[2::3]))
        # Segments j >= 1 whose q range straddles 0 have a retracted and an extended branch.
        self.split = [j for j in range(1, k) if lo[3 * j] < 0.0 <= hi[3 * j]]
        rng = np.random.default_rng(seed)
        T = lo + (hi - lo) * rng.random((table_size, 3 * k))
        for j in self.split:
            half = rng.random(table_size) < 0.5
            T[:, 3 * j] = np.where(half, lo[3 * j] * rng.random(table_size), hi[3 * j] * rng.random(table_size))
        if self.symmetric:
            T[:, 2] = 0.0
        poses = forward(model, T)
        self.table = T
        self.table_azimuth = self._azimuth(poses.positions, poses.directions)
        self.tree_full = cKDTree(self._features(poses.positions, poses.directions, self.table_azimuth))
        self.tree_pos = cKDTree(self._features(poses.positions, None, self.table_azimuth))

    # ------------------------------------------------------------------ cold-start features

    def _azimuth(self, P, N):
        if not self.symmetric:
            return np.zeros(P.shape[0])
        rho = np.hypot(P[:, 0], P[:, 1])
        az = np.arctan2(P[:, 1], P[:, 0])
        if N is not None:
            # On the axis the position has no azimuth; use the direction's.
            az = np.where(rho > 1e-9, az, np.arctan2(N[:, 1], N[:, 0]))
        return az

    def _features(self, P, N, az):
        if self.symmetric:
            c, s = np.cos(az), np.sin(az)
            cols = [c * P[:, 0] + s * P[:, 1], P[:, 2]]
            if N is not None:
                cols += [self.w * (c * N[:, 0] + s * N[:, 1]), self.w * (-s * N[:, 0] + c * N[:, 1]),
                         self.w * N[:, 2]]
        else:
            cols = [P[:, 0], P[:, 1], P[:, 2]]
            if N is not None:
                cols += [self.w * N[:, 0], self.w * N[:, 1], self.w * N[:, 2]]
        return np.column_stack(cols)

    def _cold_starts(self, Pt, Nt, count):
        """``(m, count, 3k)`` starting rows for targets ``Pt (m, 3)``, nearest first."""
        az = self._azimuth(Pt, Nt)
        # Features of a target kilometres away (finite, but its squared distances overflow to
        # inf, and the k-d tree then finds no neighbour) are pulled in to 1e6 mm: the nearest
        # table rows are then those towards it, as for any unreachable target.
        F = np.clip(self._features(Pt, Nt, az), -_FAR, _FAR)
        tree = self.tree_full if Nt is not None else self.tree_pos
        _, idx = tree.query(F, k=count)
        idx = np.asarray(idx).reshape(Pt.shape[0], count)
        X = self.table[idx].copy()
        if self.symmetric:
            d = az[:, None] - self.table_azimuth[idx]
            X[:, :, 2::3] += d[:, :, None]
        return X

    # ---------------------------------------------------------------------- branch bounds

    def _branch_bounds(self, x):
        lo, hi = self.lo.copy(), self.hi.copy()
        for j in self.split:
            if x[3 * j] < 0.0:
                hi[3 * j] = -tolerances.RETRACT_EPS
            else:
                lo[3 * j] = 0.0
        return lo, hi

    def _finish(self, x):
        """Wrap periodic ``θ_M`` into range; give retracted segments the ``θ_M`` their locked
        ``α`` implies (so ``q_j = 0`` and ``q_j < 0`` mean the same pose at the boundary)."""
        x = np.array(x, dtype=float)
        for j in range(1, self.k):
            if x[3 * j] < 0.0:
                alpha_prev = self._alpha(x, j - 1)
                psi = math.pi if x[3 * j + 1] < 0 else 0.0
                i = 3 * j + 2
                th = self.lo[i] + (alpha_prev - psi - self.lo[i]) % TWO_PI
                # a limited rotation range may not hold it; any value is the same pose while
                # retracted, so clip (only the q_j → 0 continuity is lost)
                x[i] = th if self.periodic[i] else min(max(th, self.lo[i]), self.hi[i])
        for i in np.flatnonzero(self.periodic):
            x[i] = self.lo[i] + (x[i] - self.lo[i]) % TWO_PI
        return x

    def _alpha(self, x, j):
        if j >= 1 and x[3 * j] < 0.0:
            return self._alpha(x, j - 1)
        return x[3 * j + 2] + (math.pi if x[3 * j + 1] < 0 else 0.0)

    # ----------------------------------------------------------------------- scalar solve

    def _lm(self, x0, pt, nt, max_iter):
        """One LM run from ``x0`` (list) on its branch. Returns ``(x, pe, de, cost, iters)``."""
        w = self.w
        consts = self.consts
        lo, hi = (v.tolist() for v in self._branch_bounds(x0))  # floats: numpy scalars are slow here
        per = self.periodic.tolist()
        free = [i for i in range(len(x0)) if self.free[i]]
        x = [min(max(v, lo[i]), hi[i]) if not per[i] else v for i, v in enumerate(x0)]
        tol_p = tolerances.IK_POSITION * 1e-3
        tol_d = tolerances.IK_DIRECTION * 1e-3
        has_n = nt is not None

        def evaluate(xx):
            P, n, cols = kernel_scalar(consts, xx)
            r = [P[0] - pt[0], P[1] - pt[1], P[2] - pt[2]]
            if has_n:
                r += [w * (n[0] - nt[0]), w * (n[1] - nt[1]), w * (n[2] - nt[2])]
            return P, n, cols, r

        _P, _n, cols, r = evaluate(x)
        cost = sum(v * v for v in r)
        lam = 1e-4
        it = 0
        for it in range(1, max_iter + 1):
            pe = math.hypot(r[0], r[1], r[2])   # no overflow for a target far out of reach
            de = math.sqrt(sum(v * v for v in r[3:])) / w if has_n else 0.0
            if pe <= tol_p and de <= tol_d:
                it -= 1
                break
            if has_n:
                Jc = [[c[0], c[1], c[2], w * c[3], w * c[4], w * c[5]] for c in (cols[i] for i in free)]
            else:
                Jc = [[c[0], c[1], c[2]] for c in (cols[i] for i in free)]
            g = [-sum([a * b for a, b in zip(col, r)]) for col in Jc]
            # Active set: a variable on a bound whose descent direction points outward is held
            # there for this step (a clipped step would stall the iteration on the bound).
            act = [a for a, i in enumerate(free)
                   if per[i] or not ((x[i] >= hi[i] and g[a] > 0) or (x[i] <= lo[i] and g[a] < 0))]
            Jc = [Jc[a] for a in act]
            Jtr = [g[a] for a in act]
            step_vars = [free[a] for a in act]
            nf = len(act)
            if nf == 0:
                break
            JtJ = [[0.0] * nf for _ in range(nf)]
            for a in range(nf):
                ca_ = Jc[a]
                for b in range(a + 1):
                    JtJ[a][b] = JtJ[b][a] = sum([u * v for u, v in zip(ca_, Jc[b])])
            accepted = False
            while lam < 1e10:
                Am = [row[:] for row in JtJ]
                for a in range(nf):
                    Am[a][a] += lam * (JtJ[a][a] + 1e-9)
                d = _solve_small(Am, Jtr)
                if d is None:
                    lam *= 10.0
                    continue
                xn = list(x)
                for a, i in enumerate(step_vars):
                    v = x[i] + d[a]
                    xn[i] = v if per[i] else min(max(v, lo[i]), hi[i])
                _Pn, _nn, coln, rn = evaluate(xn)
                cn = sum(v * v for v in rn)
                if cn < cost:
                    x, cols, r, cost = xn, coln, rn, cn
                    lam = max(lam * 0.2, 1e-12)
                    accepted = True
                    break
                lam *= 8.0
            if not accepted:
                break
        pe = math.hypot(r[0], r[1], r[2])   # no overflow for a target far out of reach
        de = (2.0 * math.asin(min(1.0, 0.5 * math.sqrt(sum(v * v for v in r[3:])) / w))) if has_n else float("nan")
        return x, pe, de, cost, it

    def _ok(self, pe, de):
        return pe <= tolerances.IK_POSITION and (math.isnan(de) or de <= tolerances.IK_DIRECTION)

    def solve_one(self, position, direction=None, previous=None):
        """Solve one target; ``previous`` (3k,) warm-starts it (path mode).

        Returns ``(A (3k,), position_error, direction_error, reachable, iterations)``.
        """
        pt = [float(v) for v in position]
        nt = None if direction is None else [float(v) for v in direction]
        best = None
        total_it = 0
        starts = []
        if previous is not None:
            prev = [float(v) for v in previous]
            starts.append(prev)
            for j in self.split:  # the same pose seen from the other branch of q_j
                alt = list(prev)
                alt[3 * j] = 0.0 if prev[3 * j] < 0 else -tolerances.RETRACT_EPS
                if prev[3 * j] >= 0:
                    alt[3 * j + 2] = self._alpha(prev, j - 1) - (math.pi if prev[3 * j + 1] < 0 else 0.0)
                starts.append(alt)
        found = []
        for si, x0 in enumerate(starts):
            x, pe, de, cost, it = self._lm(x0, pt, nt, self.max_iter)
            total_it += it
            if best is None or cost < best[3]:
                best = (x, pe, de, cost)
            if self._ok(pe, de):
                found.append((x, pe, de, cost))
                if si == 0:
                    break
        if not found:
            X = self._cold_starts(np.asarray([pt]), None if nt is None else np.asarray([nt]),
                                  self.candidates * _FALLBACK)[0]
            for x0 in X:
                x, pe, de, cost, it = self._lm(list(x0), pt, nt, self.max_iter)
                total_it += it
                if best is None or cost < best[3]:
                    best = (x, pe, de, cost)
                if self._ok(pe, de):
                    found.append((x, pe, de, cost))
                    if previous is None:
                        break
                    if len(found) >= 3:
                        break
        if found and previous is not None and len(found) > 1:
            prev = np.asarray(previous, float)
            found.sort(key=lambda f: self._distance(np.asarray(f[0]), prev))
        x, pe, de, _ = found[0] if found else best
        return self._finish(x), pe, de, bool(found), total_it

    def _distance(self, x, prev):
        d = x - prev
        d[self.periodic] = (d[self.periodic] + math.pi) % TWO_PI - math.pi
        return float(np.sum(d * d))

    def solve(self, positions, directions=None, *, path: bool = False, initial=None) -> IKResult:
        """Solve targets one by one, timing each (docs/model.md §8 ``seconds``).

        ``path=True`` warm-starts every target from the previous solution (``initial`` (3k,)
        warm-starts the first); otherwise every target is solved cold.
        """
        P, N = check_targets(self.model, positions, directions)
        m = P.shape[0]
        A = np.zeros((m, 3 * self.k))
        pe = np.zeros(m)
        de = np.zeros(m)
        ok = np.zeros(m, bool)
        sec = np.zeros(m)
        its = np.zeros(m, int)
        prev = None if (initial is None or not path) else np.asarray(initial, float)
        for i in range(m):
            t0 = time.perf_counter()
            x, pe[i], de[i], ok[i], its[i] = self.solve_one(P[i], None if N is None else N[i],
                                                            previous=prev)
            sec[i] = time.perf_counter() - t0
            A[i] = x
            if path and ok[i]:
                prev = x  # an unreachable target does not drag the path away from the last good pose
        return IKResult(A, pe, de, ok, sec, its, "fast", self.model.columns)

    # ------------------------------------------------------------------- vectorised solve

    def solve_batch(self, positions, directions=None) -> IKResult:
        """Solve many independent targets at once (cold), vectorised over targets.

        The LM iterations run on all unconverged targets together; targets that fail from
        their nearest table entry are retried from the next.  ``seconds`` is the batch wall
        time divided by the number of targets.
        """
        P, N = check_targets(self.model, positions, directions)
        t0 = time.perf_counter()
        m = P.shape[0]
        X = self._cold_starts(P, N, self.candidates * _FALLBACK)
        A = np.zeros((m, 3 * self.k))
        best_cost = np.full(m, np.inf)
        done = np.zeros(m, bool)
        its = np.zeros(m, int)
        for c in range(self.candidates * _FALLBACK):
            todo = np.flatnonzero(~done)
            if todo.size == 0:
                break
            x, cost, conv, it = self._lm_batch(X[todo, c], P[todo], None if N is None else N[todo])
            better = cost < best_cost[todo]
            A[todo[better]] = x[better]
            best_cost[todo[better]] = cost[better]
            done[todo[conv]] = True
            its[todo] += it
        for i in range(m):
            A[i] = self._finish(A[i])
        poses = forward(self.model, A)
        pe, de = pose_errors(poses.positions, poses.directions, P, N)
        ok = (pe <= tolerances.IK_POSITION) & (np.isnan(de) | (de <= tolerances.IK_DIRECTION))
        sec = np.full(m, (time.perf_counter() - t0) / max(m, 1))
        return IKResult(A, pe, de, ok, sec, its, "fast", self.model.columns)

    def _lm_batch(self, X, Pt, Nt):
        w = self.w
        m, nv = X.shape
        lo = np.broadcast_to(self.lo, X.shape).copy()
        hi = np.broadcast_to(self.hi, X.shape).copy()
        for j in self.split:
            retr = X[:, 3 * j] < 0
            hi[retr, 3 * j] = -tolerances.RETRACT_EPS
            lo[~retr, 3 * j] = 0.0
        per = self.periodic
        free = np.flatnonzero(self.free)
        X = np.where(per, X, np.clip(X, lo, hi))
        tol_p = tolerances.IK_POSITION * 1e-3
        tol_d = tolerances.IK_DIRECTION * 1e-3

        def evaluate(XX):
            Pv, nv_, cols = kernel(self.consts, [XX[:, i] for i in range(nv)], VectorOps)
            Pm = np.stack(Pv, -1)
            r = Pm - Pt
            J = np.stack([np.stack(cols[i][:3], -1) for i in free], -1)  # (m, 3, nf)
            if Nt is not None:
                nm = np.stack(nv_, -1)
                r = np.concatenate([r, w * (nm - Nt)], -1)
                Jn = np.stack([np.stack(cols[i][3:], -1) for i in free], -1)
                J = np.concatenate([J, w * Jn], 1)
            return r, J

        r, J = evaluate(X)
        cost = np.einsum("mi,mi->m", r, r)
        lam = np.full(m, 1e-4)
        conv = np.zeros(m, bool)
        it = np.zeros(m, int)
        nf = free.size
        eye = np.eye(nf)
        for _ in range(self.max_iter):
            pe = np.linalg.norm(r[:, :3], axis=1)
            de = np.linalg.norm(r[:, 3:], axis=1) / w if Nt is not None else np.zeros(m)
            conv = (pe <= tol_p) & (de <= tol_d)
            active = ~conv & (lam < 1e10)
            if not active.any():
                break
            it += active
            Jtr = -np.einsum("mti,mt->mi", J, r)
            xf, lof, hif = X[:, free], lo[:, free], hi[:, free]
            held = ~per[free] & (((xf >= hif) & (Jtr > 0)) | ((xf <= lof) & (Jtr < 0)))
            Jh = np.where(held[:, None, :], 0.0, J)  # held variables: no step (see _lm)
            Jtr = np.where(held, 0.0, Jtr)
            JtJ = np.einsum("mti,mtj->mij", Jh, Jh)
            diag = np.einsum("mii->mi", JtJ) + held
            Am = JtJ + lam[:, None, None] * (eye * (diag[:, :, None] + 1e-9)) + eye * held[:, :, None]
            try:
                d = np.linalg.solve(Am, Jtr[..., None])[..., 0]
            except np.linalg.LinAlgError:
                d = np.linalg.lstsq(Am.reshape(-1, nf), Jtr.reshape(-1), rcond=None)[0].reshape(m, nf)
            Xn = X.copy()
            Xn[:, free] += d
            Xn = np.where(per, Xn, np.clip(Xn, lo, hi))
            rn, Jn = evaluate(Xn)
            cn = np.einsum("mi,mi->m", rn, rn)
            acc = active & (cn < cost)
            X = np.where(acc[:, None], Xn, X)
            r = np.where(acc[:, None], rn, r)
            J = np.where(acc[:, None, None], Jn, J)
            cost = np.where(acc, cn, cost)
            lam = np.where(acc, np.maximum(lam * 0.2, 1e-12), np.where(active, lam * 8.0, lam))
        pe = np.linalg.norm(r[:, :3], axis=1)
        de = np.linalg.norm(r[:, 3:], axis=1) / w if Nt is not None else np.zeros(m)
        ok = (pe <= tolerances.IK_POSITION) & (de <= tolerances.IK_DIRECTION)
        return X, cost, ok, it


_SOLVERS: dict = {}


def _solver(model: RobotModel, **kw) -> FastIK:
    key = (model, tuple(sorted(kw.items())))
    s = _SOLVERS.get(key)
    if s is None:
        s = _SOLVERS[key] = FastIK(model, **kw)
    return s


def solve_fast(model: RobotModel, positions, directions=None, *, path: bool = False,
               initial=None, **kw) -> IKResult:
    """Fast IK of targets (see :class:`FastIK`); the solver (and its table) is cached per model."""
    return _solver(model, **kw).solve(positions, directions, path=path, initial=initial)


def line_path(start, end, count: int = 6) -> np.ndarray:
    """``count`` equally spaced points on the segment ``start → end`` (mm), shape ``(count, 3)``.

    The paper's Fig. 10 uses six points on a line; their coordinates are not printed.
    """
    t = np.linspace(0.0, 1.0, int(count))[:, None]
    return (1.0 - t) * np.asarray(start, float) + t * np.asarray(end, float)
