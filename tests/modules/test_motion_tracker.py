"""MotionTracker: frame or background differencing, threshold, clean-up, clustering."""
import tracemalloc

import cv2
import numpy as np
import pytest

from ikaros_py import GraphError
from ikaros_py.modules.vision.motion_tracker import MotionTracker
from ikaros_py.testing import ModuleHarness

H, W = 120, 160


def scene(discs=(), level=80, noise=3, seed=0):
    """Grey RGB image (background `level`, +-noise per pixel) with filled discs given as
    (x, y, radius, grey) in pixels (x right, y down)."""
    rng = np.random.default_rng(seed)
    img = np.clip(level + rng.integers(-noise, noise + 1, (H, W, 1)), 0, 255).astype(np.uint8)
    img = np.repeat(img, 3, axis=2)
    for x, y, r, grey in discs:
        cv2.circle(img, (int(x), int(y)), int(r), (grey, grey, grey), -1)
    return img


def tracker(params=None):
    return ModuleHarness(MotionTracker, params or {}, {"image": scene()})


def test_shape_rule_mask_is_the_image_plane():
    h = ModuleHarness(MotionTracker, {"max_targets": 2}, {"image": np.zeros((120, 160, 3), np.uint8)})
    assert h["mask"].shape == (120, 160) and h["mask"].dtype == np.uint8
    assert h["positions"].shape == (2, 2) and h["certainties"].shape == (2,)


@pytest.mark.parametrize("params, name", [({"adaptation": 0}, "adaptation"), ({"adaptation": 1.5}, "adaptation"),
                                          ({"max_targets": 0}, "max_targets")])
def test_bad_parameters_raise_graph_error(params, name):
    with pytest.raises(GraphError, match=f"parameter '{name}'"):
        tracker(params)


def test_first_tick_has_no_reference_so_certainty_zero():
    h = tracker()
    h.step(image=scene([(80, 60, 15, 220)]))
    assert h["certainty"][0] == 0 and not h["mask"].any()
    assert h["position"].tolist() == [(W - 1) / 2, (H - 1) / 2]


@pytest.mark.parametrize("mode", ["frame", "background"])
def test_static_scene_gives_certainty_zero(mode):
    h = tracker({"mode": mode})
    for k in range(20):
        h.step(image=scene([(80, 60, 15, 220)], seed=k))     # fresh sensor noise every frame
        assert h["certainty"][0] == 0, k
    assert not h["mask"].any()


def test_moving_disc_is_found_between_its_old_and_new_position():
    """Frame differencing of a uniform disc leaves a leading and a trailing crescent; the
    dilation merges them, so the centroid is the midpoint of the old and new centre
    (within 1.5 px: pixel rounding of the drawn discs)."""
    h = tracker()
    h.step(image=scene([(40, 60, 15, 220)]))
    for k in range(1, 15):
        old, new = 40 + 5 * (k - 1), 40 + 5 * k
        h.step(image=scene([(new, 60 + k % 2, 15, 220)], seed=k))
        midpoint = [(old + new) / 2, 60 + (k % 2 + (k - 1) % 2) / 2]
        assert np.hypot(*(h["position"] - midpoint)) < 1.5, (k, h["position"], midpoint)
        assert h["certainty"][0] > 0.8
    last = h["position"].copy()
    h.step(image=scene([(40 + 5 * 14, 60, 15, 220)], seed=99))   # it stopped: no change any more
    assert h["certainty"][0] == 0
    assert np.array_equal(h["position"], last)                # the last position is held


def test_slow_motion_is_not_cleaned_away():
    """2 px/frame leaves 2-px edges: the 2x2 opening keeps them (a 3x3 one would not).
    Each edge of this small disc is ~15 px, hence the lower min_area."""
    h = tracker({"min_area": 10})
    h.step(image=scene([(60, 60, 8, 220)]))
    for k in range(1, 6):
        h.step(image=scene([(60 + 2 * k, 60, 8, 220)], seed=k))
        assert h["certainty"][0] > 0.8, k
        assert np.hypot(*(h["position"] - [60 + 2 * k - 1, 60])) < 1.5, (k, h["position"])


def test_the_two_edges_are_one_target_only_when_merged():
    h = tracker({"merge_distance": 0})
    h.step(image=scene([(40, 60, 15, 220)]))
    h.step(image=scene([(46, 60, 15, 220)], seed=1))
    n, _ = cv2.connectedComponents(h["mask"])
    assert n - 1 == 2                                         # leading and trailing crescent
    assert abs(h["position"][0] - 43) > 5                     # unmerged: one edge's centroid
    for params in ({}, {"merge_distance": 0, "dilate": 6}):   # merged by boxes, or by dilation
        h = tracker(params)
        h.step(image=scene([(40, 60, 15, 220)]))
        h.step(image=scene([(46, 60, 15, 220)], seed=1))
        assert abs(h["position"][0] - 43) < 1.0 and abs(h["position"][1] - 60) < 1.0, params


def test_background_mode_sees_a_stopped_object_until_the_background_adapts():
    """Change = |frame - background| decays as (1 - adaptation)^t once the object stops:
    from 140 grey levels to below the threshold of 25 after ~34 ticks at 0.05."""
    h = tracker({"mode": "background", "adaptation": 0.05})
    for k in range(5):
        h.step(image=scene(seed=k))
    certainties = []
    for k in range(80):
        h.step(image=scene([(100, 50, 12, 220)], seed=10 + k))   # appears, then stays put
        certainties.append(h["certainty"][0])
        if k < 25:
            assert np.allclose(h["position"], [100, 50], atol=1.0), k
    certainties = np.array(certainties)
    assert np.all(certainties[:25] > 0.9)
    assert np.all(certainties[45:] == 0)
    # Frame mode loses it at once: one tick after it stops there is no change.
    f = tracker({"mode": "frame"})
    f.step(image=scene(seed=0))
    f.step(image=scene([(100, 50, 12, 220)], seed=1))
    assert f["certainty"][0] > 0
    f.step(image=scene([(100, 50, 12, 220)], seed=2))
    assert f["certainty"][0] == 0


def test_threshold_and_clean_reject_small_flicker():
    rng = np.random.default_rng(5)
    base = scene(noise=0)
    flicker = base.copy()
    ys, xs = rng.integers(0, H, 40), rng.integers(0, W, 40)
    flicker[ys, xs] = 255                                     # isolated pixels change by 175
    h = tracker({"min_area": 1, "dilate": 0})                 # clean (opening) is on by default
    h.step(image=base)
    h.step(image=flicker)
    assert not h["mask"].any() and h["certainty"][0] == 0
    raw = tracker({"min_area": 1, "dilate": 0, "clean": False})
    raw.step(image=base)
    raw.step(image=flicker)
    assert np.count_nonzero(raw["mask"]) >= 35 and raw["certainty"][0] > 0
    high = tracker({"min_area": 1, "dilate": 0, "clean": False, "threshold": 180})
    high.step(image=base)
    high.step(image=flicker)
    assert not high["mask"].any()                             # a change of 175 is below 180


def test_two_moving_discs_fill_two_slots():
    h = tracker({"max_targets": 2})
    h.step(image=scene([(30, 30, 10, 220), (120, 90, 10, 20)]))
    for k in range(1, 8):
        h.step(image=scene([(30 + 4 * k, 30, 10, 220), (120 - 4 * k, 90, 10, 20)], seed=k))
        assert np.all(h["certainties"] > 0)
        ys = sorted(h["positions"][:, 1])
        assert abs(ys[0] - 30) < 2 and abs(ys[1] - 90) < 2


@pytest.mark.parametrize("mode", ["frame", "background"])
def test_steady_state_ticks_allocate_nothing_full_size(mode):
    big = np.full((480, 640, 3), 80, np.uint8)
    h = ModuleHarness(MotionTracker, {"mode": mode}, {"image": big})
    frames = []
    for k in range(8):
        img = big.copy()
        cv2.circle(img, (200 + 6 * k, 240), 30, (220, 220, 220), -1)
        frames.append(img)
    for img in frames[:3]:
        h.step(image=img)
    tracemalloc.start()
    try:
        for img in frames[3:]:
            h.step(image=img)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 64_000, peak                        # a 640x480 uint8 plane is 307 kB
    assert h["certainty"][0] > 0
