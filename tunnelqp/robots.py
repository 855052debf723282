r"""Robot models: discrete dynamics, analytic Jacobians, bounds and safe stand-still inputs.

Every model is a discrete-time system obtained by explicit Euler from a kinematic model,

.. math::  x_{k+1} = f(x_k, u_k) = x_k + \Delta t\, g(x_k, u_k), \qquad p_k = h(x_k) = H x_k,

with box input bounds :math:`u_{min} \le u \le u_{max}` and box state bounds
:math:`x_{min} \le x \le x_{max}` (``±inf`` where unbounded).  The tunnel MPC only uses this
interface (``f``, ``jacobians``, ``H``, bounds, ``standstill``, ``stop_and_turn``), so it has no
model-specific code.

Models
------
``Unicycle``        x = (px, py, theta),        u = (v, omega)       (the paper's eq. (11))
``Omnidirectional`` x = (px, py),               u = (vx, vy)
``Bicycle``         x = (px, py, theta, delta), u = (v, delta_dot)   (kinematic, rear-axle point)

Since the Euler step moves the position along a straight line,
:math:`h(x + \tau (f(x,u) - x))` for :math:`\tau \in [0,1]` is the segment travelled during one
period; the MPC's safety certificate checks that segment.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any

import numpy as np

from tunnelqp.errors import InvalidRobotError
from tunnelqp.validation import check_point, check_vector

__all__ = ["Bicycle", "Omnidirectional", "Robot", "Unicycle", "make_robot"]


def _wrap(angle: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _positive(name: str, model: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidRobotError(f"{model} robot: {name}={value!r} is not a number") from None
    if not math.isfinite(v) or v <= 0:
        raise InvalidRobotError(f"{model} robot: {name}={value!r} must be a finite number > 0")
    return v


def _interval(name: str, model: str, value: Any, *, forward: bool = False) -> tuple[float, float]:
    """An input bound ``(lower, upper)``: finite, ``lower < upper`` and containing 0.

    0 must lie in it (the stand-still input must exist).  A zero-width interval (``(0, 0)``)
    fixes the input at 0: the model then cannot do what that input does (move, turn, steer),
    and every step of a controller would fall back, so it is rejected.  ``forward``: the upper
    bound must be > 0 (the speed of a wheeled robot, which moves only for ``v > 0``:
    ``dp_max = v_max dt``).
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidRobotError(
            f"{model} robot: {name}={value!r} is not a pair of numbers"
        ) from None
    if arr.shape != (2,):
        raise InvalidRobotError(f"{model} robot: {name}={value!r} must be a pair (lower, upper)")
    lo, hi = float(arr[0]), float(arr[1])
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise InvalidRobotError(f"{model} robot: {name}={value!r} must be finite")
    if lo > hi:
        raise InvalidRobotError(f"{model} robot: {name}={value!r} has lower bound > upper bound")
    if not (lo <= 0.0 <= hi):
        raise InvalidRobotError(
            f"{model} robot: {name}={value!r} must contain 0 (the stand-still input must exist)"
        )
    if forward and not hi > 0.0:
        raise InvalidRobotError(
            f"{model} robot: {name}={value!r} allows no motion: its upper bound must be > 0")
    if lo == hi:
        raise InvalidRobotError(
            f"{model} robot: {name}={value!r} allows no motion of that input: lower bound "
            "must be < upper bound")
    return lo, hi


class Robot(ABC):
    r"""Abstract discrete-time robot model :math:`x^+ = f(x, u)`, :math:`p = h(x) = Hx`.

    Attributes
    ----------
    radius : float
        Radius of the robot disc [m] (obstacles are dilated by it).
    nx, nu : int
        State and input dimensions.
    state_names, input_names : tuple of str
    u_min, u_max : ndarray, shape (nu,)
        Input box bounds.
    x_min, x_max : ndarray, shape (nx,)
        State box bounds (``±inf`` where unbounded).
    H : ndarray, shape (2, nx)
        Constant position selector, ``h(x) = H @ x``.
    """

    model: str = ""
    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()

    def __init__(self, radius: float) -> None:
        self.radius = _positive("radius", self.model, radius)
        self.nx = len(self.state_names)
        self.nu = len(self.input_names)
        H = np.zeros((2, self.nx))
        H[0, 0] = H[1, 1] = 1.0
        H.flags.writeable = False
        self.H = H
        self.x_min = np.full(self.nx, -np.inf)
        self.x_max = np.full(self.nx, np.inf)

    # ------------------------------------------------------------------ checks
    def _freeze(self) -> None:
        for a in (self.u_min, self.u_max, self.x_min, self.x_max):
            a.flags.writeable = False

    def _check_vector(self, v: Any, what: str, n: int, names: tuple[str, ...]) -> np.ndarray:
        return check_vector(v, f"{self.model} robot: {what}", n, names, InvalidRobotError)

    def check_state(self, x: Any) -> np.ndarray:
        """Return ``x`` as a finite float array of shape (nx,), else raise InvalidRobotError."""
        return self._check_vector(x, "state", self.nx, self.state_names)

    def check_input(self, u: Any) -> np.ndarray:
        """Return ``u`` as a finite float array of shape (nu,), else raise InvalidRobotError."""
        return self._check_vector(u, "input", self.nu, self.input_names)

    @staticmethod
    def _check_dt(dt: float) -> float:
        if not (isinstance(dt, (int, float, np.floating)) and math.isfinite(dt) and dt > 0):
            raise InvalidRobotError(f"sampling time dt={dt!r} must be a finite number > 0")
        return float(dt)

    # ------------------------------------------------------------------ model
    @abstractmethod
    def f(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        """Discrete dynamics (explicit Euler), returns the next state, shape (nx,)."""

    @abstractmethod
    def jacobians(self, x: np.ndarray, u: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        r"""Analytic Jacobians :math:`A = \partial f/\partial x` (nx, nx) and
        :math:`B = \partial f/\partial u` (nx, nu)."""

    def h(self, x: np.ndarray) -> np.ndarray:
        """Position of the robot, ``H @ x``, shape (2,)."""
        x = self.check_state(x)
        return x[self._position_index()]  # H selects two components: exact, no arithmetic

    def _position_index(self) -> np.ndarray:
        """The two state indices that ``H`` selects, found once per ``H`` object (``H`` is
        read-only; assigning a new one is seen by its identity)."""
        cached = self.__dict__.get("_h_index")
        if cached is None or cached[0] is not self.H:
            cached = self._h_index = (self.H, self.H.argmax(axis=1))
        return cached[1]

    def standstill(self, x: np.ndarray) -> np.ndarray:
        """An admissible input with ``f(x, u) = x`` (all bounds contain 0, so u = 0)."""
        self.check_state(x)
        return np.zeros(self.nu)

    @abstractmethod
    def stop_and_turn(self, x: np.ndarray, direction: np.ndarray, dt: float) -> np.ndarray:
        """Admissible input that keeps the position exactly and turns towards ``direction``."""

    @abstractmethod
    def dp_max(self, dt: float) -> float:
        """Largest displacement in one period that is reachable in every direction of motion."""

    def reach(self, x: np.ndarray, dt: float) -> float:
        r"""Largest displacement over one period from ``x`` by any admissible input,
        :math:`\max_{u \in U} \|h(f(x, u)) - h(x)\|` (the robot stays in the disc of this
        radius about :math:`h(x)` throughout the period).  Every model is explicit Euler with
        a displacement linear in :math:`u`, so the norm, convex in :math:`u`, is largest at a
        corner of the input box."""
        pos = self.h(x)
        return max(float(np.hypot(*(self.h(self.f(x, u, dt)) - pos))) for u in self._corners())

    def _corners(self) -> np.ndarray:
        """The corners of the input box, one per row, found once per ``(u_min, u_max)`` pair
        of objects (as :meth:`_position_index`: a new bound is seen by its identity)."""
        cached = self.__dict__.get("_u_corners")
        if cached is None or cached[0] is not self.u_min or cached[1] is not self.u_max:
            corners = np.array(np.meshgrid(*zip(self.u_min, self.u_max, strict=True),
                                           indexing="ij")).reshape(self.nu, -1).T
            cached = self._u_corners = (self.u_min, self.u_max, corners)
        return cached[2]

    def saturate(self, u: np.ndarray) -> np.ndarray:
        """Clip an input to the box ``[u_min, u_max]``."""
        u = self.check_input(u)
        return np.minimum(np.maximum(u, self.u_min), self.u_max)

    def heading(self, x: np.ndarray) -> float | None:
        """Heading angle of the state, or None for a robot without one."""
        return None

    @property
    def turns_in_place(self) -> bool:
        """True unless the robot steers (a car, ``max_steering``): it can change its heading
        without moving.  The liveness rules that need a turn in place (hairpin cut, sliver
        rule, creep) or its absence (multi-point turn) read this one property."""
        return getattr(self, "max_steering", None) is None

    @property
    def max_curvature(self) -> float:
        r"""Largest path curvature [1/m] the robot drives: :math:`\tan\delta_{max}/L` for a
        car (its turning circle has the radius :math:`L/\tan\delta_{max}`), inf for a robot
        that turns in place."""
        lock = getattr(self, "max_steering", None)
        return math.inf if lock is None else math.tan(float(lock)) / float(self.wheelbase)

    @abstractmethod
    def initial_state(self, position: Any, heading: float | None = None) -> np.ndarray:
        """A state at ``position`` (2,) with the given heading (0 when None)."""

    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """Parameters as a plain dict; ``make_robot(**d)`` rebuilds the robot."""

    def state_in_bounds(self, x: np.ndarray, tol: float = 1e-9) -> bool:
        """True when ``x_min - tol <= x <= x_max + tol``."""
        return bool(self.states_in_bounds(x, tol))

    def states_in_bounds(self, X: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """:meth:`state_in_bounds` of each state along the last axis of ``X`` (an array of
        shape ``X.shape[:-1]``; a scalar array for one state)."""
        X = np.asarray(X, dtype=float)
        return np.all(X >= self.x_min - tol, axis=-1) & np.all(X <= self.x_max + tol, axis=-1)

    def _position(self, position: Any) -> np.ndarray:
        return check_point(position, f"{self.model} robot: position", InvalidRobotError)

    # ------------------------------------------------------------------ horizon (MPC hot path)
    def rollout(self, x: np.ndarray, U: np.ndarray, dt: float) -> np.ndarray:
        r"""States along an input sequence: :math:`X_0 = x`, :math:`X_{k+1} = f(X_k, U_k)`.

        Inputs are not re-validated (the caller guarantees shapes and finiteness); models
        override this with a vectorised version that agrees with :meth:`f` to rounding.

        Parameters
        ----------
        x : ndarray, shape (nx,)
        U : ndarray, shape (N, nu)
        dt : float

        Returns
        -------
        ndarray, shape (N + 1, nx)
        """
        X = np.empty((U.shape[0] + 1, self.nx))
        X[0] = x
        for k in range(U.shape[0]):
            X[k + 1] = self.f(X[k], U[k], dt)
        return X

    def stage_jacobians(self, X: np.ndarray, U: np.ndarray, dt: float
                        ) -> tuple[np.ndarray, np.ndarray]:
        r"""Jacobians at every stage: ``A[k], B[k] = jacobians(X[k], U[k], dt)``, k < N.

        Parameters
        ----------
        X : ndarray, shape (N + 1, nx) or (N, nx)
        U : ndarray, shape (N, nu)

        Returns
        -------
        A : ndarray, shape (N, nx, nx)
        B : ndarray, shape (N, nx, nu)
        """
        n = U.shape[0]
        A = np.empty((n, self.nx, self.nx))
        B = np.empty((n, self.nx, self.nu))
        for k in range(n):
            A[k], B[k] = self.jacobians(X[k], U[k], dt)
        return A, B

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self.to_dict().items() if k != "model")
        return f"{type(self).__name__}({params})"


class _Wheeled(Robot):
    r"""Models whose state starts (x, y, theta, ...) and whose input starts with the speed v.

    The largest displacement in one step is :math:`v_{max}\Delta t` (explicit Euler moves the
    position by :math:`v\Delta t` along the heading); further states start at 0.
    """

    v: np.ndarray

    def dp_max(self, dt: float) -> float:
        return float(self.v[1]) * self._check_dt(dt)

    def heading(self, x: np.ndarray) -> float:
        return float(self.check_state(x)[2])

    def _turn_error(self, x: np.ndarray, direction: np.ndarray, dt: float
                    ) -> tuple[np.ndarray, float, float | None]:
        r"""What ``stop_and_turn`` turns by: the checked state and period and
        :math:`\mathrm{wrap}(\angle d - \theta)`, None for a ``direction`` that is not a
        finite non-zero 2-vector (the robot then stands)."""
        x = self.check_state(x)
        dt = self._check_dt(dt)
        d = np.asarray(direction, dtype=float).reshape(-1)
        if d.shape != (2,) or not np.all(np.isfinite(d)) or float(np.hypot(d[0], d[1])) == 0.0:
            return x, dt, None
        return x, dt, _wrap(math.atan2(d[1], d[0]) - x[2])

    def initial_state(self, position: Any, heading: float | None = None) -> np.ndarray:
        p = self._position(position)
        x = np.zeros(self.nx)
        x[:2] = p
        x[2] = 0.0 if heading is None else float(heading)
        return x


class Unicycle(_Wheeled):
    r"""Unicycle, the paper's eq. (11).

    .. math::  f(x,u) = x + \Delta t\,[v\cos\theta,\ v\sin\theta,\ \omega]^T,
               \quad x = (p^x, p^y, \theta),\ u = (v, \omega).

    Parameters
    ----------
    radius : float
    v : (float, float)
        Linear-velocity bounds, must contain 0 (default ``(0, 1.5)`` m/s).
    omega : (float, float)
        Angular-velocity bounds, must contain 0 (default ``(-1.5, 1.5)`` rad/s).
    """

    model = "unicycle"
    state_names = ("px", "py", "theta")
    input_names = ("v", "omega")

    def __init__(self, radius: float, v: Any = (0.0, 1.5), omega: Any = (-1.5, 1.5)) -> None:
        super().__init__(radius)
        self.v = _interval("v", self.model, v, forward=True)
        self.omega = _interval("omega", self.model, omega)
        self.u_min = np.array([self.v[0], self.omega[0]])
        self.u_max = np.array([self.v[1], self.omega[1]])
        self._freeze()

    def f(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        x = self.check_state(x)
        u = self.check_input(u)
        dt = self._check_dt(dt)
        # Python floats: the same IEEE operations as on numpy scalars, without their boxing
        px, py, th = x.tolist()
        v, w = u.tolist()
        c, s = math.cos(th), math.sin(th)
        return np.array([px + dt * v * c, py + dt * v * s, th + dt * w])

    def jacobians(self, x: np.ndarray, u: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        r"""A = I + dt [[0,0,-v sinθ],[0,0,v cosθ],[0,0,0]], B = dt [[cosθ,0],[sinθ,0],[0,1]]."""
        x = self.check_state(x)
        u = self.check_input(u)
        dt = self._check_dt(dt)
        c, s = math.cos(x[2]), math.sin(x[2])
        A = np.eye(3)
        A[0, 2] = -dt * u[0] * s
        A[1, 2] = dt * u[0] * c
        B = np.array([[dt * c, 0.0], [dt * s, 0.0], [0.0, dt]])
        return A, B

    def rollout(self, x: np.ndarray, U: np.ndarray, dt: float) -> np.ndarray:
        """:meth:`Robot.rollout` on Python floats: the operations of :meth:`f`, bit for bit,
        without its per-call validation (a handful of floats: faster than numpy here)."""
        px, py, th = x.tolist()
        out = [px, py, th]
        for v, w in U.tolist():
            c, s = math.cos(th), math.sin(th)
            px, py, th = px + dt * v * c, py + dt * v * s, th + dt * w
            out += (px, py, th)
        return np.array(out).reshape(-1, 3)

    def stage_jacobians(self, X: np.ndarray, U: np.ndarray, dt: float
                        ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`Robot.stage_jacobians`, the entries of :meth:`jacobians` stage by stage."""
        a: list[float] = []
        b: list[float] = []
        for (_, _, th, *_), (v, _) in zip(X.tolist(), U.tolist(), strict=False):
            c, s = math.cos(th), math.sin(th)
            a += (1.0, 0.0, -dt * v * s, 0.0, 1.0, dt * v * c, 0.0, 0.0, 1.0)
            b += (dt * c, 0.0, dt * s, 0.0, 0.0, dt)
        n = U.shape[0]
        return np.array(a).reshape(n, 3, 3), np.array(b).reshape(n, 3, 2)

    def stop_and_turn(self, x: np.ndarray, direction: np.ndarray, dt: float) -> np.ndarray:
        r"""v = 0 and :math:`\omega = \mathrm{clip}(\mathrm{wrap}(\angle d - \theta)/\Delta t)`."""
        x, dt, err = self._turn_error(x, direction, dt)
        if err is None:
            return np.zeros(2)
        w = min(max(err / dt, self.omega[0]), self.omega[1])
        return np.array([0.0, w])


    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "radius": self.radius, "v": list(self.v),
                "omega": list(self.omega)}


class Omnidirectional(Robot):
    r"""Omnidirectional (holonomic) robot, :math:`f(x,u) = x + \Delta t\,u`.

    State x = (px, py), input u = (vx, vy).

    Inputs are boxed, :math:`|v_x|, |v_y| \le v_{max}`; the speed reachable in *every* direction is
    therefore :math:`v_{max}` (the disc inscribed in the box), so ``dp_max(dt) = vmax * dt``.
    """

    model = "omnidirectional"
    state_names = ("px", "py")
    input_names = ("vx", "vy")

    def __init__(self, radius: float, vmax: float = 1.5) -> None:
        super().__init__(radius)
        self.vmax = _positive("vmax", self.model, vmax)
        self.u_min = np.full(2, -self.vmax)
        self.u_max = np.full(2, self.vmax)
        self._freeze()

    def f(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        x = self.check_state(x)
        u = self.check_input(u)
        return x + self._check_dt(dt) * u

    def jacobians(self, x: np.ndarray, u: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """A = I, B = dt I."""
        self.check_state(x)
        self.check_input(u)
        dt = self._check_dt(dt)
        return np.eye(2), dt * np.eye(2)

    def rollout(self, x: np.ndarray, U: np.ndarray, dt: float) -> np.ndarray:
        """:meth:`Robot.rollout` on Python floats (the operations of :meth:`f`, bit for bit)."""
        px, py = x.tolist()
        out = [px, py]
        for vx, vy in U.tolist():
            px, py = px + dt * vx, py + dt * vy
            out += (px, py)
        return np.array(out).reshape(-1, 2)

    def stage_jacobians(self, X: np.ndarray, U: np.ndarray, dt: float
                        ) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`Robot.stage_jacobians` (constant: A = I, B = dt I)."""
        n = U.shape[0]
        eye = np.eye(2)
        return np.broadcast_to(eye, (n, 2, 2)).copy(), np.broadcast_to(dt * eye, (n, 2, 2)).copy()

    def stop_and_turn(self, x: np.ndarray, direction: np.ndarray, dt: float) -> np.ndarray:
        """No heading to turn: the stand-still input."""
        self._check_dt(dt)
        return self.standstill(x)

    def dp_max(self, dt: float) -> float:
        return self.vmax * self._check_dt(dt)

    def initial_state(self, position: Any, heading: float | None = None) -> np.ndarray:
        return self._position(position).copy()

    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "radius": self.radius, "vmax": self.vmax}


class Bicycle(_Wheeled):
    r"""Kinematic bicycle (reference point on the rear axle), steering angle as a bounded state.

    .. math::  f(x,u) = x + \Delta t\,[v\cos\theta,\ v\sin\theta,\ v\tan\delta / L,\
               \dot\delta]^T, \quad x = (p^x, p^y, \theta, \delta),\ u = (v, \dot\delta),

    with :math:`|\delta| \le \delta_{max}` (a state bound the MPC enforces) and box bounds on
    :math:`v` and :math:`\dot\delta`.  A bicycle cannot turn in place: ``stop_and_turn`` keeps the
    position and steers the wheel towards the wanted direction instead.
    """

    model = "bicycle"
    state_names = ("px", "py", "theta", "delta")
    input_names = ("v", "delta_dot")

    def __init__(self, radius: float, wheelbase: float = 0.5, v: Any = (0.0, 1.5),
                 steering_rate: Any = (-1.0, 1.0), max_steering: float = 0.6) -> None:
        super().__init__(radius)
        self.wheelbase = _positive("wheelbase", self.model, wheelbase)
        self.v = _interval("v", self.model, v, forward=True)
        self.steering_rate = _interval("steering_rate", self.model, steering_rate)
        self.max_steering = _positive("max_steering", self.model, max_steering)
        if self.max_steering >= math.pi / 2:
            raise InvalidRobotError(
                f"bicycle robot: max_steering={max_steering!r} must be < pi/2"
            )
        self.u_min = np.array([self.v[0], self.steering_rate[0]])
        self.u_max = np.array([self.v[1], self.steering_rate[1]])
        self.x_min[3] = -self.max_steering
        self.x_max[3] = self.max_steering
        self._freeze()

    def f(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        x = self.check_state(x)
        u = self.check_input(u)
        dt = self._check_dt(dt)
        px, py, th, de = x.tolist()  # Python floats, as in Unicycle.f
        v, dd = u.tolist()
        c, s = math.cos(th), math.sin(th)
        return np.array([px + dt * v * c, py + dt * v * s,
                         th + dt * v * math.tan(de) / self.wheelbase, de + dt * dd])

    def jacobians(self, x: np.ndarray, u: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        r"""Analytic Jacobians.

        Non-zero entries besides :math:`A = I + \dots`: :math:`A_{02}=-\Delta t v\sin\theta`,
        :math:`A_{12}=\Delta t v\cos\theta`, :math:`A_{23}=\Delta t v/(L\cos^2\delta)`;
        :math:`B = \Delta t[[\cos\theta,0],[\sin\theta,0],[\tan\delta/L,0],[0,1]]`.
        """
        x = self.check_state(x)
        u = self.check_input(u)
        dt = self._check_dt(dt)
        c, s = math.cos(x[2]), math.sin(x[2])
        L = self.wheelbase
        A = np.eye(4)
        A[0, 2] = -dt * u[0] * s
        A[1, 2] = dt * u[0] * c
        A[2, 3] = dt * u[0] / (L * math.cos(x[3]) ** 2)
        B = np.zeros((4, 2))
        B[0, 0] = dt * c
        B[1, 0] = dt * s
        B[2, 0] = dt * math.tan(x[3]) / L
        B[3, 1] = dt
        return A, B

    def rollout(self, x: np.ndarray, U: np.ndarray, dt: float) -> np.ndarray:
        """:meth:`Robot.rollout` on Python floats (the operations of :meth:`f`, bit for bit)."""
        L = self.wheelbase
        px, py, th, de = x.tolist()
        out = [px, py, th, de]
        for v, dd in U.tolist():
            c, s = math.cos(th), math.sin(th)
            px, py, th, de = (px + dt * v * c, py + dt * v * s, th + dt * v * math.tan(de) / L,
                              de + dt * dd)
            out += (px, py, th, de)
        return np.array(out).reshape(-1, 4)

    def stage_jacobians(self, X: np.ndarray, U: np.ndarray, dt: float
                        ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`Robot.stage_jacobians`, the entries of :meth:`jacobians` stage by stage."""
        L = self.wheelbase
        a: list[float] = []
        b: list[float] = []
        for (_, _, th, de), (v, _) in zip(X.tolist(), U.tolist(), strict=False):
            c, s = math.cos(th), math.sin(th)
            a += (1.0, 0.0, -dt * v * s, 0.0, 0.0, 1.0, dt * v * c, 0.0,
                  0.0, 0.0, 1.0, dt * v / (L * math.cos(de) ** 2), 0.0, 0.0, 0.0, 1.0)
            b += (dt * c, 0.0, dt * s, 0.0, dt * math.tan(de) / L, 0.0, 0.0, dt)
        n = U.shape[0]
        return np.array(a).reshape(n, 4, 4), np.array(b).reshape(n, 4, 2)

    def stop_and_turn(self, x: np.ndarray, direction: np.ndarray, dt: float) -> np.ndarray:
        r"""Stand still and steer towards ``direction``.

        v = 0; :math:`\delta` moves towards
        :math:`\mathrm{clip}(\mathrm{wrap}(\angle d-\theta), \pm\delta_{max})` as fast as the rate
        bounds allow, keeping :math:`|\delta| \le \delta_{max}`.
        """
        x, dt, err = self._turn_error(x, direction, dt)
        if err is None:
            return np.zeros(2)
        target = min(max(err, -self.max_steering), self.max_steering)
        rate = (target - x[3]) / dt
        lo = max(self.steering_rate[0], (-self.max_steering - x[3]) / dt)
        hi = min(self.steering_rate[1], (self.max_steering - x[3]) / dt)
        if lo > hi:  # state already outside its bound: do not steer further out
            return np.zeros(2)
        return np.array([0.0, min(max(rate, lo), hi)])


    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "radius": self.radius, "wheelbase": self.wheelbase,
                "v": list(self.v), "steering_rate": list(self.steering_rate),
                "max_steering": self.max_steering}


_MODELS: dict[str, type[Robot]] = {
    "unicycle": Unicycle,
    "omnidirectional": Omnidirectional,
    "omni": Omnidirectional,
    "bicycle": Bicycle,
}


def make_robot(model: str | Mapping[str, Any], **params: Any) -> Robot:
    """Build a robot from its model name and parameters (the inverse of ``Robot.to_dict``).

    Parameters
    ----------
    model : str or mapping
        ``"unicycle"``, ``"omnidirectional"`` (alias ``"omni"``) or ``"bicycle"``; or a dict with a
        ``"model"`` key and the parameters (``make_robot(robot.to_dict())``).
    **params
        Constructor parameters (``radius`` is required).

    Raises
    ------
    InvalidRobotError
        Unknown model, unknown or missing parameter, or a bad value.
    """
    if isinstance(model, Mapping):
        merged = dict(model)
        merged.update(params)
        if "model" not in merged:
            raise InvalidRobotError(f"robot definition {dict(model)!r} has no 'model' key")
        model = merged.pop("model")
        params = merged
    if not isinstance(model, str) or model.lower() not in _MODELS:
        raise InvalidRobotError(
            f"unknown robot model {model!r}; known: unicycle, omnidirectional, bicycle"
        )
    cls = _MODELS[model.lower()]
    import inspect

    sig = inspect.signature(cls.__init__)
    known = [p for p in sig.parameters if p != "self"]
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise InvalidRobotError(
            f"{model} robot: unknown parameter(s) {unknown}; known: {', '.join(known)}"
        )
    if "radius" not in params:
        raise InvalidRobotError(f"{model} robot: missing parameter 'radius'")
    return cls(**params)
