"""The workspace beside the paper's (docs/model.md §6.5): its stated angles and its 870 cm³.

:mod:`catr_fab.kinematics.workspace` measures volumes for any angles it is given; this module
supplies the paper's (Table II's maximum bending angles, by segment name) and puts its reported
volume beside the result, so the kinematics never reads the published numbers itself.
"""

from __future__ import annotations

import math

from catr_fab.errors import InputError
from catr_fab.kinematics.fk import RobotModel
from catr_fab.kinematics.workspace import angle_limited_volume, workspace_volumes
from catr_fab.validation.paper import TABLE2_THETA_MAX_DEG, WORKSPACE_CM3

__all__ = ["PAPER_VOLUME_CM3", "paper_angles", "paper_angle_limited_volume", "paper_workspace_volumes"]

#: The paper's reported task-space volume (cm³) of the Table II design with ``q_p`` inactive.
PAPER_VOLUME_CM3 = WORKSPACE_CM3


def paper_angles(model: RobotModel) -> tuple[float, ...] | None:
    """The paper's stated maximum bending angles (rad; Table II, by segment name), or ``None``
    when a segment of ``model`` has no such name (not the paper's robot)."""
    try:
        return tuple(math.radians(TABLE2_THETA_MAX_DEG[s.name]) for s in model.segments)
    except KeyError:
        return None


def paper_angle_limited_volume(model: RobotModel, n: int = 1_000_000, seed: int = 0, **volume_kw) -> dict:
    """:func:`~catr_fab.kinematics.workspace.angle_limited_volume` at the paper's stated angles;
    an :class:`~catr_fab.errors.InputError` when ``model``'s segments are not the paper's."""
    angles = paper_angles(model)
    if angles is None:
        raise InputError("angle-limited workspace: no angles given and the segments "
                         f"({', '.join(s.name for s in model.segments)}) are not the paper's "
                         f"({', '.join(TABLE2_THETA_MAX_DEG)})")
    return angle_limited_volume(model, angles, n, seed, **volume_kw)


def paper_workspace_volumes(model: RobotModel, n: int = 1_000_000, seed: int = 0, points=None,
                            **volume_kw) -> dict:
    """:func:`~catr_fab.kinematics.workspace.workspace_volumes` at the paper's stated angles
    (``angle_limited`` is ``None`` when the model is not the paper's), with ``"paper_cm3"``."""
    out = workspace_volumes(model, n, seed, angles=paper_angles(model), points=points, **volume_kw)
    return {**out, "paper_cm3": PAPER_VOLUME_CM3}
