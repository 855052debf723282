r"""Reactive crowds: pedestrians of the social force model (Helbing & Molnar 1995).

Each pedestrian :math:`\alpha` (a disc of radius :math:`r_\alpha`, a circle obstacle with a
:class:`SocialForce` motion) walks towards its goal :math:`g_\alpha` at its desired speed
:math:`v^0_\alpha`, reacting to the others, to the robot and to the static obstacles:

.. math::
    \dot v_\alpha = \frac{v^0_\alpha e_\alpha - v_\alpha}{\tau}
        + \sum_{\beta\ne\alpha} w(e_\alpha, f_{\alpha\beta})\, f_{\alpha\beta}
        + w(e_\alpha, f_{\alpha r})\, f_{\alpha r} + \sum_B f_{\alpha B},
    \qquad \dot r_\alpha = v_\alpha,\ \|v_\alpha\| \le v^{max}_\alpha = 1.3\,v^0_\alpha,

with :math:`e_\alpha = (g_\alpha - r_\alpha)/\|g_\alpha - r_\alpha\|`.

* Pedestrians repel by :math:`f_{\alpha\beta} = -\nabla_{r} V_0 e^{-b/\sigma}` with the
  elliptical specification :math:`2b = \sqrt{(\|r\| + \|r - s_\beta e_\beta\|)^2 - s_\beta^2}`,
  :math:`r = r_\alpha - r_\beta`, step :math:`s_\beta = \|v_\beta\|\Delta t_s`:
  :math:`\nabla_r b = \frac{\|r\| + \|r'\|}{4b}\,(\hat r + \hat r')`, :math:`r' = r - s_\beta
  e_\beta`.  The robot is one more such agent (its position and velocity), with its own
  strength ``robot_V0`` and :math:`r` shortened to the gap between the two discs (the
  paper's point pedestrians would otherwise walk into a robot larger than themselves).
* Static obstacles (their edges) repel by :math:`f_{\alpha B} = \frac{U_0}{R}
  e^{-d/R}\,n`, :math:`d` the distance from the pedestrian's disc to the edge, :math:`n` the
  unit vector from the edge's nearest point to the pedestrian.
* Field of view: :math:`w = 1` when the source is within :math:`\varphi` of the walking
  direction (:math:`e\cdot(-f) \ge \|f\|\cos\varphi`), else :math:`c`.

Parameters (:class:`SocialForceParams`) are the paper's: :math:`\tau = 0.5` s,
:math:`V_0 = 2.1` m²/s², :math:`\sigma = 0.3` m, :math:`\Delta t_s = 2` s, :math:`U_0 = 10`
m²/s², :math:`R = 0.2` m, :math:`2\varphi = 200°`, :math:`c = 0.5`, speed cap
:math:`1.3\,v^0`.  Walkers turn back to their start when within ``goal_radius`` of the goal
(pendulum walkers, so that a crowd keeps moving).

Integration: semi-implicit Euler with sub-step :math:`h \le` ``substep``, the speed clipped to
the cap after each sub-step, so positions are piecewise linear in time with speed at most
:math:`v^{max}_\alpha`: :meth:`SocialForce.max_speed` is a true bound, and the future beyond
the crowd's current time (unknown to anyone, the crowd reacts to the robot) lies within
:math:`v^{max}(t - t_{now})` of the last position (:meth:`SocialForce.path`).

Unlike the other motion models this one is **stateful**: the pedestrians' positions are
recorded by a :class:`Crowd` that :func:`tunnelqp.simulation.simulate` builds from the
scenario's obstacles and steps once per period (sub-stepped) with the robot's motion.  Before
a simulation (and for a pedestrian never bound to a crowd) a pedestrian stands at its start.
One crowd per scenario object at a time: do not simulate the same Scenario in two threads.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tunnelqp.compilecache import kernel
from tunnelqp.errors import InvalidObstacleError
from tunnelqp.obstacles import Circle, Motion, register_motion

__all__ = ["Crowd", "SocialForce", "SocialForceParams", "social_force_pedestrians"]


@dataclass(frozen=True)
class SocialForceParams:
    """Social force model parameters (Helbing & Molnar 1995 values; module docstring)."""

    tau: float = 0.5
    V0: float = 2.1
    sigma: float = 0.3
    step_time: float = 2.0
    U0: float = 10.0
    R: float = 0.2
    phi: float = math.radians(100.0)
    c: float = 0.5
    speed_cap: float = 1.3
    robot_V0: float = 2.1
    goal_radius: float = 0.3
    substep: float = 0.02


@dataclass(frozen=True)
class SocialForce(Motion):
    """A pedestrian of a :class:`Crowd`: walks to ``goal`` at desired ``speed`` [m/s].

    ``max_speed`` is the model's cap ``speed_cap * speed`` (``speed_cap`` 1.3).  The link to the
    crowd (``link``) is shared by the copies ``bind`` and ``dilate`` make.
    """

    goal: tuple[float, float] = (0.0, 0.0)
    speed: float = 1.3
    start: tuple[float, float] | None = None
    link: list = field(default_factory=list, compare=False, repr=False)

    kind = "social_force"

    def __post_init__(self) -> None:
        super().__post_init__()
        try:
            g = tuple(float(c) for c in self.goal)
        except (TypeError, ValueError):
            raise InvalidObstacleError(f"social_force: goal must be [x, y], got {self.goal!r}") \
                from None
        if len(g) != 2 or not all(math.isfinite(c) for c in g):
            raise InvalidObstacleError(f"social_force: goal must be [x, y], got {self.goal!r}")
        object.__setattr__(self, "goal", g)
        sp = self.speed
        if isinstance(sp, bool) or not isinstance(sp, (int, float)) or not 0 < sp < math.inf:
            raise InvalidObstacleError(f"social_force: speed must be > 0, got {sp!r}")
        object.__setattr__(self, "speed", float(sp))
        if self.rotation_rate:
            raise InvalidObstacleError("social_force: pedestrians do not rotate")

    def bind(self, origin: np.ndarray) -> SocialForce:
        return SocialForce(goal=self.goal, speed=self.speed,
                           start=tuple(float(c) for c in origin), link=self.link)

    @property
    def v_max(self) -> float:
        return SocialForceParams.speed_cap * self.speed

    def _crowd(self) -> tuple[Crowd, int] | None:
        return self.link[0] if self.link else None

    def displacement(self, t: float) -> np.ndarray:
        cr = self._crowd()
        if cr is None or self.start is None:
            return np.zeros(2)
        return cr[0].position(cr[1], t) - np.asarray(self.start)

    def velocity(self, t: float) -> np.ndarray:
        cr = self._crowd()
        return np.zeros(2) if cr is None else cr[0].velocity(cr[1], t)

    def max_speed(self, t0: float, t1: float) -> float:
        return self.v_max

    def path(self, t0: float, t1: float) -> tuple[np.ndarray, float]:
        cr = self._crowd()
        if cr is None:
            return np.zeros((2, 2)), self.v_max * max(float(t1) - float(t0), 0.0)
        crowd, _ = cr
        t0, t1 = float(t0), float(t1)
        known_end = min(t1, crowd.t)
        times = [t0]
        if known_end > t0:
            inner = crowd.times[(crowd.times > t0) & (crowd.times < known_end)]
            times += [*inner.tolist(), known_end]
        pts = np.array([self.displacement(s) for s in times])
        if len(pts) == 1:
            pts = np.vstack([pts, pts])
        err = self.v_max * max(t1 - max(t0, crowd.t), 0.0)
        return pts, err

    def to_dict(self) -> dict[str, Any]:
        return {"social_force": {"goal": list(self.goal), "speed": self.speed}}


def _social_force_from_spec(spec: Any, rotation_rate: float, owner: str) -> SocialForce:
    if not isinstance(spec, dict) or set(spec) - {"goal", "speed"} or "goal" not in spec:
        raise InvalidObstacleError(
            f"{owner}: social_force must be {{goal: [x, y], speed: s}}, got {spec!r}")
    return SocialForce(goal=spec["goal"], speed=spec.get("speed", 1.3),
                       rotation_rate=rotation_rate)


register_motion("social_force", _social_force_from_spec)


@kernel
def _sf_substep(pos, vel, goal, origin, v0, rad, seg, rob_p, rob_v, rob_r, h, tau, V0, sigma,
                st, U0, R, cos_phi, c, cap, robot_V0, goal_radius):
    """One semi-implicit Euler sub-step of the social force model (in place)."""
    n = pos.shape[0]
    acc = np.zeros((n, 2))
    for i in range(n):
        gx = goal[i, 0] - pos[i, 0]
        gy = goal[i, 1] - pos[i, 1]
        gl = math.sqrt(gx * gx + gy * gy)
        if gl < goal_radius:  # pendulum walker: turn back
            tx = goal[i, 0]
            ty = goal[i, 1]
            goal[i, 0] = origin[i, 0]
            goal[i, 1] = origin[i, 1]
            origin[i, 0] = tx
            origin[i, 1] = ty
            gx = goal[i, 0] - pos[i, 0]
            gy = goal[i, 1] - pos[i, 1]
            gl = math.sqrt(gx * gx + gy * gy)
        ex = gx / gl if gl > 0 else 0.0
        ey = gy / gl if gl > 0 else 0.0
        ax = (v0[i] * ex - vel[i, 0]) / tau
        ay = (v0[i] * ey - vel[i, 1]) / tau
        # other pedestrians and the robot (index n)
        for j in range(n + 1):
            if j == i:
                continue
            if j < n:
                bx, by, vbx, vby, strength = pos[j, 0], pos[j, 1], vel[j, 0], vel[j, 1], V0
            else:
                bx, by, vbx, vby, strength = rob_p[0], rob_p[1], rob_v[0], rob_v[1], robot_V0
            if strength <= 0.0:
                continue
            rx = pos[i, 0] - bx
            ry = pos[i, 1] - by
            rl = math.sqrt(rx * rx + ry * ry)
            if rl < 1e-9 or rl > 10.0:
                continue
            if j == n:  # the robot: distance between the two discs' boundaries
                shrink = max(rl - rad[i] - rob_r, 1e-3) / rl
                rx *= shrink
                ry *= shrink
                rl *= shrink
            vb = math.sqrt(vbx * vbx + vby * vby)
            s = vb * st
            if vb > 0:
                r2x = rx - s * vbx / vb
                r2y = ry - s * vby / vb
            else:
                r2x = rx
                r2y = ry
            r2l = math.sqrt(r2x * r2x + r2y * r2y)
            if r2l < 1e-9:
                r2l = 1e-9
            sq = (rl + r2l) ** 2 - s * s
            b = 0.5 * math.sqrt(sq) if sq > 1e-18 else 1e-9
            mag = strength / sigma * math.exp(-b / sigma) * (rl + r2l) / (4.0 * b)
            fx = mag * (rx / rl + r2x / r2l)
            fy = mag * (ry / rl + r2y / r2l)
            fl = math.sqrt(fx * fx + fy * fy)
            w = 1.0 if -(ex * fx + ey * fy) >= fl * cos_phi else c
            ax += w * fx
            ay += w * fy
        # static obstacles: their edges
        for k in range(seg.shape[0]):
            x0, y0, x1, y1 = seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3]
            dx = x1 - x0
            dy = y1 - y0
            L2 = dx * dx + dy * dy
            lam = 0.0
            if L2 > 0:
                lam = ((pos[i, 0] - x0) * dx + (pos[i, 1] - y0) * dy) / L2
                lam = min(max(lam, 0.0), 1.0)
            nx = pos[i, 0] - (x0 + lam * dx)
            ny = pos[i, 1] - (y0 + lam * dy)
            dl = math.sqrt(nx * nx + ny * ny)
            if dl < 1e-9 or dl > 3.0:
                continue
            d = max(dl - rad[i], 1e-3)
            mag = U0 / R * math.exp(-d / R)
            ax += mag * nx / dl
            ay += mag * ny / dl
        acc[i, 0] = ax
        acc[i, 1] = ay
    for i in range(n):
        vx = vel[i, 0] + h * acc[i, 0]
        vy = vel[i, 1] + h * acc[i, 1]
        sp = math.sqrt(vx * vx + vy * vy)
        vmax = cap * v0[i]
        if sp > vmax:
            vx *= vmax / sp
            vy *= vmax / sp
        vel[i, 0] = vx
        vel[i, 1] = vy
        pos[i, 0] += h * vx
        pos[i, 1] += h * vy


class Crowd:
    """Pedestrians (circle obstacles with :class:`SocialForce` motions) stepped together.

    Parameters
    ----------
    pedestrians : sequence of Circle
        Obstacles with SocialForce motions (their centres are the starts).
    walls : sequence of Obstacle
        Static obstacles the pedestrians avoid (their polygons at ``t = 0``).
    params : SocialForceParams, optional
    """

    def __init__(self, pedestrians: Sequence[Circle], walls: Sequence[Any] = (),
                 params: SocialForceParams | None = None) -> None:
        self.params = params or SocialForceParams()
        self.pedestrians = tuple(pedestrians)
        for o in self.pedestrians:
            if not isinstance(o, Circle) or not isinstance(o.motion, SocialForce):
                raise InvalidObstacleError(
                    f"{getattr(o, 'name', o)!r}: a crowd member must be a circle with a "
                    "social_force motion")
        self._start = np.array([o.center for o in self.pedestrians], dtype=float).reshape(-1, 2)
        self._goal0 = np.array([o.motion.goal for o in self.pedestrians],
                               dtype=float).reshape(-1, 2)
        self._v0 = np.array([o.motion.speed for o in self.pedestrians], dtype=float)
        self._rad = np.array([o.radius for o in self.pedestrians], dtype=float)
        segs = []
        for w in walls:
            xy = np.asarray(w.at(0.0).exterior.coords)
            segs.append(np.hstack([xy[:-1], xy[1:]]))
        self._seg = np.vstack(segs) if segs else np.zeros((0, 4))
        for i, o in enumerate(self.pedestrians):
            o.motion.link[:] = [(self, i)]
        self.reset()

    @classmethod
    def from_obstacles(cls, obstacles: Sequence[Any],
                       params: SocialForceParams | None = None) -> Crowd | None:
        """The crowd of the obstacles with SocialForce motions (the static ones are walls);
        None when there are none."""
        peds = [o for o in obstacles if isinstance(o.motion, SocialForce)]
        if not peds:
            return None
        walls = [o for o in obstacles if o.is_static]
        return cls(peds, walls, params)

    def reset(self) -> None:
        """Back to the starts at ``t = 0``, standing."""
        self.t = 0.0
        self._pos = self._start.copy()
        self._vel = np.zeros_like(self._pos)
        self._goal = self._goal0.copy()
        self._origin = self._start.copy()
        self._times = [0.0]
        self._hist = [self._pos.copy()]
        self._vhist = [self._vel.copy()]
        self.times = np.array(self._times)

    def advance(self, dt: float, robot_position: Callable[[float], np.ndarray],
                robot_velocity: np.ndarray, robot_radius: float = 0.0) -> None:
        """Step the crowd from ``self.t`` to ``self.t + dt``; the robot (a disc of
        ``robot_radius``) is at ``robot_position(s)`` (``s`` in ``[0, dt]``) moving at
        ``robot_velocity``."""
        p = self.params
        m = max(1, math.ceil(dt / p.substep - 1e-9))
        h = dt / m
        rv = np.asarray(robot_velocity, dtype=float)
        t0 = self.t
        for k in range(m):
            rp = np.asarray(robot_position(k * h), dtype=float)
            _sf_substep(self._pos, self._vel, self._goal, self._origin, self._v0, self._rad,
                        self._seg, rp, rv, float(robot_radius), h, p.tau, p.V0, p.sigma,
                        p.step_time, p.U0, p.R, math.cos(p.phi), p.c, p.speed_cap, p.robot_V0,
                        p.goal_radius)
            self._times.append(t0 + (k + 1) * h)
            self._hist.append(self._pos.copy())
            self._vhist.append(self._vel.copy())
        self.t = t0 + dt
        self.times = np.array(self._times)
        self._H = np.array(self._hist)
        self._V = np.array(self._vhist)

    def _arrays(self) -> tuple[np.ndarray, np.ndarray]:
        if len(self._hist) == 1:
            return np.array(self._hist), np.array(self._vhist)
        return self._H, self._V

    def position(self, i: int, t: float) -> np.ndarray:
        """Recorded position of pedestrian ``i`` at ``t`` (linear between sub-steps; the
        last one after the crowd's current time)."""
        H, _ = self._arrays()
        t = float(t)
        if t <= 0:
            return H[0, i].copy()
        if t >= self.t:
            return H[-1, i].copy()
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        t0, t1 = self.times[k], self.times[k + 1]
        lam = (t - t0) / (t1 - t0)
        return H[k, i] + lam * (H[k + 1, i] - H[k, i])

    def velocity(self, i: int, t: float) -> np.ndarray:
        """Velocity of pedestrian ``i`` over the sub-step containing ``t``."""
        _, V = self._arrays()
        t = float(t)
        if t < 0 or t >= self.t:
            return V[-1, i].copy() if t >= self.t else np.zeros(2)
        k = int(np.searchsorted(self.times, t, side="right"))
        return V[min(k, len(V) - 1), i].copy()


def social_force_pedestrians(starts: Any, goals: Any, speeds: Any = 1.3, radius: float = 0.25,
                             name: str = "ped") -> tuple[Circle, ...]:
    """Circle obstacles walking by the social force model (for scene generators).

    Parameters
    ----------
    starts, goals : array_like, shape (n, 2)
    speeds : float or array_like, shape (n,)
        Desired speeds [m/s] (Helbing & Molnar: mean 1.34, sd 0.26).
    radius : float
    name : str
        Prefix of the names (``ped0``, ``ped1``, ...).
    """
    starts = np.asarray(starts, dtype=float).reshape(-1, 2)
    goals = np.asarray(goals, dtype=float).reshape(-1, 2)
    sp = np.broadcast_to(np.asarray(speeds, dtype=float), (len(starts),))
    if goals.shape != starts.shape:
        raise InvalidObstacleError("social_force_pedestrians: starts and goals differ in shape")
    return tuple(Circle(s, radius, SocialForce(goal=tuple(g), speed=float(v)), f"{name}{i}")
                 for i, (s, g, v) in enumerate(zip(starts, goals, sp, strict=True)))

