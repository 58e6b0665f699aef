"""AttentiveTracker (paper section 2.1) on synthetic position/certainty sequences.

Frames: image pixels; time: ticks.  The standard scenario is the paper's car loop:
x = 100 + (5 t mod 400) px at y = 240, hidden (certainty 0) for 200 < x < 300, so
the target is last seen at (200, 240), hidden for 19 ticks (T = 1..19) and seen
again at (300, 240) after Δt = 20 ticks; a lap is 80 ticks.
"""
import numpy as np
import pytest

from ikaros_py.errors import GraphError
from ikaros_py.modules.attention.attentive_tracker import AttentiveTracker
from ikaros_py.testing import ModuleHarness

OUTPUTS = ("prediction", "certainty", "attention", "expected_appearance", "time_to_appearance", "visible")
ALPHA = 0.97
LAP = 80


def single(**params):
    return ModuleHarness(AttentiveTracker, params=params,
                         inputs={"position": np.zeros(2), "certainty": np.zeros(1)})


def multi(n, **params):
    return ModuleHarness(AttentiveTracker, params=params,
                         inputs={"positions": np.zeros((n, 2)), "certainties": np.zeros(n)})


def feed(h, positions, certs):
    """Step through the sequence; returns every output per tick (arrays with a leading tick axis)."""
    positions, certs = np.asarray(positions, float), np.asarray(certs, float)
    many = "positions" in h.module.inputs and h.module.positions is not None
    out = {k: [] for k in OUTPUTS}
    for p, c in zip(positions, certs):
        if many:
            h.step(positions=p, certainties=c)
        else:
            h.step(position=p, certainty=np.atleast_1d(c))
        for k in OUTPUTS:
            out[k].append(h[k].copy())
    return {k: np.array(v) for k, v in out.items()}


def car_loop(ticks):
    t = np.arange(ticks)
    x = 100.0 + (5 * t) % 400
    pos = np.stack([x, np.full_like(x, 240.0)], axis=1)
    cert = np.where((x > 200) & (x < 300), 0.0, 1.0)
    return pos, cert


def hidden_ticks(lap):
    """Ticks of lap `lap` (0-based) at which the car is in the tunnel, and their T."""
    start = lap * LAP + 21            # x = 205 at t = 21 (+ lap)
    return np.arange(start, start + 19), np.arange(1, 20)


def pass_(start, end, dt=20, approach=5, after=5, step=5.0):
    """One passage: visible approach along +x ending at `start`, hidden dt-1 ticks
    (NaN position: nothing detected), visible from `end` moving +x for `after` ticks."""
    sx, sy = start
    ex, ey = end
    pos = [(sx - step * (approach - 1 - k), sy) for k in range(approach)]
    pos += [(np.nan, np.nan)] * (dt - 1)
    pos += [(ex + step * k, ey) for k in range(after)]
    cert = [1.0] * approach + [0.0] * (dt - 1) + [1.0] * after
    return np.array(pos), np.array(cert)


def passes(*pairs, **kw):
    seqs = [pass_(a, b, **kw) for a, b in pairs]
    return np.concatenate([s[0] for s in seqs]), np.concatenate([s[1] for s in seqs])


# -- the paper's two laps (Fig. 3) ---------------------------------------------------------------

def test_first_lap_holds_last_seen_place_and_decays_with_alpha_T():
    h = single(center=[111.0, 222.0])
    pos, cert = car_loop(LAP)
    out = feed(h, pos, cert)
    ticks, T = hidden_ticks(0)
    # prediction stays where the car disappeared (exactly), certainty = alpha**T (exactly)
    np.testing.assert_array_equal(out["prediction"][ticks, 0], np.tile([200.0, 240.0], (19, 1)))
    np.testing.assert_allclose(out["certainty"][ticks, 0], ALPHA ** T, rtol=1e-12)
    # no expectation yet: overt attention falls back to the centre parameter (Fig. 3d, first lap)
    np.testing.assert_array_equal(out["attention"][ticks], np.tile([111.0, 222.0], (19, 1)))
    np.testing.assert_array_equal(out["time_to_appearance"][ticks, 0], -1.0)
    np.testing.assert_array_equal(out["visible"][ticks, 0], 0.0)
    # visible: prediction = seen position, certainty = input certainty
    np.testing.assert_array_equal(out["prediction"][:21, 0], pos[:21])
    np.testing.assert_array_equal(out["certainty"][:21, 0], 1.0)
    # and the reappearance taught one association (200, 240) -> (300, 240) after 20 ticks
    (a,) = h.module.associations()
    assert (a["x"], a["y"], a["x2"], a["y2"], a["dt"], a["p"]) == (200, 240, 300, 240, 20, 1.0)


def test_fallback_last_seen_attends_where_the_target_disappeared():
    h = single(fallback="last_seen")
    out = feed(h, *car_loop(LAP))
    ticks, _ = hidden_ticks(0)
    np.testing.assert_array_equal(out["attention"][ticks], np.tile([200.0, 240.0], (19, 1)))


def test_second_lap_interpolates_and_certainty_dips_then_recovers():
    h = single()
    pos, cert = car_loop(3 * LAP)
    out = feed(h, pos, cert)
    for lap in (1, 2):
        ticks, T = hidden_ticks(lap)
        # constant speed: linear interpolation is exact (tolerance 1e-9 px; the brief allows 5 px)
        err = np.hypot(*(out["prediction"][ticks, 0] - pos[ticks]).T)
        assert err.max() < 1e-9
        # c = alpha**min(T, dt - T) with p = 1: dips mid-way, back to alpha**1 one tick before
        np.testing.assert_allclose(out["certainty"][ticks, 0], ALPHA ** np.minimum(T, 20 - T), rtol=1e-12)
        assert out["certainty"][ticks[-1], 0] > 0.96 and out["certainty"][ticks[9], 0] < 0.75
        # gaze jumps to the learned exit at the first hidden tick and waits there
        np.testing.assert_array_equal(out["attention"][ticks], np.tile([300.0, 240.0], (19, 1)))
        assert tuple(out["attention"][ticks[0] - 1]) == (200.0, 240.0)      # was on the car
        np.testing.assert_array_equal(out["time_to_appearance"][ticks, 0], 20.0 - T)
        np.testing.assert_array_equal(out["expected_appearance"][ticks, 0], np.tile([300.0, 240.0], (19, 1)))
    (a,) = h.module.associations()
    assert (a["trials"], a["successes"], a["count"], a["p"]) == (3, 3, 3, 1.0)


# -- events ---------------------------------------------------------------------------------------

def test_hysteresis_certainty_between_thresholds_makes_no_events():
    h = single(disappear_threshold=0.2, appear_threshold=0.5)
    wobble = np.where(np.arange(40) % 2, 0.25, 0.45)         # always between the thresholds
    pos = np.column_stack([np.arange(100.0, 180.0), np.full(80, 240.0)])
    cert = np.concatenate([wobble, wobble])
    cert[0] = 1.0                                            # seen once: visible from then on
    out = feed(h, pos, cert)
    assert h.module.disappearances == 0 and h.module.appearances == 1
    np.testing.assert_array_equal(out["visible"][:, 0], 1.0)
    np.testing.assert_array_equal(out["prediction"][:, 0], pos)
    # hidden, then wobbling below appear_threshold: stays hidden, no appearance
    out = feed(h, pos[:41], np.concatenate([[0.1], wobble]))
    assert h.module.disappearances == 1 and h.module.appearances == 1
    np.testing.assert_array_equal(out["visible"][:, 0], 0.0)
    assert h.module.associations() == []
    # crossing the upper threshold is an appearance event
    feed(h, pos[:1], [0.6])
    assert h.module.appearances == 2


def test_nan_position_or_certainty_counts_as_not_visible():
    h = single()
    pos = np.array([[100.0, 240.0], [105.0, 240.0], [np.nan, np.nan], [np.nan, 240.0],
                    [120.0, 240.0], [125.0, 240.0]])
    cert = np.array([1.0, 1.0, 1.0, 1.0, np.nan, 1.0])        # NaN position with certainty 1 is hidden too
    out = feed(h, pos, cert)
    np.testing.assert_array_equal(out["visible"][:, 0], [1, 1, 0, 0, 0, 1])
    np.testing.assert_array_equal(out["prediction"][2:5, 0], np.tile([105.0, 240.0], (3, 1)))
    np.testing.assert_allclose(out["certainty"][2:5, 0], ALPHA ** np.arange(1, 4), rtol=1e-12)
    for k in OUTPUTS:
        assert np.isfinite(out[k]).all(), k
    assert h.module.disappearances == 1
    (a,) = h.module.associations()                           # (105, 240) -> (125, 240) after 4 ticks
    assert (a["x"], a["x2"], a["dt"]) == (105.0, 125.0, 4.0)


# -- probabilities --------------------------------------------------------------------------------

A, B, START = (300.0, 240.0), (250.0, 340.0), (200.0, 240.0)


def test_fork_learns_two_outcomes_with_probabilities_and_predicts_the_likelier():
    h = single()
    feed(h, *passes((START, A), (START, B), (START, A), (START, A)))   # 3:1, B not last
    rows = {(r["x2"], r["y2"]): r for r in h.module.associations()}
    assert set(rows) == {A, B}
    assert rows[A]["p"] == pytest.approx(0.75, abs=1e-12) and rows[A]["trials"] == 4
    assert rows[B]["p"] == pytest.approx(0.25, abs=1e-12) and rows[B]["trials"] == 4
    # a fifth disappearance at the fork: the prediction heads to A
    pos, cert = pass_(START, A)
    out = feed(h, pos[:15], cert[:15])                        # up to T = 10
    np.testing.assert_allclose(out["prediction"][-1, 0], [250.0, 240.0], atol=1e-9)
    # the dip's factor goes from the last visible certainty (1) to p (0.75): mid-way 0.875
    assert out["certainty"][-1, 0] == pytest.approx(0.875 * ALPHA ** 10, rel=1e-12)
    T = np.arange(1, 11)
    np.testing.assert_allclose(out["certainty"][5:, 0], (1 - T / 20 * 0.25) * ALPHA ** T, rtol=1e-12)
    np.testing.assert_array_equal(out["attention"][5:], np.tile(A, (10, 1)))


def test_fork_probabilities_do_not_depend_on_the_order_of_outcomes():
    h = single()
    feed(h, *passes((START, B), (START, A), (START, A), (START, A)))   # B first
    rows = {(r["x2"], r["y2"]): r["p"] for r in h.module.associations()}
    assert rows[A] == pytest.approx(0.75) and rows[B] == pytest.approx(0.25)


def test_missed_reappearance_lowers_p_and_prediction_holds_the_expected_place():
    h = single(time_tolerance=2.0)
    feed(h, *passes((START, A), (START, A)))                  # dt = 20, p = 2/2
    approach, _ = pass_(START, A)
    pos = np.concatenate([approach[:5], np.full((70, 2), np.nan)])
    cert = np.concatenate([np.ones(5), np.zeros(70)])
    out = feed(h, pos, cert)
    T = np.arange(1, 71)
    hidden = slice(5, 75)
    pred, c, tta, att = (out[k][hidden] for k in ("prediction", "certainty", "time_to_appearance", "attention"))
    late = (T > 20) & (T <= 40)                              # past dt, within dt * tolerance
    gone = T > 40                                             # window over: a failed trial
    np.testing.assert_allclose(pred[T >= 20, 0], np.tile(A, ((T >= 20).sum(), 1)), atol=1e-12)
    np.testing.assert_allclose(c[late, 0], ALPHA ** (T[late] - 20), rtol=1e-12)
    np.testing.assert_allclose(c[gone, 0], (2 / 3) * ALPHA ** (T[gone] - 20), rtol=1e-12)
    np.testing.assert_array_equal(tta[late, 0], 0.0)
    np.testing.assert_array_equal(tta[gone, 0], -1.0)          # no live expectation any more
    np.testing.assert_array_equal(att[T <= 40], np.tile(A, ((T <= 40).sum(), 1)))
    np.testing.assert_array_equal(att[gone], np.tile([320.0, 240.0], (gone.sum(), 1)))
    (a,) = h.module.associations()
    assert (a["trials"], a["successes"]) == (3, 2) and a["p"] == pytest.approx(2 / 3)
    # a reappearance long after the window does not update the learned timing
    feed(h, [A], [1.0])
    rows = h.module.associations()
    assert rows[0]["dt"] == 20.0 and rows[0]["successes"] == 2 and len(rows) == 2


def test_fork_switches_to_the_remaining_outcome_when_the_likelier_one_times_out():
    h = single(time_tolerance=1.5)
    seq = passes((START, A), (START, A), (START, A))
    slow = pass_(START, B, dt=60)
    feed(h, np.concatenate([seq[0], slow[0]]), np.concatenate([seq[1], slow[1]]))
    rows = {(r["x2"], r["y2"]): r for r in h.module.associations()}
    assert rows[A]["dt"] == 20 and rows[B]["dt"] == 60
    pos, cert = pass_(START, B, dt=60)
    out = feed(h, pos[:5 + 45], cert[:5 + 45])               # up to T = 45 > 20 * 1.5
    np.testing.assert_array_equal(out["attention"][5 + 20], A)   # T = 21: still expecting A
    # after A's window (30 ticks) B is the only live outcome: predicted along the B line
    np.testing.assert_allclose(out["prediction"][-1, 0], np.add(START, np.multiply(45 / 60, np.subtract(B, START))),
                               atol=1e-9)
    np.testing.assert_array_equal(out["attention"][-1], B)


# -- targets, memory, attention ------------------------------------------------------------------

def _teach_then_try(generalize):
    """Target 0 passes the tunnel once; then target 1 (never seen before) does."""
    h = multi(2, generalize=generalize)
    p0, c0 = pass_(START, A)
    park = np.tile([[600.0, 50.0]], (len(p0), 1))
    pos = np.stack([p0, park], axis=1)
    cert = np.stack([c0, np.zeros(len(c0))], axis=1)
    feed(h, pos, cert)                                        # teaches (target 1 unseen)
    p1, c1 = pass_(START, A)
    pos = np.stack([np.tile([[600.0, 50.0]], (15, 1)), p1[:15]], axis=1)
    cert = np.stack([np.ones(15), c1[:15]], axis=1)
    return h, feed(h, pos, cert)                              # up to target 1's T = 10


def test_generalize_all_lets_one_target_use_what_another_learned():
    h, out = _teach_then_try("all")
    np.testing.assert_allclose(out["prediction"][-1, 1], [250.0, 240.0], atol=1e-9)
    assert out["time_to_appearance"][-1, 1] == 10.0


def test_generalize_per_target_keeps_associations_apart():
    h, out = _teach_then_try("per_target")
    np.testing.assert_array_equal(out["prediction"][-1, 1], [200.0, 240.0])   # holds: nothing learned
    assert out["time_to_appearance"][-1, 1] == -1.0
    assert out["certainty"][-1, 1] == pytest.approx(ALPHA ** 10)
    assert [r["owner"] for r in h.module.associations()] == [0]


def test_memory_is_bounded_and_drops_the_least_used_association():
    h = single(max_associations=4, matching_radius=20.0)
    places = [((50.0 + 60 * k, 100.0), (50.0 + 60 * k, 400.0)) for k in range(10)]
    seq = passes(places[0], places[0], *places[1:])           # place 0 succeeds twice
    sizes = []
    for p, c in zip(*seq):
        h.step(position=p, certainty=[c])
        sizes.append(len(h.module.memory))
    assert max(sizes) == 4 and h.module.memory.used.sum() == 4
    kept = sorted(r["x"] for r in h.module.associations())
    # the twice-used one survives; of the once-used the oldest were dropped
    assert kept == [50.0, 50.0 + 60 * 7, 50.0 + 60 * 8, 50.0 + 60 * 9]
    assert h.module.memory.x.shape == (4,)                    # preallocated, never grown


def test_attention_follows_the_visible_target_closest_to_the_previous_focus():
    h = multi(3)
    steps = 20
    t0 = np.column_stack([np.linspace(100, 320, steps), np.linspace(100, 240, steps)])   # comes to the centre
    t1 = np.column_stack([np.linspace(330, 500, steps), np.linspace(250, 400, steps)])   # starts near it, leaves
    t2 = np.tile([600.0, 400.0], (steps, 1))
    out = feed(h, np.stack([t0, t1, t2], axis=1), np.ones((steps, 3)))
    # the focus starts at the centre (320, 240) → target 1, and stays with it as it moves away,
    # even when target 0 ends up exactly at the centre
    np.testing.assert_array_equal(out["attention"], t1)
    # when target 1 hides and nothing is learned, attention falls back to the centre
    out = feed(h, np.stack([t0[-1:], t1[-1:], t2[-1:]], axis=1), [[0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(out["attention"][-1], [320.0, 240.0])


def test_soonest_expected_target_gets_the_attention():
    h = multi(2)
    far, near = (100.0, 100.0), (500.0, 100.0)
    # teach: disappear at `far` -> reappear after 30 ticks; at `near` -> after 10 ticks
    for start, dt in ((far, 30), (near, 10)):
        p, c = pass_(start, (start[0], 400.0), dt=dt)
        park = np.tile([[600.0, 470.0]], (len(p), 1))
        feed(h, np.stack([p, park], axis=1), np.stack([c, np.zeros(len(c))], axis=1))
    # both targets hide at once: target 0 at `far` (30 ticks), target 1 at `near` (10 ticks)
    pos = np.array([[far, near], [far, near]] + [[(np.nan, np.nan), (np.nan, np.nan)]] * 12)
    cert = np.array([[1.0, 1.0]] * 2 + [[0.0, 0.0]] * 12)
    out = feed(h, pos, cert)
    np.testing.assert_array_equal(out["attention"][2], [near[0], 400.0])      # 9 ticks vs 29
    np.testing.assert_array_equal(out["time_to_appearance"][2], [29.0, 9.0])


def test_same_inputs_give_identical_outputs():
    seq = passes((START, A), (START, B), (START, A), (START, A), (START, A))
    a, b = feed(single(), *seq), feed(single(), *seq)
    for k in OUTPUTS:
        np.testing.assert_array_equal(a[k], b[k])


# -- configuration errors -------------------------------------------------------------------------

def test_no_inputs_connected_is_a_graph_error():
    with pytest.raises(GraphError, match="no input connected"):
        ModuleHarness(AttentiveTracker, inputs={})


def test_both_input_pairs_connected_is_a_graph_error():
    with pytest.raises(GraphError, match="not both"):
        ModuleHarness(AttentiveTracker, inputs={"positions": np.zeros((2, 2)), "certainties": np.zeros(2),
                                                "position": np.zeros(2), "certainty": np.zeros(1)})


def test_half_a_pair_or_mismatched_sizes_is_a_graph_error():
    with pytest.raises(GraphError, match="connect both"):
        ModuleHarness(AttentiveTracker, inputs={"positions": np.zeros((2, 2))})
    with pytest.raises(GraphError, match="rows"):
        ModuleHarness(AttentiveTracker, inputs={"positions": np.zeros((2, 2)), "certainties": np.zeros(3)})


def test_bad_parameter_values_are_rejected():
    with pytest.raises((GraphError, ValueError), match="per_target"):
        single(generalize="everything")
    with pytest.raises(GraphError, match="appear_threshold"):
        single(disappear_threshold=0.6, appear_threshold=0.4)
    with pytest.raises(GraphError, match="center"):
        single(center=[1.0, 2.0, 3.0])


def test_output_shapes_follow_the_number_of_targets():
    h = multi(3)
    assert h["prediction"].shape == (3, 2) and h["certainty"].shape == (3,)
    assert h["expected_appearance"].shape == (3, 2) and h["time_to_appearance"].shape == (3,)
    assert h["visible"].shape == (3,) and h["attention"].shape == (2,)
    assert single()["prediction"].shape == (1, 2)


# -- beyond the paper: outcomes anticipated in the order they are due; certainty continues ------

def _teach_late_then_early(h):
    """START -> B after 60 ticks three times, then START -> A after 20 ticks twice:
    p(B) = 3/5 (seen first, more probable), p(A) = 2/5 (sooner, probable: >= half of 3/5)."""
    feed(h, *passes((START, B), (START, B), (START, B), dt=60))
    feed(h, *passes((START, A), (START, A)))
    rows = {(r["x2"], r["y2"]): r for r in h.module.associations()}
    assert rows[B]["p"] == pytest.approx(0.6) and rows[A]["p"] == pytest.approx(0.4)


def test_soonest_anticipates_the_sooner_probable_outcome_then_moves_on_to_the_next():
    h = single(overdue=0)
    _teach_late_then_early(h)
    pos, cert = pass_(START, B, dt=60)
    out = feed(h, pos[:5 + 40], cert[:5 + 40])                    # hidden T = 1..40
    T = np.arange(1, 41)
    hidden = slice(5, 45)
    att, tta, pred = out["attention"][hidden], out["time_to_appearance"][hidden, 0], out["prediction"][hidden, 0]
    np.testing.assert_array_equal(att[T <= 20], np.tile(A, ((T <= 20).sum(), 1)))   # A first ...
    np.testing.assert_array_equal(tta[T <= 20], 20.0 - T[T <= 20])
    np.testing.assert_array_equal(att[T > 20], np.tile(B, ((T > 20).sum(), 1)))     # ... then B
    np.testing.assert_array_equal(tta[T > 20], 60.0 - T[T > 20])
    k = 40 - 1                                                    # T = 40: on the START -> B line
    np.testing.assert_allclose(pred[k], np.add(START, (40 / 60) * np.subtract(B, START)), atol=1e-9)


def test_an_overdue_outcome_stays_the_prediction_for_overdue_ticks_then_the_next_one():
    """A target a little late (wheel noise) is still looked for where it is due: A (due at
    T = 20) stays the expectation, due now (tta 0), until T = 20 + overdue; then B."""
    h = single(overdue=7)
    _teach_late_then_early(h)
    pos, cert = pass_(START, B, dt=60)
    out = feed(h, pos[:5 + 40], cert[:5 + 40])                    # hidden T = 1..40
    T = np.arange(1, 41)
    att, tta = out["attention"][5:45], out["time_to_appearance"][5:45, 0]
    held = T <= 27
    np.testing.assert_array_equal(att[held], np.tile(A, (held.sum(), 1)))
    np.testing.assert_array_equal(tta[held], np.maximum(20.0 - T[held], 0.0))
    np.testing.assert_array_equal(att[~held], np.tile(B, ((~held).sum(), 1)))
    np.testing.assert_array_equal(tta[~held], 60.0 - T[~held])


def test_most_probable_is_the_papers_rule():
    h = single(anticipate="most_probable")
    _teach_late_then_early(h)
    pos, cert = pass_(START, B, dt=60)
    out = feed(h, pos[:5 + 40], cert[:5 + 40])
    np.testing.assert_array_equal(out["attention"][5:45], np.tile(B, (40, 1)))      # B throughout


def test_an_improbable_outcome_is_not_anticipated_even_when_sooner():
    h = single(probable_fraction=0.8)                             # 0.4 < 0.8 * 0.6
    _teach_late_then_early(h)
    pos, cert = pass_(START, B, dt=60)
    out = feed(h, pos[:5 + 10], cert[:5 + 10])
    np.testing.assert_array_equal(out["attention"][5:15], np.tile(B, (10, 1)))


def _fading_pass(dt=20, last=0.3):
    """A pass whose detection fades to `last` before the target hides (a car entering a tunnel)."""
    pos, cert = pass_(START, A, dt=dt)
    cert = cert.copy()
    cert[:5] = np.linspace(1.0, last, 5)
    return pos, cert


def test_certainty_while_hidden_continues_from_the_last_visible_certainty():
    h = single()
    pos, cert = _fading_pass()
    out = feed(h, pos, cert)
    T = np.arange(1, 20)
    c = out["certainty"][5:24, 0]
    np.testing.assert_allclose(c, 0.3 * ALPHA ** T, rtol=1e-12)   # first pass: a smooth fall from 0.3
    assert out["certainty"][4, 0] == pytest.approx(0.3)
    out = feed(h, pos, cert)                                      # second pass: dip, then rise to p = 1
    c = out["certainty"][5:24, 0]
    np.testing.assert_allclose(c, (0.3 + T / 20 * 0.7) * ALPHA ** np.minimum(T, 20 - T), rtol=1e-12)
    assert abs(c[0] - 0.3) < 0.03 and c[-1] > 0.9                  # no jump at either end


def test_continue_certainty_false_is_the_papers_formula():
    h = single(continue_certainty=False)
    pos, cert = _fading_pass()
    out = feed(h, pos, cert)
    np.testing.assert_allclose(out["certainty"][5:24, 0], ALPHA ** np.arange(1, 20), rtol=1e-12)   # jumps to 0.97
    out = feed(h, pos, cert)
    T = np.arange(1, 20)
    np.testing.assert_allclose(out["certainty"][5:24, 0], ALPHA ** np.minimum(T, 20 - T), rtol=1e-12)


# -- forgetting (forget) --------------------------------------------------------------------------

def _missed(h):
    """One disappearance at START whose window (dt 20 x tolerance 2) passes: a failed trial."""
    approach, _ = pass_(START, A)
    pos = np.concatenate([approach[:5], np.full((70, 2), np.nan)])
    return feed(h, pos, np.concatenate([np.ones(5), np.zeros(70)]))


def test_forget_lowers_p_faster_after_failures():
    f = 0.8
    plain, forgetting = single(), single(forget=f)
    for h in (plain, forgetting):
        feed(h, *passes(*[(START, A)] * 4))                 # one association, 4 successes
        _missed(h)
        _missed(h)                                            # then two failed trials
    # (the sighting after a miss, back at the approach, is an outcome of its own: look at START -> A)
    a, b = ([r for r in h.module.associations() if r["x2"] == A[0]][0] for h in (plain, forgetting))
    assert (a["trials"], a["successes"]) == (6, 4) and a["p"] == pytest.approx(4 / 6)
    t = s = 1.0                                               # the first success creates it
    for ok in (1, 1, 1, 0, 0):                                # each resolved trial: counts x f, then + 1
        t, s = f * t + 1, f * s + ok
    assert b["trials"] == pytest.approx(t) and b["successes"] == pytest.approx(s)
    assert b["p"] == pytest.approx(s / t) and b["p"] < a["p"] - 0.05


def test_forget_default_is_no_forgetting_with_integer_counts():
    assert AttentiveTracker.parameters["forget"].default == 1.0
    seq = passes((START, A), (START, B), (START, A), (START, A), (START, B))
    outs = []
    for params in ({}, {"forget": 1.0}, {"forget": 0.8}):
        h = single(**params)
        outs.append(feed(h, *seq))
        outs[-1]["memory"] = h.module.memory
    for k in OUTPUTS:
        np.testing.assert_array_equal(outs[0][k], outs[1][k])
    assert outs[0]["memory"].trials.dtype == np.int64 and outs[0]["memory"].successes.dtype == np.int64
    assert [r["p"] for r in outs[0]["memory"].associations()] == pytest.approx([3 / 5, 2 / 5])
    assert not np.array_equal(outs[0]["certainty"], outs[2]["certainty"])   # the comparison can tell


def test_forget_must_be_above_zero():
    with pytest.raises(GraphError, match="forget"):
        single(forget=0.0)
    with pytest.raises(GraphError, match="forget"):
        single(forget=1.5)
