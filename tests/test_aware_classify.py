"""The velocity-aware step's one classification of its obstacles (``sweepflat.classify``,
made by ``poses_flat``) and the batched point velocities (``Obstacle.point_velocities``)
give what the item-by-item passes gave: the sweeps, their balls, the phases and the
planning sets with the classification handed on are those without it, as WKB, on real
scenes of every motion model (docs/design/aware_step.md, thirteenth session)."""

from __future__ import annotations

import numpy as np
import shapely

from tunnelqp.motion import ConstantVelocity
from tunnelqp.obstacles import Circle, Obstacle
from tunnelqp.scenes import random_scene
from tunnelqp.simulation import ClockedObstacle
from tunnelqp.sweep import approaching_sweeps, in_reach, sweep_phases, swept_obstacles
from tunnelqp.sweepflat import classify, poses_flat
from tunnelqp.velocity import VelocityEstimator


def _wkb(gs):
    return [None if g is None else shapely.to_wkb(g) for g in gs]


def _items(seed: int, family: str):
    """A real scene's dilated obstacles on lagging clocks, a plain polygon and a bare
    obstacle (no clock) among them."""
    obs = [o.dilate(0.25) for o in random_scene(family, "unicycle", seed).obstacles]
    items = [ClockedObstacle(o, -0.3 * (j % 3)) for j, o in enumerate(obs)]
    return [*items[:2], shapely.box(-9.0, -9.0, -8.5, -8.4), obs[2], *items[3:]]


def test_classify_is_the_item_by_item_rule():
    """Per item: on a timebase exactly when it has ``timebase``, with that call's base and
    offset; a ball candidate exactly when it is no geometry and has ``swept``."""
    for seed in range(4):
        for family in ("dynamic", "crowd"):
            items = _items(seed, family)
            tb = classify(items)
            on = [j for j, o in enumerate(items) if hasattr(o, "timebase")]
            assert tb.items == on
            assert tb.rest == [j for j in range(len(items)) if j not in on]
            assert list(tb.bases) == [items[j].timebase()[0] for j in on]
            assert tb.clock == [items[j].timebase()[1] for j in on]
            assert tb.swept == [j for j, o in enumerate(items)
                                if not isinstance(o, shapely.Geometry) and hasattr(o, "swept")]
            assert [tb.at[j] for j in on] == list(range(len(on)))
            assert all(tb.at[j] == -1 for j in tb.rest)
            assert poses_flat(items, 1.0)[2].items == on


class _Spun(Circle):
    """A straight mover whose point velocity is its own (not the shortcut's)."""

    def point_velocity(self, q, t):
        return super().point_velocity(q, t) * 2.0


def test_point_velocities_are_point_velocity_row_by_row():
    """Obstacle.point_velocities equals each body's point_velocity bit for bit, on every
    motion model of the dynamic and crowd scenes, straight movers with a zero component,
    and a subclass that overrides point_velocity."""
    rng = np.random.default_rng(2)
    bodies: list[Obstacle] = []
    for seed in range(6):
        for family in ("dynamic", "crowd"):
            bodies += [o.dilate(0.25) for o in random_scene(family, "unicycle", seed).obstacles]
    bodies += [Circle((1.0, 2.0), 0.4, ConstantVelocity(v=(0.0, 0.5))),
               Circle((1.0, 2.0), 0.4, ConstantVelocity(v=(0.3, 0.0))),
               _Spun((0.0, 0.0), 0.5, ConstantVelocity(v=(0.2, -0.1)))]
    q = rng.normal(size=(len(bodies), 2)) * 5
    t = rng.uniform(0.0, 30.0, len(bodies)).tolist()
    got = Obstacle.point_velocities(bodies, q, t)
    want = np.array([b.point_velocity(q[i], t[i]) for i, b in enumerate(bodies)])
    assert np.array_equal(got, want)
    assert np.array_equal(np.signbit(got), np.signbit(want))  # (the signs of zeros too)
    assert got[-1][0] == 0.4  # (the override's, not the shortcut's)


def test_sets_with_the_classification_are_those_without():
    """swept_obstacles and approaching_sweeps given the classification of poses_flat give
    the sets they give without it, as WKB; the phases with the far obstacles' sets kept are,
    for the near ones, the phases built without keeping any."""
    rng = np.random.default_rng(4)
    compared = balls = 0
    for seed in range(6):
        for family in ("dynamic", "crowd"):
            items = _items(seed, family)
            est = VelocityEstimator()
            for k in range(3):
                t = 0.2 * k
                poses, flat, tb = poses_flat(items, t)
                poses = np.asarray(poses, dtype=object)
                e = est.update(t, list(poses))
                for v in (1e9, 1.0):  # (a bound of 1 m/s: balls can be the tighter sets)
                    a = swept_obstacles(items, t, 0.2, v, poses, tb)
                    b = swept_obstacles(items, t, 0.2, v, poses)
                    assert _wkb(a) == _wkb(b)
                    if v == 1e9:
                        models = a
                    else:
                        balls += sum(x is not y and not x.equals_exact(y, 0.0)
                                     for x, y in zip(a, models, strict=True))
                    full = np.empty(len(a), dtype=object)
                    full[:] = a
                    p = rng.normal(size=2) * 3
                    got = approaching_sweeps(items, full, poses, p, t, 0.2, e, flat, tb)
                    want = approaching_sweeps(items, full, poses, p, t, 0.2, e, flat)
                    assert _wkb(got) == _wkb(want)
                    near = in_reach(full, p, 2.0)
                    ph = sweep_phases(items, t, 0.2, v, 4, full, near)
                    every = sweep_phases(items, t, 0.2, v, 4)  # (no set kept)
                    for i in range(4):
                        assert _wkb(ph[i][near]) == _wkb(every[i][near])
                        assert all(ph[i][j] is full[j] for j in np.flatnonzero(~near))
                    compared += len(got)
    assert compared > 500
    assert balls > 10  # (the balls' path was taken)
