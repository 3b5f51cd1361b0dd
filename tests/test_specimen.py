"""The inspection's specimen (a tube cut short to 7 of its own slit cells) measures what the whole tube would.

Every cell of a tube is the same cell translated by whole pitches, so the through-slit section
of the middle slit is the same polygon and the volume's relative error is the same per cell.
"""

import numpy as np

from catr_fab.mesh.inspection import inspect_tube
from catr_fab.pipeline.stages import SPECIMEN_SLITS, specimen


def test_specimen_keeps_the_tube_cells(paper_robot):
    seg = paper_robot.segments[1]
    short = specimen(seg, "inner")
    t, s = seg.inner, short.inner
    assert s.slits.N == SPECIMEN_SLITS and short.length == SPECIMEN_SLITS * t.slits.pitch
    assert (s.slits.pitch, s.slits.beta, s.od, s.id, s.base_length, s.tip_length) == (
        t.slits.pitch, t.slits.beta, t.od, t.id, t.base_length, t.tip_length)
    assert short.outer == seg.outer


def test_specimen_inspection_matches_the_whole_tube(paper_robot):
    seg = paper_robot.segments[1]
    chord = 4e-5   # coarser than the default, to keep the whole tube fast; both use the same
    whole = inspect_tube(seg, "inner", chord, slits="middle", against="smooth")
    part = inspect_tube(specimen(seg, "inner"), "inner", chord, slits="middle", against="smooth")
    assert whole["genus"] == 1 + seg.inner.slits.N and part["genus"] == 1 + SPECIMEN_SLITS
    # the same section polygon: equal to round-off
    for q in ("area", "neutral_offset", "I_lateral", "I_bend"):
        np.testing.assert_allclose(part["relative_error"]["sections"]["spine"][q],
                                   whole["relative_error"]["sections"]["spine"][q], rtol=1e-6, atol=1e-12)
    # the volume error mixes the lands' (plain annulus, ≈ -Δφ²/6) and the cells' in proportions that
    # depend on N: the specimen's differs from the whole tube's by ~10 %, both far inside the bar
    from catr_fab.tolerances import MESH_CHECK_REL

    v_part, v_whole = part["relative_error"]["volume"], whole["relative_error"]["volume"]
    assert abs(v_part - v_whole) <= 0.2 * abs(v_whole)
    assert max(abs(v_part), abs(v_whole)) < MESH_CHECK_REL
