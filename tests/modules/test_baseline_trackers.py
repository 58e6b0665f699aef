"""KalmanTracker and LastSeenTracker: the baselines, with the same ports as AttentiveTracker.

Frames: image pixels; time: ticks.
"""
import numpy as np
import pytest

from ikaros_py.errors import GraphError
from ikaros_py.modules.attention.attentive_tracker import AttentiveTracker
from ikaros_py.modules.attention.kalman_tracker import KalmanTracker
from ikaros_py.modules.attention.last_seen_tracker import LastSeenTracker
from ikaros_py.modules.attention.tracker_ports import TargetTracker
from ikaros_py.testing import ModuleHarness

TRACKERS = (AttentiveTracker, KalmanTracker, LastSeenTracker)
ALPHA = 0.97


def single(cls, **params):
    return ModuleHarness(cls, params=params, inputs={"position": np.zeros(2), "certainty": np.zeros(1)})


def multi(cls, n, **params):
    return ModuleHarness(cls, params=params, inputs={"positions": np.zeros((n, 2)), "certainties": np.zeros(n)})


def feed(h, positions, certs, output="prediction"):
    """Step a single-target harness; returns `output` per tick."""
    out = []
    for p, c in zip(np.asarray(positions, float), np.asarray(certs, float)):
        h.step(position=p, certainty=[c])
        out.append(h[output].copy())
    return np.array(out)


def straight_then_hidden(seen=30, hidden=10, v=5.0):
    """+x at v px/tick from (100, 240): `seen` visible ticks, then `hidden` ticks with certainty 0."""
    t = np.arange(seen + hidden)
    pos = np.column_stack([100.0 + v * t, np.full(len(t), 240.0)])
    cert = (t < seen).astype(float)
    return pos, cert


# -- same ports ----------------------------------------------------------------------------------

def test_all_trackers_share_the_ports_and_shapes():
    assert all(issubclass(cls, TargetTracker) for cls in TRACKERS)
    names = {cls: (tuple(cls.inputs), tuple(cls.outputs)) for cls in TRACKERS}
    assert len(set(names.values())) == 1
    shared = {"center", "disappear_threshold", "appear_threshold", "alpha"}
    assert all(shared <= set(cls.parameters) for cls in TRACKERS)
    for n in (1, 3):
        shapes = set()
        for cls in TRACKERS:
            h = multi(cls, n) if n > 1 else single(cls)
            shapes.add(tuple((k, h[k].shape, h[k].dtype.str) for k in cls.outputs))
        assert len(shapes) == 1, shapes
    assert {k: shape for k, shape, _ in shapes.pop()}["prediction"] == (3, 2)


@pytest.mark.parametrize("cls", [KalmanTracker, LastSeenTracker])
def test_baselines_reject_bad_wiring_like_attentive(cls):
    with pytest.raises(GraphError):
        ModuleHarness(cls, inputs={})
    with pytest.raises(GraphError):
        ModuleHarness(cls, inputs={"positions": np.zeros((2, 2)), "certainties": np.zeros(2),
                                   "position": np.zeros(2), "certainty": np.zeros(1)})


# -- behaviour while hidden ----------------------------------------------------------------------

def test_kalman_extrapolates_at_constant_velocity_last_seen_holds():
    pos, cert = straight_then_hidden()
    kal = feed(single(KalmanTracker), pos, cert)[:, 0]
    last = feed(single(LastSeenTracker), pos, cert)[:, 0]
    hidden = slice(30, 40)
    # after 30 ticks of constant velocity the filter has the speed: within 1 px of the true path
    np.testing.assert_allclose(kal[hidden], pos[hidden], atol=1.0)
    np.testing.assert_array_equal(last[hidden], np.tile(pos[29], (10, 1)))
    # while visible both follow the detections (Kalman: corrected, within 1 px once converged)
    np.testing.assert_allclose(kal[10:30], pos[10:30], atol=1.0)
    np.testing.assert_array_equal(last[:30], pos[:30])


@pytest.mark.parametrize("cls", [KalmanTracker, LastSeenTracker])
def test_baseline_certainty_is_input_then_alpha_T(cls):
    pos, cert = straight_then_hidden()
    cert = cert * 0.8 + (cert > 0) * 0.1                      # 0.9 while visible
    c = feed(single(cls), pos, cert, "certainty")[:, 0]
    np.testing.assert_allclose(c[:30], 0.9, rtol=1e-12)
    np.testing.assert_allclose(c[30:], ALPHA ** np.arange(1, 11), rtol=1e-12)
    tta = feed(single(cls), pos, cert, "time_to_appearance")
    np.testing.assert_array_equal(tta, -1.0)


def test_baseline_attention_when_nothing_is_visible():
    pos, cert = straight_then_hidden()
    last = feed(single(LastSeenTracker, center=[1.0, 2.0]), pos, cert, "attention")
    np.testing.assert_array_equal(last[30:], np.tile(pos[29], (10, 1)))        # where it vanished
    h = single(KalmanTracker)
    att = feed(h, pos, cert, "attention")
    np.testing.assert_array_equal(att[-1], h["prediction"][0])                  # the coasting estimate
    never = feed(single(LastSeenTracker, center=[1.0, 2.0]), pos[:3], [0, 0, 0], "attention")
    np.testing.assert_array_equal(never, np.tile([1.0, 2.0], (3, 1)))           # nothing ever seen


def test_baselines_use_the_same_hysteresis():
    wobble = np.where(np.arange(40) % 2, 0.25, 0.45)
    wobble[0] = 1.0
    pos = np.column_stack([np.arange(100.0, 140.0), np.full(40, 240.0)])
    for cls in (KalmanTracker, LastSeenTracker):
        h = single(cls)
        vis = feed(h, pos, wobble, "visible")
        assert h.module.disappearances == 0
        np.testing.assert_array_equal(vis, 1.0)


def test_kalman_restarts_after_a_long_gap():
    h = single(KalmanTracker, reset_gap=5)
    pos, cert = straight_then_hidden(seen=20, hidden=10)
    feed(h, pos, cert)
    # reappears far away: the filter restarts at the detection with velocity 0, so the
    # next hidden ticks hold still instead of flying off along the old velocity
    pred = feed(h, [[400.0, 100.0], [np.nan, np.nan], [np.nan, np.nan]], [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(pred[0, 0], [400.0, 100.0])
    np.testing.assert_allclose(pred[1:, 0], [[400.0, 100.0]] * 2, atol=1e-3)


# -- the U-turn: where learned events beat extrapolation and holding -----------------------------

def uturn_lap(v=3.0, hidden=20, depth=10.0):
    """One lap at constant speed v px/tick: +x to (500, 300), a hidden tight U-turn
    (depth px further in, 40 px across, back) of `hidden` ticks, out at (500, 260)
    heading -x, back to (300, 260), a visible turn up to (300, 300)."""
    n = int(round(200 / v))
    pts = [(300 + 200 * (k + 1) / n, 300.0) for k in range(n)]
    length = 2 * depth + 40
    for k in range(1, hidden):
        s = length * k / hidden
        if s <= depth:
            pts.append((500 + s, 300.0))
        elif s <= depth + 40:
            pts.append((500 + depth, 300 - (s - depth)))
        else:
            pts.append((500 + depth - (s - depth - 40), 260.0))
    pts += [(500 - 200 * k / n, 260.0) for k in range(n)]
    pts += [(300.0, 260 + 40 * k / 14) for k in range(1, 14)]
    cert = [1.0] * n + [0.0] * (hidden - 1) + [1.0] * (n + 13)
    return np.array(pts), np.array(cert)


def test_uturn_learned_events_beat_kalman_and_last_seen():
    lap, cert = uturn_lap()
    laps = 4
    pos, certs = np.tile(lap, (laps, 1)), np.tile(cert, laps)
    scored = (np.arange(len(pos)) >= len(lap)) & (certs == 0)          # hidden ticks from lap 2
    errors = {}
    for cls in TRACKERS:
        pred = feed(single(cls), pos, certs)[:, 0]
        errors[cls.__name__] = float(np.mean(np.hypot(*(pred[scored] - pos[scored]).T)))
    # the limit: linear interpolation between the true exit and re-entry, in hindsight
    hidden = np.flatnonzero(cert == 0)
    a, b = hidden[0] - 1, hidden[-1] + 1
    u = ((hidden - a) / (b - a))[:, None]
    errors["hindsight"] = float(np.mean(np.hypot(*(lap[a] + u * (lap[b] - lap[a]) - lap[hidden]).T)))
    print("U-turn mean hidden error (px, laps 2-4):",
          ", ".join(f"{k} {v:.2f}" for k, v in errors.items()))
    att, kal, last = errors["AttentiveTracker"], errors["KalmanTracker"], errors["LastSeenTracker"]
    assert att < 0.5 * min(kal, last)
    assert att == pytest.approx(errors["hindsight"], abs=0.5)          # it reaches the limit


def test_kalman_and_last_seen_are_deterministic():
    lap, cert = uturn_lap()
    for cls in (KalmanTracker, LastSeenTracker):
        a, b = feed(single(cls), lap, cert), feed(single(cls), lap, cert)
        np.testing.assert_array_equal(a, b)


def test_multi_target_kalman_tracks_each_target_separately():
    h = multi(KalmanTracker, 2)
    for t in range(30):
        vis = t < 25
        h.step(positions=[[100 + 4 * t, 100], [500 - 2 * t, 300 + 3 * t]], certainties=[1.0 * vis, 1.0])
    # target 0 coasted 5 ticks along +x; target 1 is visible and followed
    np.testing.assert_allclose(h["prediction"][0], [100 + 4 * 29, 100], atol=1.0)
    np.testing.assert_allclose(h["prediction"][1], [500 - 2 * 29, 300 + 3 * 29], atol=1.0)
    np.testing.assert_array_equal(h["visible"], [0.0, 1.0])
    np.testing.assert_array_equal(h["attention"], [500 - 2 * 29, 300 + 3 * 29])   # the visible one
