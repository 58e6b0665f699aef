"""EpuckSim's branching routes (beyond the paper: a route that forks behind an occluder): a path follower that, each lap,
takes its branch instead of its path with branch_probability, drawn from its rng.
World frame, metres; dt = 0.1 s."""
import numpy as np
import pytest

from ikaros_py.errors import GraphError
from ikaros_py.modules.robots.epuck_sim import EpuckSim
from ikaros_py.testing import ModuleHarness

PATH = [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]]
BRANCH = [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.2, 0.8], [-0.2, 0.62], [-0.8, 0.62]]   # same length, 4.6 m
LAP = 460                                                    # ticks at 0.1 m/s


def sim(p, seed=0, **params):
    return ModuleHarness(EpuckSim, params={"robots": [[0, 0, 0]], "paths": [PATH], "branches": [BRANCH],
                                           "branch_probability": [p], "start": [0.0], **params},
                         seed=seed, tick_duration=0.1)


def drive(h, ticks):
    out = []
    for _ in range(ticks):
        h.step()
        out.append(h["positions"][0].copy())
    return np.array(out)


def on_branch_lane(xy):
    """Ticks at which the robot drives the branch's own stretch (y 0.62, left of x = -0.3)."""
    return (np.abs(xy[:, 1] - 0.62) < 0.03) & (xy[:, 0] < -0.3) & (xy[:, 0] > -0.7)


def test_probability_one_takes_the_branch_from_the_second_lap_on():
    h = sim(1.0)
    xy = drive(h, 3 * LAP + 50)
    assert h.module.route_log[0] == [1, 1, 1]
    assert not on_branch_lane(xy[:LAP - 20]).any()               # the first lap follows the path
    assert on_branch_lane(xy[LAP:2 * LAP]).sum() > 30             # then the branch
    assert h["laps"][0] == 3


def test_probability_zero_never_leaves_the_path():
    h = sim(0.0)
    xy = drive(h, 3 * LAP + 50)
    assert h.module.route_log[0] == [0, 0, 0] and not on_branch_lane(xy).any()
    assert np.abs(xy[:, 1] - 0.8).min() < 0.02                   # the top strand at y 0.8


def test_routes_are_drawn_from_the_rng_with_the_given_probability():
    h = sim(0.3, seed=4)
    drive(h, 20 * LAP)
    log = h.module.route_log[0]
    assert len(log) >= 19 and 0.1 < np.mean(log) < 0.55 and 0 < sum(log) < len(log)   # a 0.3 coin
    again = sim(0.3, seed=4)
    drive(again, 6 * LAP)
    assert again.module.route_log[0] == log[:len(again.module.route_log[0])]          # same seed, same routes


def test_a_branch_must_start_where_its_path_does():
    with pytest.raises(GraphError, match="first vertex"):
        sim(0.5, branches=[[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]])
    with pytest.raises(GraphError, match="no path"):
        ModuleHarness(EpuckSim, params={"robots": [[0, 0, 0]], "paths": [[]], "branches": [BRANCH]})
