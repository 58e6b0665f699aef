"""VisualFilter and the geometry helpers: visual field, line of sight past obstacles, last seen.

World frame, metres, x right, y up; angles in radians (fov in degrees).  The scout is
row 0 of poses unless a test says otherwise.
"""
import math

import numpy as np
import pytest

from ikaros_py import Runtime, load_graph
from ikaros_py.errors import GraphError
from ikaros_py.modules.geometry import sight_blocked_by_bodies
from ikaros_py.modules.robots.visual_filter import VisualFilter
from ikaros_py.testing import ModuleHarness


def poses(*rows):
    return np.array(rows, dtype=np.float64)


def vf(p, heading=None, **params):
    inputs = {"poses": p}
    if heading is not None:
        inputs["heading"] = np.array([heading], dtype=np.float64)
    return ModuleHarness(VisualFilter, params=params, inputs=inputs)


# -- the module ------------------------------------------------------------------------
def test_target_straight_ahead_is_visible_and_exact():
    h = vf(poses([0, 0, 0], [1.234, 0.0, 2.0]))
    h.step()
    assert h["certainties"].tolist() == [1.0] and h["line_of_sight"].tolist() == [1.0]
    assert h["positions"].tolist() == [[1.234, 0.0]]


@pytest.mark.parametrize("where", [[-1.0, 0.0], [1.0, 1.0], [3.01, 0.0]],
                         ids=["behind", "outside fov", "beyond range"])
def test_out_of_the_field_holds_the_last_seen_position(where):
    h = vf(poses([0, 0, 0], [1.0, 0.1, 0]))
    h.step()
    assert h["certainties"][0] == 1.0
    h.step(poses=poses([0, 0, 0], where + [0]))
    assert h["certainties"][0] == 0.0
    assert h["line_of_sight"][0] == 1.0                       # nothing in the way, just not looking
    assert h["positions"].tolist() == [[1.0, 0.1]]
    h.step(poses=poses([0, 0, 0], [5.0, 5.0, 0]))
    assert h["positions"].tolist() == [[1.0, 0.1]]


def test_never_seen_targets_sit_at_the_scouts_position():
    h = vf(poses([0.3, -0.2, 0], [-1.0, 0.0, 0]))
    h.step()
    assert h["certainties"][0] == 0.0 and h["positions"].tolist() == [[0.3, -0.2]]


def test_range_boundary_is_inclusive():
    h = vf(poses([0, 0, 0], [2.0, 0.0, 0]), range=2.0)
    h.step()
    assert h["certainties"][0] == 1.0
    h.step(poses=poses([0, 0, 0], [2.0 + 1e-9, 0.0, 0]))
    assert h["certainties"][0] == 0.0


def test_another_robots_body_blocks_the_sight_line_unless_turned_off():
    r = 0.037
    # scout at 0, targets straight ahead (row 1) and up at 45 degrees (row 2); robot 3 on the
    # first sight line, robot 4 just over a body radius beside the second one
    p = poses([0, 0, 0], [1.0, 0.0, 0], [1.0, 1.0, 0], [0.5, 0.0, 0], [0.5, 0.5 + (r + 1e-6) * math.sqrt(2), 0])
    h = vf(p, fov=120, targets=[1, 2])
    h.step()
    assert h["certainties"].tolist() == [0.0, 1.0] and h["line_of_sight"].tolist() == [0.0, 1.0]
    # touching the sight line (distance exactly r... minus a hair) blocks, as for obstacles
    p[4, 1] = 0.5 + (r - 1e-6) * math.sqrt(2)
    h.step(poses=p)
    assert h["certainties"].tolist() == [0.0, 0.0]
    # a blocker behind the target or behind the scout does not hide it
    p[3] = [1.0 + 2 * r, 0.0, 0]
    p[4] = [-2 * r, 0.0, 0]
    h.step(poses=p)
    assert h["certainties"][0] == 1.0
    # the paper's rule: robots are points, only obstacles hide
    h = vf(poses([0, 0, 0], [1.0, 0.0, 0], [0.5, 0.0, 0]), targets=[1], robots_occlude=False)
    h.step()
    assert h["certainties"].tolist() == [1.0]
    # the body size is a parameter: a thin robot beside the line no longer blocks
    h = vf(poses([0, 0, 0], [1.0, 0.0, 0], [0.5, 0.02, 0]), targets=[1], body_radius=0.01)
    h.step()
    assert h["certainties"].tolist() == [1.0]


def test_bodies_test_against_sampling():
    rng = np.random.default_rng(3)
    flat = rng.uniform(-1, 1, (30, 3))
    for _ in range(300):
        a, b = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        radius = float(rng.uniform(0.01, 0.2))
        t = np.linspace(0, 1, 4001)[:, None]
        pts = a + t * (b - a)
        want = bool((np.hypot(*(pts[:, None, :] - flat[None, :, :2]).transpose(2, 0, 1)) <= radius).any())
        got = sight_blocked_by_bodies(*map(float, a), *map(float, b), flat.ravel().tolist(), range(30), radius)
        if got != want:                   # only where sampling misses a graze by < one sample step
            d = np.min(np.hypot(*(pts[:, None, :] - flat[None, :, :2]).transpose(2, 0, 1)))
            assert got and d - radius < np.hypot(*(b - a)) / 4000


def test_an_obstacle_between_blocks_and_one_beside_does_not():
    p = poses([0, 0, 0], [2.0, 0.0, 0], [2.0, 0.5, 0])
    h = vf(p, fov=90, obstacles=[[0.9, -0.1, 1.1, 0.1]])
    h.step()
    assert h["certainties"].tolist() == [0.0, 1.0]
    assert h["line_of_sight"].tolist() == [0.0, 1.0]
    assert h["positions"][1].tolist() == [2.0, 0.5]


def test_sight_line_wholly_inside_an_obstacle_is_blocked():
    # scout and target both inside one big rectangle: no edge is crossed
    h = vf(poses([0, 0, 0], [0.5, 0.0, 0]), obstacles=[[-1, -1, 1, 1]])
    h.step()
    assert h["line_of_sight"][0] == 0.0 and h["certainties"][0] == 0.0


def test_line_of_sight_is_reported_outside_the_field_too():
    h = vf(poses([0, 0, 0], [-2.0, 0.0, 0], [-2.0, 1.0, 0]), obstacles=[[-1.1, -0.1, -0.9, 0.1]])
    h.step()
    assert h["line_of_sight"].tolist() == [0.0, 1.0]
    assert h["certainties"].tolist() == [0.0, 0.0]


def test_thin_wall_blocks():
    h = vf(poses([0, 0, 0], [2.0, 0.0, 0]), obstacles=[[1.0, -0.5, 1.0, 0.5]])   # zero width
    h.step()
    assert h["certainties"][0] == 0.0


def test_fov_360_sees_all_around():
    p = poses([0, 0, 0], [-1, 0, 0], [0, -1, 0], [0.5, 0.5, 0], [0, 2.9, 0])
    h = vf(p, fov=360)
    h.step()
    assert h["certainties"].tolist() == [1.0, 1.0, 1.0, 1.0]


def test_heading_input_overrides_the_body_heading():
    p = poses([0, 0, 0], [0, 1.0, 0])                        # target straight up, body looks along +x
    h = vf(p, heading=math.pi / 2)
    h.step()
    assert h["certainties"][0] == 1.0
    h.step(heading=np.array([0.0]))
    assert h["certainties"][0] == 0.0


@pytest.mark.parametrize("fov", [60.0, 10.0, 179.0, 300.0])
def test_visibility_toggles_at_exactly_half_the_fov(fov):
    half = math.radians(fov) / 2
    p = poses([0.2, 0.1, 0], [1.2, 0.1, 0])                  # bearing 0 from the scout
    h = vf(p, heading=0.0, fov=fov)
    for heading, seen in [(half - 1e-9, 1.0), (half + 1e-9, 0.0), (-half + 1e-9, 1.0), (-half - 1e-9, 0.0),
                          (0.0, 1.0)]:
        h.step(heading=np.array([heading]))
        assert h["certainties"][0] == seen, (heading, seen)


def test_targets_default_to_everyone_but_the_scout():
    p = poses([0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0])
    h = vf(p, self_index=2, fov=360, robots_occlude=False)       # (row 1 would hide row 0)
    assert h["positions"].shape == (3, 2)
    h.step()
    assert h["positions"].tolist() == [[0, 0], [1, 0], [3, 0]]
    h2 = vf(p, self_index=2, targets=[3, 0], fov=360, robots_occlude=False)
    h2.step()
    assert h2["positions"].tolist() == [[3, 0], [0, 0]]


def test_field_triangle():
    h = vf(poses([1.0, 2.0, 0], [0, 0, 0]), heading=math.pi / 2, fov=90, range=2.0)
    h.step()
    s = math.sqrt(2)
    np.testing.assert_allclose(h["field"], [[1, 2], [1 - s, 2 + s], [1 + s, 2 + s]], atol=1e-12)


def test_nan_heading_sees_nothing():
    h = vf(poses([0, 0, 0], [1, 0, 0]), heading=float("nan"))
    h.step()
    assert h["certainties"][0] == 0.0


def test_outputs_are_written_in_place_and_ticks_allocate_little():
    import tracemalloc
    h = vf(poses([0, 0, 0], [1, 0, 0], [0, 1, 0]), obstacles=[[0.4, 0.4, 0.6, 0.6]] * 5)
    ids = {k: id(h.module.__dict__[k]) for k in ("positions", "certainties", "line_of_sight", "field")}
    h.step()
    tracemalloc.start()
    for _ in range(50):
        h.module.tick()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 20_000
    assert {k: id(h.module.__dict__[k]) for k in ids} == ids


@pytest.mark.parametrize("params, where", [
    ({"self_index": 2}, "self_index"),
    ({"self_index": -1}, "self_index"),
    ({"fov": 0.0}, "fov"),
    ({"fov": 360.5}, "fov"),
    ({"range": 0.0}, "range"),
    ({"obstacles": [[1, 0, 0, 1]]}, "obstacles"),
    ({"obstacles": [[0, 1, 1, 0]]}, "obstacles"),
    ({"obstacles": [[0, 0, 1]]}, "obstacles"),
    ({"targets": [0]}, "targets"),                            # the scout itself
    ({"targets": [5]}, "targets"),
    ({"body_radius": -0.1}, "body_radius"),
])
def test_bad_parameters_are_graph_errors(params, where):
    with pytest.raises(GraphError, match=f"parameter '{where}'"):
        vf(poses([0, 0, 0], [1, 0, 0]), **params)


def test_a_lone_scout_has_nothing_to_watch():
    with pytest.raises(GraphError, match="parameter 'targets'"):
        vf(poses([0, 0, 0]))


# -- wired in a graph -------------------------------------------------------------------------
def test_sim_head_and_filter_in_a_graph(write):
    write("plug.py", '''
from ikaros_py.modules.robots.epuck_sim import EpuckSim
from ikaros_py.modules.robots.robot_head import RobotHead
from ikaros_py.modules.robots.visual_filter import VisualFilter


class TestEpuckSim(EpuckSim):
    """EpuckSim under another name (the test does not depend on the catalog)."""


class TestRobotHead(RobotHead):
    """RobotHead under another name."""


class TestVisualFilter(VisualFilter):
    """VisualFilter under another name."""
''')
    g = write("g.yaml", """
        tick_duration: 0.1
        plugins: [plug.py]
        modules:
          sim:    {class: TestEpuckSim, params: {robots: [[0, 0, 0], [0.5, 0.5, 0]],
                   paths: [[], [[-0.5, 0.5], [0.5, 0.5], [0.5, 0.8], [-0.5, 0.8]]]}}
          head:   {class: TestRobotHead, params: {initial_direction: 1.5708}}
          filter: {class: TestVisualFilter, params: {self_index: 0, fov: 60, obstacles: [[-0.05, 0.2, 0.05, 0.3]]}}
        connections:
          - {from: sim.poses, to: filter.poses}
          - {from: head.direction, to: filter.heading}
    """)
    rt = Runtime(load_graph(g))
    seen, blocked = [], []
    for _ in range(260):                                      # a lap: 2.6 m at 0.1 m/s
        rt.step()
        seen.append(rt["filter.certainties"][0])
        blocked.append(rt["filter.line_of_sight"][0] == 0.0)
        pos = rt["sim.positions"][1]
        bearing = math.atan2(pos[1], pos[0])
        in_field = abs(bearing - 1.5708) <= math.radians(30)
        assert seen[-1] == (1.0 if in_field and not blocked[-1] else 0.0)
        if seen[-1]:
            assert rt["filter.positions"][0].tolist() == pos.tolist()
    assert 0 < sum(seen) < 260 and any(blocked)
    rt.close()
