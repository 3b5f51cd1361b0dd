"""Table IV calibrated: the compliance factor of each set-up fitted on some loads, the other loads
predicted (docs/calibration.md §5).

The paper does not say how its segment was oriented (docs/model.md §7.2), so each set-up of
:data:`~catr_fab.validation.table_iv_rod.SETUPS` is calibrated separately, with its actuator held
in position (the paper's lead screw), and set beside the frictionless columns of
:func:`~catr_fab.validation.table_iv_rod.setups`.  A calibration, labelled as one: it reads the
paper's measurements.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from catr_fab.errors import InputError
from catr_fab.physics.loading import Adjust
from catr_fab.physics.statics import G_N_PER_GRAM
from catr_fab.validation import table_iv_rod
from catr_fab.validation.calibrate import DIRECTIONS, INPLANE, error_stats, fit_factor, predict_loads

__all__ = ["fit_table_iv", "table_iv_calibration"]


def _direction_of(vector) -> str:
    return next(k for k, v in DIRECTIONS.items() if np.allclose(v, vector))


def fit_table_iv(segment, outer: dict, inner: dict, setup: str, train_loads=(20,), adjust: Adjust = Adjust()) -> dict:
    """Table IV under one set-up of :data:`~catr_fab.validation.table_iv_rod.SETUPS`, calibrated:
    the compliance factor of the set-up's load direction fitted on the ``train_loads`` rows (g),
    the other rows predicted with it (docs/calibration.md §5).  Actuator held in position.

    Returns ``{"setup", "held", "parameter", "value", "sigma", "dof", "note", "train_loads",
    "fit_rms", "heldout_rms", "heldout_max", "heldout_failed", "rows": [{"Dp", "load_g",
    "measured", "predicted", "train"}]}``; ``heldout_rms`` is ``None`` if a held-out row has no
    equilibrium (``heldout_failed`` counts them).  A calibration, labelled as one: it reads the
    paper's measurements.
    """
    direction = _direction_of(table_iv_rod.SETUPS[setup][1])
    name = "inplane_compliance" if direction in INPLANE else "lateral_compliance"
    train_loads = tuple(float(g) for g in train_loads)
    rows = [(D, g, (D, g * G_N_PER_GRAM, direction, m)) for D, g, m in table_iv_rod.cases()]
    train = [r for _, g, r in rows if float(g) in train_loads]
    test = [(D, g, r) for D, g, r in rows if float(g) not in train_loads]
    if not train or not test:
        raise InputError(f"train_loads = {list(train_loads)} g: Table IV's loads are 20, 30 and 40 g; "
                         "some must be fitted and some held out")
    value, sigma, dof, note, res = fit_factor(segment, outer, inner, train, adjust, name)
    fitted = replace(adjust, **{name: value})
    pred = predict_loads(segment, outer, inner, [r for _, _, r in test], fitted)
    err = [p - r[3] for p, (_, _, r) in zip(pred, test) if p is not None]
    failed = sum(p is None for p in pred)
    h_rms, h_max = error_stats(err) if err and not failed else (None, None)
    penalty = float(segment.length)  # fit_factor's residual of a row without equilibrium
    out_rows = [{"Dp": r[0], "load_g": g, "measured": r[3], "predicted": None if e == penalty else float(r[3] + e),
                 "train": True}
                for (_, g, r), e in zip([x for x in rows if float(x[1]) in train_loads], res.fun)]
    out_rows += [{"Dp": D, "load_g": g, "measured": r[3], "predicted": p, "train": False}
                 for (D, g, r), p in zip(test, pred)]
    out_rows.sort(key=lambda r: (r["Dp"], r["load_g"]))
    return {"setup": setup, "held": "position", "direction": direction, "parameter": name, "value": value,
            "sigma": sigma, "dof": dof, "note": note, "train_loads": list(train_loads),
            "fit_rms": error_stats(res.fun)[0], "heldout_rms": h_rms, "heldout_max": h_max,
            "heldout_failed": failed, "rows": out_rows}


def table_iv_calibration(segment, outer: dict, inner: dict, frictionless=None, setups=None,
                         train_loads=(20,)) -> dict:
    """Every set-up calibrated on ``train_loads`` beside the frictionless columns
    (:func:`~catr_fab.validation.table_iv_rod.setups`, or ``frictionless`` if given): each set-up is
    fitted separately, since the paper does not say which it used.  Returns ``{"frictionless":
    [{"setup", "held", "rms"}], "best_frictionless", "calibrated": [fit_table_iv],
    "best_calibrated"}`` (best: the smallest rms among the columns that have one; held-out rms for
    the calibrated)."""
    cols = frictionless if frictionless is not None else table_iv_rod.setups(segment, outer, inner)
    plain = [{"setup": c["setup"], "held": c["held"], "rms": c["rms"]} for c in cols]
    with_rms = [c for c in plain if c["rms"] is not None]
    fits = [fit_table_iv(segment, outer, inner, s, train_loads)
            for s in (setups if setups is not None else table_iv_rod.SETUPS)]
    ok = [f for f in fits if f["heldout_rms"] is not None]
    return {"frictionless": plain, "best_frictionless": min(with_rms, key=lambda c: c["rms"]) if with_rms else None,
            "calibrated": fits, "best_calibrated": min(ok, key=lambda f: f["heldout_rms"]) if ok else None}
