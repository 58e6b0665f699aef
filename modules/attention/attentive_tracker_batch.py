"""AttentiveTrackerBatch: AttentiveTracker's fast path for many scouts, a class beside the plain one.

``AttentiveTracker.batch_tick`` (declared in the class body; the contract is
``Module.batch_tick``, ikaros_py/module.py, and the executor ikaros_py/batched.py) hands its
instances to :func:`plan_batches` here.  A batch holds the per-target arrays of all its
trackers in one block ((K trackers x n targets,) rows: each tracker's ``Targets`` and its
own arrays are views of its rows, ``Targets.share`` / ``AttentiveTracker.share``), so one
call of a compiled function, :func:`steady_state`, does every tracker's steady state:

- ``read_inputs`` (clipping, hysteresis, events, hidden ticks) for every target;
- then a tracker is *special* this tick when it has an event (a disappearance or an
  appearance), a pending outcome whose window is over, or an outcome that just became
  overdue: those change the memory, where the plain code's order matters.  A special
  tracker runs the rest of its plain tick (``TargetTracker.respond``) on its own;
- for the others, the rest of ``AttentiveTracker.track`` (last tick's answers, prediction,
  certainty, expected appearance, time to appearance, ``_ask``) and ``attend`` (with
  ``attend_hidden``), statement for statement the plain code, on the block's rows.

The function is compiled by Numba (the optional extra ``fast``: ``pip install
'ikaros-py[fast]'``; ``dev`` includes it) on first use and cached on disk; without Numba
there is no batch (``batch_tick`` returns None) and the trackers tick one by one, with the
same results.  Numba compiles the same IEEE arithmetic as Python (no fast-math, so no fused
or reordered operations; powers with float exponents are libm's ``pow``, as Python's
``**``), so the outputs are the plain tick's bit for bit; ``ikaros-py check`` compares the
two paths on generated inputs (``AttentiveTracker.check_params``/``check_inputs``) and the
tests compare whole runs of multi_agent.yaml and swarm.yaml.  Positions in the frame of the
inputs; times in ticks.
"""
from __future__ import annotations

import math
from itertools import chain

import numpy as np

from ikaros_py.batched import batch_groups
from ikaros_py.executor import byte_copies

__all__ = ["batch_loaded", "AttentiveTrackerBatch", "plan_batches", "steady_state", "compiled_steady_state"]

# the outputs the batch computes for a tracker that is not special (watch is _ask's, attention attend's)
_OUTPUTS = ("prediction", "certainty", "expected_appearance", "time_to_appearance", "visible")


def _key(m):
    """Trackers with the same key can share a batch: the same shapes, and the same settings
    of everything the steady state reads (alpha, which is live, is read every tick)."""
    ports = tuple(m._src_ports)
    ok = all(getattr(m, p).dtype == np.float64 for p in ports) and \
        (not m._censor or m.observable.dtype == np.float64)
    return (m.n, m.max_associations, m._soonest, int(m.overdue), bool(m.continue_certainty),
            bool(m.certainty_p), m._censor, ports) if ok else None


_COMPILED = []


def batch_loaded() -> bool:
    """Whether the compiled function is loaded in this process (compiled for, or loaded from the
    cache for, at least one signature): then batching costs nothing more to start."""
    return bool(_COMPILED) and _COMPILED[0] is not None and bool(getattr(_COMPILED[0], "signatures", ()))


def compiled_steady_state():
    """:func:`steady_state` compiled by Numba (once a process; Numba's cache keeps it on disk),
    or None when Numba is not installed."""
    if not _COMPILED:
        try:
            import numba
        except ImportError:
            _COMPILED.append(None)
        else:
            # error_model numpy: a float division by zero gives inf or NaN, as numpy's, instead of
            # a check on every division (the plain code divides by dt >= 1 only)
            _COMPILED.append(numba.njit(cache=True, error_model="numpy")(steady_state))
    return _COMPILED[0]


def plan_batches(instances, min_instances: int):
    """AttentiveTracker.batch_tick: trackers with equal :func:`_key` form one batch if they
    are at least ``min_instances``; the others tick on their own.  One function for all;
    None without Numba (module docstring)."""
    kernel = compiled_steady_state()
    if kernel is None:
        return None
    return batch_groups(instances, _key, lambda group: AttentiveTrackerBatch(group, kernel).tick, min_instances)


class AttentiveTrackerBatch:
    """The block of K trackers x n targets = S rows (see the module docstring)."""

    def __init__(self, instances, kernel=None):
        self.kernel = kernel if kernel is not None else steady_state
        self.instances = instances
        first = instances[0]
        K, n, cap = len(instances), first.n, first.max_associations
        S = self.S = K * n
        self.n = n
        self.soonest, self.overdue = first._soonest, int(first.overdue)
        self.continue_certainty, self.end_at_p = bool(first.continue_certainty), bool(first.certainty_p)
        self.censor = first._censor
        # the block: every tracker's arrays become views of its rows
        self.t = {name: np.stack([getattr(m.targets, name) for m in instances]) for name in first.targets.ARRAYS}
        self.a = {name: np.stack([getattr(m, name) for m in instances]) for name in first.SHARED}
        self.mem = {name: np.stack([getattr(m.memory, name) for m in instances]) for name in first.MEMORY_SHARED}
        for k, m in enumerate(instances):
            m.targets.share({name: block[k] for name, block in self.t.items()})
            m.share({name: block[k] for name, block in self.a.items()},
                     {name: block[k] for name, block in self.mem.items()})
        t, a = self.t, self.a
        self.pos, self.cert, self.last_seen = t["pos"].reshape(S, 2), t["cert"].reshape(S), t["last_seen"].reshape(S, 2)
        self.vis, self.was_vis, self.hidden = t["vis"].reshape(S), t["was_vis"].reshape(S), t["hidden"].reshape(S)
        self.appeared, self.disappeared = t["appeared"].reshape(S), t["disappeared"].reshape(S)
        self.ever_seen, self.T, self.gap = t["ever_seen"].reshape(S), t["T"].reshape(S), t["gap"].reshape(S)
        self.wm, self.c0, self.chosen = a["_wm"].reshape(S, 2), a["_c0"].reshape(S), a["_chosen"].reshape(S)
        self.pending, self.observed = a["_pending"].reshape(S, cap), a["_observed"].reshape(S, cap)
        self.asked = a["_asked"].reshape(S)
        rep = lambda values: np.repeat(np.asarray(values, dtype=np.float64), n)   # noqa: E731
        self.off = rep([m.disappear_threshold for m in instances])
        self.on = rep([m.appear_threshold for m in instances])
        self.center = np.repeat(np.array([m.targets.center for m in instances]), n, axis=0)   # (S, 2)
        # this tick's inputs, gathered; the outputs computed, copied to the ports
        self.in_pos, self.in_cert, self.in_obs = np.zeros((S, 2)), np.zeros(S), np.zeros(S)
        self.focus = np.zeros((K, 2))                              # each tracker's attention (last tick's)
        pairs = []
        for k, m in enumerate(instances):
            src_pos, src_cert = (getattr(m, p) for p in m._src_ports)
            rows = slice(k * n, (k + 1) * n)          # (our rows are contiguous: reshaped, still views)
            pairs += [(self.in_pos[rows].reshape(src_pos.shape), src_pos),
                      (self.in_cert[rows].reshape(src_cert.shape), src_cert), (self.focus[k], m.attention)]
            if self.censor:
                pairs.append((self.in_obs[rows], m.observable))
        self.out = {"prediction": np.zeros((K, n, 2)), "certainty": np.zeros((K, n)),
                    "expected_appearance": np.zeros((K, n, 2)), "time_to_appearance": np.zeros((K, n)),
                    "visible": np.zeros((K, n))}
        # every tracker's outputs written by the plain track of a special one too; watch and attention
        # only for the others (the plain _ask and attend keep or read their last values)
        self.out_views, self.out_arrays = byte_copies([(getattr(m, name), self.out[name][k])
                                                       for k, m in enumerate(instances) for name in _OUTPUTS])
        self.watch = np.zeros((S, 2))
        self.own_copies = []
        for k, m in enumerate(instances):
            own = [(m.attention, self.focus[k])] + ([(m.watch, self.watch[k * n:(k + 1) * n])] if self.censor else [])
            if self.censor:
                pairs.append((self.watch[k * n:(k + 1) * n], m.watch))
            views, arrays = byte_copies(own)
            if arrays:
                raise ValueError("AttentiveTrackerBatch: attention and watch must be float64 C-contiguous outputs")
            self.own_copies.append(views)
        self.in_views, self.in_arrays = byte_copies(pairs)
        self.last_seen_fallback = np.array([m.fallback == "last_seen" for m in instances])
        self._due_lists = None
        self._no_due, self._no_which = np.full((S, 1), np.inf), np.zeros((S, 1), np.int64)
        out = self.out
        self.pred, self.expected = out["prediction"].reshape(S, 2), out["expected_appearance"].reshape(S, 2)
        self.certainty, self.tta = out["certainty"].reshape(S), out["time_to_appearance"].reshape(S)
        self.visible = out["visible"].reshape(S)
        self.special, self.events = np.zeros(K, bool), np.zeros(K, bool)
        self.expiry, self.alpha = np.zeros(S), np.zeros(K)      # per tick, from the trackers' attributes

    def tick(self):
        for dst, src in self.in_views:
            dst[:] = src
        for dst, src in self.in_arrays:
            np.copyto(dst, src)
        instances, n = self.instances, self.n
        expiry, alpha = self.expiry, self.alpha
        expiry[:] = list(chain.from_iterable(m._next_expiry for m in instances))
        alpha[:] = [m.alpha for m in instances]                         # live
        due, which = self._dues() if self.censor else (self._no_due, self._no_which)
        special, events = self.special, self.events
        self.kernel(n, self.soonest, self.overdue, self.continue_certainty, self.end_at_p, self.censor,
                    self.in_pos, self.in_cert, self.in_obs, self.focus, self.watch,
                    self.pos, self.cert, self.vis, self.was_vis, self.hidden, self.appeared, self.disappeared,
                    self.ever_seen, self.last_seen, self.T, self.gap,
                    self.wm, self.c0, self.chosen, self.pending, self.observed, self.asked,
                    self.mem["dt"], self.mem["x2"], self.mem["y2"], self.mem["p"],
                    self.off, self.on, alpha, self.center, self.last_seen_fallback, expiry, due, which,
                    self.pred, self.certainty, self.expected, self.tta, self.visible, special, events)
        for dst, src in self.out_views:        # the special ones' plain ticks overwrite theirs
            dst[:] = src
        for dst, src in self.out_arrays:
            np.copyto(dst, src)
        if events.any():
            for k in np.flatnonzero(events).tolist():
                rows = slice(k * n, (k + 1) * n)
                instances[k].appearances += int(self.appeared[rows].sum())
                instances[k].disappearances += int(self.disappeared[rows].sum())
        for k, (is_special, copies) in enumerate(zip(special.tolist(), self.own_copies)):
            if is_special:
                instances[k].respond()
            else:
                for dst, src in copies:
                    dst[:] = src

    def _dues(self):
        """Every row's pending outcomes (due tick, association), soonest first, as (S, D) arrays
        (due inf after a row's last).  A tracker replaces a row's list when it changes (its
        ``_update_expiry`` makes a new one, a state file loads new ones: none is changed in
        place), so only the rows whose list is a new object are rewritten."""
        lists = [d for m in self.instances for d in m._due]
        old = self._due_lists
        if old is None or max(map(len, lists)) > self._due.shape[1]:
            width = max(1, 2 * max(map(len, lists)))
            self._due, self._which = np.full((self.S, width), np.inf), np.zeros((self.S, width), np.int64)
            old = [None] * self.S
        due, which = self._due, self._which
        for s, row in enumerate(lists):
            if row is not old[s]:
                due[s] = np.inf
                for c, (tick, k) in enumerate(row):
                    due[s, c], which[s, c] = tick, k
        self._due_lists = lists
        return due, which

def steady_state(n, soonest, overdue, continue_certainty, end_at_p, censor,
                 in_pos, in_cert, in_obs, focus, watch,
                 pos, cert, vis, was_vis, hidden, appeared, disappeared, ever_seen, last_seen, T, gap,
                 wm, c0, chosen, pending, observed, asked, mdt, mx2, my2, mp,
                 off, on, alpha, center, last_seen_fallback, expiry, due, which,
                 pred, cert_out, expected, tta, visible, special, events):
    """One tick of K trackers' steady state on the block's rows (row s = tracker s // n's
    target s % n), as the module docstring says; compiled by Numba, runs as Python too.

    In: this tick's inputs ``in_pos`` (S, 2), ``in_cert`` (S,), ``in_obs`` (S,) (observable)
    and each tracker's current ``focus`` (K, 2) and ``watch`` (S, 2) (its ports' values);
    per row ``off``/``on`` (thresholds), ``center`` (S, 2), ``expiry`` (S,) (the lists
    ``_next_expiry``), ``due``/``which`` (S, D) (``_due``, due inf after the last); per
    tracker ``alpha`` and ``last_seen_fallback``.  The Targets, tracker and memory arrays
    (mdt .. mp (K, capacity)) are the block's, changed in place as the plain tick changes
    them.  Out: ``special`` and ``events`` (K,) per tracker; for the trackers that are not
    special the outputs ``pred``, ``cert_out``, ``expected``, ``tta``, ``visible`` (rows) and
    their ``focus`` and ``watch``.  Positions in the frame of the inputs; times in ticks."""
    K = special.shape[0]
    inf = math.inf
    for s in range(K * n):                               # TargetTracker.read_inputs
        x, y, c = in_pos[s, 0], in_pos[s, 1], in_cert[s]
        pos[s, 0], pos[s, 1] = x, y
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(c)):
            c = 0.0
        elif c < 0.0:
            c = 0.0
        elif c > 1.0:
            c = 1.0
        cert[s] = c
        was = vis[s]
        was_vis[s] = was
        v = c >= off[s] if was else c > on[s]
        vis[s] = v
        hidden[s] = not v
        appeared[s] = v and not was
        disappeared[s] = was and not v
        t = T[s] + 1
        if v and not was:
            gap[s] = t
        if v:
            t = 0
            last_seen[s, 0], last_seen[s, 1] = x, y
            ever_seen[s] = True
        T[s] = t
    for k in range(K):                                   # which trackers run their plain tick
        special[k] = events[k] = False
        for s in range(k * n, (k + 1) * n):
            if appeared[s] or disappeared[s]:
                special[k] = events[k] = True
            elif not vis[s] and ever_seen[s]:
                if expiry[s] < T[s]:
                    special[k] = True
                j = chosen[s]
                if soonest and j >= 0 and T[s] - 1 <= mdt[k, j] + overdue < T[s]:
                    special[k] = True
    for k in range(K):                                   # AttentiveTracker.track, then attend
        if special[k]:
            continue
        a = alpha[k]
        for s in range(k * n, (k + 1) * n):
            if censor:                                   # _take_answers
                j = asked[s]
                if j >= 0 and in_obs[s] > 0.5:
                    observed[s, j] = True
            if vis[s]:
                pred[s, 0] = expected[s, 0] = pos[s, 0]
                pred[s, 1] = expected[s, 1] = pos[s, 1]
                cert_out[s] = c0[s] = cert[s]
                tta[s] = -1.0
            elif not ever_seen[s]:
                pred[s, 0] = expected[s, 0] = center[s, 0]
                pred[s, 1] = expected[s, 1] = center[s, 1]
                cert_out[s] = 0.0
                tta[s] = -1.0
            else:
                Tf = float(T[s])                         # a float exponent: libm's pow, as Python's **
                j = chosen[s]
                x, y = wm[s, 0], wm[s, 1]
                start = c0[s] if continue_certainty else 1.0
                if j < 0:
                    pred[s, 0] = expected[s, 0] = x
                    pred[s, 1] = expected[s, 1] = y
                    cert_out[s] = start * a ** Tf
                    tta[s] = -1.0
                else:
                    dt, x2, y2 = mdt[k, j], mx2[k, j], my2[k, j]
                    u = min(Tf, dt) / dt
                    pred[s, 0] = x + u * (x2 - x)
                    pred[s, 1] = y + u * (y2 - y)
                    expected[s, 0], expected[s, 1] = x2, y2
                    p = mp[k, j] if end_at_p else 1.0
                    if Tf <= dt:
                        cert_out[s] = (start + u * (p - start)) * a ** min(Tf, dt - Tf)
                    else:
                        cert_out[s] = p * a ** (Tf - dt)
                    tta[s] = max(dt - Tf, 0.0) if pending[s, j] else -1.0
            visible[s] = 1.0 if vis[s] else 0.0
        if censor:                                       # _ask
            for s in range(k * n, (k + 1) * n):
                j = -1
                if not vis[s]:
                    t = T[s] + 1
                    for c in range(due.shape[1]):
                        if due[s, c] > t:
                            break
                        if t <= due[s, c] + overdue and not observed[s, which[s, c]]:
                            j = which[s, c]
                            break
                if j >= 0:
                    watch[s, 0], watch[s, 1] = mx2[k, j], my2[k, j]
                elif asked[s] >= 0:
                    watch[s, 0] = watch[s, 1] = math.nan
                asked[s] = j
        ax, ay = focus[k, 0], focus[k, 1]                # attend
        best, best_d, any_visible = 0, inf, False
        for i in range(n):
            s = k * n + i
            if not vis[s]:
                continue
            any_visible = True
            dx, dy = pos[s, 0] - ax, pos[s, 1] - ay
            d = dx * dx + dy * dy
            if d != d:
                best = i
                break
            if d < best_d:
                best, best_d = i, d
        if any_visible:
            focus[k, 0], focus[k, 1] = pos[k * n + best, 0], pos[k * n + best, 1]
            continue
        best, best_t, best_p = -1, inf, -1.0             # attend_hidden
        for i in range(n):
            s = k * n + i
            t = tta[s]
            if vis[s] or t < 0:
                continue
            p = mp[k, chosen[s]]
            if t < best_t or (t == best_t and p > best_p):
                best, best_t, best_p = i, t, p
        if best >= 0:
            focus[k, 0], focus[k, 1] = expected[k * n + best, 0], expected[k * n + best, 1]
            continue
        last, last_t = -1, inf                           # most_recently_hidden
        for i in range(n):
            s = k * n + i
            if ever_seen[s] and T[s] < last_t:
                last, last_t = i, T[s]
        if last_seen_fallback[k] and last >= 0:
            focus[k, 0], focus[k, 1] = wm[k * n + last, 0], wm[k * n + last, 1]
        else:
            focus[k, 0], focus[k, 1] = center[k * n, 0], center[k * n, 1]
