"""The FE peak strain in a tolerance sweep, first order in the tolerances (docs/sweep.md §7).

A sweep evaluates ten thousand cut tubes; the FE solves one in seconds.  So ``sweep tolerance
--fe`` does not solve the samples.  It solves each varying tube at its nominal cut and at
``±h`` in each of its ``p`` varied parameters (``h`` the parameter's tolerance half-width), and
carries the strain concentration ``k = s / c(β)``
(:func:`catr_fab.physics.fe.summary.strain_concentration`: the FE peak strain is ``k`` times the
uniform-curvature bound) to every sample to first order:

    k(δ) ≈ k₀ + Σ_p g_p δ_p,      g_p = (k(+h_p) − k(−h_p)) / (2 h_p)

with ``δ_p`` the sample's deviate of parameter ``p`` (bias included).  This is the
least-squares plane through the ``n = 2p + 1`` solves: on that symmetric design the slopes are
the central differences and the intercept ``k₀`` is the mean of the ``n`` values, not the
nominal solve alone.  The mean matters: each mesh places its nodes afresh, and the FE peak
strain scatters between neighbouring cuts by about half a per cent, as much as a half-width of
most tolerances moves it; the nominal solve alone would carry its own scatter into every sample.

The error estimate of a sample's ``k`` is ``3 σ + ½ Σ_p |c_p| δ_p²``: ``σ`` the residual
standard deviation of the plane (``p`` degrees of freedom: the scatter and the curvature the
plane cannot follow), and the diagonal second-order term with ``c_p = (k(+h_p) − 2 k_nom +
k(−h_p)) / h_p²``, which grows for the deviates beyond ``±h`` that a normal tolerance draws.  The
cross terms between parameters are not solved.  How well this holds is measured, not assumed: a
test solves 20 samples by full FE and compares (docs/sweep.md §7).

Everything here is plain data and arithmetic; the FE solves are the pipeline's
(:func:`catr_fab.pipeline.fe_runs.tolerance_factors`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from catr_fab.design.model import Robot, Tube
from catr_fab.sweep.evaluate import Base, base_of, sample_tube
from catr_fab.sweep.tolerance import PARAMETERS, ToleranceSpec, as_cut

__all__ = ["Term", "TubeFactor", "FeFactors", "perturbations", "perturbed_tube", "from_concentrations",
           "sample_factors"]


@dataclass(frozen=True)
class Term:
    """One varied parameter of one tube: its step ``h`` (the tolerance half-width, the parameter's
    unit), the central-difference slope ``dk/dδ`` and curvature ``d²k/dδ²``."""

    param: str
    step: float
    slope: float
    curvature: float


#: The error estimate's multiple of the plane's residual standard deviation (module docstring).
SCATTER_MULTIPLE = 3.0


@dataclass(frozen=True)
class TubeFactor:
    """A tube's strain concentration: ``k0`` the plane's intercept, ``k_nominal`` the solve at the
    nominal cut, ``scatter`` the plane's residual standard deviation ``σ``, one :class:`Term` per
    varied parameter (module docstring)."""

    key: str
    k0: float
    k_nominal: float
    scatter: float
    terms: tuple[Term, ...]

    def factor(self, dev: dict[str, np.ndarray]) -> np.ndarray:
        """``k₀ + Σ g_p δ_p`` for deviates ``dev`` (parameter → array)."""
        out = np.full(len(next(iter(dev.values()))), self.k0)
        for t in self.terms:
            out = out + t.slope * dev[t.param]
        return out

    def error(self, dev: dict[str, np.ndarray]) -> np.ndarray:
        """The error estimate ``3 σ + ½ Σ |c_p| δ_p²`` (module docstring)."""
        out = np.full(len(next(iter(dev.values()))), SCATTER_MULTIPLE * self.scatter)
        for t in self.terms:
            out = out + 0.5 * abs(t.curvature) * dev[t.param] ** 2
        return out


@dataclass(frozen=True)
class FeFactors:
    """The strain concentration of every tube of a design, first order in its tolerances (picklable)."""

    level: str
    tubes: tuple[TubeFactor, ...]

    def tube(self, key: str) -> TubeFactor:
        return next(t for t in self.tubes if t.key == key)

    def as_dict(self) -> dict:
        """Plain data for sweep.json: per tube ``k0``, ``k_nominal``, ``scatter`` and per varied
        parameter ``step, slope, curvature``."""
        return {t.key: {"k0": t.k0, "k_nominal": t.k_nominal, "scatter": t.scatter, "terms": {x.param: {"step": x.step, "slope": x.slope, "curvature": x.curvature}
                                               for x in t.terms}} for t in self.tubes}


def perturbations(spec: ToleranceSpec, base: Base) -> list[tuple[str, str | None, float]]:
    """The cuts to solve, ``(tube key, parameter, deviate)``: every tube at its nominal cut
    (``None, 0``), then each varied parameter at ``-h`` and ``+h``, in drawing order."""
    out = [(k, None, 0.0) for k in base.tube_keys]
    for k, p in spec.varied(base):
        h = spec.tol(k, p).width
        out += [(k, p, -h), (k, p, h)]
    return out


def perturbed_tube(robot: Robot, spec: ToleranceSpec, key: str, param: str | None, delta: float) -> Tube:
    """The tube ``key`` of ``robot`` as cut with deviate ``delta`` in ``param`` and none in the others
    (:func:`~catr_fab.sweep.tolerance.as_cut`, the sweep's own reading of a deviate); the design's
    own tube when ``param`` is ``None``, so that its FE record is the one the build caches.  The
    tube alone: a step of one half-width may close a radial gap, which the FE of one tube does
    not see (the sweep counts it in the samples)."""
    seg, which = key.split(".")
    tube = robot.segment(seg).tube(which)
    if param is None:
        return tube
    base = base_of(robot)
    dev = {(k, p): np.zeros(1) for k in base.tube_keys for p in PARAMETERS}
    dev[(key, param)] = np.array([float(delta)])
    params, _, _ = as_cut(spec, base, dev)
    row = {name: float(v[0]) for name, v in params.items() if name.startswith(f"{key}.")}
    return sample_tube(tube, key, row, waive_table1=True)


def from_concentrations(spec: ToleranceSpec, base: Base, level: str,
                        k: dict[tuple[str, str | None, float], float]) -> FeFactors:
    """:class:`FeFactors` from the strain concentration of every cut of :func:`perturbations`."""
    tubes = []
    for key in base.tube_keys:
        k_nom = k[(key, None, 0.0)]
        terms, pairs = [], []
        for kk, p in spec.varied(base):
            if kk != key:
                continue
            h = spec.tol(key, p).width
            lo, hi = k[(key, p, -h)], k[(key, p, h)]
            terms.append(Term(p, h, (hi - lo) / (2.0 * h), (hi - 2.0 * k_nom + lo) / (h * h)))
            pairs.append((lo, hi))
        # the plane through the 2p + 1 solves: intercept the mean, slopes the central differences
        k0 = (k_nom + sum(lo + hi for lo, hi in pairs)) / (1 + 2 * len(pairs))
        # its residuals: k_nom - k0 at the centre, (lo + hi)/2 - k0 at both ends of each axis
        rss = (k_nom - k0) ** 2 + sum(2.0 * (0.5 * (lo + hi) - k0) ** 2 for lo, hi in pairs)
        scatter = math.sqrt(rss / len(pairs)) if pairs else 0.0
        tubes.append(TubeFactor(key, float(k0), float(k_nom), float(scatter), tuple(terms)))
    return FeFactors(level, tuple(tubes))


def sample_factors(fe: FeFactors, base: Base, dev: dict[tuple[str, str], np.ndarray]) -> dict[str, tuple]:
    """Per tube key ``(k, error)`` of a chunk's samples from their deviates (:func:`~catr_fab.sweep.tolerance.draw`)."""
    out = {}
    for key in base.tube_keys:
        tf = fe.tube(key)
        d = {p: dev[(key, p)] for p in PARAMETERS}
        out[key] = (tf.factor(d), tf.error(d))
    return out
