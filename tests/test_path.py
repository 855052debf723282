"""Tests of tunnelqp.path: PathPolynomial, reference_path (integration, buffering, error bound)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import shapely

from tunnelqp.errors import InvalidParameterError
from tunnelqp.path import (
    E_MAX_FRACTION,
    HAIRPIN_ANGLE,
    HAIRPIN_MIN_SEGMENT,
    HAIRPIN_WINDOW,
    MAX_HAIRPIN_CUTS,
    PathPolynomial,
    ReferencePath,
    fit_error_bound,
    integrate_path,
    reference_path,
)
from tunnelqp.testing import random_star_world
from tunnelqp.world.types import StarObstacle, StarWorld


def _segments_outside(samples, world):
    lines = shapely.linestrings(np.stack([samples[:-1], samples[1:]], axis=1))
    return not np.any(shapely.intersects(lines, shapely.union_all(world.polygons)))


def _fine_deviation(path, per_unit=4000):
    # epsilon bounds the fit on the polynomial's own domain (shorter for a shortened path)
    assert 0 < path.poly.N <= path.N
    assert path.poly.N == path.N or path.status in ("shortened", "converged")
    if path.status == "converged" and path.poly.N < path.N:  # fitted up to where rg is reached
        assert np.hypot(*(path.samples[-1] - path(path.poly.N))) <= 1e-9
    grid = np.linspace(0.0, path.poly.N, int(per_unit * path.poly.N) + 1)
    return float(np.max(np.linalg.norm(path.poly(grid) - path(grid), axis=1)))


# ----------------------------------------------------------------------------- PathPolynomial
@pytest.mark.parametrize("seed", range(20))
def test_fit_interpolates_r0_exactly_and_reproduces_polynomials(seed):
    rng = np.random.default_rng(seed)
    N = float(rng.uniform(1.0, 10.0))
    deg = int(rng.integers(2, 12))
    # A random polynomial of degree deg through r0 is reproduced exactly by the fit.
    r0 = rng.normal(size=2)
    c = rng.normal(size=(deg + 1, 2))
    c[0] = 0.0
    s = np.linspace(0.0, N, 5 * int(np.ceil(N)) + 1 + deg)
    t = s / N
    pts = r0 + np.polynomial.polynomial.polyval(t, c).T
    poly = PathPolynomial.fit(s, pts, deg, r0, N=N)
    assert np.array_equal(poly(0.0), r0)
    assert np.max(np.abs(poly(s) - pts)) < 1e-9
    # derivative and second derivative match the analytic ones
    dc = np.polynomial.polynomial.polyder(c, axis=0) / N
    ddc = np.polynomial.polynomial.polyder(dc, axis=0) / N
    assert np.allclose(poly.derivative(s), np.polynomial.polynomial.polyval(t, dc).T, atol=1e-7)
    assert np.allclose(
        poly.second_derivative(s), np.polynomial.polynomial.polyval(t, ddc).T, atol=1e-5
    )
    assert poly.degree == deg and poly.N == N and poly.coef.shape == (deg + 1, 2)


@pytest.mark.parametrize("seed", range(20))
def test_fit_constraint_on_noisy_data_and_shapes(seed):
    rng = np.random.default_rng(100 + seed)
    N = 5.0
    s = np.sort(rng.uniform(0, N, 40))
    pts = rng.normal(size=(40, 2))
    r0 = rng.normal(size=2) * 10
    poly = PathPolynomial.fit(s, pts, 10, r0, N=N, weights=rng.uniform(0.1, 1, 40))
    assert np.max(np.abs(poly(0.0) - r0)) <= 1e-12
    assert poly(1.3).shape == (2,)
    assert poly(np.array([0.5, 1.0, 2.0])).shape == (3, 2)
    assert poly.derivative(1.3).shape == (2,)
    assert poly.derivative(s).shape == (40, 2)
    d1, d2 = poly.derivative_bounds()
    grid = np.linspace(0, N, 4001)
    assert np.max(np.linalg.norm(poly.derivative(grid), axis=1)) <= d1 * (1 + 1e-12)
    assert np.max(np.linalg.norm(poly.second_derivative(grid), axis=1)) <= d2 * (1 + 1e-12)


def test_fit_is_least_squares_optimal():
    rng = np.random.default_rng(7)
    s = np.linspace(0, 4, 30)
    pts = np.c_[np.cos(s), np.sin(2 * s)] + rng.normal(scale=0.01, size=(30, 2))
    poly = PathPolynomial.fit(s, pts, 6, pts[0], N=4.0)
    base = np.sum((poly(s) - pts) ** 2)
    for trial in range(50):
        a = poly.a + rng.normal(scale=1e-3, size=(6, 2))
        other = PathPolynomial.from_factored(pts[0], a, 4)
        assert np.sum((other(s) - pts) ** 2) >= base - 1e-14, f"seed=7 trial={trial}"


def test_fit_rejects_bad_input():
    s = np.linspace(0, 5, 26)
    pts = np.zeros((26, 2))
    with pytest.raises(InvalidParameterError, match="shape"):
        PathPolynomial.fit(s, pts[:-1], 4, [0, 0], N=5)
    with pytest.raises(InvalidParameterError, match="degree"):
        PathPolynomial.fit(s, pts, 0, [0, 0], N=5)
    with pytest.raises(InvalidParameterError, match="cannot determine"):
        PathPolynomial.fit(s[:3], pts[:3], 8, [0, 0], N=5)
    with pytest.raises(InvalidParameterError, match="finite"):
        PathPolynomial.fit(s, pts + np.nan, 4, [0, 0], N=5)
    with pytest.raises(InvalidParameterError, match=r"\[0, N\]"):
        PathPolynomial.fit(s, pts, 4, [0, 0], N=2)


# ----------------------------------------------------------------------------- reference_path
def _check_path(rp: ReferencePath, world, r0, N):
    assert np.array_equal(rp.samples[0], r0)
    assert rp.s[0] == 0.0 and rp.s[-1] == N and np.all(np.diff(rp.s) > 0)
    assert np.max(np.abs(rp.poly(0.0) - r0)) <= 1e-9
    assert _segments_outside(rp.samples, world)
    assert rp.status in ("complete", "converged", "truncated", "shortened")
    assert rp.e_max == pytest.approx(rp.rho - rp.epsilon)
    assert rp.e_max >= E_MAX_FRACTION * rp.rho
    assert _fine_deviation(rp) <= rp.epsilon


@pytest.mark.slow
def test_paths_on_hundreds_of_random_star_worlds_are_clear_and_certified():
    statuses = set()
    for seed in range(250):
        rng = np.random.default_rng(seed)
        w = random_star_world(rng, int(rng.integers(1, 12)))
        N = float(rng.integers(3, 12))
        dp = float(rng.uniform(0.1, 0.5))
        rp = reference_path(w, w.r0, w.rg, dp_max=dp, N=N, budget=1.0)
        _check_path(rp, w, w.r0, N)
        # the polyline moves at most dp_max per unit of s (unit field)
        speed = np.linalg.norm(np.diff(rp.samples, axis=0), axis=1) / np.diff(rp.s)
        assert np.all(speed <= dp * (1 + 1e-9))
        statuses.add(rp.status)
    assert {"complete", "converged"} <= statuses


def test_long_horizon_converges_to_rg():
    for seed in range(120):
        rng = np.random.default_rng(10_000 + seed)
        w = random_star_world(rng, int(rng.integers(1, 10)))
        s, P, status = integrate_path(w, w.r0, w.rg, dp_max=0.3, N=500.0, budget=10.0)
        assert status == "converged", seed
        assert np.array_equal(P[-1], w.rg)
        assert s[-1] == 500.0
        assert _segments_outside(P, w)


def test_path_hugging_a_wall_between_start_and_goal():
    # a long wall straight between r0 and rg: the path must go round it without touching
    wall = shapely.Polygon([(-0.1, -3), (0.1, -3), (0.1, 3), (-0.1, 3)])
    w = StarWorld(obstacles=(StarObstacle(wall, np.array([0.0, 0.5]), (0,)),), rho=0.3,
                  r0=np.array([-0.2, 0.0]), rg=np.array([2.0, 0.0]))
    _, P, status = integrate_path(w, w.r0, w.rg, dp_max=0.3, N=200.0, budget=10.0)
    assert status == "converged" and _segments_outside(P, w)
    rp = reference_path(w, w.r0, w.rg, dp_max=0.3, N=6)
    _check_path(rp, w, w.r0, 6.0)


def test_sharp_turn_reports_its_true_error():
    # Polyline with a 90 degree corner: a degree-10 fit oscillates between its samples.
    dp, N = 0.5, 10.0
    s = np.array([0.0, N / 2, N])
    pts = np.array([[0.0, 0.0], [dp * N / 2, 0.0], [dp * N / 2, dp * N / 2]])
    sf = np.linspace(0.0, N, 11)  # the prototype's ~11 samples
    fit_pts = np.c_[np.interp(sf, s, pts[:, 0]), np.interp(sf, s, pts[:, 1])]
    poly = PathPolynomial.fit(sf, fit_pts, 10, pts[0], N=N)
    eps = fit_error_bound(poly, s, pts)
    grid = np.linspace(0, N, 200_001)
    ref = np.c_[np.interp(grid, s, pts[:, 0]), np.interp(grid, s, pts[:, 1])]
    true = np.max(np.linalg.norm(poly(grid) - ref, axis=1))
    # the prototype's measure: at the fit samples only, first half only
    proto = np.max(np.linalg.norm(poly(sf[:6]) - fit_pts[:6], axis=1))
    assert eps >= true > 0.05
    assert proto < 1e-9 < true  # interpolating fit: the prototype would report ~0


def test_poor_fit_is_refit_or_shortened_never_returned():
    # a long horizon with many turns cannot be fitted by degree 6: the path is shortened
    # (a path that reaches rg is fitted only up to there, which may be enough)
    shortened = 0
    for seed in range(15):
        rng = np.random.default_rng(400 + seed)
        w = random_star_world(rng, 8)
        rp = reference_path(w, w.r0, w.rg, dp_max=0.5, N=60.0, degree=6, budget=1.0)
        _check_path(rp, w, w.r0, 60.0)
        assert rp.status in ("shortened", "converged")
        assert (rp.fit_status == "shortened") == (rp.status == "shortened")
        shortened += rp.status == "shortened"
    assert shortened >= 5


def test_spent_budget_skips_the_refits_and_shortens_to_a_certified_path():
    # the scenes of the test above (degree 6 cannot fit them), with the budget spent at once:
    # no further degrees are tried, the shortening ends at once with the exact constant path
    shortened = 0
    for seed in range(6):
        rng = np.random.default_rng(400 + seed)
        w = random_star_world(rng, 8)
        rp = reference_path(w, w.r0, w.rg, dp_max=0.5, N=60.0, degree=6, budget=1e-9)
        _check_path(rp, w, w.r0, 60.0)
        assert rp.status in ("truncated", "shortened", "converged")
        if rp.status == "shortened":
            assert np.all(rp.samples == w.r0) and rp.epsilon < 1e-12
            shortened += 1
    assert shortened >= 2


def test_budget_truncates_and_pads():
    w = random_star_world(np.random.default_rng(5), 6)
    rp = reference_path(w, w.r0, w.rg, dp_max=0.3, N=5, ds=0.001, budget=1e-9)
    assert rp.status == "truncated"
    end = rp.s[-2]
    assert end < 5.0
    assert np.array_equal(rp.samples[-1], rp.samples[-2])  # padded with the last point
    _check_path(rp, w, w.r0, 5.0)


def test_start_inside_an_obstacle_gives_a_constant_path():
    w = random_star_world(np.random.default_rng(8), 4)
    r0 = w.reference_points[0]
    rp = reference_path(w, r0, w.rg, dp_max=0.3, N=5)
    assert rp.status == "truncated"
    assert np.all(rp.samples == r0) and rp.epsilon < 1e-12


def _advance(rp, ds):
    """Robot position and new r0 a little way along the previous path."""
    return rp(ds)


@pytest.mark.parametrize("seed", range(30))
def test_buffering_reuses_a_valid_previous_path(seed):
    rng = np.random.default_rng(700 + seed)
    w = random_star_world(rng, 6)
    # the buffering alone (the hairpin cut, a later step, may replace reused vertices by a
    # chord: test_hairpins_are_cut_by_clear_chords)
    prev = reference_path(w, w.r0, w.rg, dp_max=0.3, N=5, cut_hairpins=False)
    p = _advance(prev, 1.0) + rng.normal(scale=0.02, size=2)
    if shapely.distance(shapely.union_all(w.polygons), shapely.Point(p)) < 0.05:
        p = _advance(prev, 1.0)
    nxt = reference_path(w, p, w.rg, dp_max=0.3, N=5, previous=prev, p=p, cut_hairpins=False)
    assert nxt.reused
    _check_path(nxt, w, p, 5.0)
    # the reused part lies on the previous polyline
    later = nxt.samples[2: len(nxt.samples) // 2]
    d = shapely.distance(shapely.points(later),
                         shapely.linestrings(prev.samples))
    assert np.all(d <= 1e-9)


def _turn_backs(samples: np.ndarray, window: float) -> int:
    """How many pairs of segments (each at least HAIRPIN_MIN_SEGMENT * window long) within
    ``window`` of arc length turn by more than HAIRPIN_ANGLE (a plain double loop,
    independent of the vectorised test in tunnelqp.path)."""
    pts = [samples[0]]
    for q in samples[1:]:
        if np.hypot(*(q - pts[-1])) > 1e-12:
            pts.append(q)
    d = np.diff(np.array(pts), axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    long = length >= HAIRPIN_MIN_SEGMENT * window
    count = 0
    for a in range(len(d)):
        between = 0.0
        for b in range(a + 1, len(d)):
            if between > window:
                break
            turn = math.acos(np.clip(d[a] @ d[b] / (length[a] * length[b]), -1.0, 1.0))
            count += int(long[a] and long[b] and turn > HAIRPIN_ANGLE)
            between += length[b]
    return count


HAIRPIN_SEEDS = (18, 76, 146)


@pytest.mark.parametrize("seed", [*HAIRPIN_SEEDS, *range(10)])
def test_hairpins_are_cut_by_clear_chords(seed):
    """Where the field path turns back into itself within 2 rho (a pocket of a star
    obstacle), the cut path replaces the pocket by a chord: still clear of the star world and
    certified (the same checks as every path), with fewer turn backs, and parametrised by
    arc length as before."""
    rng = np.random.default_rng(700 + seed)
    w = random_star_world(rng, 6)
    field = reference_path(w, w.r0, w.rg, dp_max=0.3, N=5, budget=1.0, cut_hairpins=False)
    rp = reference_path(w, w.r0, w.rg, dp_max=0.3, N=5, budget=1.0)
    _check_path(rp, w, w.r0, 5.0)
    window = HAIRPIN_WINDOW * rp.rho
    if rp.hairpins == 0:
        # nothing cut: the field path itself (a pocket without a clear chord stays)
        assert np.array_equal(rp.samples, field.samples)
        return
    assert 1 <= rp.hairpins <= MAX_HAIRPIN_CUTS
    # every cut removed a turn back (a chord leaves no new one at its ends)
    assert _turn_backs(rp.samples, window) < _turn_backs(field.samples, window)
    # still parametrised by arc length over dp_max (the chord included)
    speed = np.linalg.norm(np.diff(rp.samples, axis=0), axis=1) / np.diff(rp.s)
    assert np.all(speed <= 0.3 * (1 + 1e-9))


@pytest.mark.parametrize("r0, rg, clear", [((-0.4, 2.9), (0.6, 3.6), True),
                                            ((-0.4, 2.6), (0.5, 3.5), False)])
def test_goal_chord_replaces_a_field_path_that_misses_a_goal_in_sight(r0, rg, clear):
    """Round the end of a wall the field path does not reach a goal 1.2 m away by s = N
    (N dp_max 8 % longer than the chord).  With ``goal_chord`` the path is the chord when it
    is clear of the star world (converged, certified like every path); a chord through the
    wall leaves the field path as it was."""
    wall = shapely.Polygon([(-0.1, -3), (0.1, -3), (0.1, 3), (-0.1, 3)])
    w = StarWorld(obstacles=(StarObstacle(wall, np.array([0.0, 0.5]), (0,)),), rho=0.3,
                  r0=np.array(r0), rg=np.array(rg))
    dp = float(np.hypot(*(w.rg - w.r0))) / 4.6
    field = reference_path(w, w.r0, w.rg, dp_max=dp, N=5, budget=1.0)
    rp = reference_path(w, w.r0, w.rg, dp_max=dp, N=5, budget=1.0, goal_chord=True)
    assert field.status == "complete"
    _check_path(rp, w, w.r0, 5.0)
    if clear:
        assert rp.status == "converged"
        assert np.array_equal(rp.samples[1], w.rg) and np.all(rp.samples[1:] == w.rg)
    else:
        assert np.array_equal(rp.samples, field.samples) and rp.status == field.status


def test_some_random_paths_have_hairpins():
    """The cut is exercised: of the first 200 of these worlds, these three have a path that
    turns back (the others pass through the no-cut branch above)."""
    for seed in HAIRPIN_SEEDS:
        w = random_star_world(np.random.default_rng(700 + seed), 6)
        assert reference_path(w, w.r0, w.rg, dp_max=0.3, N=5, budget=1.0).hairpins > 0


def test_buffering_is_refused_when_the_previous_path_is_blocked_or_far():
    w = random_star_world(np.random.default_rng(9), 5)
    prev = reference_path(w, w.r0, w.rg, dp_max=0.3, N=5)
    mid = prev(2.5)
    blocker = StarObstacle(shapely.Point(mid).buffer(0.05, quad_segs=4), mid, (99,))
    w2 = StarWorld(obstacles=(*w.obstacles, blocker), rho=w.rho, r0=w.r0, rg=w.rg)
    nxt = reference_path(w2, w.r0, w.rg, dp_max=0.3, N=5, previous=prev, p=w.r0)
    assert not nxt.reused
    _check_path(nxt, w2, w.r0, 5.0)
    far = w.r0 + np.array([w.rho * 3, 0.0])
    nxt = reference_path(w, w.r0, w.rg, dp_max=0.3, N=5, previous=prev, p=far)
    assert not nxt.reused


def test_reference_path_rejects_bad_input():
    w = random_star_world(np.random.default_rng(0), 3)
    with pytest.raises(InvalidParameterError, match="dp_max"):
        reference_path(w, w.r0, w.rg, dp_max=0.0, N=5)
    with pytest.raises(InvalidParameterError, match="N="):
        reference_path(w, w.r0, w.rg, dp_max=0.3, N=-1)
    with pytest.raises(InvalidParameterError, match="r0"):
        reference_path(w, [np.nan, 0.0], w.rg, dp_max=0.3, N=5)
    with pytest.raises(InvalidParameterError, match="degree"):
        reference_path(w, w.r0, w.rg, dp_max=0.3, N=5, degree=0)


def test_buffering_refuses_a_path_whose_field_turns_back_at_its_end():
    # the last reused segment overshoots rg: the field at its end points back, so continuing
    # the integration from there would fold the path into a hairpin
    empty = StarWorld(obstacles=(), rho=0.3, r0=np.zeros(2), rg=np.array([0.8, 0.0]))
    prev = SimpleNamespace(samples=np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]))
    nxt = reference_path(empty, np.zeros(2), empty.rg, dp_max=0.3, N=5, previous=prev,
                         p=np.zeros(2))
    assert not nxt.reused
    assert np.all(np.diff(nxt.samples[:, 0]) >= -1e-12)  # monotone towards rg: no hairpin
    assert np.allclose(nxt.samples[-1], empty.rg)
    # the same previous path cut before rg is reused
    prev_ok = SimpleNamespace(samples=np.array([[0.0, 0.0], [0.3, 0.0], [0.6, 0.0]]))
    assert reference_path(empty, np.zeros(2), empty.rg, dp_max=0.3, N=5, previous=prev_ok,
                          p=np.zeros(2)).reused


def test_e_min_is_honoured_and_shortened_paths_fit_their_own_domain():
    shortened = 0
    for seed in range(20):
        rng = np.random.default_rng(900 + seed)
        w = random_star_world(rng, int(rng.integers(2, 9)))
        rho = float(w.rho)
        e_min = float(rng.uniform(0.6, 0.99)) * rho
        rp = reference_path(w, w.r0, w.rg, dp_max=0.5, N=12.0, degree=6, budget=1.0,
                            e_min=e_min)
        _check_path(rp, w, w.r0, 12.0)
        assert rp.e_max >= e_min
        if rp.status == "shortened":
            # cut and fitted on [0, s'], or, the last resort, the constant path r(s) = r0
            assert rp.poly.N < 12.0 or np.all(rp.samples == w.r0)
            shortened += rp.poly.N < 12.0
    assert shortened >= 5  # the demanding e_min forces cuts, which then succeed
    with pytest.raises(InvalidParameterError, match="e_min"):
        reference_path(w, w.r0, w.rg, dp_max=0.5, N=5.0, e_min=2 * w.rho)


def test_tunnel_radius_is_the_one_rule():
    from tunnelqp.path import tunnel_radius

    assert tunnel_radius(0.3, 0.05) == 0.3 - 0.05
    assert tunnel_radius(0.3, 0.05, 0.5) == 0.5 * 0.3
    assert tunnel_radius(0.3, 0.2, 0.9) == 0.3 - 0.2
    w = random_star_world(np.random.default_rng(3), 4)
    rp = reference_path(w, w.r0, w.rg, dp_max=0.3, N=5.0)
    assert rp.e_max == tunnel_radius(rp.rho, rp.epsilon)
