"""Piecewise Bézier smoothing: within the curvature bound, tangent-continuous, marks in order."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.sim.bezier import _cubic, corner_distance, curvature, smooth
from tests._twins import slow_twin

KAPPA = 0.13


def dense_max_curvature(path) -> float:
    t = np.linspace(0.0, 1.0, 2001)
    best = 0.0
    for ctrl in path.curves:
        _, d1, d2 = _cubic(ctrl, t)
        best = max(best, float(curvature(d1, d2).max()))
    return best


def feasible_polyline(draw_turns, draw_lengths):
    """A polyline whose legs are long enough for the corners at both ends."""
    pts = [np.zeros(2)]
    heading = 0.0
    turns = [0.0] + list(draw_turns) + [0.0]
    for k, (turn, extra) in enumerate(zip(turns[1:], draw_lengths, strict=False)):
        need = corner_distance(abs(turns[k]), KAPPA) + corner_distance(abs(turn), KAPPA)
        heading += turns[k]
        pts.append(pts[-1] + (need + extra) * np.array([math.cos(heading), math.sin(heading)]))
    return [tuple(p) for p in pts]


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.floats(-2.7, 2.7).filter(lambda a: abs(a) > 0.01), min_size=1, max_size=6),
    st.lists(st.floats(1.0, 200.0), min_size=8, max_size=8),
)
def test_smoothed_path_never_exceeds_the_curvature_bound(turns, lengths):
    path = smooth(feasible_polyline(turns, lengths), KAPPA)
    assert path.within_bound
    assert dense_max_curvature(path) <= KAPPA * (1 + 1e-6)
    assert path.max_curvature() <= KAPPA * (1 + 1e-6)
    # G1: consecutive samples never turn by more than the bound allows over their spacing
    steps = np.diff(path.points, axis=0)
    seg = np.hypot(steps[:, 0], steps[:, 1])
    keep = seg > 1e-9
    ang = np.arctan2(steps[keep, 1], steps[keep, 0])
    dturn = np.abs((np.diff(ang) + np.pi) % (2 * np.pi) - np.pi)
    assert (dturn <= KAPPA * (seg[keep][1:] + seg[keep][:-1]) + 1e-6).all()
    # marks are in order along the path, first and last at the ends
    assert list(path.marks) == sorted(path.marks)
    assert path.marks[0] == 0 and path.marks[-1] == len(path.points) - 1


test_smoothed_path_never_exceeds_the_curvature_bound_many = slow_twin(
    test_smoothed_path_never_exceeds_the_curvature_bound, max_examples=60
)


def test_corner_curvature_is_continuous_and_zero_where_the_curve_leaves_the_lines():
    path = smooth([(0, 0), (100, 0), (100, 100)], KAPPA)
    first, second = path.curves
    t = np.array([0.0, 1.0])
    _, d1a, d2a = _cubic(first, t)
    _, d1b, d2b = _cubic(second, t)
    ka, kb = curvature(d1a, d2a), curvature(d1b, d2b)
    assert ka[0] < 1e-9 and kb[1] < 1e-9
    assert abs(ka[1] - kb[0]) < 1e-6
    assert np.allclose(first[3], second[0])


def test_legs_too_short_for_their_corners_are_reported():
    # a U-turn 10 m wide needs more room than the bound allows
    path = smooth([(0, 0), (100, 0), (100, 10), (0, 10)], KAPPA)
    assert not path.within_bound


def test_straight_joints_and_repeated_points_are_kept():
    path = smooth([(0, 0), (0, 0), (50, 0), (100, 0)], KAPPA)
    assert path.within_bound and path.curves == ()
    assert path.marks[0] == path.marks[1] == 0
    assert math.isclose(path.length(), 100.0)
