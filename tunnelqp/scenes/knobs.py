"""Knobs of the scene families: declared once with their defaults, bounds and meaning.

A knob is either a scalar, a range ``(lo, hi)`` that the generator draws from uniformly
(integers inclusive), or a tuple of names (shape kinds, motion models).  :func:`resolve_knobs`
merges user values over the defaults and validates them, raising
:class:`~tunnelqp.errors.InvalidParameterError` that names the knob and lists the valid ones.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from tunnelqp.errors import InvalidParameterError

__all__ = ["Knob", "KnobKind", "resolve_knobs"]


class KnobKind(enum.Enum):
    """How a knob's value is given and validated."""

    FLOAT = "float"
    INT_RANGE = "int range"
    FLOAT_RANGE = "float range"
    NAMES = "names"


@dataclass(frozen=True)
class Knob:
    """One knob of a family.

    Attributes
    ----------
    default : Any
        Default value (a float, a ``(lo, hi)`` pair or a tuple of names).
    kind : KnobKind
    low, high : float
        Allowed values (for ranges: both ends); unused for ``NAMES``.
    doc : str
        One-line meaning, unit and distribution.
    choices : tuple of str
        Allowed names for ``NAMES`` knobs.
    """

    default: Any
    kind: KnobKind
    low: float = -math.inf
    high: float = math.inf
    doc: str = ""
    choices: tuple[str, ...] = ()


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check(family: str, name: str, knob: Knob, value: Any) -> Any:
    where = f"scene family {family!r}: knob {name!r}"
    if knob.kind is KnobKind.NAMES:
        vals = (value,) if isinstance(value, str) else value
        if (not isinstance(vals, (list, tuple)) or not vals
                or not all(isinstance(v, str) for v in vals)):
            raise InvalidParameterError(
                f"{where} must be a non-empty list of names from {', '.join(knob.choices)}, "
                f"got {value!r}")
        bad = [v for v in vals if v not in knob.choices]
        if bad:
            raise InvalidParameterError(
                f"{where}: unknown name(s) {bad}; valid: {', '.join(knob.choices)}")
        return tuple(dict.fromkeys(vals))
    if knob.kind is KnobKind.FLOAT:
        if not _number(value) or not knob.low <= value <= knob.high:
            raise InvalidParameterError(
                f"{where} must be a number in [{knob.low:g}, {knob.high:g}], got {value!r}")
        return float(value)
    # ranges: a pair (lo, hi), or a single number meaning (v, v)
    pair = (value, value) if _number(value) else value
    if (not isinstance(pair, (list, tuple)) or len(pair) != 2
            or not all(_number(v) for v in pair)):
        raise InvalidParameterError(f"{where} must be a number or a pair (lo, hi), got {value!r}")
    lo, hi = pair
    if knob.kind is KnobKind.INT_RANGE and not all(float(v).is_integer() for v in pair):
        raise InvalidParameterError(f"{where} must be integers, got {value!r}")
    if not (knob.low <= lo <= hi <= knob.high):
        raise InvalidParameterError(
            f"{where} must satisfy {knob.low:g} <= lo <= hi <= {knob.high:g}, got {value!r}")
    if knob.kind is KnobKind.INT_RANGE:
        return (int(lo), int(hi))
    return (float(lo), float(hi))


def resolve_knobs(family: str, spec: Mapping[str, Knob],
                  given: Mapping[str, Any]) -> dict[str, Any]:
    """Defaults of ``spec`` overridden by ``given``, validated (see the module docstring)."""
    unknown = sorted(set(given) - set(spec))
    if unknown:
        raise InvalidParameterError(
            f"scene family {family!r}: unknown knob(s) {unknown}; valid: {', '.join(spec)}")
    return {name: _check(family, name, knob, given.get(name, knob.default))
            for name, knob in spec.items()}
