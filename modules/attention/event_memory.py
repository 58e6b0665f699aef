"""The association memory of the event-prediction system (paper section 2.1).

An association ⟨x, y⟩ → ⟨x′, y′, Δt, p⟩ says: a target that disappears at ⟨x, y⟩
reappears at ⟨x′, y′⟩ after Δt ticks with probability p.  This file holds the table
of associations as parallel numpy arrays of a fixed capacity and the operations
the tracker needs: match events within a radius, learn running means, keep
trials/successes for p, and evict the least used entry when the table is full.

Places are in the same frame as the tracker's input positions (pixels of the
image for a camera, metres for a world simulation); times are in ticks.  Pure
numpy, no Module: it can be tested and analysed on its own.  It is used only at
events (about 100 calls in a 5,600-tick run), so its methods are plain numpy
expressions, except the choices among a few entries (``find``, ``best``, ``soonest``),
which are plain Python over the indices of the entries in question: numpy's masked
reductions on the whole table cost 40-90 us a call there, a third of a multi_agent
tracker's time (bench/bench_multi_agent.py).  The table's arrays are changed in place (the
tracker holds flat views of some of them).
"""
from __future__ import annotations

import math

import numpy as np

from ikaros_py import State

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

    # -- matching --------------------------------------------------------------------
    @staticmethod
    def _dist2(ax, ay, x, y) -> np.ndarray:
        """Squared distance from (x, y) to every (ax, ay)."""
        dx, dy = ax - x, ay - y
        return dx * dx + dy * dy

    def _mine(self, owner: int) -> np.ndarray:
        """Entries in use, only ``owner``'s when it is ≥ 0."""
        return self.used & (self.owner == owner) if owner >= 0 else self.used

    def near_disappear(self, x: float, y: float, owner: int = -1) -> np.ndarray:
        """Mask of the entries whose disappear place is within the radius of (x, y).

        ``owner`` ≥ 0 keeps only that target's entries (per-target learning);
        −1 uses every entry.  (Called at events only, ~100 times a run: plain expressions.)
        """
        return (self._dist2(self.x, self.y, x, y) <= self._r2) & self._mine(owner)

    def find(self, x, y, x2, y2, dt, tolerance: float, owner: int = -1) -> int:
        """The entry that the event (x, y) → (x2, y2) after dt ticks matches, or −1.

        Matching: both places within the radius and dt within
        [entry.dt / tolerance, entry.dt × tolerance].  Among several, the one with
        the smallest summed squared distance of the two places.
        """
        ax, ay, bx, by, bdt = (a.tolist() for a in (self.x, self.y, self.x2, self.y2, self.dt))
        r2 = self._r2
        found, best, best_d = False, 0, math.inf   # as argmin over the matches (inf elsewhere): the first smallest
        for k in np.flatnonzero(self._mine(owner)).tolist():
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

    def _oldest(self, mask: np.ndarray) -> int:
        """The entry of ``mask`` created first."""
        return int(np.argmin(np.where(mask, self.created, np.inf)))

    def best(self, mask: np.ndarray) -> int:
        """The most probable entry of ``mask`` (ties: most successes, then oldest), or −1."""
        return self._best(np.flatnonzero(mask).tolist())

    def _best(self, ks: list[int]) -> int:
        """:meth:`best` of the entries ``ks`` (ascending indices).  p is never NaN (trials >= 1),
        so Python's max is numpy's."""
        if not ks:
            return -1
        p, successes, created = self.p.tolist(), self.successes.tolist(), self.created.tolist()
        top = max(p[k] for k in ks)
        ks = [k for k in ks if p[k] == top]
        top = max(successes[k] for k in ks)
        return min((k for k in ks if successes[k] == top), key=lambda k: created[k])   # created: unique

    def soonest(self, mask: np.ndarray, hidden_ticks: float, fraction: float) -> int:
        """The probable entry of ``mask`` due soonest, or −1 (for anticipating outcomes in order).

        Probable: p ≥ ``fraction`` × the largest p in ``mask``.  Among the probable ones
        whose expected time has not passed (dt ≥ ``hidden_ticks``) the smallest dt
        (ties: the most probable, then as :meth:`best`); when every probable one has
        passed, the latest of them (the target is still expected there, late).
        """
        ks = np.flatnonzero(mask).tolist()
        if not ks:
            return -1
        p, dt = self.p.tolist(), self.dt.tolist()
        bound = fraction * max(p[k] for k in ks)
        cand = [k for k in ks if p[k] >= bound]
        due = [k for k in cand if dt[k] >= hidden_ticks]
        if due:                                             # not yet passed: the soonest
            soon = min(dt[k] for k in due)
            return self._best([k for k in due if dt[k] == soon])
        late = max(dt[k] for k in cand)                     # all passed: the latest
        return self._best([k for k in cand if dt[k] == late])

    def expired(self, hidden_ticks: float, tolerance: float, pending: np.ndarray) -> np.ndarray:
        """Mask of ``pending`` entries whose time window (dt × tolerance) is over."""
        with np.errstate(invalid="ignore"):                 # 0 x inf in unused entries (no window)
            return (self.dt * tolerance < hidden_ticks) & pending

    # -- learning --------------------------------------------------------------------
    def learn(self, k: int, x, y, x2, y2, dt) -> None:
        """Merge a matching event into entry k: running means (rate 1/count), a success."""
        self.count[k] += 1
        rate = 1.0 / self.count[k]
        self.x[k] += rate * (x - self.x[k])
        self.y[k] += rate * (y - self.y[k])
        self.x2[k] += rate * (x2 - self.x2[k])
        self.y2[k] += rate * (y2 - self.y2[k])
        self.dt[k] += rate * (dt - self.dt[k])
        if self.forget != 1.0:                              # old trials fade before this one counts
            self.trials[k] *= self.forget
            self.successes[k] *= self.forget
        self.trials[k] += 1
        self.successes[k] += 1
        self.p[k] = self.successes[k] / self.trials[k]

    def fail(self, mask: np.ndarray) -> None:
        """A failed trial for every entry of ``mask`` (no matching reappearance)."""
        if self.forget != 1.0:                              # in place: the arrays are shared
            np.multiply(self.trials, self.forget, out=self.trials, where=mask)
            np.multiply(self.successes, self.forget, out=self.successes, where=mask)
        np.add(self.trials, 1, out=self.trials, where=mask)
        np.divide(self.successes, self.trials, out=self.p, where=self.used)

    def add(self, x, y, x2, y2, dt, owner: int = -1, trials: int = 1,
            protect: np.ndarray | None = None) -> tuple[int, bool]:
        """Store a new entry with one success out of ``trials``; returns (index, evicted).

        When the table is full the least used entry is replaced: fewest successes,
        the oldest among ties, skipping entries in ``protect`` (in use by a hidden
        target) unless every entry is protected.
        """
        evicted = self.size >= self.capacity
        if not evicted:
            k = int(np.argmin(self.used))                   # first free slot
            self.size += 1
        else:
            k = self._victim(protect)
        self.x[k], self.y[k], self.x2[k], self.y2[k], self.dt[k] = x, y, x2, y2, dt
        self.trials[k] = max(int(trials), 1) if self.forget == 1.0 else max(float(trials), 1.0)
        self.successes[k] = self.count[k] = 1
        self.p[k] = 1.0 / self.trials[k]
        self.owner[k] = owner
        self.created[k] = self._serial
        self._serial += 1
        self.used[k] = True
        return k, evicted

    def _victim(self, protect) -> int:
        cand = self.used
        if protect is not None:
            unprotected = self.used & ~protect
            if unprotected.any():
                cand = unprotected
        top = np.iinfo(np.int64).max if self.forget == 1.0 else np.inf
        fewest = np.min(self.successes, where=cand, initial=top)
        return self._oldest((self.successes == fewest) & cand)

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
