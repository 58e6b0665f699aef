"""EventMemory's choices among entries (find, best, soonest) and its failed trials against their rules written as
whole-table numpy expressions (how they were computed before they became plain Python over
the entries in question), on random tables full of ties: the same entry every time."""
import numpy as np
import pytest

from modules.attention.event_memory import EventMemory


def _numpy_best(mem, mask):
    if not mask.any():
        return -1
    top_p = (mem.p == np.max(mem.p, where=mask, initial=-1.0)) & mask
    top_s = (mem.successes == np.max(mem.successes, where=top_p, initial=-1)) & top_p
    return int(np.argmin(np.where(top_s, mem.created, np.inf)))


def _numpy_soonest(mem, mask, hidden_ticks, fraction):
    if not mask.any():
        return -1
    cand = (mem.p >= fraction * np.max(mem.p, where=mask, initial=-1.0)) & mask
    due = (mem.dt >= hidden_ticks) & cand
    if due.any():
        cand, key = due, mem.dt
    else:
        key = -mem.dt
    key = np.where(cand, key, np.inf)
    return _numpy_best(mem, key == key.min())


def _numpy_find(mem, x, y, x2, y2, dt, tolerance, owner):
    d_from = (mem.x - x) ** 2 + (mem.y - y) ** 2
    d_to = (mem.x2 - x2) ** 2 + (mem.y2 - y2) ** 2
    mine = mem.used & (mem.owner == owner) if owner >= 0 else mem.used
    with np.errstate(invalid="ignore"):
        m = ((d_from <= mem._r2) & mine & (d_to <= mem._r2)
             & (mem.dt * tolerance >= dt) & (mem.dt / tolerance <= dt))
    if not m.any():
        return -1
    return int(np.argmin(np.where(m, d_to + d_from, np.inf)))


def _indices(mask):
    """The entries of a mask as EventMemory takes them: ascending indices."""
    return np.flatnonzero(mask).tolist()


def _random_memory(rng, forget):
    """A table of 12 slots, some unused, on a grid of places (equal distances), dt in whole ticks
    and p from small counts (equal values), owners 0 or 1."""
    mem = EventMemory(12, radius=1.0, forget=forget)
    grid = np.array([0.0, 0.5, 1.0])
    for _ in range(int(rng.integers(1, 13))):
        trials = int(rng.integers(1, 5))
        k, _ = mem.add(*rng.choice(grid, 4), float(rng.integers(1, 6)), int(rng.integers(0, 2)), trials)
        for _ in range(int(rng.integers(0, 3))):
            mem.learn(k, *rng.choice(grid, 4), float(rng.integers(1, 6)))
    if rng.random() < 0.5:
        mem.fail(_indices(mem.used & (rng.random(12) < 0.3)))
    for k in np.flatnonzero(mem.used & (rng.random(12) < 0.2)):   # free some slots again
        mem.used[k] = False
        mem.size -= 1
    return mem


@pytest.mark.parametrize("forget", [1.0, 0.8])
def test_find_best_and_soonest_choose_as_the_whole_table_rules(forget):
    rng = np.random.default_rng(7)
    choices = set()
    for _ in range(400):
        mem = _random_memory(rng, forget)
        mask = mem.used & (rng.random(12) < 0.7)
        assert mem.best(_indices(mask)) == _numpy_best(mem, mask)
        for hidden, fraction in ((0, 0.5), (3, 0.5), (6, 1.0), (2, 0.0)):
            got = mem.soonest(_indices(mask), hidden, fraction)
            assert got == _numpy_soonest(mem, mask, hidden, fraction)
            choices.add(got)
        x, y, x2, y2 = rng.choice([0.0, 0.5, 1.0, 2.0], 4)
        for dt, tolerance, owner in ((float(rng.integers(1, 8)), 2.0, -1), (3.0, np.inf, 1), (2.5, 1.0, 0)):
            assert mem.find(x, y, x2, y2, dt, tolerance, owner) == _numpy_find(mem, x, y, x2, y2, dt, tolerance,
                                                                                owner)
    assert -1 in choices and len(choices) > 6          # the cases met: none, and many different entries


@pytest.mark.parametrize("forget", [1.0, 0.8])
def test_a_failed_trial_counts_as_the_whole_table_rule(forget):
    rng = np.random.default_rng(11)
    for _ in range(100):
        mem = _random_memory(rng, forget)
        mask = mem.used & (rng.random(12) < 0.5)
        trials, successes, p = mem.trials.copy(), mem.successes.copy(), mem.p.copy()
        if forget != 1.0:
            trials[mask] *= forget
            successes[mask] *= forget
        trials[mask] += 1
        p[mem.used] = successes[mem.used] / trials[mem.used]
        mem.fail(_indices(mask))
        for got, want in ((mem.trials, trials), (mem.successes, successes), (mem.p, p)):
            assert got.dtype == want.dtype and got.tobytes() == want.tobytes()


@pytest.mark.parametrize("forget", [1.0, 0.8])
def test_places_windows_and_the_evicted_entry_are_the_whole_table_rules(forget):
    rng = np.random.default_rng(5)
    victims = set()
    for _ in range(200):
        mem = _random_memory(rng, forget)
        x, y = rng.choice([0.0, 0.5, 1.0, 2.0], 2)
        for owner in (-1, 0, 1):
            mine = mem.used & (mem.owner == owner) if owner >= 0 else mem.used
            near = ((mem.x - x) ** 2 + (mem.y - y) ** 2 <= mem._r2) & mine
            assert mem.near_disappear(x, y, owner) == _indices(near)
        pending = mem.used & (rng.random(12) < 0.6)
        plus = rng.integers(0, 2, 12)                 # the tracker's "not counted yet" (censored trials)
        assert mem.most_trials(_indices(pending)) == np.max(mem.trials, where=pending, initial=1)
        assert mem.most_trials(_indices(pending), plus[pending].tolist()) == np.max(mem.trials + plus, where=pending,
                                                                                     initial=1)
        for hidden, tolerance in ((3, 1.5), (0, 1.0), (8, np.inf), (2.5, 2.0)):
            with np.errstate(invalid="ignore"):
                over = (mem.dt * tolerance < hidden) & pending
            assert mem.expired(hidden, tolerance, _indices(pending)) == _indices(over)
        while mem.size < mem.capacity:                # fill the table, then one more evicts
            mem.add(0.0, 0.0, 1.0, 1.0, 2.0, 0, 1)
        protect = set(_indices(rng.random(12) < rng.choice([0.3, 1.0])))
        cand = mem.used & ~np.isin(np.arange(12), list(protect))
        if not cand.any():
            cand = mem.used
        fewest = mem.successes[cand].min()
        want = int(np.argmin(np.where((mem.successes == fewest) & cand, mem.created, np.inf)))
        k, evicted = mem.add(2.0, 2.0, 0.0, 0.0, 4.0, 1, 3, protect)
        assert evicted and k == want and mem.created[k] == mem.created.max()
        assert (mem.x[k], mem.dt[k], mem.trials[k], mem.successes[k], mem.p[k], mem.owner[k]) == (2.0, 4.0, 3, 1, 1 / 3, 1)
        victims.add(k)
    assert len(victims) > 6


@pytest.mark.parametrize("forget", [1.0, 0.8])
def test_learning_merges_the_event_into_its_entry_only(forget):
    rng = np.random.default_rng(3)
    for _ in range(100):
        mem = _random_memory(rng, forget)
        ks = _indices(mem.used)
        if not ks:
            continue
        k = int(rng.choice(ks))
        before = {a: getattr(mem, a).copy() for a in ("x", "y", "x2", "y2", "dt", "trials", "successes", "count", "p")}
        event = dict(zip(("x", "y", "x2", "y2", "dt"), rng.random(5) * 3))
        mem.learn(k, *event.values())
        count = before["count"][k] + 1
        for a, v in event.items():
            assert getattr(mem, a)[k] == before[a][k] + (1.0 / count) * (v - before[a][k])
        trials = before["trials"][k] * forget + 1 if forget != 1.0 else before["trials"][k] + 1
        successes = before["successes"][k] * forget + 1 if forget != 1.0 else before["successes"][k] + 1
        assert (mem.count[k], mem.trials[k], mem.successes[k], mem.p[k]) == (count, trials, successes,
                                                                             successes / trials)
        for a, old in before.items():                 # no other entry changed
            assert np.array_equal(np.delete(getattr(mem, a), k), np.delete(old, k))
