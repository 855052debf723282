"""Guarantee: each robot's discrete model is the kinematic model it claims, and its safe inputs
keep the position.

The certificate and the simulator both move the robot by ``robot.f``; the no-collision
argument needs (i) ``f`` to be the explicit Euler step of the robot's kinematics (so the
position moves along the straight segment the certificate checks), (ii) that step to be a
consistent discretisation of the continuous motion (within the closed-form Euler error of the
exact arc), and (iii) ``stop_and_turn`` and ``standstill`` to keep the position *exactly*
(the fallback's induction step).

References (hand-written here, no tunnelqp code): the Euler formulas; the exact arcs of the
unicycle and of the bicycle at constant steering (closed form); a fine RK4 integration of the
continuous kinematics (1000 steps) where no closed form exists (bicycle with a steering rate);
for the omnidirectional robot the Euler step is exact, so it must equal RK4 to rounding.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tunnelqp.robots import Bicycle, Omnidirectional, Unicycle

finite = st.floats(-50.0, 50.0, allow_nan=False)
angles = st.floats(-10.0, 10.0)
dts = st.floats(1e-3, 0.5)
frac = st.floats(0.0, 1.0)
sfrac = st.floats(-1.0, 1.0)


def rk4(g, x0: np.ndarray, T: float, n: int = 1000) -> np.ndarray:
    """Classical RK4 of dx/dt = g(x) over [0, T] in n steps."""
    x = np.array(x0, dtype=float)
    h = T / n
    for _ in range(n):
        k1 = g(x)
        k2 = g(x + 0.5 * h * k1)
        k3 = g(x + 0.5 * h * k2)
        k4 = g(x + h * k3)
        x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@settings(max_examples=100)
@given(px=finite, py=finite, th=angles, v=frac, w=sfrac, dt=dts)
def test_unicycle_euler_step_and_exact_arc(px, py, th, v, w, dt):
    r = Unicycle(0.3, v=(0.0, 1.5), omega=(-1.5, 1.5))
    v, w = 1.5 * v, 1.5 * w
    x1 = r.f(np.array([px, py, th]), np.array([v, w]), dt)
    euler = np.array([px + dt * v * math.cos(th), py + dt * v * math.sin(th), th + dt * w])
    np.testing.assert_allclose(x1, euler, rtol=0, atol=1e-12 * (1 + abs(px) + abs(py) + abs(th)))
    # exact arc of the continuous unicycle at constant (v, w)
    # (chord of length v dt sin(a)/a, a = w dt / 2, along th + a: no cancellation at w ~ 0)
    a = 0.5 * w * dt
    chord = v * dt * float(np.sinc(a / math.pi))
    arc = np.array([px + chord * math.cos(th + a), py + chord * math.sin(th + a), th + w * dt])
    # Euler's position error of an arc of length v dt turning by w dt: <= v |w| dt^2 / 2
    err = math.hypot(*(x1[:2] - arc[:2]))
    assert err <= 0.5 * v * abs(w) * dt**2 * (1 + 1e-9) + 1e-12, (err, v, w, dt)
    assert x1[2] == arc[2] or abs(x1[2] - arc[2]) <= 1e-12 * (1 + abs(th))
    # the arc formula itself against RK4 (so the reference is right)
    g = lambda x: np.array([v * math.cos(x[2]), v * math.sin(x[2]), w])  # noqa: E731
    np.testing.assert_allclose(rk4(g, [px, py, th], dt, 200), arc, rtol=0, atol=1e-9)


@settings(max_examples=100)
@given(px=finite, py=finite, vx=sfrac, vy=sfrac, dt=dts)
def test_omnidirectional_step_is_exact(px, py, vx, vy, dt):
    r = Omnidirectional(0.3, vmax=1.5)
    u = np.array([1.5 * vx, 1.5 * vy])
    x1 = r.f(np.array([px, py]), u, dt)
    np.testing.assert_allclose(x1, [px + dt * u[0], py + dt * u[1]], rtol=0, atol=1e-13 * (
        1 + abs(px) + abs(py)))
    np.testing.assert_allclose(rk4(lambda x: u, [px, py], dt, 50), x1, rtol=0,
                               atol=1e-12 * (1 + abs(px) + abs(py)))
    assert math.hypot(*(x1 - [px, py])) <= r.dp_max(dt) * math.sqrt(2) * (1 + 1e-12)


@settings(max_examples=150)
@given(px=finite, py=finite, th=angles, de=st.floats(-0.6, 0.6), v=frac, dd=sfrac, dt=dts,
       L=st.floats(0.2, 2.0))
def test_bicycle_euler_step_and_continuous_motion(px, py, th, de, v, dd, dt, L):
    r = Bicycle(0.3, wheelbase=L, v=(0.0, 1.5), steering_rate=(-1.0, 1.0), max_steering=0.6)
    v = 1.5 * v
    x0 = np.array([px, py, th, de])
    x1 = r.f(x0, np.array([v, dd]), dt)
    euler = np.array([px + dt * v * math.cos(th), py + dt * v * math.sin(th),
                      th + dt * v * math.tan(de) / L, de + dt * dd])
    np.testing.assert_allclose(x1, euler, rtol=0, atol=1e-12 * (1 + abs(px) + abs(py) + abs(th)))

    def g(x):
        return np.array([v * math.cos(x[2]), v * math.sin(x[2]), v * math.tan(x[3]) / L, dd])

    if dd == 0.0:  # constant steering: an exact arc of curvature tan(delta) / L
        a = 0.5 * v * math.tan(de) / L * dt
        chord = v * dt * float(np.sinc(a / math.pi))
        arc = np.array([px + chord * math.cos(th + a), py + chord * math.sin(th + a),
                        th + 2 * a, de])
        np.testing.assert_allclose(rk4(g, x0, dt, 200), arc, rtol=0, atol=1e-9)
    exact = rk4(g, x0, dt, 400)
    # Euler's position error: the heading changes at most by w = v tan(d_max)/L, so the
    # position error is at most v w dt^2 / 2 (the unicycle bound with the largest turn rate)
    w_max = v * math.tan(max(abs(de), abs(de + dt * dd))) / L
    err = math.hypot(*(x1[:2] - exact[:2]))
    assert err <= 0.5 * v * w_max * dt**2 * (1 + 1e-6) + 1e-9, (err, v, w_max, dt)


@settings(max_examples=150)
@given(px=finite, py=finite, th=angles, de=st.floats(-0.6, 0.6), dx=sfrac, dy=sfrac, dt=dts,
       kind=st.sampled_from(["unicycle", "omni", "bicycle"]))
def test_safe_inputs_keep_the_position_exactly(px, py, th, de, dx, dy, dt, kind):
    """stop_and_turn and standstill: the next position equals the current one bit for bit, and
    the state stays within its bounds (the MPC fallback's induction step)."""
    r = {"unicycle": Unicycle(0.3), "omni": Omnidirectional(0.3),
         "bicycle": Bicycle(0.3, max_steering=0.6)}[kind]
    x = {"unicycle": np.array([px, py, th]), "omni": np.array([px, py]),
         "bicycle": np.array([px, py, th, de])}[kind]
    for u in (r.stop_and_turn(x, np.array([dx, dy]), dt), r.standstill(x)):
        assert np.all(u >= r.u_min) and np.all(u <= r.u_max), (kind, u)
        x1 = r.f(x, u, dt)
        assert x1[0] == x[0] and x1[1] == x[1], (kind, x, u, x1)
        assert r.state_in_bounds(x1, tol=1e-12), (kind, x1)
