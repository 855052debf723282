r"""Receding-horizon reference path: integration of the guiding field, buffering, polynomial fit.

The path :math:`r(s), s \in [0, N]` solves :math:`dr/ds = \Delta p_{max}\,\bar\eta(r)`,
:math:`r(0) = r_0` (paper eq. (8)-(9)), integrated so that no segment of the polyline touches a
star obstacle.  It is approximated by a polynomial :math:`\hat r(s)` with :math:`\hat r(0) = r_0`
exactly, and the approximation error
:math:`\epsilon \ge \max_{s \in [0, N]} \|\hat r(s) - r(s)\|` is a *guaranteed* bound (dense grid
plus a Lipschitz margin), so the tunnel radius :math:`e_{max} = \rho - \epsilon` is safe.

About 970 lines, one job: the integration, the buffering and the certified fit share the path
arrays and the budget clock, and the Chebyshev kernels exist only for the fit's bound.
"""

from __future__ import annotations

import enum
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.polynomial import chebyshev as C

from tunnelqp.clock import now as clock_now
from tunnelqp.compilecache import kernel
from tunnelqp.errors import InvalidParameterError
from tunnelqp.field import (
    PackedWorld,
    carry_buffers,
    field_batch,
    field_point,
    pack_world,
    polyline_clear_kernel,
    segment_clear_carry,
    segments_clear,
)
from tunnelqp.validation import check_point
from tunnelqp.world.types import StarObstacle

__all__ = [
    "PathPolynomial",
    "PathStatus",
    "ReferencePath",
    "fit_error_bound",
    "integrate_path",
    "reference_path",
    "tunnel_radius",
    "warm_up",
]

#: Fit samples per unit of s (>= 5 required by the design).
FIT_SAMPLES_PER_UNIT = 5
#: Error-grid points per unit of s (>= 20 required by the design).
ERROR_GRID_PER_UNIT = 32
#: Minimum tunnel radius accepted without refitting, as a fraction of rho.
E_MAX_FRACTION = 0.6
#: Shortest domain [0, s'] of a fitted polynomial (a cut or converged path), in units of s.
MIN_FIT_DOMAIN = 0.05
#: at most this many hairpins are cut off one path (:func:`_cut_hairpin`)
MAX_HAIRPIN_CUTS = 4
#: a turn back within this many rho of arc length is a hairpin (:func:`_cut_hairpin`)
HAIRPIN_WINDOW = 2.0
#: segments shorter than this fraction of the window do not count as turning back (the step
#: r0 -> q onto a buffered path is perpendicular to it, and a mm-long jitter is no pocket)
HAIRPIN_MIN_SEGMENT = 0.05
#: two segments turn back when their directions differ by more than this [rad]
HAIRPIN_ANGLE = 0.5 * math.pi


# ---------------------------------------------------------------- Chebyshev kernels (numba)
@kernel
def _cheb_eval(c, x):
    """Clenshaw evaluation of the planar Chebyshev series c (k, 2) at x (m,) -> (m, 2)."""
    m = x.shape[0]
    k = c.shape[0]
    out = np.empty((m, 2))
    for i in range(m):
        xi = x[i]
        for dim in range(2):
            b1 = 0.0
            b2 = 0.0
            for j in range(k - 1, 0, -1):
                b0 = c[j, dim] + 2.0 * xi * b1 - b2
                b2 = b1
                b1 = b0
            out[i, dim] = c[0, dim] + xi * b1 - b2
    return out


@kernel
def _cheb_der(c, scale):
    """Chebyshev coefficients of the derivative (times ``scale``) of the series c (k, 2)."""
    k = c.shape[0]
    if k <= 1:
        return np.zeros((1, 2))
    d = np.zeros((k - 1, 2))
    for j in range(k - 1, 0, -1):
        for dim in range(2):
            v = 2.0 * j * c[j, dim]
            if j + 1 < k - 1:
                v += d[j + 1, dim]
            d[j - 1, dim] = v
    for dim in range(2):
        d[0, dim] *= 0.5
    for j in range(k - 1):
        for dim in range(2):
            d[j, dim] *= scale
    return d


@kernel
def _factored_eval(r0, a, x):
    """r0 + (x + 1) * sum_j a_j T_j(x) at x (m,) -> (m, 2); exactly r0 where x == -1."""
    q = _cheb_eval(a, x)
    for i in range(x.shape[0]):
        w = x[i] + 1.0
        q[i, 0] = r0[0] + w * q[i, 0]
        q[i, 1] = r0[1] + w * q[i, 1]
    return q


@kernel
def _polyline_eval(sv, pts, grid):
    """Piecewise-linear interpolation of pts at sv, at increasing grid points (clamped)."""
    m = grid.shape[0]
    out = np.empty((m, 2))
    j = 0
    n = sv.shape[0]
    for i in range(m):
        g = grid[i]
        while j < n - 2 and sv[j + 1] <= g:
            j += 1
        if g <= sv[0]:
            out[i, 0] = pts[0, 0]
            out[i, 1] = pts[0, 1]
        elif g >= sv[n - 1]:
            out[i, 0] = pts[n - 1, 0]
            out[i, 1] = pts[n - 1, 1]
        else:
            t = (g - sv[j]) / (sv[j + 1] - sv[j])
            out[i, 0] = pts[j, 0] + t * (pts[j + 1, 0] - pts[j, 0])
            out[i, 1] = pts[j, 1] + t * (pts[j + 1, 1] - pts[j, 1])
    return out


@kernel
def _error_bound_kernel(r0, a, dcoef, N, sv, pts, n_grid, d1, d2):
    grid = np.linspace(0.0, N, n_grid)
    h = grid[1] - grid[0]
    x = 2.0 * grid / N - 1.0
    x[0] = -1.0
    val = _factored_eval(r0, a, x)
    ref = _polyline_eval(sv, pts, grid)
    der = _cheb_eval(dcoef, x)
    L_path = 0.0
    for j in range(sv.shape[0] - 1):
        dsj = sv[j + 1] - sv[j]
        if dsj > 0.0:
            sp = math.hypot(pts[j + 1, 0] - pts[j, 0], pts[j + 1, 1] - pts[j, 1]) / dsj
            L_path = max(L_path, sp)
    gd1 = 0.0
    for i in range(n_grid):
        gd1 = max(gd1, math.hypot(der[i, 0], der[i, 1]))
    L = min(d1, gd1 + 0.5 * h * d2) + L_path
    eps = 0.0
    prev = math.hypot(val[0, 0] - ref[0, 0], val[0, 1] - ref[0, 1])
    for i in range(1, n_grid):
        cur = math.hypot(val[i, 0] - ref[i, 0], val[i, 1] - ref[i, 1])
        eps = max(eps, 0.5 * (prev + cur + L * h))
        prev = cur
    return eps, L


@functools.lru_cache(maxsize=64)
def _design_pinv(n: int, degree: int) -> np.ndarray:
    """Pseudo-inverse of the constrained design matrix on ``n`` equispaced nodes of [-1, 1].

    Pure function of its arguments (memoised): column ``j`` of the design matrix is
    :math:`(x + 1) T_j(x)`, ``j = 0..degree-1``.
    """
    x = np.linspace(-1.0, 1.0, n)
    A = (x + 1.0)[:, None] * C.chebvander(x, degree - 1)
    pinv = np.linalg.pinv(A)
    pinv.setflags(write=False)
    return pinv


class PathStatus(enum.StrEnum):
    """How a reference path ended (values are the historical strings, so
    ``path.status == "complete"`` still holds)."""

    #: Integrated over the whole horizon :math:`[0, N]`.
    COMPLETE = "complete"
    #: Reached :math:`r^g` before :math:`N`; padded with the goal.
    CONVERGED = "converged"
    #: Stopped by the budget or the step-size floor; padded with the last point.
    TRUNCATED = "truncated"
    #: Cut at :math:`s' < N` so that the fit error leaves the required tunnel radius.
    SHORTENED = "shortened"


@dataclass(frozen=True, eq=False)
class PathPolynomial:
    r"""Planar polynomial :math:`\hat r(s)`, :math:`s \in [0, N]`, with :math:`\hat r(0) = r_0`.

    With :math:`x = 2s/N - 1 \in [-1, 1]` the polynomial is stored in the factored form

    .. math:: \hat r(s) = r_0 + (x + 1) \sum_{j=0}^{d-1} a_j T_j(x),

    where :math:`T_j` are Chebyshev polynomials.  Every basis function :math:`(x+1)T_j(x)`
    vanishes at :math:`s = 0` (:math:`x = -1` exactly in floating point), so
    :math:`\hat r(0) = r_0` holds *exactly*, as an equality constraint, not as a fitted constant.
    ``coef`` holds the equivalent plain Chebyshev series :math:`\hat r = \sum_{k=0}^{d} c_k T_k(x)`
    (shape ``(d + 1, 2)``), used for derivatives and coefficient bounds.

    Attributes
    ----------
    r0 : ndarray, shape (2,)
    a : ndarray, shape (d, 2)
        Coefficients of the factored form.
    coef : ndarray, shape (d + 1, 2)
        Chebyshev coefficients of :math:`\hat r` in :math:`x`.
    degree : int
    N : float
    """

    r0: np.ndarray
    a: np.ndarray
    coef: np.ndarray
    degree: int
    N: float
    _dcoef: np.ndarray = field(repr=False)

    def __repr__(self) -> str:
        return (f"PathPolynomial(degree={self.degree}, N={self.N:g}, "
                f"r0={np.round(self.r0, 4).tolist()})")
    _ddcoef: np.ndarray = field(repr=False)

    @classmethod
    def from_factored(cls, r0: Any, a: Any, N: float) -> PathPolynomial:
        """Build from the factored coefficients ``a`` (shape ``(d, 2)``)."""
        r0 = np.array(r0, dtype=float).reshape(2)
        a = np.array(a, dtype=float).reshape(-1, 2)
        if a.shape[0] < 1:
            raise InvalidParameterError("PathPolynomial needs degree >= 1")
        N = float(N)
        if not np.isfinite(N) or N <= 0:
            raise InvalidParameterError(f"PathPolynomial horizon N={N!r} must be finite and > 0")
        # (x + 1) q(x) as a Chebyshev series: chebmulx(q) + q, then add r0 to c_0.
        d = a.shape[0]
        coef = np.zeros((d + 1, 2))
        coef[1] += a[0]  # x T_0 = T_1
        if d > 1:  # x T_j = (T_{j+1} + T_{j-1}) / 2
            coef[2:] += 0.5 * a[1:]
            coef[:-2] += 0.5 * a[1:]
        coef[:d] += a
        coef[0] += r0
        scale = 2.0 / N
        dcoef = _cheb_der(coef, scale)
        ddcoef = _cheb_der(dcoef, scale)
        for arr in (r0, a, coef, dcoef, ddcoef):
            arr.setflags(write=False)
        return cls(r0, a, coef, a.shape[0], N, dcoef, ddcoef)

    @classmethod
    def fit(
        cls,
        s: Any,
        points: Any,
        degree: int,
        r0: Any,
        *,
        N: float | None = None,
        weights: Any = None,
    ) -> PathPolynomial:
        r"""Least squares fit subject to :math:`\hat r(0) = r_0`.

        Minimises :math:`\sum_i w_i \|\hat r(s_i) - p_i\|^2` over the factored coefficients
        (the constraint is built into the basis, so the problem is unconstrained in ``a``).

        Parameters
        ----------
        s : array_like, shape (m,)
            Path coordinates of the fit points, in ``[0, N]``.
        points : array_like, shape (m, 2)
        degree : int
            Polynomial degree ``d >= 1``; needs ``m >= d`` distinct points.
        r0 : array_like, shape (2,)
            Value imposed at ``s = 0``.
        N : float, optional
            Horizon; defaults to ``max(s)``.
        weights : array_like, shape (m,), optional
            Non-negative weights :math:`w_i`.
        """
        s = np.asarray(s, dtype=float).reshape(-1)
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape != (s.size, 2):
            raise InvalidParameterError(
                f"PathPolynomial.fit: points must have shape ({s.size}, 2), got {pts.shape}"
            )
        if isinstance(degree, bool) or int(degree) != degree or degree < 1:
            raise InvalidParameterError(
                f"PathPolynomial.fit: degree={degree!r} must be an int >= 1"
            )
        degree = int(degree)
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(pts))):
            raise InvalidParameterError("PathPolynomial.fit: s and points must be finite")
        if N is None:
            N = float(s.max()) if s.size else 0.0
        N = float(N)
        if not np.isfinite(N) or N <= 0:
            raise InvalidParameterError(f"PathPolynomial.fit: horizon N={N!r} must be > 0")
        if s.size < degree:
            raise InvalidParameterError(
                f"PathPolynomial.fit: {s.size} points cannot determine degree {degree}"
            )
        if np.any(s < -1e-12 * N) or np.any(s > N * (1 + 1e-12)):
            raise InvalidParameterError("PathPolynomial.fit: every s must lie in [0, N]")
        r0 = np.asarray(r0, dtype=float).reshape(2)
        rhs = pts - r0
        x = 2.0 * s / N - 1.0
        uniform = s.size >= 2 and float(
            np.max(np.abs(s - np.linspace(0.0, N, s.size)))
        ) <= 1e-12 * N
        if weights is None and uniform:
            a = _design_pinv(s.size, degree) @ rhs
        else:
            A = (x + 1.0)[:, None] * C.chebvander(x, degree - 1)
            if weights is not None:
                w = np.sqrt(np.asarray(weights, dtype=float).reshape(-1))
                if w.shape != s.shape or np.any(~np.isfinite(w)):
                    raise InvalidParameterError("PathPolynomial.fit: bad weights")
                A = A * w[:, None]
                rhs = rhs * w[:, None]
            a = np.linalg.lstsq(A, rhs, rcond=None)[0]
        return cls.from_factored(r0, a, N)

    def _x(self, s: Any) -> tuple[np.ndarray, bool]:
        if isinstance(s, float):  # a float or numpy float64: the same IEEE operations
            return np.array([(2.0 / self.N) * s - 1.0]), True
        if type(s) is np.ndarray and s.ndim == 1 and s.dtype == np.float64:
            return (2.0 / self.N) * s - 1.0, False  # a new contiguous array
        s_arr = np.asarray(s, dtype=float)
        scalar = s_arr.ndim == 0
        x = np.ascontiguousarray((2.0 / self.N) * s_arr.reshape(-1) - 1.0)
        return x, scalar

    def __call__(self, s: Any) -> np.ndarray:
        r"""Evaluate :math:`\hat r(s)`: scalar ``s`` -> ``(2,)``, array ``(m,)`` -> ``(m, 2)``."""
        x, scalar = self._x(s)
        out = _factored_eval(self.r0, self.a, x)
        return out[0] if scalar else out

    def derivative(self, s: Any) -> np.ndarray:
        r""":math:`d\hat r/ds`: scalar -> ``(2,)``, array ``(m,)`` -> ``(m, 2)``."""
        x, scalar = self._x(s)
        out = _cheb_eval(self._dcoef, x)
        return out[0] if scalar else out

    def second_derivative(self, s: Any) -> np.ndarray:
        r""":math:`d^2\hat r/ds^2`: scalar -> ``(2,)``, array ``(m,)`` -> ``(m, 2)``."""
        x, scalar = self._x(s)
        out = _cheb_eval(self._ddcoef, x)
        return out[0] if scalar else out

    def derivative_bounds(self) -> tuple[float, float]:
        r"""Upper bounds of :math:`\max_{[0,N]}\|\hat r'\|` and :math:`\max_{[0,N]}\|\hat r''\|`.

        From the Chebyshev coefficients and Markov's inequality on [-1, 1]:
        :math:`|T_k'| \le k^2`, :math:`|T_k''| \le k^2(k^2-1)/3`, times the chain-rule factor
        :math:`2/N` per derivative, with the triangle inequality on the vector coefficients.
        """
        k = np.arange(self.coef.shape[0], dtype=float)
        norms = np.hypot(self.coef[:, 0], self.coef[:, 1])
        scale = 2.0 / self.N
        d1 = scale * float(np.sum(norms * k**2))
        d2 = scale**2 * float(np.sum(norms * k**2 * (k**2 - 1.0) / 3.0))
        return d1, d2


@dataclass(frozen=True, eq=False)
class ReferencePath:
    r"""A reference path r(s), s in [0, N], with its polynomial approximation.

    Attributes
    ----------
    samples : ndarray, shape (m, 2)
        Integrated path points; the path is the polyline through them (padded with rg).
    s : ndarray, shape (m,)
        Path coordinate of each sample, increasing, ``s[0] == 0``, ``s[-1] == N``.
    poly : PathPolynomial
        :math:`\hat r(s)` with :math:`\hat r(0) = r_0` exactly, for :math:`0 \le s \le`
        ``poly.N``; ``poly.N == N`` except for a shortened path and a path that reaches
        :math:`r_g` at :math:`s_g < N` (fitted on :math:`[0, \max(s_g, 0.05)]`).  The MPC takes
        ``poly.N`` as its bound :math:`s_{max}`.
    epsilon : float
        Guaranteed upper bound of :math:`\|\hat r(s) - r(s)\|` for :math:`0 \le s \le`
        ``poly.N``.
    rho : float
        Clearance of the path from the obstacles.
    e_max : float
        Tunnel radius ``rho - epsilon``.
    N : float
        Horizon of the path coordinate.
    status : PathStatus
        ``"complete"``, ``"converged"`` (reached rg, padded), ``"truncated"`` (budget or
        step-size floor; padded with the last point), ``"shortened"`` (cut at
        :math:`s' < N` so the fit error leaves ``e_max >= max(0.6 rho, e_min)``; padded, and
        ``poly`` is fitted on :math:`[0, s']` only: ``poly.N == s'``).
    reused : bool
        True when the previous path was buffered (shifted and extended).
    timings : dict of str to float
        Wall time in seconds per phase (``integrate``, ``fit``, ...).
    hairpins : int
        How many hairpins (the path turning back into itself) were cut off by a clear chord
        (``reference_path(cut_hairpins=True)``).
    """

    samples: np.ndarray
    s: np.ndarray
    poly: Any
    epsilon: float
    rho: float
    e_max: float
    N: float
    status: PathStatus = PathStatus.COMPLETE
    reused: bool = False
    degree: int = 10
    timings: dict[str, float] = field(default_factory=dict)
    fit_status: str = "ok"
    hairpins: int = 0

    def __call__(self, s: Any) -> np.ndarray:
        """The piecewise-linear path r(s) (not the polynomial): scalar -> (2,), (m,) -> (m, 2)."""
        return _polyline(self.s, self.samples, s)

    def __repr__(self) -> str:
        return (f"ReferencePath(status={self.status!r}, reused={self.reused}, N={self.N:g}, "
                f"samples={len(self.samples)}, degree={self.degree}, "
                f"epsilon={self.epsilon:.3g}, rho={self.rho:.3g}, e_max={self.e_max:.3g})")


def _polyline(sv: np.ndarray, pts: np.ndarray, s: Any) -> np.ndarray:
    q = np.asarray(s, dtype=float)
    out = np.stack([np.interp(q, sv, pts[:, 0]), np.interp(q, sv, pts[:, 1])], axis=-1)
    return out


# ----------------------------------------------------------------------------- tunnel radius
def tunnel_radius(rho: float, epsilon: float, fraction: float = 1.0) -> float:
    r"""Tunnel radius :math:`e_{max} = \min(\rho - \varepsilon,\ f\rho)` (the rule's one owner).

    A robot within :math:`\rho - \varepsilon` of the fitted path :math:`\hat r` is within
    :math:`\rho` of the integrated path, which keeps clearance :math:`\rho` from the
    obstacles: collision free.  :math:`f\rho` (``fraction`` = ``p0_fraction``) keeps the
    tunnel inside the disc on which the workspace's P0 condition holds, so the next step's
    initial reference stays admissible.  ``fraction = 1`` gives the path's own bound
    :math:`\rho - \varepsilon` (:attr:`ReferencePath.e_max`), since :math:`\varepsilon\ge0`.

    Parameters
    ----------
    rho : float
        Clearance of the path from the obstacles.
    epsilon : float
        Guaranteed fit-error bound :math:`\|\hat r - r\|_\infty` (>= 0).
    fraction : float
        :math:`f` in (0, 1].
    """
    return min(rho - epsilon, fraction * rho)


# ---------------------------------------------------------------------------- error bound
def fit_error_bound(
    poly: PathPolynomial,
    s: np.ndarray,
    samples: np.ndarray,
    *,
    per_unit: int = ERROR_GRID_PER_UNIT,
    margin: float | None = None,
    max_points: int = 20_000,
) -> float:
    r"""Guaranteed upper bound of :math:`\max_{s \in [0, N]} \|\hat r(s) - r(s)\|`.

    :math:`r` is the polyline through ``samples`` at ``s``.  The deviation
    :math:`g(s) = \|\hat r(s) - r(s)\|` is evaluated on a uniform grid of spacing
    :math:`h \le 1/\text{per\_unit}`; :math:`g` is Lipschitz with constant
    :math:`L = L_{\hat r} + L_r`, where :math:`L_r` is the largest speed of the polyline
    (``dp_max`` for an integrated path) and :math:`L_{\hat r} \ge \max\|\hat r'\|` is the
    smaller of the Markov coefficient bound and
    :math:`\max_{grid}\|\hat r'\| + \tfrac h2 \max\|\hat r''\|`.  On a grid interval
    :math:`[a, b]`, :math:`g \le \min(g_a + L(s-a), g_b + L(b-s)) \le (g_a + g_b + L h)/2`, so

    .. math:: \epsilon = \max_j \tfrac12 (g_j + g_{j+1} + L h) \ge \sup_{[0,N]} g.

    With ``margin`` given, the grid is refined (once, up to ``max_points``) until the
    Lipschitz term :math:`Lh/2` is at most ``margin``, so a small tunnel (small rho) is not
    eaten by the discretisation margin.
    """
    N = poly.N
    n = max(math.ceil(per_unit * N) + 1, 3)
    s = np.ascontiguousarray(s, dtype=float)
    samples = np.ascontiguousarray(samples, dtype=float)
    d1, d2 = poly.derivative_bounds()
    eps, L = _error_bound_kernel(poly.r0, poly.a, poly._dcoef, N, s, samples, n, d1, d2)
    if margin is not None and margin > 0 and 0.5 * L * N / (n - 1) > margin and n < max_points:
        n = min(max_points, math.ceil(0.5 * L * N / margin) + 1)
        eps, L = _error_bound_kernel(poly.r0, poly.a, poly._dcoef, N, s, samples, n, d1, d2)
    return eps * (1.0 + 1e-12) + 1e-15


# ------------------------------------------------------------------------------ integration
@kernel
def _integrate(x, y, s, ds, gx, gy, dp_max, N, ds0, ds_min, max_attempts,
               vx, vy, ang, off, xr, rad, crep, inv_react, margin):
    """Adaptive Euler integration of dr/ds = dp_max * eta_bar(r) with clear segments.

    Returns (points (k, 3) of x, y, s after the start, code, ds): code 0 = reached s = N,
    1 = reached rg, 2 = step-size floor / stagnation, 3 = attempt budget used (call again).
    """
    out = np.empty((max_attempts, 3))
    k = 0
    code = 3
    px = 0.0  # the field direction of the last step taken (none yet)
    py = 0.0
    fresh = False  # (ex, ey) is the field at (x, y): kept while a step is halved
    ex = ey = 0.0
    # the segment tests' Gamma of each obstacle at (x, y) and at a step's end: a halved step
    # starts at the same point, a step taken at the last one's end (segment_clear_carry)
    ga, ea, ha, gb, eb, hb = carry_buffers(xr.shape[0])
    for _ in range(max_attempts):
        if s >= N:
            code = 0
            break
        dgx = gx - x
        dgy = gy - y
        dg = math.hypot(dgx, dgy)
        if dg <= 1e-12:
            code = 1
            break
        last = N - s <= ds
        h = N - s if last else ds
        near = dp_max * h >= dg  # the goal is within reach: go straight to it if clear
        if near:
            straight = segment_clear_carry(x, y, gx, gy, ga, ea, ha, gb, eb, hb, vx, vy, ang,
                                           off, xr, rad, margin)
        else:
            if not fresh:  # (a halved step starts at the same point: the same field)
                ex, ey = field_point(x, y, gx, gy, vx, vy, ang, off, xr, crep, inv_react, True)
                fresh = True
            if ex == 0.0 and ey == 0.0:
                code = 2
                break
            # The field turned back (more than 90 degrees since the last step) with the goal
            # in sight within the rest of the horizon: straight to it as well.  Beside a goal
            # near a large obstacle the field is almost tangential (lambda_r = 1 - 1/Gamma ~ 0
            # at Gamma ~ 1) and its Euler steps zigzag across the ray to the goal instead of
            # approaching it (docs/design/liveness.md, "Rooms and doorways").
            straight = (px * ex + py * ey < 0.0 and dp_max * (N - s) >= dg
                        and segment_clear_carry(x, y, gx, gy, ga, ea, ha, gb, eb, hb, vx, vy,
                                                ang, off, xr, rad, margin))
        if straight:
            x = gx
            y = gy
            s = min(s + dg / dp_max, N)
            out[k, 0] = x
            out[k, 1] = y
            out[k, 2] = s
            k += 1
            code = 1
            break
        if not near:
            nx = x + dp_max * h * ex
            ny = y + dp_max * h * ey
            if segment_clear_carry(x, y, nx, ny, ga, ea, ha, gb, eb, hb, vx, vy, ang, off, xr,
                                   rad, margin):
                x = nx
                y = ny
                fresh = False
                ga, gb = gb, ga
                ea, eb = eb, ea
                ha, hb = hb, ha
                s = N if last else s + h
                out[k, 0] = x
                out[k, 1] = y
                out[k, 2] = s
                k += 1
                ds = min(2.0 * ds, ds0)
                px = ex
                py = ey
                continue
        ds = 0.5 * h
        if ds < ds_min:
            code = 2
            break
    return out[:k].copy(), code, ds


# ------------------------------------------------------------------------------ public API
def _vec2(v: Any, name: str) -> np.ndarray:
    return check_point(v, name, InvalidParameterError)


def _head(value: float | bool, a: np.ndarray) -> np.ndarray:
    """``np.r_[value, a]`` for a 1-D array, without ``np.r_``'s parsing."""
    return np.concatenate(([value], a))


def _strictly_increasing(s: np.ndarray, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    keep = _head(True, s[1:] - s[:-1] > 1e-12)
    return s[keep], pts[keep]


def _buffered(pw: PackedWorld, previous: Any, r0: np.ndarray, p: np.ndarray, rho: float,
              dp_max: float, rg: np.ndarray, crep: float, reactivity: float,
              min_cos: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Shifted previous path (points and arc-length s), or None when it cannot be reused.

    Reused when every segment of the previous polyline is clear of the current star world, it
    passes within rho of the robot position p, and the segment from r0 to its nearest point q
    is clear; the new path is r0 -> q -> the rest of the previous path.  Beyond the paper, the
    reused segments must also still follow the *current* field (cosine between each segment
    and the field at its start >= ``min_cos``): a moving obstacle can change the field so that
    a still-clear old path leads the wrong way (e.g. into a corridor that is being blocked).
    """
    P = np.asarray(getattr(previous, "samples", None), dtype=float)
    if P.ndim != 2 or P.shape[0] < 2 or P.shape[1] != 2 or not np.all(np.isfinite(P)):
        return None
    seglen = np.hypot(P[1:, 0] - P[:-1, 0], P[1:, 1] - P[:-1, 1])
    P = P[_head(True, seglen > 1e-12)]
    if P.shape[0] < 2:
        return None
    if not polyline_clear_kernel(P, pw.vx, pw.vy, pw.ang, pw.off, pw.xr, pw.rad, 1e-12):
        return None  # (every segment tested as segments_clear tests it, stopping at a hit)
    A, B = P[:-1], P[1:]
    E = B - A
    ee = np.einsum("ij,ij->i", E, E)

    def nearest(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = np.clip(np.einsum("ij,ij->i", q - A, E) / ee, 0.0, 1.0)
        X = A + t[:, None] * E
        return np.hypot(X[:, 0] - q[0], X[:, 1] - q[1]), X

    dp, _ = nearest(p)
    if dp.min() > rho:
        return None
    d0, X0 = nearest(r0)
    j = int(np.argmin(d0))
    q = X0[j]
    if not segments_clear(pw, r0[None], q[None])[0]:
        return None
    pts = np.vstack([r0, q, P[j + 1:]])
    seg = np.hypot(pts[1:, 0] - pts[:-1, 0], pts[1:, 1] - pts[:-1, 1])
    pts = pts[_head(True, seg > 1e-12)]
    seg = seg[seg > 1e-12]
    if min_cos > -1.0 and pts.shape[0] > 2:
        # the field must agree with every reused segment at its start, and must not have
        # turned back at its end (the integration continues from the last end point: a
        # reversed field there folds the path into a hairpin that the MPC "follows" while
        # standing still).  At rg the field vanishes, so an end point at rg is not checked.
        # (the field once per point: segment k starts at point k + 1 and ends at point k + 2)
        dirs = (pts[2:] - pts[1:-1]) / seg[1:, None]
        ends = pts[2:]
        at_goal = np.hypot(ends[:, 0] - rg[0], ends[:, 1] - rg[1]) <= 1e-9
        eta = field_batch(pts[1:], rg[0], rg[1], pw.vx, pw.vy, pw.ang, pw.off, pw.xr, crep,
                          1.0 / reactivity, True)
        c_start = np.einsum("ij,ij->i", eta[:-1], dirs)
        c_end = np.einsum("ij,ij->i", eta[1:][~at_goal], dirs[~at_goal])
        if np.min(c_start) < min_cos or (c_end.size and np.min(c_end) < min(min_cos, 0.0)):
            return None
    s = _head(0.0, np.cumsum(seg)) / dp_max
    return pts, s


@kernel
def _first_turn_back(d, length, window, min_len, cos_max):
    """(l, m) of the first hairpin of :func:`_cut_hairpin` (earliest m, then the latest l),
    or (-1, -1): segments d[l], d[m], l < m, both at least ``min_len`` long, at most
    ``window`` of arc between them, the cosine of their angle below ``cos_max``."""
    n = d.shape[0]
    for m in range(1, n):
        if length[m] < min_len:
            continue
        between = 0.0
        for l in range(m - 1, -1, -1):
            if between > window:
                break
            if length[l] >= min_len and (d[l, 0] * d[m, 0] + d[l, 1] * d[m, 1]
                                         < cos_max * length[l] * length[m]):
                return l, m
            between += length[l]
    return -1, -1


def _cut_hairpin(pw: PackedWorld, pts: np.ndarray, window: float) -> np.ndarray | None:
    r"""The polyline with its first hairpin cut off by a clear chord, or None (no cut).

    A hairpin is a turn back within a short arc: segments :math:`l < m` whose directions
    differ by more than ``HAIRPIN_ANGLE`` (90 degrees), each at least
    ``HAIRPIN_MIN_SEGMENT * window`` long, with at most ``window`` of arc length between
    them.  The field led into a pocket of a star obstacle (a concave notch between two lobes)
    and out along its other wall.  The tunnel of such a path is degenerate: its return leg
    passes within :math:`e_{max}` of the robot, so the MPC collects progress s without
    moving, and a standing unicycle facing into the pocket sees no gain in turning (the
    "stand now" plan is optimal; docs/design/liveness.md, mechanism 10).

    The chord :math:`[r_i, r_k]`, :math:`i \le l + 1 \le m \le k`, :math:`k \ge i + 2`,
    replaces the vertices between: :math:`i` the earliest vertex at most ``window`` before
    the turn that has a chord, :math:`k` the first vertex from which the path goes on
    forwards, :math:`(r_k - r_i)\cdot(r_{k+1} - r_k) \ge 0` and (for :math:`i > 0`)
    :math:`(r_k - r_i)\cdot(r_i - r_{i-1}) \ge 0`, so the cut removes the pocket and
    little else.  A chord counts only when it is clear of the star world by the test every
    path segment passes (:func:`tunnelqp.field.segments_clear`): the cut path is a polyline
    in :math:`\mathcal F^*` like the integrated one, and the fit, the tunnel and the
    certificate apply to it unchanged.
    """
    seg = np.diff(pts, axis=0)
    pts = pts[np.r_[True, np.hypot(seg[:, 0], seg[:, 1]) > 1e-12]]
    d = np.diff(pts, axis=0)
    n = d.shape[0]
    if n < 2:
        return None
    length = np.hypot(d[:, 0], d[:, 1])
    l, m = _first_turn_back(d, length, window, HAIRPIN_MIN_SEGMENT * window,
                            math.cos(HAIRPIN_ANGLE))
    if m < 0:
        return None
    arc = np.r_[0.0, np.cumsum(length)]  # arc length at each vertex
    nxt = np.vstack([d, np.zeros((1, 2))])  # the segment after each vertex (none at the end)
    for i in range(int(np.searchsorted(arc, arc[l + 1] - window)), l + 2):
        ks = np.arange(max(m, i + 2), pts.shape[0])
        chord = pts[ks] - pts[i]
        on = np.einsum("ij,ij->i", chord, nxt[ks]) >= 0.0
        if i > 0:
            on &= chord @ d[i - 1] >= 0.0
        cand = ks[on]
        if cand.size == 0:
            continue
        ok = np.flatnonzero(segments_clear(pw, np.repeat(pts[i][None], cand.size, axis=0),
                                           pts[cand]))
        if ok.size:
            return np.vstack([pts[:i + 1], pts[int(cand[ok[0]]):]])
    return None


def _cut(s: np.ndarray, pts: np.ndarray, s_cut: float) -> tuple[np.ndarray, np.ndarray]:
    """The polyline restricted to [0, s_cut] (end point interpolated)."""
    keep = s < s_cut
    end = _polyline(s, pts, s_cut)
    return np.append(s[keep], s_cut), np.vstack([pts[keep], end])


def _fit(s: np.ndarray, pts: np.ndarray, r0: np.ndarray, N: float, degree: int,
         per_unit: int, margin: float) -> tuple[PathPolynomial, float]:
    n_fit = max(math.ceil(per_unit * N) + 1, 2 * degree + 1)
    sf = np.linspace(0.0, N, n_fit)
    y = _polyline_eval(s, pts, sf) - r0
    poly = PathPolynomial.from_factored(r0, _design_pinv(n_fit, degree) @ y, N)
    return poly, fit_error_bound(poly, s, pts, margin=margin)


def _integrate_from(pw: PackedWorld, pts: np.ndarray, sv: np.ndarray, rg: np.ndarray,
                    dp_max: float, N: float, crep: float, reactivity: float, budget: float,
                    tic: float, ds: float, ds_min: float) -> tuple[np.ndarray, np.ndarray, str]:
    """Continue the polyline (pts, sv) by integrating the field up to s = N; pad to N."""
    code = 0 if sv[-1] >= N else 3
    if np.hypot(*(pts[-1] - rg)) <= 1e-12:
        code = 1
    chunks = [np.column_stack((pts, sv))]
    x, y, s, h = pts[-1, 0], pts[-1, 1], sv[-1], ds
    first = True
    while code == 3:
        # at least one chunk is always integrated (so a cold JIT compile does not truncate)
        if not first and clock_now() - tic > budget:
            break
        first = False
        out, code, h = _integrate(x, y, s, h, rg[0], rg[1], dp_max, N, ds, ds_min, 64,
                                  pw.vx, pw.vy, pw.ang, pw.off, pw.xr, pw.rad, crep,
                                  1.0 / reactivity, 1e-12)
        if out.shape[0]:
            chunks.append(out)
            x, y, s = out[-1, 0], out[-1, 1], out[-1, 2]
    data = np.vstack(chunks) if len(chunks) > 1 else chunks[0]
    sv, pts = _strictly_increasing(data[:, 2], data[:, :2])
    status = {0: PathStatus.COMPLETE, 1: PathStatus.CONVERGED, 2: PathStatus.TRUNCATED,
              3: PathStatus.TRUNCATED}[code]
    if sv[-1] < N:
        sv = np.append(sv, N)
        pts = np.vstack([pts, pts[-1]])
    sv[-1] = N
    return sv, pts, status


def integrate_path(
    world: Any,
    r0: Any,
    rg: Any,
    *,
    dp_max: float,
    N: float,
    crep: float = 1.0,
    reactivity: float = 1.0,
    budget: float = 0.005,
    ds: float = 0.25,
    ds_min: float = 1e-7,
) -> tuple[np.ndarray, np.ndarray, str]:
    r"""Only the integration step of :func:`reference_path` (no buffering, no fit).

    Returns
    -------
    s : ndarray, shape (m,)
        Increasing, from 0 to N.
    samples : ndarray, shape (m, 2)
        Polyline points; no segment meets a star obstacle.
    status : PathStatus
        ``"complete"``, ``"converged"`` or ``"truncated"``.
    """
    tic = clock_now()
    pw = pack_world(world)
    r0 = _vec2(r0, "r0")
    rg = _vec2(rg, "rg")
    for name, v in (("dp_max", dp_max), ("N", N), ("budget", budget), ("ds", ds),
                    ("ds_min", ds_min)):
        if not np.isfinite(v) or v <= 0:
            raise InvalidParameterError(f"integrate_path: {name}={v!r} must be finite and > 0")
    return _integrate_from(pw, r0[None].copy(), np.zeros(1), rg, float(dp_max), float(N),
                           float(crep), float(reactivity), float(budget), tic, float(ds),
                           float(ds_min))


def reference_path(
    world: Any,
    r0: Any,
    rg: Any,
    *,
    dp_max: float,
    N: float,
    degree: int = 10,
    crep: float = 1.0,
    reactivity: float = 1.0,
    budget: float = 0.005,
    previous: ReferencePath | None = None,
    p: Any = None,
    rho: float | None = None,
    ds: float = 0.25,
    ds_min: float = 1e-7,
    buffer_angle: float = math.pi / 6,
    e_min: float = 0.0,
    cut_hairpins: bool = True,
    goal_chord: bool = False,
) -> ReferencePath:
    r"""Receding-horizon reference path with polynomial approximation and error bound.

    Integrates :math:`dr/ds = \Delta p_{max}\,\bar\eta(r)` (paper eq. (9)) from
    :math:`r(0) = r_0` by explicit Euler steps :math:`r_{j+1} = r_j + \Delta p_{max} h_j
    \bar\eta(r_j)`, :math:`h_j \le` ``ds`` :math:`\le 1`, halving :math:`h_j` while the
    *segment* :math:`[r_j, r_{j+1}]` meets a star obstacle and doubling it back afterwards.  The
    last step is shortened onto :math:`r_g` (straight, if that segment is clear); the rest of
    :math:`[0, N]` is padded with the end point.  :math:`s` is arc length over
    :math:`\Delta p_{max}`.

    Reference buffering (paper section V): with ``previous`` and the robot position ``p``, the
    previous path is reused (shifted to start at :math:`r_0`) when it is still clear of the
    current star world and passes within :math:`\rho` of ``p``; integration continues from its
    end.

    The path is fitted by :class:`PathPolynomial` (``degree``, fit samples at
    ``FIT_SAMPLES_PER_UNIT`` per unit of s) and ``epsilon`` is the guaranteed error bound of
    :func:`fit_error_bound`; :math:`e_{max} = \rho - \epsilon`.  If
    :math:`e_{max} < \max(0.6\rho, e_{min})` the fit is redone with more samples, then lower
    degrees, and as a
    last resort the path is shortened (cut at :math:`s' < N` and padded) until it passes;
    ``fit_status`` and ``status`` say what happened.

    Parameters
    ----------
    world : StarWorld or PackedWorld
        Star world; its ``rho`` is used unless ``rho`` is given.
    r0, rg : array_like, shape (2,)
        Start and goal of the path (outside every star obstacle; a start inside one yields a
        constant path, status ``"truncated"``).
    dp_max : float
        :math:`\Delta p_{max} > 0`.
    N : float
        Horizon of :math:`s`.
    budget : float
        Wall-time budget of the stage [s].  On overrun the integration stops and the path is
        padded (status ``"truncated"``; at least one chunk of 64 steps is always integrated);
        a fit that misses its error target tries no further degrees and goes to the
        shortening, whose cuts also stop at the budget with the exact constant path
        :math:`r(s) = r_0` (status ``"shortened"``).  A single fit is not interrupted.
    buffer_angle : float
        Largest angle between a reused segment and the current field (``pi`` disables the
        check, giving the paper's rule).
    e_min : float
        Smallest acceptable :math:`e_{max}`, in :math:`[0, \rho]`.  The controller passes
        :math:`\|r_0 - p\|`, so that the MPC's trivial solution is feasible in the tunnel
        (the constant path :math:`r(s) = r_0`, the last resort, has :math:`\epsilon = 0`).
    cut_hairpins : bool
        Cut off each place where the integrated path turns back into itself by a clear chord
        (at most ``MAX_HAIRPIN_CUTS``; :func:`_cut_hairpin`, ``hairpins`` in the result);
        False gives the paper's field path.
    goal_chord : bool
        When the field path does not reach ``rg`` by :math:`s = N` but the chord
        :math:`[r_0, r_g]` is shorter than :math:`N\,\Delta p_{max}` and clear of the star
        world (:func:`tunnelqp.field.segments_clear`, the test of every path segment), the
        path is the chord, padded at ``rg`` (status ``"converged"``).  Beside a star obstacle
        the field's tangential amplification can carry the path past a goal that is in plain
        sight and back to it, longer than the horizon: the robot followed it at speed past the
        goal and returned, with no arrival cost, which needs a path ending at the goal
        (docs/design/liveness.md, mechanism 23).  False gives the paper's field path.

    Returns
    -------
    ReferencePath
    """
    tic = clock_now()
    pw = pack_world(world)
    r0 = _vec2(r0, "r0")
    rg = _vec2(rg, "rg")
    if rho is None:
        rho = getattr(world, "rho", None)
        if rho is None:
            raise InvalidParameterError("reference_path: pass rho= when world is a PackedWorld")
    rho = float(rho)
    for name, v in (("dp_max", dp_max), ("N", N), ("rho", rho), ("budget", budget), ("ds", ds),
                    ("ds_min", ds_min)):
        if not np.isfinite(v) or v <= 0:
            raise InvalidParameterError(f"reference_path: {name}={v!r} must be finite and > 0")
    if not (np.isfinite(e_min) and 0.0 <= e_min <= rho):
        raise InvalidParameterError(f"reference_path: e_min={e_min!r} must lie in [0, rho={rho}]")
    if ds > 1:
        raise InvalidParameterError(f"reference_path: ds={ds!r} must be <= 1")
    if isinstance(degree, bool) or int(degree) != degree or degree < 1:
        raise InvalidParameterError(f"reference_path: degree={degree!r} must be an int >= 1")
    degree = int(degree)
    dp_max = float(dp_max)
    N = float(N)
    if not np.isfinite(crep) or crep < 0 or not np.isfinite(reactivity) or reactivity <= 0:
        raise InvalidParameterError(
            f"reference_path: crep={crep!r} must be >= 0 and reactivity={reactivity!r} > 0"
        )
    timings: dict[str, float] = {}

    # ---- buffering
    reused = False
    pts = r0[None].copy()
    sv = np.zeros(1)
    if previous is not None and p is not None:
        buf = _buffered(pw, previous, r0, _vec2(p, "p"), rho, dp_max, rg, float(crep),
                        float(reactivity), math.cos(buffer_angle))
        if buf is not None:
            pts, sv = buf
            reused = True
            if sv[-1] >= N:
                sv, pts = _cut(sv, pts, N)
    timings["buffer"] = clock_now() - tic

    # ---- integration
    t0 = clock_now()
    hairpins = 0
    sv, pts, status = _integrate_from(pw, pts, sv, rg, dp_max, N, float(crep), float(reactivity),
                                      budget, tic, float(ds), float(ds_min))
    if cut_hairpins:
        for _ in range(MAX_HAIRPIN_CUTS):
            cut = _cut_hairpin(pw, pts, HAIRPIN_WINDOW * rho)
            if cut is None:
                break
            # the chord shortened the path: arc length again, then integrate on to s = N
            seg = np.hypot(np.diff(cut[:, 0]), np.diff(cut[:, 1]))
            cut = cut[np.r_[True, seg > 1e-12]]
            sc = np.r_[0.0, np.cumsum(seg[seg > 1e-12])] / dp_max
            if sc[-1] >= N:
                sc, cut = _cut(sc, cut, N)
            sv, pts, status = _integrate_from(pw, cut, sc, rg, dp_max, N, float(crep),
                                              float(reactivity), budget, tic, float(ds),
                                              float(ds_min))
            hairpins += 1
    if goal_chord and status != PathStatus.CONVERGED:
        chord = float(np.hypot(*(rg - r0)))
        if 1e-12 < chord < N * dp_max and segments_clear(pw, r0[None], rg[None])[0]:
            sv, pts, status = _integrate_from(pw, np.vstack([r0, rg]),
                                              np.array([0.0, chord / dp_max]), rg, dp_max, N,
                                              float(crep), float(reactivity), budget, tic,
                                              float(ds), float(ds_min))
    timings["integrate"] = clock_now() - t0

    # ---- fit with a guaranteed error bound
    t0 = clock_now()
    target = max(E_MAX_FRACTION * rho, float(e_min))
    margin = 0.05 * rho  # discretisation share of epsilon (grid refined when needed)
    fit_status = "ok"
    # A path that reaches rg at s_g < N is fitted on [0, s_g] (floor MIN_FIT_DOMAIN): over
    # [0, N] the kink at rg puts an error of up to epsilon into r_hat near the goal, and the MPC
    # steers to r_hat(N) instead of rg (docs/design/world.md, "Path fit domains").
    n_fit = N
    if status == "converged" and sv.size > 1 and sv[-2] < N:
        n_fit = min(N, max(float(sv[-2]), MIN_FIT_DOMAIN))
    sv_fit, pts_fit = (sv, pts) if n_fit >= N else _cut(sv, pts, n_fit)
    poly, eps = _fit(sv_fit, pts_fit, r0, n_fit, degree, FIT_SAMPLES_PER_UNIT, margin)
    if rho - eps < target:
        best = (eps, poly, degree)
        candidates = [(degree, 4 * FIT_SAMPLES_PER_UNIT)]
        candidates += [(d, 4 * FIT_SAMPLES_PER_UNIT) for d in range(degree - 2, 2, -2)]
        for d, per_unit in candidates:
            if clock_now() - tic > budget:
                break  # budget spent: shorten (below), which ends at the exact constant path
            pl, e = _fit(sv_fit, pts_fit, r0, n_fit, d, per_unit, margin)
            if e < best[0]:
                best = (e, pl, d)
            if rho - e >= target:
                break
        eps, poly, deg_used = best
        if rho - eps >= target:
            fit_status = "more_samples" if deg_used == degree else f"degree={deg_used}"
        else:
            s_cut = n_fit
            while rho - eps < target:
                s_cut *= 0.7
                # a path shorter than 1/20 of a step is no better than none, and the cuts
                # stop when the budget is spent: the constant path r(s) = r0 is exact
                if s_cut < MIN_FIT_DOMAIN or clock_now() - tic > budget:
                    s_cut = 0.0
                if s_cut == 0.0:
                    sv, pts = np.array([0.0, N]), np.vstack([r0, r0])
                    poly = PathPolynomial.from_factored(r0, np.zeros((degree, 2)), N)
                    eps = fit_error_bound(poly, sv, pts)
                    break
                # fitted on its own domain [0, s_cut]: a padded fit over [0, N] has a kink
                # whose error does not shrink with rho (docs/design/world.md)
                sc, pc = _cut(sv, pts, s_cut)
                poly, eps = _fit(sc, pc, r0, s_cut, degree, 4 * FIT_SAMPLES_PER_UNIT, margin)
                if rho - eps >= target:
                    sv, pts = np.r_[sc, N], np.vstack([pc, pc[-1]])
            fit_status = "shortened"
            status = PathStatus.SHORTENED
    timings["fit"] = clock_now() - t0
    timings["total"] = clock_now() - tic
    return ReferencePath(
        samples=pts,
        s=sv,
        poly=poly,
        epsilon=float(eps),
        rho=rho,
        e_max=tunnel_radius(rho, float(eps)),
        N=N,
        status=status,
        reused=reused,
        degree=poly.degree,
        timings=timings,
        fit_status=fit_status,
        hairpins=hairpins,
    )


# ------------------------------------------------------------------------------ warm-up
def warm_up() -> None:
    """Load (or compile once) the field and path kernels: a fresh and a buffered path around
    one square.  :class:`~tunnelqp.controller.TunnelController` does the equivalent in its own
    warm-up steps; this is for callers that use :func:`reference_path` directly."""
    sq = [StarObstacle(shapely.box(1.0, -0.5, 2.0, 0.5), np.array([1.5, 0.0]), (0,))]
    r0, rg = np.array([0.0, 0.0]), np.array([3.0, 0.2])
    rp = reference_path(sq, r0, rg, dp_max=0.3, N=5.0, rho=0.3, budget=10.0)
    p = np.array([0.1, 0.0])
    reference_path(sq, p, rg, dp_max=0.3, N=5.0, rho=0.3, budget=10.0, previous=rp, p=p)
