"""Slit design optimisation: the paper's Algorithm 1 and a physically constrained front (docs/model.md §5).

* :mod:`~catr_fab.optimise.model` — the problem (variables, constraints, objectives) and its exact
  reduction to the spine angles ``(β_o, β_i)``;
* :mod:`~catr_fab.optimise.solve` — Algorithm 1 (stage 1, ε-constraint stage 2), the front, the
  knee, the cvxpy relaxation bound, the infeasibility diagnosis;
* :mod:`~catr_fab.optimise.run` — a whole robot: fronts, chosen design, CSV rows and summary;
* :mod:`~catr_fab.report.pareto` — the front plot as SVG/PNG bytes.

Pure: nothing here reads or writes files.
"""

from catr_fab.optimise.model import FORMULATIONS, Formulation, PairModel, PairPoint, TubeModel, formulation_for
from catr_fab.optimise.run import DEFAULT_KERF, CSV_COLUMNS, OptimiseResult, Pick, csv_rows, optimise_robot, parse_pick
from catr_fab.optimise.solve import Front, Search, pick_knee, relaxation_bound, trace_front

__all__ = [
    "FORMULATIONS",
    "Formulation",
    "PairModel",
    "PairPoint",
    "TubeModel",
    "formulation_for",
    "DEFAULT_KERF",
    "CSV_COLUMNS",
    "OptimiseResult",
    "Pick",
    "csv_rows",
    "optimise_robot",
    "parse_pick",
    "Front",
    "Search",
    "pick_knee",
    "relaxation_bound",
    "trace_front",
]
