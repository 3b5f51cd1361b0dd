"""A tube with no base and no tip land is valid; its inspection slices the ring below the first slit.

It used to raise "no rigid base or tip land" and fail the build with exit 1.
"""

import dataclasses

from catr_fab.mesh.inspection import inspect_tube


def test_tube_without_lands_is_inspected(paper_robot):
    seg = paper_robot.segments[0]
    bare = dataclasses.replace(seg.outer, base_length=0.0, tip_length=0.0)
    seg = dataclasses.replace(seg, outer=bare)
    result = inspect_tube(seg, "outer", chord=1e-4)
    assert result["watertight"] and result["genus"] == 1 + bare.slits.N
    # the ring below the first slit is a full annulus: its I is the annulus's, to the facets' accuracy
    assert abs(result["relative_error"]["sections"]["annulus"]["I"]) < 1e-3
