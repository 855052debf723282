"""Step time of the velocity-aware controller over the velocity-unaware one on the same inputs,
for this checkout and optionally an older one, side by side in one process.

For each seed of a scene family (holds off), one closed-loop run of the aware controller
(``v_obs_max``) of this checkout records the states, on the frozen budget clock (no stage
budget runs out, so the recorded trajectory does not depend on the machine's load); then the
controllers (fresh, same parameters but ``v_obs_max``, budgets on the thread-CPU clock) are
stepped on that recorded trajectory in a rotating order, so that all see the same states,
times and obstacles under the same machine load: an aware one the obstacles as the
simulator passes them to it (objects with motion models, on its clock), an unaware one the
polygons at t.  With ``--old REPO`` the aware and
unaware controllers of the package in ``REPO`` (e.g. /work/main) are stepped too: its modules
are imported under their own names into a separate module table that is put in place around
each of its calls (lazy imports included), outside the timed region.

Prints per controller the ``step()`` wall and thread-CPU time median / p99 / max [ms], the
ratios aware / unaware (and new / old), and every stage's time per step (``info.timings``,
on the budget clock: thread CPU) as median / p99 / mean, with "rest" the step's total less
its timed stages (the poses, the guard's certificates, the escapes); ``--profile`` prints
the new aware steps' profile.

Usage::

    PYTHONPATH=$PWD python scripts/bench_aware_step.py --family crowd --seeds 4 --robot unicycle \
        [--old /work/main]
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import importlib
import pkgutil
import platform
import pstats
import sys
import time
from collections.abc import Iterator
from types import ModuleType
from typing import Any

import numpy as np
from timing import stats  # scripts/timing.py (the script directory is on sys.path)

_NEEDED = ("tunnelqp", "tunnelqp.controller", "tunnelqp.scenes", "tunnelqp.simulation")


def _ours(name: str) -> bool:
    return name == "tunnelqp" or name.startswith("tunnelqp.")


def _import_all() -> None:
    """Import every module of the ``tunnelqp`` on ``sys.path`` now (a lazy import inside a
    step would otherwise load it then, and for the old checkout from the wrong path)."""
    for m in _NEEDED:
        importlib.import_module(m)
    root = sys.modules["tunnelqp"]
    for info in pkgutil.walk_packages(root.__path__, "tunnelqp."):
        if not info.name.endswith("__main__"):
            importlib.import_module(info.name)


class Package:
    """One checkout's tunnelqp modules, put into ``sys.modules`` by :meth:`active`."""

    def __init__(self, label: str, repo: str | None) -> None:
        self.label = label
        self.warm = False
        if repo is None:  # this checkout (on PYTHONPATH), imported as usual
            _import_all()
            self.modules = {k: v for k, v in sys.modules.items() if _ours(k)}
            return
        mine = {k: sys.modules.pop(k) for k in list(sys.modules) if _ours(k)}
        sys.path.insert(0, repo)
        try:
            _import_all()
            self.modules = {k: sys.modules.pop(k) for k in list(sys.modules) if _ours(k)}
        finally:
            sys.path.remove(repo)
            sys.modules.update(mine)

    def __getitem__(self, name: str) -> ModuleType:
        return self.modules[name]

    @contextlib.contextmanager
    def active(self) -> Iterator[None]:
        saved = {k: sys.modules[k] for k in list(sys.modules) if _ours(k)}
        sys.modules.update(self.modules)
        try:
            yield
        finally:
            for k in list(sys.modules):
                if _ours(k) and k not in saved:
                    del sys.modules[k]
            sys.modules.update(saved)


@contextlib.contextmanager
def budget_clock(pkg: Package, name: str) -> Iterator[None]:
    """The package's budget clock ``name`` (``tunnelqp.clock``): "frozen" for the recording
    run (no budget runs out, so the trajectory does not depend on the machine's load),
    "cpu" for the timed steps (a stage's budget counts the calling thread's CPU time, as in
    campaigns).  A package without ``tunnelqp.clock`` reads ``time.perf_counter``: frozen is
    then a counter advancing 1 us per reading, cpu is left as the wall clock."""
    if "tunnelqp.clock" in pkg.modules:
        with pkg["tunnelqp.clock"].budget_clock(name):
            yield
        return
    real, state = time.perf_counter, [0.0]

    def tick() -> float:
        state[0] += 1e-6
        return state[0]

    if name == "frozen":
        time.perf_counter = tick
    try:
        yield
    finally:
        time.perf_counter = real


class Runner:
    """One controller of one package on one scene: its inputs and its timings."""

    def __init__(self, pkg: Package, aware: bool, family: str, robot: str, seed: int,
                 v_obs_max: float, knobs: dict[str, Any]) -> None:
        self.pkg, self.aware = pkg, aware
        self.name = f"{pkg.label} {'aware' if aware else 'unaware'}"
        with pkg.active():
            sc = pkg["tunnelqp.scenes"].random_scene(family, robot, seed, **knobs) \
                .with_overrides(holds=False, v_obs_max=v_obs_max)
            params = sc.controller_params()
            self.ctrl = pkg["tunnelqp.controller"].TunnelController(
                sc.robot, params if aware else params.replace(v_obs_max=None))
            self.dil = [o.dilate(sc.robot.radius) for o in sc.obstacles]
            self.goal = np.asarray(sc.goal, dtype=float)
            self.clocked = pkg["tunnelqp.simulation"].ClockedObstacle
        self.sc = sc

    def step(self, x: np.ndarray, t: float, prof: cProfile.Profile | None,
             out: dict[str, Any]) -> None:
        with self.pkg.active():
            # holds are off: every obstacle's clock is the simulation's
            obs = ([self.clocked(d, 0.0) for d in self.dil] if self.aware
                   else [d.at(t) for d in self.dil])
            if prof is not None:
                prof.enable()
            with budget_clock(self.pkg, "cpu"):
                c, w = time.thread_time(), time.perf_counter()
                _, info = self.ctrl.step(x.copy(), obs, self.goal, t)
                w, c = time.perf_counter() - w, time.thread_time() - c
            if prof is not None:
                prof.disable()
        d = out.setdefault(self.name, {"wall": [], "cpu": [], "stages": {}, "n": 0})
        d["wall"].append(w)
        d["cpu"].append(c)
        # every stage of every step (0 where it did not run: a halt, an unaware step's sweep)
        # and what the stages do not time (the poses, the guard, the escapes: "rest")
        stages = {k: v for k, v in info.timings.items() if k != "total"}
        if "total" in info.timings:
            stages["rest"] = info.timings["total"] - sum(stages.values())
        for key in set(d["stages"]) | set(stages):
            d["stages"].setdefault(key, [0.0] * d["n"]).append(stages.get(key, 0.0))
        d["n"] += 1


def replay(pkgs: list[Package], family: str, robot: str, seed: int, v_obs_max: float,
           steps: int, knobs: dict[str, Any], prof: cProfile.Profile | None,
           out: dict[str, Any]) -> int:
    new = pkgs[0]
    runners = [Runner(p, a, family, robot, seed, v_obs_max, knobs) for p in pkgs
               for a in (True, False)]
    rec = runners[0]
    for p in pkgs:
        if not p.warm:  # load every kernel (from the on-disk cache) before timing
            with p.active(), budget_clock(p, "frozen"):
                sc = p["tunnelqp.scenes"].random_scene(family, robot, seed, **knobs) \
                    .with_overrides(holds=False, v_obs_max=v_obs_max)
                p["tunnelqp.simulation"].simulate(sc, p["tunnelqp.controller"].TunnelController(
                    sc.robot, sc.controller_params()), duration=3 * sc.dt)
            p.warm = True
    with new.active(), budget_clock(new, "frozen"):
        sim = new["tunnelqp.simulation"]
        run = sim.simulate(rec.sc, new["tunnelqp.controller"].TunnelController(
            rec.sc.robot, rec.sc.controller_params()), duration=steps * rec.sc.dt)
        # a stateful motion (a social-force crowd) knows its past only from that run: both
        # controllers of this checkout get the recorded obstacles
        runners[1].dil = [o.dilate(rec.sc.robot.radius) for o in rec.sc.obstacles]
        rec.dil = runners[1].dil
    if len(pkgs) > 1 and any(type(o.motion).__name__ == "SocialForce"
                             for o in rec.sc.obstacles):
        print(f"  note: seed {seed}: the old checkout's crowd was not advanced (a stateful "
              "motion): its numbers are not on the same obstacles")
    for k in range(len(run.inputs)):
        t, x = float(run.times[k]), run.states[k]
        n = len(runners)
        for i in range(n):  # rotate the order every step
            r = runners[(i + k) % n]
            r.step(x, t, prof if (r is rec) else None, out)
    return len(run.inputs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", default="crowd")
    ap.add_argument("--robot", default="unicycle")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=80)
    ap.add_argument("--v-obs-max", type=float, default=1e9)
    ap.add_argument("--knob", action="append", default=[], help="family knob NAME=VALUE")
    ap.add_argument("--old", default=None, help="another checkout to compare (e.g. /work/main)")
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args()
    knobs = dict(kv.split("=", 1) for kv in args.knob)
    pkgs = [Package("new", None)]
    if args.old:
        pkgs.append(Package("old", args.old))
    prof = cProfile.Profile() if args.profile else None
    out: dict[str, Any] = {}
    n = 0
    for seed in range(args.seed, args.seed + args.seeds):
        n += replay(pkgs, args.family, args.robot, seed, args.v_obs_max, args.steps, knobs,
                    prof, out)
    last = args.seed + args.seeds - 1
    cpu = platform.processor() or platform.machine()
    print(f"{args.family}/{args.robot} {knobs or ''}, seeds {args.seed}..{last}, {n} steps "
          f"({cpu}, Python {platform.python_version()})")
    for name, d in out.items():
        w, c = stats(d["wall"]), stats(d["cpu"])
        print(f"  {name:13s} wall [ms] median {w[0]:6.2f} p99 {w[1]:6.2f} max {w[2]:6.2f} | "
              f"cpu median {c[0]:6.2f} p99 {c[1]:6.2f} max {c[2]:6.2f} | total wall "
              f"{1e3 * sum(d['wall']):7.0f} cpu {1e3 * sum(d['cpu']):7.0f}")
    for p in pkgs:
        a, u = out[f"{p.label} aware"], out[f"{p.label} unaware"]
        print(f"  {p.label}: aware / unaware " + "; ".join(
            f"{k} median x{stats(a[k])[0] / stats(u[k])[0]:.2f} p99 "
            f"x{stats(a[k])[1] / stats(u[k])[1]:.2f} max x{stats(a[k])[2] / stats(u[k])[2]:.2f}"
            f" total x{sum(a[k]) / sum(u[k]):.2f}" for k in ("wall", "cpu")))
    if args.old:
        for kind in ("aware", "unaware"):
            a, b = out[f"new {kind}"], out[f"old {kind}"]
            print(f"  {kind}: new / old " + "; ".join(
                f"{k} median x{stats(a[k])[0] / stats(b[k])[0]:.2f} total "
                f"x{sum(a[k]) / sum(b[k]):.2f}" for k in ("wall", "cpu")))
    order = ("sweep", "workspace", "path", "mpc", "rest")
    print("  stage CPU time per step [ms], median / p99 / mean (rest: the step's total less "
          "its timed stages)")
    for name, d in out.items():
        st = d["stages"]
        print(f"  {name:13s} " + "; ".join(
            f"{k} {stats(st[k])[0]:.2f} / {stats(st[k])[1]:.2f} / {1e3 * sum(st[k]) / n:.2f}"
            for k in sorted(st, key=lambda k: (order.index(k) if k in order else 9, k))))
    if prof is not None:
        pstats.Stats(prof).sort_stats("cumulative").print_stats(40)


if __name__ == "__main__":
    main()
