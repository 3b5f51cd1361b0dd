"""The report's 3D view: the slit cells it draws and the transforms it composes (docs/files.md "The 3D view").

Two stages: ``view-cells`` meshes one slit cell per tube (beside the others, in any process) and
the final ``view`` computes each segment's transforms on its slider grid with the forward
kinematics of ``catr-fab fk``, under the elastic limit of the ``stiffness`` stage (the model of
``kinematics.json``).  No file: the report inlines both.
"""

from __future__ import annotations

from pathlib import Path

from catr_fab.pipeline.stages import BuildContext, elastic_model

__all__ = ["stage_view_cells", "stage_view"]


def stage_view_cells(ctx: BuildContext) -> list[Path]:
    """One slit cell per tube, keyed ``<segment>-<tube>``, faceted at :data:`~catr_fab.tolerances.VIEW_FACET_STEP`."""
    from catr_fab.mesh.cell import slit_cell
    from catr_fab.tolerances import VIEW_FACET_STEP

    ctx.results["view_cells"] = {f"{seg.name}-{which}": slit_cell(seg, which, VIEW_FACET_STEP)
                                 for seg, which, _tube in ctx.robot.tubes()}
    return []


def stage_view(ctx: BuildContext) -> list[Path]:
    """The 3D view's tables (:func:`~catr_fab.kinematics.view.view_tables`) and the cells; nothing
    when the ``kinematics`` or ``view-cells`` stage did not run."""
    from catr_fab.kinematics.view import view_tables

    if ctx.results.get("kinematics") is None or ctx.results.get("view_cells") is None:
        ctx.results["view"] = None
        return []
    model, _strokes = elastic_model(ctx.results)
    cells = [{which: seg.tube(which).slits.N for which in ("outer", "inner")} for seg in ctx.robot.segments]
    ctx.results["view"] = {"tables": view_tables(model, cells), "cells": ctx.results["view_cells"]}
    return []
