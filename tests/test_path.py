"""Tests of tunnelqp.path: PathPolynomial, reference_path (integration, buffering, error bound)."""

from __future__ import annotations

import numpy as np
import pytest

from tunnelqp.errors import InvalidParameterError
from tunnelqp.path import PathPolynomial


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
    for _ in range(50):
        a = poly.a + rng.normal(scale=1e-3, size=(6, 2))
        other = PathPolynomial.from_factored(pts[0], a, 4)
        assert np.sum((other(s) - pts) ** 2) >= base - 1e-14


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
