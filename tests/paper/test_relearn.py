"""The measures of the 'learn, then change the world' experiment (experiments/paper/relearn.py)."""
import numpy as np

from ikaros_paper.relearn import _laps_to_plateau, _stale


def _mem(used, created, trials, successes, count=None, forget=1.0):
    trials, successes = np.array(trials), np.array(successes)
    return {"used": np.array(used), "created": np.array(created), "trials": trials, "successes": successes,
            "count": np.array(successes if count is None else count), "forget": forget,
            "p": np.where(trials > 0, successes / np.maximum(trials, 1), 0.0)}


def test_stale_counts_the_associations_that_only_failed():
    before = [_mem([True, True, True, False], [0, 1, 2, 0], [10, 10, 4, 0], [10, 5, 4, 0])]
    after = [_mem([True, True, True, True], [0, 1, 9, 3], [14, 12, 1, 1], [10, 7, 1, 1])]
    # entry 0 only failed (4 trials); entry 1 also succeeded; entry 2 was evicted and reused; 3 is new
    out = _stale(before, after)
    assert out["n"] == 1 and out["failed"] == 4
    assert out["p_before"] == 1.0 and np.isclose(out["p_after"], 10 / 14)


def test_laps_to_plateau_is_the_first_lap_within_the_margin():
    assert _laps_to_plateau([0.5, 0.3, 0.105, 0.09], 0.1, 0.1) == 3
    assert _laps_to_plateau([0.5, 0.3], 0.1, 0.1) is None


def test_stale_with_forgetting_counts_failures_from_the_faded_successes():
    f = 0.9
    before = [_mem([True, True], [0, 1], [10.0, 10.0], [10.0, 5.0], count=[30, 8], forget=f)]
    t = 10.0
    for _ in range(3):
        t = f * t + 1
    # entry 0: three failures (successes x f^3, count unchanged); entry 1: a success (count + 1)
    after = [_mem([True, True], [0, 1], [t, 10.0], [10.0 * f ** 3, 5.5], count=[30, 9], forget=f)]
    out = _stale(before, after)
    assert out["n"] == 1 and out["failed"] == 3
    assert np.isclose(out["p_after"], 10.0 * f ** 3 / t)


def test_the_spec_is_found_by_its_built_in_name():
    from ikaros_py.builtins import names
    from ikaros_paper.relearn import load_spec
    spec = load_spec("relearn")
    assert spec["graph"] == str((names("graphs")["multi_agent"]).resolve()) and spec["seeds"] == 10
