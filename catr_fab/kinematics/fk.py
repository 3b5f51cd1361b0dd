"""Multi-segment forward kinematics by homogeneous transforms (docs/model.md §6; paper Section IV).

Per segment ``T_z(q) R_z(alpha) T_x(r) R_y(theta) T_x(-r) R_z(-alpha)`` with ``r = L_b/theta``.

**Decision (docs/model.md §6).** The paper's chain omits the closing ``R_z(-alpha)``; we keep it (the
constant-curvature convention of Webster & Jones 2010).  Each segment's ``alpha`` is then
measured in the frame transported without twist from the base, which is what a base-mounted
rotation motor commands through a torsionally stiff tube, and it makes the retracted-distal
rule ``alpha_d = alpha_p`` mean "same bending plane": two segments with equal ``alpha`` compose
to one rotation ``R_z(alpha) R_y(theta_p + theta_d) R_z(-alpha)``.

In closed form a segment's rotation is ``R = R_z(α) R_y(θ) R_z(-α)`` and its translation is
``R_z(α) · L_b [(1-cos θ)/θ, 0, sin θ/θ] + (0, 0, q)`` — the same as Eq. 5 — evaluated with
:func:`~catr_fab.physics.kinetostatics.one_minus_cos_over` so ``theta → 0`` gives ``T_z(q + L_b)``
without a branch.

Retracted distal (paper Eq. for ``alpha_d``, docs/model.md §6): while ``q_d < 0`` the distal segment's
bending direction is locked to the proximal's, ``alpha_d = alpha_p``; its ``theta_M`` is ignored
and only ``|D_p^d|`` matters.  ``q_d >= 0`` frees it.  Following the paper's chain, a negative
``q_d`` moves the distal base back along the proximal tip's axis.

Segment locks (docs/model.md §3.4): each segment stops bending at its push lock ``Dp_push > 0``
and its pull lock ``Dp_pull < 0`` (:func:`~catr_fab.physics.slit.segment_locks`).  Beyond a lock
the extra actuator travel becomes axial strain and the tip stays at the locked pose, so
:func:`forward` evaluates Eqs. 1–5 with ``D_p`` saturated at the locks
(:func:`~catr_fab.physics.kinetostatics.saturate`) and flags the row ``locked``;
:meth:`RobotModel.bounds` keeps ``D_p`` within both the stroke and the locks, which is the range
the IK, the workspace and the dexterity sample.

The elastic limit (docs/stiffness.md §7): a segment may also carry its elastic stroke
``Dp_elastic = (pull < 0, push > 0)``, the ``D_p`` at which the FE peak strain of one of its
tubes reaches the material's limit.  Under ``RobotModel.limit == "elastic"`` :func:`forward`
bounds ``D_p`` by it as well as by the locks (a row beyond it gets the bounded pose) and
:meth:`RobotModel.bounds` keeps the IK and the workspace inside it; under ``"lock"`` the locks
alone bound the pose.  Either way ``Poses.yields`` says which rows ask for more than the
elastic stroke (``None`` where it is not known).

Actuation rows are ``(q_p, Dp_p, thetaM_p, q_d, Dp_d, thetaM_d)`` (docs/model.md §8), three columns per
segment; every function is vectorised over rows.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass

import numpy as np

from catr_fab.design.model import Robot
from catr_fab.errors import InputError
from catr_fab.physics.kinetostatics import arc, offsets, one_minus_cos_over, saturate, sin_over
from catr_fab.physics.slit import segment_locks

__all__ = [
    "SegmentModel",
    "RobotModel",
    "Poses",
    "segment_transform",
    "segment_states",
    "saturate_rows",
    "yield_rows",
    "forward",
    "LIMITS",
    "backbone",
    "ACTUATION_COLUMNS",
]

ACTUATION_COLUMNS = ("q_p", "Dp_p", "thetaM_p", "q_d", "Dp_d", "thetaM_d")


#: Fields of one segment in ``kinematics.json`` (all required; ``Dp_elastic`` may be added).
_SEGMENT_FIELDS = ("name", "d_o", "d_i", "L", "stroke", "translation", "rotation", "Dp_pull", "Dp_push")

#: What may bound a segment's ``D_p`` besides its stroke: the locks alone, or the locks and the
#: elastic stroke (module docstring).
LIMITS = ("elastic", "lock")


def _number(k: int, field: str, value, pair: bool):
    """``value`` as a float (or a ``[min, max]`` pair), else an InputError naming ``segments[k].field``."""
    try:
        out = tuple(float(x) for x in value) if pair else float(value)
        if pair and len(out) != 2:
            raise ValueError
    except (TypeError, ValueError):
        raise InputError(f"kinematic model: segments[{k}].{field} = {value!r} is not "
                         f"{'a [min, max] pair of numbers' if pair else 'a number'}") from None
    return out


@dataclass(frozen=True, slots=True)
class SegmentModel:
    """What the kinematics needs of one segment (mm, rad).

    Dp_pull, Dp_push : mm — the pull (``< 0``) and push (``> 0``) lock actuations: beyond them
        the segment stops bending (docs/model.md §3.4; ``Locks.Dp_range`` of
        :func:`~catr_fab.physics.slit.segment_locks`).
    Dp_elastic : ``(pull < 0, push > 0)`` mm, the elastic stroke (module docstring), or ``None``
        when it is not known.
    """

    name: str
    d_o: float
    d_i: float
    L: float
    stroke: tuple[float, float]
    translation: tuple[float, float]
    rotation: tuple[float, float]
    Dp_pull: float
    Dp_push: float
    Dp_elastic: tuple[float, float] | None = None

    def __post_init__(self):
        if not self.Dp_pull < 0.0:
            raise InputError(f"kinematic model segment {self.name!r}: Dp_pull = {self.Dp_pull:g} mm "
                             "must be < 0 (the pull lock, docs/model.md §3.4)")
        if not self.Dp_push > 0.0:
            raise InputError(f"kinematic model segment {self.name!r}: Dp_push = {self.Dp_push:g} mm "
                             "must be > 0 (the push lock, docs/model.md §3.4)")
        if self.Dp_elastic is not None and not self.Dp_elastic[0] < 0.0 < self.Dp_elastic[1]:
            raise InputError(f"kinematic model segment {self.name!r}: Dp_elastic = {list(self.Dp_elastic)} mm "
                             "must be [pull < 0, push > 0] (the elastic stroke, docs/stiffness.md §7)")

    @property
    def Dp_bounds(self) -> tuple[float, float]:
        """``D_p`` range the segment can use: ``[max(stroke_min, Dp_pull), min(stroke_max, Dp_push)]`` (mm)."""
        return (max(self.stroke[0], self.Dp_pull), min(self.stroke[1], self.Dp_push))

    def Dp_range(self, limit: str) -> tuple[float, float]:
        """The bending range under ``limit``: the locks, and under ``"elastic"`` the elastic stroke
        too (mm; the stroke is not applied)."""
        if limit == "elastic" and self.Dp_elastic is not None:
            return (max(self.Dp_pull, self.Dp_elastic[0]), min(self.Dp_push, self.Dp_elastic[1]))
        return (self.Dp_pull, self.Dp_push)


@dataclass(frozen=True, slots=True)
class RobotModel:
    """The kinematic model of a robot: its segments, proximal first.

    limit : ``"lock"`` (the locks bound ``D_p``) or ``"elastic"`` (the locks and each segment's
    ``Dp_elastic``; a segment without one is bounded by its locks).  :meth:`with_elastic` sets it.
    """

    segments: tuple[SegmentModel, ...]
    limit: str = "lock"

    def __post_init__(self):
        if self.limit not in LIMITS:
            raise InputError(f"limit = {self.limit!r}: expected one of {', '.join(LIMITS)}")

    def with_elastic(self, strokes: dict, limit: str = "elastic") -> "RobotModel":
        """This model with the elastic strokes ``{segment name: elastic_stroke or None}`` (the
        ``elastic_stroke`` of :func:`~catr_fab.physics.fe.summary.elastic_stroke`) and ``limit``."""
        from dataclasses import replace

        segs = []
        for s in self.segments:
            es = strokes.get(s.name)
            segs.append(replace(s, Dp_elastic=None if es is None else (es["pull"]["Dp"], es["push"]["Dp"])))
        return RobotModel(tuple(segs), limit)

    @classmethod
    def from_design(cls, robot: Robot) -> "RobotModel":
        segs = []
        for seg in robot.segments:
            d_o, d_i = offsets(seg)
            Dp_pull, Dp_push = segment_locks(seg).Dp_range
            segs.append(SegmentModel(seg.name, d_o, d_i, seg.length, tuple(seg.stroke),
                                     tuple(seg.translation), tuple(seg.rotation), Dp_pull, Dp_push))
        return cls(tuple(segs))

    @property
    def n_inputs(self) -> int:
        return 3 * len(self.segments)

    @property
    def columns(self) -> tuple[str, ...]:
        return ACTUATION_COLUMNS[: self.n_inputs]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of an actuation row (docs/model.md §6, Eq. IK_Con_Op).

        ``D_p`` is bounded by the stroke and by the segment's locks,
        ``[max(stroke_min, Dp_pull), min(stroke_max, Dp_push)]`` (docs/model.md §3.4), and under
        the elastic limit by its elastic stroke too.
        """
        lo, hi = [], []
        for s in self.segments:
            r_lo, r_hi = s.Dp_range(self.limit)
            d_lo, d_hi = max(s.stroke[0], r_lo), min(s.stroke[1], r_hi)
            lo += [s.translation[0], d_lo, s.rotation[0]]
            hi += [s.translation[1], d_hi, s.rotation[1]]
        return np.array(lo), np.array(hi)

    def to_dict(self) -> dict:
        return {"segments": [asdict(s) for s in self.segments], "limit": self.limit}

    @classmethod
    def from_dict(cls, data: dict) -> "RobotModel":
        """The model of :meth:`to_dict`; a missing or malformed field is an :class:`InputError` naming it."""
        if not isinstance(data, dict) or not isinstance(data.get("segments"), list):
            raise InputError("kinematic model: missing field \"segments\" (a list of segment objects)")
        segs = []
        for k, s in enumerate(data["segments"]):
            if not isinstance(s, dict):
                raise InputError(f"kinematic model: segments[{k}] is not an object")
            missing = [f for f in _SEGMENT_FIELDS if f not in s]
            if missing:
                raise InputError(f"kinematic model: segments[{k}] lacks field(s) {', '.join(missing)} "
                                 f"(expected {', '.join(_SEGMENT_FIELDS)})")
            v = {f: _number(k, f, s[f], pair=f in ("stroke", "translation", "rotation")) for f in _SEGMENT_FIELDS[1:]}
            elastic = None if s.get("Dp_elastic") is None else _number(k, "Dp_elastic", s["Dp_elastic"], pair=True)
            segs.append(SegmentModel(str(s["name"]), v["d_o"], v["d_i"], v["L"], v["stroke"], v["translation"],
                                     v["rotation"], v["Dp_pull"], v["Dp_push"], elastic))
        return cls(tuple(segs), str(data.get("limit", "lock")))

    @classmethod
    def loads(cls, text: str) -> "RobotModel":
        """A model from JSON text: ``kinematics.json`` (under ``"model"``) or a bare model dict."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"kinematic model: not valid JSON ({exc})") from None
        if not isinstance(data, dict):
            raise InputError("kinematic model: expected a JSON object with \"segments\"")
        return cls.from_dict(data.get("model", data))


@dataclass(frozen=True)
class Poses:
    """Tip poses: ``positions (m, 3)`` mm and ``rotations (m, 3, 3)`` in the base frame.

    ``locked (m,)`` bool is true where some segment's ``D_p`` lay beyond its lock, so the pose is
    the saturated one (docs/model.md §3.4).  ``yields (m,)`` bool is true where some segment's
    ``D_p`` lay beyond its elastic stroke (under the elastic limit the pose is then the bounded
    one); ``None`` when no segment's elastic stroke is known.
    """

    positions: np.ndarray
    rotations: np.ndarray
    locked: np.ndarray
    yields: np.ndarray | None = None

    @property
    def directions(self) -> np.ndarray:
        """Pointing direction ``O3Z3`` = third column of the tip rotation, ``(m, 3)``."""
        return self.rotations[..., :, 2]


def segment_transform(q, theta, alpha, L_b) -> tuple[np.ndarray, np.ndarray]:
    """Rotation ``(m, 3, 3)`` and translation ``(m, 3)`` of one segment (docs/model.md §6).

    ``T_z(q) R_z(α) T_x(r) R_y(θ) T_x(-r) R_z(-α)`` in closed form; exact at ``θ = 0``.
    """
    q, theta, alpha, L_b = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (q, theta, alpha, L_b)))
    ca, sa = np.cos(alpha), np.sin(alpha)
    ct, st = np.cos(theta), np.sin(theta)
    v = 1.0 - ct
    # R_z(α) R_y(θ) R_z(-α): Rodrigues rotation by θ about the axis (-sin α, cos α, 0).
    R = np.empty(q.shape + (3, 3))
    R[..., 0, 0] = ct + sa * sa * v
    R[..., 0, 1] = -ca * sa * v
    R[..., 0, 2] = ca * st
    R[..., 1, 0] = -ca * sa * v
    R[..., 1, 1] = ct + ca * ca * v
    R[..., 1, 2] = sa * st
    R[..., 2, 0] = -ca * st
    R[..., 2, 1] = -sa * st
    R[..., 2, 2] = ct
    radial = L_b * one_minus_cos_over(theta)
    p = np.stack([radial * ca, radial * sa, L_b * sin_over(theta) + q], axis=-1)
    return R, p


def _as_rows(model: RobotModel, A) -> np.ndarray:
    A = np.asarray(A, dtype=float)
    if A.ndim == 1:
        A = A[None, :]
    if A.ndim != 2 or A.shape[1] != model.n_inputs:
        raise InputError(f"actuation rows must have {model.n_inputs} columns "
                         f"({', '.join(model.columns)}), got shape {A.shape}")
    return A


def saturate_rows(model: RobotModel, A) -> tuple[np.ndarray, np.ndarray]:
    """Actuation rows with every ``D_p`` saturated at its segment's locks (docs/model.md §3.4),
    and under the elastic limit at its elastic stroke.

    Returns ``(A' (m, 3k), locked (m, k))``: ``A'`` is ``A`` with each ``D_p`` clipped to
    ``Dp_range(model.limit)`` (:func:`~catr_fab.physics.kinetostatics.saturate`; the stroke is not
    applied), ``locked[:, j]`` true where segment ``j``'s ``D_p`` lay beyond a lock.
    """
    A = _as_rows(model, A)
    out = A.copy()
    locked = np.zeros((A.shape[0], len(model.segments)), bool)
    for k, s in enumerate(model.segments):
        out[:, 3 * k + 1] = saturate(A[:, 3 * k + 1], *s.Dp_range(model.limit))[0]
        locked[:, k] = saturate(A[:, 3 * k + 1], s.Dp_pull, s.Dp_push)[1]
    return out, locked


def yield_rows(model: RobotModel, A) -> np.ndarray | None:
    """``(m,)`` bool: rows asking some segment for more than its elastic stroke; ``None`` when no
    segment's elastic stroke is known."""
    A = _as_rows(model, A)
    known = [(k, s) for k, s in enumerate(model.segments) if s.Dp_elastic is not None]
    if not known:
        return None
    out = np.zeros(A.shape[0], bool)
    for k, s in known:
        out |= saturate(A[:, 3 * k + 1], *s.Dp_elastic)[1]
    return out


def segment_states(model: RobotModel, A):
    """Per segment ``(q, theta, alpha, L_b)`` arrays for actuation rows ``A (m, 3k)``.

    ``D_p`` is saturated at the segment's locks first (:func:`saturate_rows`), so the states are
    those of the pose the robot takes.
    """
    return _chain_states(model, saturate_rows(model, A)[0])


def _chain_states(model: RobotModel, A: np.ndarray):
    """:func:`segment_states` of rows whose ``D_p`` are already saturated."""
    states = []
    alpha_prev = None
    for k, s in enumerate(model.segments):
        q, D_p, theta_M = A[:, 3 * k], A[:, 3 * k + 1], A[:, 3 * k + 2]
        a = arc(D_p, theta_M, s.d_o, s.d_i, s.L)
        alpha = a.alpha
        if alpha_prev is not None:
            alpha = np.where(q < 0, alpha_prev, alpha)
        states.append((q, a.theta, alpha, a.L_b))
        alpha_prev = alpha
    return states


def forward(model: RobotModel, A) -> Poses:
    """Tip poses for actuation rows ``A`` of shape ``(m, 3k)`` (or one row ``(3k,)``).

    docs/model.md §6.  Each ``D_p`` is saturated at its segment's locks (§3.4): a row beyond a
    lock gives exactly the pose of the row with ``D_p`` at the lock, and ``Poses.locked`` says
    so.  Returns :class:`Poses` with ``m`` rows.
    """
    yields = yield_rows(model, A)
    A, locked = saturate_rows(model, A)
    m = A.shape[0]
    R_tot = np.broadcast_to(np.eye(3), (m, 3, 3)).copy()
    p_tot = np.zeros((m, 3))
    for q, theta, alpha, L_b in _chain_states(model, A):
        R, p = segment_transform(q, theta, alpha, L_b)
        p_tot = p_tot + np.einsum("mij,mj->mi", R_tot, p)
        R_tot = np.einsum("mij,mjk->mik", R_tot, R)
    return Poses(positions=p_tot, rotations=R_tot, locked=locked.any(axis=1), yields=yields)


def backbone(model: RobotModel, row, samples_per_segment: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """Backbone points ``(m, 3)`` and frames ``(m, 3, 3)`` of the robot for one actuation row.

    Each segment is sampled by evaluating its transform (docs/model.md §6 chain) at fractions ``s``
    of its arc (``theta s``, ``L_b s``), after its straight advance ``q``; ``D_p`` is saturated at
    the locks as in :func:`forward`.  ``m = 1 + samples_per_segment × segments``.
    """
    states = segment_states(model, np.asarray(row, dtype=float)[None, :])
    R_tot = np.eye(3)
    p_tot = np.zeros(3)
    pts, frames = [p_tot], [R_tot]
    s = np.linspace(0.0, 1.0, samples_per_segment)
    for q, theta, alpha, L_b in states:
        R, p = segment_transform(np.full_like(s, q[0]), theta[0] * s, np.full_like(s, alpha[0]), L_b[0] * s)
        seg_pts = p_tot + np.einsum("ij,mj->mi", R_tot, p)
        seg_frames = np.einsum("ij,mjk->mik", R_tot, R)
        pts.extend(seg_pts)
        frames.extend(seg_frames)
        p_tot, R_tot = seg_pts[-1], seg_frames[-1]
    return np.array(pts), np.array(frames)
