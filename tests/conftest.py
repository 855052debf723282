"""Shared test configuration: the hypothesis profiles and the seeded generators.

Hypothesis profiles (``--hypothesis-profile NAME`` or ``HYPOTHESIS_PROFILE=NAME``):

* ``ci`` (default): ``derandomize=True``, so every run draws the same examples (CI is
  reproducible; a failure prints the shrunk example and the ``@reproduce_failure`` blob);
  no deadline (numba compiles on first use, and the machine is shared).
* ``dev``: random examples (new ones each run), the database on, for local bug hunting.

Random generators: tests draw from ``numpy.random.default_rng(seed)`` with the seed in every
assertion message; :func:`seeded` is that generator plus the text to put in the message, the
``rng`` fixture one per test, seeded from the test's node id (stable across runs and
machines).  The shape generators used by several test files live here (one copy each).
"""

from __future__ import annotations

import math
import os
import zlib

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import HealthCheck, settings

from tunnelqp.geometry import conservative_buffer

settings.register_profile(
    "ci", derandomize=True, deadline=None, database=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


# ------------------------------------------------------------------------ seeded generators
class Seeded:
    """A numpy generator that remembers its seed: ``f"{g}"`` is ``"seed=<seed>"``."""

    def __init__(self, seed: int) -> None:
        self.seed = int(seed)
        self.gen = np.random.default_rng(self.seed)

    def __getattr__(self, name):
        return getattr(self.gen, name)

    def __str__(self) -> str:
        return f"seed={self.seed}"


def seeded(seed: int) -> Seeded:
    """``numpy.random.default_rng(seed)`` that prints as ``seed=<seed>`` in messages."""
    return Seeded(seed)


@pytest.fixture
def rng(request: pytest.FixtureRequest) -> Seeded:
    """A generator seeded from the test's node id (stable), printing ``seed=...``."""
    return seeded(zlib.crc32(request.node.nodeid.encode()))


# --------------------------------------------------------------------------- shape helpers
def radial_polygon_xy(rng: np.random.Generator, n: int, r_lo: float, r_hi: float,
                      centre=(0.0, 0.0), separation: float = 1e-3) -> np.ndarray:
    """Vertices of a simple polygon strictly starshaped w.r.t. ``centre`` (often non-convex):
    ``n`` sorted random angles, pushed apart by up to ``separation`` (no two equal), and random
    radii in ``[r_lo, r_hi)``."""
    ang = np.sort(rng.uniform(0.0, 2.0 * math.pi, n)) + np.linspace(0.0, separation, n)
    rad = rng.uniform(r_lo, r_hi, n)
    return np.column_stack([np.cos(ang) * rad, np.sin(ang) * rad]) + np.asarray(centre)


def radial_polygon(rng: np.random.Generator, n: int, r_lo: float, r_hi: float,
                   centre=(0.0, 0.0), separation: float = 1e-3) -> shapely.Polygon:
    """:func:`radial_polygon_xy` as a shapely polygon."""
    return shapely.Polygon(radial_polygon_xy(rng, n, r_lo, r_hi, centre, separation))


def ellipse(center, axes, angle=0.0, n=48) -> shapely.Polygon:
    """Polygon circumscribing an ellipse (affine image of a circumscribed regular n-gon)."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    f = 1.0 / math.cos(math.pi / n)
    u = np.column_stack([axes[0] * f * np.cos(t), axes[1] * f * np.sin(t)])
    c, s = math.cos(angle), math.sin(angle)
    return shapely.Polygon(u @ np.array([[c, s], [-s, c]]) + np.asarray(center))


def circle(center, radius) -> shapely.Polygon:
    return conservative_buffer(shapely.Point(center), radius)


def random_obstacle(rng: np.random.Generator, lo=0.0, hi=10.0) -> shapely.Polygon:
    """A circle, an ellipse, a rotated U or L shape or a random radial polygon about a random
    centre in [lo, hi]^2 (the star-world tests' obstacle)."""
    kind = rng.integers(4)
    c = rng.uniform(lo, hi, 2)
    if kind == 0:
        return circle(c, rng.uniform(0.2, 1.2))
    if kind == 1:
        return ellipse(c, rng.uniform(0.2, 1.5, 2), rng.uniform(0, np.pi))
    if kind == 2:  # concave U / L shapes, rotated
        w, h, th = rng.uniform(0.8, 2.5), rng.uniform(0.8, 2.5), rng.uniform(0.15, 0.4)
        if rng.random() < 0.5:
            pts = [(0, 0), (w, 0), (w, h), (w - th, h), (w - th, th), (th, th), (th, h), (0, h)]
        else:
            pts = [(0, 0), (w, 0), (w, th), (th, th), (th, h), (0, h)]
        g = shapely.Polygon(pts)
        g = shapely.affinity.rotate(g, rng.uniform(0, 360), origin=(0, 0))
        return shapely.affinity.translate(g, *c)
    # random radial polygon (concave in general)
    g = radial_polygon(rng, int(rng.integers(5, 12)), 0.3, 1.3, centre=c, separation=0.0)
    return g if g.is_valid and g.area > 0.05 else circle(c, 0.5)


def point_segment_distance(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distance of the points ``q`` (m, 2) to the segments ``[a_j, b_j]`` (n, 2):
    (m, n).  The tests' own copy (the library has one too; a reference must not share it)."""
    q = np.asarray(q, dtype=float)[:, None, :]
    a = np.asarray(a, dtype=float)[None]
    e = np.asarray(b, dtype=float)[None] - a
    ee = np.sum(e * e, axis=2)
    t = np.where(ee > 0, np.sum((q - a) * e, axis=2) / np.where(ee > 0, ee, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    d = q - (a + t[..., None] * e)
    return np.sqrt(np.sum(d * d, axis=2))


# ------------------------------------------------------------- independent star-shapedness
def ray_starshaped(polygon: shapely.Polygon, xr, n_random: int = 64, seed: int = 0, *,
                   radial_edges: bool = False) -> str:
    r"""Independent check that ``polygon`` is strictly starshaped w.r.t. ``xr``, by shapely
    ray/boundary intersections alone (no tunnelqp code): ``""`` when it is, else the reason.

    Strictly starshaped: ``xr`` is an interior point and every ray from ``xr`` meets the
    boundary exactly once, in one point (a ray along an edge meets it in a segment: not
    strict).  Rays are cast towards every vertex, towards both sides of every vertex (angle
    offsets of 1e-7 of a turn, where a fold of the boundary would show three crossings), towards
    every edge midpoint, and in ``n_random`` random directions.

    ``radial_edges=True`` also accepts a ray that meets the boundary in one connected piece
    (a segment: an edge collinear with ``xr`` in floating point), i.e. starshaped with the
    interior condition but strict only up to such edges (the library's angular predicate
    ``radial_ring_ok`` accepts them: see docs/design/testing.md).
    """
    if not isinstance(polygon, shapely.Polygon) or polygon.is_empty:
        return f"not a polygon: {polygon.geom_type}"
    if len(polygon.interiors):
        return "has holes"
    c = np.asarray(xr, dtype=float)
    ring = polygon.exterior
    if not polygon.contains(shapely.Point(c)) or shapely.distance(ring, shapely.Point(c)) == 0:
        return f"xr={c.tolist()} is not an interior point"
    v = shapely.get_coordinates(ring)[:-1]
    mid = 0.5 * (v + np.roll(v, -1, axis=0))
    ang = np.arctan2(np.r_[v[:, 1], mid[:, 1]] - c[1], np.r_[v[:, 0], mid[:, 0]] - c[0])
    dv = 2e-7 * math.pi
    rnd = np.random.default_rng(seed).uniform(-math.pi, math.pi, n_random)
    ang = np.concatenate([ang, ang[:len(v)] - dv, ang[:len(v)] + dv, rnd])
    R = 4.0 * (float(np.max(np.hypot(v[:, 0] - c[0], v[:, 1] - c[1]))) + 1.0)
    ends = c + R * np.column_stack([np.cos(ang), np.sin(ang)])
    rays = shapely.linestrings(np.stack([np.broadcast_to(c, ends.shape), ends], axis=1))
    hits = shapely.intersection(rays, ring)
    for a, h in zip(ang, hits, strict=True):
        if h.geom_type == "Point":
            continue
        if h.geom_type == "MultiPoint":  # noding may split one crossing point: merge them
            q = shapely.get_coordinates(h)
            if np.all(np.hypot(*(q - q[0]).T) <= 1e-9 * (1.0 + R)):
                continue
        if radial_edges and h.geom_type in ("LineString", "MultiLineString"):
            if shapely.line_merge(h).geom_type == "LineString":
                continue
        return f"the ray at angle {a:.9f} meets the boundary in {h.wkt[:120]}"
    return ""


def library_function(name: str):
    """The tunnelqp function ``name``, from whichever (imported) tunnelqp module defines it.

    For the few tests that must drive a private defensive branch directly: looking it up by
    name keeps them independent of the module layout."""
    import importlib
    import pkgutil
    import sys

    import tunnelqp

    for info in pkgutil.walk_packages(tunnelqp.__path__, "tunnelqp."):
        if info.name not in sys.modules and not info.name.endswith("__main__"):
            try:
                importlib.import_module(info.name)
            except ImportError:
                continue
    found = {getattr(m, name) for k, m in list(sys.modules.items())
             if (k == "tunnelqp" or k.startswith("tunnelqp.")) and hasattr(m, name)}
    found = {f for f in found if getattr(f, "__module__", "").startswith("tunnelqp")}
    if len(found) != 1:
        raise LookupError(f"{name}: defined {len(found)} times in tunnelqp")
    return found.pop()


def sample_in_polygon(rng: np.random.Generator, polygon, n: int) -> np.ndarray:
    """``n`` points uniformly distributed in ``polygon`` (rejection sampling in its bounding
    box; shapely 2 has no point sampler)."""
    x0, y0, x1, y1 = polygon.bounds
    out = np.empty((0, 2))
    shapely.prepare(polygon)
    for _ in range(1000):
        q = rng.uniform((x0, y0), (x1, y1), (4 * n + 16, 2))
        out = np.vstack([out, q[shapely.contains_xy(polygon, q[:, 0], q[:, 1])]])
        if len(out) >= n:
            return out[:n]
    raise ValueError(f"could not sample {n} points in {polygon.wkt[:80]}")


@pytest.fixture
def fake_clock():
    """The budget clock that never advances (:mod:`tunnelqp.clock`): no stage budget runs out
    on a loaded machine, so the test sees every stage run to completion."""
    from tunnelqp.clock import budget_clock

    with budget_clock("frozen"):
        yield
