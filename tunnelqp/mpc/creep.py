r"""Creep along the tunnel: a short certified step for a robot the MPC's fallback would stop.

In a small tunnel (:math:`e_{max}` a few centimetres, when a narrow passage lowered
:math:`\rho`) the real-time iteration's first step can be certified at its stage points but
not along the segment :math:`[p, p_1]`: the QP constrains :math:`\|\hat r(s_1) - p_1\|`
only, and a 0.17 m chord of a curved path leaves a 2 cm tunnel in the middle.  Every QP of
the step fails the certificate, the fallback stands still, and since nothing changes the same
happens at every step (narrow/omnidirectional/1220 of the campaign stood for 45 s with
``mpc: fallback (certificate)`` at every step while a step along the path was certifiable).

The creep: from the robot's own admissible inputs (:func:`tunnelqp.escape.candidate_inputs`,
towards the path point just outside the tunnel ahead), the one whose exact one-step end point
lies nearest to the farthest point of the path, among those whose step passes the MPC's own
certificate (``certify``: the segment lies in the tunnel, the state bounds hold; see
:mod:`tunnelqp.mpc.certificate`).  Progress is the index along the witness grid of the grid
point nearest to the end point; it must exceed the robot's own.  The step is therefore as
safe as any MPC input (the tunnel lies in the free space), and it moves the robot along the
path, so the next step's tunnel starts ahead.  Robots that cannot turn in place (a steering
state) are left to their own remedies (:mod:`tunnelqp.turn`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from tunnelqp.escape import candidate_inputs

__all__ = ["creep_input"]


def creep_input(robot: Any, x: np.ndarray, dt: float, grid: np.ndarray, e_max: float,
                certify: Callable[[np.ndarray], bool]) -> np.ndarray | None:
    r"""The certified input that moves the robot farthest along the path, or None.

    Parameters
    ----------
    robot : tunnelqp.robots.Robot
    x : ndarray, shape (nx,)
        Current state.
    dt : float
    grid : ndarray, shape (n, 2)
        :math:`\hat r` on the MPC's witness grid, in increasing :math:`s`.
    e_max : float
        Tunnel radius: the candidates head for the first grid point after the robot's own
        that is farther than ``e_max`` from it.
    certify : callable
        ``certify(x1)``: the MPC's exact certificate of the step from ``x`` to ``x1``.

    Returns
    -------
    ndarray, shape (nu,) or None
        None when no candidate moves the robot along the path with a certified step, or the
        robot has a steering state (``max_steering``).
    """
    if not robot.turns_in_place or grid.shape[0] < 2:
        return None
    p = np.asarray(robot.h(x), dtype=float)
    d = np.hypot(grid[:, 0] - p[0], grid[:, 1] - p[1])
    j0 = int(np.argmin(d))
    ahead = np.flatnonzero(d[j0:] > e_max)
    j = j0 + int(ahead[0]) if ahead.size else grid.shape[0] - 1
    U = candidate_inputs(robot, x, grid[j] - p, dt)
    X1 = np.array([robot.f(x, u, dt) for u in U])
    P1 = np.array([robot.h(x1) for x1 in X1], dtype=float)
    step = np.hypot(P1[:, 0] - p[0], P1[:, 1] - p[1])
    near = np.argmin(np.hypot(grid[None, :, 0] - P1[:, None, 0],
                              grid[None, :, 1] - P1[:, None, 1]), axis=1)
    # farthest along the path first, then the shorter step
    for k in np.lexsort((step, -near)):
        if near[k] <= j0 or step[k] == 0.0:
            break
        if certify(X1[k]):
            return np.asarray(U[k], dtype=float)
    return None
