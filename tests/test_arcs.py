"""The one arc kernel (catr_fab/fabrication/arcs.py) against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from catr_fab.fabrication import arcs


def test_a_bulge_of_one_is_a_counter_clockwise_semicircle():
    a = arcs.arc(np.array([0.0, 0.0]), np.array([2.0, 0.0]), 1.0)
    assert a.sweep == pytest.approx(math.pi, abs=1e-15)
    assert a.radius == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(a.centre, [1.0, 0.0], atol=1e-15)
    assert abs(a.start) == pytest.approx(math.pi, abs=1e-15)   # A is left of the centre (±π)


def test_a_negative_bulge_turns_clockwise_about_the_mirrored_centre():
    # quarter circle of radius 1 about the origin, from (1, 0) to (0, -1): clockwise, φ = -π/2
    b = math.tan(-math.pi / 8)
    a = arcs.arc(np.array([1.0, 0.0]), np.array([0.0, -1.0]), b)
    assert a.sweep == pytest.approx(-math.pi / 2, rel=1e-15)
    assert a.radius == pytest.approx(1.0, rel=1e-15)
    np.testing.assert_allclose(a.centre, [0.0, 0.0], atol=1e-15)
    assert a.start == pytest.approx(0.0, abs=1e-15)


def test_path_lengths_are_chords_and_arc_lengths():
    P = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 0.0]])
    Q = np.array([[2.0, 0.0], [0.0, 0.0], [1.0, 3.0]])
    B = np.array([1.0, math.tan(math.pi / 12), 0.0])         # semicircle, a 60° arc, a line
    c60 = 2.0
    R60 = c60 / (2 * math.sin(math.pi / 6))                   # = 2
    np.testing.assert_allclose(arcs.path_lengths(P, Q, B), [math.pi, R60 * math.pi / 3, 3.0], rtol=1e-15)


def test_sagitta_and_its_largest_angle_are_inverse():
    for R, s in ((0.85, 1e-3), (0.3, 1e-6), (2.0, 0.5)):
        th = arcs.sagitta_step(R, s)
        assert arcs.sagitta(R, th) == pytest.approx(s, rel=1e-9)
    assert arcs.sagitta(1.0, math.pi) == pytest.approx(1.0, rel=1e-15)    # a diameter's chord
    assert arcs.sagitta_step(1.0, 5.0) == math.pi / 2                    # capped
    assert arcs.sweep(np.array([0.0, 1.0]))[1] == pytest.approx(math.pi)
