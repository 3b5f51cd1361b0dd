"""Tolerance Monte-Carlo and design-space sweeps of the one model, on Dask (docs/sweep.md).

:mod:`~catr_fab.sweep.tolerance` (what varies on a cut tube), :mod:`~catr_fab.sweep.design`
(grids and Latin hypercubes), :mod:`~catr_fab.sweep.evaluate` (the vectorised model and rules),
:mod:`~catr_fab.sweep.run` (chunks, schedulers, the summary), :mod:`~catr_fab.sweep.stats`
(percentiles, sensitivities); the report section is drawn by :mod:`~catr_fab.report.sweep_figures`.
"""

from catr_fab.sweep.run import (
    make_plan,
    run_plan,
    summarise,
)

__all__ = ["make_plan", "run_plan", "summarise"]
