"""The budget clock: the one time source that every stage's budget and timings read.

A step's budgets are a promise about the robot loop's period, so by default the clock is the
wall clock (``time.perf_counter``): on a real robot, time spent waiting for a core counts.
A campaign or a replay that must give the same outcome on a loaded and on an idle machine
can measure budgets in the calling thread's CPU time instead, and a test that is about
something else than budgets can use a clock that never advances (no budget runs out, every
stage runs to completion)::

    ControllerParams(budget_clock="cpu")        # one controller
    with budget_clock("cpu"):                   # anything called inside, e.g. modify_workspace
        ...

The choice is process-wide while it lasts (the stages read it through :func:`now`), which is
what a robot loop, a campaign worker (one episode per process at a time) and a test need; two
threads that step controllers with different clocks at the same time would see each other's.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

from tunnelqp.errors import InvalidParameterError

#: The clocks by name: the wall clock (default), the calling thread's CPU time, and a clock
#: that never advances.
CLOCKS: dict[str, Callable[[], float]] = {
    "wall": time.perf_counter,
    "cpu": time.thread_time,
    "frozen": lambda: 0.0,
}

_source: list[Callable[[], float]] = [time.perf_counter]


def now() -> float:
    """The budget clock's time [s] (differences only are meaningful)."""
    return _source[0]()


@contextmanager
def budget_clock(clock: str) -> Iterator[None]:
    """Measure every budget and stage timing with ``clock`` while the block runs.

    Parameters
    ----------
    clock : {"wall", "cpu", "frozen"}
        See :data:`CLOCKS`.  Nested blocks restore the outer clock on exit.

    Raises
    ------
    InvalidParameterError
        An unknown clock name.
    """
    if clock not in CLOCKS:
        raise InvalidParameterError(
            f"budget_clock={clock!r}: must be one of {', '.join(map(repr, CLOCKS))}")
    outer = _source[0]
    _source[0] = CLOCKS[clock]
    try:
        yield
    finally:
        _source[0] = outer


F = TypeVar("F", bound=Callable[..., Any])


def clocked(method: F) -> F:
    """Run a controller's method under its ``params.budget_clock``.

    ``"wall"`` (the parameter's default) leaves the process's clock as it is: the wall
    clock, unless the call is inside a :func:`budget_clock` block, which then wins.
    """
    @functools.wraps(method)
    def wrapper(self: Any, *args: Any, **kwargs: Any) -> Any:
        name = self.params.budget_clock
        if name == "wall":
            return method(self, *args, **kwargs)
        with budget_clock(name):
            return method(self, *args, **kwargs)

    return wrapper  # type: ignore[return-value]
