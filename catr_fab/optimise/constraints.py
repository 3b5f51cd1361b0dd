"""Every constraint of a slit-design formulation evaluated at one concrete pair (paper Sec. III; docs/model.md §5).

Independent of the vectorised search in :mod:`catr_fab.optimise.model`: this is what the tests and
the outputs check.  It takes the formulation and the pair point as plain objects (their fields are
read, nothing is imported from the model, which calls this).
"""

from __future__ import annotations

import math

from catr_fab import tolerances
from catr_fab.design.model import Segment
from catr_fab.design import slit_geometry
from catr_fab.physics import slit

__all__ = ["ODD_N", "pair_constraints"]

#: The odd numbers of dovetail periods Table I allows.
ODD_N = (1, 3, 5)


def _row(name, value, limit, kind, scale=1.0, eq_rel=1e-9):
    """One constraint row: ``kind`` is ``ge`` (value ≥ limit), ``le`` or ``eq`` (to ``eq_rel``)."""
    tol = 1e-9 * max(abs(limit), scale)
    if kind == "ge":
        slack = value - limit
    elif kind == "le":
        slack = limit - value
    else:
        slack = -abs(value - limit)
    ok = slack >= -tol if kind != "eq" else abs(value - limit) <= eq_rel * max(abs(limit), 1e-300)
    active = kind != "eq" and abs(value - limit) <= 1e-6 * max(abs(limit), scale)
    return {"name": name, "value": float(value), "limit": float(limit), "kind": kind,
            "slack": float(slack), "ok": bool(ok), "active": bool(active)}


def pair_constraints(segment: Segment, form, pt, printed: bool = False) -> list[dict]:
    """Every constraint of the formulation evaluated at a concrete pair design (mm, rad).

    ``form`` : :class:`~catr_fab.optimise.model.Formulation`; ``pt`` : :class:`~catr_fab.optimise.model.PairPoint`.

    Independent of the vectorised search: this is what the tests and the output check.  The
    features are the :class:`~catr_fab.design.model.Slits` accessors (:mod:`catr_fab.design.slit_geometry`).
    Integrality (``N``) and oddness (``n``) are reported as ``eq`` rows.  Equalities hold to
    1e-9 relative for optimised designs; ``printed=True`` (Table III, four printed digits) uses
    the check tolerances ``COUPLING_REL``, ``PITCH_REL`` and ``CLOSURE_REL`` instead.
    """
    rel_c = tolerances.COUPLING_REL if printed else 1e-9
    rel_p = tolerances.PITCH_REL if printed else 1e-9
    rel_k = tolerances.CLOSURE_REL if printed else 1e-9
    rows = []
    b = form.bounds
    L = float(segment.length)
    m = form.feature
    for which, p in (("outer", pt.outer), ("inner", pt.inner)):
        t = segment.tube(which)
        for name in ("d_s", "d_h", "l_s", "d_g", "theta_s", "N"):
            lo, hi = b[name]
            v = getattr(p, name)
            rows.append(_row(f"{name}-min.{which}", v, lo, "ge"))
            rows.append(_row(f"{name}-max.{which}", v, hi, "le"))
        rows.append(_row(f"N-integer.{which}", p.N, round(p.N), "eq"))
        rows.append(_row(f"n-odd.{which}", p.n, p.n if p.n in ODD_N else -1, "eq"))
        rows.append(_row(f"beta-min.{which}", p.beta, 0.0, "ge", 1.0))
        rows.append(_row(f"beta-max.{which}", p.beta, form.beta_max, "le"))
        rows.append(_row(f"coupling.{which}", p.n * p.period, float(slit_geometry.cut_arc(t.R_o, p.beta)), "eq",
                         eq_rel=rel_c))
        rows.append(_row(f"pitch.{which}", p.N * p.pitch, L, "eq", eq_rel=rel_p))
        if form.physical:
            rows.append(_row(f"tenon-neck.{which}", p.neck, m, "ge"))
            rows.append(_row(f"material-neck.{which}", p.material_neck, m, "ge"))
            rows.append(_row(f"end-clearance.{which}", p.neck, p.d_s, "ge"))
            rows.append(_row(f"web.{which}", p.web, m, "ge"))
            rows.append(_row(f"spine-arc.{which}", float(slit_geometry.spine_arc(t.R_i, p.beta)), m, "ge"))
            rows.append(_row(f"kerf.{which}", p.d_s, form.kerf, "ge"))
    lhs, rhs = slit.closure_sides(pt.outer.N, pt.outer.d_s, pt.outer.theta_s, pt.inner.N, pt.inner.d_s)
    rows.append(_row("closure", float(lhs), float(rhs), "eq", eq_rel=rel_k))
    if form.physical:
        rows.append(_row("stroke", pt.K, form.stroke_push, "le"))
        rows.append(_row("strain.outer", pt.strain[0], form.strain_limit[0], "le", 1e-3))
        rows.append(_row("strain.inner", pt.strain[1], form.strain_limit[1], "le", 1e-3))
        if math.isfinite(form.theta_max):
            rows.append(_row("theta-max", pt.theta_up, form.theta_max, "le"))
    return rows
