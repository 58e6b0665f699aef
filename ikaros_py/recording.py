"""Streaming recordings: a writer the runtime feeds each tick, and a reader.

A recording directory holds ``meta.json`` (graph, parameters, seed, status and
the number of ticks flushed), ``signals.json`` (name → dtype, shape, file) and one
raw row-major ``.bin`` file per recorded output, appended chunk by chunk.  Memory
stays flat: the writer keeps one preallocated chunk per signal.  A recording cut
short (crash, Ctrl-C, kill) reads back up to its last complete flushed tick.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from .errors import GraphError

META = "meta.json"
SIGNALS = "signals.json"
CHUNK_BYTES = 4 << 20      # per signal chunk, so a flush writes a few MB at most
FLUSH_SECONDS = 1.0


def jsonable(value):
    """Plain-JSON form of parameter values (numpy arrays and scalars included)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    return value


def _write_json(path: Path, data) -> None:
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(data, fh, indent=1)
    os.replace(tmp, path)  # atomic: a reader never sees half a file


def is_recording(path) -> bool:
    return (Path(path) / META).is_file()


def prepare_directory(path, overwrite: bool = False) -> Path:
    """Create ``path`` for a new recording.

    An existing recording there is replaced; any other non-empty directory (or a
    file) is refused unless ``overwrite`` — a typo must not clobber someone's data.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise GraphError(f"record path {path} exists and is not a directory", str(path))
    if path.is_dir() and any(path.iterdir()):
        if not (is_recording(path) or overwrite):
            raise GraphError(f"record directory {path} exists and is not a recording; "
                             "choose another or pass --overwrite", str(path))
        for child in path.iterdir():
            if child.is_file() and (child.suffix in (".bin", ".json", ".tmp") or overwrite):
                child.unlink()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise GraphError(f"cannot create record directory: {exc}", str(path)) from None
    return path


class RecordingWriter:
    """Copies chosen output arrays into chunk buffers each tick; appends them to disk."""

    def __init__(self, path, signals: dict[str, np.ndarray], meta: dict, overwrite: bool = False):
        self.path = prepare_directory(path, overwrite)
        self.meta = dict(meta, status="running", ticks_recorded=0)
        self._names = list(signals)
        self._sources = [signals[n] for n in self._names]
        rows = max(1, min(1024, min((CHUNK_BYTES // max(1, a.nbytes) for a in self._sources), default=1024)))
        self._chunk = rows
        self._buffers = [np.zeros((rows,) + a.shape, dtype=a.dtype) for a in self._sources]
        self._pairs = list(zip(self._buffers, self._sources))
        self._row = 0
        self._flushed = 0
        self._last_flush = time.monotonic()
        index = {}
        self._files = []
        for i, (name, arr) in enumerate(zip(self._names, self._sources)):
            fname = f"{i:04d}_{name}.bin"
            index[name] = {"dtype": arr.dtype.str, "shape": list(arr.shape), "file": fname}
            self._files.append(open(self.path / fname, "wb"))
        _write_json(self.path / SIGNALS, index)
        _write_json(self.path / META, self.meta)

    @property
    def names(self) -> list[str]:
        return list(self._names)

    def capture(self) -> None:
        """Copy every recorded output's current value into the chunk (call once per tick)."""
        row = self._row
        for buf, src in self._pairs:
            buf[row] = src
        self._row = row = row + 1
        if row == self._chunk or time.monotonic() - self._last_flush > FLUSH_SECONDS:
            self.flush()

    def flush(self) -> None:
        rows = self._row
        if rows:
            for fh, buf in zip(self._files, self._buffers):
                fh.write(buf[:rows].tobytes())
                fh.flush()
            self._flushed += rows
            self._row = 0
        self.meta["ticks_recorded"] = self._flushed
        _write_json(self.path / META, self.meta)
        self._last_flush = time.monotonic()

    def note(self, key: str, entry) -> None:
        """Append ``entry`` to the list ``meta[key]`` and rewrite meta.json now."""
        self.meta.setdefault(key, []).append(jsonable(entry))
        _write_json(self.path / META, self.meta)

    def close(self, status: str = "complete", reason: str | None = None, **extra) -> None:
        """Flush what is buffered and mark the recording complete or incomplete."""
        self.meta["status"] = status
        if reason:
            self.meta["reason"] = reason
        self.meta.update(extra)
        try:
            self.flush()
        finally:
            for fh in self._files:
                fh.close()


class Recording(dict):
    """Full output name → array of shape (ticks, *output_shape), plus ``meta``."""

    meta: dict

    @property
    def ticks(self) -> int:
        return next(iter(self.values())).shape[0] if self else 0

    @property
    def time(self) -> np.ndarray:
        """(ticks,) seconds since the start of the run at each recorded tick: row k holds
        the outputs of tick ``start_tick + k``, at ``(start_tick + k) * tick_duration``."""
        dt = float(self.meta.get("tick_duration", 1.0))
        start = int(self.meta.get("start_tick", 0))
        return (start + np.arange(self.ticks)) * dt


def load_recording(path) -> Recording:
    """Read a recording directory written by ``--record`` / ``Runtime.run(record=...)``.

    Arrays are memory-mapped (read-only), so a long recording loads without being
    read into RAM.  A recording cut short loads up to its last complete tick.
    """
    path = Path(path)
    try:
        meta = json.loads((path / META).read_text())
        index = json.loads((path / SIGNALS).read_text())
    except FileNotFoundError:
        raise GraphError("not a recording (no meta.json/signals.json)", str(path)) from None
    except (OSError, json.JSONDecodeError) as exc:
        raise GraphError(f"cannot read recording: {exc}", str(path)) from None
    arrays = {}
    ticks = None
    for name, info in index.items():
        dtype, shape = np.dtype(info["dtype"]), tuple(info["shape"])
        row = max(1, int(np.prod(shape, dtype=np.int64)) * dtype.itemsize)
        size = (path / info["file"]).stat().st_size
        n = size // row
        ticks = n if ticks is None else min(ticks, n)
        arrays[name] = (path / info["file"], dtype, shape)
    rec = Recording()
    for name, (file, dtype, shape) in arrays.items():
        if ticks:
            rec[name] = np.memmap(file, dtype=dtype, mode="r", shape=(ticks,) + shape)
        else:
            rec[name] = np.zeros((0,) + shape, dtype=dtype)
    rec.meta = meta
    return rec
