"""What a build computed, as one frozen, typed value: the report renders it and computes nothing.

The report owns the type of what it renders; the pipeline (above it, docs/architecture.md) fills it.

The stages fill a mutable dict while they run (each sees the ones before it); once they are done,
:meth:`BuildResult.from_results` freezes it.  Every field is plain data (JSON-like mappings and
numpy arrays) or ``None`` when its stage did not run.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from catr_fab.design.model import Robot

__all__ = ["BuildResult"]


def _frozen(value):
    if isinstance(value, dict):
        return MappingProxyType(value)
    if isinstance(value, np.ndarray):
        value = value.view()
        value.setflags(write=False)
    return value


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
    parts: Mapping[str, Any] | None = None

    @classmethod
    def from_results(cls, robot: Robot, results: Mapping[str, Any]) -> "BuildResult":
        """Freeze the stages' results (keys are the field names; ``report_parts`` fills ``parts``)."""
        names = {f.name for f in fields(cls)} - {"robot", "analysis"}
        data = {name: _frozen(results.get(name)) for name in names}
        data["analysis"] = _frozen(results["analyse"])
        data["parts"] = _frozen(dict(results.get("report_parts") or {}))
        return cls(robot=robot, **data)
