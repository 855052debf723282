"""Whether a car faces the way (tunnelqp.facing: the planned turn's hand-back test)."""

from __future__ import annotations

import itertools
import math

import numpy as np

from tunnelqp.facing import ALIGNED, PLAN_ALONG, PLAN_ON_PATH, faces_way, near_error


def _polyline(points: list[tuple[float, float]], step: float = 0.1) -> np.ndarray:
    """The polyline through ``points``, resampled about ``step`` apart (a path's samples)."""
    out = [np.asarray(points[0], dtype=float)]
    for a, b in itertools.pairwise(points):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / step))
        out.extend(a + (b - a) * k / n for k in range(1, n + 1))
    return np.ascontiguousarray(out)


def test_a_car_on_a_straight_path_along_it_faces_the_way():
    """On a straight path, heading along it, wheel anywhere: the near error is the heading,
    the car faces the way below ``ALIGNED``; beyond it, off the path by more than
    ``PLAN_ON_PATH``, or facing backwards, it does not."""
    path = _polyline([(0.0, 0.0), (5.0, 0.0)])
    for th in (0.0, 0.15, -0.15):
        x = np.array([1.0, 0.0, th, 0.5])
        assert math.isclose(near_error(x, path, PLAN_ALONG, PLAN_ON_PATH)[0], abs(th),
                            abs_tol=1e-12)
        assert faces_way(x, path)
    assert not faces_way(np.array([1.0, 0.0, ALIGNED + 0.01, 0.0]), path)
    assert not faces_way(np.array([1.0, PLAN_ON_PATH + 0.01, 0.0, 0.0]), path)
    assert faces_way(np.array([1.0, PLAN_ON_PATH - 0.01, 0.0, 0.0]), path)
    assert not faces_way(np.array([1.0, 0.0, math.pi, 0.0]), path)
    assert not faces_way(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros((1, 2)))


def test_the_near_way_is_the_paths_own_direction_where_the_car_is():
    """The path turns left by a right angle 1 m ahead: a car on it heading along its first
    leg faces the way (the near chord ``PLAN_ALONG`` along ends before the bend), and so does
    one on the second leg heading along it; one at the bend's vertex heading along the first
    leg measures the chord from its segment's start to the vertex ``PLAN_ALONG`` further,
    round the bend (atan(5) off), and does not.  (The
    turn trigger's chord 3 m along is atan(2/1) off at the first state: the disagreement of
    docs/design/liveness.md §44 class C.)"""
    path = _polyline([(0.0, 0.0), (3.0, 0.0), (3.0, 5.0)])
    assert near_error(np.array([2.0, 0.0, 0.0, 0.0]), path, PLAN_ALONG, PLAN_ON_PATH) == (0.0,
                                                                                          0.0)
    assert faces_way(np.array([2.0, 0.0, 0.0, 0.0]), path)
    assert faces_way(np.array([3.0, 1.0, math.pi / 2, 0.0]), path)
    e, off = near_error(np.array([3.0, 0.0, 0.0, 0.0]), path, PLAN_ALONG, PLAN_ON_PATH)
    assert off == 0.0 and math.isclose(e, math.atan2(0.5, 0.1), rel_tol=1e-9)
    assert not faces_way(np.array([3.0, 0.0, 0.0, 0.0]), path)


def test_near_the_paths_end_the_way_is_the_chord_to_its_last_vertex():
    """Less than ``PLAN_ALONG`` of path beyond the nearest segment: the way is the chord from
    the car to the last vertex."""
    path = _polyline([(0.0, 0.0), (1.0, 0.0), (1.0, 0.3)])
    x = np.array([0.9, 0.0, 0.0, 0.0])
    e, _ = near_error(x, path, PLAN_ALONG, PLAN_ON_PATH)
    assert math.isclose(e, math.atan2(0.3, 0.1), rel_tol=1e-9)
