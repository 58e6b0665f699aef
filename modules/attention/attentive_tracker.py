"""AttentiveTracker: the event-prediction system of the paper (section 2.1).

A disappearance (certainty falls below disappear_threshold) is stored in working
memory with the place ⟨x, y⟩ where the target was last seen.  When the target
reappears at ⟨x′, y′⟩ after Δt ticks the tracker learns the association
⟨x, y⟩ → ⟨x′, y′, Δt, p⟩ (see event_memory.py).  While a target is hidden and an
association matches its disappearance place, one of them predicts it:

    x̂ = x + (T/Δt)(x′ − x),  ŷ = y + (T/Δt)(y′ − y)     (T clamped at Δt)
    c = ((1 − T/Δt) c₀ + (T/Δt) p) · α^min(T, Δt − T)  for T ≤ Δt,   p · α^(T − Δt) after

with c₀ the certainty at the last visible tick, and the overt focus jumps at once to
where the next target is expected to appear.

Which association predicts (``anticipate``).  The paper: "the most probable prediction
is selected".  That is a learning trap when one disappearance has several outcomes
one after another (a guard that vanishes behind a wall is seen again in the first
opening the scout happens to look at, later in others): the most probable outcome is
the one seen first, the head waits there, and an opening the target passes sooner is
never looked at again, so its p never grows.  ``anticipate: soonest`` (the default)
takes the *probable* outcomes (p ≥ ``probable_fraction`` × the best p of the pending
ones) in the order they are due: the one with the smallest Δt whose time has not
passed; when T passes its Δt, the next one; after the last, that last one (late).
An outcome stays the prediction ``overdue`` ticks after it is due (its time to
appearance 0) before the next one takes over: a guard with wheel noise is as often a
few ticks late as early, and a head that turns away at the due tick misses half of
its reappearances there, which then lose p until they drop out.
``anticipate: most_probable`` is the paper's rule.

Certainty while hidden (``continue_certainty``).  The paper's c = α^min(T, Δt − T)
restarts at 1 on the first hidden tick although the detection was already weak (a
car half inside the tunnel): a jump up in Fig. 3b.  With ``continue_certainty``
(the default) the curve starts from the last visible certainty c₀ and ends at the
association's p at the expected reappearance (the factor in front of the paper's
dip moves linearly from c₀ to p), so it falls smoothly on a first pass (c₀ · α^T, no
association) and dips and rises on later ones, with no jump at either end.  With
c₀ = 1 and p = 1 it is the paper's formula; ``continue_certainty: false`` uses c₀ = 1
(then c = (1 − T/Δt + (T/Δt) p) · α^min(T, Δt − T)).

How p is estimated (p(E2 within the expected time | E1)): every association whose
disappear place matches a disappearance is *pending* for that target.  The
reappearance resolves them: the association it matches gets a success (and its
running means are updated with rate 1/count); every other pending one gets a failed
trial; so does a pending one whose window Δt × time_tolerance passes first.
A new association at a place where others exist starts with as many trials as the
most-tried of them (the disappearances seen there so far), so at a fork with 3:1
outcomes p → 0.75 and 0.25 whatever the order the outcomes came in.  p is counted
over resolved trials only, so a hidden target does not lower it while it may
still reappear in time.

Censored trials (``count_unobserved: false``, the default, with input ``observable``
connected).  A pending outcome whose place was not observable when it was due may have
happened unseen: that trial changes neither count.  The tracker asks through output
``watch`` (the place of the first pending outcome due at the next tick, from its due tick
to ``overdue`` ticks after) and VisualFilter answers in ``observable`` on that tick.  An
outcome fails when its place was observable when due, or when the target came back
elsewhere before it was due (its fate is known).  A new outcome's inherited trials count
this disappearance once for every sibling that did not.  Unconnected: every trial counts,
as above.

Forgetting (``forget``, default 1: none).  Counted over every trial, p of an outcome that
stopped happening (an opening that moved) falls as s / (t + f) with f failures after t
trials: the longer it was learned, the slower, and while it is probable it is still
predicted.  With ``forget`` < 1 each resolved trial of an association first multiplies
its trials and successes by ``forget``, so p is a success rate over about the last
1 / (1 − forget) trials; the counts are then floats (integers, as always, with 1).
"""
from __future__ import annotations

import math

import numpy as np

from ikaros_py import GraphError, Parameter, State
from ikaros_py.batched import min_instances, share_arrays
from ikaros_py.flat import flat_view

from ..rules import paper, rules_parameter
from .attentive_tracker_batch import batch_loaded, plan_batches
from .event_memory import EventMemory
from .tracker_ports import TargetTracker


class AttentiveTracker(TargetTracker):
    """Event-predicting tracker (paper section 2.1): learns where and when hidden targets reappear.

    A disappearance (certainty < disappear_threshold) at the last seen place
    <x, y> and the next appearance (certainty > appear_threshold) at <x', y'>
    after dt ticks teach the association <x, y> -> <x', y', dt, p>. While hidden,
    T ticks after the last sighting, a matching association (anticipate: soonest =
    the probable ones, p >= probable_fraction x the best, in the order they are due,
    each kept `overdue` ticks past its dt; most_probable = the paper's) predicts
    x = x + (T/dt)(x' - x) (T clamped at dt; after dt it holds <x', y'>) with certainty
    ((1 - T/dt) c0 + (T/dt) p) * alpha**min(T, dt - T), then p * alpha**(T - dt)
    after dt; c0 is the certainty at the last visible tick (1 with
    continue_certainty false). With p = c0 = 1 this is the paper's
    c = alpha**min(T, dt - T). Without an association: the last seen place,
    certainty c0 * alpha**T.
    attention: the visible target closest to the current focus; if none is
    visible, the expected reappearance place of the hidden target expected
    soonest (ties: most probable); with no live expectation, `fallback`.
    An expectation is live until dt * time_tolerance ticks have passed.
    Positions in the frame of the inputs (pixels for images), times in ticks.
    Analysis: `self.memory` (EventMemory arrays) and `associations()`.
    """

    matching_radius = Parameter(default=40.0, min=0.0, live=True,
                                doc="two events match when closer than this (same frame as the positions)",
                                unit="px or m")
    rules = rules_parameter()
    time_tolerance = Parameter(default=2.0, min=1.0, allow_nonfinite=True, default_when=paper(math.inf),
                               doc="a reappearance matches an association within [dt/tol, dt*tol] ticks; after "
                                   "dt*tol the trial is over (failed, if it was observed); paper: .inf, no window "
                                   "(the paper matches events by place only)")
    generalize = Parameter(default="all", choices=["all", "per_target"],
                           doc="all: associations shared by every target (paper); per_target: each learns its own")
    max_associations = Parameter(default=64, min=1,
                                 doc="memory capacity; when full the least used association is dropped")
    fallback = Parameter(default="center", choices=["center", "last_seen"],
                         doc="focus with no visible target and no expectation: center, or where it disappeared")
    anticipate = Parameter(default="soonest", choices=["soonest", "most_probable"],
                           default_when=paper("most_probable"),
                           doc="which of several outcomes of a disappearance predicts: soonest = the probable "
                               "ones in the order they are due, the next when one has passed; most_probable = "
                               "the paper's rule (a trap when the first-seen outcome is not the first to happen)")
    probable_fraction = Parameter(default=0.5, min=0.0, max=1.0,
                                  doc="with anticipate: soonest, an outcome is probable when its p is at least "
                                      "this fraction of the best pending p (1: only the most probable ones)")
    overdue = Parameter(default="1 s", min=0, default_when=paper(0),
                        doc="with anticipate: soonest, ticks an outcome stays the prediction after it is due "
                            "before the next one takes over (a target that is a little late is still looked "
                            "for there), and the ticks after it is due in which a look at its place makes its "
                            "trial observed (default 1 s: 10 ticks at 0.1 s a tick, 25 at 0.04); 0: the next "
                            "one at once", unit="ticks")
    forget = Parameter(default=1.0, min=0.0, max=1.0,
                       doc="forgetting of the associations' counts: each resolved trial (success or failure) "
                           "first multiplies the association's trials and successes by this, so p weighs about "
                           "the last 1/(1 - forget) trials and an outcome that stopped happening loses p faster; "
                           "1: no forgetting, p over every trial since learning began (the paper)",
                       unit="per resolved trial")
    continue_certainty = Parameter(default=True, default_when=paper(False),
                                   doc="while hidden, certainty falls from the last visible certainty (no jump "
                                       "up at the first hidden tick); false: the paper's formula, restarting at 1")
    certainty_p = Parameter(default=True, default_when=paper(False),
                            doc="a hidden target's certainty ends at the predicting association's p at the "
                                "expected reappearance (p = 0.5 gives 0.5 there); false: the paper's "
                                "c = alpha**min(T, |dt - T|), 1 at the reappearance, p kept apart (it still "
                                "chooses the association)")
    inherit_trials = Parameter(default=True, default_when=paper(False),
                               doc="a new outcome of a disappearance place starts with as many trials as the "
                                   "most-tried association there (so at a 3:1 fork p -> 0.75 / 0.25 whatever "
                                   "came first); false: the paper, a new association starts at 1 of 1 (p = 1)")
    count_unobserved = Parameter(default=False, default_when=paper(True),
                                 doc="a trial whose expected place was not observable when the outcome was due "
                                     "(input observable: in the visual field and in line of sight) counts as "
                                     "failed, as every unmatched trial does in the paper; false: it is "
                                     "unobserved and changes neither count (with observable unconnected every "
                                     "place counts as observable)")

    memory = State(doc="the learned associations (EventMemory: places, dt, trials, successes, p)")
    _wm = State(doc="(n, 2) working memory: each target's disappearance place")
    _wm_active = State(doc="(n,) a disappearance waits for its reappearance")
    _pending = State(doc="(n, capacity) associations on trial for each hidden target")
    _chosen = State(doc="(n,) the association predicting each hidden target (-1: none)")
    _c0 = State(doc="(n,) certainty at the last visible tick")
    _next_expiry = State(doc="per target: the earliest T at which a pending association expires")
    _observed = State(doc="(n, capacity) a pending association's place was observable when it was due")
    _counted = State(doc="(n, capacity) a failed trial of this disappearance was counted for the association")
    _asked = State(doc="(n,) the association whose place `watch` asked about at the last tick (-1: none)")
    _due = State(doc="per target: (due tick, association) of its pending associations, soonest first")

    def parameters_changed(self, names):
        if "matching_radius" in names:        # the memory keeps its own copy
            self.memory.set_radius(self.matching_radius)

    def init_tracker(self):
        n, cap = self.n, self.max_associations
        if not self.forget > 0.0:
            raise GraphError(f"forget must be above 0 (1: no forgetting), got {self.forget}")
        self.memory = EventMemory(cap, self.matching_radius, self.forget)
        self._wm = np.zeros((n, 2))              # working memory: the disappearance place …
        self._wm_active = np.zeros(n, bool)      # … while a disappearance waits for its reappearance
        self._pending = np.zeros((n, cap), bool)  # associations on trial for each hidden target
        self._chosen = np.full(n, -1, np.int64)  # association predicting each hidden target
        self._per_target = self.generalize == "per_target"
        self._soonest = self.anticipate == "soonest"
        self._c0 = np.ones(n)                    # certainty at the last visible tick
        # the earliest T at which a pending association of each target expires (its
        # dt x time_tolerance; inf with none pending): until then _expire has nothing to do.
        # Pending rows and dt change only at events and expiries, which recompute it.
        self._next_expiry = [math.inf] * n
        # censored trials: only with an `observable` answer to ask (else every place counts as observable)
        self._censor = not self.count_unobserved and self.is_connected("observable")
        if self.is_connected("observable") and self.observable.shape != (n,):
            raise GraphError(f"input 'observable' has shape {self.observable.shape}, expected ({n},): one "
                             f"answer per target (VisualFilter.observable of the places in watch)")
        if math.isnan(self.time_tolerance):
            raise self.parameter_error("time_tolerance", "must be a number >= 1 (or .inf), got NaN")
        self._observed = np.zeros((n, cap), bool)
        self._counted = np.zeros((n, cap), bool)
        self._asked = np.full(n, -1, np.int64)
        self._due = [[] for _ in range(n)]
        self._make_views()

    def _make_views(self) -> None:
        # flat views for the per-tick work (ikaros_py/flat.py); the arrays stay the state
        mem = self.memory
        self._f_dt, self._f_x2, self._f_y2, self._f_p = (flat_view(a) for a in (mem.dt, mem.x2, mem.y2, mem.p))
        self._f_wm, self._f_c0, self._f_chosen = flat_view(self._wm), flat_view(self._c0), flat_view(self._chosen)
        self._f_pending = flat_view(self._pending)
        self._f_observed = flat_view(self._observed)
        self._f_asked = flat_view(self._asked)
        self._f_wm_active, self._f_counted = flat_view(self._wm_active), flat_view(self._counted)
        self._no_pending = flat_view(np.zeros(self.max_associations, bool))   # a row's worth of False
        self.memory.make_views()

    SHARED = ("_wm", "_c0", "_chosen", "_pending", "_observed", "_asked")
    """The per-target arrays a batched path may hold for this tracker (:meth:`share`), with
    the memory's ``MEMORY_SHARED``."""
    MEMORY_SHARED = ("dt", "x2", "y2", "p")

    def share(self, arrays: dict, memory: dict) -> None:
        """Hold the arrays named in ``SHARED`` in ``arrays[name]`` and the memory's
        ``MEMORY_SHARED`` in ``memory[name]`` (same shapes and dtypes; values copied in, the
        flat views follow), as ``Targets.share`` does for the targets: the batched path
        (attentive_tracker_batch.py) keeps many trackers' arrays in one block.  They stay this
        tracker's state."""
        share_arrays(self, self.SHARED, arrays)
        share_arrays(self.memory, self.MEMORY_SHARED, memory)
        self._make_views()

    def _pending_of(self, i) -> list[int]:
        """The associations on trial for target i (ascending)."""
        cap = self.max_associations
        return [k for k, v in enumerate(self._f_pending[i * cap:(i + 1) * cap].tolist()) if v]

    def _update_expiry(self, i) -> None:
        # plain floats, dt x tolerance as EventMemory.expired
        pending, dt, tolerance = self._pending_of(i), self._f_dt, self.time_tolerance
        self._next_expiry[i] = min([dt[k] * tolerance for k in pending], default=math.inf)
        if self._censor:                          # the ticks at which each pending outcome is due
            self._due[i] = sorted([(math.ceil(dt[k]), k) for k in pending])

    def associations(self) -> list[dict]:
        """The learned associations as dicts: x, y, x2, y2, dt, p, trials, successes, count, owner."""
        return self.memory.associations()

    # -- events ----------------------------------------------------------------------
    # Plain Python over flat views and the few entries in question (EventMemory takes and
    # returns index lists): at an event a numpy call costs 30-160 us in a run (cold caches).
    def _on_disappear(self, i):
        last_seen, cap = self.targets.flat.last_seen, self.max_associations
        x, y = last_seen[2 * i], last_seen[2 * i + 1]
        self._f_wm[2 * i], self._f_wm[2 * i + 1] = x, y
        self._f_wm_active[i] = True
        ks = self.memory.near_disappear(x, y, i if self._per_target else -1)
        row = slice(i * cap, (i + 1) * cap)
        pending = self._f_pending
        pending[row] = self._f_observed[row] = self._f_counted[row] = self._no_pending   # a new trial for each
        for k in ks:
            pending[i * cap + k] = True
        self._f_chosen[i] = self._choose(ks, self.targets.flat.T[i])

    def _choose(self, ks, T) -> int:
        """The pending association of ``ks`` (ascending) that predicts, T ticks after the last sighting."""
        if self._soonest:
            return self.memory.soonest(ks, T - self.overdue, self.probable_fraction)
        return self.memory.best(ks)

    def _on_appear(self, i):
        if not self._f_wm_active[i]:
            return                                # first sighting: nothing to associate
        mem, f, cap = self.memory, self.targets.flat, self.max_associations
        base, owner = i * cap, i if self._per_target else -1
        x, y = self._f_wm[2 * i], self._f_wm[2 * i + 1]
        x2, y2 = f.pos[2 * i], f.pos[2 * i + 1]
        dt = float(f.gap[i])
        k = mem.find(x, y, x2, y2, dt, self.time_tolerance, owner)
        others = [j for j in self._pending_of(i) if j != k]
        if self._censor:
            # an outcome failed if its place was looked at when it was due (the target would have
            # been seen there), or if it was not due yet when the target came back elsewhere (its
            # fate is known: the next appearance was another one); one due while its place was out
            # of sight may have happened unseen: that trial is unobserved.  (Leaving the second
            # kind unobserved too, p conditional on "not back before", measured worse: scout 3's
            # worst seed 1.79x the median against 1.09x, issue 22's note.)
            observed, mdt, counted = self._f_observed, self._f_dt, self._f_counted
            failed = [j for j in others if observed[base + j] or mdt[j] > dt]
            mem.fail(failed)
            for j in failed:
                counted[base + j] = True
        else:
            mem.fail(others)                      # the other pending outcomes did not happen
        self._f_pending[base:base + cap] = self._no_pending
        self._f_wm_active[i] = False
        self._f_chosen[i] = -1
        if k >= 0:
            mem.learn(k, x, y, x2, y2, dt)
            return
        # A new outcome. Its trials = the disappearances already seen at this place
        # (the most-tried association there, this one included): none of them led
        # here, or it would have matched. So p = 1/trials, not 1, at a fork.
        siblings = mem.near_disappear(x, y, owner)
        if not self.inherit_trials:
            most = 1
        elif self._censor:                        # this disappearance, where a sibling did not count it
            counted = self._f_counted
            most = mem.most_trials(siblings, [0 if counted[base + j] else 1 for j in siblings])
        else:
            most = mem.most_trials(siblings)
        protect = {r % cap for r, v in enumerate(self._f_pending.tolist()) if v}   # in use by other hidden targets
        protect.update(j for j in self._f_chosen.tolist() if j >= 0)
        k, evicted = mem.add(x, y, x2, y2, dt, i, most, protect)
        if evicted:                               # a reused slot must not carry another target's state
            self._pending[:, k] = False
            self._observed[:, k] = False
            self._counted[:, k] = False
            self._chosen[self._chosen == k] = -1

    def _expire(self, i, T):
        """Fail the pending associations of hidden target i whose time window is over."""
        ks = self._pending_of(i)
        if not ks:
            self._next_expiry[i] = math.inf
            return
        ex = self.memory.expired(T, self.time_tolerance, ks)
        if ex:
            cap, pending = self.max_associations, self._f_pending
            if self._censor:                      # unobserved: no count
                observed, counted = self._f_observed, self._f_counted
                failed = [j for j in ex if observed[i * cap + j]]
                self.memory.fail(failed)
                for j in failed:
                    counted[i * cap + j] = True
            else:
                self.memory.fail(ex)
            for j in ex:                          # those are over
                pending[i * cap + j] = False
            still = [j for j in ks if j not in ex]
            k = self._f_chosen[i]
            if (k < 0 or k not in still) and still:   # another outcome may still happen: predict it
                self._f_chosen[i] = self._choose(still, T)
            self._update_expiry(i)

    # -- the tick ----------------------------------------------------------------------
    def track(self, targets):
        if self._censor:
            self._take_answers()
        f = targets.flat
        disappeared, appeared = f.disappeared, f.appeared
        events = False
        for i in range(self.n):
            if disappeared[i]:
                self._on_disappear(i)
                events = True
            elif appeared[i]:
                self._on_appear(i)
                events = True
        if events:                                # pending rows or dt may have changed, for any target
            for i in range(self.n):
                self._update_expiry(i)
        alpha, soonest, cap, overdue = self.alpha, self._soonest, self.max_associations, self.overdue
        continue_certainty, end_at_p = self.continue_certainty, self.certainty_p
        mdt, mx2, my2, mp = self._f_dt, self._f_x2, self._f_y2, self._f_p
        pred, cert, exp, tta = self.flat.prediction, self.flat.certainty, self.flat.expected_appearance, self.flat.time_to_appearance
        vis, ever_seen, T_of, pos, cert_in = f.vis, f.ever_seen, f.T, f.pos, f.cert
        cx, cy = targets.center
        wm, c0_of, chosen, pending, next_expiry = (self._f_wm, self._f_c0, self._f_chosen, self._f_pending,
                                                   self._next_expiry)
        for i in range(self.n):
            ix, iy = 2 * i, 2 * i + 1
            if vis[i]:
                pred[ix] = exp[ix] = pos[ix]
                pred[iy] = exp[iy] = pos[iy]
                cert[i] = c0_of[i] = cert_in[i]
                tta[i] = -1.0
                continue
            if not ever_seen[i]:
                pred[ix] = exp[ix] = cx
                pred[iy] = exp[iy] = cy
                cert[i] = 0.0
                tta[i] = -1.0
                continue
            T = T_of[i]
            if next_expiry[i] < T:
                self._expire(i, T)
            k = chosen[i]
            if soonest and k >= 0 and T - 1 <= mdt[k] + overdue < T:   # overdue: the next one due
                k = chosen[i] = self._choose(self._pending_of(i), T)
            x, y = wm[ix], wm[iy]
            c0 = c0_of[i] if continue_certainty else 1.0
            if k < 0:                             # no expectation: hold the disappearance place
                pred[ix] = exp[ix] = x
                pred[iy] = exp[iy] = y
                cert[i] = c0 * alpha ** T
                tta[i] = -1.0
                continue
            dt, x2, y2 = mdt[k], mx2[k], my2[k]
            # min and max below as conditional expressions in the builtins' order (the same values,
            # NaNs and ties included; a builtin call costs ~100 ns more)
            u = (dt if dt < T else T) / dt        # min(T, dt) / dt
            pred[ix] = x + u * (x2 - x)
            pred[iy] = y + u * (y2 - y)
            exp[ix], exp[iy] = x2, y2
            # paper: certainty dips between the two events, back up at the expected reappearance;
            # it starts from the last visible certainty and ends at p (no jump at either end)
            p = mp[k] if end_at_p else 1.0       # the certainty at the expected reappearance
            if T <= dt:
                left = dt - T
                cert[i] = (c0 + u * (p - c0)) * alpha ** (left if left < T else T)   # alpha**min(T, dt - T)
            else:
                cert[i] = p * alpha ** (T - dt)
            if pending[i * cap + k]:
                left = dt - T
                tta[i] = 0.0 if 0.0 > left else left     # max(dt - T, 0.0)
            else:
                tta[i] = -1.0
        if self._censor:
            self._ask(targets)

    # -- censored trials: was an outcome's place observable when it was due? -----------------
    def _take_answers(self):
        """Record the answers to last tick's questions (``observable`` for ``watch``)."""
        answers, asked, observed, cap = self.flat.observable, self._f_asked, self._f_observed, self.max_associations
        for i in range(self.n):
            k = asked[i]
            if k >= 0 and answers[i] > 0.5:
                observed[i * cap + k] = True

    def _ask(self, targets):
        """``watch``: per hidden target, the place of the first pending outcome that is due at the
        next tick (from its due tick to ``overdue`` ticks after) and not observed yet; else NaN."""
        watch, asked, observed, cap, overdue = self.flat.watch, self._f_asked, self._f_observed, \
            self.max_associations, self.overdue
        vis, T_of, mx2, my2 = targets.flat.vis, targets.flat.T, self._f_x2, self._f_y2
        for i in range(self.n):
            k = -1
            dues = self._due[i]
            if dues and not vis[i]:
                t = T_of[i] + 1
                for due, j in dues:
                    if due > t:
                        break
                    if t <= due + overdue and not observed[i * cap + j]:
                        k = j
                        break
            if k >= 0:
                watch[2 * i], watch[2 * i + 1] = mx2[k], my2[k]
            elif asked[i] >= 0:                   # a question answered or over: none now
                watch[2 * i] = watch[2 * i + 1] = math.nan
            asked[i] = k

    def attend_hidden(self, targets):
        vis, tta, chosen, mp = targets.flat.vis, self.flat.time_to_appearance, self._f_chosen, self._f_p
        best, best_t, best_p = -1, math.inf, -1.0
        for i in range(self.n):
            t = tta[i]
            if vis[i] or t < 0:
                continue
            p = mp[chosen[i]]
            if t < best_t or (t == best_t and p > best_p):
                best, best_t, best_p = i, t, p
        att = self.flat.attention
        if best >= 0:
            att[0], att[1] = self.flat.expected_appearance[2 * best], self.flat.expected_appearance[2 * best + 1]
        elif self.fallback == "last_seen" and (k := self.most_recently_hidden()) >= 0:
            att[0], att[1] = self._f_wm[2 * k], self._f_wm[2 * k + 1]
        else:
            att[0], att[1] = targets.center

    # -- the batched fast path (Module.batch_tick; the batch class is in attentive_tracker_batch.py) ----
    # From this many instances the compiled batch pays for itself in a run of a few thousand ticks.
    # Per tick it wins from 4 (bench/bench_batches.py, the trackers of swarm.yaml: 2 scouts
    # 45 against 39-45 us a tick; 4 scouts 81-84 against 50-51; 16 scouts 344-425 against 142-160;
    # 40 scouts 906-1348 against 319-450), but importing Numba and loading the compiled
    # code costs about 0.9 s once a process (bench_startup.py: 0.23 -> 1.1 s for multi_agent's 4):
    # 16 trackers save that in about 4,500 ticks (a run of swarm.yaml is 4,700), 40 in 1,500.
    batch_min_instances = 16

    @classmethod
    def batch_tick(cls, instances):
        """Trackers with the same shapes and steady-state settings tick as one
        AttentiveTrackerBatch when at least ``batch_min_instances`` of them do."""
        return plan_batches(instances, min_instances(cls))

    batch_break_even = 4           # per tick, once Numba's code is loaded (the measurements above)

    @classmethod
    def batch_ready(cls) -> bool:
        """Whether the compiled batch is loaded in this process (Module.batch_ready)."""
        return batch_loaded()

    # what `ikaros-py check` compares the batched path with tick on: two targets at three places
    # (associations form and match within a few ticks), seen or not at random, now and then an
    # unusable detection; two groups of settings (two batches), the rest varied per instance
    _CHECK_PLACES = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])

    @classmethod
    def check_params(cls, rng, index):
        """Instance ``index``: the first half with the defaults' steady-state settings, the
        other half with the paper's; alpha, thresholds, fallback and learning vary."""
        params = {"matching_radius": 0.5, "center": [0.5, 0.5], "max_associations": 4,
                  "alpha": float(rng.choice([0.9, 0.97, 1.0])),
                  "disappear_threshold": float(rng.choice([0.2, 0.4])), "appear_threshold": 0.5,
                  "fallback": str(rng.choice(["center", "last_seen"])),
                  "generalize": str(rng.choice(["all", "per_target"])),
                  "time_tolerance": float(rng.choice([1.5, 2.0, 4.0])), "overdue": 2}
        if index % 2:
            params.update(anticipate="most_probable", continue_certainty=False, certainty_p=False,
                          overdue=0, forget=0.9)
        return params

    @classmethod
    def check_inputs(cls, rng, index):
        """One tick of instance ``index``'s own inputs: per target a place (of three, a little
        noise) and a certainty, high most of the time for even instances, low for odd ones;
        rarely NaN or out of [0, 1]; ``observable`` at random."""
        if index is None:
            return {}
        seen = 0.8 if index % 4 < 2 else 0.35
        positions = cls._CHECK_PLACES[rng.integers(0, 3, 2)] + rng.normal(0.0, 0.02, (2, 2))
        certainties = np.where(rng.random(2) < seen, 0.9, 0.05)
        odd = rng.random(2)
        certainties[odd < 0.05] = np.nan
        certainties[(odd >= 0.05) & (odd < 0.1)] = 1.5
        positions[rng.random(2) < 0.03, 0] = np.nan
        return {"positions": positions, "certainties": certainties,
                "observable": (rng.random(2) < 0.5).astype(np.float64)}
