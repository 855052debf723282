"""Guarantee: the path error bound epsilon bounds |r̂(s) - r(s)| on the whole domain.

``fit_error_bound(poly, s, samples)`` claims :math:`\\epsilon \\ge \\sup_{[0,N]}\\|\\hat r(s) -
r(s)\\|`, with r the polyline through ``samples``; the tunnel radius rho - epsilon is safe only
if it holds everywhere, not just on the bound's own grid.  Attacked with polylines that have
kinks and spikes narrower than the bound's grid spacing (1/32 of a unit of s), polynomials with
large high-order coefficients (fast wiggles between grid points), short domains (N down to
1e-3), repeated points and constant paths.

Reference (no shared code): the deviation on a grid of 10^5 points plus every vertex of the
polyline, the polynomial evaluated by ``numpy.polynomial.chebyshev.chebval`` from its
coefficients ``poly.coef`` and the polyline by ``numpy.interp``.  The reference is a lower
bound of the supremum, so ``epsilon >= reference`` must hold exactly (no tolerance beyond
rounding).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from conftest import seeded
from hypothesis import example, given, settings
from hypothesis import strategies as st
from numpy.polynomial import chebyshev as C

from tunnelqp.field import random_star_world
from tunnelqp.path import PathPolynomial, fit_error_bound, reference_path


def dense_deviation(poly: PathPolynomial, s: np.ndarray, pts: np.ndarray, N: float,
                    n: int = 100_001) -> tuple[float, float]:
    """max |r̂ - r| on n equispaced points and the polyline's vertices in [0, N]; and where."""
    g = np.union1d(np.linspace(0.0, N, n), s[(s >= 0) & (s <= N)])
    x = 2.0 * g / poly.N - 1.0
    rh = np.column_stack([C.chebval(x, poly.coef[:, 0]), C.chebval(x, poly.coef[:, 1])])
    r = np.column_stack([np.interp(g, s, pts[:, 0]), np.interp(g, s, pts[:, 1])])
    d = np.hypot(*(rh - r).T)
    i = int(np.argmax(d))
    return float(d[i]), float(g[i])


def polyline(rng, N: float, n: int, speed: float, kinks: int, spikes: int, spike_w: float,
             spike_h: float, repeats: int) -> tuple[np.ndarray, np.ndarray]:
    """A random polyline on [0, N]: a random walk with kinks, narrow spikes and repeated
    points."""
    s = np.linspace(0.0, N, n)
    ang = rng.uniform(-math.pi, math.pi) + np.cumsum(
        np.where(rng.random(n) < kinks / max(n, 1), rng.uniform(-3, 3, n), 0.0))
    step = speed * np.diff(s, prepend=0.0)
    pts = np.cumsum(np.column_stack([step * np.cos(ang), step * np.sin(ang)]), axis=0)
    pts += rng.uniform(-5, 5, 2)
    for _ in range(spikes):  # a tent of width spike_w (< the bound's grid spacing) and height
        c = rng.uniform(0.1 * N, 0.9 * N)
        w = min(spike_w, 0.05 * N)
        extra = np.array([c - w, c, c + w])
        base = np.column_stack([np.interp(extra, s, pts[:, 0]), np.interp(extra, s, pts[:, 1])])
        base[1] += spike_h * np.array([math.cos(c * 7.0), math.sin(c * 7.0)])
        keep = (s < c - w) | (s > c + w)
        s = np.r_[s[keep], extra]
        pts = np.vstack([pts[keep], base])
        o = np.argsort(s, kind="stable")
        s, pts = s[o], pts[o]
    for _ in range(repeats):  # repeated points (a standstill of the path)
        j = int(rng.integers(1, len(s) - 1)) if len(s) > 2 else 0
        pts[j] = pts[j - 1] if j > 0 else pts[j]
    return s, pts


@settings(max_examples=120)
@given(seed=st.integers(0, 2**32 - 1), N=st.sampled_from([1e-3, 0.05, 0.3, 1.0, 3.0, 5.0]),
       n=st.integers(2, 60), degree=st.integers(1, 14), kinks=st.integers(0, 6),
       spikes=st.integers(0, 3), spike_w=st.floats(1e-5, 0.01), spike_h=st.floats(0.0, 0.5),
       repeats=st.integers(0, 3), margin=st.sampled_from([None, 1e-3, 0.05]))
@example(seed=1, N=5.0, n=41, degree=10, kinks=0, spikes=1, spike_w=1e-3, spike_h=0.02,
         repeats=0, margin=None)
def test_error_bound_holds_on_a_dense_grid(seed, N, n, degree, kinks, spikes, spike_w, spike_h,
                                           repeats, margin):
    """epsilon >= max |r̂ - r| on 1e5 points and every vertex, for fitted polynomials."""
    rng = np.random.default_rng(seed)
    s, pts = polyline(rng, N, n, rng.uniform(0.0, 0.4), kinks, spikes, spike_w, spike_h,
                      repeats)
    m = max(degree, 2 * degree + 1)
    sf = np.linspace(0.0, N, m)
    pf = np.column_stack([np.interp(sf, s, pts[:, 0]), np.interp(sf, s, pts[:, 1])])
    poly = PathPolynomial.fit(sf, pf, degree, pts[0], N=N)
    eps = fit_error_bound(poly, s, pts, margin=margin)
    ref, where = dense_deviation(poly, s, pts, N)
    assert eps >= ref * (1 - 1e-12), (
        f"seed={seed}: epsilon={eps:.6g} < deviation {ref:.6g} at s={where:.6g} (N={N})")


@settings(max_examples=80)
@given(seed=st.integers(0, 2**32 - 1), N=st.sampled_from([0.01, 0.5, 2.0, 5.0]),
       degree=st.integers(1, 20), scale=st.floats(1e-3, 2.0), decay=st.floats(0.0, 1.0),
       constant=st.booleans())
def test_error_bound_holds_for_wiggly_polynomials(seed, N, degree, scale, decay, constant):
    """Any polynomial r̂ (random factored coefficients, high orders not decaying: wiggles
    between the bound's grid points) against a constant or straight polyline."""
    rng = np.random.default_rng(seed)
    r0 = rng.uniform(-3, 3, 2)
    a = rng.normal(size=(degree, 2)) * scale * (np.arange(1, degree + 1)[:, None] ** -decay)
    poly = PathPolynomial.from_factored(r0, a, N)
    end = r0 if constant else r0 + rng.uniform(-1, 1, 2)
    s = np.array([0.0, N])
    pts = np.vstack([r0, end])
    eps = fit_error_bound(poly, s, pts)
    ref, where = dense_deviation(poly, s, pts, N)
    assert eps >= ref * (1 - 1e-12), (
        f"seed={seed}: epsilon={eps:.6g} < deviation {ref:.6g} at s={where:.6g}")


def test_spike_between_grid_points_is_bounded():
    """The case from issue 17: a polyline spike of 0.02 m narrower than the error grid, whose
    peak lies between two grid points; the bound must cover it."""
    N = 5.0
    s = np.r_[np.linspace(0.0, N, 11), 2.0 + 0.5 / 32 + np.array([-1e-3, 0.0, 1e-3])]
    o = np.argsort(s)
    s = s[o]
    pts = np.column_stack([0.1 * s, np.zeros_like(s)])
    pts[np.searchsorted(s, 2.0 + 0.5 / 32), 1] = 0.02
    poly = PathPolynomial.fit(np.linspace(0, N, 51), np.column_stack(
        [0.1 * np.linspace(0, N, 51), np.zeros(51)]), 10, pts[0], N=N)
    eps = fit_error_bound(poly, s, pts)
    ref, _ = dense_deviation(poly, s, pts, N)
    assert ref >= 0.0199 and eps >= ref, (eps, ref)


@settings(max_examples=25)
@given(seed=st.integers(0, 2**32 - 1), N=st.sampled_from([1.0, 3.0, 5.0]),
       degree=st.sampled_from([4, 6, 10]))
def test_reference_path_epsilon_and_tunnel_radius(seed, N, degree):
    """End to end on random star worlds: the returned epsilon bounds |r̂ - r| on
    [0, poly.N] and e_max = rho - epsilon."""
    rng = seeded(seed)
    world = random_star_world(rng.gen, int(rng.integers(1, 8)))
    r0 = rng.uniform(-1, 11, 2)
    rg = rng.uniform(-1, 11, 2)
    inside = any(o.polygon.covers(shapely.Point(q)) for o in world.obstacles for q in (r0, rg))
    if inside:
        return
    rp = reference_path(world, r0, rg, dp_max=0.3, N=N, degree=degree, budget=1.0)
    ref, where = dense_deviation(rp.poly, rp.s, rp.samples, rp.poly.N)
    assert rp.epsilon >= ref * (1 - 1e-12), (
        f"{rng}: epsilon={rp.epsilon:.6g} < deviation {ref:.6g} at s={where:.6g}")
    assert abs(rp.e_max - (rp.rho - rp.epsilon)) <= 1e-12, rng
