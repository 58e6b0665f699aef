"""The one shared geometry: angles, closed polylines by arc length; the modules use it."""
import math

import numpy as np
import pytest

from ikaros_py.modules.geometry import (ClosedPolyline, in_visual_field_scalar, sight_blocked, triangle_sweep,
                                        wrap_angle, wrap_angle_scalar)
from ikaros_py.modules.robots import epuck_sim
from ikaros_py.testing import ModuleHarness

from geometry_reference import (SegmentRectTest, distance_to_polyline, in_visual_field,   # tests/modules/
                                segment_rect_intervals, segments_hit_rects)

SQUARE = [[0, 0], [2, 0], [2, 1], [0, 1]]


@pytest.mark.parametrize("a", [math.pi, -math.pi, 3 * math.pi, -3 * math.pi, math.pi + 1e-16, -math.pi - 1e-15,
                               7.0, -7.0, 0.25, -0.25, 1e6])
def test_the_array_and_scalar_wrap_agree_and_land_in_the_half_open_range(a):
    w = wrap_angle_scalar(a)
    assert -math.pi < w <= math.pi
    assert wrap_angle(np.array([a]))[0] == w
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9) and math.isclose(math.sin(w), math.sin(a),
                                                                                   abs_tol=1e-9)


def test_the_epistemic_action_uses_the_shared_wrap():
    from ikaros_py.modules.attention import epistemic_action
    assert epistemic_action.wrap_angle is wrap_angle_scalar


def test_a_closed_polyline_by_arc_length():
    line = ClosedPolyline(SQUARE + [[0, 0]])             # an explicit closing vertex is dropped
    assert line.length == 6.0 and len(line.points) == 4
    assert line.point_at(2.5) == (2.0, 0.5)
    assert line.point_at(6.0 + 0.5) == (0.5, 0.0)        # modulo the length
    assert line.direction_at(3.5) == (-1.0, 0.0)
    assert line.heading_at(2.5) == pytest.approx(math.pi / 2)
    arc, dist = line.project([[1.0, -0.5], [2.5, 0.5], [0.5, 0.9]])
    np.testing.assert_allclose(arc, [1.0, 2.5, 3.0 + 1.5])   # the top edge runs right to left from arc 3
    np.testing.assert_allclose(dist, [0.5, 0.5, 0.1])
    np.testing.assert_array_equal(np.array(line.between(4.5, 0.5)), [[0.5, 1], [0, 1], [0, 0], [0.5, 0]])
    with pytest.raises(ValueError, match="at least 3 distinct points"):
        ClosedPolyline([[0, 0], [1, 1], [1, 1]], min_points=3)


def test_triangle_sweep_rises_falls_and_repeats():
    half = 0.5
    # phase 0 at -half, up to +half after 2 half of travel, back to -half after 4 half
    assert [triangle_sweep(p, half) for p in (0.0, 0.5, 1.0, 1.5, 2.0)] == [-0.5, 0.0, 0.5, 0.0, -0.5]
    phases = np.linspace(0.0, 10.0, 1001)
    offsets = np.array([triangle_sweep(p, half) for p in phases])
    assert np.all(np.abs(offsets) <= half)
    np.testing.assert_allclose(offsets, [triangle_sweep(p + 4 * half, half) for p in phases], atol=1e-12)
    np.testing.assert_allclose(np.abs(np.diff(offsets)), 0.01, atol=1e-9)   # constant speed; it only turns


def test_explore_sweeps_with_the_shared_helper(monkeypatch):
    from ikaros_py.modules.attention import epistemic_action
    calls = []
    monkeypatch.setattr(epistemic_action, "triangle_sweep",
                        lambda *a: calls.append(a) or triangle_sweep(*a))
    poses = np.array([[0.0, 0.0, 0.0]])
    h = ModuleHarness(epistemic_action.EpistemicAction, params={"self_index": 0, "scan_width": 90.0, "linger": 0},
                      inputs={"poses": poses, "attention": np.zeros(2), "visible": np.zeros(1),
                              "certainty": np.zeros(1), "expected_appearance": np.zeros((1, 2)),
                              "time_to_appearance": np.full(1, -1.0)}, tick_duration=0.1)
    h.step()
    assert len(calls) == 1 and calls[0][1] == pytest.approx(math.radians(45.0))   # explore's arc


def test_the_track_scene_and_the_simulator_walk_the_same_polyline():
    from ikaros_py.modules.vision.track_scene import TrackScene
    pts = [[100, 100], [500, 100], [500, 300], [100, 300]]
    scene = ModuleHarness(TrackScene, params={"track": pts, "tunnels": []}).module
    sim = ModuleHarness(epuck_sim.EpuckSim, params={"robots": [[0, 0, 0]], "paths": [pts]}).module
    for s in (0.0, 123.0, 777.7, 1199.0):
        assert scene.point_at(s / scene.lap_length) == pytest.approx(scene.track_line.point_at(s), abs=1e-9)
        assert tuple(sim._tracks[0].point_at(s)[0]) == scene.track_line.point_at(s)


def test_the_simulator_runs_the_wheel_functions_its_tests_check(monkeypatch):
    calls = []
    for name in ("twist_to_wheels", "saturate_wheels", "wheels_to_twist"):
        real = getattr(epuck_sim, name)
        monkeypatch.setattr(epuck_sim, name, lambda *a, _real=real, _name=name, **k: calls.append(_name)
                            or _real(*a, **k))
    h = ModuleHarness(epuck_sim.EpuckSim, params={"robots": [[0, 0, 0]], "paths": [SQUARE], "speed": 0.12})
    h.step()
    h.step()
    assert calls.count("saturate_wheels") == 2 and calls.count("twist_to_wheels") == 2
    assert np.abs(h["wheel_speeds"]).max() <= 6.28 + 1e-12


# -- line of sight and visual field ------------------------------------------------------------------------
def brute_force_hits(p0, p1, rects, samples=2001):
    t = np.linspace(0.0, 1.0, samples)
    pts = p0[:, None, :] + t[None, :, None] * (p1 - p0)[:, None, :]          # (m, s, 2)
    lo, hi = rects[:, :2], rects[:, 2:]
    inside = np.all((pts[:, :, None, :] >= lo) & (pts[:, :, None, :] <= hi), axis=-1)   # (m, s, k)
    return inside.any(axis=1)


def test_segment_rect_test_against_brute_force_sampling():
    rng = np.random.default_rng(12345)
    m, k = 400, 6
    p0 = rng.uniform(-1, 1, (m, 2))
    p1 = p0 + rng.uniform(-0.8, 0.8, (m, 2)) * rng.choice([0.05, 1.0], (m, 1))   # short ones lie inside
    p1[:40, 0] = p0[:40, 0]                                                 # vertical
    p1[40:80, 1] = p0[40:80, 1]                                             # horizontal
    p1[80:90] = p0[80:90]                                                   # points
    c = rng.uniform(-1, 1, (k, 2))
    half = rng.uniform(0.05, 0.5, (k, 2))
    rects = np.concatenate([c - half, c + half], axis=1)
    got = segments_hit_rects(p0, p1, rects)
    brute = brute_force_hits(p0, p1, rects)
    assert np.all(got[brute])                                 # every sampled hit is found
    enter, exit_ = segment_rect_intervals(p0, p1, rects)
    seg_len = np.hypot(*(p1 - p0).T)[:, None]
    only_exact = got & ~brute & (seg_len > 0)                 # hits between samples: tiny overlaps
    overlap = (exit_ - enter)[only_exact] * np.broadcast_to(seg_len, got.shape)[only_exact]
    assert np.all(overlap <= 2 * seg_len.max() / 2000)
    assert brute.sum() > 300 and (got & ~brute).sum() < 10
    # the interval: its ends are on the rectangle, just outside is outside
    lo, hi = rects[:, :2], rects[:, 2:]
    i, j = np.nonzero(got & (seg_len > 0))
    for t in (enter[i, j], exit_[i, j]):
        pt = p0[i] + t[:, None] * (p1 - p0)[i]
        assert np.all(pt >= lo[j] - 1e-12) and np.all(pt <= hi[j] + 1e-12)
    inside_both = np.all((p0[:, None] > lo) & (p0[:, None] < hi) & (p1[:, None] > lo) & (p1[:, None] < hi),
                         axis=-1)
    assert inside_both.sum() > 5 and np.all(got[inside_both])


def test_plain_float_tests_agree_with_the_vectorised_ones():
    rng = np.random.default_rng(7)
    m = 600
    p0 = rng.uniform(-1, 1, (m, 2))
    p1 = p0 + rng.uniform(-0.8, 0.8, (m, 2)) * rng.choice([0.05, 1.0], (m, 1))
    p1[:40, 0] = p0[:40, 0]
    p1[40:80, 1] = p0[40:80, 1]
    p1[80:90] = p0[80:90]
    c = rng.uniform(-1, 1, (6, 2))
    half = rng.uniform(0.05, 0.5, (6, 2))
    rects = np.concatenate([c - half, c + half], axis=1)
    rects[5, 2] = rects[5, 0]                                               # a thin wall
    want = segments_hit_rects(p0, p1, rects).any(axis=1)
    tuples = [tuple(map(float, r)) for r in rects]
    got = [sight_blocked(*map(float, a), *map(float, b), tuples) for a, b in zip(p0, p1)]
    assert got == want.tolist() and 100 < sum(got) < m - 100
    assert not sight_blocked(0.0, 0.0, 1.0, 1.0, [])
    for fov in (10.0, 90.0, 359.0, 360.0):
        heading = float(rng.uniform(-4, 4))
        want = in_visual_field(p0[0], heading, p1, math.radians(fov), 0.9)
        got = [in_visual_field_scalar(*map(float, p0[0]), heading, *map(float, q), 0.5 * math.radians(fov), 0.9)
               for q in p1]
        assert got == want.tolist()
    assert in_visual_field_scalar(0.0, 0.0, math.nan, 0.0, 0.0, 0.5, 1.0)          # the origin itself
    assert not in_visual_field_scalar(0.0, 0.0, math.nan, 0.5, 0.0, 0.5, 1.0)      # NaN heading sees nothing


def test_segment_rect_edge_cases():
    rect = np.array([[0.0, 0.0, 1.0, 1.0]])
    cases = [
        ([0.2, 0.2], [0.8, 0.8], True),       # wholly inside
        ([-1, 0.5], [2, 0.5], True),          # through
        ([-1, 1.0], [2, 1.0], True),          # along the top edge (touching counts)
        ([-1, 1.0 + 1e-9], [2, 1.0 + 1e-9], False),
        ([1.0, -1], [1.0, 2], True),          # along the right edge
        ([1.5, 0.5], [1.5, 0.5], False),      # a point outside
        ([0.5, 0.5], [0.5, 0.5], True),       # a point inside
        ([-0.5, 0.5], [-0.1, 0.5], False),    # stops short
        ([-1, 0], [0, -1], False),            # diagonal missing the corner
        ([-1, 1], [1, -1], True),             # diagonal through the corner (0, 0)
    ]
    p0 = np.array([c[0] for c in cases], float)
    p1 = np.array([c[1] for c in cases], float)
    assert segments_hit_rects(p0, p1, rect)[:, 0].tolist() == [c[2] for c in cases]
    # reversed segments give the same answer
    assert segments_hit_rects(p1, p0, rect)[:, 0].tolist() == [c[2] for c in cases]
    box = [tuple(map(float, rect[0]))]
    for a, b, hit in cases:
        assert sight_blocked(*map(float, a), *map(float, b), box) == hit
        assert sight_blocked(*map(float, b), *map(float, a), box) == hit


def test_segment_rect_test_reuses_its_arrays():
    test = SegmentRectTest([[0, 0, 1, 1], [2, 2, 3, 3]], 3)
    out = np.zeros(3, bool)
    p1 = np.array([[0.5, 0.5], [2.5, 2.5], [-1.0, 0.0]])
    assert test.blocked(np.array([-0.5, -0.5]), p1, out).tolist() == [True, True, False]
    assert SegmentRectTest(np.zeros((0, 4)), 3).blocked(np.zeros(2), p1, out).tolist() == [False] * 3


def test_wrap_angle():
    a = np.array([0.0, math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 2 * math.pi, 1e-300, -1e-17, 7.0, -7.0])
    w = wrap_angle(a)
    assert np.all((w > -math.pi) & (w <= math.pi))
    assert w[1] == math.pi and w[2] == math.pi and w[3] == pytest.approx(math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    assert w[6] == 1e-300 and w[7] == -1e-17                  # in range: unchanged
    for x in a:
        assert wrap_angle_scalar(float(x)) == pytest.approx(float(wrap_angle(x)), abs=1e-15)
    assert wrap_angle_scalar(-math.pi) == math.pi


def test_in_visual_field_helper():
    pts = np.array([[1, 0], [0, 1], [-1, 0], [0.9, 0.5], [0, 0]], float)
    assert in_visual_field(np.zeros(2), 0.0, pts, math.radians(90), 1.5).tolist() == \
        [True, False, False, True, True]
    assert in_visual_field(np.zeros(2), math.pi, pts, math.radians(10), 1.5).tolist() == \
        [False, False, True, False, True]      # across +-pi
    assert in_visual_field(np.zeros(2), 0.0, pts, 2 * math.pi, 0.95).tolist() == [False] * 3 + [False, True]


def test_distance_to_polyline():
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    d = distance_to_polyline([[0.5, -0.2], [0.5, 0.5], [2, 2], [0, 0.3]], square)
    np.testing.assert_allclose(d, [0.2, 0.5, math.sqrt(2), 0.0], atol=1e-15)
    assert distance_to_polyline([[0.5, 0.5]], square, closed=False)[0] == pytest.approx(0.5)
