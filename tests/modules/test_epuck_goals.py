"""EpuckSim's optional input goals: a robot without a path drives to its goal (turn, then drive, at
the sim's speed, with the wheel model and collision rule of the path followers) and stops there;
unconnected (or all NaN) nothing changes.  World frame, metres, radians; 0.1 s per tick."""
import math

import numpy as np
import pytest

from ikaros_py.errors import GraphError
from ikaros_py.modules.robots.epuck_sim import EpuckSim
from ikaros_py.testing import ModuleHarness

NAN2 = [np.nan, np.nan]
LOOP = [[-0.5, -0.3], [0.5, -0.3], [0.5, 0.3], [-0.5, 0.3]]


def sim(goals=None, **params):
    inputs = {} if goals is None else {"goals": np.array(goals, dtype=float)}
    return ModuleHarness(EpuckSim, params=params, inputs=inputs, tick_duration=0.1, seed=0)


def drive(h, goals, ticks):
    """Step with the goals fed every tick; (ticks, n, 3) poses seen after each tick."""
    out = []
    for _ in range(ticks):
        h.step(goals=np.array(goals, dtype=float))
        out.append(h["poses"].copy())
    return np.array(out)


def test_a_goal_is_reached_by_turning_then_driving_and_the_robot_stops_there():
    goal = [0.3, 0.4]
    h = sim([NAN2, goal], robots=[[-0.6, -0.6, 0.0], [0.0, 0.0, 0.0]], speed=0.1)
    poses = drive(h, [NAN2, goal], 120)
    robot = poses[:, 1]
    # the pose at tick k is shown at tick k; tick 0 does not drive (a delayed goal reads 0 there)
    assert np.array_equal(robot[0], [0.0, 0.0, 0.0]) and np.array_equal(robot[1], [0.0, 0.0, 0.0])
    bearing = math.atan2(0.4, 0.3)
    steps = np.linalg.norm(np.diff(robot[:, :2], axis=0), axis=1)
    turning = np.abs(robot[:, 2] - bearing) > 0.1
    # while the goal is more than goal_heading_tolerance off, the robot turns on the spot
    assert turning[1] and np.all(steps[turning[:-1]] < 1e-12)
    # it then drives at the sim's speed, never faster, and never past the goal
    assert steps.max() <= 0.1 * 0.1 + 1e-12 and np.isclose(np.median(steps[steps > 0]), 0.01)
    dist = np.linalg.norm(robot[:, :2] - goal, axis=1)
    assert np.all(np.diff(dist) <= 1e-12)
    arrived = int(np.argmax(dist <= 0.01))
    assert 0 < arrived < 80 and dist[arrived] <= 0.01          # 0.5 m at 0.1 m/s: ~50 ticks + the turn
    assert np.all(robot[arrived:] == robot[arrived])            # and stays put, wheels at rest
    assert np.array_equal(h["wheel_speeds"][1], [0.0, 0.0])
    assert np.array_equal(poses[:, 0], np.broadcast_to([-0.6, -0.6, 0.0], (120, 3)))   # NaN row: no goal


def test_the_wheels_are_those_of_the_model_saturated():
    h = sim([[0.0, 1.0]], robots=[[0.0, 0.0, 0.0]], speed=0.12)
    for _ in range(30):
        h.step(goals=np.array([[0.0, 1.0]]))
        left, right = h["wheel_speeds"][0]
        assert max(abs(left), abs(right)) <= 6.28 + 1e-12


def test_goal_tolerance_is_where_it_stops():
    h = sim([[0.5, 0.0]], robots=[[0.0, 0.0, 0.0]], goal_tolerance=0.1)
    poses = drive(h, [[0.5, 0.0]], 80)
    assert np.isclose(poses[-1, 0, 0], 0.4, atol=1e-9) and poses[-1, 0, 1] == 0.0


def test_a_driver_waits_rather_than_overlap_another_body_or_an_obstacle():
    h = sim([[0.6, 0.0], NAN2], robots=[[0.0, 0.0, 0.0], [0.3, 0.0, 0.0]])
    poses = drive(h, [[0.6, 0.0], NAN2], 80)
    gap = np.linalg.norm(poses[:, 0, :2] - poses[:, 1, :2], axis=1)
    assert gap.min() >= 2 * 0.037 - 1e-12 and gap[-1] < 0.09        # it came up to the other robot and waits
    assert np.array_equal(h["wheel_speeds"][0], [0.0, 0.0])
    h = sim([[0.6, 0.0]], robots=[[0.0, 0.0, 0.0]], obstacles=[[0.3, -0.1, 0.4, 0.1]])
    poses = drive(h, [[0.6, 0.0]], 80)
    assert poses[:, 0, 0].max() <= 0.3 - 0.037 + 1e-12 and poses[-1, 0, 0] > 0.25


def test_a_path_follower_ignores_its_goal_row():
    free = sim(None, robots=[[0, 0, 0]], paths=[LOOP], wheel_noise=0.2)
    told = sim([[0.9, 0.9]], robots=[[0, 0, 0]], paths=[LOOP], wheel_noise=0.2)
    for _ in range(200):
        free.step()
        told.step(goals=np.array([[0.9, 0.9]]))
        assert free["poses"].tobytes() == told["poses"].tobytes()


def test_unconnected_or_all_nan_goals_change_nothing():
    params = dict(robots=[[0, 0, 0], [0.0, -0.6, 1.0], [0.7, -0.7, -2.0]], paths=[LOOP], wheel_noise=0.2,
                  start_shift=1.0)
    free = sim(None, **params)
    nan = sim([NAN2] * 3, **params)
    for _ in range(300):
        free.step()
        nan.step(goals=np.full((3, 2), np.nan))
        for port in ("poses", "positions", "laps", "wheel_speeds"):
            assert free[port].tobytes() == nan[port].tobytes(), port


def test_goals_of_the_wrong_shape_are_a_graph_error():
    with pytest.raises(GraphError, match="goals"):
        sim([[0.1, 0.1]], robots=[[0, 0, 0], [0.5, 0.5, 0]])
