"""Guarantee: the simulator reports every collision, down to micrometre penetrations.

The closed-loop validation ("no collision on thousands of scenes") is only as strong as the
simulator's collision check.  Scripted robots drive to a prescribed clearance ``c`` from an
obstacle (a polygon face, a circle, an ellipse; at the end pose or only in the middle of the
travelled segment) and the result must report a collision exactly when ``c < 0`` beyond
rounding: penetrations of 1e-6 to 1e-4 m are collisions with that depth, clearances of +1e-7 m
are not.  This pins ``COLLISION_TOL`` (1e-9 m): a tolerance of a millimetre would pass every
other test of the suite.

Reference: the geometry is placed by hand (a face at a known distance, a circle's centre), so
the expected clearance is known in closed form, independent of the simulator's distances.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from tunnelqp.obstacles import Circle, Ellipse, Polygon
from tunnelqp.robots import Omnidirectional
from tunnelqp.scenarios import Scenario
from tunnelqp.simulation import simulate

A = 0.25  # robot radius
DT = 0.2


class Script:
    """Applies the given inputs one after the other, then stands still."""

    def __init__(self, inputs) -> None:
        self.inputs = [np.asarray(u, dtype=float) for u in inputs]

    def reset(self) -> None:
        self.k = 0

    def step(self, x, obstacles, goal, t):
        u = self.inputs[self.k] if self.k < len(self.inputs) else np.zeros(2)
        self.k += 1
        return u, {"status": "ok"}


def run(obstacle, x0, inputs, goal=(50.0, 50.0)):
    sc = Scenario(name="graze", description="", obstacles=(obstacle,),
                  robot=Omnidirectional(A, vmax=10.0), x0=np.asarray(x0, dtype=float),
                  goal=np.asarray(goal, dtype=float), dt=DT, duration=DT * (len(inputs) + 1),
                  bounds=np.array([[-5.0, -5.0], [5.0, 5.0]]))
    return simulate(sc, Script(inputs))


CLEARANCES = [-1e-4, -3e-5, -1e-5, -1e-6, 1e-7, 1e-5]


@pytest.mark.parametrize("c", CLEARANCES)
def test_end_pose_penetration_of_a_polygon_face(c):
    """Drive straight at a face of a square to clearance c: a collision iff c < 0, of depth
    -c (the segment and the end pose both reach it)."""
    box = Polygon(shapely.box(1.0, -1.0, 3.0, 1.0))
    x_end = 1.0 - A - c
    res = run(box, (0.0, 0.0), [(x_end / DT, 0.0)])
    depths = [col["depth"] for col in res.collisions]
    if c < 0:
        assert res.collided and res.collisions, f"clearance {c}: no collision reported"
        assert max(depths) == pytest.approx(-c, rel=1e-6, abs=1e-12), (c, res.collisions)
        assert res.min_clearance == pytest.approx(c, rel=1e-6, abs=1e-12), c
    else:
        assert not res.collided, f"clearance {c}: collision reported {res.collisions}"
        assert res.min_clearance == pytest.approx(c, rel=1e-6, abs=1e-12), c


@pytest.mark.parametrize("c", CLEARANCES)
def test_mid_segment_graze_of_a_circle(c):
    """Pass a circle tangentially: both ends of the step are clear, the closest point is in the
    middle of the segment at clearance c.  Only the segment check can see it."""
    R = 0.5
    y = R + A + c  # the segment y = const passes the centre (0, 0) at this distance
    res = run(Circle((0.0, 0.0), R), (-1.0, y), [(2.0 / DT, 0.0)])
    ends = [math.hypot(-1.0, y) - R - A, math.hypot(1.0, y) - R - A]
    assert min(ends) > 0.1  # the poses are far from the obstacle
    if c < 0:
        kinds = {col["kind"] for col in res.collisions}
        assert kinds == {"segment"}, f"clearance {c}: {res.collisions}"
        assert res.collisions[0]["depth"] == pytest.approx(-c, rel=1e-6, abs=1e-12), c
    else:
        assert not res.collided, f"clearance {c}: collision reported {res.collisions}"
        assert res.min_clearance == pytest.approx(c, rel=1e-5, abs=1e-12), c


@pytest.mark.parametrize("c", [-1e-4, -1e-5, -1e-6, 1e-6])
def test_end_pose_penetration_of_an_ellipse(c):
    """Approach an ellipse's vertex along its major axis (the nearest boundary point is the
    vertex: clearance known in closed form)."""
    a, b = 1.0, 0.4
    x_end = -(a + A + c)
    res = run(Ellipse((0.0, 0.0), (a, b), 0.0), (-3.0, 0.0), [((x_end + 3.0) / DT, 0.0)])
    if c < 0:
        assert res.collided, f"clearance {c}: no collision"
        assert max(col["depth"] for col in res.collisions) == pytest.approx(-c, rel=1e-4), c
    else:
        assert not res.collided, f"clearance {c}: {res.collisions}"


def test_exact_contact_is_not_a_collision():
    """Touching (clearance 0 up to rounding) is allowed: the tolerance absorbs rounding only."""
    box = Polygon(shapely.box(1.0, -1.0, 3.0, 1.0))
    res = run(box, (0.0, 0.0), [((1.0 - A) / DT, 0.0)])
    assert not res.collided, res.collisions
    assert abs(res.min_clearance) <= 1e-12
