"""Obstacles: motion models at known times, conservative polygons and dilation, exact
signed distances, dictionary round trip, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from conftest import radial_polygon_xy
from scipy.integrate import quad

from tunnelqp.errors import InvalidObstacleError
from tunnelqp.geometry import conservative_buffer, outer_radius_factor
from tunnelqp.obstacles import (
    Circle,
    ConstantVelocity,
    Ellipse,
    Interval,
    Polygon,
    Sinusoidal,
    Static,
    Waypoints,
    motion_from_dict,
    obstacle_from_dict,
)


def random_star_polygon(rng: np.random.Generator, n: int | None = None,
                        center=(0.0, 0.0)) -> np.ndarray:
    """Simple (often non-convex) polygon: random radii at sorted random angles."""
    return radial_polygon_xy(rng, n or int(rng.integers(3, 12)), 0.3, 2.0, center)


def random_obstacle(rng: np.random.Generator, i: int):
    motions = [Static(), ConstantVelocity((rng.normal(), rng.normal())),
               Interval([(float(rng.uniform(0.5, 3)), tuple(rng.normal(size=2) * 3))]),
               Waypoints(rng.normal(size=(3, 2)) * 2, speed=float(rng.uniform(0.2, 2))),
               Sinusoidal(tuple(rng.normal(size=2)), float(rng.uniform(1, 5)),
                          rotation_rate=float(rng.normal()))]
    m = motions[i % len(motions)]
    kind = i % 3
    c = rng.normal(size=2) * 3
    if kind == 0:
        return Circle(c, float(rng.uniform(0.1, 2)), m, name=f"c{i}")
    if kind == 1:
        return Ellipse(c, rng.uniform(0.1, 2, size=2), float(rng.uniform(-3, 3)), m,
                       name=f"e{i}")
    while True:
        v = random_star_polygon(rng, center=c)
        if shapely.Polygon(v).is_valid and shapely.Polygon(v).area > 1e-3:
            return Polygon(v, m, name=f"p{i}")


def ellipse_boundary(center, axes, angle, n=2000, offset=0.0):
    """Exact ellipse boundary points, optionally pushed out by ``offset`` along the normal."""
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    a, b = axes
    pts = np.column_stack([a * np.cos(th), b * np.sin(th)])
    nrm = np.column_stack([np.cos(th) / a, np.sin(th) / b])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    pts = pts + offset * nrm
    c, s = math.cos(angle), math.sin(angle)
    return pts @ np.array([[c, -s], [s, c]]).T + np.asarray(center)


def covered(poly: shapely.Polygon, pts: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    return shapely.distance(poly, shapely.points(pts)) <= tol


# --------------------------------------------------------------------------- motion models
def test_corridor_circle_positions():
    c = Circle((-2, 4), 1.1, motion=Interval([(6.5, (10, 4))]))
    for t, expected in [(0.0, (-2, 4)), (3.25, (4, 4)), (6.5, (10, 4)), (20.0, (10, 4)),
                        (-1.0, (-2, 4))]:
        pos, theta = c.pose(t)
        np.testing.assert_allclose(pos, expected, atol=1e-12)
        assert theta == 0.0
    poly = c.at(3.25)
    np.testing.assert_allclose(poly.centroid.coords[0], (4, 4), atol=1e-9)
    assert c.distance((4, 4), 3.25) == pytest.approx(-1.1)
    # speed is stated explicitly by the interval: 12 m in 6.5 s
    v = (c.pose(1.0)[0] - c.pose(0.0)[0]) / 1.0
    assert np.linalg.norm(v) == pytest.approx(12 / 6.5)


def test_interval_piecewise_linear_and_time_zero():
    m = Interval([(1.0, (1, 0)), (3.0, (1, 2))]).bind(np.array([0.0, 0.0]))
    np.testing.assert_allclose(m.displacement(0.5), (0.5, 0))
    np.testing.assert_allclose(m.displacement(2.0), (1, 1))
    np.testing.assert_allclose(m.displacement(99), (1, 2))
    jump = Interval([(0.0, (5, 5))]).bind(np.array([1.0, 1.0]))
    np.testing.assert_allclose(jump.displacement(0.0), (4, 4))
    with pytest.raises(InvalidObstacleError, match="strictly increasing"):
        Interval([(2.0, (0, 0)), (1.0, (1, 1))])
    with pytest.raises(InvalidObstacleError, match=">= 0"):
        Interval([(-1.0, (0, 0))])


def test_constant_velocity_and_waypoints():
    rng = np.random.default_rng(1)
    for trial in range(20):
        v = rng.normal(size=2)
        t = float(rng.uniform(0, 10))
        np.testing.assert_allclose(ConstantVelocity(v).displacement(t), v * t,
                                   err_msg=f"seed=1 trial={trial}")
    w = Circle((0, 0), 0.5, motion=Waypoints([(3, 0), (3, 4)], speed=2.0))
    np.testing.assert_allclose(w.pose(1.0)[0], (2, 0))
    np.testing.assert_allclose(w.pose(2.5)[0], (3, 2))
    np.testing.assert_allclose(w.pose(3.5)[0], (3, 4))  # 7 m of path at 2 m/s, then rest
    np.testing.assert_allclose(w.pose(100)[0], (3, 4))


def test_sinusoidal_displacement_integrates_velocity():
    rng = np.random.default_rng(2)
    for trial in range(10):
        A = rng.normal(size=2)
        T = float(rng.uniform(0.5, 10))
        m = Sinusoidal(tuple(A), T)
        t = float(rng.uniform(0, 20))
        for k in range(2):
            integral, _ = quad(lambda s, k=k, A=A, T=T: A[k] * math.cos(2 * math.pi * s / T), 0, t,
                               limit=200)
            assert m.displacement(t)[k] == pytest.approx(integral, abs=1e-9), (
                f"seed=2 trial={trial}")


def test_rotation_about_reference_point():
    sq = Polygon([[0, 0], [2, 0], [2, 1], [0, 1]], motion=Static(rotation_rate=math.pi / 2))
    np.testing.assert_allclose(sq.reference, (1, 0.5))
    p = sq.at(1.0)  # quarter turn about (1, 0.5)
    assert p.area == pytest.approx(2.0)
    np.testing.assert_allclose(p.centroid.coords[0], (1, 0.5), atol=1e-12)
    np.testing.assert_allclose(p.bounds, (0.5, -0.5, 1.5, 1.5), atol=1e-12)
    # distance follows the rotated body
    assert sq.distance((1.0, 1.4), 1.0) == pytest.approx(-0.1)
    assert sq.distance((1.0, 1.4), 0.0) == pytest.approx(0.4)
    mv = Circle((0, 0), 1, motion=ConstantVelocity((1, 0), rotation_rate=0.3))
    assert mv.motion.rotation(2.0) == pytest.approx(0.6)


# --------------------------------------------------------------------------- containment
def test_circle_and_ellipse_polygons_contain_true_shape():
    rng = np.random.default_rng(3)
    for trial in range(30):
        c = rng.normal(size=2) * 5
        R = float(rng.uniform(0.05, 3))
        circ = Circle(c, R)
        th = np.linspace(0, 2 * np.pi, 3001)
        pts = c + R * np.column_stack([np.cos(th), np.sin(th)])
        assert covered(circ.at(0), pts).all(), f"seed=3 trial={trial}"
        # and it is tight: every vertex within the circumscribed factor
        vtx = np.asarray(circ.at(0).exterior.coords)
        assert np.max(np.linalg.norm(vtx - c, axis=1)) <= R / math.cos(math.pi / 64) + 1e-12, (
            f"seed=3 trial={trial}")
        axes = rng.uniform(0.05, 3, 2)
        ang = float(rng.uniform(-4, 4))
        ell = Ellipse(c, axes, ang)
        assert covered(ell.at(0), ellipse_boundary(c, axes, ang)).all(), f"seed=3 trial={trial}"


@pytest.mark.parametrize("seed", range(4))
def test_dilation_contains_exact_minkowski_sum(seed):
    rng = np.random.default_rng(seed)
    for trial in range(12):
        r = float(rng.uniform(0.01, 1.0))
        # ellipses, including very eccentric ones (the authors under-pad these)
        axes = np.array([rng.uniform(0.02, 0.3), rng.uniform(1.0, 3.0)])
        ang = float(rng.uniform(-3, 3))
        c = rng.normal(size=2)
        ell = Ellipse(c, axes, ang)
        de = ell.dilate(r)
        assert covered(de.at(0), ellipse_boundary(c, axes, ang, offset=r)).all(), (
            f"seed={seed} trial={trial}")
        assert not covered(de.at(0), ellipse_boundary(c, axes, ang, offset=r * 1.2 + 0.02)).any(), (
            f"seed={seed} trial={trial}")
        # circles: exact radius + r
        circ = Circle(c, float(rng.uniform(0.1, 2)))
        dc = circ.dilate(r)
        assert dc.radius == pytest.approx(circ.radius + r), f"seed={seed} trial={trial}"
        th = np.linspace(0, 2 * np.pi, 2001)
        ring = c + (circ.radius + r) * np.column_stack([np.cos(th), np.sin(th)])
        assert covered(dc.at(0), ring).all(), f"seed={seed} trial={trial}"
        # polygons (convex or not): exact offset boundary = edge offsets + vertex arcs
        v = random_star_polygon(rng)
        if not shapely.Polygon(v).is_valid:
            continue
        poly = Polygon(v)
        dp = poly.dilate(r)
        V = poly.vertices
        E = np.roll(V, -1, axis=0) - V
        normals = np.column_stack([E[:, 1], -E[:, 0]]) / np.linalg.norm(E, axis=1)[:, None]
        lam = np.linspace(0, 1, 50)[:, None, None]
        edge_pts = (V[None] + lam * E[None] + r * normals[None]).reshape(-1, 2)
        phi = np.linspace(0, 2 * np.pi, 90)
        arc_pts = (V[:, None, :] + r * np.stack([np.cos(phi), np.sin(phi)], -1)[None]).reshape(
            -1, 2)
        pts = np.vstack([edge_pts, arc_pts])
        on_sum = np.abs(shapely.distance(poly.body(), shapely.points(pts)) - r) < 1e-9
        assert covered(dp.at(0), pts).all(), f"seed={seed} trial={trial}"
        assert on_sum.sum() > 50, f"seed={seed} trial={trial}"
        # not grossly larger: within the buffer factor of the exact sum
        far = shapely.distance(poly.body(), shapely.points(np.asarray(dp.at(0).exterior.coords)))
        assert far.max() <= r * outer_radius_factor() + 1e-9, f"seed={seed} trial={trial}"


def test_buffer_conservative_at_every_corner_angle():
    """GEOS rounds the chord count of a round join, so one chord can span 1.5 angle quanta;
    the dilation must contain the exact offset for every exterior corner angle."""
    phi = np.linspace(0, 2 * np.pi, 1500)
    circle = np.column_stack([np.cos(phi), np.sin(phi)])
    quantum = np.pi / 16  # default 8 segments per quarter circle
    critical = quantum * (np.arange(1, 16) + 0.5) - 1e-6  # one chord spans ~1.5 quanta
    for turn in np.concatenate([np.linspace(0.01, np.pi - 0.01, 60), critical]):
        a = np.pi - turn
        wedge = shapely.Polygon([(0, 0), (5, 0), (5 * np.cos(a), 5 * np.sin(a))])
        assert covered(conservative_buffer(wedge, 1.0), circle).all(), turn
        assert covered(Polygon(wedge).dilate(1.0).at(0), circle).all(), turn


def test_dilation_keeps_motion_and_contains_moving_obstacle():
    rng = np.random.default_rng(5)
    for i in range(10):
        o = random_obstacle(rng, i)
        d = o.dilate(0.3)
        assert d.name == o.name, f"seed=5 i={i}"
        for t in rng.uniform(0, 8, 4):
            assert shapely.covers(d.at(t), o.at(t)), f"seed=5 i={i}"
            # the point 0.3 outside a boundary point of the true shape lies in the dilated one
            pos, _ = o.pose(t)
            assert d.distance(pos, t) < o.distance(pos, t), f"seed=5 i={i}"


# --------------------------------------------------------------------------- distances
def test_signed_distances_exact():
    rng = np.random.default_rng(6)
    c = Circle((1, 2), 0.7)
    for q in rng.normal(size=(50, 2)) * 3:
        assert c.distance(q) == pytest.approx(np.linalg.norm(q - (1, 2)) - 0.7, abs=1e-14)
    v = random_star_polygon(rng, 9)
    while not shapely.Polygon(v).is_valid:
        v = random_star_polygon(rng, 9)
    p = Polygon(v)
    body = shapely.Polygon(v)
    for q in rng.normal(size=(50, 2)) * 2:
        d = p.distance(q)
        pt = shapely.Point(q)
        expected = -body.exterior.distance(pt) if body.contains(pt) else body.distance(pt)
        assert d == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_ellipse_distance_matches_dense_boundary(seed):
    rng = np.random.default_rng(10 + seed)
    axes = rng.uniform(0.1, 3, 2)
    ang = float(rng.uniform(-3, 3))
    c = rng.normal(size=2)
    ell = Ellipse(c, axes, ang)
    ring = shapely.LinearRing(ellipse_boundary(c, axes, ang, n=100_000))
    q = c + rng.normal(size=(300, 2)) * axes.max()
    q = np.vstack([q, c, c + np.array([1e-9, 0.0])])  # centre and near-centre (medial axis)
    d = ell.signed_distances(q)
    ref = shapely.distance(ring, shapely.points(q))
    inside = (np.asarray(shapely.contains_xy(shapely.Polygon(ring), q[:, 0], q[:, 1])))
    np.testing.assert_allclose(np.abs(d), ref, atol=1e-6)
    assert np.all((d < 0) == inside)
    assert ell.distance(q[0]) == pytest.approx(d[0], abs=1e-15)


@pytest.mark.parametrize("axes", [(2.0, 0.5), (0.3, 3.0), (5.0, 0.1), (1.0, 0.999)])
def test_ellipse_depth_inside_matches_dense_boundary(axes):
    """Points *inside* (uniform in the ellipse, on its axes and at the centre): the reported
    depth is the distance to a 200 000-point boundary polyline, for flat and round ellipses and
    both axis orders (the kernel swaps them)."""
    rng = np.random.default_rng(20)
    axes = np.asarray(axes)
    c, ang = np.array([0.4, -1.2]), 0.7
    ell = Ellipse(c, axes, ang)
    ring = shapely.LinearRing(ellipse_boundary(c, axes, ang, n=200_000))
    u = rng.uniform(-1, 1, size=(2000, 2))
    u = u[(u ** 2).sum(axis=1) < 0.999][:400]
    u[:20, 1] = 0.0  # on the first axis (the medial-axis segment of a flat ellipse)
    u[20:40, 0] = 0.0  # on the second axis
    u[40] = 0.0  # centre
    R = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
    q = (u * axes) @ R.T + c
    d = ell.signed_distances(q)
    ref = shapely.distance(ring, shapely.points(q))
    assert np.all(d < 0)
    np.testing.assert_allclose(-d, ref, atol=1e-5 * axes.max())
    seg = [ell.segment_distance(q[i], q[i + 1]) for i in range(0, 40, 2)]
    assert np.all(np.asarray(seg) <= np.minimum(d[0:40:2], d[1:40:2]) + 1e-12)


def test_segment_distance_is_minimum_along_segment():
    rng = np.random.default_rng(7)
    for i in range(30):
        o = random_obstacle(rng, i)
        t = float(rng.uniform(0, 3))
        a, b = rng.normal(size=(2, 2)) * 4
        lam = np.linspace(0, 1, 4001)
        pts = a + lam[:, None] * (b - a)
        samples = np.array([o.distance(p, t) for p in pts[::20]])
        sd = o.segment_distance(a, b, t)
        spacing = np.linalg.norm(b - a) * 20 / 4000
        assert sd <= samples.min() + 1e-9, f"seed=7 i={i}"
        if sd >= 0 or o.kind != "polygon":
            # exact for convex shapes and for segments clear of a polygon
            assert sd >= samples.min() - spacing / 2 - 1e-9, f"seed=7 i={i}"
        if sd > 0:
            assert o.distance(a, t) >= sd - 1e-12 and o.distance(b, t) >= sd - 1e-12, (
                f"seed=7 i={i}")


def test_segment_through_thin_wall_is_negative():
    wall = Polygon([[0, -5], [0.05, -5], [0.05, 5], [0, 5]])
    assert wall.distance((-1, 0)) > 0 and wall.distance((1, 0)) > 0
    assert wall.segment_distance((-1, 0), (1, 0)) < 0


# --------------------------------------------------------------------------- round trip
def test_dict_round_trip():
    rng = np.random.default_rng(8)
    for i in range(30):
        o = random_obstacle(rng, i)
        back = obstacle_from_dict(o.to_dict())
        assert back == o, f"seed=8 i={i}"
        for t in (0.0, 1.3, 7.0):
            assert shapely.equals_exact(back.at(t), o.at(t), tolerance=1e-12), f"seed=8 i={i}"
        d = o.dilate(0.2)
        assert obstacle_from_dict(d.to_dict()) == d, f"seed=8 i={i}"
    assert motion_from_dict({"velocity": [1, 2], "rotation_rate": 0.5}) == ConstantVelocity(
        (1, 2), rotation_rate=0.5)


def test_shapely_polygon_input_and_orientation():
    cw = shapely.Polygon([(0, 0), (0, 1), (1, 1), (1, 0)])
    p = Polygon(cw, name="box")
    assert shapely.Polygon(p.vertices).exterior.is_ccw
    assert p.at(0).area == pytest.approx(1.0)
    closed = Polygon([[0, 0], [1, 0], [1, 1], [0, 0]])
    assert len(closed.vertices) == 3


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Polygon([[0, 0], [1, 1]], name="wall"), "wall.*at least 3"),
        (lambda: Polygon([[0, 0], [1, 0], [1, 0], [0, 0]], name="wall"), "wall.*at least 3"),
        (lambda: Polygon([[0, 0], [1, 1], [1, 0], [0, 1]], name="bow"), "bow.*self-intersect"),
        (lambda: Polygon([[0, 0], [1, 1], [2, 2]], name="flat"), "flat.*zero area"),
        (lambda: Polygon([[0, 0], [1, np.nan], [1, 1]], name="nanpoly"), "nanpoly.*finite"),
        (lambda: Polygon(shapely.Point(0, 0).buffer(1).difference(shapely.Point(0, 0).buffer(.5)),
                         name="ring"), "ring.*holes"),
        (lambda: Polygon("abc", name="text"), "text"),
        (lambda: Circle((0, 0), 0.0, name="dot"), "dot.*radius.*> 0"),
        (lambda: Circle((0, 0), -1, name="neg"), "neg.*radius"),
        (lambda: Circle((0, math.inf), 1, name="far"), "far.*finite"),
        (lambda: Circle((0, 0, 0), 1, name="c3"), "c3.*center"),
        (lambda: Ellipse((0, 0), (1, 0), name="flat_e"), "flat_e.*axes"),
        (lambda: Ellipse((0, 0), (1, -2), name="neg_e"), "neg_e.*axes"),
        (lambda: Ellipse((0, 0), (1, 2), angle=math.nan, name="e"), "e.*angle"),
        (lambda: Circle((0, 0), 1, motion={"teleport": [1, 2]}, name="tp"),
         "tp.*unknown motion"),
        (lambda: Circle((0, 0), 1, motion="fast", name="str_motion"),
         "str_motion.*unknown motion"),
        (lambda: Circle((0, 0), 1, motion={"velocity": [1, "x"]}, name="cv"), "cv.*velocity"),
        (lambda: Circle((0, 0), 1, motion={"velocity": [1, 1], "interval": [[1, [0, 0]]]},
                        name="two"), "two.*several"),
        (lambda: Waypoints([(0, 0)], speed=0), "speed"),
        (lambda: Sinusoidal((1, 1), period=-1), "period"),
        (lambda: obstacle_from_dict({"circle": {"center": [0, 0]}, "name": "half"}),
         "half.*missing.*radius"),
        (lambda: obstacle_from_dict({"circle": {"center": [0, 0], "radius": 1}, "colour": 1,
                                     "name": "k"}), "k.*unknown key"),
        (lambda: obstacle_from_dict({"square": [[0, 0]]}), "exactly one"),
    ],
)
def test_bad_input_raises_named_error(make, match):
    with pytest.raises(InvalidObstacleError, match=match):
        make()


def test_invalid_obstacle_error_is_value_error():
    with pytest.raises(ValueError):
        Circle((0, 0), -1)
