"""The lock directions follow from the geometry, not from the paper's labels (docs/model.md §3.4).

Which slits open on a push is derived here from two independent facts: where FK sends the tip
when pushed (toward +x or −x), and on which side of each tube the spine sits, measured on the
tube's mesh (the through-slit section's centroid).  A fibre on the slit side lengthens when it
lies farther from the centre of curvature than the tube's neutral layer: those slits open, and
their dovetail flanks engage after ``d_s / cos θ_s`` per slit (tenon lock); slits that close
stop after ``d_s``.  :func:`catr_fab.physics.slit.segment_locks` must name the same tube and
mechanism and give the same angle, for designs where either tube is the one that stops first.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from catr_fab.mesh.build import tube_mesh
from catr_fab.mesh.inspection import through_slit_section
from catr_fab.physics.kinetostatics import offsets, tip_position
from catr_fab.physics.slit import segment_locks


def _spine_centroid_x(seg, which) -> float:
    """x of the spine's centroid, measured on the tube's mesh through slit 0 (mm)."""
    m = tube_mesh(seg, which, chord=1e-3, validate=False)
    band = (m.pattern_start + m.region_v[0], m.pattern_start + m.region_v[1])
    moments, _ = through_slit_section(m.vertices, m.faces, band)
    return float(moments["centroid"][0])


@pytest.fixture(scope="module")
def spine_x(paper_robot_module):
    seg = paper_robot_module.segments[0]
    return {which: _spine_centroid_x(seg, which) for which in ("outer", "inner")}


@pytest.fixture(scope="module")
def paper_robot_module():
    from catr_fab import load_design

    return load_design()


def _bend_side(seg, D_p: float) -> float:
    """+1 when FK puts the tip at x > 0 (centre of curvature on +x), −1 when at x < 0."""
    d_o, d_i = offsets(seg)
    return math.copysign(1.0, float(tip_position(D_p, 0.0, d_o, d_i, seg.length)[0]))


def _opens(seg, which, side: float, spine_x: float) -> bool:
    """Whether ``which``'s slits lengthen when the segment bends toward ``side`` (geometry only).

    Bending toward ``side·x`` about a centre at ``side·r``: a fibre at ``x`` stretches by
    ``side (x_c - x) / (r - side x_c)`` relative to the neutral layer at ``x_c``; the slits sit at
    the side opposite the spine, ``x = -sign(x_c) R_o``.
    """
    x_slits = -math.copysign(seg.tube(which).R_o, spine_x)
    return side * (spine_x - x_slits) > 0


def _variants(seg):
    """The paper segment, and two where one tube's slits are much wider (the other stops first)."""
    def widen(which, k):
        t = seg.tube(which)
        return dataclasses.replace(seg, **{which: dataclasses.replace(t, slits=dataclasses.replace(t.slits, d_s=k * t.slits.d_s))})
    return [seg, widen("inner", 3.0), widen("outer", 3.0)]


@pytest.mark.parametrize("variant", [0, 1, 2])
def test_lock_tube_mechanism_and_angle_follow_the_geometry(paper_robot_module, spine_x, variant):
    seg = _variants(paper_robot_module.segments[0])[variant]
    assert spine_x["outer"] > 0 > spine_x["inner"]   # outer spine at +x, inner at −x, as built
    d_o, d_i = offsets(seg)
    locks = segment_locks(seg)
    for direction, D_p in (("push", 1.0), ("pull", -1.0)):
        side = _bend_side(seg, D_p)
        travel = {}
        for which in ("outer", "inner"):
            s = seg.tube(which).slits
            opens = _opens(seg, which, side, spine_x[which])
            travel[which] = (s.N * s.d_s / math.cos(s.theta_s) if opens else s.N * s.d_s,
                             "tenon-lock" if opens else "slit-closure")
        first = min(travel, key=lambda w: travel[w][0])
        lock = getattr(locks, direction)
        assert (lock.tube, lock.mechanism) == (first, travel[first][1])
        np.testing.assert_allclose(lock.theta, travel[first][0] / (d_o + d_i), rtol=1e-12)
        assert math.copysign(1.0, lock.Dp) == math.copysign(1.0, D_p)


def test_the_paper_design_locks_the_outer_tenons_when_pushed(paper_robot_module, spine_x):
    """The consequence on the paper design: the cos θ_s lock is reached pushing (the erratum)."""
    seg = paper_robot_module.segments[0]
    assert _opens(seg, "outer", _bend_side(seg, +1.0), spine_x["outer"])
    assert not _opens(seg, "inner", _bend_side(seg, +1.0), spine_x["inner"])
    assert segment_locks(seg).push.mechanism == "tenon-lock"
