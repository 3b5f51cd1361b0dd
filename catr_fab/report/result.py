"""What a build computed, as one frozen, typed value: the report renders it and computes nothing.

The report owns the type of what it renders; the pipeline (above it, docs/architecture.md) fills it.

Each stage reads and writes the results it declares (:mod:`catr_fab.pipeline.layout`);
:meth:`BuildResult.from_results` freezes them all the way down (:func:`frozen`): every field is
plain data (read-only mappings, tuples, read-only arrays, frozen dataclasses) or ``None`` when its
stage did not run.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from catr_fab.design.frozen import FrozenMap
from catr_fab.design.model import Robot

__all__ = ["BuildResult", "frozen"]


_SCALARS = (str, bytes, int, float, complex, bool, type(None), np.generic)


def frozen(value):
    """``value`` made immutable all the way down.

    Mappings become :class:`~catr_fab.design.frozen.FrozenMap` of frozen values, lists and tuples
    tuples, sets frozensets, arrays read-only copies; frozen dataclasses must hold frozen values
    already.  Anything else raises ``TypeError`` (a result must be plain data).
    """
    if isinstance(value, _SCALARS):
        return value
    if isinstance(value, (dict, MappingProxyType, FrozenMap)):
        return FrozenMap({k: frozen(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(frozen(v) for v in value)
    if isinstance(value, (set, frozenset)):
        return frozenset(frozen(v) for v in value)
    if isinstance(value, np.ndarray):
        out = np.array(value, copy=True)
        out.setflags(write=False)
        return out
    if _immutable(value):
        return value
    raise TypeError(f"a build result holds a {type(value).__name__}, which is not plain immutable data")


def _immutable(value) -> bool:
    """Whether ``value`` cannot be changed at any depth (scalars, tuples and frozensets of such,
    read-only arrays, frozen dataclasses of such)."""
    if isinstance(value, _SCALARS):
        return True
    if isinstance(value, (tuple, frozenset)):
        return all(_immutable(v) for v in value)
    if isinstance(value, FrozenMap):
        return all(_immutable(v) for v in value.values())
    if isinstance(value, np.ndarray):
        return not value.flags.writeable and value.dtype != object
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (type(value).__dataclass_params__.frozen
                and all(_immutable(getattr(value, f.name)) for f in dataclasses.fields(value)))
    return False


@dataclass(frozen=True, slots=True)
class BuildResult:
    """The results of ``catr-fab build`` for one design (docs/files.md lists the files behind each).

    robot : the design built.
    analysis : the ``analyse`` result (sections, locks, checks).
    paper : the paper's Table III checked against its own constraints.
    kinematics : what the bending figures draw: θ(D_p) curves and backbones straight, pushed, pulled.
    cut : cut list, file names and the :class:`~catr_fab.fabrication.sheet.CutSheet` of every tube.
    job : the rotary tube-laser programs' summary (``job.json``).
    tolerance : the tolerance Monte-Carlo's summary (``tolerance/sweep.json``).
    stiffness : the finite-element stiffness, convergence, strain at the locks, Table IV and forces.
    verification : the bench protocol's expected sweeps, with each segment's ``(D_p, tips)`` arrays.
    workspace : the workspace volumes (lock-bounded and under the paper's angles).
    workspace_points : ``(n, 3)`` mm, the sampled tip positions the volumes came from.
    statics : Table IV and the stiffness models' predictions of it.
    optimise : the slit optimiser's front and summary.
    ik : the six-point line path solved, with its timings.
    mesh_pictures : ``(name, vertices, faces)`` of each tube's coarse picture mesh near the pattern start.
    mesh : the mesh stage's summary.
    inspect : every mesh against the analytic integrals.
    loads : the rod model's tip compliance over each segment's ``D_p`` and Table IV under every
        set-up (``loads.json``, docs/files.md).
    view : the 3D view's transforms on each segment's slider grid and each tube's slit cell
        (``{"tables", "cells"}``, docs/files.md "The 3D view").
    parts : report parts already drawn from the fields above (figures drawn while the meshes ran).
    """

    robot: Robot
    analysis: Mapping[str, Any]
    paper: Mapping[str, Any] | None = None
    kinematics: Mapping[str, Any] | None = None
    cut: Mapping[str, Any] | None = None
    job: Mapping[str, Any] | None = None
    tolerance: Mapping[str, Any] | None = None
    stiffness: Mapping[str, Any] | None = None
    verification: Mapping[str, Any] | None = None
    workspace: Mapping[str, Any] | None = None
    workspace_points: np.ndarray | None = None
    statics: Mapping[str, Any] | None = None
    optimise: Mapping[str, Any] | None = None
    ik: Mapping[str, Any] | None = None
    mesh_pictures: tuple | None = None
    mesh: Mapping[str, Any] | None = None
    inspect: Mapping[str, Any] | None = None
    view: Mapping[str, Any] | None = None
    loads: Mapping[str, Any] | None = None
    parts: Mapping[str, Any] | None = None

    @classmethod
    def from_results(cls, robot: Robot, results: Mapping[str, Any]) -> "BuildResult":
        """Freeze the stages' results (keys are the field names; ``report_parts`` fills ``parts``)."""
        names = {f.name for f in fields(cls)} - {"robot", "analysis", "parts", "mesh"}
        data = {name: frozen(results.get(name)) for name in names}
        data["analysis"] = frozen(results["analyse"])
        data["parts"] = frozen(dict(results.get("report_parts") or {}))
        mesh = results.get("mesh")   # the mesh objects stay with the stages (the report draws its own)
        data["mesh"] = None if mesh is None else frozen({k: v for k, v in mesh.items() if k != "meshes"})
        return cls(robot=robot, **data)
