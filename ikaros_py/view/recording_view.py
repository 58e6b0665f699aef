"""``ikaros-py view RUN_DIR``: the live page's API over a recording, with a timeline.

The same routes as a live run, read from the recording instead of a runtime: ``state``
gives the tick under the cursor, ``outputs`` the recorded values there, ``control``
plays (at ``speed`` × real time), pauses, steps, seeks and opens another variant of a
sweep directory (its recordings one or two levels down: ``OUT/<variant>/seed<k>``).  A
recording still being written (or cut short) shows what is on disk and is re-read as it
grows.  Only the recording's own files are ever read, and only as data: the graph is
shown from the recording's own copy (``meta.json`` → ``description``), never by loading
the graph file or importing a plugin.  Values are read from the data files with checked
lengths (:meth:`Recording.rows`), so a file cut short under the view is a message (409),
then a re-read, never a crash; a recording that fails its checks on a re-read keeps the
last good one on show and says why (``state`` → ``problem``).
"""
from __future__ import annotations

import threading
import time
from pathlib import Path


from ..errors import GraphError
from ..recording import is_recording, load_recording
from .describe import RecordedGraph, check_description, describe_recorded, resolved

RELOAD_SECONDS = 1.0


class ReplaySource:
    """A recording (or a directory of recordings, e.g. a sweep) behind the page's API."""

    def __init__(self, path):
        self.root = Path(path)
        if is_recording(self.root):
            self.variants = []
        elif self.root.is_dir():
            self.variants = find_recordings(self.root)
            if not self.variants:
                raise GraphError("neither a recording (meta.json) nor a directory of recordings (a sweep)",
                                 str(path))
        else:
            raise GraphError("no such recording directory", str(path))
        self._lock = threading.RLock()
        self.stop_requested = threading.Event()
        self._open(self.variants[0] if self.variants else None)

    # -- opening and re-reading -----------------------------------------------------------
    def _open(self, variant):
        self.variant = variant
        self.path = self.root if variant is None else self.root / variant
        rec = load_recording(self.path)
        desc = rec.meta.get("description")
        self.description = None if desc is None else check_description(desc, str(self.path))
        self.rec, self.problem = rec, None
        self._loaded = time.monotonic()
        self.cursor = 0
        self.playing, self.speed, self._ref = False, 1.0, None
        self._graph_json = None

    def _refresh(self, force: bool = False):
        """Re-read a recording that may still grow (not yet marked complete/stopped), or
        one whose data was found cut short (``force``)."""
        due = time.monotonic() - self._loaded >= RELOAD_SECONDS
        if (force or self.rec.meta.get("status") == "running") and due:
            self._loaded = time.monotonic()
            try:
                rec = load_recording(self.path)
            except GraphError as exc:
                self.problem = exc.message      # keep showing the last good reading, and say why
                return
            self.rec, self.problem = rec, None
            self.cursor = min(self.cursor, max(0, rec.ticks - 1))

    def _rows(self, name, rows):
        """Recorded rows of ``name``, read from the file (a cut-short file: GraphError, a re-read)."""
        try:
            return self.rec.rows(name, rows)
        except GraphError as exc:
            self.problem = exc.message
            self._loaded = -float("inf")
            self._refresh(force=True)
            raise

    @property
    def dt(self) -> float:
        return float(self.rec.meta.get("tick_duration") or 1.0)

    @property
    def start(self) -> int:
        return int(self.rec.meta.get("start_tick", 0))

    def _advance(self):
        """Move the cursor along while playing (computed on demand: no thread)."""
        self._refresh()
        if self.playing and self._ref is not None:
            t0, c0 = self._ref
            pos = c0 + int((time.monotonic() - t0) * self.speed / self.dt)
            last = max(0, self.rec.ticks - 1)
            if pos >= last:
                pos, self.playing, self._ref = last, False, None
            self.cursor = pos

    # -- the API ----------------------------------------------------------------------------
    def state_dict(self) -> dict:
        with self._lock:
            self._advance()
            n = self.rec.ticks
            return {"tick": self.start + self.cursor, "state": "running" if self.playing else "paused",
                    "ticks_per_s": round(self.speed / self.dt, 2) if self.playing else 0.0,
                    "mode": "replay", "time": round((self.start + self.cursor) * self.dt, 9),
                    "first_tick": self.start, "ticks": n, "speed": self.speed,
                    "status": self.rec.meta.get("status"), "variant": self.variant, "variants": self.variants,
                    "param_changes": self.rec.meta.get("param_changes", []),
                    **({"problem": self.problem} if self.problem else {})}

    def control(self, body: dict) -> dict:
        action = body.get("action")
        with self._lock:
            self._advance()
            last = max(0, self.rec.ticks - 1)
            if "speed" in body:
                speed = body["speed"]
                if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not 0 < speed <= 1e4:
                    raise ValueError(f"'speed' must be a number in (0, 10000] (times real time), got {speed!r}")
                self.speed = float(speed)
                if self.playing:
                    self._ref = (time.monotonic(), self.cursor)
            if action == "play":
                if self.cursor >= last:
                    self.cursor = 0
                self.playing, self._ref = True, (time.monotonic(), self.cursor)
            elif action == "pause":
                self.playing, self._ref = False, None
            elif action == "step":
                self.playing, self._ref = False, None
                self.cursor = min(last, self.cursor + 1)
            elif action == "seek":
                tick = body.get("tick")
                if isinstance(tick, bool) or not isinstance(tick, int) or not self.start <= tick <= self.start + last:
                    raise ValueError(f"'seek' takes an integer 'tick' in {self.start}..{self.start + last}, "
                                     f"got {tick!r}")
                self.cursor = tick - self.start
                if self.playing:
                    self._ref = (time.monotonic(), self.cursor)
            elif action == "open":
                name = body.get("variant")
                if name not in self.variants:
                    raise ValueError(f"no variant {name!r}; this directory holds: {', '.join(self.variants) or 'none'}")
                current = self.variant
                try:
                    self._open(name)
                except GraphError as exc:
                    self._open(current)
                    raise ValueError(f"cannot open {name}: {exc}") from None
            elif action == "stop":
                self.playing = False
                self.stop_requested.set()
            elif action != "speed" or "speed" not in body:
                raise ValueError(f"unknown action {action!r}; use play, pause, step, seek, speed, open or stop")
        state = self.state_dict()
        if action == "stop":
            state["state"] = "stopped"
        return state

    def outputs(self, names, wait: bool = True) -> tuple[int, dict, float]:
        """(tick under the cursor, {name: recorded value}, its time in seconds: ``rec.time``)."""
        with self._lock:
            self._advance()
            for n in names:
                if n not in self.rec:
                    raise KeyError(n)
            if self.rec.ticks == 0:
                raise KeyError(names[0] if names else "")
            tick = self.start + self.cursor
            return tick, {n: self._rows(n, [self.cursor])[0] for n in names}, tick * self.dt

    def history(self, names, seconds: float, points: int = 400) -> dict:
        """The last ``seconds`` up to the cursor, at most ``points`` rows (evenly strided):
        ``{"time": [s, ...], "values": {name: [flat row, ...]}}`` (for the page's plots)."""
        with self._lock:
            self._advance()
            for n in names:
                if n not in self.rec:
                    raise KeyError(n)
            end = self.cursor
            first = max(0, end - int(seconds / self.dt))
            stride = max(1, (end - first) // max(1, points))
            rows = list(range(end, first - 1, -stride))[::-1]
            if self.rec.ticks == 0:
                rows = []
            time_axis = [(self.start + r) * self.dt for r in rows]
            values = {n: self._rows(n, rows).reshape(len(rows), -1) for n in names}
        return {"time": time_axis, "values": values}

    def graph(self) -> dict:
        with self._lock:
            if self._graph_json is None:
                meta = self.rec.meta
                shapes = {n: (a.shape[1:], a.dtype.name) for n, a in self.rec.items()}
                desc = describe_recorded(self.description, shapes, self.dt, meta.get("views"))
                self._graph_json = resolved(dict(desc, mode="replay"),
                                            meta.get("graph_params", {}), meta.get("params", {}))
            return self._graph_json

    def params(self) -> dict:
        """The live parameters' values at the cursor: the recorded ones, then the edits up to it."""
        with self._lock:
            self._advance()
            meta, out = self.rec.meta, {}
            for key, decl in (self.description or {}).get("live", {}).items():
                name, _, p = key.rpartition(".")
                out[key] = dict(decl, value=meta.get("params", {}).get(name, {}).get(p))
            for change in meta.get("param_changes", []):
                if change["tick"] <= self.start + self.cursor:
                    for key, value in change["values"].items():
                        out.setdefault(key, {})["value"] = value
            return out

    def diagram_graph(self):
        """The recorded description as the diagram reads a graph (for ``/api/diagram.svg``), or
        None for a recording that has none (made before descriptions were recorded)."""
        if self.description is None:
            return None
        return RecordedGraph(self.description, self.rec.meta.get("views"))

    def set_params(self, changes) -> dict:
        raise GraphError("this is a recording: its parameters cannot change (run the graph with --serve)")


def find_recordings(root: Path) -> list[str]:
    """The recordings in ``root`` one or two levels down (a sweep's ``<variant>/seed<k>``),
    as paths relative to it ("a", "a/seed0"), sorted; links are not followed out."""
    found = []
    for child in sorted(root.iterdir()):
        if child.is_symlink() or not child.is_dir():
            continue
        if is_recording(child):
            found.append(child.name)
            continue
        for grandchild in sorted(child.iterdir()):
            if not grandchild.is_symlink() and grandchild.is_dir() and is_recording(grandchild):
                found.append(f"{child.name}/{grandchild.name}")
    return found
