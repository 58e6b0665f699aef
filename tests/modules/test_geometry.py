"""The one shared geometry: angles, closed polylines by arc length; the modules use it."""
import math

import numpy as np
import pytest

from ikaros_py.modules import geometry
from ikaros_py.modules.geometry import ClosedPolyline, wrap_angle, wrap_angle_scalar
from ikaros_py.modules.robots import epuck_sim
from ikaros_py.testing import ModuleHarness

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


def test_the_track_scene_and_the_simulator_walk_the_same_polyline():
    from ikaros_py.modules.vision.track_scene import TrackScene
    pts = [[100, 100], [500, 100], [500, 300], [100, 300]]
    scene = ModuleHarness(TrackScene, params={"track": pts, "tunnels": []}).module
    sim = ModuleHarness(epuck_sim.EpuckSim, params={"robots": [[0, 0, 0]], "paths": [pts]}).module
    for s in (0.0, 123.0, 777.7, 1199.0):
        assert scene.point_at(s / scene.lap_length) == pytest.approx(scene.track_line.point_at(s), abs=1e-9)
        assert tuple(sim._point_at(0, s)[0]) == scene.track_line.point_at(s)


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


def test_the_old_robot_geometry_path_is_the_same_module():
    from ikaros_py.modules.robots import geometry as old
    assert old.wrap_angle is geometry.wrap_angle and old.SegmentRectTest is geometry.SegmentRectTest
