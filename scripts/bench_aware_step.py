"""Step time of the velocity-aware controller over the velocity-unaware one on the same inputs.

For each seed of a scene family (holds off), one closed-loop run of the aware controller
(``v_obs_max``) records the states; then both controllers (fresh, same parameters but
``v_obs_max``) are stepped on that recorded trajectory, alternately in this process, so that
both see the same states, times and obstacles under the same machine load: the aware one the
obstacles as the simulator passes them to it (objects with motion models, on its clock), the
unaware one the polygons at t.  Prints per controller the ``step()`` wall time median / p99 /
max [ms] and the ratios aware / unaware; ``--profile`` prints the aware steps' profile.

Usage::

    PYTHONPATH=$PWD python scripts/bench_aware_step.py --family crowd --seeds 4 --robot unicycle
"""

from __future__ import annotations

import argparse
import cProfile
import platform
import pstats
import time

import numpy as np
from timing import stats  # scripts/timing.py (the script directory is on sys.path)

from tunnelqp.controller import TunnelController
from tunnelqp.scenes import random_scene
from tunnelqp.simulation import ClockedObstacle, simulate


def replay(family: str, robot: str, seed: int, v_obs_max: float, steps: int,
           prof: cProfile.Profile | None, stages: dict[str, dict[str, list[float]]]
           ) -> tuple[list[float], list[float]]:
    sc = random_scene(family, robot, seed).with_overrides(holds=False, v_obs_max=v_obs_max)
    params = sc.controller_params()
    run = simulate(sc, TunnelController(sc.robot, params), duration=steps * sc.dt)
    aware = TunnelController(sc.robot, params)
    plain = TunnelController(sc.robot, params.replace(v_obs_max=None))
    dil = [o.dilate(sc.robot.radius) for o in sc.obstacles]
    goal = np.asarray(sc.goal, dtype=float)
    ta: list[float] = []
    tu: list[float] = []
    for k in range(len(run.inputs)):
        t, x = float(run.times[k]), run.states[k]
        # holds are off: every obstacle's clock is the simulation's
        clocked = [ClockedObstacle(d, 0.0) for d in dil]
        polys = [d.at(t) for d in dil]
        order = (0, 1) if k % 2 == 0 else (1, 0)
        for which in order:
            if which == 0:
                if prof is not None:
                    prof.enable()
                tic = time.perf_counter()
                _, info = aware.step(x.copy(), clocked, goal, t)
                ta.append(time.perf_counter() - tic)
                for key, v in info.timings.items():
                    stages["aware"].setdefault(key, []).append(v)
                if prof is not None:
                    prof.disable()
            else:
                tic = time.perf_counter()
                _, info = plain.step(x.copy(), polys, goal, t)
                tu.append(time.perf_counter() - tic)
                for key, v in info.timings.items():
                    stages["unaware"].setdefault(key, []).append(v)
    return ta, tu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", default="crowd")
    ap.add_argument("--robot", default="unicycle")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=80)
    ap.add_argument("--v-obs-max", type=float, default=1e9)
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args()
    prof = cProfile.Profile() if args.profile else None
    ta: list[float] = []
    tu: list[float] = []
    stages: dict[str, dict[str, list[float]]] = {"aware": {}, "unaware": {}}
    for seed in range(args.seed, args.seed + args.seeds):
        a, u = replay(args.family, args.robot, seed, args.v_obs_max, args.steps, prof, stages)
        ta += a
        tu += u
    sa, su = stats(ta), stats(tu)
    print(f"{args.family}/{args.robot}, seeds {args.seed}..{args.seed + args.seeds - 1}, "
          f"{len(ta)} steps ({platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()})")
    print(f"  unaware step [ms] median {su[0]:.2f} p99 {su[1]:.2f} max {su[2]:.2f}")
    print(f"  aware   step [ms] median {sa[0]:.2f} p99 {sa[1]:.2f} max {sa[2]:.2f}")
    print(f"  aware / unaware: median x{sa[0] / su[0]:.2f} p99 x{sa[1] / su[1]:.2f} "
          f"max x{sa[2] / su[2]:.2f}; total x{sum(ta) / sum(tu):.2f}")
    for name, st in stages.items():
        n = len(ta)
        print(f"  {name} stage time per step [ms] (sum / steps): " + ", ".join(
            f"{k} {1e3 * sum(v) / n:.2f}" for k, v in st.items()))
    if prof is not None:
        pstats.Stats(prof).sort_stats("cumulative").print_stats(40)


if __name__ == "__main__":
    main()
