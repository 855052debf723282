"""Property tests of the kernel-centre search (tunnelqp.centre) against shapely/GEOS.

Inputs are built the way ``tunnelqp.starworld._starify_cluster`` builds them: CCW member rings
(``ring_arrays``), their angular extents seen from r0 and rg (``angle_extents``), a large
search box, the strip about l(r0, rg) and optionally a preferred half-plane and the kernel of a
single non-convex member.  The reference sets are built in shapely: the admissible kernel
``admissible_kernel(members, X, box)`` (exact up to the box) intersected with the half-plane,
minus the strip, intersected with the kernel polygon and with a member, per mask bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from tunnelqp.geometry.ringops import angle_extents
from tunnelqp.geometry.rings import ring_arrays
from tunnelqp.world.centre import (
    HALF_PLANE,
    KERNEL,
    MEMBERS,
    STRIP,
    ClearanceData,
    piece_areas,
    select_centre,
    selection_sets,
)
from tunnelqp.world.oracle import admissible_kernel
from tunnelqp.world.starhull import kernel_triangle, polygon_kernel, star_hull

BOX = np.array([-40.0, -40.0, 50.0, 40.0])
W_STRIP = 0.03  # 0.1 epsilon for epsilon = 0.3
EPS = 0.3


# ---------------------------------------------------------------------------------------------
# random scenes
# ---------------------------------------------------------------------------------------------


def radial_polygon(rng: np.random.Generator, centre, rmax: float, convex: bool) -> shapely.Polygon:
    """A random simple polygon within ``rmax`` of ``centre``: the convex hull of random points
    in the disc (convex) or a star-shaped radial polygon with random radii (non-convex)."""
    n = int(rng.integers(6, 16))
    if convex:
        t = rng.uniform(0.0, 2.0 * math.pi, 3 * n)
        r = rmax * np.sqrt(rng.uniform(0.2, 1.0, 3 * n))
        pts = np.column_stack([r * np.cos(t), r * np.sin(t)]) + centre
        return shapely.convex_hull(shapely.multipoints(pts))
    t = np.sort(rng.uniform(0.0, 2.0 * math.pi, n))
    t += np.arange(n) * 1e-3  # no two angles equal
    r = rmax * rng.uniform(0.3, 1.0, n)
    return shapely.Polygon(np.column_stack([r * np.cos(t), r * np.sin(t)]) + centre)


class Scene:
    """A cluster of members near the segment r0-rg with its flat arrays and shapely sets."""

    def __init__(self, seed: int, n_members: int | None = None, convex: bool | None = None,
                 side: int = 0, kernel: bool = False):
        rng = np.random.default_rng(seed)
        self.r0 = np.array([0.0, 0.0])
        self.rg = np.array([8.0, rng.uniform(-2.0, 2.0)])
        n = int(rng.integers(1, 4)) if n_members is None else n_members
        polys = []
        base = np.array([rng.uniform(2.5, 5.5), rng.uniform(-1.5, 1.5)])
        while len(polys) < n:
            rmax = rng.uniform(0.6, 1.6)
            c = base + rng.normal(0.0, 0.8, 2)
            if min(np.hypot(*(c - self.r0)), np.hypot(*(c - self.rg))) < rmax + 0.3:
                continue
            cv = bool(rng.integers(2)) if convex is None else convex
            p = radial_polygon(rng, c, rmax, cv)
            if p.is_valid and p.area > 0.05:
                polys.append(p)
        self.polys = shapely.orient_polygons(np.array(polys, dtype=object))
        self.X = np.stack([self.r0, self.rg])
        self.mxy, self.moff = ring_arrays(self.polys)
        self.ext = np.ascontiguousarray(np.stack(
            [angle_extents(self.mxy, self.moff, float(x[0]), float(x[1])) for x in self.X]))
        self.seg = np.array([*self.r0, *self.rg, W_STRIP])
        self.side = side
        self.hp = None
        if side != 0:
            d = (self.rg - self.r0) / np.hypot(*(self.rg - self.r0))
            nrm = side * np.array([-d[1], d[0]])
            q = self.r0 + W_STRIP * nrm
            self.hp = np.array([q[0], q[1], nrm[0], nrm[1]])
        self.kv = None
        self.kpoly = None
        if kernel:
            assert n == 1
            self.kpoly = polygon_kernel(self.polys[0])
            if not self.kpoly.is_empty:
                kxy = shapely.get_coordinates(shapely.orient_polygons(self.kpoly).exterior)[:-1]
                self.kv = np.ascontiguousarray(kxy, dtype=np.float64)
        self.AK = admissible_kernel(list(self.polys), self.X, tuple(BOX))

    def data(self, margin: float = 0.0) -> ClearanceData | None:
        return ClearanceData.build(self.ext, self.X, BOX, self.hp, self.seg, self.kv, self.mxy,
                                   self.moff, margin)

    def shapely_set(self, mask: int, member: int | None = None) -> shapely.Geometry:
        """The selection set ``mask`` in shapely (with :data:`MEMBERS`: its piece in
        ``member``).  The strip is removed as a buffer polygon, which lies inside the exact
        strip, so the reference set contains the exact one."""
        S = self.AK
        if mask & HALF_PLANE:
            qx, qy, nx, ny = self.hp
            L = 500.0
            tx, ty = ny, -nx
            S = S & shapely.Polygon([(qx - L * tx, qy - L * ty), (qx + L * tx, qy + L * ty),
                                     (qx + L * tx + L * nx, qy + L * ty + L * ny),
                                     (qx - L * tx + L * nx, qy - L * ty + L * ny)])
        if mask & STRIP:
            S = S - shapely.LineString([self.r0, self.rg]).buffer(W_STRIP, quad_segs=64)
        if mask & KERNEL:
            S = S & self.kpoly
        if mask & MEMBERS:
            S = S & self.polys[member]
        return S


def disc_in(S: shapely.Geometry, k: np.ndarray, r: float) -> bool:
    """Whether the open disc B(k, r) lies in S (k in S and at distance >= r from its
    boundary)."""
    p = shapely.Point(k)
    return bool(S.contains(p)) and S.boundary.distance(p) >= r - 1e-9


MASKS = [0, MEMBERS, STRIP, MEMBERS | STRIP, HALF_PLANE, HALF_PLANE | MEMBERS]


# ---------------------------------------------------------------------------------------------
# 1. soundness and exactness of the clearance
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(8))
def test_clearance_disc_lies_in_the_set(seed):
    """F(k) > 0 implies B(k, 0.999 F) lies in the set (for MEMBERS: in one member's piece)."""
    sc = Scene(seed, side=1 if seed % 2 else -1)
    data = sc.data()
    assert data is not None
    rng = np.random.default_rng(100 + seed)
    lo = sc.mxy.min(axis=0) - 2.0
    hi = sc.mxy.max(axis=0) + 2.0
    pts = rng.uniform(lo, hi, (150, 2))
    checked = 0
    for mask in MASKS:
        sets = ([sc.shapely_set(mask, i) for i in range(len(sc.polys))] if mask & MEMBERS
                else [sc.shapely_set(mask)])
        for k in pts:
            F = data.value(k, mask)
            if F <= 0:
                continue
            checked += 1
            assert any(disc_in(S, k, 0.999 * F) for S in sets), (mask, k, F)
    assert checked > 100


@pytest.mark.parametrize("seed", range(6))
def test_clearance_disc_kernel_mask(seed):
    """The kernel term: B(k, 0.999 F) in AK ∩ kernel (∩ half-plane) of a non-convex member."""
    sc = Scene(1000 + seed, n_members=1, convex=False, side=1, kernel=True)
    if sc.kv is None:
        pytest.skip("empty kernel")
    data = sc.data()
    rng = np.random.default_rng(seed)
    lo = sc.kv.min(axis=0) - 0.2
    hi = sc.kv.max(axis=0) + 0.2
    pts = rng.uniform(lo, hi, (100, 2))
    for mask in (KERNEL, KERNEL | STRIP, KERNEL | HALF_PLANE):
        S = sc.shapely_set(mask)
        for k in pts:
            F = data.value(k, mask)
            if F > 0:
                assert disc_in(S, k, 0.999 * F), (mask, k, F)
        # and exact for the kernel alone, where AK is far: min signed distance to edge lines
    for k in pts:
        F = data.value(k, KERNEL)
        if F > 0:
            assert F <= sc.kpoly.boundary.distance(shapely.Point(k)) + 1e-9


@pytest.mark.parametrize("seed", range(8))
def test_clearance_exact_for_one_member(seed):
    """Single member, mask MEMBERS: F(k) = distance from k to the boundary of AK ∩ member."""
    sc = Scene(200 + seed, n_members=1)
    data = sc.data()
    S = sc.shapely_set(MEMBERS, 0)
    rng = np.random.default_rng(seed)
    b = sc.polys[0].bounds
    pts = rng.uniform(b[:2], b[2:], (300, 2))
    n = 0
    for k in pts:
        F = data.value(k, MEMBERS)
        if F > 0:
            n += 1
            assert F == pytest.approx(S.boundary.distance(shapely.Point(k)), abs=1e-9)
            assert S.contains(shapely.Point(k))
        else:
            # non-positive clearance only outside the set or on its boundary
            assert S.boundary.distance(shapely.Point(k)) < 1e-9 or not S.contains(
                shapely.Point(k))
    if S.area > 0.05 * sc.polys[0].area:
        assert n > 0


# ---------------------------------------------------------------------------------------------
# 2. largest clearance vs GEOS maximum_inscribed_circle
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(10))
@pytest.mark.parametrize("mask", [MEMBERS, MEMBERS | STRIP, MEMBERS | HALF_PLANE])
def test_max_clearance_matches_geos(seed, mask):
    sc = Scene(300 + seed, n_members=1, side=1)
    data = sc.data()
    S = sc.shapely_set(mask, 0)
    prec = 0.01
    got = data.max_clearance(mask, prec)
    if S.is_empty or S.area < 1e-6:
        assert got is None or got[1] < 1e-3
        return
    tol = 1e-4
    geos = shapely.maximum_inscribed_circle(S, tol).length
    assert got is not None
    x, f = got
    assert data.value(x, mask) >= f - 1e-12
    assert f >= geos - prec - tol
    assert f <= geos + tol + 1e-9
    assert disc_in(S, x, 0.999 * f)


# ---------------------------------------------------------------------------------------------
# 3. nearest point with room vs a brute-force grid
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("mask", [MEMBERS, MEMBERS | STRIP, HALF_PLANE | MEMBERS, STRIP])
def test_nearest_with_room_vs_grid(seed, mask):
    """The returned point has room dmin; no grid point (spacing tol) with room dmin is closer
    to p by more than 2 tol.  Without MEMBERS, p lies on the segment r0-rg (inside the
    strip), so the answer is not p itself."""
    for side in (1, -1):  # a side on which the half-plane set is not empty
        sc = Scene(400 + seed, side=side)
        data = sc.data()
        best = data.max_clearance(mask, 0.01)
        if best is not None:
            break
    assert best is not None
    rng = np.random.default_rng(seed)
    tol = 0.02
    dmin = min(0.5 * best[1], 0.25)
    if mask & MEMBERS:
        p = rng.uniform(sc.mxy.min(axis=0) - 1.0, sc.mxy.max(axis=0) + 1.0)
    else:
        p = sc.r0 + rng.uniform(0.2, 0.8) * (sc.rg - sc.r0)
    got = data.nearest_with_room(p, mask, dmin, tol)
    assert got is not None
    x, f = got
    assert f >= dmin
    assert data.value(x, mask) >= dmin
    dist = float(np.hypot(*(x - p)))
    r = dist - 2.0 * tol
    if r <= 0:
        return
    g = np.arange(-r, r + 1e-12, tol)
    gx, gy = np.meshgrid(g, g)
    cand = np.column_stack([gx.ravel(), gy.ravel()])
    cand = cand[np.hypot(cand[:, 0], cand[:, 1]) < r] + p
    lo = np.array(data._domain(mask))
    cand = cand[(cand[:, 0] >= lo[0]) & (cand[:, 0] <= lo[2]) & (cand[:, 1] >= lo[1])
                & (cand[:, 1] <= lo[3])]
    closer = [c for c in cand if data.value(c, mask) >= dmin]
    assert not closer, (p, x, dist, closer[:3])


# ---------------------------------------------------------------------------------------------
# 4. exact piece areas
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("use_hp", [False, True])
def test_piece_areas_match_shapely(seed, use_hp):
    sc = Scene(500 + seed, side=1 if seed % 2 else -1)
    data = sc.data()
    areas = piece_areas(data.mxy, data.moff, data.half_plane, use_hp, data.gaps, data.goff)
    mask = HALF_PLANE | MEMBERS if use_hp else MEMBERS
    ref = np.array([sc.shapely_set(mask, i).area for i in range(len(sc.polys))])
    np.testing.assert_allclose(areas, ref, rtol=1e-6, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# 5. exclusion margin about rg
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("margin", [0.1, 1.0, 0.0])
def test_margin_keeps_star_hull_off_rg(seed, margin):
    """With the margin m, SH_{k}(members) stays min(m, 0.17 dist(rg, members)) away from rg
    for every kernel point k with F > 0; r0 and rg lie outside it for every margin.  The
    points tested are those of smallest positive clearance (nearest the widened cones, where
    the star hull comes closest to rg) among many sampled about rg and the members."""
    sc = Scene(600 + seed)
    data = sc.data(margin)
    assert data is not None
    rng = np.random.default_rng(seed)
    D = float(shapely.distance(shapely.Point(sc.rg), shapely.union_all(sc.polys)))
    need = min(margin, 0.17 * D)
    pts = np.vstack([sc.rg + rng.uniform(-3.0, 3.0, (1500, 2)),
                     rng.uniform(sc.mxy.min(axis=0) - 1.0, sc.mxy.max(axis=0) + 1.0, (500, 2))])
    for mask in (0, MEMBERS):
        F = np.array([data.value(k, mask) for k in pts])
        pos = np.flatnonzero(F > 0)
        assert len(pos) > 0
        chosen = pos[np.argsort(F[pos])[:12]]
        for k in pts[chosen]:
            SH = shapely.union_all([star_hull(p, [k]) for p in sc.polys])
            assert not SH.intersects(shapely.Point(sc.r0))
            assert not SH.intersects(shapely.Point(sc.rg))
            assert SH.distance(shapely.Point(sc.rg)) >= need - 1e-9, (k, need)


# ---------------------------------------------------------------------------------------------
# 6. select_centre and the empty admissible kernel
# ---------------------------------------------------------------------------------------------


def _scene_arrays(polys, r0, rg):
    polys = shapely.orient_polygons(np.array(polys, dtype=object))
    X = np.stack([np.asarray(r0, float), np.asarray(rg, float)])
    mxy, moff = ring_arrays(polys)
    ext = np.ascontiguousarray(np.stack(
        [angle_extents(mxy, moff, float(x[0]), float(x[1])) for x in X]))
    return polys, X, mxy, moff, ext


@pytest.mark.parametrize("which", [0, 1])
@pytest.mark.parametrize("margin", [0.0, 0.1])
def test_build_none_when_a_ring_winds_around_an_exclusion_point(which, margin):
    """A member whose ring winds around r0 (or rg) - a polygon with a hole about it, or the
    filled polygon - and members whose cones together cover every direction."""
    r0, rg = np.array([0.0, 0.0]), np.array([8.0, 0.0])
    x = (r0, rg)[which]
    ring = shapely.Polygon(shapely.Point(x).buffer(2.0).exterior.coords,
                           [shapely.Point(x).buffer(1.0).exterior.coords])
    for polys in ([ring], [shapely.box(*(x - 0.5), *(x + 0.5))]):
        _, X, mxy, moff, ext = _scene_arrays(polys, r0, rg)
        seg = np.array([*r0, *rg, W_STRIP])
        assert ClearanceData.build(ext, X, BOX, None, seg, None, mxy, moff, margin) is None
        assert admissible_kernel(polys, X, tuple(BOX)).area < 1e-9
    # four boxes about x whose shadow cones (each ~143 degrees) together cover the circle
    boxes = [shapely.box(*(x + c - 0.9), *(x + c + 0.9))
             for c in ((1.2, 0.0), (0.0, 1.2), (-1.2, 0.0), (0.0, -1.2))]
    _, X, mxy, moff, ext = _scene_arrays(boxes, r0, rg)
    seg = np.array([*r0, *rg, W_STRIP])
    assert ClearanceData.build(ext, X, BOX, None, seg, None, mxy, moff, margin) is None
    assert admissible_kernel(boxes, X, tuple(BOX)).area < 1e-9


def test_select_centre_none_when_no_set_has_room():
    """A box inside a shadow cone of r0 leaves no selection set with an interior point."""
    r0, rg = np.array([0.0, 0.0]), np.array([0.0, 8.0])
    polys, X, mxy, moff, ext = _scene_arrays([shapely.box(2.0, -1.0, 3.0, 1.0)], r0, rg)
    box = np.array([-6.0, -0.5, -4.0, 0.5])  # behind r0, within the reflected cone
    seg = np.array([*r0, *rg, W_STRIP])
    data = ClearanceData.build(ext, X, box, None, seg, None, mxy, moff, 0.0)
    assert data is not None
    assert admissible_kernel(list(polys), X, tuple(box)).area < 1e-12
    for prev in (None, (-5.0, 0.0)):
        assert select_centre(data, side=0, has_kernel=False, prev_xr=prev, epsilon=EPS,
                             member_shortcut=prev is None, on_segment=lambda c, d: False,
                             jitter=lambda: 0.0) is None


def _select(sc: Scene, data, prev, rng, eps: float = EPS):
    return select_centre(
        data, side=sc.side, has_kernel=sc.kv is not None, prev_xr=prev, epsilon=eps,
        member_shortcut=prev is None and sc.side == 0,
        on_segment=lambda c, d: shapely.LineString([sc.r0, sc.rg]).distance(
            shapely.Point(c)) <= 1e-9 * (1.0 + d),
        jitter=lambda: float(rng.uniform(0.0, 2.0 * math.pi)))


@pytest.mark.parametrize("seed", range(10))
def test_select_centre_keeps_prev_with_room(seed):
    """A previous centre with room for the full triangle (clearance >= eps/(0.9 sqrt 3)) in
    the first selection set is kept as it is; epsilon is scaled to the set's room."""
    sc = Scene(700 + seed, side=(0, 1, -1)[seed % 3])
    data = sc.data()
    # the first nonempty selection set in select_centre's order (the earlier ones have no
    # interior point, so no point with room either)
    for mask, _ in selection_sets(sc.side, False):
        best = data.max_clearance(mask, 0.005)
        if best is not None:
            break
    assert best is not None
    eps = min(EPS, 0.9 * math.sqrt(3.0) * best[1] / 1.5)
    d_full = eps / (0.9 * math.sqrt(3.0))
    rng = np.random.default_rng(seed)
    # a point with room, not the optimum itself
    prev = best[0]
    for _ in range(50):
        q = best[0] + rng.normal(0.0, 0.5 * best[1], 2)
        if data.value(q, mask) >= d_full:
            prev = q
            break
    assert data.value(prev, mask) >= d_full
    got = _select(sc, data, prev, rng, eps)
    assert got is not None
    np.testing.assert_array_equal(got[0], prev)
    assert got[1] == data.value(prev, mask)


@pytest.mark.parametrize("seed", range(16))
@pytest.mark.parametrize("margin", [0.0, 0.1])
def test_select_centre_triangle_in_admissible_kernel(seed, margin):
    """The centre has clearance d > 0 in AK, its kernel triangle lies in AK, and the star
    hull of the members w.r.t. it keeps r0 and rg out (with the margin: rg at distance
    min(m, 0.17 dist(rg, members)) at least)."""
    kernel = seed % 4 == 3
    sc = Scene(800 + seed, n_members=1 if kernel else None, convex=False if kernel else None,
               side=(0, 1, -1)[seed % 3], kernel=kernel)
    data = sc.data(margin)
    D = float(shapely.distance(shapely.Point(sc.rg), shapely.union_all(sc.polys)))
    need = min(margin, 0.17 * D)
    rng = np.random.default_rng(seed)
    prevs = [None, rng.uniform(sc.mxy.min(axis=0), sc.mxy.max(axis=0))]
    for prev in prevs:
        got = _select(sc, data, prev, rng)
        assert got is not None
        xr, d = got
        assert d > 0
        assert data.value(xr, 0) >= d - 1e-12
        K = kernel_triangle(xr, d, EPS)
        tri = shapely.Polygon(K)
        assert sc.AK.buffer(1e-9).contains(tri)
        SH = shapely.union_all([star_hull(p, K) for p in sc.polys])
        assert not SH.intersects(shapely.Point(sc.r0))
        assert not SH.intersects(shapely.Point(sc.rg))
        assert SH.distance(shapely.Point(sc.rg)) >= need - 1e-9


# ---------------------------------------------------------------------------------------------
# wide cones: a C-shaped member wrapping an exclusion point by more than pi
# ---------------------------------------------------------------------------------------------


def c_shape(x, start: float, span: float, r_in: float, r_out: float, n: int = 40):
    """Annular sector about ``x`` from angle ``start`` over ``span`` (< 2 pi): seen from x it
    spans ``span``, so its reflected shadow cone is wider than pi when span > pi."""
    t = start + np.linspace(0.0, span, n)
    outer = np.column_stack([r_out * np.cos(t), r_out * np.sin(t)])
    inner = np.column_stack([r_in * np.cos(t[::-1]), r_in * np.sin(t[::-1])])
    return shapely.Polygon(np.vstack([outer, inner]) + x)


@pytest.mark.parametrize("seed", range(10))
def test_wide_cone_clearance_and_areas(seed):
    """Soundness and exactness of F, exact piece areas and max_clearance vs GEOS when one
    member wraps r0 or rg by an angle in (pi, 2 pi) (cones wider than pi, intervals across
    the angle seam)."""
    rng = np.random.default_rng(900 + seed)
    r0, rg = np.array([0.0, 0.0]), np.array([8.0, rng.uniform(-1.0, 1.0)])
    x = (r0, rg)[seed % 2]
    C = c_shape(x, rng.uniform(0.0, 2.0 * math.pi), rng.uniform(1.1 * math.pi, 1.9 * math.pi),
                rng.uniform(0.8, 1.2), rng.uniform(1.6, 2.2))
    polys, X, mxy, moff, ext = _scene_arrays([C], r0, rg)
    seg = np.array([*r0, *rg, W_STRIP])
    data = ClearanceData.build(ext, X, BOX, None, seg, None, mxy, moff, 0.0)
    assert data is not None
    AK = admissible_kernel(list(polys), X, tuple(BOX))
    S = AK & polys[0]
    pts = np.vstack([rng.uniform(mxy.min(axis=0), mxy.max(axis=0), (200, 2)),
                     x + rng.uniform(-6.0, 6.0, (200, 2))])
    for k in pts:
        p = shapely.Point(k)
        F0 = data.value(k, 0)
        if F0 > 0:
            assert AK.contains(p) and AK.boundary.distance(p) == pytest.approx(F0, abs=1e-9)
        F = data.value(k, MEMBERS)
        if F > 0:
            assert S.contains(p) and S.boundary.distance(p) == pytest.approx(F, abs=1e-9)
    areas = piece_areas(data.mxy, data.moff, data.half_plane, False, data.gaps, data.goff)
    np.testing.assert_allclose(areas, [S.area], rtol=1e-6, atol=1e-9)
    got = data.max_clearance(MEMBERS, 0.01)
    if S.area < 1e-6:
        assert got is None or got[1] < 1e-3
    else:
        geos = shapely.maximum_inscribed_circle(S, 1e-4).length
        assert got is not None and geos - 0.01 - 1e-4 <= got[1] <= geos + 1e-4 + 1e-9


@pytest.mark.parametrize("seed", range(8))
def test_max_clearance_per_member_and_kernel(seed):
    """max_clearance(member=i) against GEOS on the piece AK ∩ (half-plane) ∩ O_i of a
    multi-member cluster, piece_maxima in the largest piece, and the kernel sets of a single
    non-convex member."""
    sc = Scene(1100 + seed, n_members=3, side=1)
    data = sc.data()
    prec, tol = 0.01, 1e-4
    mask = HALF_PLANE | MEMBERS
    geos = []
    for i in range(len(sc.polys)):
        S = sc.shapely_set(mask, i)
        g = shapely.maximum_inscribed_circle(S, tol).length if S.area > 1e-6 else 0.0
        geos.append(g)
        got = data.max_clearance(mask, prec, data.cen[i], member=i)
        if got is None:  # within prec of the optimum: no point found only when that is < prec
            assert g <= prec + tol
            continue
        assert g - prec - tol <= got[1] <= g + tol + 1e-9
        assert disc_in(S, got[0], 0.999 * got[1])
    areas = [sc.shapely_set(mask, i).area for i in range(len(sc.polys))]
    if max(areas) > 1e-6:
        (x, f), = data.piece_maxima(mask, prec, prec, 0.0, k=1)
        i = int(np.argmax(areas))
        assert disc_in(sc.shapely_set(mask, i), x, 0.999 * f)
        assert f >= geos[i] - prec - tol
    kc = Scene(1200 + seed, n_members=1, convex=False, side=1, kernel=True)
    if kc.kv is None:
        return
    kdata = kc.data()
    for kmask in (KERNEL, KERNEL | HALF_PLANE, KERNEL | STRIP):
        S = kc.shapely_set(kmask)
        got = kdata.max_clearance(kmask, prec)
        if S.area < 1e-6:
            assert got is None or got[1] < 1e-3
            continue
        g = shapely.maximum_inscribed_circle(S, tol).length
        assert got is not None and g - prec - tol <= got[1] <= g + tol + 1e-9


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("margin", [0.1, 1.0])
def test_margin_with_rg_next_to_a_member(seed, margin):
    """rg within 0.02-0.3 of a member (the margin capped at sin(10 deg) times that distance):
    the star hulls about the kernel points of smallest positive clearance keep rg at
    min(m, 0.17 D) and r0 out."""
    rng = np.random.default_rng(1300 + seed)
    c = np.array([4.0, rng.uniform(-1.0, 1.0)])
    P = shapely.orient_polygons(radial_polygon(rng, c, 1.2, bool(seed % 2)))
    u = np.array([math.cos(a := rng.uniform(-1.2, 1.2)), math.sin(a)])
    hit = shapely.intersection(P.exterior, shapely.LineString([c, c + 3.0 * u]))
    t = max(float(np.dot(q - c, u)) for q in shapely.get_coordinates(hit))
    rg = c + (t + rng.uniform(0.02, 0.3)) * u
    r0 = np.array([0.0, 0.0])
    polys, X, mxy, moff, ext = _scene_arrays([P], r0, rg)
    assert not polys[0].intersects(shapely.Point(rg))
    seg = np.array([*r0, *rg, W_STRIP])
    data = ClearanceData.build(ext, X, BOX, None, seg, None, mxy, moff, margin)
    assert data is not None
    D = float(polys[0].distance(shapely.Point(rg)))
    need = min(margin, 0.17 * D)
    pts = np.vstack([rg + rng.uniform(-2.0, 2.0, (1500, 2)),
                     rng.uniform(mxy.min(axis=0), mxy.max(axis=0), (500, 2))])
    F = np.array([data.value(k, 0) for k in pts])
    pos = np.flatnonzero(F > 0)
    assert len(pos) > 100
    for k in pts[pos[np.argsort(F[pos])[:15]]]:
        SH = star_hull(polys[0], [k])
        assert not SH.intersects(shapely.Point(r0))
        assert SH.distance(shapely.Point(rg)) >= need - 1e-9, (k, D, need)


@pytest.mark.parametrize("seed", range(6))
def test_best_centroid_and_no_room(seed):
    """best_centroid: a member centroid inside its member with the largest positive
    clearance; nearest_with_room finds nothing when dmin exceeds the largest clearance."""
    sc = Scene(1400 + seed, n_members=3)
    data = sc.data()
    for mask in (MEMBERS, MEMBERS | STRIP):
        vals = [data.value(c, mask) if sc.polys[i].contains(shapely.Point(c)) else -np.inf
                for i, c in enumerate(data.cen)]
        got = data.best_centroid(mask)
        if max(vals) <= 0:
            assert got is None
            continue
        assert got is not None
        i = int(np.argmax(vals))
        np.testing.assert_allclose(got[0], shapely.centroid(sc.polys[i]).coords[0], atol=1e-9)
        assert got[1] == pytest.approx(vals[i], abs=1e-12)
        best = data.max_clearance(mask, 1e-3)
        assert best is not None and best[1] >= got[1] - 1e-12
        assert data.nearest_with_room(data.cen[i], mask, best[1] + 0.01, 0.01) is None
