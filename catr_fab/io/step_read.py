"""Reading a STEP file back with OCP (docs/step.md, "Read back by other programs").

The writer (:mod:`catr_fab.io.step`) writes text and never reads; this is the one reader the
checks and the tests use beside gmsh.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["read_step"]


def read_step(path: str | Path):
    """Read a STEP file with OCP's ``STEPControl_Reader``; returns one ``TopoDS_Shape`` (mm).

    Raises ``ValueError`` when the reader rejects the file or transfers nothing.
    """
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader

    reader = STEPControl_Reader()
    if reader.ReadFile(str(path)) != IFSelect_RetDone:
        raise ValueError(f"STEP file {str(path)!r}: OCP's reader rejected it")
    if reader.TransferRoots() == 0:
        raise ValueError(f"STEP file {str(path)!r}: no shape transferred")
    return reader.OneShape()
