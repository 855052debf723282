r"""Validation of 2-D points given by callers (one place for the message and the error type)."""

from __future__ import annotations

import numpy as np

from tunnelqp.errors import InvalidParameterError


def as_point(value, what: str, error: type[Exception] = ValueError) -> np.ndarray:
    """``value`` as a finite float array of shape (2,), else ``error`` naming ``what``.

    The one validator of an (x, y) input (positions, goals, centres, axes); callers pass the
    :class:`tunnelqp.TunnelQPError` subclass that fits (obstacle, robot, parameter).
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{what} must be a finite (x, y) pair, got {value!r}") from None
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise error(f"{what} must be a finite (x, y) pair, got {value!r}")
    return arr


def finite_point(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.shape != (2,) or not np.isfinite(a).all():
        raise InvalidParameterError(f"{name} must be a finite 2-vector, got {x!r}")
    return a
