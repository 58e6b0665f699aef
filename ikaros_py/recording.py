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

import errno
import hashlib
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
MAX_FILE_NAME = 120        # bytes of a data file's name (the limit of most file systems is 255)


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


def _create(path: Path, mode: str = "wb", buffering: int = -1):
    """Open a recorder's file for writing, never through a symbolic link planted there
    (it would let the recording overwrite a file outside the directory)."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0), 0o644)
    except OSError:
        if os.path.islink(path):
            raise GraphError(f"record directory holds a symbolic link named {path.name}; refusing to write "
                             "through it", str(path.parent)) from None
        raise
    return os.fdopen(fd, mode, buffering, **({"encoding": "utf-8"} if "b" not in mode else {}))


def _write_all(fh, data: bytes) -> None:
    """Write all of ``data`` to an unbuffered file (a raw write may write less than asked: a
    disk that fills up, a file-size limit); an OSError says why it stopped."""
    view = memoryview(data)
    while view:
        n = fh.write(view)
        if not n:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        view = view[n:]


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
_UNREADABLE = "?"


def _lock_owner(path: Path):
    """(pid, host) of the lock in ``path``, or None if there is none; pid is None when the
    lock holds no valid "PID HOST" (a writer that died while making it, a disk that was
    full), host is "?" when the lock cannot be read at all."""
    try:
        text = (path / LOCK).read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        return None
    except OSError:
        return (None, _UNREADABLE)
    pid, _, host = text.strip().partition(" ")
    return (int(pid) if pid.isdigit() and 0 < int(pid) < 2**31 and host else None, host.strip())


def _alive(pid) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:                  # exists, owned by someone else
        return True
    return True


def _check_not_locked(path: Path, what: str = "record directory") -> None:
    owner = _lock_owner(path)
    if owner is None:
        return
    pid, host = owner
    if pid is None and host != _UNREADABLE:
        # a lock is made whole (written beside it, then linked into place), so one without a
        # valid pid was never a live writer's: it is stale, whoever left it
        stale = f"removed a lock that names no process ({LOCK} holds no valid 'PID HOST')"
    elif pid is not None and host == socket.gethostname() and not _alive(pid):
        stale = f"removed a stale lock left by process {pid}, which is no longer running"
    else:
        who = f"process {pid} on {host}" if pid is not None else "a process whose lock cannot be read"
        raise GraphError(f"{what} {path} is being written by {who} (lock file {LOCK}); "
                         "wait for that run to end or choose another directory", str(path))
    warnings.warn(f"{path}: {stale}", RuntimeWarning, stacklevel=3)
    try:
        (path / LOCK).unlink()
    except FileNotFoundError:
        pass


def lock_is_held(path) -> bool:
    """Whether a live process holds the lock of ``path`` (a directory a run writes into)."""
    owner = _lock_owner(Path(path))
    if owner is None:
        return False
    pid, host = owner
    if pid is None:
        return host == _UNREADABLE
    return host != socket.gethostname() or _alive(pid)


def _link_lock(path: Path, text: str) -> None:
    """Put the lock file in place whole: written beside it, then hard-linked to its name
    (which fails if it exists), so no reader ever sees it empty.  On a file system
    without hard links, created exclusively and written."""
    tmp = path / f"{LOCK}.{os.getpid()}.{time.monotonic_ns()}"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o644)
    try:
        with os.fdopen(fd, "wb", buffering=0) as fh:
            _write_all(fh, text.encode())
        try:
            os.link(tmp, path / LOCK)
            return
        except FileExistsError:
            raise
        except OSError as exc:
            if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK):
                raise
        fd = os.open(path / LOCK, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        try:
            with os.fdopen(fd, "wb", buffering=0) as fh:
                _write_all(fh, text.encode())
        except BaseException:
            _unlink_quietly(path / LOCK)
            raise
    finally:
        _unlink_quietly(tmp)


def _unlink_quietly(path: Path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def acquire_lock(path: Path, what: str = "record directory") -> Path:
    """Take the directory's lock file (``.ikaros-lock``: "PID HOST"), put in place whole; a
    lock whose process is gone (same host), or that names no process, is stale and taken
    over.  A disk too full to hold it is a GraphError, and leaves no lock behind."""
    for _ in range(3):
        _check_not_locked(path, what)
        try:
            _link_lock(path, f"{os.getpid()} {socket.gethostname()}\n")
        except FileExistsError:
            continue                 # someone was quicker: look again who it is
        except OSError as exc:
            raise GraphError(f"cannot write into {what} {path}: {exc.strerror or exc}", str(path)) from None
        return path / LOCK
    _check_not_locked(path, what)
    raise GraphError(f"{what} {path}: cannot take the lock file {LOCK}", str(path))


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


def remove_recording(path) -> bool:
    """Delete the recording in ``path`` the way re-recording does: the files its manifest
    lists (and a stale lock), then the directory if that leaves it empty; a user's files
    stay, and so does the directory.  A recording a live process is writing is left alone
    (returns False)."""
    path = Path(path)
    if not path.is_dir() or path.is_symlink():
        return True
    if lock_is_held(path):
        return False
    if is_recording(path):
        for name in recorder_files(path):
            _unlink_quietly(path / name)
    if (path / LOCK).exists():
        _unlink_quietly(path / LOCK)       # not held (checked above): a dead writer's
    try:
        path.rmdir()                       # only if nothing else is in it
    except OSError:
        pass
    return True


def data_file_name(index: int, name: str) -> str:
    """The data file of signal ``name``: ``0003_scout1.tracker.y.bin``; a long name keeps a
    readable prefix and a hash of the whole (file names have at most 255 bytes)."""
    fname = f"{index:04d}_{name}.bin"
    if len(fname.encode()) <= MAX_FILE_NAME:
        return fname
    digest = hashlib.sha256(name.encode()).hexdigest()[:12]
    prefix = name.encode()[:MAX_FILE_NAME - 32].decode("utf-8", "ignore")
    return f"{index:04d}_{prefix}~{digest}.bin"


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
        self._broken: OSError | None = None      # the write that failed (disk full, file-size limit)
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
        self._row_bytes = [a.nbytes for a in self._sources]
        self._row = 0
        self._flushed = 0
        self._last_flush = time.monotonic()
        index = {}
        for i, (name, arr) in enumerate(zip(self._names, self._sources)):
            fname = data_file_name(i, name)
            index[name] = {"dtype": arr.dtype.str, "shape": list(arr.shape), "file": fname}
            self._files.append(_create(self.path / fname, buffering=0))   # unbuffered: no bytes left
            # in a buffer to be written after a failure cut the file back to whole ticks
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
        """Append the buffered ticks to the data files and rewrite meta.json.

        A write that fails (disk full, ``ulimit -f``, the directory gone) cuts every data
        file back to the ticks flushed before it, so what is on disk is whole ticks and
        ``ticks_recorded`` says how many; the writer is then broken (``close`` only writes
        the meta) and the OSError is raised."""
        if self._broken is not None:
            raise self._broken
        rows = self._row
        if rows:
            try:
                for fh, buf in zip(self._files, self._buffers):
                    _write_all(fh, buf[:rows].tobytes())
            except OSError as exc:
                self._break(exc)
                raise
            self._flushed += rows
            self._row = 0
        self.meta["ticks_recorded"] = self._flushed
        _write_json(self.path / META, self.meta)
        self._last_flush = time.monotonic()

    def _break(self, exc: OSError) -> None:
        self._broken = exc
        self._row = 0
        for fh, row in zip(self._files, self._row_bytes):
            try:
                os.ftruncate(fh.fileno(), self._flushed * row)   # whole ticks only; frees the space
                fh.seek(0, os.SEEK_END)
            except OSError:
                pass

    def note(self, key: str, entry) -> None:
        """Append ``entry`` to the list ``meta[key]`` and rewrite meta.json now."""
        self.meta.setdefault(key, []).append(jsonable(entry))
        _write_json(self.path / META, self.meta)

    def close(self, status: str = "complete", reason: str | None = None, **extra) -> None:
        """Flush what is buffered and mark the recording complete or incomplete.

        If the data cannot be written (now or before), meta.json still says ``incomplete``
        with the ticks that are on disk and why, and the OSError is raised: a recording is
        never left ``running`` by a full disk."""
        failure = self._broken
        if failure is None:
            try:
                self.flush()
            except OSError as exc:
                failure = exc
        if failure is not None and status == "complete":
            status, reason = "incomplete", f"recording failed: {failure.strerror or failure}"
        self.meta["status"] = status
        if reason:
            self.meta["reason"] = reason
        self.meta.update(extra)
        self.meta["ticks_recorded"] = self._flushed
        try:
            _write_meta_anyhow(self.path / META, self.meta)
        finally:
            for fh in self._files:
                try:
                    fh.close()
                except OSError:
                    pass
            release_lock(self._lock)
        if failure is not None:
            raise failure


def _write_meta_anyhow(path: Path, meta: dict) -> None:
    """meta.json atomically if possible, else in place: on a full disk the new file of the
    atomic write may find no block while rewriting the old one's (freed by O_TRUNC) does."""
    try:
        _write_json(path, meta)
        return
    except OSError:
        _unlink_quietly(path.with_suffix(".tmp"))
        if not path.is_file() or path.is_symlink():
            raise
    data = json.dumps(strict_json(meta), indent=1, allow_nan=False).encode()
    with _create(path, "wb", buffering=0) as fh:
        _write_all(fh, data)


class Recording(dict):
    """Full output name → array of shape (ticks, *output_shape), plus ``meta``.

    The arrays are memory maps of the data files; :meth:`rows` reads rows from the files
    instead, for a reader that lives long (``view``): a file cut short after loading is
    then a GraphError, where touching a map past the file's end kills the process (SIGBUS).
    """

    meta: dict
    path: Path
    _files: dict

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

    def rows(self, name: str, rows) -> np.ndarray:
        """(len(rows), *shape) copy of signal ``name`` at the row indices ``rows`` (each in
        0..ticks-1), read from its data file with checked lengths, never through the map."""
        arr = self[name]
        rows = [int(r) for r in rows]
        if any(not 0 <= r < arr.shape[0] for r in rows):
            raise IndexError(f"rows of '{name}' are 0..{arr.shape[0] - 1}")
        source = getattr(self, "_files", {}).get(name)
        if source is None:                              # zeros (no ticks or a zero-size output)
            return np.array(arr[rows]) if rows else np.zeros((0,) + arr.shape[1:], arr.dtype)
        file, dtype, shape, row = source
        out = np.empty((len(rows),) + shape, dtype=dtype)
        flat = out.reshape(len(rows), -1).view(np.uint8).reshape(len(rows), row) if rows else None
        try:
            fd = os.open(file, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
        except OSError as exc:
            raise GraphError(f"cannot read the data of '{name}' ({file.name}): {exc.strerror or exc}",
                             str(self.path)) from None
        try:
            for i, r in enumerate(rows):
                data = os.pread(fd, row, r * row)
                if len(data) != row:
                    raise GraphError(f"the data of '{name}' ({file.name}) was cut short after it was loaded: "
                                     f"tick row {r} is no longer there", str(self.path))
                flat[i] = np.frombuffer(data, dtype=np.uint8)
        finally:
            os.close(fd)
        return out


MAX_TICKS = 2**40                 # ticks_recorded / start_tick beyond this are no run's
MAX_TICKS_WITHOUT_DATA = 10**7    # a recording of zero-size signals only: its ticks are meta.json's word
STATUSES = ("running", "complete", "incomplete", "stopped")


def check_meta(path: Path, meta: dict) -> None:
    """Every field of ``meta.json`` that a reader uses, checked like the data: a GraphError
    naming the directory and the field otherwise (``plot``: exit 2; ``view``: a message)."""
    def bad(key, want, value):
        raise GraphError(f"{META}: {key!r} must be {want}, got {shown(value)}", str(path))

    def integer(key, low=0, high=MAX_TICKS):
        value = meta.get(key, 0)
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            bad(key, f"an integer in {low}..{high}", value)
    if meta.get("status") not in STATUSES:
        bad("status", " or ".join(STATUSES), meta.get("status"))
    integer("ticks_recorded")
    integer("start_tick")
    if "tick_duration" in meta:
        dt = meta["tick_duration"]
        if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not math.isfinite(dt) or dt <= 0:
            bad("tick_duration", "a positive number of seconds", dt)
    if not isinstance(meta.get("graph"), (str, type(None))):
        bad("graph", "the graph file's path (a string) or null", meta.get("graph"))
    params = meta.get("params", {})
    if not isinstance(params, dict) or not all(isinstance(v, dict) for v in params.values()):
        bad("params", "an object of INSTANCE -> {PARAM: value}", params)
    if not isinstance(meta.get("graph_params", {}), dict):
        bad("graph_params", "an object of NAME -> value", meta.get("graph_params"))
    changes = meta.get("param_changes", [])
    if not isinstance(changes, list):
        bad("param_changes", "a list of {tick, values}", changes)
    start = meta.get("start_tick", 0)
    for i, change in enumerate(changes):
        if not isinstance(change, dict) or set(change) != {"tick", "values"}:
            bad(f"param_changes[{i}]", "an object {tick, values}", change)
        tick = change["tick"]
        if isinstance(tick, bool) or not isinstance(tick, int) or not start <= tick <= MAX_TICKS:
            bad(f"param_changes[{i}].tick", f"an integer tick in {start}..{MAX_TICKS}", tick)
        values = change["values"]
        if not isinstance(values, dict) or not all(isinstance(k, str) and "." in k for k in values):
            bad(f"param_changes[{i}].values", "an object of INSTANCE.PARAM -> value", values)
    views = meta.get("views", [])
    if views is not None:
        _check_recorded_views(views, f"{path}/{META}")


def _check_recorded_views(views, where: str) -> None:
    """A recording's ``views`` checked as a graph's are (structure, widget types, keys),
    except that names need not exist: the page flags what the recording lacks."""
    from .graph import views as widgets

    class Recorded(widgets._Checker):
        def output(self, node, key, pattern=True):
            name = node[key]
            if not isinstance(name, str) or not name:
                self.fail(f"output names are strings, got {shown(name)}", node, key)
            if not pattern and any(c in name for c in "*?["):
                self.fail(f"'{name}': give one output here, not a pattern", node, key)
            return name
    if not isinstance(views, list):
        raise GraphError(f"{META}: 'views' must be a list of widgets, got {shown(views)}", where)
    for view in views:
        try:
            Recorded(where, None, "", (), lambda name: True).widget(view)
        except (TypeError, AttributeError):
            raise GraphError(f"views: malformed widget {shown(view)}", where) from None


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
    check_meta(path, meta)
    flushed = meta.get("ticks_recorded", 0)
    arrays, rows = {}, {}
    for name, info in index.items():
        file, dtype, shape, row = _signal_entry(path, name, info)
        arrays[name] = (file, dtype, shape)
        if row:                                      # a zero-size output says nothing about ticks
            rows[name] = file.stat().st_size // row
    if not rows and flushed > MAX_TICKS_WITHOUT_DATA and arrays:
        raise GraphError(f"{META}: 'ticks_recorded' is {flushed}, but every signal is zero-size, so no data "
                         f"file can confirm it; at most {MAX_TICKS_WITHOUT_DATA} ticks of such a recording are "
                         "read", str(path))
    ticks = min(rows.values(), default=flushed)
    if meta.get("status") == "complete":
        short = {n: r for n, r in rows.items() if r < flushed}
        if short:
            name, n = next(iter(short.items()))
            raise GraphError(f"damaged recording: the data of '{name}' ({arrays[name][0].name}) holds {n} ticks "
                             f"but {META} says {flushed} were recorded", str(path))
        ticks = flushed
    rec = Recording()
    rec.path, rec._files = path, {}
    for name, (file, dtype, shape) in arrays.items():
        if ticks and name in rows:
            rec[name] = np.memmap(file, dtype=dtype, mode="r", shape=(ticks,) + shape)
            rec._files[name] = (file, dtype, shape, dtype.itemsize * int(np.prod(shape, dtype=np.int64)))
        else:
            rec[name] = np.zeros((ticks,) + shape, dtype=dtype)
            rec[name].flags.writeable = False
    rec.meta = meta
    return rec


def _read_checked(path: Path, name: str) -> dict:
    try:
        data = json.loads((path / name).read_bytes().decode("utf-8"), parse_constant=_no_constant)
    except OSError as exc:
        raise GraphError(f"cannot read {name}: {exc.strerror or exc}", str(path)) from None
    except (ValueError, RecursionError):             # not UTF-8, not JSON (NaN is not), or nested too deep
        raise GraphError(f"{name} is not valid JSON (damaged, or not a recording's file)", str(path)) from None
    if not isinstance(data, dict):
        raise GraphError(f"{name} must hold a JSON object, got {type(data).__name__}", str(path))
    return data


def _no_constant(name):
    """NaN and Infinity are not JSON (the recorder writes them as strings): refused on read,
    so that nothing read back can make the page's strict JSON fail."""
    raise ValueError(f"{name} is not JSON")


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
