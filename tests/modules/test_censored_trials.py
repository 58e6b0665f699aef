"""Censored trials (issue 22, item 2): a trial fails only when its place was observable when due.

The tracker asks through ``watch`` (one place per target, for the next tick) and reads the
answer in ``observable`` on that tick; here a stand-in for VisualFilter answers from a set of
places the scout "can see".  Frames: pixels; time: ticks.  Scenario: a fork behind one
occluder: from START the target comes out at A after 20 ticks or at B after 40.
"""
import numpy as np
import pytest

from ikaros_py.modules.attention.attentive_tracker import AttentiveTracker
from ikaros_py.testing import ModuleHarness

START, A, B = (200.0, 240.0), (300.0, 240.0), (300.0, 400.0)


def tracker(**params):
    return ModuleHarness(AttentiveTracker, params=params,
                         inputs={"position": np.zeros(2), "certainty": np.zeros(1), "observable": np.zeros(1)})


def passage(end, dt):
    """Visible at START for 3 ticks, hidden dt - 1 ticks, then visible at ``end`` for 3 ticks."""
    pos = [START] * 3 + [(np.nan, np.nan)] * (dt - 1) + [end] * 3
    cert = [1.0] * 3 + [0.0] * (dt - 1) + [1.0] * 3
    return pos, cert


def run(h, passages, seen_places=(), log=None):
    """Feed the passages; ``observable`` answers 1 when last tick's ``watch`` is in seen_places."""
    for end, dt in passages:
        for p, c in zip(*passage(end, dt)):
            asked = h["watch"][0].copy()
            answer = 1.0 if any(np.allclose(asked, q) for q in seen_places) else 0.0
            h.step(position=np.array(p), certainty=np.array([c]), observable=np.array([answer]))
            if log is not None:
                log.append((asked, answer, h["watch"][0].copy()))
    return {(r["x2"], r["y2"]): r for r in h.module.associations()}


TRAP = [(A, 20)] + [(B, 40)] * 6     # A seen once; then A passes unseen six times, B is seen


def test_an_outcome_due_while_out_of_sight_is_not_a_failed_trial():
    rows = run(tracker(), TRAP)
    assert (rows[A]["trials"], rows[A]["successes"]) == (1, 1) and rows[A]["p"] == 1.0
    assert rows[B]["successes"] == 6


def test_count_unobserved_keeps_the_old_counting():
    rows = run(tracker(count_unobserved=True), TRAP)
    assert (rows[A]["trials"], rows[A]["successes"]) == (7, 1)
    assert rows[A]["p"] == pytest.approx(1 / 7)


def test_an_outcome_looked_at_when_due_and_not_there_fails():
    rows = run(tracker(), TRAP, seen_places=[A])
    assert (rows[A]["trials"], rows[A]["successes"]) == (7, 1)


def test_a_target_back_elsewhere_before_an_outcome_is_due_fails_it():
    # B (40 ticks) learned first; the target comes back at A after 20 ticks, before B was due:
    # B's fate is known (the next appearance was another one), a failed trial
    rows = run(tracker(), [(B, 40), (A, 20)])
    assert (rows[B]["trials"], rows[B]["successes"]) == (2, 1)
    assert (rows[A]["trials"], rows[A]["successes"]) == (2, 1)   # the new one: both disappearances there


def test_an_expired_window_fails_only_an_observed_trial():
    hidden = [(A, 20), (A, 20), ((np.nan, np.nan), 60)]    # the third time the target never comes back
    rows = run(tracker(time_tolerance=2.0), hidden[:2])
    assert rows[A]["trials"] == 2
    h = tracker(time_tolerance=2.0)
    run(h, hidden)
    assert h.module.associations()[0]["trials"] == 2          # unobserved: no count
    h = tracker(time_tolerance=2.0)
    run(h, hidden, seen_places=[A])
    assert h.module.associations()[0]["trials"] == 3          # looked at, not there: failed


def test_watch_asks_for_the_due_place_from_its_due_tick_until_answered_or_overdue():
    h = tracker(overdue=3)
    run(h, [(A, 20)])                                         # learn A: dt = 20
    log = []
    run(h, [((np.nan, np.nan), 30)], log=log)
    # tick k of this passage: T = k - 2 while hidden; watch is written for T + 1
    asks = [k for k, (_, _, w) in enumerate(log) if np.all(np.isfinite(w))]
    T = [k - 2 for k in asks]
    assert T == [19, 20, 21, 22]                              # for T + 1 = 20 .. 23 (due 20, overdue 3)
    np.testing.assert_array_equal(log[asks[0]][2], A)
    # answered "observable" once: asked no more for that trial
    h = tracker(overdue=3)
    run(h, [(A, 20)])
    log = []
    run(h, [((np.nan, np.nan), 30)], seen_places=[A], log=log)
    asks = [k for k, (_, _, w) in enumerate(log) if np.all(np.isfinite(w))]
    assert [k - 2 for k in asks] == [19]


def test_without_observable_connected_every_trial_counts_as_before():
    plain = ModuleHarness(AttentiveTracker, inputs={"position": np.zeros(2), "certainty": np.zeros(1)})
    for end, dt in TRAP:
        for p, c in zip(*passage(end, dt)):
            plain.step(position=np.array(p), certainty=np.array([c]))
            assert np.all(np.isnan(plain["watch"]))
    rows = {(r["x2"], r["y2"]): r for r in plain.module.associations()}
    assert (rows[A]["trials"], rows[A]["successes"]) == (7, 1)


# -- the paper's rules (rules: paper) ---------------------------------------------------------------

def test_paper_certainty_is_alpha_to_the_distance_from_either_event_p_kept_apart():
    h = tracker(rules="paper")
    rows = run(h, [(A, 20), (B, 40), (A, 20)])   # a fork; with the paper's counting p(A) = 2/3, p(B) = 1/2
    assert rows[A]["p"] == pytest.approx(2 / 3) and rows[B]["p"] == pytest.approx(0.5)
    c = []
    for p, cert in zip(*passage(A, 20)):
        h.step(position=np.array(p), certainty=np.array([cert]), observable=np.zeros(1))
        c.append(float(h["certainty"][0]))
    T = np.arange(1, 20)
    np.testing.assert_allclose(c[3:22], 0.97 ** np.minimum(T, 20 - T), rtol=1e-12)
    assert c[22] == 1.0                                       # seen again (the project's: p there)


def test_paper_a_new_outcome_starts_at_p_one():
    rows = run(tracker(rules="paper"), [(A, 20), (A, 20), (B, 40)])
    assert rows[B]["trials"] == 1 and rows[B]["p"] == 1.0
    rows = run(tracker(), [(A, 20), (A, 20), (B, 40)])
    assert rows[B]["trials"] == 3                             # the project's: the disappearances seen there


def test_paper_has_no_time_window():
    rows = run(tracker(rules="paper"), [(A, 20), (A, 70)])    # 3.5 x dt: the same association
    assert len(rows) == 1 and rows[A]["successes"] == 2 and rows[A]["dt"] == 45.0
    h = tracker()
    run(h, [(A, 20), (A, 70)])                                # window [10, 40]: a new one
    assert [r["dt"] for r in h.module.associations()] == [20.0, 70.0]
