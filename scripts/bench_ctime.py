"""Continuous-time contacts and step time: velocity awareness off vs on, holds on vs off.

Seeded random episodes (a small generator below): an omnidirectional or unicycle robot drives
from (0, 0) to (9, 0) among 4-10 circles and convex polygons moving at constant velocity, on
waypoints or sinusoidally, at most ``--vmax`` m/s, placed so that they cross the robot's line.
Each episode runs four configurations alternately in this process (so that machine load hits
them alike): holds on/off x velocity awareness off (``v_obs_max=None``) / on
(``v_obs_max=--vmax``: each obstacle's motion-model sweep, or the ball, the tighter).
``--crowd`` episodes: 10-40 social-force pedestrians in a hall (holds off; awareness off/on).

Per configuration: episodes, reached, continuous-time contacts by class (episodes with any,
and count), sampled collisions, step time (controller ``total``) median / p99 / max.

Usage::

    PYTHONPATH=$PWD python scripts/bench_ctime.py --episodes 60 --crowd 20 --out out/ctime.jsonl
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from pathlib import Path

import numpy as np

import tunnelqp
from tunnelqp.contacts import ContactClass
from tunnelqp.crowd import social_force_pedestrians
from tunnelqp.obstacles import Circle, ConstantVelocity, Polygon, Sinusoidal, Waypoints
from tunnelqp.robots import Omnidirectional, Unicycle
from tunnelqp.scenarios import Scenario


def moving_episode(seed: int, vmax: float) -> Scenario:
    """Obstacles crossing the line y = 0 between start and goal, clear of both."""
    rng = np.random.default_rng(seed)
    robot = Omnidirectional(0.25) if rng.random() < 0.5 else Unicycle(0.25)
    start, goal = np.zeros(2), np.array([9.0, 0.0])
    obstacles = []
    n = int(rng.integers(4, 11))
    while len(obstacles) < n:
        x = rng.uniform(1.5, 7.5)
        side = rng.choice([-1.0, 1.0])
        y = side * rng.uniform(0.8, 3.5)
        speed = rng.uniform(0.1, vmax)
        kind = rng.integers(3)
        if kind == 0:  # constant velocity towards (and across) the line
            ang = math.atan2(-y, rng.uniform(-1.5, 1.5))
            motion = ConstantVelocity(v=(speed * math.cos(ang), speed * math.sin(ang)))
        elif kind == 1:  # waypoints across the line
            motion = Waypoints(points=((x + rng.uniform(-1, 1), -y),
                                       (x + rng.uniform(-1, 1), y)), speed=speed)
        else:  # oscillation across the line (speed amplitude = speed)
            motion = Sinusoidal(amplitude=(0.0, -side * speed),
                                period=float(rng.uniform(4.0, 10.0)))
        name = f"o{len(obstacles)}"
        if rng.random() < 0.6:
            ob = Circle((x, y), float(rng.uniform(0.2, 0.5)), motion, name)
        else:
            w, h = rng.uniform(0.3, 0.9, 2)
            th = rng.uniform(0, math.pi)
            c, s = math.cos(th), math.sin(th)
            corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
            ob = Polygon(corners @ np.array([[c, s], [-s, c]]) + (x, y), motion, name)
        if ob.distance(start) > 1.0 and ob.distance(goal) > 0.6:
            obstacles.append(ob)
    x0 = robot.initial_state(start, 0.0)
    return Scenario(name=f"moving{seed}", description="", obstacles=tuple(obstacles),
                    robot=robot, x0=x0, goal=goal, dt=0.2, duration=25.0,
                    bounds=np.array([[-1.0, -4.5], [10.0, 4.5]]))


def crowd_episode(seed: int) -> Scenario:
    """10-40 social-force pedestrians walking to and fro in a 16 m x 7 m hall."""
    rng = np.random.default_rng(10_000 + seed)
    n = int(rng.integers(10, 41))
    walls = (Polygon([(-1.5, 3.5), (14.5, 3.5), (14.5, 4), (-1.5, 4)], name="north"),
             Polygon([(-1.5, -4), (14.5, -4), (14.5, -3.5), (-1.5, -3.5)], name="south"))
    starts: list[np.ndarray] = []
    while len(starts) < n:
        p = np.array([rng.uniform(0.0, 14.0), rng.uniform(-3.0, 3.0)])
        if np.hypot(*p) > 1.5 and np.hypot(*(p - (13.0, 0.0))) > 1.0 \
                and all(np.hypot(*(p - q)) > 0.6 for q in starts):
            starts.append(p)
    goals = [np.array([rng.uniform(0.0, 14.0), rng.uniform(-3.0, 3.0)]) for _ in range(n)]
    speeds = np.clip(rng.normal(1.34, 0.26, n), 0.6, 1.8)  # Helbing & Molnar
    peds = social_force_pedestrians(starts, goals, speeds)
    robot = Unicycle(0.25)
    return Scenario(name=f"crowd{seed}", description="", obstacles=walls + peds, robot=robot,
                    x0=robot.initial_state((0.0, 0.0), 0.0), goal=np.array([13.0, 0.0]),
                    dt=0.2, duration=40.0, bounds=np.array([[-1.5, -4.0], [14.5, 4.0]]),
                    holds=False)


def summarise(rows: list[dict]) -> dict:
    steps = np.array([s for r in rows for s in r["step_times"]]) * 1e3
    return {
        "episodes": len(rows),
        "reached": sum(r["reached"] for r in rows),
        "robot_fault_episodes": sum(r["robot_fault"] > 0 for r in rows),
        "robot_fault_contacts": sum(r["robot_fault"] for r in rows),
        "robot_fault_max_depth": max([r["robot_fault_depth"] for r in rows], default=0.0),
        "obstacle_fault_episodes": sum(r["obstacle_fault"] > 0 for r in rows),
        "obstacle_fault_contacts": sum(r["obstacle_fault"] for r in rows),
        "sampled_collision_episodes": sum(r["collisions"] > 0 for r in rows),
        "step_ms_median": float(np.median(steps)) if len(steps) else math.nan,
        "step_ms_p99": float(np.percentile(steps, 99)) if len(steps) else math.nan,
        "step_ms_max": float(steps.max()) if len(steps) else math.nan,
    }


def run(sc: Scenario, ctrl, holds: bool) -> dict:
    res = tunnelqp.simulate(sc, ctrl, holds=holds)
    rf = res.contacts_of(ContactClass.ROBOT_FAULT)
    of = res.contacts_of(ContactClass.OBSTACLE_FAULT)
    return {"reached": bool(res.reached), "robot_fault": len(rf), "obstacle_fault": len(of),
            "robot_fault_depth": max([c.depth for c in rf], default=0.0),
            "collisions": len(res.collisions), "time_to_goal": res.time_to_goal,
            "step_times": [i["timings"]["total"] for i in res.infos if "total" in i["timings"]]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--crowd", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--vmax", type=float, default=0.8)
    ap.add_argument("--out", type=Path, default=None, help="JSON lines, one per run")
    args = ap.parse_args()
    out = args.out.open("w") if args.out else None
    rows: dict[str, list[dict]] = {}
    ctrls: dict[tuple[str, str], tunnelqp.TunnelController] = {}

    def controller(robot, v_obs_max: float | None):
        key = (robot.model, v_obs_max)
        if key not in ctrls:
            p = tunnelqp.ControllerParams(R=(250.0, 250.0) if robot.model == "omnidirectional"
                                          else (250.0, 2.5))
            ctrls[key] = tunnelqp.TunnelController(robot, p.replace(v_obs_max=v_obs_max))
        return ctrls[key]

    t0 = time.perf_counter()
    jobs = [("moving", i) for i in range(args.episodes)] + [("crowd", i)
                                                            for i in range(args.crowd)]
    for fam, i in jobs:
        seed = args.seed + i
        sc = moving_episode(seed, args.vmax) if fam == "moving" else crowd_episode(seed)
        configs = ([("holds", True, False), ("holds", True, True), ("free", False, False),
                    ("free", False, True)] if fam == "moving"
                   else [("free", False, False), ("free", False, True)])
        for hname, holds, aware in configs:
            # pedestrians: their own sweep is the ball of their speed cap (v_obs_max = inf)
            bound = (math.inf if fam == "crowd" else args.vmax) if aware else None
            ctrl = controller(sc.robot, bound)
            r = run(sc, ctrl, holds)
            key = f"{fam}/{hname}/{'aware' if aware else 'unaware'}"
            rows.setdefault(key, []).append(r)
            if out:
                out.write(json.dumps({"family": fam, "seed": seed, "config": key,
                                      **{k: v for k, v in r.items() if k != "step_times"}})
                          + "\n")
                out.flush()
        print(f"[{time.perf_counter() - t0:7.0f} s] {fam} {seed} done", flush=True)
    print(f"\nmachine: {platform.processor() or platform.machine()}, "
          f"{platform.python_implementation()} {platform.python_version()}")
    for key, rs in rows.items():
        print(key, json.dumps(summarise(rs)))


if __name__ == "__main__":
    main()
