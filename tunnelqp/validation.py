r"""The input contract: validators of everything a user hands to a controller or the simulator.

Malformed input raises a :class:`~tunnelqp.errors.TunnelQPError` subclass whose message names
the item (``obstacles[3]``, ``goal``, ``unicycle robot: state``, ``t``) and the problem; it is
never turned into a fallback.  Only run-time degradations (a budget overrun, a solver failure)
are fallbacks.  This module is the one owner of those checks: the controllers, the simulator,
the workspace stage and the obstacle and robot models call it.

Cost.  The obstacle check is vectorised over the whole list (``shapely.is_valid``, one
``get_coordinates`` and ``np.isfinite``); a geometry already validated in an earlier call can be
skipped (``known``) because shapely 2 geometries are immutable, and :class:`ObstacleChecker`
keeps that identity cache between the steps of a controller, so a static obstacle that the
caller passes as the same object every step is checked once.  The geometries of the last list
that passed in full are remembered as well (by identity, :func:`check_obstacles`): the
controller's searches after the MPC (the car's turn, arrival and give-way, the escapes) read
the obstacles of the step again, which its own check has just validated.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import shapely

from tunnelqp.errors import (
    InvalidObstacleError,
    InvalidParameterError,
    InvalidRobotError,
    InvalidTimeError,
)

__all__ = [
    "ObstacleChecker",
    "check_obstacles",
    "check_point",
    "check_polygons",
    "check_time",
    "check_vector",
    "same_items",
]

#: shapely type ids of the accepted obstacle geometries (Polygon, MultiPolygon).
_POLYGONAL = (3, 6)
#: The geometries of the last list that passed every check of :func:`check_obstacles` (or an
#: :class:`ObstacleChecker` call): a copy of its array and, once asked (:func:`_vouched`), the
#: dict ``id -> geometry`` of its items.  Each item is held, so its id stays its own while it
#: is here, and shapely 2 geometries are immutable: one of these passed and still passes.
#: Replaced whole (one assignment of a tuple: a concurrent reader sees an old or a new pair,
#: every item of either was validated, and ``is`` confirms each hit).
_LAST_VALID: tuple[np.ndarray, dict[int, Any] | None] = (np.empty(0, dtype=object), None)


def _vouch(arr: np.ndarray) -> None:
    """Remember the geometries of ``arr``, which passed every check (:data:`_LAST_VALID`; a
    copy, ~0.5 us: the dict is made only when a later call asks)."""
    global _LAST_VALID
    _LAST_VALID = (arr.copy(), None)


def _vouched(arr: np.ndarray) -> bool:
    """Whether every item of ``arr`` is one of the geometries of :data:`_LAST_VALID`."""
    global _LAST_VALID
    held, seen = _LAST_VALID
    if seen is None:
        seen = {id(g): g for g in held.tolist()}
        _LAST_VALID = (held, seen)
    return all(g is not None and seen.get(id(g)) is g for g in arr.tolist())


def check_point(value: Any, what: str, error: type[Exception] = InvalidParameterError
                ) -> np.ndarray:
    """``value`` as a finite float array of shape (2,), else ``error`` naming ``what``.

    The one validator of an (x, y) input (positions, goals, centres, axes); callers pass the
    :class:`~tunnelqp.errors.TunnelQPError` subclass that fits (obstacle, robot, parameter).
    The result is a new array (never a view of ``value``).
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{what} must be a finite (x, y) pair, got {value!r}") from None
    if arr.shape != (2,):
        raise error(f"{what} must be a finite (x, y) pair, got shape {arr.shape}: {value!r}")
    if not (math.isfinite(arr[0]) and math.isfinite(arr[1])):
        raise error(f"{what} must be a finite (x, y) pair, got {value!r}")
    return arr


def check_vector(value: Any, what: str, n: int, names: Sequence[str] = (),
                 error: type[Exception] = InvalidRobotError) -> np.ndarray:
    """``value`` as a finite float array of shape ``(n,)`` (a new array), else ``error``.

    ``names`` (the entries' names, e.g. a robot's state names) go into the message.
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{what} {value!r} is not numeric") from None
    if arr.shape != (n,):
        named = f" ({', '.join(names)})" if names else ""
        raise error(f"{what} must have shape ({n},){named}, got shape {arr.shape}")
    if not all(map(math.isfinite, arr.tolist())):  # a handful of floats: faster than numpy
        bad = [names[i] if i < len(names) else str(i) for i in np.flatnonzero(~np.isfinite(arr))]
        raise error(f"{what} {arr} is not finite (entry {', '.join(bad)})")
    return arr


def check_time(t: Any, previous: float | None = None, what: str = "t") -> float:
    """``t`` as a finite float; with ``previous``, also not earlier than it.

    Raises
    ------
    InvalidTimeError
        Not a real number, not finite, or earlier than ``previous`` (time went backwards
        between two steps without a ``reset()``).
    """
    if isinstance(t, bool) or not isinstance(t, (int, float, np.integer, np.floating)):
        raise InvalidTimeError(f"{what} must be a number, got {t!r}")
    t = float(t)
    if not math.isfinite(t):
        raise InvalidTimeError(f"{what} must be finite, got {t!r}")
    if previous is not None and t < previous:
        raise InvalidTimeError(
            f"{what}={t!r} is earlier than the previous step's {what}={previous!r}: time went "
            "backwards (call reset() to start a new run)")
    return t


def _describe(item: Any) -> str:
    if item is None:
        return "None"
    if isinstance(item, shapely.Geometry):
        return "an empty geometry" if item.is_empty else f"a {item.geom_type}"
    return f"a {type(item).__name__}"


def _as_geometries(obstacles: Any, t: float, what: str) -> np.ndarray:
    """The container check and ``at(t)`` evaluation: an object array of the items' geometries."""
    if obstacles is None:
        raise InvalidObstacleError(f"{what} is None: expected a list of polygons (or [])")
    if isinstance(obstacles, shapely.Geometry):
        raise InvalidObstacleError(
            f"{what} is a single {obstacles.geom_type}: expected a list of polygons "
            f"(wrap it: [{obstacles.geom_type.lower()}])")
    if isinstance(obstacles, (str, bytes)) or not isinstance(obstacles, (Sequence, np.ndarray)):
        raise InvalidObstacleError(
            f"{what} is {_describe(obstacles)}: expected a list of polygons (or [])")
    if isinstance(obstacles, np.ndarray) and obstacles.ndim != 1:
        raise InvalidObstacleError(f"{what} must be one-dimensional, got shape {obstacles.shape}")
    arr = np.empty(len(obstacles), dtype=object)
    for i, o in enumerate(obstacles):
        if isinstance(o, shapely.Geometry) or o is None:
            arr[i] = o
        elif callable(getattr(o, "at", None)):
            g = o.at(t)
            if not isinstance(g, shapely.Geometry):
                raise InvalidObstacleError(
                    f"{what}[{i}].at({t}) returned {_describe(g)}, not a shapely polygon")
            arr[i] = g
        else:
            raise InvalidObstacleError(
                f"{what}[{i}] is {_describe(o)}: expected a shapely Polygon or an obstacle "
                "with .at(t)")
    return arr


def check_obstacles(obstacles: Any, t: float = 0.0, *, what: str = "obstacles",
                    known: Any = None,
                    certify: Callable[[np.ndarray], bool] | None = None) -> np.ndarray:
    """Validate a list of obstacles and return their geometries at ``t`` as an object array.

    Items are shapely Polygons / MultiPolygons or objects whose ``at(t)`` returns one
    (:class:`tunnelqp.obstacles.Obstacle`).  Each must be non-empty, have finite coordinates,
    be valid in the OGC sense (simple rings: no bow-tie) and have a positive area.

    Parameters
    ----------
    obstacles : sequence
        The list (a bare geometry, None or a string is an error, not a one-item list).
    t : float
        Time at which ``at(t)`` is evaluated.
    what : str
        Name of the list in messages (``"obstacles"`` gives ``"obstacles[3] ..."``).
    known : array_like of bool, optional
        Items validated in an earlier call (the same immutable geometry): only their type is
        checked again.
    certify : callable, optional
        As :class:`ObstacleChecker`'s: ``certify(geoms)`` True on the geometries (without
        ``known``) means that they certainly pass every check (types included), which then
        is not run.

    Returns
    -------
    ndarray of shapely.Geometry, shape (n,)

    Raises
    ------
    InvalidObstacleError
        Naming the first bad item (``obstacles[i]``) and the problem.
    """
    arr = _as_geometries(obstacles, t, what)  # geometries or None: certify may read them
    if known is None and len(arr) and _vouched(arr):
        return arr  # the very geometries of the last list that passed (immutable)
    if certify is not None and known is None and len(arr) and certify(arr):
        _vouch(arr)
        return arr
    arr = _check_geometries(arr, what, known)
    if known is None:
        _vouch(arr)
    return arr


def check_polygons(polygons: Any, what: str = "polygons", known: Any = None,
                   types_checked: bool = False) -> np.ndarray:
    """The vectorised checks of :func:`check_obstacles` on geometries (no ``at(t)``).

    Used by the star-world modules on the polygons they receive or build.

    Parameters
    ----------
    polygons : sequence or ndarray of shapely geometries
    what : str
        Name of the list in messages.
    known : array_like of bool, optional
        Items validated in an earlier call: only their type is checked again.
    types_checked : bool
        ``polygons`` is an object array returned by an earlier call (types checked there):
        only the validity checks run.

    Returns
    -------
    ndarray of shapely.Geometry
    """
    if isinstance(polygons, np.ndarray) and polygons.dtype == object and polygons.ndim == 1:
        arr = polygons
    else:
        arr = np.empty(len(polygons), dtype=object)
        for i, g in enumerate(polygons):
            arr[i] = g
    return _check_geometries(arr, what, known, types_checked)


def _polygonal(geoms: np.ndarray) -> bool:
    """Every item a Polygon or MultiPolygon (one vectorised call; False for a non-geometry)."""
    try:
        tid = shapely.get_type_id(geoms)
    except TypeError:  # an item that is not a geometry at all
        return False
    return bool(((tid == _POLYGONAL[0]) | (tid == _POLYGONAL[1])).all())


def _check_types(arr: np.ndarray, name: Any) -> None:
    """Raise for the first item of ``arr`` that is not a Polygon or MultiPolygon."""
    ok = shapely.is_geometry(arr)
    if not ok.all():
        j = int(np.flatnonzero(~ok)[0])
        raise InvalidObstacleError(f"{name(j)} is {_describe(arr[j])}: expected a shapely Polygon")
    tid = shapely.get_type_id(arr)
    bad = (tid != _POLYGONAL[0]) & (tid != _POLYGONAL[1])
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise InvalidObstacleError(
            f"{name(j)} is {_describe(arr[j])}: expected a Polygon or MultiPolygon")


def _check_geometries(arr: np.ndarray, what: str, known: Any,
                      types_checked: bool = False, known_typed: bool = False) -> np.ndarray:
    """The vectorised checks of :func:`check_obstacles` on an object array of items.

    The type check runs on every item (unless ``types_checked``; ``known_typed``: only on the
    items not marked ``known``, the others having passed every check); the validity checks
    only on the items not marked ``known``.  The common case, every item well-formed, costs
    one vectorised call for the types and three for the validity (coordinates, areas,
    validity: a positive area implies a non-empty geometry, a finite coordinate sum finite
    vertices); a failure runs the checks one by one, so that the message names the first
    problem of the first bad item.
    """
    if len(arr) == 0:
        return arr
    if known is None:
        idx = None
        sub = arr
    else:
        idx = np.flatnonzero(~np.asarray(known, dtype=bool))
        sub = arr[idx]

    def name(j: int) -> str:
        return f"{what}[{j if idx is None else int(idx[j])}]"

    if not types_checked:
        if known_typed:
            if len(sub) and not _polygonal(sub):
                _check_types(sub, name)
        elif not _polygonal(arr):
            _check_types(arr, lambda j: f"{what}[{j}]")
    if len(sub) == 0:
        return arr
    xy = shapely.get_coordinates(sub)
    if math.isfinite(float(xy.sum())) and (shapely.area(sub) > 0).all() \
            and shapely.is_valid(sub).all():
        return arr
    empty = shapely.is_empty(sub)
    if empty.any():
        j = int(np.flatnonzero(empty)[0])
        raise InvalidObstacleError(f"{name(j)} is an empty {sub[j].geom_type}")
    if not math.isfinite(float(xy.sum())):  # inf/nan reach the sum (or it overflows): exact
        xy, where = shapely.get_coordinates(sub, return_index=True)
        bad_xy = ~np.isfinite(xy).all(axis=1)
        if bad_xy.any():
            k = int(np.flatnonzero(bad_xy)[0])
            raise InvalidObstacleError(
                f"{name(int(where[k]))} has a non-finite vertex {xy[k].tolist()}")
    valid = shapely.is_valid(sub)
    if not valid.all():
        j = int(np.flatnonzero(~valid)[0])
        raise InvalidObstacleError(
            f"{name(j)} is not a valid polygon ({shapely.is_valid_reason(sub[j])}; e.g. a "
            "self-intersecting bow-tie)")
    area = shapely.area(sub)
    flat = ~(area > 0)
    if flat.any():
        j = int(np.flatnonzero(flat)[0])
        raise InvalidObstacleError(f"{name(j)} has zero area (degenerate)")
    return arr


def same_items(a: Sequence[Any], b: Sequence[Any]) -> bool:
    """True when ``a`` and ``b`` hold the very same objects in the same order (identity, not
    equality): for immutable geometries, the same coordinates without reading them."""
    return len(a) == len(b) and all(map(operator.is_, a, b))


class ObstacleChecker:
    """:func:`check_obstacles` with an identity cache across calls (one per controller).

    Shapely 2 geometries are immutable, so a geometry object validated once stays valid; the
    cache holds a reference to each geometry of the previous call (its ``id`` cannot be reused
    while referenced) and only new objects are validated.

    Parameters
    ----------
    what : str
        Name of the list in messages.
    certify : callable, optional
        ``certify(geoms) -> bool`` on an object array of the new geometries of a call: True
        only when every one of them certainly passes every check of :func:`check_obstacles`
        (e.g. :func:`tunnelqp.geometry.certain.certainly_valid_polygons`, exact); False lets
        the checks here decide (and name the first problem).
    """

    def __init__(self, what: str = "obstacles",
                 certify: Callable[[np.ndarray], bool] | None = None) -> None:
        self.what = what
        self.certify = certify
        self.reset()

    def reset(self) -> None:
        """Forget the cache."""
        self._seen: dict[int, shapely.Geometry] = {}
        self._last: tuple[Any, ...] = ()
        self._last_arr = np.empty(0, dtype=object)

    def __call__(self, obstacles: Any, t: float = 0.0) -> np.ndarray:
        """Validated geometries at ``t`` (see :func:`check_obstacles`).

        The common case, every geometry the same object as at the previous call (static
        obstacles), costs no shapely call: a geometry in the cache passed every check, type
        included, and cannot have changed since.  A list or tuple whose items are the very
        geometries of the previous call, in order, returns (a copy of) that call's array
        without a pass over the items.
        """
        last = self._last
        if type(obstacles) in (list, tuple) and last and same_items(obstacles, last):
            _vouch(self._last_arr)
            return self._last_arr.copy()
        arr = _as_geometries(obstacles, t, self.what)
        seen = self._seen
        known = [g is not None and seen.get(id(g)) is g for g in arr]
        # a known geometry passed every check, its type included
        if not all(known) and (self.certify is None or not self.certify(
                arr[[i for i, k in enumerate(known) if not k]])):
            _check_geometries(arr, self.what, known, known_typed=True)
        if len(seen) != len(arr) or not all(known):
            self._seen = {id(g): g for g in arr}
        # the items themselves were the geometries (no at(t) evaluated): a repeat of them is
        # this call again (held by reference, so their ids stay theirs)
        items = tuple(obstacles) if type(obstacles) in (list, tuple) else ()
        self._last = items if same_items(items, arr) else ()
        self._last_arr = arr.copy()
        _vouch(arr)
        return arr
