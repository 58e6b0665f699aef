"""EpuckSim: exact differential-drive kinematics, saturation, pure-pursuit path following.

World frame, metres, x right, y up; angles in radians; time in seconds.  The standard
guard path is a 1.0 m x 0.6 m rectangle (perimeter P = 3.2 m), driven at 0.1 m/s with
dt = 0.1 s: a lap takes 32 s = 320 ticks.
"""
import math

import numpy as np
import pytest

from ikaros_py.errors import GraphError
from ikaros_py.modules.robots.epuck_sim import (EpuckSim, diff_drive_step, diff_drive_step_scalar,
                                                saturate_wheels, twist_to_wheels, wheels_to_twist)
from ikaros_py.testing import ModuleHarness

from geometry_reference import distance_to_polyline   # tests/modules/

R, L, WMAX = 0.0205, 0.052, 6.28
VMAX = R * WMAX
RECT = [[-0.5, -0.3], [0.5, -0.3], [0.5, 0.3], [-0.5, 0.3]]
P = 3.2
DT = 0.1


def sim(tick_duration=DT, seed=0, **params):
    return ModuleHarness(EpuckSim, params=params, tick_duration=tick_duration, seed=seed)


def run(h, ticks, *outputs):
    """Step ``ticks`` times; each output recorded after every tick, (ticks, ...) arrays."""
    rec = {k: np.empty((ticks,) + h[k].shape) for k in outputs}
    for t in range(ticks):
        h.step()
        for k in outputs:
            rec[k][t] = h[k]
    return rec


# -- pure kinematics ---------------------------------------------------------------------
def test_exact_step_is_the_anchor_formula():
    rng = np.random.default_rng(1)
    pose = rng.uniform(-3, 3, (200, 3))
    v = rng.uniform(-0.13, 0.13, 200)
    w = rng.uniform(-5, 5, 200)
    dt = 0.37
    got = diff_drive_step(pose, v, w, dt)
    x, y, th = pose.T
    want_x = x + v / w * (np.sin(th + w * dt) - np.sin(th))
    want_y = y - v / w * (np.cos(th + w * dt) - np.cos(th))
    want_th = np.angle(np.exp(1j * (th + w * dt)))
    np.testing.assert_allclose(got[:, 0], want_x, atol=1e-12)
    np.testing.assert_allclose(got[:, 1], want_y, atol=1e-12)
    np.testing.assert_allclose(got[:, 2], want_th, atol=1e-12)
    assert np.all((got[:, 2] > -math.pi) & (got[:, 2] <= math.pi))


def test_the_plain_float_step_and_wheel_functions_agree_with_the_array_ones():
    rng = np.random.default_rng(5)
    pose = rng.uniform(-3, 3, (300, 3))
    v, w = rng.uniform(-0.13, 0.13, 300), rng.uniform(-5, 5, 300)
    w[:5] = 0.0                                                 # straight lines too
    want = diff_drive_step(pose, v, w, 0.1)
    got = [diff_drive_step_scalar(*map(float, p), float(a), float(b), 0.1) for p, a, b in zip(pose, v, w)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    left, right = rng.uniform(-9, 9, 300), rng.uniform(-9, 9, 300)
    for fn in (wheels_to_twist, twist_to_wheels, saturate_wheels):
        arrays = np.transpose(fn(left, right))
        floats = [fn(float(a), float(b)) for a, b in zip(left, right)]
        assert all(type(x) is float for pair in floats for x in pair)
        np.testing.assert_allclose(floats, arrays, rtol=0, atol=1e-12)


def test_exact_step_straight_and_tiny_turn():
    pose = np.array([0.2, -0.1, 0.7])
    straight = diff_drive_step(pose, 0.1, 0.0, 2.0)
    np.testing.assert_allclose(straight, [0.2 + 0.2 * math.cos(0.7), -0.1 + 0.2 * math.sin(0.7), 0.7], atol=1e-15)
    tiny = diff_drive_step(pose, 0.1, 1e-10, 2.0)             # continuous through omega -> 0
    np.testing.assert_allclose(tiny, straight, atol=1e-12)
    assert pose.tolist() == [0.2, -0.1, 0.7]                  # input untouched without out=


def test_fixed_wheels_drive_a_circle_and_return_exactly():
    left, right = 3.0, 5.0
    v, w = wheels_to_twist(left, right)
    assert v == pytest.approx(R * 4.0) and w == pytest.approx(R * 2.0 / L)
    period = 2 * math.pi / w
    n = 1000
    dt = period / n
    pose0 = np.array([0.3, -0.2, 0.4])
    radius = v / w
    centre = pose0[:2] + radius * np.array([-math.sin(0.4), math.cos(0.4)])
    pose = pose0.copy()
    for _ in range(n):
        diff_drive_step(pose, v, w, dt, out=pose)
        assert abs(math.hypot(*(pose[:2] - centre)) - radius) < 1e-12
    np.testing.assert_allclose(pose, pose0, atol=1e-9)


def test_exact_step_agrees_with_fine_euler_integration():
    pose0 = np.array([0.0, 0.0, -2.5])
    v, w, dt = 0.12, 2.3, 0.5
    exact = diff_drive_step(pose0, v, w, dt)
    p = pose0.copy()
    k = 100_000
    h = dt / k
    th = p[2] + w * h * np.arange(k)                              # Euler: heading at each substep start
    p[0] += np.sum(v * h * np.cos(th))
    p[1] += np.sum(v * h * np.sin(th))
    p[2] = math.atan2(math.sin(p[2] + w * dt), math.cos(p[2] + w * dt))
    np.testing.assert_allclose(exact, p, atol=1e-6)


def test_wheel_conversions_and_saturation():
    left, right = twist_to_wheels(0.1, 1.5)
    v, w = wheels_to_twist(left, right)
    assert v == pytest.approx(0.1) and w == pytest.approx(1.5)
    sl, sr = saturate_wheels(np.array([9.0, 1.0, -12.0]), np.array([3.0, 2.0, 6.0]))
    np.testing.assert_allclose(sl, [6.28, 1.0, -6.28])
    np.testing.assert_allclose(sr, [6.28 / 3, 2.0, 3.14])    # ratio kept, only too fast pairs scaled


# -- the module: path following ----------------------------------------------------------
def test_guard_follows_a_rectangle_lap_after_lap():
    h = sim(robots=[[0, 0, 0]], paths=[RECT], speed=0.1)
    ticks = 3 * 320 + 20
    rec = run(h, ticks, "poses", "laps", "wheel_speeds")
    pos = rec["poses"][:, 0, :2]
    laps = rec["laps"][:, 0]
    # laps counts up one at a time, at about P / v = 32 s each
    assert laps[0] == 0 and laps[-1] == 3
    assert set(np.diff(laps)) <= {0.0, 1.0}
    first = [np.argmax(laps >= k) * DT for k in (1, 2, 3)]     # rec[t] is after t + 1 ticks: time t * dt
    for k, t in enumerate(first, start=1):
        assert t == pytest.approx(k * P / 0.1, rel=0.03)
    # close to the path (pure pursuit cuts the corners by about a centimetre)
    after_first_corner = int(12.0 / DT)
    d = distance_to_polyline(pos[after_first_corner:], RECT)
    assert d.max() < 0.02
    assert distance_to_polyline(pos, RECT).max() < 0.02
    # wheels within the limit, speed never above the e-puck's
    assert np.abs(rec["wheel_speeds"]).max() <= WMAX + 1e-12
    step = np.hypot(*np.diff(pos, axis=0).T)
    assert step.max() <= 0.1 * DT + 1e-12
    assert step.mean() == pytest.approx(0.1 * DT, rel=0.02)


def test_start_places_the_robot_on_its_path_heading_along_it():
    h = sim(robots=[[5, 5, 3], [5, 5, 3]], paths=[RECT, RECT], start=[0.0, 0.25])
    # before any tick the outputs show the start poses (and tick 0 shows them too)
    np.testing.assert_allclose(h["poses"], [[-0.5, -0.3, 0.0], [0.3, -0.3, 0.0]], atol=1e-12)
    h.step()
    np.testing.assert_allclose(h["poses"], [[-0.5, -0.3, 0.0], [0.3, -0.3, 0.0]], atol=1e-12)
    np.testing.assert_allclose(h["positions"], h["poses"][:, :2])
    assert h.module.path_length == [pytest.approx(P), pytest.approx(P)]


def test_null_start_keeps_the_given_pose():
    h = sim(robots=[[0.0, -0.25, 0.0]], paths=[RECT], start=[None])
    h.step()
    np.testing.assert_allclose(h["poses"][0], [0.0, -0.25, 0.0])
    run(h, 200)
    assert distance_to_polyline(h["positions"], RECT)[0] < 0.01     # converged onto the path


def test_two_followers_stay_half_a_lap_apart():
    h = sim(robots=[[0, 0, 0], [0, 0, 0]], paths=[RECT, RECT], start=[0.0, 0.5])
    rec = run(h, 2 * 320, "positions")
    m = h.module
    assert (m.progress(1) - m.progress(0)) == pytest.approx(0.0, abs=0.02 * P)    # both drove the same
    # half a lap apart: opposite corners of the loop -> the rectangle's diagonal, or
    # opposite sides' points -> about its height/width; the gap in arc length is P/2
    s0, s1 = m.arc_position(0), m.arc_position(1)
    assert ((s1 - s0) % P) == pytest.approx(P / 2, abs=0.02 * P)
    sep = np.hypot(*(rec["positions"][:, 1] - rec["positions"][:, 0]).T)
    assert sep.min() > 0.55                                   # never close to each other


def test_saturation_slows_down_in_tight_turns():
    small = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]   # 10 cm square at top speed
    h = sim(robots=[[0, 0, 0]], paths=[small], speed=VMAX, lookahead=0.03)
    rec = run(h, 300, "poses", "wheel_speeds")
    ws = rec["wheel_speeds"][:, 0]
    assert np.abs(ws).max() == pytest.approx(WMAX)           # saturated at some ticks
    assert np.abs(ws).max() <= WMAX + 1e-12
    step = np.hypot(*np.diff(rec["poses"][:, 0, :2], axis=0).T)
    assert step.max() <= VMAX * DT + 1e-12
    assert step.min() < 0.9 * VMAX * DT                      # slowed down somewhere
    # wheel speeds of a tick are what moved the robot during it
    v, w = wheels_to_twist(ws[:-1, 0], ws[:-1, 1])
    moved = diff_drive_step(rec["poses"][:-1, 0], v, w, DT)
    np.testing.assert_allclose(moved, rec["poses"][1:, 0], atol=1e-12)


def test_stationary_robots_never_move():
    robots = [[0.1, 0.2, 0.3], [0, 0, 0], [-0.4, 0.5, -2.0]]
    h = sim(robots=robots, paths=[[], RECT])                  # third robot: list shorter -> stationary
    rec = run(h, 150, "poses", "laps", "wheel_speeds")
    for i in (0, 2):
        assert np.all(rec["poses"][:, i] == robots[i])
        assert np.all(rec["wheel_speeds"][:, i] == 0) and np.all(rec["laps"][:, i] == 0)
    assert np.any(rec["wheel_speeds"][:, 1] != 0)


def test_default_is_one_stationary_robot():
    h = sim()
    run(h, 5)
    assert h["poses"].tolist() == [[0.0, 0.0, 0.0]] and h["laps"].tolist() == [0.0]


def test_deterministic():
    params = dict(robots=[[0, 0, 0]] * 3, paths=[RECT, RECT], start=[0.1, 0.7])
    a = run(sim(**params), 400, "poses")["poses"]
    b = run(sim(**params), 400, "poses")["poses"]
    assert np.array_equal(a, b)


# -- bodies: robots never overlap ------------------------------------------------------------
R_BODY = 0.037


def centre_gaps(rec):
    """(ticks, n, n) distances between robot centres, the diagonal at infinity."""
    p = rec["positions"]
    d = np.hypot(*(p[:, :, None, :] - p[:, None, :, :]).transpose(3, 0, 1, 2))
    d[:, np.arange(p.shape[1]), np.arange(p.shape[1])] = np.inf
    return d


def test_robots_driving_head_on_stop_before_they_touch_and_wait():
    # two followers on the same line in opposite directions, one more sitting in the middle of
    # a third one's path
    params = dict(robots=[[0, 0, 0]] * 3 + [[0.5, 1.0, 0.0]],
                  paths=[[[0.0, 0.0], [1.0, 0.0]], [[1.0, 0.0], [0.0, 0.0]], [[0.0, 1.0], [1.0, 1.0]]])
    rec = run(sim(**params), 200, "positions", "wheel_speeds", "laps")
    gaps = centre_gaps(rec)
    assert gaps.min() >= 2 * R_BODY                                         # never overlap
    assert gaps[:, 0, 1].min() < 2 * R_BODY + 0.02                          # but they did come close
    assert gaps[:, 2, 3].min() < 2 * R_BODY + 0.02
    # from then on they wait: positions frozen, wheels at 0, no lap completed
    assert np.all(rec["positions"][-50:] == rec["positions"][-1])
    assert np.all(rec["wheel_speeds"][-50:, :3] == 0.0) and np.all(rec["laps"] == 0)
    # points pass through each other: the same run with body_radius 0 completes laps
    free = run(sim(body_radius=0.0, **params), 200, "laps")
    assert free["laps"][-1, :3].tolist() == [1, 1, 1]


def test_a_guard_queues_behind_a_waiting_one():
    # guard 1 follows guard 0 closely on a loop that a stationary robot blocks: guard 0 waits
    # at the robot, guard 1 behind guard 0, without an overlap
    loop = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.6], [0.0, 0.6]]
    blocked = run(sim(robots=[[0, 0, 0], [0, 0, 0], [1.0, 0.3, 0.0]], paths=[loop, loop], start=[0.05, 0.0]),
                  400, "positions", "laps")
    gaps = centre_gaps(blocked)
    assert gaps.min() >= 2 * R_BODY
    assert gaps[-1, 0, 2] < 2 * R_BODY + 0.02 and gaps[-1, 1, 0] < 2 * R_BODY + 0.02    # a queue
    assert np.all(blocked["laps"][-1] == 0)


def test_robots_never_enter_an_obstacle():
    wall = [0.45, -0.5, 0.55, 0.5]
    rec = run(sim(robots=[[0, 0, 0]], paths=[[[0.0, 0.0], [1.0, 0.0]]], obstacles=[wall]), 150, "positions")
    x = rec["positions"][:, 0, 0]
    assert x.max() <= wall[0] - R_BODY + 1e-12 and x.max() > wall[0] - R_BODY - 0.02
    with pytest.raises(GraphError, match="overlaps an obstacle at the start"):
        sim(robots=[[0.5, 0.0, 0.0]], obstacles=[wall])
    with pytest.raises(GraphError, match="robots 0 and 1 overlap at the start"):
        sim(robots=[[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]])
    sim(robots=[[0.0, 0.0, 0.0], [2 * R_BODY, 0.0, 0.0]])                  # touching is allowed


# -- randomness from the seed ------------------------------------------------------------------
def _start_fractions(h, rows=(0, 1)):
    """The lap fraction (by arc length, 0..1) where each follower started."""
    m = h.module
    return [m.start_fraction(i) for i in rows]


def test_start_shift_and_jitter_draw_the_start_phases_from_the_seed():
    params = dict(robots=[[0, 0, 0]] * 2, paths=[RECT, RECT], start=[0.0, 0.5], start_shift=1.0,
                  start_jitter=0.2)
    phases = {seed: _start_fractions(sim(seed=seed, **params)) for seed in range(6)}
    assert phases[0] == _start_fractions(sim(seed=0, **params))              # same seed, same phases
    assert len({tuple(p) for p in phases.values()}) == 6                      # every seed its own
    for a, b in phases.values():                                              # relative phase 0.5 +- 0.2
        assert 0.3 - 1e-12 <= (b - a) % 1.0 <= 0.7 + 1e-12
    h = sim(seed=4, **params)                                                 # placed on the path there
    assert distance_to_polyline(h["positions"][:2], RECT).max() < 1e-12
    # without shift and jitter the phases are exactly start, whatever the seed
    for seed in (0, 1):
        assert _start_fractions(sim(seed=seed, robots=[[0, 0, 0]] * 2, paths=[RECT, RECT],
                                    start=[0.0, 0.5])) == [0.0, 0.5]


def test_start_jitter_only_moves_followers_with_a_start_fraction():
    h = sim(seed=2, robots=[[0.0, -0.25, 0.0], [0, 0, 0]], paths=[RECT, [[5, 5], [6, 5]]], start=[None, 0.25],
            start_jitter=0.5)
    assert h["poses"][0].tolist() == [0.0, -0.25, 0.0]
    assert _start_fractions(h, rows=(1,))[0] != 0.25


def test_wheel_noise_follows_the_seed_and_the_path_still_holds():
    params = dict(robots=[[0, 0, 0], [0.2, 0.0, 1.0]], paths=[RECT], wheel_noise=0.5)
    a = run(sim(seed=1, **params), 700, "poses", "wheel_speeds")
    b = run(sim(seed=1, **params), 700, "poses", "wheel_speeds")
    c = run(sim(seed=2, **params), 700, "poses", "wheel_speeds")
    quiet = run(sim(seed=1, **{**params, "wheel_noise": 0.0}), 700, "poses")
    assert a["poses"].tobytes() == b["poses"].tobytes()                      # bit-identical for one seed
    assert not np.array_equal(a["poses"], c["poses"])                        # another seed, another run
    assert not np.array_equal(a["poses"], quiet["poses"])
    assert np.all(a["poses"][:, 1] == [0.2, 0.0, 1.0])                       # stationary robots get none
    # noise makes each tick's motion differ from the commanded wheels, pure pursuit keeps it on the path
    assert distance_to_polyline(a["poses"][:, 0, :2], RECT).max() < 0.03
    assert np.abs(a["wheel_speeds"]).max() <= WMAX


def test_two_point_path_goes_there_and_back():
    h = sim(robots=[[0, 0, 0]], paths=[[[0.0, 0.0], [0.5, 0.0]]])
    rec = run(h, int(2 * 1.0 / 0.1 / DT) + 30, "poses", "laps")
    assert rec["laps"][-1, 0] == 2
    assert rec["poses"][:, 0, 0].max() < 0.55 and rec["poses"][:, 0, 0].min() > -0.05


# -- bad parameters -------------------------------------------------------------------------
@pytest.mark.parametrize("params, where", [
    ({"robots": [[0, 0]]}, "robots"),
    ({"robots": [[0, 0, "a"]]}, "robots"),
    ({"robots": []}, "robots"),
    ({"paths": [[[0, 0]]]}, "paths"),
    ({"paths": [[[0, 0], [0, 0]]]}, "paths"),
    ({"paths": [[[0, 0], [1]]]}, "paths"),
    ({"paths": [[], []]}, "paths"),                            # more paths than robots
    ({"speed": 0.13, "paths": [RECT]}, "speed"),
    ({"speed": 0.0}, "speed"),
    ({"lookahead": 0.0}, "lookahead"),
    ({"wheel_radius": -1.0}, "wheel_radius"),
    ({"start": [1.5], "paths": [RECT]}, "start"),
    ({"start": [0.0, 0.0]}, "start"),
    ({"start_shift": 1.5}, "start_shift"),
    ({"start_jitter": -0.1}, "start_jitter"),
    ({"wheel_noise": -1.0}, "wheel_noise"),
    ({"wheel_noise": float("inf")}, "wheel_noise"),
    ({"body_radius": -0.01}, "body_radius"),
    ({"obstacles": [[0, 0, 1]]}, "obstacles"),
    ({"obstacles": [[1, 0, 0, 1]]}, "obstacles"),
])
def test_bad_parameters_are_graph_errors(params, where):
    with pytest.raises(GraphError, match=f"parameter '{where}'"):
        sim(**params)


def test_parameters_with_a_unit_declare_it():
    units = {n: p.unit for n, p in EpuckSim.parameters.items()}
    assert units == {"robots": "m, m, rad", "paths": "m", "speed": "m/s", "wheel_radius": "m", "axle": "m",
                     "max_wheel_speed": "rad/s", "lookahead": "m", "start": "laps", "start_shift": "laps",
                     "start_jitter": "laps", "obstacles": "m", "body_radius": "m", "wheel_noise": "rad/s",
                     "branches": "m", "branch_probability": None, "goal_tolerance": "m",
                     "goal_heading_tolerance": "rad"}


def test_the_kinematics_and_the_track_live_in_their_own_files():
    from ikaros_py.modules.robots import epuck_sim, kinematics, track
    for name in ("diff_drive_step", "diff_drive_step_scalar", "saturate_wheels", "twist_to_wheels",
                 "wheels_to_twist"):
        assert getattr(epuck_sim, name) is getattr(kinematics, name)      # re-exported, one definition
    assert epuck_sim._Track is track.Track
