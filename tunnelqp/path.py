r"""Receding-horizon reference path: integration of the guiding field, buffering, polynomial fit.

The path :math:`r(s), s \in [0, N]` solves :math:`dr/ds = \Delta p_{max}\,\bar\eta(r)`,
:math:`r(0) = r_0` (paper eq. (8)-(9)), integrated so that no segment of the polyline touches a
star obstacle.  It is approximated by a polynomial :math:`\hat r(s)` with :math:`\hat r(0) = r_0`
exactly, and the approximation error
:math:`\epsilon \ge \max_{s \in [0, N]} \|\hat r(s) - r(s)\|` is a *guaranteed* bound (dense grid
plus a Lipschitz margin), so the tunnel radius :math:`e_{max} = \rho - \epsilon` is safe.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.polynomial import chebyshev as C

from tunnelqp.errors import InvalidParameterError

__all__ = ["PathPolynomial", "ReferencePath"]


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
        dcoef = C.chebder(coef, 1, scl=scale) if coef.shape[0] > 1 else np.zeros((1, 2))
        ddcoef = C.chebder(dcoef, 1, scl=scale) if dcoef.shape[0] > 1 else np.zeros((1, 2))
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
        if weights is None and s.size >= 2 and np.allclose(
            s, np.linspace(0.0, N, s.size), rtol=0, atol=1e-12 * N
        ):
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
        s_arr = np.asarray(s, dtype=float)
        return 2.0 * s_arr / self.N - 1.0, s_arr.ndim == 0

    def __call__(self, s: Any) -> np.ndarray:
        r"""Evaluate :math:`\hat r(s)`: scalar ``s`` -> ``(2,)``, array ``(m,)`` -> ``(m, 2)``."""
        x, scalar = self._x(s)
        q = C.chebval(x, self.a)  # shape (2,) + x.shape
        out = self.r0.reshape((2,) + (1,) * x.ndim) + (x + 1.0) * q
        return out if scalar else np.moveaxis(out, 0, -1)

    def derivative(self, s: Any) -> np.ndarray:
        r""":math:`d\hat r/ds`: scalar -> ``(2,)``, array ``(m,)`` -> ``(m, 2)``."""
        x, scalar = self._x(s)
        out = C.chebval(x, self._dcoef)
        return out if scalar else np.moveaxis(out, 0, -1)

    def second_derivative(self, s: Any) -> np.ndarray:
        r""":math:`d^2\hat r/ds^2`: scalar -> ``(2,)``, array ``(m,)`` -> ``(m, 2)``."""
        x, scalar = self._x(s)
        out = C.chebval(x, self._ddcoef)
        return out if scalar else np.moveaxis(out, 0, -1)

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
        :math:`\hat r(s)` with :math:`\hat r(0) = r_0` exactly.
    epsilon : float
        Guaranteed upper bound of :math:`\max_{s\in[0,N]} \|\hat r(s) - r(s)\|`.
    rho : float
        Clearance of the path from the obstacles.
    e_max : float
        Tunnel radius ``rho - epsilon``.
    N : float
        Horizon of the path coordinate.
    status : str
        ``"complete"``, ``"converged"`` (reached rg, padded), ``"truncated"`` (budget or
        step-size floor; padded with the last point), ``"shortened"`` (cut so the fit error
        leaves ``e_max >= 0.6 rho``; padded).
    reused : bool
        True when the previous path was buffered (shifted and extended).
    timings : dict of str to float
        Wall time in seconds per phase (``integrate``, ``fit``, ...).
    """

    samples: np.ndarray
    s: np.ndarray
    poly: Any
    epsilon: float
    rho: float
    e_max: float
    N: float
    status: str = "complete"
    reused: bool = False
    degree: int = 10
    timings: dict[str, float] = field(default_factory=dict)
