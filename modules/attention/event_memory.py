"""The association memory of the event-prediction system (paper section 2.1).

An association ⟨x, y⟩ → ⟨x′, y′, Δt, p⟩ says: a target that disappears at ⟨x, y⟩
reappears at ⟨x′, y′⟩ after Δt ticks with probability p.  This file holds the table
of associations as parallel numpy arrays of a fixed capacity and the operations
the tracker needs: match events within a radius, learn running means, keep
trials/successes for p, and evict the least used entry when the table is full.

Places are in the same frame as the tracker's input positions (pixels of the
image for a camera, metres for a world simulation); times are in ticks.  Numpy
arrays and no Module: it can be tested and analysed on its own.  It is used only at
events (about 100 calls in a 5,600-tick run), and there on a few entries: its methods
take and return the indices of the entries in question (ascending lists) and are plain
Python over flat views of the arrays.  numpy calls cost 30-160 us each at an event in a
run (cold caches; 1-3 us in a loop), which made the events a fifth of a multi_agent
tracker's time (bench/bench_multi_agent.py).  The table's arrays are changed in place
(the tracker holds flat views of some of them, a batch shares them).
"""
from __future__ import annotations

import math

import numpy as np

from ikaros_py import State
from ikaros_py.flat import flat_view

__all__ = ["EventMemory"]


class EventMemory:
    """A bounded table of disappear → reappear associations.

    Arrays (length ``capacity``; only entries with ``used`` True are meaningful):

    - ``x, y``       where the target disappeared (running mean over the events)
    - ``x2, y2``     where it reappeared (running mean)
    - ``dt``         ticks from the last sighting to the reappearance (running mean)
    - ``trials``     disappearances at ``x, y`` that were resolved for this entry (each
                     older one weighted by ``forget`` per later trial)
    - ``successes``  those followed by a reappearance matching this entry in time (so weighted)
    - ``count``      events merged into the running means (equals ``successes``)
    - ``p``          successes / trials, the conditional probability of the paper
    - ``owner``      the target that created the entry (used with per-target learning)
    - ``created``    creation order (older = smaller), for eviction among ties
    """

    x, y = State(doc="disappearance places"), State(doc="")
    x2, y2 = State(doc="reappearance places"), State(doc="")
    dt, p = State(doc="ticks to the reappearance"), State(doc="successes / trials")
    trials, successes, count = State(doc="resolved trials"), State(doc="successes"), State(doc="merged events")
    owner, created, used = State(doc="creating target"), State(doc="creation order"), State(doc="entry in use")
    size = State(doc="entries in use")
    _serial = State(doc="the next creation number")

    def set_radius(self, radius: float) -> None:
        """Events match when closer than ``radius`` (the frame of the positions)."""
        self.radius = float(radius)
        self._r2 = self.radius * self.radius

    def __init__(self, capacity: int, radius: float, forget: float = 1.0):
        """``forget`` (0 < forget ≤ 1, per resolved trial): each resolved trial first multiplies
        the entry's trials and successes by it, so p weighs the recent trials most (about the
        last 1 / (1 − forget) of them).  1 (the default): no forgetting, integer counts, p =
        successes / trials over every trial (the paper's estimate, bit for bit); below 1 the
        two counts are floats."""
        if capacity < 1:
            raise ValueError("capacity must be at least 1")
        if not 0.0 < forget <= 1.0:
            raise ValueError("forget must be in (0, 1]")
        c = self.capacity = int(capacity)
        self.forget = float(forget)
        self.set_radius(radius)
        self.x, self.y, self.x2, self.y2, self.dt, self.p = (np.zeros(c) for _ in range(6))
        # without forgetting the counts stay integers: the default is today's arithmetic exactly
        counts = np.int64 if self.forget == 1.0 else np.float64
        self.trials, self.successes = np.zeros(c, counts), np.zeros(c, counts)
        self.count = np.zeros(c, np.int64)
        self.owner = np.full(c, -1, np.int64)
        self.created = np.zeros(c, np.int64)
        self.used = np.zeros(c, bool)
        self.size = 0
        self._serial = 0
        self.make_views()

    def make_views(self) -> None:
        """The flat views the methods work through (ikaros_py/flat.py); made again by whoever
        replaces the arrays (AttentiveTracker.share)."""
        self._f_x, self._f_y, self._f_x2, self._f_y2, self._f_dt, self._f_p = (
            flat_view(a) for a in (self.x, self.y, self.x2, self.y2, self.dt, self.p))
        self._f_trials, self._f_successes, self._f_count = (flat_view(a) for a in (self.trials, self.successes,
                                                                                  self.count))
        self._f_owner, self._f_created, self._f_used = (flat_view(a) for a in (self.owner, self.created, self.used))

    # -- matching --------------------------------------------------------------------
    def _mine(self, owner: int) -> list[int]:
        """Entries in use, only ``owner``'s when it is ≥ 0 (ascending)."""
        if owner < 0:
            return [k for k, u in enumerate(self._f_used.tolist()) if u]
        of = self._f_owner
        return [k for k, u in enumerate(self._f_used.tolist()) if u and of[k] == owner]

    def near_disappear(self, x: float, y: float, owner: int = -1) -> list[int]:
        """The entries (ascending) whose disappear place is within the radius of (x, y).

        ``owner`` ≥ 0 keeps only that target's entries (per-target learning);
        −1 uses every entry.
        """
        ax, ay, r2, near = self._f_x, self._f_y, self._r2, []
        for k in self._mine(owner):
            dx, dy = ax[k] - x, ay[k] - y
            if dx * dx + dy * dy <= r2:
                near.append(k)
        return near

    def find(self, x, y, x2, y2, dt, tolerance: float, owner: int = -1) -> int:
        """The entry that the event (x, y) → (x2, y2) after dt ticks matches, or −1.

        Matching: both places within the radius and dt within
        [entry.dt / tolerance, entry.dt × tolerance].  Among several, the one with
        the smallest summed squared distance of the two places (the first of equals).
        """
        ax, ay, bx, by, bdt, r2 = self._f_x, self._f_y, self._f_x2, self._f_y2, self._f_dt, self._r2
        found, best, best_d = False, 0, math.inf   # as argmin over the matches (inf elsewhere): the first smallest
        for k in self._mine(owner):
            dx, dy = ax[k] - x, ay[k] - y
            d_from = dx * dx + dy * dy
            dx, dy = bx[k] - x2, by[k] - y2
            d_to = dx * dx + dy * dy
            e = bdt[k]
            # not later than dt x tolerance, not earlier than dt / tolerance (0 x inf: NaN, no match)
            if d_from <= r2 and d_to <= r2 and e * tolerance >= dt and e / tolerance <= dt:
                found = True
                if d_to + d_from < best_d:
                    best, best_d = k, d_to + d_from
        return best if found else -1

    def best(self, ks: list[int]) -> int:
        """The most probable of the entries ``ks`` (ascending; ties: most successes, then
        oldest), or −1.  p is never NaN (trials >= 1), so Python's max is numpy's."""
        if not ks:
            return -1
        p, successes, created = self._f_p, self._f_successes, self._f_created
        top = max([p[k] for k in ks])
        ks = [k for k in ks if p[k] == top]
        top = max([successes[k] for k in ks])
        return min([k for k in ks if successes[k] == top], key=created.__getitem__)   # created: unique

    def soonest(self, ks: list[int], hidden_ticks: float, fraction: float) -> int:
        """The probable one of the entries ``ks`` (ascending) due soonest, or −1 (for
        anticipating outcomes in order).

        Probable: p ≥ ``fraction`` × the largest p in ``ks``.  Among the probable ones
        whose expected time has not passed (dt ≥ ``hidden_ticks``) the smallest dt
        (ties: the most probable, then as :meth:`best`); when every probable one has
        passed, the latest of them (the target is still expected there, late).
        """
        if not ks:
            return -1
        p, dt = self._f_p, self._f_dt
        bound = fraction * max([p[k] for k in ks])
        cand = [k for k in ks if p[k] >= bound]
        due = [k for k in cand if dt[k] >= hidden_ticks]
        if due:                                             # not yet passed: the soonest
            soon = min([dt[k] for k in due])
            return self.best([k for k in due if dt[k] == soon])
        late = max([dt[k] for k in cand])                   # all passed: the latest
        return self.best([k for k in cand if dt[k] == late])

    def most_trials(self, ks: list[int], plus: list | None = None):
        """The most trials among the entries ``ks``, each plus ``plus[n]`` for the n-th when
        given; at least 1 (an int without forgetting, else a float)."""
        trials = self._f_trials
        if plus is None:
            return max([1] + [trials[k] for k in ks])
        return max([1] + [trials[k] + d for k, d in zip(ks, plus)])

    def expired(self, hidden_ticks: float, tolerance: float, ks: list[int]) -> list[int]:
        """The entries of ``ks`` whose time window (dt × tolerance) is over, in the order of ``ks``."""
        dt = self._f_dt                                     # 0 x inf (no window): NaN, not over
        return [k for k in ks if dt[k] * tolerance < hidden_ticks]

    # -- learning --------------------------------------------------------------------
    def learn(self, k: int, x, y, x2, y2, dt) -> None:
        """Merge a matching event into entry k: running means (rate 1/count), a success."""
        count = self._f_count[k] = self._f_count[k] + 1
        rate = 1.0 / count
        for a, v in ((self._f_x, x), (self._f_y, y), (self._f_x2, x2), (self._f_y2, y2), (self._f_dt, dt)):
            a[k] += rate * (v - a[k])
        trials, successes = self._f_trials, self._f_successes
        if self.forget != 1.0:                              # old trials fade before this one counts
            trials[k] *= self.forget
            successes[k] *= self.forget
        trials[k] += 1
        successes[k] += 1
        self._f_p[k] = successes[k] / trials[k]

    def fail(self, ks: list[int]) -> None:
        """A failed trial for every entry of ``ks`` (no matching reappearance)."""
        trials, successes, p, forget = self._f_trials, self._f_successes, self._f_p, self.forget
        for k in ks:
            if forget != 1.0:                               # old trials fade before this one counts
                trials[k] *= forget
                successes[k] *= forget
            t = trials[k] = trials[k] + 1
            p[k] = successes[k] / t

    def add(self, x, y, x2, y2, dt, owner: int = -1, trials: int = 1,
            protect=()) -> tuple[int, bool]:
        """Store a new entry with one success out of ``trials``; returns (index, evicted).

        When the table is full the least used entry is replaced: fewest successes,
        the oldest among ties, skipping the entries in ``protect`` (indices in use by a
        hidden target) unless every entry is protected.
        """
        evicted = self.size >= self.capacity
        if not evicted:
            k = self._f_used.tolist().index(False)          # first free slot
            self.size += 1
        else:
            k = self._victim(protect)
        for a, v in ((self._f_x, x), (self._f_y, y), (self._f_x2, x2), (self._f_y2, y2), (self._f_dt, dt)):
            a[k] = v
        t = self._f_trials[k] = max(int(trials), 1) if self.forget == 1.0 else max(float(trials), 1.0)
        self._f_successes[k] = self._f_count[k] = 1
        self._f_p[k] = 1.0 / t
        self._f_owner[k] = owner
        self._f_created[k] = int(self._serial)
        self._serial += 1
        self._f_used[k] = True
        return k, evicted

    def _victim(self, protect) -> int:
        cand = self._mine(-1)
        unprotected = [k for k in cand if k not in protect]
        if unprotected:
            cand = unprotected
        successes = self._f_successes
        fewest = min([successes[k] for k in cand])
        return min([k for k in cand if successes[k] == fewest], key=self._f_created.__getitem__)

    # -- inspection ------------------------------------------------------------------
    def associations(self) -> list[dict]:
        """The stored entries as dicts (in creation order), for tests and analysis."""
        rows = [k for k in range(self.capacity) if self.used[k]]
        rows.sort(key=lambda k: self.created[k])
        return [dict(index=k, x=float(self.x[k]), y=float(self.y[k]), x2=float(self.x2[k]),
                     y2=float(self.y2[k]), dt=float(self.dt[k]), p=float(self.p[k]),
                     trials=self._n(self.trials[k]), successes=self._n(self.successes[k]),
                     count=int(self.count[k]), owner=int(self.owner[k])) for k in rows]

    def _n(self, v):
        """A count as a Python number: int without forgetting, float with it."""
        return int(v) if self.forget == 1.0 else float(v)

    def __len__(self) -> int:
        return self.size
