"""ColorTracker (rgI transform, target-colour classification, clustering) and the shared
clustering step (slots kept by nearest position)."""
import tracemalloc

import cv2
import numpy as np
import pytest

from ikaros_py import GraphError, Runtime, load_graph
from ikaros_py.modules.vision.clustering import SlotKeeper, find_clusters
from ikaros_py.modules.vision.color_tracker import ColorTracker
from ikaros_py.testing import ModuleHarness

RED = (220, 30, 30)          # the default target colour (RGB)
GREY = (128, 128, 128)
H, W = 120, 160


def scene(discs=(), background=GREY, noise=8, seed=0, shape=(H, W)):
    """An RGB image: `background` with +-noise grey texture and filled discs
    given as (x, y, radius, rgb) in pixels (x right, y down)."""
    rng = np.random.default_rng(seed)
    img = np.empty(shape + (3,), np.int16)
    img[...] = background
    if noise:
        img += rng.integers(-noise, noise + 1, shape + (1,), dtype=np.int16)
    img = np.clip(img, 0, 255).astype(np.uint8)
    for x, y, r, rgb in discs:
        cv2.circle(img, (int(x), int(y)), int(r), tuple(int(v) for v in rgb), -1)
    return img


def tracker(params=None, image=None):
    image = scene() if image is None else image
    return ModuleHarness(ColorTracker, params or {}, {"image": image})


def uniform(rgb, shape=(8, 8)):
    img = np.empty(shape + (3,), np.uint8)
    img[...] = rgb
    return img


def chroma_distance(rgb, target=RED):
    """Exact distance in the rg plane (float64)."""
    rgb, target = np.asarray(rgb, float), np.asarray(target, float)
    return float(np.hypot(*(rgb[:2] / rgb.sum() - target[:2] / target.sum())))


# -- shapes and parameters ---------------------------------------------------------------

def test_shape_rule_mask_is_the_image_plane():
    h = tracker({"max_targets": 3}, np.zeros((120, 160, 3), np.uint8))
    assert h["mask"].shape == (120, 160) and h["mask"].dtype == np.uint8
    assert h["position"].shape == (2,) and h["certainty"].shape == (1,)
    assert h["positions"].shape == (3, 2) and h["certainties"].shape == (3,)


def test_initial_position_is_the_image_centre():
    h = tracker()
    assert h["position"].tolist() == [(W - 1) / 2, (H - 1) / 2]
    assert h["certainty"][0] == 0
    h.step(image=scene())                       # nothing red: still the centre
    assert h["position"].tolist() == [(W - 1) / 2, (H - 1) / 2]


@pytest.mark.parametrize("params, name", [
    ({"tolerance": -1}, "tolerance"),
    ({"tolerance": 0}, "tolerance"),
    ({"target_rgb": [0, 0, 0]}, "target_rgb"),
    ({"target_rgb": [300, 0, 0]}, "target_rgb"),
    ({"target_rgb": [255, 0]}, "target_rgb"),
    ({"max_targets": 0}, "max_targets"),
])
def test_bad_parameters_raise_graph_error(params, name):
    with pytest.raises(GraphError, match=f"parameter '{name}'"):
        tracker(params)


def test_bad_parameter_in_a_graph_file_points_at_its_line(tmp_path):
    (tmp_path / "src.py").write_text(
        "import numpy as np\n"
        "from ikaros_py import Module, Output\n"
        "class Frame(Module):\n"
        "    '''A black 120x160 RGB frame.'''\n"
        "    image = Output(shape=(120, 160, 3), dtype='uint8', doc='RGB')\n"
        "    def tick(self):\n"
        "        pass\n")
    (tmp_path / "g.yaml").write_text(
        "plugins: [src.py]\n"
        "modules:\n"
        "  scene: {class: Frame}\n"
        "  color_tracker:\n"
        "    class: ColorTracker\n"
        "    params: {tolerance: -1}\n"
        "connections:\n"
        "  - {from: scene.image, to: color_tracker.image}\n")
    with pytest.raises(GraphError, match="tolerance") as err:
        Runtime(load_graph(tmp_path / "g.yaml"))
    assert err.value.file and err.value.file.endswith("g.yaml") and err.value.line is not None


# -- localisation and certainty ----------------------------------------------------------

def test_position_is_the_disc_centre_and_certainty_one():
    h = tracker()
    h.step(image=scene([(57, 41, 12, RED)]))
    assert np.allclose(h["position"], [57, 41], atol=1.0)
    assert h["certainty"][0] == 1.0                 # automatic expected area: this disc
    assert np.array_equal(h["positions"][0], h["position"]) and h["certainties"][0] == 1.0


def test_half_covered_disc_has_certainty_one_half_and_absent_is_zero_holding_position():
    r, cx, cy = 20, 70, 60
    full = scene([(cx, cy, r, RED)])
    h = tracker()
    h.step(image=full)
    area = int(np.count_nonzero(h["mask"]))
    h = tracker({"expected_area": area})
    h.step(image=full)
    assert h["certainty"][0] == 1.0
    half = full.copy()
    half[:, cx:] = GREY                              # paint over the right half
    h.step(image=half)
    assert h["certainty"][0] == pytest.approx(0.5, abs=0.03)
    assert h["position"][0] < cx - r / 3             # the centroid of the left half
    last = h["position"].copy()
    h.step(image=scene())                            # gone
    assert h["certainty"][0] == 0.0 and h["certainties"][0] == 0.0
    assert np.array_equal(h["position"], last) and np.array_equal(h["positions"][0], last)


def test_certainty_falls_gradually_as_the_target_enters_a_tunnel():
    """Automatic expected area: the car's certainty fades as it slides under an occluder."""
    h = tracker()
    certs, positions = [], []
    for x in range(30, 150, 4):
        img = scene([(x, 60, 12, RED)])
        img[:, 100:] = (60, 60, 60)                  # the tunnel
        h.step(image=img)
        certs.append(h["certainty"][0])
        positions.append(h["position"].copy())
    certs = np.array(certs)
    assert certs[0] == 1.0 and certs[-1] == 0.0
    assert np.all(np.diff(certs) <= 1e-12)           # never rises
    assert np.sum((certs > 0.1) & (certs < 0.9)) >= 3  # a gradual drop, not a switch
    last_seen = int(np.flatnonzero(certs > 0)[-1])
    assert np.array_equal(positions[-1], positions[last_seen])   # held at the tunnel mouth
    assert 88 <= positions[-1][0] < 100


def _flash_then_disc(h, flash_frames):
    """A disc for 30 frames, `flash_frames` frames of target colour over the whole image
    (a red light, a cut), then the disc again for 60 frames: its certainty per frame after."""
    for _ in range(30):
        h.step(image=scene([(60, 60, 12, RED)]))
    for _ in range(flash_frames):
        h.step(image=uniform(RED, (H, W)))
    after = []
    for x in range(60):
        h.step(image=scene([(40 + x, 60, 12, RED)]))
        after.append(h["certainty"][0])
    return np.array(after)


def test_automatic_expected_area_forgets_a_flash_after_area_window_frames():
    """The expected area is the area_quantile quantile of the last area_window largest areas:
    a one-frame flash is outvoted at once; a 12-frame one is forgotten once it leaves the window."""
    after = _flash_then_disc(tracker({"area_window": 20}), 1)
    assert after.min() == 1.0                                    # 1 of 20: below the 0.8 quantile
    after = _flash_then_disc(tracker({"area_window": 20}), 12)
    assert after[0] < 0.1                                        # the flash sets the scale ...
    assert after[20] == 1.0 and after[20:].min() == 1.0          # ... until it has left the window
    old = _flash_then_disc(tracker({"area_window": 0}), 1)       # the largest area ever seen
    assert old.max() < 0.1


def test_mask_marks_the_target_not_a_distractor_nor_black_nor_white():
    img = scene([(40, 60, 15, RED), (110, 60, 15, (30, 30, 220))])
    img[:20, :40] = 0                                 # black
    img[:20, -40:] = 255                              # white
    h = tracker()
    h.step(image=img)
    red = np.all(img == RED, axis=2)
    assert red.sum() > 600
    assert np.array_equal(h["mask"] > 0, red)         # exactly the red disc
    assert set(np.unique(h["mask"])) == {0, 255}
    assert np.allclose(h["position"], [40, 60], atol=1.0)


def test_min_intensity_rejects_a_dark_red():
    dark = (60, 8, 8)                                 # red chromaticity, I = 76
    assert chroma_distance(dark) < 0.01
    img = scene([(80, 60, 15, dark)])
    h = tracker({"min_intensity": 100})
    h.step(image=img)
    assert not h["mask"].any() and h["certainty"][0] == 0
    h = tracker({"min_intensity": 76})                # I >= min_intensity: accepted
    h.step(image=img)
    assert np.allclose(h["position"], [80, 60], atol=1.0) and h["certainty"][0] == 1.0
    h = tracker({"min_intensity": 76.5})              # I = 76 < 76.5
    h.step(image=img)
    assert not h["mask"].any()


def test_tolerance_changes_what_is_classified():
    orange = (200, 60, 20)
    d = chroma_distance(orange)
    assert 0.06 < d < 0.14
    img = scene([(80, 60, 15, orange)])
    h = tracker({"tolerance": 0.06})
    h.step(image=img)
    assert not h["mask"].any()
    h = tracker({"tolerance": 0.14})
    h.step(image=img)
    assert np.allclose(h["position"], [80, 60], atol=1.0)


@pytest.mark.parametrize("rgb", [(200, 60, 20), (150, 30, 60), (230, 15, 5), (90, 20, 40)])
def test_tolerance_boundary_just_inside_is_in_just_outside_is_out(rgb):
    d = chroma_distance(rgb)
    img = uniform(rgb)
    inside = tracker({"tolerance": d * (1 + 1e-5), "min_intensity": 0}, img)
    inside.step()
    assert inside["mask"].all()
    outside = tracker({"tolerance": d * (1 - 1e-5), "min_intensity": 0}, img)
    outside.step()
    assert not outside["mask"].any()


def test_black_is_never_target_even_for_a_grey_target():
    h = tracker({"target_rgb": [100, 100, 100], "min_intensity": 0}, uniform((0, 0, 0)))
    h.step()
    assert not h["mask"].any()                        # black maps to r = g = 1/3, yet is not target
    h.step(image=uniform((1, 1, 1)))
    assert h["mask"].all()                            # the darkest non-black grey is


@pytest.mark.parametrize("target, tol, min_i", [((220, 30, 30), 0.06, 60), ((40, 200, 90), 0.1, 0)])
def test_classification_matches_the_rgI_definition_for_every_colour(target, tol, min_i):
    """All 2^24 RGB colours (one 256x256 image per R value) against the exact test in
    integers: |(r, g) - (r0, g0)| <= tol and I >= min_intensity, black excluded."""
    g, b = np.meshgrid(np.arange(256), np.arange(256), indexing="ij")
    img = np.empty((256, 256, 3), np.uint8)
    img[..., 1], img[..., 2] = g, b
    h = tracker({"target_rgb": list(target), "tolerance": tol, "min_intensity": min_i}, img)
    s0 = sum(target)
    wrong = found = 0
    for red in range(256):
        img[..., 0] = red
        h.step(image=img)
        i = red + g + b
        lhs = (s0 * red - target[0] * i) ** 2 + (s0 * g - target[1] * i) ** 2     # exact int64
        expected = (lhs <= (tol * s0 * i) ** 2) & (i >= min_i) & (i > 0)
        wrong += np.count_nonzero((h["mask"] > 0) != expected)
        found += np.count_nonzero(expected)
    assert found > 100_000 and wrong == 0


def test_min_area_rejects_specks():
    img = scene([(120, 60, 10, RED)])
    for x, y in [(20, 20), (40, 90), (70, 30)]:
        img[y:y + 3, x:x + 3] = RED                   # 9-pixel specks
    h = tracker({"min_area": 20})
    h.step(image=img)
    assert np.allclose(h["position"], [120, 60], atol=1.0)
    specks = scene()
    specks[20:23, 20:23] = RED
    h.step(image=specks)
    assert h["certainty"][0] == 0                     # a speck alone is not a target
    h = tracker({"min_area": 5})
    h.step(image=specks)
    assert np.allclose(h["position"], [21, 21]) and h["certainty"][0] == 1.0


def test_clean_removes_one_pixel_specks_from_the_mask():
    img = scene([(80, 60, 12, RED)])
    img[10, 10] = img[100, 30] = img[50, 150] = RED
    plain, cleaned = tracker(), tracker({"clean": True})
    plain.step(image=img)
    cleaned.step(image=img)
    assert plain["mask"][10, 10] == 255 and cleaned["mask"][10, 10] == 0
    assert cleaned["mask"][60, 80] == 255
    assert np.allclose(cleaned["position"], [80, 60], atol=1.0)


# -- multi-target ----------------------------------------------------------------------

def test_two_targets_keep_their_slots_while_their_size_order_swaps():
    h = tracker({"max_targets": 2})
    slot_of_a = None
    for k in range(12):
        a = (30 + 3 * k, 35, 8 + k, RED)              # grows, moves right
        b = (130 - 3 * k, 90, 19 - k, RED)            # shrinks, moves left
        h.step(image=scene([a, b], seed=k))
        pos, cert = h["positions"], h["certainties"]
        if slot_of_a is None:
            slot_of_a = int(np.argmin(np.hypot(*(pos - a[:2]).T)))
        assert np.allclose(pos[slot_of_a], a[:2], atol=1.0), k
        assert np.allclose(pos[1 - slot_of_a], b[:2], atol=1.0), k
        assert np.all(cert > 0)
        biggest = a if a[2] > b[2] else b
        assert np.allclose(h["position"], biggest[:2], atol=1.0)    # position: the largest
    assert 19 - 11 < 8 + 11                           # the order by size did swap
    # b vanishes: its slot holds its last position with certainty 0; a keeps its slot.
    b_last = h["positions"][1 - slot_of_a].copy()
    h.step(image=scene([(64, 35, 19, RED)]))
    assert np.allclose(h["positions"][slot_of_a], [64, 35], atol=1.0)
    assert h["certainties"][slot_of_a] > 0 and h["certainties"][1 - slot_of_a] == 0
    assert np.array_equal(h["positions"][1 - slot_of_a], b_last)


def test_a_returning_target_reclaims_its_slot_and_a_new_one_takes_a_free_slot():
    h = tracker({"max_targets": 3})
    h.step(image=scene([(30, 30, 10, RED), (130, 30, 9, RED)]))
    pos = h["positions"]
    slot_a = int(np.argmin(np.hypot(*(pos - [30, 30]).T)))
    slot_b = int(np.argmin(np.hypot(*(pos - [130, 30]).T)))
    assert slot_a != slot_b and h["certainties"][[slot_a, slot_b]].min() > 0
    free = ({0, 1, 2} - {slot_a, slot_b}).pop()
    assert h["certainties"][free] == 0
    h.step(image=scene([(30, 30, 10, RED)]))          # b enters a tunnel
    assert h["certainties"][slot_b] == 0
    h.step(image=scene([(30, 30, 10, RED), (80, 100, 8, RED)]))   # someone new, far from b
    assert np.allclose(h["positions"][free], [80, 100], atol=1.0) and h["certainties"][free] > 0
    h.step(image=scene([(30, 30, 10, RED), (80, 100, 8, RED), (120, 35, 9, RED)]))  # b is back
    assert np.allclose(h["positions"][slot_b], [120, 35], atol=1.0)
    assert np.allclose(h["positions"][slot_a], [30, 30], atol=1.0)


def test_one_slot_is_always_the_best_target():
    h = tracker({"max_targets": 1})
    frames = [scene([(30, 30, 10, RED), (120, 80, 14, RED)]), scene([(30, 30, 10, RED)]), scene(),
              scene([(100, 90, 6, RED)])]
    for img in frames:
        h.step(image=img)
        assert np.array_equal(h["positions"][0], h["position"])
        assert h["certainties"][0] == h["certainty"][0]


def test_slot_keeper_treats_a_jump_beyond_match_radius_as_a_new_target():
    keeper = SlotKeeper(2, match_radius=20, start=np.array([0.0, 0.0]))
    assert keeper.assign(np.array([[10.0, 10.0]])) == [0]
    assert keeper.assign(np.array([[15.0, 10.0]])) == [0]            # moved 5 px: same slot
    assert keeper.assign(np.array([[90.0, 10.0]])) == [1]            # jumped 75 px: new target
    assert keeper.active.tolist() == [False, True]
    assert keeper.pos[0].tolist() == [15.0, 10.0]                    # the old one held


def test_find_clusters_sorted_by_area_with_centroids_in_the_image_frame():
    mask = np.zeros((50, 70), np.uint8)
    mask[10:14, 60:70] = 255                          # 40 px, touching the right edge
    mask[30:41, 5:16] = 255                           # 121 px
    mask[45, 0] = 255                                 # 1 px
    labels = np.empty(mask.size, np.int32)
    areas, centres = find_clusters(mask, 2, labels)
    assert areas.tolist() == [121, 40]
    assert np.allclose(centres, [[10, 35], [64.5, 11.5]])
    areas, centres = find_clusters(np.zeros_like(mask), 1, labels)
    assert areas.size == 0 and centres.shape == (0, 2)


def test_find_clusters_merges_pieces_whose_boxes_are_near():
    mask = np.zeros((40, 60), np.uint8)
    mask[10:20, 5:15] = 255                           # 100 px, columns 5..14
    mask[10:20, 20:25] = 255                          # 50 px, columns 20..24: 5 empty columns between
    mask[35:37, 40:42] = 255                          # 4 px speck far away
    labels = np.empty(mask.size, np.int32)
    areas, centres = find_clusters(mask, 20, labels, merge_distance=4)
    assert areas.tolist() == [100, 50]
    areas, centres = find_clusters(mask, 20, labels, merge_distance=5)
    assert areas.tolist() == [150]
    assert np.allclose(centres[0], [(100 * 9.5 + 50 * 22) / 150, 14.5])
    mask[22:24, 16:18] = 255                          # a 4 px speck between them is no bridge
    areas, _ = find_clusters(mask, 20, labels, merge_distance=4)
    assert areas.tolist() == [100, 50]


def test_a_target_split_by_a_pole_is_one_target_with_merge_distance():
    img = scene([(80, 60, 15, RED)])
    img[:, 78:82] = GREY                              # a 4 px wide pole in front of the disc
    split = tracker()
    split.step(image=img)
    assert abs(split["position"][0] - 80) > 5         # one half
    merged = tracker({"merge_distance": 6})
    merged.step(image=img)
    assert np.allclose(merged["position"], [80, 60], atol=1.0) and merged["certainty"][0] == 1.0


# -- kernel conventions ----------------------------------------------------------------

def test_steady_state_ticks_allocate_nothing_full_size():
    img = scene([(300, 200, 30, RED)], shape=(480, 640))
    h = tracker({"max_targets": 2}, img)
    outputs = {name: h[name] for name in ("position", "certainty", "mask", "positions", "certainties")}
    for _ in range(3):
        h.step()
    tracemalloc.start()
    try:
        for _ in range(5):
            h.step()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 64_000, peak                        # a 640x480 plane is 307 kB, float32 1.2 MB
    for name, view in outputs.items():                # written in place, never rebound
        assert np.shares_memory(view, h[name])
    assert np.allclose(h["position"], [300, 200], atol=1.0)
