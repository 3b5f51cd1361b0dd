"""One slit cell of a tube as an open triangle mesh: what the report's 3D view instances along the
bent backbone (docs/files.md "The 3D view").

All ``N`` cells of a tube are congruent and stack conformingly (:mod:`catr_fab.mesh.build`), so the
cell is cut from the mesh of the same tube with one slit: the triangles between the pattern start
and one pitch further, outer and inner surfaces and slit walls, open at both ends.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from catr_fab.fabrication.arcs import sagitta
from catr_fab.mesh.build import tube_mesh
from catr_fab.tolerances import GEOMETRY_ABS

__all__ = ["slit_cell"]


def slit_cell(segment, which: str, angular_step: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(n, 3)`` mm and faces ``(m, 3)`` of one slit cell of tube ``which`` of ``segment``.

    In the tube's frame (docs/model.md §1: axis ``z``, the outer tube's spine at ``φ = 0``, the
    inner's at ``π``), ``z`` from 0 to the pitch; facets of ``angular_step`` rad on the outer surface.
    """
    tube = segment.tube(which)
    one = dataclasses.replace(tube, slits=dataclasses.replace(tube.slits, N=1))
    short = dataclasses.replace(segment, length=tube.slits.pitch, **{which: one})
    m = tube_mesh(short, which, chord=sagitta(tube.R_o, angular_step), validate=False, cache=False)
    z = m.vertices[m.faces][:, :, 2]
    keep = np.all((z > m.pattern_start - GEOMETRY_ABS) & (z < m.pattern_start + m.pitch + GEOMETRY_ABS), axis=1)
    used, faces = np.unique(m.faces[keep], return_inverse=True)
    vertices = m.vertices[used] - np.array([0.0, 0.0, m.pattern_start])
    return vertices, faces.reshape(-1, 3)
