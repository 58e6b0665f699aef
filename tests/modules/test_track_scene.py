"""TrackScene: motion along the track, tunnels that hide the car, laps, determinism,
speed profiles, custom (hairpin) tracks and parameter validation."""
import math

import numpy as np
import pytest

from ikaros_py import GraphError, Runtime, load_graph
from ikaros_py.modules.vision.track_scene import TrackScene
from ikaros_py.testing import ModuleHarness

RED = (220, 30, 30)
CAR_AREA = 24 * 24 * 0.6      # default car: 24 x 14.4 px rectangle


def car_pixels(image, color=RED, tol=0.06):
    """Mask of pixels whose rg chromaticity is within tol of color (and not dark)."""
    rgb = image.astype(np.float32)
    total = rgb.sum(axis=2)
    chroma = rgb[..., :2] / np.maximum(total, 1.0)[..., None]
    want = np.array(color[:2], float) / sum(color)
    return (np.linalg.norm(chroma - want, axis=2) < tol) & (total > 0.5 * sum(color))


def car_pixels_near(image, pos, radius=48, **kw):
    """(count, mean x, mean y) of car-coloured pixels in a window around pos; the rest of
    the frame is checked to hold none (on every 8th call, to keep the tests fast)."""
    car_pixels_near.calls = getattr(car_pixels_near, "calls", 0) + 1
    x0, y0 = max(0, int(pos[0]) - radius), max(0, int(pos[1]) - radius)
    window = car_pixels(image[y0:y0 + 2 * radius, x0:x0 + 2 * radius], **kw)
    if car_pixels_near.calls % 8 == 0:
        assert car_pixels(image, **kw).sum() == window.sum()
    ys, xs = np.nonzero(window)
    if len(xs) == 0:
        return 0, None, None
    return len(xs), xs.mean() + x0, ys.mean() + y0


def scene(**params):
    seed = params.pop("seed", 0)
    return ModuleHarness(TrackScene, params=params, seed=seed)


def run(h, n):
    """Step n ticks; return lists of (image copy, position, occluded, lap, fraction)."""
    out = []
    for _ in range(n):
        h.step()
        out.append((h["image"].copy(), h["true_position"].copy(), h["occluded"][0], h["lap"][0],
                    h.module.fraction))
    return out


def arc_to_tunnel(f, a, b, L):
    """Signed arc distance (pixels) of fraction f to the interval [a, b] (a < b):
    negative inside (minus the distance to the nearer end), positive outside."""
    if a <= f <= b:
        return -min(f - a, b - f) * L
    return min((a - f) % 1.0, (f - b) % 1.0) * L


def test_outputs_shapes_and_dtypes():
    h = scene(width=320, height=200)
    h.step()
    assert h["image"].shape == (200, 320, 3) and h["image"].dtype == np.uint8
    assert h["true_position"].shape == (2,) and h["occluded"].shape == (1,) and h["lap"].shape == (1,)


def test_car_moves_speed_pixels_of_arc_per_tick():
    h = scene(speed=5.0)
    m = h.module
    frames = run(h, 40)                       # stays on the bottom straight (fractions 0..0.15)
    pos = np.array([p for _, p, *_ in frames])
    steps = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    np.testing.assert_allclose(steps, 5.0, atol=1e-9)
    assert np.all(np.diff(pos[:, 0]) > 0)     # left to right along the bottom
    # Everywhere (bends included) the position is the track point at start + k * speed.
    frames = run(h, 300)
    for k, (_, p, *_rest) in enumerate(frames, start=40):
        np.testing.assert_allclose(p, m.point_at(5.0 * k / m.lap_length), atol=1e-6)


def test_occluded_exactly_inside_tunnels_and_car_hidden_there():
    h = scene(speed=3.0)
    m = h.module
    (a, b), = m.tunnel_intervals
    L = m.lap_length
    seen_hidden = seen_visible = seen_edge = 0
    for image, pos, occ, _, f in run(h, int(L / 3) + 2):
        assert occ == (1.0 if a <= f <= b else 0.0)
        count, cx, cy = car_pixels_near(image, pos)
        d = arc_to_tunnel(f, a, b, L)
        if d < -(12 + 2):                      # centre more than half a car length inside
            assert count == 0, f"car pixels visible deep inside the tunnel at fraction {f}"
            seen_hidden += 1
        elif d > 12 + 2:                       # fully outside: the whole car is visible there
            assert count > 0.8 * CAR_AREA
            assert abs(cx - pos[0]) < 1.0 and abs(cy - pos[1]) < 1.0
            seen_visible += 1
        else:
            seen_edge += 1
    assert seen_hidden > 20 and seen_visible > 100 and seen_edge > 5


def test_visible_area_shrinks_gradually_when_entering():
    h = scene(speed=3.0)
    m = h.module
    (a, _b), = m.tunnel_intervals
    L = m.lap_length
    areas = []
    for image, pos, _, _, f in run(h, int(a * L / 3) + 12):
        if abs(f - a) * L <= 16:               # the car's nose to tail crossing the portal
            areas.append(car_pixels_near(image, pos)[0])
    assert areas[0] > 0.8 * CAR_AREA and areas[-1] == 0
    assert all(x >= y for x, y in zip(areas, areas[1:])), areas
    partial = [x for x in areas if 0.1 * CAR_AREA < x < 0.9 * CAR_AREA]
    assert len(partial) >= 4, areas            # several ticks of partial visibility


def test_frames_change_only_around_the_car():
    """Everything but the car is static, also next to a tunnel (where patches are blended)."""
    h = scene(speed=3.0)
    m = h.module
    frames = run(h, int(m.tunnel_intervals[0][0] * m.lap_length / 3) + 30)
    yy, xx = np.mgrid[:480, :640]
    for (im0, p0, *_), (im1, p1, *_r) in zip(frames, frames[1:]):
        changed = np.any(im0 != im1, axis=2)
        near = (np.hypot(xx - p0[0], yy - p0[1]) < 16) | (np.hypot(xx - p1[0], yy - p1[1]) < 16)
        assert not np.any(changed & ~near)


def test_wrapping_tunnel_hides_the_car_at_the_start():
    h = scene(tunnels=[[0.9, 0.05]], speed=2.0)
    image, _, occ, _, f = run(h, 1)[0]
    assert occ == 1.0 and f == 0.0 and car_pixels(image).sum() == 0
    assert h.module.in_tunnel(0.95) and h.module.in_tunnel(0.02) and not h.module.in_tunnel(0.5)


def test_lap_counts_full_lap_lengths_from_the_start_fraction():
    h = scene(speed=10.0, start=0.5)
    L = h.module.lap_length
    frames = run(h, int(2.5 * L / 10))
    laps = [lap for *_, lap, _ in frames]
    expected = [math.floor(10.0 * k / L) for k in range(len(frames))]
    assert laps == expected
    assert laps[0] == 0 and max(laps) == 2
    first = laps.index(1)                     # not when passing fraction 0 (half a lap in)
    assert first == math.ceil(L / 10)


def test_same_seed_same_images_different_seed_different():
    params = dict(noise=6.0, distractors=3, lighting=0.2)
    a, b, c = scene(seed=1, **params), scene(seed=1, **params), scene(seed=2, **params)
    for _ in range(5):
        a.step(), b.step(), c.step()
        assert np.array_equal(a["image"], b["image"])
        assert not np.array_equal(a["image"], c["image"])
    # Noise is really there: a flat background patch is not flat.
    assert a["image"][:40, :40].std() > 3


def test_distractors_are_drawn_and_not_car_coloured():
    h = scene(distractors=5)
    m = h.module
    yy, xx = np.mgrid[:480, :640]
    for image, pos, *_ in run(h, 20):
        mask = car_pixels(image, tol=0.1)
        assert not np.any(mask & (np.hypot(xx - pos[0], yy - pos[1]) > 16))
    plain = scene()
    plain.step()
    # The balls changed pixels away from the car, and they move.
    assert np.count_nonzero(np.any(image != plain["image"], axis=2)) > 5 * 0.5 * (0.4 * 24) ** 2
    before = m.distractor_positions.copy()
    h.step()
    assert not np.allclose(before, m.distractor_positions)


def test_speed_profile_changes_the_displacement():
    # values at fractions 0, .25, .5, .75: slow on the bottom straight (0..0.26), fast on the top one
    h = scene(speed=[2.0, 2.0, 8.0, 8.0])
    m = h.module
    frames = run(h, 600)
    pos = np.array([p for _, p, *_ in frames])
    frac = np.array([f for *_, f in frames])
    steps = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    bottom = (frac[:-1] > 0.01) & (frac[:-1] < 0.24) & (frac[1:] < 0.25)
    top = (frac[:-1] > 0.51) & (frac[1:] < 0.74) & (frac[1:] > frac[:-1])
    assert bottom.sum() > 50 and top.sum() > 20
    np.testing.assert_allclose(steps[bottom], 2.0, atol=1e-9)
    np.testing.assert_allclose(steps[top], 8.0, atol=1e-9)
    ramp = (frac[:-1] > 0.3) & (frac[:-1] < 0.45)     # interpolated between 2 and 8
    travelled = np.diff(frac)[ramp] * m.lap_length
    expected = 2.0 + 6.0 * (frac[:-1][ramp] - 0.25) / 0.25
    np.testing.assert_allclose(travelled, expected, atol=1e-6)


# A track whose tunnel hides a U-turn: right along y=300, hairpin at x~520, back left
# along y=260, closing the loop through the top-left of the image.
HAIRPIN = [[100, 300], [500, 300], [515, 296], [520, 280], [515, 264], [500, 260],
           [150, 260], [150, 120], [60, 120], [60, 300]]


def _arc(points, upto):
    p = np.array(points, float)
    return float(np.sum(np.linalg.norm(np.diff(p[:upto + 1], axis=0), axis=1)))


def test_tunnel_over_a_hairpin_reverses_the_cars_direction():
    closed = HAIRPIN + [HAIRPIN[0]]
    L = _arc(closed, len(HAIRPIN))
    enter = (_arc(closed, 1) - 80) / L        # 80 px before the hairpin on the lower strand
    leave = (_arc(closed, 5) + 80) / L        # 80 px after it on the upper strand
    h = scene(track=HAIRPIN, tunnels=[[enter, leave]], speed=4.0)
    m = h.module
    assert m.lap_length == pytest.approx(L)
    assert m.tunnel_entries[0] == pytest.approx((420.0, 300.0))
    assert m.tunnel_exits[0] == pytest.approx((420.0, 260.0))
    frames = run(h, int(L / 4))
    centroids, hidden = [], 0
    for image, pos, occ, _, f in frames:
        count, cx, cy = car_pixels_near(image, pos)
        d = arc_to_tunnel(f, enter, leave, L)
        assert occ == (1.0 if enter <= f <= leave else 0.0)
        if d < -14:
            assert count == 0
            hidden += 1
        centroids.append((cx, cy) if d > 14 and count else None)
    assert hidden > 20
    k_in = max(i for i, (*_, f) in enumerate(frames) if f < enter and centroids[i] is not None)
    k_out = min(i for i, (*_, f) in enumerate(frames) if enter < f and f > leave and centroids[i] is not None)
    (x0, y0), (x1, _) = centroids[k_in - 3], centroids[k_in]
    (x2, y2), (x3, _) = centroids[k_out], centroids[k_out + 3]
    assert x1 - x0 > 10 and abs(y0 - 300) < 1          # entering: moving right on y = 300
    assert x3 - x2 < -10 and abs(y2 - 260) < 1         # leaving: moving left on y = 260
    # The band covers both strands and the gap between them around the hairpin.
    tunnel = np.array((92, 70, 52))
    for x, y in [(480, 300), (480, 280), (480, 260), (525, 280)]:
        assert np.abs(frames[0][0][y, x].astype(int) - tunnel).max() <= 1, (x, y)


@pytest.mark.parametrize("param, value, words", [
    ("track", [[0, 0], [10, 10]], "at least 3"),
    ("track", [[0, 0], [10, 10], [20, 30, 4]], "entry [2] must have 2 entries"),
    ("track", ["a", "b", "c"], "entry [0] must be a list (a list of shape (n, 2) of float)"),
    ("track", [[0, 0], [0, 0], [0, 0], [0, 0]], "at least 3"),
    ("tunnels", [[0.2, 1.5]], "entry [0][1] must be <= 1.0"),
    ("tunnels", [[-0.1, 0.2]], "entry [0][0] must be >= 0.0"),
    ("tunnels", [0.2, 0.3], "entry [0] must be a list"),
    ("tunnels", [[0.3, 0.3]], "is empty"),
    ("car_color", [300, 0, 0], "entry [0] must be <= 255"),
    ("car_color", [255, 0], "must have 3 entries"),
    ("speed", [1.0, -2.0], "must be >= 0"),
])
def test_bad_parameters_are_graph_errors(param, value, words):
    with pytest.raises(GraphError) as info:
        scene(**{param: value})
    assert f"parameter '{param}'" in str(info.value) and words in str(info.value)


def test_bad_size_and_track_point_at_the_graph_line(tmp_path):
    graph = tmp_path / "graph.yaml"
    graph.write_text("modules:\n  scene:\n    class: TrackScene\n    params:\n"
                     "      width: 320\n      track: [[0, 0], [5, 5]]\n")
    with pytest.raises(GraphError) as info:
        Runtime(load_graph(graph))
    assert info.value.line == 6 and "track" in info.value.message
    graph.write_text("modules:\n  scene:\n    class: TrackScene\n    params:\n      width: 0\n")
    with pytest.raises(GraphError) as info:
        Runtime(load_graph(graph))
    assert info.value.line == 5 and "width" in info.value.message
