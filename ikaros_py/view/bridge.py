"""The bridge between a running graph (its thread) and the page's server (another thread).

The tick loop never waits for the page.  The runtime calls :meth:`LiveBridge.next_batch`
between batches of ticks (``Runtime.run(controller=bridge)``); there, in the loop's own
thread, the bridge

* copies the outputs some client looked at in the last few seconds into a fresh
  snapshot, at most ``SNAPSHOT_HZ`` times a second (a pause or a step snapshots at
  once), and nothing else: encoding images and JSON happens in the server's threads;
* applies parameter edits that a request queued (checked, all or nothing, between ticks);
* sizes the next batch so that the loop looks back ~``BATCH_SECONDS`` later, waits while
  paused, runs single ticks for ``step``, and paces real time when asked.

The server side (:meth:`control`, :meth:`outputs`, :meth:`set_params`) only reads the
latest snapshot or queues a request and waits for the loop to acknowledge it.  Reads
never wait on a tick: ``state_dict`` and ``outputs(wait=False)`` answer from the copies
at once (an output not copied yet raises :class:`NotCopiedYet`, and is copied at the
next snapshot).  A parameter edit is applied only when the loop goes on to run a tick
with it: one not taken in time is withdrawn (and refused), one pending when the run
stops is refused, so an edit answered 200 is always logged at a tick that runs.
latest snapshot or queues a request and waits for the loop to acknowledge it.

History (``GET /api/history``): every snapshot's small outputs (at most
``HISTORY_ELEMENTS`` elements each: not images) are kept, by reference (the snapshot's
copies: nothing more is copied), for the last ``HISTORY_SECONDS`` of simulated time and
at most ``HISTORY_SNAPSHOTS`` snapshots, with at most ``HISTORY_BYTES`` in all (the
largest outputs are left out of a snapshot's history first).  So a page opened mid-run
draws what a page polling from the start would have drawn.  The outputs the graph's
``views:`` show are copied from the first tick; an output a client opens, from then on.
"""
from __future__ import annotations

import collections
import threading
import time

import numpy as np

from ..errors import GraphError
from ..pacing import Pacer, check_pacing

SNAPSHOT_HZ = 10.0
BATCH_SECONDS = 0.02       # a control or a snapshot is never more than this late
WATCH_SECONDS = 3.0        # an output nobody asked for in this long is no longer copied
REQUEST_TIMEOUT = 5.0
HISTORY_SECONDS = 60.0     # simulated time kept for the plots of a page opened mid-run
HISTORY_SNAPSHOTS = 600    # 60 s at SNAPSHOT_HZ in real time
HISTORY_ELEMENTS = 4096    # an output larger than this (an image) has no history
HISTORY_BYTES = 64 * 2**20  # in all: 600 snapshots of at most ~110 KB each
HISTORY_POINTS = 400       # rows per answer at most (evenly strided), as a replay's


class NotCopiedYet(Exception):
    """An existing output that the loop has not copied yet (args: its name): ask again."""


class Snapshot:
    """Copies of some outputs after tick ``tick - 1`` (``tick`` ticks completed)."""

    __slots__ = ("tick", "values", "taken")

    def __init__(self, tick: int, values: dict, taken: float):
        self.tick, self.values, self.taken = tick, values, taken


class LiveBridge:
    """Steers a :class:`~ikaros_py.runtime.Runtime` from the page; see the module docstring."""

    def __init__(self, runtime, paused: bool = False, realtime: bool = True, speed: float | None = None,
                 watch=()):
        self.rt = runtime
        # checked here, before the run creates a recording: a speed the loop cannot pace is bad input
        self.speed = check_pacing(runtime.clock.dt, 1.0 if speed is None else speed, "--speed") \
            if realtime or speed is not None else 1.0
        self._cond = threading.Condition()
        self.state = "paused" if paused else "running"
        self.realtime = bool(realtime)
        self.stop_reason = None
        self.finished = False           # the loop has returned (ticks done, stopped or failed)
        self.end_reason = None
        self._steps = 0
        self._stop = False
        self._edits: list = []          # [changes, result, error, done] queued by requests
        self._saves: list = []          # [None, file name, error, done]: save_state requests
        self._watch = {n: float("inf") for n in watch}   # always copied (e.g. the graph's views)
        self._new_names = False
        self.snapshot = Snapshot(runtime.clock.tick, {}, 0.0)
        self._rate_mark = (time.perf_counter(), runtime.clock.tick)
        self.ticks_per_s = 0.0
        self._pace = None               # (Pacer, tick it started at) while running in real time
        self._graph_json = None
        self._history: collections.deque = collections.deque(maxlen=HISTORY_SNAPSHOTS)  # (time s, {name: array})
        for name in self._view_outputs():
            self._watch.setdefault(name, float("inf"))

    # -- the loop's side ---------------------------------------------------------------
    def next_batch(self, rt, n: int) -> int:
        """How many ticks to run next (0 = stop).  Called by the runtime between batches."""
        now = time.perf_counter()
        self._measure(rt, now)
        with self._cond:
            if not self._stop:
                self._apply_edits(rt)
            if self._due_snapshot(rt, now):
                self._take_snapshot(rt, now)
            while not self._stop and self.state == "paused" and not self._steps:
                self._pace = None
                self._cond.wait(0.05)
                if not self._stop:
                    self._apply_edits(rt)
                if self._new_names or self.snapshot.tick != rt.clock.tick:
                    self._take_snapshot(rt, time.perf_counter())
            if self._stop:
                self._refuse_edits("the run is stopping; the edit was not applied")
                self._unlog_unrun_edits(rt)
                return 0
            if self.state == "paused":           # a step: exactly one tick, then pause again
                self._steps -= 1
                self._cond.notify_all()
                return 1
            realtime = self.realtime
        if realtime:
            return self._pace_one(rt)
        return max(1, min(n, int(self.ticks_per_s * BATCH_SECONDS) or 1))

    def _pace_one(self, rt) -> int:
        """One tick per batch on the wall clock (the kernel's Pacer); a fresh schedule after
        every pause or switch, so resuming does not race to catch up."""
        if self._pace is None:
            pacer = Pacer(rt.clock.dt, self.speed, rt.clock.tick)
            pacer.start()
            self._pace = (pacer, rt.clock.tick)
        else:
            pacer, tick0 = self._pace
            pacer.after_tick(rt.clock.tick - tick0)
        return 1

    def _measure(self, rt, now):
        t0, k0 = self._rate_mark
        if now - t0 >= 0.5:
            self.ticks_per_s = (rt.clock.tick - k0) / (now - t0)
            self._rate_mark = (now, rt.clock.tick)

    def _due_snapshot(self, rt, now) -> bool:
        if self._new_names:
            return True
        return rt.clock.tick != self.snapshot.tick and now - self.snapshot.taken >= 1.0 / SNAPSHOT_HZ

    def _take_snapshot(self, rt, now):
        outputs = rt.built.outputs
        self._watch = {n: t for n, t in self._watch.items() if now - t < WATCH_SECONDS}
        values = {n: outputs[n].copy() for n in self._watch}
        self.snapshot = Snapshot(rt.clock.tick, values, now)
        self._new_names = False
        self._keep_history(rt, values)
        self._cond.notify_all()

    def _keep_history(self, rt, values):
        """Append this snapshot's small outputs to the history (references, no copy)."""
        t = (rt.clock.tick - 1) * rt.clock.dt
        small = sorted((v.nbytes, n) for n, v in values.items() if v.size <= HISTORY_ELEMENTS)
        budget, kept = HISTORY_BYTES // HISTORY_SNAPSHOTS, {}
        for nbytes, n in small:                 # the smallest first: the largest are left out
            if nbytes > budget:
                break
            budget -= nbytes
            kept[n] = values[n]
        h = self._history
        while h and h[-1][0] >= t:              # the same tick again (a pause), or an older one
            h.pop()
        h.append((t, kept))
        while h and h[0][0] < t - HISTORY_SECONDS:
            h.popleft()

    def _view_outputs(self) -> list:
        """The small outputs the graph's views show (copied and kept from the first tick)."""
        names = set()
        for view in self.graph()["views"]:
            names.update(view.get("signals", []))
            if view.get("signal"):
                names.add(view["signal"])
            for part in view.get("layers", []) + view.get("overlays", []):
                names.update(part.get("outputs", []))
        outputs = self.rt.built.outputs
        return sorted(n for n in names if n in outputs and outputs[n].size <= HISTORY_ELEMENTS)

    def _apply_edits(self, rt):
        for req in self._saves:         # save_state requests: between two ticks, in the loop's thread
            try:
                req[1] = rt.save_state_in_record_dir()
            except Exception as exc:    # noqa: BLE001 - the page gets the reason, the run goes on
                req[2] = str(exc)
            req[3] = True
        if self._saves:
            self._saves = []
            self._cond.notify_all()
        for edit in self._edits:
            try:
                edit[1] = rt.set_params(edit[0])
            except GraphError as exc:
                edit[2] = exc.message
            edit[3] = True
        if self._edits:
            self._edits = []
            self._cond.notify_all()

    @staticmethod
    def _unlog_unrun_edits(rt):
        """Edits applied while paused at the tick where the run now stops never ran: the
        recording's ``param_changes`` (the first tick that ran with each) drops them."""
        meta = getattr(rt.recorder, "meta", None)
        changes = meta.get("param_changes") if isinstance(meta, dict) else None
        if changes:
            kept = [c for c in changes if c["tick"] < rt.clock.tick]
            if kept:
                meta["param_changes"] = kept
            else:
                del meta["param_changes"]

    def _refuse_edits(self, message):
        for edit in self._edits:
            edit[2], edit[3] = message, True
        if self._edits:
            self._edits = []
            self._cond.notify_all()

    def finish(self, reason: str | None = None) -> None:
        """The loop returned: serve the last values from now on (nothing ticks any more)."""
        with self._cond:
            self._refuse_edits("the run has ended; the edit was not applied")
            self.finished = True
            self.state = "stopped"
            self.end_reason = reason
            self.ticks_per_s = 0.0
            self._take_snapshot(self.rt, time.perf_counter())

    def wait_for_stop(self) -> None:
        """Block until ``stop`` is requested (after the run has ended: keep serving till then)."""
        with self._cond:
            while not self._stop:
                self._cond.wait(0.5)

    # -- the server's side ---------------------------------------------------------------
    def state_dict(self) -> dict:
        rate = round(self.ticks_per_s, 2) if self.state == "running" else 0.0
        out = {"tick": self.rt.clock.tick, "state": self.state, "ticks_per_s": rate, "realtime": self.realtime,
               "mode": "live", "time": round(self.rt.clock.tick * self.rt.clock.dt, 9)}
        if self.end_reason:
            out["reason"] = self.end_reason
        return out

    def control(self, body: dict) -> dict:
        """play, pause, step, stop, realtime (``{"on": bool}``), save_state; returns the state after it."""
        action = body.get("action")
        if action == "save_state":
            return self._save_state()
        with self._cond:
            if action == "stop":
                self._stop = True
                self.stop_reason = "stopped from the page"
                self.end_reason = self.end_reason or self.stop_reason
                self.state = "stopped"
                self._cond.notify_all()
                self._wait(lambda: self.finished)     # answer with the final tick (the loop ends within a batch)
            elif self.finished:
                if action in ("play", "pause", "step", "realtime"):
                    raise ValueError("the run has ended; nothing more to run")
            elif action == "play":
                self.state = "running"
            elif action == "pause":
                self.state = "paused"
            elif action == "step":
                if self.state != "paused":
                    self.state = "paused"
                target = self.rt.clock.tick + self._steps + 1
                self._steps += 1
                self._cond.notify_all()
                self._wait(lambda: self.rt.clock.tick >= target and self.snapshot.tick >= target)
            elif action == "realtime":
                on = body.get("on")
                if not isinstance(on, bool):
                    raise ValueError("'realtime' takes {\"on\": true|false}")
                if on:
                    try:
                        check_pacing(self.rt.clock.dt, self.speed)
                    except GraphError as exc:
                        raise ValueError(exc.message) from None
                self.realtime = on
                self._pace = None
            else:
                raise ValueError(f"unknown action {action!r}; use play, pause, step, stop or realtime")
            self._cond.notify_all()
        return self.state_dict()

    def _save_state(self) -> dict:
        """``{"action": "save_state"}``: the loop writes the state into the record directory
        between two ticks; the answer names the file (``saved``)."""
        with self._cond:
            if self.finished:
                name = self.rt.save_state_in_record_dir()     # nothing ticks any more: save here
            else:
                req = [None, None, None, False]
                self._saves.append(req)
                self._cond.notify_all()
                if not self._wait(lambda: req[3]):
                    raise ValueError("the run did not save its state in time (is a tick very slow?)")
                if req[2] is not None:
                    raise ValueError(req[2])
                name = req[1]
        return dict(self.state_dict(), saved=name)

    def outputs(self, names, wait: bool = True) -> tuple[int, dict, float]:
        """The latest copies of ``names``: (ticks completed, {name: array}, time of those values).

        The values are what tick ``ticks - 1`` produced, at ``(ticks - 1) * dt`` seconds
        (the same time axis as a recording's ``rec.time``).  A name not copied yet is
        asked for; ``wait`` False raises :class:`NotCopiedYet` at once instead of waiting
        (up to ``REQUEST_TIMEOUT``) for the loop to copy it — the page's server never waits.
        """
        unknown = [n for n in names if n not in self.rt.built.outputs]
        if unknown:
            raise KeyError(unknown[0])
        now = time.perf_counter()
        with self._cond:
            missing = [n for n in names if n not in self.snapshot.values]
            for n in names:
                if self._watch.get(n) != float("inf"):
                    self._watch[n] = now
            if missing:
                if self.finished:
                    self._take_snapshot(self.rt, now)
                else:
                    self._new_names = True
                    self._cond.notify_all()
                    if wait:
                        self._wait(lambda: all(n in self.snapshot.values for n in names) or self.finished)
                    if self.finished and not all(n in self.snapshot.values for n in names):
                        self._take_snapshot(self.rt, time.perf_counter())
            snap = self.snapshot
            late = [n for n in names if n not in snap.values]
            if late:
                raise NotCopiedYet(late[0])
        return snap.tick, {n: snap.values[n] for n in names}, (snap.tick - 1) * self.rt.clock.dt

    def history(self, names, seconds: float, points: int = HISTORY_POINTS) -> dict:
        """The kept values of ``names`` over the last ``seconds`` (simulated) up to now:
        ``{"time": [s, ...], "values": {name: (rows, elements) array}}``, NaN where an
        output was not yet kept; an output not kept so far is kept from now on."""
        unknown = [n for n in names if n not in self.rt.built.outputs]
        if unknown:
            raise KeyError(unknown[0])
        now = time.perf_counter()
        with self._cond:
            for n in names:
                if self._watch.get(n) != float("inf"):
                    self._watch[n] = now
            rows = list(self._history)
        if rows:
            rows = [r for r in rows if r[0] >= rows[-1][0] - seconds]
            stride = max(1, -(-len(rows) // max(1, points)))
            rows = rows[::-1][::stride][::-1]          # always the latest
        outputs = self.rt.built.outputs
        values = {}
        for n in names:
            width = outputs[n].size
            table = np.full((len(rows), width), np.nan)
            for i, (_, kept) in enumerate(rows):
                if n in kept:
                    table[i] = kept[n].reshape(-1)
            values[n] = table
        return {"time": [t for t, _ in rows], "values": values}

    def set_params(self, changes) -> dict:
        """Queue an edit for the loop; wait until it is applied or refused (GraphError)."""
        with self._cond:
            if self.finished:
                raise GraphError("the run has ended; parameters can no longer change")
            edit = [changes, None, None, False]
            self._edits.append(edit)
            self._cond.notify_all()
            if not self._wait(lambda: edit[3]):
                self._edits = [e for e in self._edits if e is not edit]     # withdrawn under the lock: the loop will never apply it
                raise GraphError("the run did not take the edit in time (a tick is slow); it was not applied")
        if edit[2] is not None:
            raise GraphError(edit[2])
        return edit[1]

    def graph(self) -> dict:
        """The wiring and the resolved views (computed once)."""
        if self._graph_json is None:
            from .describe import describe_graph, resolved
            g = self.rt.graph
            shapes = {n: (a.shape, a.dtype.name) for n, a in self.rt.built.outputs.items()}
            self._graph_json = resolved(dict(describe_graph(g, shapes), mode="live"), g.params,
                                        {n: i.params for n, i in g.instances.items()})
        return self._graph_json

    def diagram_graph(self):
        """The running graph's description (for ``/api/diagram.svg``)."""
        return self.rt.graph

    def params(self) -> dict:
        from ..live import live_parameters, live_values
        with self._cond:                 # values change only between ticks, under this lock
            return with_bounds(live_values(self.rt.built),
                               {k: d for k, (_, _, d) in live_parameters(self.rt.built).items()})

    def _wait(self, predicate) -> bool:
        """Wait (holding the condition) until predicate() or the loop ends; True if it holds."""
        deadline = time.monotonic() + REQUEST_TIMEOUT
        while not predicate():
            left = deadline - time.monotonic()
            if left <= 0 or (self.finished and not predicate()):
                return predicate()
            self._cond.wait(min(left, 0.1))
        return True


def with_bounds(values: dict, decls: dict) -> dict:
    """Each live parameter's entry with its declared ``min``/``max`` (for the page's sliders)."""
    for key, entry in values.items():
        decl = decls.get(key)
        if decl is not None:
            entry["min"], entry["max"] = decl.min, decl.max
    return values


def array_json(arr: np.ndarray) -> dict:
    """``{"shape", "dtype", "value"}`` with NaN and infinities as null (JSON has neither)."""
    value = arr.tolist()
    if arr.dtype.kind in "fc" and not np.isfinite(arr).all():
        value = _nulls(value)
    return {"shape": list(arr.shape), "dtype": arr.dtype.name, "value": value}


def _nulls(v):
    if isinstance(v, list):
        return [_nulls(x) for x in v]
    return v if v == v and v not in (float("inf"), float("-inf")) else None
