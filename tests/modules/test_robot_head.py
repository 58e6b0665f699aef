"""RobotHead: a rate-limited head direction, turning the shortest way round.

World frame, radians, wrapped to (-pi, pi]; max_speed in rad/s; dt = 0.1 s, so the
default 3 rad/s turns at most 0.3 rad per tick.
"""
import math

import numpy as np
import pytest

from ikaros_py.errors import GraphError
from ikaros_py.modules.robots.robot_head import RobotHead
from ikaros_py.testing import ModuleHarness

DT = 0.1


def head(target=True, **params):
    inputs = {"target_direction": np.zeros(1)} if target else {}
    return ModuleHarness(RobotHead, params=params, inputs=inputs, tick_duration=DT)


def drive(h, target, ticks):
    out = []
    for _ in range(ticks):
        h.step(target_direction=np.array([target]))
        out.append(float(h["direction"][0]))
    return np.array(out)


def turned(a, b):
    """Signed shortest turn from a to b."""
    return math.atan2(math.sin(b - a), math.cos(b - a))


@pytest.mark.parametrize("start, target, speed", [(0.0, 2.0, 3.0), (1.0, -2.9, 1.0), (-0.5, 0.2, 0.7),
                                                  (3.0, -3.0, 3.0), (0.3, 0.3, 3.0)])
def test_reaches_the_target_in_the_expected_ticks_and_stays(start, target, speed):
    h = head(initial_direction=start, max_speed=speed)
    delta = abs(turned(start, target))
    need = math.ceil(delta / (speed * DT) - 1e-12)
    d = drive(h, target, need + 20)
    assert d[need - 1] == target if need > 0 else d[0] == target
    assert np.all(d[max(need - 1, 0):] == target)
    if need > 1:
        assert d[need - 2] != target


def test_turns_the_short_way_across_pi():
    h = head(initial_direction=math.radians(170), max_speed=math.radians(30))     # 3 deg per tick
    d = drive(h, math.radians(-170), 10)
    steps = [turned(a, b) for a, b in zip(np.r_[math.radians(170), d[:-1]], d)]
    assert all(s > 0 for s in steps[:7]) and all(s == 0 for s in steps[7:])      # counter-clockwise, 7 ticks
    assert sum(steps) == pytest.approx(math.radians(20))                        # 20 degrees in all
    assert d[-1] == pytest.approx(math.radians(-170))
    assert np.all(np.abs(d) >= math.radians(170) - 1e-12)                        # never near 0 degrees
    assert d[2] > 0 > d[3]                                                      # 179 -> -178: through 180
    assert np.all((d > -math.pi) & (d <= math.pi))


def test_never_exceeds_the_rate():
    rng = np.random.default_rng(3)
    h = head(max_speed=2.0)
    prev = 0.0
    for target in rng.uniform(-4 * math.pi, 4 * math.pi, 300):
        for _ in range(rng.integers(1, 5)):
            h.step(target_direction=np.array([target]))
            now = float(h["direction"][0])
            assert abs(turned(prev, now)) <= 2.0 * DT + 1e-12
            assert -math.pi < now <= math.pi
            prev = now


def test_nan_and_unconnected_hold():
    h = head(initial_direction=1.0)
    drive(h, 1.5, 1)
    assert h["direction"][0] == pytest.approx(1.3)
    d = drive(h, float("nan"), 5)
    assert np.all(d == d[0]) and d[0] == pytest.approx(1.3)
    drive(h, float("inf"), 2)
    assert h["direction"][0] == pytest.approx(1.3)
    free = head(target=False, initial_direction=-2.0)
    for _ in range(5):
        free.step()
    assert free["direction"][0] == -2.0


def test_initial_direction_is_respected_and_wrapped():
    assert head(initial_direction=0.7)["direction"][0] == 0.7          # after init, before any tick
    assert head(initial_direction=4.0)["direction"][0] == pytest.approx(4.0 - 2 * math.pi)
    assert head(initial_direction=-math.pi)["direction"][0] == math.pi
    assert head()["direction"][0] == 0.0


def test_zero_speed_freezes():
    h = head(initial_direction=0.5, max_speed=0.0)
    assert np.all(drive(h, 2.0, 5) == 0.5)


@pytest.mark.parametrize("params, where", [({"max_speed": -1.0}, "max_speed"),
                                           ({"initial_direction": float("nan")}, "initial_direction")])
def test_bad_parameters_are_graph_errors(params, where):
    with pytest.raises(GraphError, match=f"parameter '{where}'"):
        head(**params)
