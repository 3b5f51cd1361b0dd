"""The paper's Table IV load test beside the statics model (docs/model.md §7.2).

Table IV's published deviations are data (:mod:`catr_fab.validation.paper`); this module runs
the segment statics of :mod:`catr_fab.physics.statics` (paper Eqs. 6–9) at the same ``D_p`` and
loads, fits the one stiffness that reproduces them best (a calibration, labelled as such) and
tabulates the models side by side for the report and ``verification.json``.
"""

from __future__ import annotations

import numpy as np

from catr_fab.design.model import Segment
from catr_fab.errors import CatrFabError
from catr_fab.physics.kinetostatics import one_minus_cos_over, sin_over
from catr_fab.physics.statics import G_N_PER_GRAM, SegmentStatics, actuation_force, load_deviation, shoot_tips
from catr_fab.validation.paper import TABLE4_DEVIATION_MM

__all__ = [
    "TABLE_IV",
    "TABLE_IV_EI_FIT",
    "table_iv",
    "fit_stiffness",
    "table_iv_fast",
    "TABLE_IV_MODELS",
    "table_iv_models",
]

#: Paper Table IV: ``{D_p^p (mm): {load (g): deviation (mm)}}`` measured by EM tracking.
TABLE_IV = TABLE4_DEVIATION_MM


#: Effective bending stiffness (N mm²) of the paper's proximal segment that reproduces Table IV
#: best with force-held actuation (:func:`fit_stiffness`, least squares over the 9 deviations;
#: rms 0.78 mm).  A calibration from the paper's bench data, ≈ 21× the spine-only ``I_bend``
#: value (12.2) and 1/30 of the ``∫x² dA`` value (7534, tubes passing shear along their length, which
#: tip-welded tubes do not: docs/model.md §7.2); see benchmarks/README.md.
TABLE_IV_EI_FIT = 251.3


def table_iv(segment: Segment, modes=("displacement", "force"), moments=("bend",),
             EI: float | None = None) -> list[dict]:
    """Predicted tip deviations beside the paper's Table IV measurements (mm).

    Returns one dict per ``(D_p, load)`` with ``Dp``, ``load_g``, ``measured`` and
    ``predicted[f"{moment}/{mode}"]``; ``EI`` (N mm²) adds ``predicted[f"EI={EI:g}/{mode}"]``
    with that stiffness and the segment's offsets (e.g. :data:`TABLE_IV_EI_FIT`).
    """
    from dataclasses import replace

    sts = {m: SegmentStatics.from_segment(segment, m) for m in moments}
    if EI is not None:
        base = SegmentStatics.from_segment(segment, "bend")
        sts[f"EI={EI:g}"] = replace(base, EI=float(EI), moment="given")
    rows = []
    for D_p, loads in TABLE_IV.items():
        for g, meas in loads.items():
            pred = {}
            for m, st in sts.items():
                for mode in modes:
                    try:
                        pred[f"{m}/{mode}"] = load_deviation(st, D_p, g, mode=mode)
                    except CatrFabError:
                        pred[f"{m}/{mode}"] = None
            rows.append({"Dp": D_p, "load_g": g, "measured": meas, "predicted": pred})
    return rows


def fit_stiffness(segment: Segment, mode: str = "force", bounds=(10.0, 1.0e4)) -> dict:
    """The single ``EI`` (N mm²) that best reproduces Table IV (least squares on the 9 deviations).

    A diagnostic, not a model: it says how stiff the segment behaved on the paper's bench
    compared with the spine-only (``I_bend``) and full-shear (``∫x² dA``) stiffnesses.
    Returns ``{"EI", "mode", "rms_error", "max_abs_error", "predicted": [...]}`` (mm).
    """
    from dataclasses import replace

    from scipy.optimize import minimize_scalar

    base = SegmentStatics.from_segment(segment, "bend")
    cases = [(D, g, meas) for D, loads in TABLE_IV.items() for g, meas in loads.items()]

    def predict(EI):
        st = replace(base, EI=EI, moment="fit")
        return np.array([load_deviation(st, D, g, mode=mode) for D, g, _ in cases])

    meas = np.array([c[2] for c in cases])

    def cost(logEI):
        try:
            return float(np.sum((predict(np.exp(logEI)) - meas) ** 2))
        except CatrFabError:
            return 1e12

    res = minimize_scalar(cost, bounds=tuple(np.log(bounds)), method="bounded", options={"xatol": 1e-3})
    EI = float(np.exp(res.x))
    pred = predict(EI)
    return {"EI": EI, "mode": mode, "rms_error": float(np.sqrt(np.mean((pred - meas) ** 2))),
            "max_abs_error": float(np.max(np.abs(pred - meas))),
            "predicted": [{"Dp": D, "load_g": g, "measured": m, "predicted": float(p)}
                          for (D, g, m), p in zip(cases, pred)]}


def table_iv_fast(segment: Segment, EI: float = TABLE_IV_EI_FIT, mode: str = "force") -> list[dict]:
    """:func:`table_iv` for one stiffness by vectorised shooting (numpy only, ~tens of ms).

    Used by the build; the same numbers as the ``solve_bvp`` path (tested to 1e-5 mm).
    Returns dicts ``{"Dp", "load_g", "measured", "predicted"}`` (mm).
    """
    from dataclasses import replace

    st = replace(SegmentStatics.from_segment(segment, "bend"), EI=float(EI), moment="given")
    cases = [(D, g, meas) for D, loads in TABLE_IV.items() for g, meas in loads.items()]
    D = np.array([c[0] for c in cases])
    W = np.array([c[1] for c in cases]) * G_N_PER_GRAM
    L_b = np.array([st.backbone_length(d) for d in D])
    theta = D / st.lever
    # unloaded: the exact arc of Eq. 5 and F_A = EIθ/(L_b lever) (tested against both solvers)
    free = np.column_stack([L_b * one_minus_cos_over(theta), L_b * sin_over(theta)])
    FA = actuation_force(st, L_b, theta)
    if mode == "force":
        loaded, _ = shoot_tips(st, L_b, F_A=FA, load=(-W, 0.0))
    elif mode == "displacement":
        loaded, _ = shoot_tips(st, L_b, theta=theta, load=(-W, 0.0))
    else:
        raise ValueError(f"mode = {mode!r}: expected 'displacement' or 'force'")
    dev = np.linalg.norm(free - loaded, axis=1)
    return [{"Dp": d, "load_g": g, "measured": m, "predicted": float(v)} for (d, g, m), v in zip(cases, dev)]


#: The stiffness models set beside Table IV: (label, second moment of :class:`SegmentStatics`).
TABLE_IV_MODELS = (
    ("the paper's reading, E(I_o + I_i) with the lateral I", "lateral"),
    ("spine only, I_bend about the spine's centroid", "bend"),
    ("shear passed along the length (not this robot), ∫x²dA about the tube axis", "axis"),
)


def table_iv_models(segment: Segment, EI_fit: float = TABLE_IV_EI_FIT) -> list[dict]:
    """Table IV predicted by each stiffness model in the force-held statics (docs/model.md §7.2).

    Returns ``[{"label", "EI", "values"}]``: the ``EI`` fitted to Table IV first, then the closed
    forms of :data:`TABLE_IV_MODELS`; ``values`` are the predicted deviations (mm) in Table IV's
    order, or ``None`` when the model has no equilibrium under the load (the segment folds over).
    """
    models = [("EI fitted to Table IV", float(EI_fit))]
    models += [(label, SegmentStatics.from_segment(segment, moment).EI) for label, moment in TABLE_IV_MODELS]
    columns = []
    for label, EI in models:
        try:
            values = [r["predicted"] for r in table_iv_fast(segment, EI)]
        except CatrFabError:
            values = None
        columns.append({"label": label, "EI": float(EI), "values": values})
    return columns

