"""The slit-design problem of one tube pair as data and vectorised functions (paper Sec. III; docs/model.md §5).

Variables per tube ``{β, l_s, d_g, N, n, d_s, d_h, θ_s}`` (``L`` fixed), Table I bounds, the
coupling equations (paper Eq. coupling)

* ``(2 l_s - 2 d_h / tan θ_s) n = (2π - β) R_o``   (so ``l_s = h + a`` with the half period
  ``h = (2π - β) R_o / (2n)`` and the flank run ``a = d_h / tan θ_s``),
* ``N (d_s + d_g) = L``                              (so ``d_g = L/N - d_s``),

and the closure across the pair ``N_o d_s^o / cos θ_s^o = N_i d_s^i =: K`` (Eq. closure).  The
objectives (Eq. f1, f2) depend on the pair only through ``(β_o, β_i, K)``:

* ``f1 = 1/κ_M = L / θ_U`` with ``θ_U = K / (d_o + d_i)`` (Eq. theta_M, the paper's ``θ_o^U``),
* ``f2 = 1/(I_o + I_i)`` with the lateral moments ``I = (R_o⁴ - R_i⁴)(β - sin β)/8`` (docs/model.md §2).

``θ_U`` is the **push** lock (docs/model.md §3.4; the paper prints "pulled", an erratum): the
outer's tenons lock after ``N_o d_s^o / cos θ_s^o``, the inner's slits close after ``N_i d_s^i``,
and the closure makes them equal; ``K = +θ_U (d_o + d_i)`` is the push that reaches it.  The pull
lock (``N_o d_s^o = K cos θ_s^o < K``) is smaller; it is reported, not optimised.  The slit
formulas are :mod:`catr_fab.design.slit_geometry`'s and :mod:`catr_fab.physics.slit`'s, on whole grids; the strain model is
:func:`catr_fab.physics.kinetostatics.spine_strain`.  A design is a pair of
:class:`~catr_fab.design.model.Slits` (``N`` may be a float for Table III's unrounded rows).

Exact reduction
---------------
For a fixed ``β`` of a tube, ``N`` (integer) and ``n`` (odd) are enumerated exactly; for each
``(N, n)`` the closure values ``K`` the tube can realise form an interval, in closed form,
because every remaining constraint is monotone:

* ``d_h`` appears only in the flank run ``a`` and the web, and both prefer it small, so
  ``d_h = d_h,min`` loses nothing.  This needs ``l_s ≥ l_s,min`` never to bind, which holds when
  ``d_h,min / tan θ_s,max ≥ l_s,min`` (Table I: 0.144 ≥ 0.1; asserted).
* A larger ``θ_s`` shortens ``a`` and so relaxes every neck and ``l_s ≤ l_s,max``.  The inner's
  ``θ_s`` does not enter ``K`` (``θ_s,max``); the outer's does (``1/cos θ_s``), so its range
  ``[θ_min, θ_s,max]`` is kept: ``K ∈ [N d_s,lo / cos θ_min, N d_s,hi(θ_s,max) / cos θ_s,max]``.
* ``d_s`` is bounded by linear constraints only.

The union over ``(N, n)`` is merged into disjoint intervals per ``β``.  For a pair ``(β_o, β_i)``
the best ``K`` is the largest common point of the two tubes' sets below the caps (stroke and,
physically, spine strain).  What remains is a two-variable continuous problem in ``(β_o, β_i)``,
solved in :mod:`catr_fab.optimise.solve`.

Formulations
------------
``paper``: exactly as printed — Table I, both couplings, the closure, ``N`` integer, ``n`` odd.
``β ≤ 2π`` is open in a real tube, so it is closed at ``2π - PAPER_BETA_MARGIN`` (1 mrad).

``physical`` (default) adds what a cut tube needs, with ``m = max(min_feature, kerf)``:

* ``tenon-neck``: centreline neck ``l_s - 2a ≥ m``;
* ``material-neck``: ``l_s - 2a - d_s ≥ m`` (as :mod:`catr_fab.fabrication.checks` measures the cut);
* ``end-clearance``: ``l_s - 2a ≥ d_s`` (the first flank's round corner stays out of the spine);
* ``web``: ``(d_s + d_g) - d_h - d_s ≥ m`` (the thinnest material between slits);
* ``spine-arc``: ``β R_i ≥ m``; ``kerf``: ``d_s ≥ kerf`` (every other feature is ≥ m ≥ kerf);
* ``stroke``: ``K = D_p(θ_U) ≤ stroke_max`` (the push lock is reached within the push stroke);
* ``strain-outer``/``strain-inner``: ``spine_strain(tube, θ_U, L) ≤ strain_limit`` (uniform
  curvature over ``L``: a lower bound if the bending concentrates at the slits);
* optionally ``theta-max``: ``θ_U ≤ theta_max`` (e.g. 180°, where the closure model is unverified).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from catr_fab import tolerances
from catr_fab.design.model import TABLE1_BOUNDS, Segment, Slits
from catr_fab.optimise.constraints import ODD_N, pair_constraints
from catr_fab.design import slit_geometry
from catr_fab.physics import slit
from catr_fab.physics.kinetostatics import bending_strain, max_angles, spine_strain
from catr_fab.physics.sections import lateral_moment, neutral_offset, spine_fibre_distance

__all__ = [
    "FORMULATIONS",
    "ODD_N",
    "SLIT_FIELDS",
    "Formulation",
    "TubeModel",
    "PairModel",
    "PairPoint",
    "formulation_for",
    "slit_values",
    "with_slits",
    "evaluate_point",
    "pair_constraints",
]

TWO_PI = 2.0 * math.pi
FORMULATIONS = ("paper", "physical")

#: The optimiser's variables of one tube, in the order of the CSV and the summary.
SLIT_FIELDS = ("beta", "l_s", "d_g", "N", "n", "d_s", "d_h", "theta_s")

def slit_values(s: Slits) -> dict:
    """The optimiser's variables of one tube as a dict (keys :data:`SLIT_FIELDS`)."""
    return {k: getattr(s, k) for k in SLIT_FIELDS}


def with_slits(segment: Segment, outer: Slits, inner: Slits) -> Segment:
    """``segment`` with its tubes' slits replaced (tubes, stroke and materials kept)."""
    return dataclasses.replace(segment, outer=dataclasses.replace(segment.outer, slits=outer),
                               inner=dataclasses.replace(segment.inner, slits=inner))


@dataclass(frozen=True, slots=True)
class Formulation:
    """Which problem is solved, with its limits (mm, rad, dimensionless strain).

    kind : ``"paper"`` | ``"physical"``.
    min_feature : smallest neck, web or spine arc (``Rules.min_feature``); physical only.
    kerf : laser kerf; physical: ``d_s ≥ kerf`` and every material feature ≥ kerf.
    stroke_push : ``stroke[1]``, the largest push (physical: ``K ≤ stroke_push``): the paper's
        ``θ_U`` is the push lock, reached at ``D_p = +K`` (docs/model.md §3.4).
    strain_limit : ``(outer, inner)`` material limits (physical).
    strain_factor : ``(outer, inner)`` strain concentration ``k``: the strain at a lock is ``k`` times
        the uniform-curvature bound of :func:`~catr_fab.physics.kinetostatics.spine_strain`
        (physical; 1 = that bound; the FE loop of :func:`catr_fab.optimise.run.optimise_robot`
        sets it to the FE peak over the bound, docs/model.md §5.6).
    theta_max : optional cap on ``θ_U`` (rad; physical), e.g. π where the slit-closure model
        stops being verified (check ``lock-model``); ``inf`` by default.
    beta_max : upper bound of ``β`` (paper: ``2π - PAPER_BETA_MARGIN``; physical: ``2π``).
    bounds : Table I bounds (``TABLE1_BOUNDS``).
    margin : every physical inequality is kept this far (mm, or relative for caps) inside its
        limit, so a design written with ``repr`` floats passes the checks (tolerances).
    """

    kind: str
    min_feature: float = tolerances.MIN_FEATURE
    kerf: float = 0.0
    stroke_push: float = math.inf
    strain_limit: tuple[float, float] = (math.inf, math.inf)
    strain_factor: tuple[float, float] = (1.0, 1.0)
    theta_max: float = math.inf
    beta_max: float = TWO_PI
    bounds: dict = field(default_factory=lambda: dict(TABLE1_BOUNDS))
    margin: float = tolerances.OPTIMISE_MARGIN

    @property
    def physical(self) -> bool:
        return self.kind == "physical"

    @property
    def feature(self) -> float:
        """``m = max(min_feature, kerf)`` (physical) or 0 (paper)."""
        return max(self.min_feature, self.kerf) if self.physical else 0.0


def formulation_for(segment: Segment, kind: str, min_feature: float, kerf: float,
                    theta_max: float = math.inf, strain_factor: tuple[float, float] = (1.0, 1.0)) -> Formulation:
    """The :class:`Formulation` of one segment: its push stroke and its tubes' strain limits
    (and, physical, the strain concentration ``strain_factor`` of its tubes)."""
    if kind not in FORMULATIONS:
        raise ValueError(f"formulation {kind!r}: must be one of {', '.join(FORMULATIONS)}")
    if kind == "paper":
        return Formulation("paper", min_feature=min_feature, kerf=kerf,
                           beta_max=TWO_PI - tolerances.PAPER_BETA_MARGIN)
    return Formulation("physical", min_feature=min_feature, kerf=kerf,
                       stroke_push=max(segment.stroke[1], 0.0),
                       strain_limit=(segment.outer.material.strain_limit, segment.inner.material.strain_limit),
                       strain_factor=tuple(float(k) for k in strain_factor), theta_max=theta_max)


@dataclass(frozen=True, slots=True)
class PairPoint:
    """One design of a pair with its objectives and derived quantities (mm, rad).

    outer, inner : :class:`~catr_fab.design.model.Slits`.  f1 : mm — ``L/θ_U``;  f2 : mm⁻⁴.
    K : mm — closure value ``N_o d_s^o / cos θ_s^o``, the push ``D_p`` that reaches ``θ_U``.
    theta_up, theta_down : the paper's ``θ_o^U`` (reached pushing) and ``θ_o^D`` (pulling).
    d_o, d_i : neutral-layer offsets (Eq. 2).  locks : the push and pull :class:`~catr_fab.physics.slit.Locks`.
    strain, strain_pull : (outer, inner) spine strain at ``θ_U`` (bounded) and at the pull lock.
    constraints : list of :func:`pair_constraints` rows.
    """

    outer: Slits
    inner: Slits
    f1: float
    f2: float
    K: float
    theta_up: float
    theta_down: float
    d_o: float
    d_i: float
    strain: tuple[float, float]
    locks: slit.Locks
    strain_pull: tuple[float, float]
    constraints: tuple = ()

    @property
    def theta_push(self) -> float:
        """Push lock angle (rad): equal to ``θ_U`` when the closure rule holds."""
        return self.locks.push.theta

    @property
    def theta_pull(self) -> float:
        """Pull lock angle (rad)."""
        return self.locks.pull.theta

    @property
    def active(self) -> list[str]:
        """Names of the constraints at their limit (relative slack below 1e-6)."""
        return [c["name"] for c in self.constraints if c["kind"] != "eq" and c["active"]]

    @property
    def violated(self) -> list[dict]:
        return [c for c in self.constraints if not c["ok"]]


class TubeModel:
    """Closed-form feasible closure values ``K`` of one tube as a function of ``β`` (vectorised).

    Parameters
    ----------
    role : ``"outer"`` | ``"inner"`` (the outer's slits open when pushed, so its ``K`` is the
        opening travel ``N d_s / cos θ_s``; the inner's close, ``N d_s``).
    R_o, R_i : mm.  L : mm.  form : :class:`Formulation`.
    """

    def __init__(self, role: str, R_o: float, R_i: float, L: float, form: Formulation):
        self.role, self.R_o, self.R_i, self.L, self.form = role, float(R_o), float(R_i), float(L), form
        b = form.bounds
        self.ds_min, self.ds_max = b["d_s"]
        self.dg_min, self.dg_max = b["d_g"]
        self.dh = b["d_h"][0]
        self.ls_min, self.ls_max = b["l_s"]
        self.th_min, self.th_max = b["theta_s"]
        if float(slit_geometry.flank_run(self.dh, self.th_max)) < self.ls_min:
            raise ValueError("the exact reduction needs d_h,min / tan θ_s,max ≥ l_s,min (Table I holds it)")
        lo = max(b["N"][0], math.ceil(L / float(slit_geometry.pitch(self.ds_max, self.dg_max)) - 1e-9))
        hi = min(b["N"][1], math.floor(L / float(slit_geometry.pitch(self.ds_min, self.dg_min)) + 1e-9))
        self.Ns = np.arange(lo, hi + 1, dtype=float)
        self.ns = np.array(ODD_N, dtype=float)
        m = form.feature + form.margin if form.physical else 0.0
        self.m = m
        self.kerf = form.kerf + form.margin if form.physical else 0.0
        self.spine_min = m / self.R_i if form.physical else 0.0
        self.beta_lo = max(self.spine_min, tolerances.PAPER_BETA_MARGIN)
        self.beta_hi = min(form.beta_max, TWO_PI - tolerances.PAPER_BETA_MARGIN)
        # Drop the N whose d_s range is empty whatever β is (it only depends on L/N).
        _, _, _, _, ds_lo, ds_base, _ = self._grid(np.array([math.pi]))
        self.Ns = self.Ns[(ds_base >= ds_lo).any(axis=(1, 2))]

    def offset(self, beta):
        return neutral_offset(self.R_o, self.R_i, beta)

    def moment(self, beta):
        return lateral_moment(self.R_o, self.R_i, beta)

    def fibre(self, beta):
        """``c(β)`` of :func:`catr_fab.physics.sections.spine_fibre_distance` (the shared strain model)."""
        return spine_fibre_distance(self.R_o, self.R_i, beta)

    def strain_per_radian(self, beta):
        """Spine strain per radian of bend, ``k c(β) / L`` on a grid of ``β`` (the one strain model,
        :func:`~catr_fab.physics.kinetostatics.bending_strain`, at ``θ = 1``, times the tube's
        ``Formulation.strain_factor`` ``k``)."""
        k = self.form.strain_factor[0 if self.role == "outer" else 1]
        return k * bending_strain(self.R_o, self.R_i, beta, 1.0, self.L)

    def half_period(self, b, n):
        """Half a dovetail period ``h`` when ``n`` periods fill the cut arc (first coupling)."""
        return slit_geometry.cut_arc(self.R_o, b) / (2.0 * n)

    def _grid(self, beta):
        N = self.Ns[:, None, None]
        n = self.ns[None, :, None]
        b = np.asarray(beta, dtype=float)[None, None, :]
        h = self.half_period(b, n)
        LN = self.L / N                      # the pitch d_s + d_g the second coupling leaves
        ds_lo = np.maximum(np.maximum(self.ds_min, self.kerf), LN - self.dg_max)
        ds_base = np.minimum(self.ds_max, LN - self.dg_min)
        if self.form.physical:
            # The web falls one-for-one with d_s at a fixed pitch: web(d_s) = web(0) - d_s ≥ m.
            ds_base = np.minimum(ds_base, slit_geometry.web(0.0, LN, self.dh) - self.m)
        ok_beta = (b >= self.beta_lo) & (b <= self.beta_hi)
        return N, n, b, h, ds_lo, ds_base, ok_beta

    def _ds_hi(self, h, ds_base, theta):
        """Largest ``d_s`` allowed at flank angle ``theta`` (``-inf`` where ``l_s`` leaves Table I).

        ``l_s = h + a`` solves the first coupling (``period = 2h``).  Physically the end
        clearance asks ``centreline_neck ≥ d_s`` and the material neck, which falls one-for-one
        with ``d_s``, ``material_neck(d_s) = material_neck(0) - d_s ≥ m``.
        """
        ls = h + slit_geometry.flank_run(self.dh, theta)
        hi = ds_base
        if self.form.physical:
            neck = slit_geometry.centreline_neck(ls, self.dh, theta)
            hi = np.minimum(hi, np.minimum(neck - self.form.margin,
                                           slit_geometry.material_neck(ls, self.dh, theta, 0.0) - self.m))
        ok = (ls <= self.ls_max) & (ls >= self.ls_min)
        return np.where(ok, hi, -np.inf)

    def travel(self, N, d_s, theta):
        """This tube's share of the closure value: opening (outer) or closing (inner) travel."""
        if self.role == "outer":
            return slit.opening_travel(N, d_s, theta)
        return slit.closing_travel(N, d_s)

    def candidates(self, beta):
        """Per ``(N, n)`` the interval of ``K`` at each ``β``: arrays ``(lo, hi)`` of shape ``(C, B)``.

        Infeasible candidates have ``lo = +inf, hi = -inf``.
        """
        N, n, b, h, ds_lo, ds_base, ok_beta = self._grid(beta)
        hiU = self._ds_hi(h, ds_base, self.th_max)
        feas = ok_beta & (hiU >= ds_lo)
        K_hi = self.travel(N, hiU, self.th_max)
        if self.role == "inner":
            K_lo = self.travel(N, ds_lo, self.th_max) * np.ones_like(h)
        else:
            th = self._theta_min(h, ds_base, ds_lo, feas)
            K_lo = self.travel(N, ds_lo, th)
        lo = np.where(feas, K_lo, np.inf).reshape(-1, b.shape[-1])
        hi = np.where(feas, K_hi, -np.inf).reshape(-1, b.shape[-1])
        return lo, hi

    def _theta_min(self, h, ds_base, ds_lo, feas):
        """Smallest feasible ``θ_s`` at ``d_s = d_s,lo`` (the feasible set is ``[θ_min, θ_s,max]``).

        Each constraint bounding ``θ_s`` from below caps the flank run ``a = d_h / tan θ`` by some
        ``room``, so ``θ ≥ arctan(d_h / room)``: ``l_s = h + a ≤ l_s,max``; physically the end
        clearance ``h - a ≥ d_s`` and the material neck ``h - a - d_s ≥ m``.
        """
        dh = self.dh
        with np.errstate(divide="ignore", invalid="ignore"):
            room = self.ls_max - h
            th = np.where(room > 0, np.arctan(dh / room), np.inf)
            if self.form.physical:
                room = h - ds_lo - self.form.margin
                th = np.maximum(th, np.where(room > 0, np.arctan(dh / room), np.inf))
                room = h - ds_lo - self.m
                th = np.maximum(th, np.where(room > 0, np.arctan(dh / room), np.inf))
        th = np.maximum(th, self.th_min)
        th = np.where(feas, np.minimum(th, self.th_max), self.th_max)
        # Round-off can leave the closed form an ulp on the wrong side: step onto the feasible one.
        bad = self._ds_hi(h, ds_base, th) < ds_lo
        return np.where(bad & feas, np.minimum(th + 1e-12, self.th_max), th)

    def intervals(self, beta):
        """Merged disjoint intervals of feasible ``K``: ``(lo, hi)`` of shape ``(M, B)``, padded."""
        lo, hi = self.candidates(beta)
        keep = np.isfinite(lo).any(axis=1)
        if not keep.any():
            return np.full((1, lo.shape[1]), np.inf), np.full((1, lo.shape[1]), -np.inf)
        lo, hi = lo[keep], hi[keep]
        order = np.argsort(lo, axis=0, kind="stable")
        lo = np.take_along_axis(lo, order, axis=0)
        hi = np.take_along_axis(hi, order, axis=0)
        run = np.maximum.accumulate(hi, axis=0)
        start = np.ones_like(lo, dtype=bool)
        start[1:] = lo[1:] > run[:-1]
        start &= np.isfinite(lo)
        M = max(int(start.sum(axis=0).max(initial=0)), 1)
        if M == 1:  # the usual case: the (N, n) intervals overlap into one
            return lo.min(axis=0, keepdims=True), hi.max(axis=0, keepdims=True)
        group = np.cumsum(start, axis=0) - 1
        out_lo = np.full((M, lo.shape[1]), np.inf)
        out_hi = np.full((M, lo.shape[1]), -np.inf)
        cols = np.arange(lo.shape[1])
        for k in range(lo.shape[0]):
            g = group[k]
            valid = np.isfinite(lo[k]) & (g >= 0)
            gi = np.where(valid, g, 0)
            cur_lo = out_lo[gi, cols]
            cur_hi = out_hi[gi, cols]
            out_lo[gi, cols] = np.where(valid, np.minimum(cur_lo, lo[k]), cur_lo)
            out_hi[gi, cols] = np.where(valid, np.maximum(cur_hi, hi[k]), cur_hi)
        return out_lo, out_hi

    def realise(self, beta: float, K: float) -> Slits | None:
        """Concrete slits giving closure value ``K`` at ``β`` (canonical choice), or ``None``.

        The objectives only see ``(β, K)``, so ties are broken by a fixed rule: ``d_h = d_h,min``,
        the largest feasible ``n`` (more tenons share the locked load, as in the paper), then the
        largest ``N`` (more, narrower slits bend more uniformly; see the concentration remark of
        :func:`catr_fab.physics.kinetostatics.spine_strain`), then ``θ_s`` as large as allowed (widest necks).
        """
        beta = float(beta)
        N, n, b, h, ds_lo, ds_base, ok_beta = self._grid(np.array([beta]))
        if not ok_beta[0, 0, 0]:
            return None
        for j in range(len(self.ns) - 1, -1, -1):
            for k in range(len(self.Ns) - 1, -1, -1):
                hk = float(h[0, j, 0])
                lo_k = float(ds_lo[k, 0, 0])
                base = float(ds_base[k, 0, 0])
                Nk = float(self.Ns[k])
                hiU = float(self._ds_hi(hk, base, self.th_max))
                if hiU < lo_k:
                    continue
                # K may sit on an interval end computed in another order of operations: accept
                # a few ulps and clamp onto the bound.  d_s = K / (travel per unit d_s).
                tol = 1e-11 * max(hiU, lo_k)
                th = self.th_max
                ds = K / float(self.travel(Nk, 1.0, th))
                if self.role == "inner":
                    if not (lo_k - tol <= ds <= hiU + tol):
                        continue
                    ds = min(max(ds, lo_k), hiU)
                else:
                    if ds > hiU + tol:
                        continue
                    ds = min(ds, hiU)
                    if ds >= lo_k - tol:
                        ds = max(ds, lo_k)
                    else:
                        # d_s at its floor: the flank angle takes up the rest, cos θ = N d_s / K.
                        ds = lo_k
                        cth = float(slit.closing_travel(Nk, lo_k)) / K
                        if cth > 1.0:
                            continue
                        th = math.acos(cth)
                        if float(self._ds_hi(hk, base, th)) < lo_k:
                            th += 1e-10  # K on θ_min to the last ulp: step onto the feasible side
                        if th < self.th_min or float(self._ds_hi(hk, base, th)) < lo_k:
                            continue
                ls = hk + float(slit_geometry.flank_run(self.dh, th))
                return Slits(beta=beta, l_s=ls, d_g=self.L / Nk - ds, N=int(Nk), n=int(self.ns[j]),
                             d_s=ds, d_h=self.dh, theta_s=th)
        return None


def _project_down(x, lo, hi):
    """Largest point of the union of ``[lo_m, hi_m]`` not above ``x`` (``-inf`` if none)."""
    return np.where(lo <= x, np.minimum(hi, x), -np.inf).max(axis=0)


def _project_up(x, lo, hi):
    """Smallest point of the union of ``[lo_m, hi_m]`` not below ``x`` (``+inf`` if none)."""
    return np.where(hi >= x, np.maximum(lo, x), np.inf).min(axis=0)


class PairModel:
    """Objectives of one tube pair on grids of ``(β_o, β_i)`` (paper Eq. f1, f2; vectorised)."""

    def __init__(self, segment: Segment, form: Formulation):
        self.segment, self.form = segment, form
        self.L = float(segment.length)
        o, i = segment.outer, segment.inner
        self.outer = TubeModel("outer", o.R_o, o.R_i, self.L, form)
        self.inner = TubeModel("inner", i.R_o, i.R_i, self.L, form)

    def tube_data(self, beta_o, beta_i):
        """Per-tube arrays for the grids: intervals, offsets, moments and strain per radian."""
        bo = np.atleast_1d(np.asarray(beta_o, dtype=float))
        bi = np.atleast_1d(np.asarray(beta_i, dtype=float))
        return (bo, bi, self.outer.intervals(bo), self.inner.intervals(bi), self.outer.offset(bo),
                self.inner.offset(bi), self.outer.moment(bo), self.inner.moment(bi),
                self.outer.strain_per_radian(bo), self.inner.strain_per_radian(bi))

    def caps(self, d_o, d_i, s_o, s_i):
        """Upper bound on ``K`` from the push stroke, the spine strain and ``theta_max`` (physical).

        ``θ_U = K / (d_o + d_i)`` (Eq. 3), so ``ε = θ_U s ≤ ε_lim`` reads ``K ≤ ε_lim (d_o + d_i) / s``
        with ``s`` the strain per radian.  Returns ``(d_o + d_i, cap)`` on the product grid.
        """
        dd = d_o[:, None] + d_i[None, :]
        f = self.form
        cap = np.full(dd.shape, np.inf)
        if f.physical:
            r = 1.0 - f.margin
            cap = np.minimum(cap, f.stroke_push * r)
            with np.errstate(divide="ignore"):
                cap = np.minimum(cap, f.strain_limit[0] * r * dd / s_o[:, None])
                cap = np.minimum(cap, f.strain_limit[1] * r * dd / s_i[None, :])
            cap = np.minimum(cap, f.theta_max * r * dd)
        return dd, cap

    def evaluate(self, beta_o, beta_i, data=None):
        """``(F1, F2, K)`` on the product grid ``beta_o × beta_i`` (``F1 = inf`` where infeasible)."""
        if data is None:
            data = self.tube_data(beta_o, beta_i)
        bo, bi, (lo_o, hi_o), (lo_i, hi_i), d_o, d_i, I_o, I_i, s_o, s_i = data
        dd, cap = self.caps(d_o, d_i, s_o, s_i)
        lo_o, hi_o = lo_o[:, :, None], hi_o[:, :, None]
        lo_i, hi_i = lo_i[:, None, :], hi_i[:, None, :]
        x = cap
        for _ in range(2 * (lo_o.shape[0] + lo_i.shape[0]) + 2):
            y = _project_down(_project_down(x, lo_o, hi_o), lo_i, hi_i)
            if np.array_equal(y, x):
                break
            x = y
        K = np.where(np.isfinite(x) & (x > 0), x, np.nan)
        with np.errstate(invalid="ignore", divide="ignore"):
            F1 = np.where(np.isfinite(K), self.L * dd / K, np.inf)   # L / θ_U
        F2 = 1.0 / (I_o[:, None] + I_i[None, :])
        return F1, F2, K

    def lowest_K(self, beta_o, beta_i):
        """Smallest common ``K`` of the two tubes (ignoring the caps): for infeasibility reports."""
        bo, bi, (lo_o, hi_o), (lo_i, hi_i), *_ = self.tube_data(beta_o, beta_i)
        lo_o, hi_o = lo_o[:, :, None], hi_o[:, :, None]
        lo_i, hi_i = lo_i[:, None, :], hi_i[:, None, :]
        x = np.zeros((bo.size, bi.size))
        for _ in range(2 * (lo_o.shape[0] + lo_i.shape[0]) + 2):
            y = _project_up(_project_up(x, lo_o, hi_o), lo_i, hi_i)
            if np.array_equal(y, x):
                break
            x = y
        return x

    def point(self, beta_o: float, beta_i: float) -> PairPoint | None:
        """The concrete design at ``(β_o, β_i)`` with the best ``K``, or ``None`` if infeasible."""
        F1, F2, K = self.evaluate([beta_o], [beta_i])
        if not np.isfinite(F1[0, 0]):
            return None
        K = float(K[0, 0])
        po = self.outer.realise(beta_o, K)
        pi = self.inner.realise(beta_i, K)
        if po is None or pi is None:
            return None
        return evaluate_point(self.segment, self.form, po, pi)


def evaluate_point(segment: Segment, form: Formulation, po: Slits, pi: Slits,
                   printed: bool = False) -> PairPoint:
    """Objectives, angles, locks, strains and constraint rows of concrete slits (Eqs. f1, f2, theta_M).

    The angles and locks are :func:`catr_fab.physics.kinetostatics.max_angles` of the segment with
    these slits, the strains :func:`~catr_fab.physics.kinetostatics.spine_strain`.
    ``printed``: equalities to the printed-table tolerances (see :func:`pair_constraints`).
    """
    L = float(segment.length)
    seg = with_slits(segment, po, pi)
    ma = max_angles(seg)
    o, i = seg.outer, seg.inner
    d_o = float(neutral_offset(o.R_o, o.R_i, po.beta))
    d_i = float(neutral_offset(i.R_o, i.R_i, pi.beta))
    K = float(slit.opening_travel(po.N, po.d_s, po.theta_s))
    I = float(lateral_moment(o.R_o, o.R_i, po.beta) + lateral_moment(i.R_o, i.R_i, pi.beta))
    k_o, k_i = form.strain_factor if form.physical else (1.0, 1.0)
    strain = (k_o * spine_strain(o, ma.theta_up, L), k_i * spine_strain(i, ma.theta_up, L))
    strain_pull = (k_o * spine_strain(o, ma.locks.pull.theta, L), k_i * spine_strain(i, ma.locks.pull.theta, L))
    pt = PairPoint(outer=po, inner=pi, f1=L / ma.theta_up, f2=1.0 / I, K=K, theta_up=ma.theta_up,
                   theta_down=ma.theta_down, d_o=d_o, d_i=d_i, strain=strain, locks=ma.locks,
                   strain_pull=strain_pull)
    rows = pair_constraints(segment, form, pt, printed)
    return dataclasses.replace(pt, constraints=tuple(rows))
