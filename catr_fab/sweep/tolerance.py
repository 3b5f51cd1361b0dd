"""Manufacturing tolerances: what varies on a cut tube, how it is drawn, what it does (docs/sweep.md).

A tolerance sample is the design as it comes off the laser.  Per tube, five parameters vary:

``od`` (mm)
    the tube's outer diameter as delivered.
``wall`` (mm)
    its wall; the inner diameter follows, ``id = od - 2 wall``.
``kerf`` (mm)
    the kerf the laser cut this tube with.  The cut files compensate a nominal kerf
    (``kerf_nominal``, 25 µm), so every slit comes out ``kerf - kerf_nominal`` wider than ``d_s``;
    the pitch is the machine's axial positioning and does not change, so ``d_g`` shrinks by
    the same amount.  This is how "a laser holds slit widths to about ±5 µm and kerf to
    20–30 µm" enters the model: as one parameter, not twice.
``beta`` (rad)
    the spine's angular width: rotary-axis error and chuck ovalisation (an oval tube cut at
    programmed angles springs back round and moves the spine edges).
``d_h`` (mm)
    the dovetail's axial rise (axial positioning of the plateau lines).

The pattern is programmed in angle (rotary axis ``A``) and axial position, so what follows on
the tube is derived, not drawn: the circumferential features scale with the cut arc,
``s = (2π - β') R_o' / ((2π - β) R_o)`` (:func:`catr_fab.design.slit_geometry.cut_arc`), so the ``n``
periods still fill the cut region; the plateau is ``l_s' = s l_s``, the flank's run
``a' = s a`` (``a`` from :func:`catr_fab.design.slit_geometry.flank_run`) and its angle follows from run
and rise, ``θ_s' = atan(d_h' / a')``.  ``N`` and ``n`` are what the program cuts.

Distributions (``width`` is always a half-width in the parameter's unit, ``bias`` a
systematic offset, default 0):

``normal``      ``width`` = 3σ (a process holding ±width at three sigma); deviates beyond
                6σ (``2 width``, probability 2·10⁻⁹) are clipped there so that no sample leaves
                the range checked before the sweep starts;
``uniform``     uniform on ``±width`` (σ = width/√3);
``triangular``  symmetric triangle on ``±width`` (σ = width/√6);
``fixed``       no variation (``bias`` only).

Each chunk of samples draws from its own generator, ``SeedSequence(seed, spawn_key=(chunk,))``,
in a fixed order (tubes proximal outer first, parameters in :data:`PARAMETERS` order), so a
sweep is the same whatever runs it and however many workers share it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from catr_fab.design import limits
from catr_fab.errors import InputError
from catr_fab.design import slit_geometry
from catr_fab.sweep.evaluate import Base, nominal_params

__all__ = [
    "PARAMETERS",
    "UNITS",
    "DISTRIBUTIONS",
    "DEFAULT_TOLERANCES",
    "Tol",
    "ToleranceSpec",
    "chunk_rng",
    "draw",
    "as_cut",
    "check_ranges",
]

#: The varied parameters of one tube, in drawing order.
PARAMETERS = ("od", "wall", "kerf", "beta", "d_h")
UNITS = {"od": "mm", "wall": "mm", "kerf": "mm", "beta": "rad", "d_h": "mm"}
DISTRIBUTIONS = ("normal", "uniform", "triangular", "fixed")

#: Normal deviates are clipped at this many sigma (= 2 width).
CLIP_SIGMA = 6.0

#: The default tolerance file (docs/sweep.md "What varies on a cut tube").  Every width is a half-width.
DEFAULT_TOLERANCES = """\
# Tolerances of the cut tubes (mm and rad); `width` is a half-width, `normal` reads it as 3 sigma.
kerf_nominal = 0.025        # the kerf the cut files compensate (mm)

[all]                       # every tube, unless [tubes."SEGMENT.TUBE"] names the parameter
od   = { dist = "normal",  width = 0.005 }   # hypotube OD: several µm
wall = { dist = "normal",  width = 0.005 }   # hypotube wall: several µm
kerf = { dist = "uniform", width = 0.005 }   # kerf 20-30 µm about the compensated 25 µm: slit width ±5 µm
beta = { dist = "normal",  width = 0.01 }    # spine angle: rotary axis and chuck ovalisation (±4-8.5 µm of arc)
d_h  = { dist = "normal",  width = 0.003 }   # axial positioning of the plateau lines
"""


@dataclass(frozen=True)
class Tol:
    """One parameter's variation: distribution, half-width and bias (the parameter's unit)."""

    dist: str
    width: float
    bias: float = 0.0

    @property
    def sigma(self) -> float:
        """Standard deviation of the deviate (normal: width/3, clipping at 6σ neglected)."""
        return {"normal": self.width / 3.0, "uniform": self.width / math.sqrt(3.0),
                "triangular": self.width / math.sqrt(6.0), "fixed": 0.0}[self.dist]

    @property
    def varies(self) -> bool:
        return self.dist != "fixed" and self.width > 0.0

    @property
    def extremes(self) -> tuple[float, float]:
        """The smallest and largest deviate a sample can draw."""
        half = {"normal": self.width * CLIP_SIGMA / 3.0, "uniform": self.width,
                "triangular": self.width, "fixed": 0.0}[self.dist]
        return self.bias - half, self.bias + half

    def describe(self) -> str:
        text = "fixed" if not self.varies else f"{self.dist} ±{self.width:g}"
        return text + (f" bias {self.bias:+g}" if self.bias else "")


@dataclass(frozen=True)
class ToleranceSpec:
    """A tolerance file: ``kerf_nominal`` (mm), defaults for every tube, overrides per tube."""

    kerf_nominal: float
    all: tuple[tuple[str, Tol], ...]
    tubes: tuple[tuple[str, tuple[tuple[str, Tol], ...]], ...] = ()
    source: str = "<default tolerances>"

    def tol(self, tube: str, param: str) -> Tol:
        """The variation of ``param`` on the tube ``"SEGMENT.TUBE"``."""
        own = dict(dict(self.tubes).get(tube, ()))
        if param in own:
            return own[param]
        return dict(self.all).get(param, Tol("fixed", 0.0))

    def varied(self, base: Base) -> list[tuple[str, str]]:
        """``(tube, param)`` pairs that vary, in drawing order."""
        return [(k, p) for k in base.tube_keys for p in PARAMETERS if self.tol(k, p).varies]

    def as_dict(self, base: Base) -> list[dict]:
        """Plain data: one entry per tube and parameter (what sweep.json lists)."""
        out = []
        for k in base.tube_keys:
            for p in PARAMETERS:
                t = self.tol(k, p)
                out.append({"name": f"{k}.{p}", "unit": UNITS[p], "dist": t.dist if t.varies else "fixed",
                            "width": t.width, "bias": t.bias, "sigma": t.sigma if t.varies else 0.0})
        return out


def chunk_rng(seed: int, chunk: int) -> np.random.Generator:
    """The generator of one chunk: ``SeedSequence(seed, spawn_key=(chunk,))`` (PCG64)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(chunk,)))


def _deviate(rng: np.random.Generator, tol: Tol, m: int) -> np.ndarray:
    if tol.dist == "normal":
        z = np.clip(rng.standard_normal(m), -CLIP_SIGMA, CLIP_SIGMA)
        return tol.bias + z * (tol.width / 3.0)
    if tol.dist == "uniform":
        return tol.bias + tol.width * rng.uniform(-1.0, 1.0, m)
    if tol.dist == "triangular":
        return tol.bias + tol.width * (rng.random(m) - rng.random(m))
    raise AssertionError(tol.dist)


def draw(spec: ToleranceSpec, base: Base, seed: int, chunk: int, m: int) -> dict[tuple[str, str], np.ndarray]:
    """The deviates of one chunk of ``m`` samples, ``{(tube, param): (m,) array}`` (every pair).

    Pairs that do not vary get their bias (usually 0).
    """
    rng = chunk_rng(seed, chunk)
    out = {}
    for k in base.tube_keys:
        for p in PARAMETERS:
            t = spec.tol(k, p)
            out[(k, p)] = _deviate(rng, t, m) if t.varies else np.full(m, t.bias)
    return out


def as_cut(spec: ToleranceSpec, base: Base, dev: dict[tuple[str, str], np.ndarray]):
    """``(params, inputs, derived)`` of the samples as cut, from their deviates (module docstring).

    params : ``"SEGMENT.TUBE.FIELD"`` → array, every field :func:`~catr_fab.sweep.evaluate.evaluate` needs.
    inputs : ``"SEGMENT.TUBE.PARAM"`` → the drawn values of the varied :data:`PARAMETERS` (od,
        wall, kerf, beta, d_h as cut): the sensitivities are taken on these.
    derived : what follows from them and the sweep.csv shows beside them: the inner diameter
        ``id`` when od or wall varies, the slit width ``d_s`` when the kerf does.
    """
    m = len(next(iter(dev.values())))
    params = nominal_params(base, m)
    inputs, derived = {}, {}
    for k in base.tube_keys:
        v = {f: params[f"{k}.{f}"][0] for f in ("od", "id", "beta", "l_s", "d_g", "d_s", "d_h", "theta_s")}
        od = v["od"] + dev[(k, "od")]
        wall = (v["od"] - v["id"]) / 2.0 + dev[(k, "wall")]
        beta = v["beta"] + dev[(k, "beta")]
        scale = slit_geometry.cut_arc(od / 2.0, beta) / slit_geometry.cut_arc(v["od"] / 2.0, v["beta"])
        run = scale * slit_geometry.flank_run(v["d_h"], v["theta_s"])
        d_h = v["d_h"] + dev[(k, "d_h")]
        d_s = v["d_s"] + dev[(k, "kerf")]
        params[f"{k}.od"] = od
        params[f"{k}.id"] = od - 2.0 * wall
        params[f"{k}.beta"] = beta
        params[f"{k}.l_s"] = scale * v["l_s"]
        params[f"{k}.d_h"] = d_h
        params[f"{k}.theta_s"] = np.arctan2(d_h, run)       # the inverse of flank_run: run = d_h / tan θ_s
        params[f"{k}.d_s"] = d_s
        params[f"{k}.d_g"] = slit_geometry.pitch(v["d_s"], v["d_g"]) - d_s
        values = {"od": od, "wall": wall, "kerf": spec.kerf_nominal + dev[(k, "kerf")], "beta": beta, "d_h": d_h}
        for p in PARAMETERS:
            if spec.tol(k, p).varies:
                inputs[f"{k}.{p}"] = values[p]
        if spec.tol(k, "od").varies or spec.tol(k, "wall").varies:
            derived[f"{k}.id"] = params[f"{k}.id"]
        if spec.tol(k, "kerf").varies:
            derived[f"{k}.d_s"] = d_s
    return params, inputs, derived


def check_ranges(spec: ToleranceSpec, base: Base) -> None:
    """Refuse, before any sample is drawn, tolerances that could give a tube no model can describe.

    Every sample must stay physical and plausible (:mod:`catr_fab.design.limits`): positive
    OD, wall, inner diameter, slit width, gap ``d_g``, rise ``d_h`` and kerf, ``0 < β < 2π``.
    Raises :class:`InputError` with one line naming the parameter, its band and the rule.
    """
    names = dict(spec.tubes)
    for k in names:
        if k not in base.tube_keys:
            raise InputError(f"{spec.source}: tubes.\"{k}\": no such tube in design {base.name!r} "
                             f"(tubes: {', '.join(base.tube_keys)})")
    if not (spec.kerf_nominal > 0 and math.isfinite(spec.kerf_nominal)):
        raise InputError(f"{spec.source}: kerf_nominal = {spec.kerf_nominal:g} mm: must be a positive finite kerf")
    lo_min = limits.SIZE_MIN
    for seg, which, t in base.tubes():
        k = t.key
        ext = {p: spec.tol(k, p).extremes for p in PARAMETERS}

        def refuse(param: str, what: str, value: float, rule: str, k: str = k) -> None:
            tol = spec.tol(k, param)
            raise InputError(f"{spec.source}: {k}.{param} = {tol.describe()} {UNITS[param]}: {what} would reach "
                             f"{value:.6g} {'rad' if param == 'beta' else 'mm'}, {rule}")

        od, wall0 = t.value("od"), (t.value("od") - t.value("id")) / 2.0
        if od + ext["od"][0] < lo_min:
            refuse("od", "the outer diameter", od + ext["od"][0], f"below {lo_min:g} mm")
        if od + ext["od"][1] > limits.DIAMETER_MAX:
            refuse("od", "the outer diameter", od + ext["od"][1], f"above {limits.DIAMETER_MAX:g} mm")
        if wall0 + ext["wall"][0] <= 0:
            refuse("wall", "the wall", wall0 + ext["wall"][0], "must stay positive (id < od)")
        id_min = od + ext["od"][0] - 2.0 * (wall0 + ext["wall"][1])
        if id_min < lo_min:
            refuse("wall", "the inner diameter od - 2 wall", id_min, f"below {lo_min:g} mm")
        b = t.value("beta")
        if not (0.0 < b + ext["beta"][0] and b + ext["beta"][1] < 2.0 * math.pi):
            worst = b + ext["beta"][0] if b + ext["beta"][0] <= 0 else b + ext["beta"][1]
            refuse("beta", "the spine angle", worst, "must stay strictly between 0 and 2π")
        if t.value("d_h") + ext["d_h"][0] < lo_min:
            refuse("d_h", "the dovetail rise", t.value("d_h") + ext["d_h"][0], f"below {lo_min:g} mm")
        if spec.kerf_nominal + ext["kerf"][0] <= 0:
            refuse("kerf", "the kerf", spec.kerf_nominal + ext["kerf"][0], "must stay positive")
        d_s = t.value("d_s")
        if d_s + ext["kerf"][0] < lo_min:
            refuse("kerf", f"the slit width d_s = {d_s:g} mm + (kerf - kerf_nominal)", d_s + ext["kerf"][0],
                   f"below {lo_min:g} mm")
        pitch = float(slit_geometry.pitch(d_s, t.value("d_g")))
        if pitch - (d_s + ext["kerf"][1]) < lo_min:
            refuse("kerf", f"the gap d_g = pitch {pitch:g} mm - d_s", pitch - (d_s + ext["kerf"][1]),
                   f"below {lo_min:g} mm")
