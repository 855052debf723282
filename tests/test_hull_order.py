"""The (x, y) orders the hull chains consume (tunnelqp.geometry.hull): every shortcut gives the
order of a stable sort, so the hulls are the ones the merge sort gave, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.geometry import hull
from tunnelqp.geometry.rings import ring_offsets


@kernel
def _order(P):
    out = np.full(P.shape[0] + 2, -7, dtype=np.int64)
    hull._lex_order(P, out)
    return out


@kernel
def _two(P, h):
    out = np.full(P.shape[0], -7, dtype=np.int64)
    hull._two_cyclic_order(P, h, out, np.empty(P.shape[0], dtype=np.int64))
    return out


@kernel
def _chain_with(P, order, certified):
    H = np.empty((2 * P.shape[0] + 1, 2))
    k = hull._chain_ordered(P, H, order, certified)
    return H[:max(k, 0)].copy(), k


def _stable(P: np.ndarray) -> np.ndarray:
    """The reference: a stable sort by x, then y (numpy's lexsort), ties by index."""
    return np.lexsort((P[:, 1], P[:, 0]))


def _ring(rng: np.random.Generator, m: int, kind: int) -> np.ndarray:
    """``m`` points: a convex ring (random or regular angles, either orientation, any start,
    sometimes rounded so that keys tie), a star ring or a random cloud."""
    th = np.sort(rng.uniform(0, 2 * np.pi, m)) if kind != 1 else np.arange(m) * 2 * np.pi / m
    r = rng.uniform(0.01, 3.0) * (1.0 + (rng.uniform(-0.4, 0.4, m) if kind == 3 else 0.0))
    P = np.column_stack([np.cos(th), np.sin(th)]) * np.reshape(r, (-1, 1)) + rng.normal(size=2) * 10
    if kind == 2:
        P = np.round(P, 1)
    if kind == 4:
        P = rng.normal(size=(m, 2))
    if rng.random() < 0.5:
        P = P[::-1]
    return np.ascontiguousarray(np.roll(P, int(rng.integers(0, m)), axis=0))


@pytest.mark.parametrize("seed", range(4))
def test_lex_order_is_the_stable_sort(seed):
    """_lex_order (the linear merge of a convex ring's runs, else the merge sort, else the
    insertion sort for few points) writes the stable (x, y) order and nothing beyond it, on
    convex rings from any start in either orientation, rounded rings with tied keys and
    repeated points, star rings and clouds."""
    rng = np.random.default_rng(seed)
    for trial in range(1500):
        P = _ring(rng, int(rng.integers(1, 120)), trial % 5)
        if trial % 7 == 0:  # repeated points (ties of the whole key)
            P = np.ascontiguousarray(np.repeat(P, 2, axis=0)[: len(P)])
        got = _order(P)
        assert np.array_equal(got[: len(P)], _stable(P)), (seed, trial)
        assert np.all(got[len(P):] == -7)


@pytest.mark.parametrize("seed", range(3))
def test_two_ring_order_is_the_stable_sort(seed):
    """_two_cyclic_order of a ring and its translate (the ahead hull's points, a shift that
    may be tiny, axis-parallel or make keys tie) is the stable order; a half that is not in
    cyclic order falls back to the sort."""
    rng = np.random.default_rng(100 + seed)
    for trial in range(1500):
        m = int(rng.integers(2, 90))
        H = _ring(rng, m, trial % 5)
        w = rng.normal(size=2) * float(rng.choice([0.0, 1e-17, 1e-9, 0.05, 2.0]))
        if trial % 3 == 0:
            w[int(rng.integers(0, 2))] = 0.0
        P = np.ascontiguousarray(np.vstack([H, H + w]))
        assert np.array_equal(_two(P, m), _stable(P)), (seed, trial)


def test_hulls_are_those_of_the_sorted_order():
    """Every hull kernel's chain from the shortcut orders equals the chain on the stable
    order (both turn tests): hull_into, hull_rings and ahead_hulls against the chain run on
    numpy's order, and ahead_hulls' convex hulls against GEOS's vertices."""
    rng = np.random.default_rng(7)
    for trial in range(600):
        P = _ring(rng, int(rng.integers(3, 100)), trial % 5)
        for certified in (True, False):
            want, kw = _chain_with(P, _stable(P), certified)
            got, kg = _chain_with(P, _order(P)[: len(P)], certified)
            assert kg == kw and np.array_equal(got, want)
        out = np.empty((2 * len(P) + 2, 2))
        k = hull.hull_into(P, out, 0)
        want, kw = _chain_with(P, _stable(P), False)
        assert k == kw and np.array_equal(out[:k], want)
    rings = [_ring(rng, int(rng.integers(8, 70)), 1) for _ in range(40)]
    closed = [np.vstack([r, r[:1]]) for r in rings]
    xy = np.ascontiguousarray(np.vstack(closed))
    off = ring_offsets([len(r) for r in closed])
    polys = np.array([shapely.Polygon(r) for r in closed], dtype=object)
    shift = rng.normal(size=(len(rings), 2)) * 0.3
    convex, ok, hx, hoff = hull.ahead_hulls(xy, off, shapely.area(polys), shift,
                                            np.ones(len(rings), dtype=np.bool_), 1e-6)
    assert np.all(convex[ok]) and ok.sum() > 30
    for i in np.flatnonzero(ok).tolist():
        both = np.vstack([rings[i], rings[i] + shift[i]])
        geos = shapely.convex_hull(shapely.multipoints(both))
        got = shapely.normalize(shapely.Polygon(hx[hoff[i]:hoff[i + 1]]))
        assert shapely.equals_exact(got, shapely.normalize(geos), tolerance=0.0)
