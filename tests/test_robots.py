from __future__ import annotations

import math

import numpy as np
import pytest

from tunnelqp.errors import InvalidRobotError
from tunnelqp.robots import Bicycle, Omnidirectional, Robot, Unicycle, make_robot

ROBOTS = [
    Unicycle(0.25),
    Unicycle(0.3, v=(-0.5, 1.0), omega=(-0.7, 2.0)),
    Omnidirectional(0.2, vmax=1.2),
    Bicycle(0.3),
    Bicycle(0.3, wheelbase=0.8, v=(-0.4, 2.0), steering_rate=(-0.5, 1.5), max_steering=0.9),
]
IDS = [repr(r) for r in ROBOTS]


def random_state(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    x = rng.uniform(-5, 5, robot.nx)
    if robot.nx >= 3:
        x[2] = rng.uniform(-4, 4)
    lo = np.where(np.isfinite(robot.x_min), robot.x_min, -5)
    hi = np.where(np.isfinite(robot.x_max), robot.x_max, 5)
    return np.clip(x, lo, hi)


def random_input(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(robot.u_min, robot.u_max)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_jacobians_match_finite_differences(robot: Robot) -> None:
    rng = np.random.default_rng(0)
    dt = 0.2
    eps = 1e-6
    for trial in range(200):
        x, u = random_state(robot, rng), random_input(robot, rng)
        A, B = robot.jacobians(x, u, dt)
        assert A.shape == (robot.nx, robot.nx) and B.shape == (robot.nx, robot.nu), (
            f"seed=0 trial={trial}")
        Afd = np.column_stack([(robot.f(x + eps * e, u, dt) - robot.f(x - eps * e, u, dt))
                               / (2 * eps) for e in np.eye(robot.nx)])
        Bfd = np.column_stack([(robot.f(x, u + eps * e, dt) - robot.f(x, u - eps * e, dt))
                               / (2 * eps) for e in np.eye(robot.nu)])
        np.testing.assert_allclose(A, Afd, atol=1e-7, err_msg=f"seed=0 trial={trial}")
        np.testing.assert_allclose(B, Bfd, atol=1e-7, err_msg=f"seed=0 trial={trial}")


@pytest.mark.parametrize("robot", [r for r in ROBOTS if not isinstance(r, Omnidirectional)],
                         ids=lambda r: repr(r))
def test_stop_and_turn_stands_for_a_direction_it_cannot_turn_to(robot: Robot) -> None:
    """A zero, non-finite or malformed direction gives the stand-still input (v = 0, no
    turn or steering), for every wheeled model; a valid one its turn."""
    x = robot.initial_state((1.0, 2.0), 0.3)
    for d in ((0.0, 0.0), (np.nan, 1.0), (np.inf, 0.0), (1.0, 2.0, 3.0)):
        np.testing.assert_array_equal(robot.stop_and_turn(x, np.array(d), 0.2), np.zeros(2))
    turn = robot.stop_and_turn(x, np.array([-1.0, 0.5]), 0.2)
    assert turn[0] == 0.0 and turn[1] != 0.0


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_standstill_and_stop_and_turn(robot: Robot) -> None:
    rng = np.random.default_rng(1)
    dt = 0.2
    for trial in range(300):
        x = random_state(robot, rng)
        u0 = robot.standstill(x)
        np.testing.assert_array_equal(robot.f(x, u0, dt), x, err_msg=f"seed=1 trial={trial}")
        assert np.all(u0 >= robot.u_min) and np.all(u0 <= robot.u_max), f"seed=1 trial={trial}"
        d = rng.normal(size=2)
        ut = robot.stop_and_turn(x, d, dt)
        assert np.all(ut >= robot.u_min - 1e-12) and np.all(ut <= robot.u_max + 1e-12), (
            f"seed=1 trial={trial}")
        x1 = robot.f(x, ut, dt)
        # the position is kept exactly (bit for bit), the state bounds hold
        np.testing.assert_array_equal(robot.h(x1), robot.h(x), err_msg=f"seed=1 trial={trial}")
        assert robot.state_in_bounds(x1), f"seed=1 trial={trial}"
        np.testing.assert_array_equal(robot.H @ x, robot.h(x), err_msg=f"seed=1 trial={trial}")
        if isinstance(robot, Unicycle):
            # turns towards d: the heading error shrinks (or the target is reached)
            target = math.atan2(d[1], d[0])
            e0 = abs((target - x[2] + math.pi) % (2 * math.pi) - math.pi)
            e1 = abs((target - x1[2] + math.pi) % (2 * math.pi) - math.pi)
            assert e1 < e0 or e1 < 1e-9, f"seed=1 trial={trial}"
            assert e1 <= max(0.0, e0 - min(-robot.omega[0], robot.omega[1]) * dt) + 1e-9, (
                f"seed=1 trial={trial}")
        if isinstance(robot, Bicycle):
            err = (math.atan2(d[1], d[0]) - x[2] + math.pi) % (2 * math.pi) - math.pi
            target = np.clip(err, -robot.max_steering, robot.max_steering)
            assert abs(x1[3] - target) <= abs(x[3] - target) + 1e-12, f"seed=1 trial={trial}"


def test_unicycle_turns_exactly_when_reachable() -> None:
    r = Unicycle(0.25)
    x = np.array([1.0, 2.0, 0.1])
    u = r.stop_and_turn(x, np.array([math.cos(0.3), math.sin(0.3)]), 0.2)
    np.testing.assert_allclose(r.f(x, u, 0.2)[2], 0.3)
    u = r.stop_and_turn(x, np.array([-1.0, 0.0]), 0.2)  # far: full rate
    assert abs(u[1]) == pytest.approx(1.5)


def test_unicycle_model_matches_paper_eq11() -> None:
    r = Unicycle(0.25)
    x = np.array([1.0, -1.0, 0.7])
    u = np.array([1.2, -0.4])
    expected = x + 0.2 * np.array([1.2 * math.cos(0.7), 1.2 * math.sin(0.7), -0.4])
    np.testing.assert_allclose(r.f(x, u, 0.2), expected)
    assert r.dp_max(0.2) == pytest.approx(0.3)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_saturate_and_dp_max(robot: Robot) -> None:
    rng = np.random.default_rng(2)
    dt = 0.2
    for trial in range(100):
        u = rng.uniform(-5, 5, robot.nu)
        us = robot.saturate(u)
        assert np.all(us >= robot.u_min) and np.all(us <= robot.u_max), f"seed=2 trial={trial}"
        inside = np.all(u >= robot.u_min) & np.all(u <= robot.u_max)
        if inside:
            np.testing.assert_array_equal(u, us, err_msg=f"seed=2 trial={trial}")
        # no admissible input moves further than ... and dp_max is reachable in all directions
        x = random_state(robot, rng)
        ui = random_input(robot, rng)
        step = np.linalg.norm(robot.h(robot.f(x, ui, dt)) - robot.h(x))
        assert step <= math.hypot(*np.maximum(abs(robot.u_min), abs(robot.u_max))) * dt + 1e-12, (
            f"seed=2 trial={trial}")
    if isinstance(robot, Omnidirectional):
        for ang in np.linspace(0, 2 * np.pi, 33):
            u = robot.dp_max(dt) / dt * np.array([math.cos(ang), math.sin(ang)])
            assert np.all(np.abs(u) <= robot.vmax + 1e-12)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_round_trip_and_initial_state(robot: Robot) -> None:
    d = robot.to_dict()
    r2 = make_robot(d)
    assert r2.to_dict() == d
    r3 = make_robot(d["model"], **{k: v for k, v in d.items() if k != "model"})
    assert type(r3) is type(robot)
    x = robot.initial_state([1.0, 2.0], 0.5)
    assert x.shape == (robot.nx,)
    np.testing.assert_array_equal(robot.h(x), [1.0, 2.0])
    if robot.heading(x) is not None:
        assert robot.heading(x) == pytest.approx(0.5)
    assert robot.state_in_bounds(x)
    assert robot.state_names and len(robot.state_names) == robot.nx
    assert len(robot.input_names) == robot.nu


@pytest.mark.parametrize(
    ("model", "params", "match"),
    [
        ("tank", {"radius": 0.2}, "unknown robot model"),
        ("unicycle", {"radius": -0.1}, "radius"),
        ("unicycle", {"radius": 0.0}, "radius"),
        ("unicycle", {"radius": float("nan")}, "radius"),
        ("unicycle", {"radius": 0.2, "v": (0.1, 1.0)}, "must contain 0"),
        ("unicycle", {"radius": 0.2, "v": (1.0, 0.0)}, "lower bound > upper"),
        ("unicycle", {"radius": 0.2, "omega": (0.5, 1.0)}, "omega"),
        ("unicycle", {"radius": 0.2, "v": (0.0, 1.0, 2.0)}, "pair"),
        ("unicycle", {"radius": 0.2, "speed": 1.0}, "unknown parameter"),
        ("unicycle", {}, "missing parameter 'radius'"),
        ("omnidirectional", {"radius": 0.2, "vmax": 0.0}, "vmax"),
        ("bicycle", {"radius": 0.2, "wheelbase": -1.0}, "wheelbase"),
        ("bicycle", {"radius": 0.2, "max_steering": 2.0}, "max_steering"),
        ("bicycle", {"radius": 0.2, "steering_rate": (1.0, -1.0)}, "steering_rate"),
    ],
)
def test_bad_parameters(model: str, params: dict, match: str) -> None:
    with pytest.raises(InvalidRobotError, match=match):
        make_robot(model, **params)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_bad_shapes(robot: Robot) -> None:
    x = np.zeros(robot.nx)
    u = np.zeros(robot.nu)
    with pytest.raises(InvalidRobotError, match="state must have shape"):
        robot.f(np.zeros(robot.nx + 1), u, 0.2)
    with pytest.raises(InvalidRobotError, match="input must have shape"):
        robot.f(x, np.zeros(robot.nu + 1), 0.2)
    with pytest.raises(InvalidRobotError, match="not finite"):
        robot.jacobians(np.full(robot.nx, np.nan), u, 0.2)
    with pytest.raises(InvalidRobotError, match="dt"):
        robot.f(x, u, 0.0)
    with pytest.raises(InvalidRobotError, match="position"):
        robot.initial_state([1.0, 2.0, 3.0])


def test_max_curvature_is_the_turning_circle_of_a_car_and_inf_otherwise():
    """One owner of a car's curvature limit (the escape arcs and the turn's leg lengths read
    it): tan(delta_max) / L; a robot that turns in place has none."""
    car = Bicycle(0.25, wheelbase=0.5, max_steering=0.6)
    assert car.max_curvature == pytest.approx(np.tan(0.6) / 0.5)
    assert 1.0 / car.max_curvature == pytest.approx(0.5 / np.tan(0.6))  # R = 0.73 m
    assert Unicycle(0.25).max_curvature == np.inf
    assert Omnidirectional(0.25).max_curvature == np.inf


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_states_in_bounds_is_state_in_bounds_per_row(robot) -> None:
    """The array form answers, row by row, what the one-state form answers: states drawn
    inside, outside and on the state bounds, and with NaN entries."""
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(robot.x_min), robot.x_min, -10.0)
    hi = np.where(np.isfinite(robot.x_max), robot.x_max, 10.0)
    X = rng.uniform(lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo), size=(400, robot.nx))
    X[:50] = np.clip(X[:50], lo, hi)  # inside
    X[50:60] = np.where(np.isfinite(robot.x_max), robot.x_max + 5e-10, X[50:60])  # on, within tol
    X[60:70, 0] = np.nan
    got = robot.states_in_bounds(X)
    assert got.shape == (400,)
    assert got.tolist() == [robot.state_in_bounds(x) for x in X]
    assert got[:60].all() and not got[60:70].any() and not got.all()
    assert robot.states_in_bounds(X.reshape(20, 20, robot.nx)).shape == (20, 20)
