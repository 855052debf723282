"""CPU time of each part of the velocity-aware step's own work, robust to machine load.

One closed-loop run per seed (holds off, frozen budget clock, so the trajectory does not
depend on the load) records the arguments of every aware-only call the controller makes
(``poses_flat``, ``pose_centroids``, ``VelocityEstimator.update``, ``swept_obstacles``,
``approaching_sweeps``, ``in_reach``, ``within_reach``; not the guard's certificates, whose
phases are built lazily and so cannot be repeated as they were); then each call is
repeated on its own arguments and its thread-CPU time taken as the minimum over the
repeats (a scheduler or cache disturbance only adds time), summed per part and divided by
the steps.  The same minimum for the velocity tracks, each call on a copy of the estimator
as it was before it.  The whole steps' times (``step()``, aware and unaware on the same
states) are those of ``scripts/bench_aware_step.py``; this script splits the aware-only
part, whose per-part sums under load are otherwise lost in noise (a few tens of
microseconds each).

With ``--old REPO`` the same calls are also made to that checkout's functions (its modules
in their own table, ``bench_aware_step.Package``), repeats of old and new alternating, so
that both see the same load: the ratio new / old per part.

Usage::

    PYTHONPATH=$PWD python scripts/bench_aware_parts.py --family crowd --robot unicycle \
        --seeds 3 [--repeats 9] [--old /work/main]
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import inspect
import platform
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

from bench_aware_step import Package  # scripts/ (the script directory is on sys.path)

import tunnelqp.controller as ctl
from tunnelqp.clock import budget_clock
from tunnelqp.controller import TunnelController
from tunnelqp.scenes import random_scene
from tunnelqp.simulation import simulate
from tunnelqp.velocity import VelocityEstimator

#: The controller module's aware-only functions whose calls are recorded and repeated.
_FUNCTIONS = ("poses_flat", "pose_centroids", "swept_obstacles", "approaching_sweeps",
              "in_reach", "within_reach")
#: A function an older checkout's controller does not have under its name (its name there,
#: how many leading arguments of the recorded call it takes; the count is now read from the
#: old signature): ``poses_many`` before ``sweepflat.poses_flat``.  ``pose_centroids`` has
#: no counterpart before it (the old tracks take their centroids themselves).
_OLD = {"poses_flat": ("poses_many", 2)}


def record(family: str, robot: str, seed: int, steps: int, v_obs_max: float
           ) -> tuple[list[tuple[str, Callable[..., Any], tuple, dict]], int]:
    """The aware-only calls of one closed-loop run, ``(part, function, args, kwargs)`` in
    order (the velocity tracks with the estimator's state before the call), and its steps."""
    calls: list[tuple[str, Callable[..., Any], tuple, dict]] = []
    saved: dict[str, Any] = {}

    def recorder(name: str, f: Callable[..., Any]) -> Callable[..., Any]:
        def g(*a: Any, **k: Any) -> Any:
            calls.append((name, f, a, k))
            return f(*a, **k)
        return g

    def tracks(self: VelocityEstimator, *a: Any, **k: Any) -> Any:
        calls.append(("velocity tracks", _update, (copy.deepcopy(self), *a), k))
        return _update(self, *a, **k)

    _update = VelocityEstimator.update
    for name in _FUNCTIONS:
        if not hasattr(ctl, name):  # (an older checkout's controller)
            continue
        saved[name] = getattr(ctl, name)
        setattr(ctl, name, recorder(name, saved[name]))
    VelocityEstimator.update = tracks  # type: ignore[method-assign]
    try:
        sc = random_scene(family, robot, seed).with_overrides(holds=False,
                                                             v_obs_max=v_obs_max)
        with budget_clock("frozen"):
            run = simulate(sc, TunnelController(sc.robot, sc.controller_params()),
                           duration=steps * sc.dt)
    finally:
        for name, f in saved.items():
            setattr(ctl, name, f)
        VelocityEstimator.update = _update  # type: ignore[method-assign]
    return calls, len(run.inputs)


Fresh = Callable[[Any], Any] | None


def best_times(fs: list[tuple[Callable[..., Any], Any, Fresh]], a: tuple, k: dict,
               repeats: int) -> list[float]:
    """Least thread-CPU time [s] of each ``f(*a, **k)`` of ``fs`` (``(function, package or
    None, fresh)``) over ``repeats`` rounds, the functions alternating in each round
    (``fresh``: makes the first argument, a stateful object, anew before each call, outside
    the timing)."""
    best = [float("inf")] * len(fs)
    for _ in range(repeats):
        for i, (f, pkg, fresh) in enumerate(fs):
            with pkg.active() if pkg is not None else contextlib.nullcontext():
                args = (fresh(a[0]), *a[1:]) if fresh is not None else a
                t0 = time.thread_time()
                f(*args, **k)
                best[i] = min(best[i], time.thread_time() - t0)
    return best


def _old_function(old: Package, part: str, f: Callable[..., Any]) -> Callable[..., Any]:
    """The old checkout's function of a recorded call: the one its controller module has
    under the same name (else :data:`_OLD`'s name in its ``tunnelqp.sweep``), called with as
    many leading arguments of the recorded call as its signature takes (an older checkout
    takes fewer: no flat poses, no classification, no centroids)."""
    if part == "velocity tracks":
        g = old["tunnelqp.velocity"].VelocityEstimator.update
    else:
        g = getattr(old["tunnelqp.controller"], f.__name__, None)
        if g is None and part == "pose_centroids":  # (the old tracks take them themselves)
            return lambda *a, **k: None
        if g is None:
            g = getattr(old["tunnelqp.sweep"], _OLD.get(f.__name__, (f.__name__, 0))[0])
    params = inspect.signature(g).parameters.values()
    if any(q.kind is q.VAR_POSITIONAL for q in params):
        return g
    nargs = sum(q.kind in (q.POSITIONAL_ONLY, q.POSITIONAL_OR_KEYWORD) for q in params)
    return lambda *a, **k: g(*a[:nargs], **k)


def _old_tracks(old: Package) -> Callable[[Any], Any]:
    """An old estimator in the state of a recorded (new) one."""
    def make(est: Any) -> Any:
        got = old["tunnelqp.velocity"].VelocityEstimator()
        got.__dict__.update(copy.deepcopy(est.__dict__))
        return got
    return make


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", default="crowd")
    ap.add_argument("--robot", default="unicycle")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=80)
    ap.add_argument("--v-obs-max", type=float, default=1e9)
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--old", default=None, help="another checkout to compare (e.g. /work/main)")
    args = ap.parse_args()
    old = Package("old", args.old) if args.old else None
    per: dict[str, float] = defaultdict(float)
    per_old: dict[str, float] = defaultdict(float)
    ncalls: dict[str, int] = defaultdict(int)
    steps = 0
    for seed in range(args.seed, args.seed + args.seeds):
        calls, n = record(args.family, args.robot, seed, args.steps, args.v_obs_max)
        steps += n
        for part, f, a, k in calls:
            tracks = part == "velocity tracks"
            fs = [(f, None, copy.deepcopy if tracks else None)]
            if old is not None:  # (the old call gets an old estimator in the same state)
                fs.append((_old_function(old, part, f), old,
                           _old_tracks(old) if tracks else None))
            b = best_times(fs, a, k, args.repeats)
            per[part] += b[0]
            if old is not None:
                per_old[part] += b[1]
            ncalls[part] += 1
    last = args.seed + args.seeds - 1
    print(f"{args.family}/{args.robot}, seeds {args.seed}..{last}, {steps} steps, least of "
          f"{args.repeats} repeats per call ({platform.machine()}, Python "
          f"{platform.python_version()}); thread CPU per step [ms]:")
    def row(name: str, new: float, was: float) -> str:
        tail = f"  old {1e3 * was / steps:7.3f}  new/old {new / was:5.2f}" if old else ""
        return f"  {name:20s} {1e3 * new / steps:7.3f}{tail}"

    for part in sorted(per, key=lambda p: -per[p]):
        print(row(part, per[part], per_old[part]) + f"  ({ncalls[part]} calls)")
    print(row("aware-only sum", sum(per.values()), sum(per_old.values())))


if __name__ == "__main__":
    main()
