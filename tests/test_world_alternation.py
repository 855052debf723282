"""Liveness mechanism 30: a star world and the fallback route's world that alternate.

tests/scenes/liveness/world_alternation_omni.yaml is campaign episode dynamic/omnidirectional/379.
Its robot, coming up past a cluster of twelve obstacles, met a star world whose hull closed the
gap the fallback world's route went through: where no admissible kernel was found the route
turned the robot towards the gap, one step later the star world was back and its field led
the other way round, and the robot dithered 0.2 m to and fro for the last 30 s of the run.
The positions below are that run's (CPU budget clock, steps 38-59); the workspace is replayed
on them, step after step with one cache, as the controller calls it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely

import tunnelqp
from tunnelqp.world import modify_workspace
from tunnelqp.world.cache import ALTERNATION_SECONDS, ALTERNATIONS, WorldCache
from tunnelqp.world.workspace import ALTERNATING

SCENE = Path(__file__).parent / "scenes" / "liveness" / "world_alternation_omni.yaml"
#: the robot's positions at t = 7.6, 7.8, ... s (steps 38-59 of the dithering run)
POSITIONS = np.array([
    [0.4011, 4.8929], [0.5419, 4.9661], [0.6979, 5.0115], [0.8523, 5.1043], [0.9945, 5.2186],
    [0.9804, 5.247], [0.8868, 5.2299], [0.7625, 5.1816], [0.6302, 5.1084], [0.6339, 5.1239],
    [0.7027, 5.188], [0.6833, 5.1664], [0.6166, 5.0976], [0.6516, 5.1161], [0.7366, 5.1836],
    [0.7171, 5.1675], [0.6485, 5.1047], [0.6813, 5.1271], [0.7645, 5.1967], [0.7448, 5.1829],
    [0.674, 5.1223], [0.7056, 5.1454]])


def _worlds() -> list:
    sc = tunnelqp.load_scenario(SCENE)
    cache, previous, rng, worlds = WorldCache(), None, np.random.default_rng(0), []
    for k, p in enumerate(POSITIONS):
        t = 7.6 + 0.2 * k
        polys = np.array([o.dilate(sc.robot.radius).at(t) for o in sc.obstacles], dtype=object)
        previous = modify_workspace(polys, p, np.asarray(sc.goal), t, budget=1.0,
                                    previous=previous, cache=cache, rng=rng)
        worlds.append(previous)
    return worlds


def test_alternating_worlds_keep_the_route() -> None:
    """ALTERNATIONS returns in a row of the route's world within ALTERNATION_SECONDS of a star
    world mark the two as alternating; from then on every world steers to the route's waypoint
    (the route applies throughout), where the star world came back every other step before."""
    worlds = _worlds()
    kinds = ["route" if w.waypoint else str(w.status) for w in worlds]
    kept = [k for k, w in enumerate(worlds) if ALTERNATING in w.reason]
    assert kept, kinds
    before = kinds[:kept[0]]
    returns = [k for k in range(1, len(before))
               if before[k] == "route" and before[k - 1] == "complete"]
    assert len(returns) >= ALTERNATIONS, kinds
    for k in returns[-ALTERNATIONS:]:  # each a quick return
        star = max(j for j in range(k) if before[j] == "route" and before[j + 1] == "complete")
        assert 0.2 * (k - star - 1) <= ALTERNATION_SECONDS
    assert all(w.waypoint and w.status == "fallback" for w in worlds[kept[0]:]), kinds
    goal = np.asarray(tunnelqp.load_scenario(SCENE).goal)
    for w in (worlds[k] for k in kept):  # about the route's waypoint, the robot free in it
        assert np.hypot(*(w.rg - goal)) > 1.0
        r0 = shapely.Point(w.r0)
        assert all(not o.polygon.contains(r0) for o in w.obstacles)
