"""Streaming recordings: a writer the runtime feeds each tick, and a reader.

A recording directory holds ``meta.json`` (graph, parameters, seed, status and
the number of ticks flushed), ``signals.json`` (name → dtype, shape, file) and one
raw row-major ``.bin`` file per recorded output, appended chunk by chunk.  Memory
stays flat: the writer keeps one preallocated chunk per signal.  A recording cut
short (crash, Ctrl-C, kill) reads back up to its last complete flushed tick.

Integrity: one writer per directory (the lock file ``.ikaros-lock``, "PID HOST"; a
lock whose process is gone is stale and taken over); ``meta.json`` lists the files
the recorder made, and re-recording deletes those and nothing else; the recorder
never writes through a symbolic link; dtypes that are not plain bytes (objects,
structured types) are refused at record time and at load; everything read back is
validated (:func:`load_recording`).
"""
from __future__ import annotations

import json
import math
import os
import socket
import time
import warnings
from pathlib import Path

import numpy as np

from .errors import GraphError, shown

META = "meta.json"
SIGNALS = "signals.json"
LOCK = ".ikaros-lock"       # "PID HOST" while a writer has the directory
STORABLE_KINDS = "biufcmMSU"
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


def strict_json(value):
    """``jsonable(value)`` that any JSON reader takes (a browser's too): NaN and infinity
    become the strings "nan", "inf", "-inf"; anything else that is not JSON (a date from
    the API, a path) its ``str``."""
    value = jsonable(value)
    if isinstance(value, float):
        return value if math.isfinite(value) else repr(value)
    if isinstance(value, list):
        return [strict_json(v) for v in value]
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if value is None or isinstance(value, (str, bool, int)):
        return value
    return str(value)


def _write_json(path: Path, data) -> None:
    tmp = path.with_suffix(".tmp")
    with _create(tmp, "w") as fh:
        json.dump(strict_json(data), fh, indent=1, allow_nan=False)
    os.replace(tmp, path)  # atomic: a reader never sees half a file; replaces a link, never follows it


def _create(path: Path, mode: str = "wb"):
    """Open a recorder's file for writing, never through a symbolic link planted there
    (it would let the recording overwrite a file outside the directory)."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0), 0o644)
    except OSError:
        if os.path.islink(path):
            raise GraphError(f"record directory holds a symbolic link named {path.name}; refusing to write "
                             "through it", str(path.parent)) from None
        raise
    return os.fdopen(fd, mode, **({"encoding": "utf-8"} if "b" not in mode else {}))


def _read_json(path: Path):
    """Parsed JSON of a recording's file, or None if it is not there or not JSON."""
    try:
        return json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, ValueError):
        return None


def is_recording(path) -> bool:
    """Whether ``path`` holds a recording this package wrote (not just any meta.json)."""
    meta = _read_json(Path(path) / META)
    return isinstance(meta, dict) and "ticks_recorded" in meta and "status" in meta and \
        (Path(path) / SIGNALS).is_file()


def _plain_name(name) -> bool:
    return isinstance(name, str) and name not in ("", ".", "..") and "/" not in name and "\\" not in name \
        and "\0" not in name


def recorder_files(path) -> list[str]:
    """The files of the recording in ``path`` that the recorder made (its manifest: the
    ``files`` of meta.json, else meta.json, signals.json and the .bin files signals.json
    names) — what re-recording there may delete, and nothing else."""
    path = Path(path)
    meta = _read_json(path / META)
    if isinstance(meta, dict) and isinstance(meta.get("files"), list):
        names = meta["files"]
    else:
        index = _read_json(path / SIGNALS)
        names = [META, SIGNALS] + [info.get("file") for info in index.values() if isinstance(info, dict)] \
            if isinstance(index, dict) else [META, SIGNALS]
    names = [n for n in names if _plain_name(n)]
    return names + [n.rsplit(".", 1)[0] + ".tmp" for n in names if n.endswith(".json")]


# -- the lock: one writer per directory ------------------------------------------------------
def _lock_owner(path: Path):
    """(pid, host) of the lock in ``path``, or None if there is none."""
    try:
        text = (path / LOCK).read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        return None
    except OSError:
        return (None, "?")
    pid, _, host = text.strip().partition(" ")
    return (int(pid) if pid.isdigit() else None, host)


def _alive(pid) -> bool:
    if pid is None:
        return True                  # unreadable lock: assume someone holds it
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:                  # exists, owned by someone else
        return True
    return True


def _check_not_locked(path: Path) -> None:
    owner = _lock_owner(path)
    if owner is None:
        return
    pid, host = owner
    if host == socket.gethostname() and not _alive(pid):
        warnings.warn(f"{path}: removed a stale lock left by process {pid}, which is no longer running",
                      RuntimeWarning, stacklevel=3)
        try:
            (path / LOCK).unlink()
        except FileNotFoundError:
            pass
        return
    raise GraphError(f"record directory {path} is being written by process {pid} on {host} (lock file {LOCK}); "
                     "wait for that run to end or choose another directory", str(path))


def acquire_lock(path: Path) -> Path:
    """Take the directory's lock file (``.ikaros-lock``: "PID HOST"), created exclusively;
    a lock whose process is gone (same host) is stale and taken over."""
    for _ in range(3):
        _check_not_locked(path)
        try:
            fd = os.open(path / LOCK, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            continue                 # someone was quicker: look again who it is
        except OSError as exc:
            raise GraphError(f"cannot write into record directory {path}: {exc.strerror or exc}", str(path)) from None
        with os.fdopen(fd, "w") as fh:
            fh.write(f"{os.getpid()} {socket.gethostname()}\n")
        return path / LOCK
    _check_not_locked(path)
    raise GraphError(f"record directory {path}: cannot take the lock file {LOCK}", str(path))


def release_lock(lock: Path) -> None:
    try:
        if _lock_owner(lock.parent) == (os.getpid(), socket.gethostname()):
            lock.unlink()
    except OSError:
        pass


def prepare_directory(path, overwrite: bool = False, locked: bool = False) -> Path:
    """Create ``path`` for a new recording.

    An existing recording there is replaced: the files its manifest lists are deleted and
    nothing else (a user's notes, a module's video stay).  Any other non-empty directory
    (or a file) is refused unless ``overwrite``, which records beside what is there and
    still deletes nothing the recorder did not make.  A directory another live process is
    recording into is refused.  ``locked``: the caller holds the lock.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise GraphError(f"record path {path} exists and is not a directory", str(path))
    if path.is_dir():
        if not locked:
            _check_not_locked(path)
        others = [c for c in path.iterdir() if c.name != LOCK]
        if others:
            recording = is_recording(path)
            if not (recording or overwrite):
                raise GraphError(f"record directory {path} exists and is not a recording; "
                                 "choose another or pass --overwrite (which deletes nothing of yours)", str(path))
            for name in recorder_files(path) if recording else ():
                try:
                    os.unlink(path / name)       # a link is removed, never followed
                except FileNotFoundError:
                    pass
                except OSError as exc:
                    raise GraphError(f"cannot remove {name} of the old recording: {exc.strerror or exc}",
                                     str(path)) from None
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise GraphError(f"cannot create record directory: {exc}", str(path)) from None
    return path


def storable_problem(dtype) -> str | None:
    """Why an array of ``dtype`` cannot go into a recording (raw bytes, memory-mapped back), or None."""
    dtype = np.dtype(dtype)
    if dtype.hasobject or dtype.kind not in STORABLE_KINDS or dtype.fields is not None or dtype.subdtype:
        return f"dtype {dtype} cannot be recorded (only booleans, numbers, dates and fixed-size strings: " \
               "no Python objects, no structured types)"
    if dtype.itemsize == 0:
        return f"dtype {dtype} has no size"
    return None


class RecordingWriter:
    """Copies chosen output arrays into chunk buffers each tick; appends them to disk."""

    def __init__(self, path, signals: dict[str, np.ndarray], meta: dict, overwrite: bool = False,
                 places: dict | None = None, append_at: int | None = None):
        """``places`` maps a signal name to where its module is (a ``Where``), for errors.
        ``append_at``: continue the recording already in ``path`` (a resumed run): its data
        files are cut to that many ticks and appended to, its meta.json kept and updated."""
        self._append_at = append_at
        for name, arr in signals.items():
            problem = storable_problem(arr.dtype)      # a zero-size output is fine: it loads as (ticks, 0)
            if problem:
                where = (places or {}).get(name)
                raise GraphError(f"cannot record output '{name}': {problem}; leave it out of 'record:' / --signals",
                                 getattr(where, "file", None) or str(path), getattr(where, "line", None))
        path = Path(path)
        if path.exists() and not path.is_dir():
            raise GraphError(f"record path {path} exists and is not a directory", str(path))
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise GraphError(f"cannot create record directory: {exc}", str(path)) from None
        self._lock = acquire_lock(path)
        self._files = []
        try:
            self._open(path, signals, meta, overwrite)
        except BaseException as exc:
            for fh in self._files:
                fh.close()
            release_lock(self._lock)
            if isinstance(exc, OSError):
                raise GraphError(f"cannot write the recording: {exc.strerror or exc}", str(path)) from None
            raise

    def _open(self, path, signals, meta, overwrite):
        if self._append_at is not None:
            return self._open_append(Path(path), signals, meta, self._append_at)
        self.path = prepare_directory(path, overwrite, locked=True)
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
        for i, (name, arr) in enumerate(zip(self._names, self._sources)):
            fname = f"{i:04d}_{name}.bin"
            index[name] = {"dtype": arr.dtype.str, "shape": list(arr.shape), "file": fname}
            self._files.append(_create(self.path / fname))
        self.meta = dict(meta, status="running", ticks_recorded=0,
                         files=[META, SIGNALS] + [info["file"] for info in index.values()])
        _write_json(self.path / SIGNALS, index)
        _write_json(self.path / META, self.meta)

    def _open_append(self, path, signals, meta, rows):
        """Reopen the recording in ``path`` cut to ``rows`` ticks (``--resume``): the same
        signals, shapes and dtypes, or a GraphError."""
        old = load_recording(path)
        index = _read_checked(path, SIGNALS)
        if list(index) != list(signals):
            raise GraphError(f"cannot append: the recording holds the signals {list(index)}, the run records "
                             f"{list(signals)}", str(path))
        self.path = path
        self._names = list(signals)
        self._sources = [signals[n] for n in self._names]
        for name, arr in zip(self._names, self._sources):
            file, dtype, shape, row = _signal_entry(path, name, index[name])
            if dtype != arr.dtype or shape != arr.shape:
                raise GraphError(f"cannot append: signal '{name}' is recorded as {dtype} {list(shape)}, the run "
                                 f"makes {arr.dtype} {list(arr.shape)}", str(path))
            if row and file.stat().st_size < rows * row:
                raise GraphError(f"cannot append at tick {rows} of the recording: the data of '{name}' holds "
                                 f"only {file.stat().st_size // row} ticks", str(path))
            fd = os.open(file, os.O_WRONLY | getattr(os, "O_NOFOLLOW", 0))
            fh = os.fdopen(fd, "wb")
            fh.truncate(rows * row)                  # what ran after the checkpoint runs again
            fh.seek(rows * row)
            self._files.append(fh)
        rows_per_chunk = max(1, min(1024, min((CHUNK_BYTES // max(1, a.nbytes) for a in self._sources),
                                              default=1024)))
        self._chunk = rows_per_chunk
        self._buffers = [np.zeros((rows_per_chunk,) + a.shape, dtype=a.dtype) for a in self._sources]
        self._pairs = list(zip(self._buffers, self._sources))
        self._row = 0
        self._flushed = rows
        self._last_flush = time.monotonic()
        kept = {k: v for k, v in old.meta.items() if k not in ("reason", "ticks_run", "seconds", "realtime")}
        self.meta = dict(kept, status="running", ticks_recorded=rows)
        self.meta.setdefault("resumed", []).append({"tick": int(old.meta.get("start_tick", 0)) + rows,
                                                    "versions": meta.get("versions")})
        _write_json(self.path / META, self.meta)

    def add_file(self, name: str) -> None:
        """Count ``name`` (a state file written into the directory) among the recorder's files."""
        if name not in self.meta["files"]:
            self.meta["files"].append(name)
            _write_json(self.path / META, self.meta)

    def remove_file(self, name: str) -> None:
        if name in self.meta["files"]:
            self.meta["files"].remove(name)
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
            release_lock(self._lock)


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
    read into RAM.  A recording cut short loads up to its last complete tick.  Everything
    read back is validated (JSON that is JSON, storable dtypes, shapes of non-negative
    integers, data files that are plain files inside the directory and hold the ticks a
    complete recording says it has): a damaged recording is a GraphError naming the
    directory and the problem, never a crash or silently wrong data.
    """
    path = Path(path)
    for name in (META, SIGNALS):
        if not (path / name).is_file():
            raise GraphError(f"not a recording (no {name})", str(path))
    meta, index = _read_checked(path, META), _read_checked(path, SIGNALS)
    flushed = meta.get("ticks_recorded", 0)
    if isinstance(flushed, bool) or not isinstance(flushed, int) or flushed < 0:
        raise GraphError(f"{META}: 'ticks_recorded' must be a non-negative integer, got {shown(flushed)}", str(path))
    arrays, rows = {}, {}
    for name, info in index.items():
        file, dtype, shape, row = _signal_entry(path, name, info)
        arrays[name] = (file, dtype, shape)
        if row:                                      # a zero-size output says nothing about ticks
            rows[name] = file.stat().st_size // row
    ticks = min(rows.values(), default=flushed)
    if meta.get("status") == "complete":
        short = {n: r for n, r in rows.items() if r < flushed}
        if short:
            name, n = next(iter(short.items()))
            raise GraphError(f"damaged recording: the data of '{name}' ({arrays[name][0].name}) holds {n} ticks "
                             f"but {META} says {flushed} were recorded", str(path))
        ticks = flushed
    rec = Recording()
    for name, (file, dtype, shape) in arrays.items():
        if ticks and name in rows:
            rec[name] = np.memmap(file, dtype=dtype, mode="r", shape=(ticks,) + shape)
        else:
            rec[name] = np.zeros((ticks,) + shape, dtype=dtype)
            rec[name].flags.writeable = False
    rec.meta = meta
    return rec


def _read_checked(path: Path, name: str) -> dict:
    try:
        data = json.loads((path / name).read_bytes().decode("utf-8"))
    except OSError as exc:
        raise GraphError(f"cannot read {name}: {exc.strerror or exc}", str(path)) from None
    except ValueError:                               # not UTF-8, or not JSON
        raise GraphError(f"{name} is not valid JSON (damaged, or not a recording's file)", str(path)) from None
    if not isinstance(data, dict):
        raise GraphError(f"{name} must hold a JSON object, got {type(data).__name__}", str(path))
    return data


def _signal_entry(path: Path, name, info):
    """(file, dtype, shape, bytes per tick) of one signals.json entry, all checked."""
    def bad(problem):
        return GraphError(f"{SIGNALS}: signal {shown(name)}: {problem}", str(path))
    if not isinstance(info, dict) or not {"dtype", "shape", "file"} <= set(info):
        raise bad("must be an object with 'dtype', 'shape' and 'file'")
    try:
        dtype = np.dtype(info["dtype"]) if isinstance(info["dtype"], str) else None
    except (TypeError, ValueError):
        dtype = None
    if dtype is None:
        raise bad(f"unknown dtype {shown(info['dtype'])}")
    problem = storable_problem(dtype)
    if problem:
        raise bad(problem)
    shape = info["shape"]
    if not isinstance(shape, list) or not all(isinstance(d, int) and not isinstance(d, bool) and 0 <= d < 2**63
                                              for d in shape):
        raise bad(f"shape must be a list of non-negative integers, got {shown(shape)}")
    row = dtype.itemsize
    for d in shape:
        row *= d
    if row >= 2**63:
        raise bad(f"shape {shape} is too large")
    fname = info["file"]
    if not _plain_name(fname):
        raise bad(f"file {shown(fname)} must be a file name inside the recording (no path)")
    file = path / fname
    try:
        inside = file.resolve(strict=True).parent == path.resolve()
    except (OSError, RuntimeError):
        raise bad(f"its data file {fname} is missing") from None
    if not inside or not file.is_file():
        raise bad(f"its data file {fname} is not a plain file inside the recording")
    return file, dtype, tuple(shape), row
