"""The sweep itself: ``run_sweep`` runs every (variant, seed) of a spec through a pool.

It holds ``OUT``'s lock, keeps the index ``OUT/sweep.json`` (the spec, its fingerprint,
every run's status) and ``OUT/results.csv`` current as runs finish, resumes, and on
SIGINT/SIGTERM stops exactly the running runs.
"""
from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

from ..errors import GraphError, RunError, Stopped
from ..parameters import is_integer
from ..recording import (LOCK, acquire_lock, is_recording, jsonable, load_recording, lock_is_held,
                         prepare_directory, release_lock, remove_recording)
from . import pools
from .pools import check_pool, make_pool
from .readback import _read_index
from .results import results_rows
from .spec import RESULTS_FILE, SCRATCH_DIR, SWEEP_FILE, Run, check_variants, fingerprint, override_where, runs_of
from .states import check_state_keys, located, state_files, state_hashes
from .table import ResultsTable
from .worker import clean_scratch


def _write_index(out: Path, index: dict) -> None:
    """sweep.json atomically; on a full disk (no block for a new file), rewritten in place."""
    text = json.dumps(jsonable(index), indent=1)
    tmp = out / (SWEEP_FILE + ".tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, out / SWEEP_FILE)
    except OSError:
        tmp.unlink(missing_ok=True)
        if not (out / SWEEP_FILE).is_file() or (out / SWEEP_FILE).is_symlink():
            raise
        (out / SWEEP_FILE).write_text(text, encoding="utf-8")


def _raise_sigterm(signum, frame):
    raise Stopped("SIGTERM", 143)



def run_sweep(spec: dict, out, workers: int = 2, ticks: int | None = None, progress: bool = False,
              overwrite: bool = False, resume: bool = False, record: bool = True, executor: str = "local",
              address: str | None = None, checkpoint_every: int | None = None) -> dict:
    """Run every (variant, seed) of ``spec`` (from load_spec); returns the sweep index.

    ``executor`` names the run pool (``local`` or ``dask``, as ``--executor`` does; see
    pools.py), ``address`` a Dask scheduler, ``workers`` the runs at once (a Dask LocalCluster: its size).

    ``resume`` skips runs already complete in ``out`` (the spec must be the same one; rows
    missing from a results.csv deleted or cut short are made again from the recordings) and
    continues an interrupted one from its last checkpoint (``checkpoint_every`` N: each run
    writes one into its recording every N ticks), appending to its recording;
    ``record=False`` keeps no recordings (results.csv still gets every row; the runs record
    into ``OUT/.ikaros-scratch``, removed as they end).  Raises Stopped on SIGINT/SIGTERM
    after stopping the running runs; what finished is in the index and in results.csv.

    One sweep at a time writes into ``out`` (the lock file ``OUT/.ikaros-lock``); a re-run
    deletes only the recorder's files in the run folders (a user's files stay) and never a
    recording a live process holds.  Every variant's graph is loaded and its shapes resolved
    before the first run starts.
    """
    check_pool(executor, address)
    sources = check_variants(spec)
    states = _check_states(spec, record)
    out = Path(out)
    ticks = ticks or spec["ticks"]
    hashes = state_hashes(states)
    stamp = fingerprint(spec, ticks, sources, hashes)
    previous = _read_index(out) if (out / SWEEP_FILE).is_file() else None
    if out.is_dir() and previous is None and not overwrite and \
            any(p.name not in (LOCK, SCRATCH_DIR) for p in out.iterdir()):
        raise GraphError(f"sweep directory {out} exists and is not a sweep; choose another or pass --overwrite",
                         str(out))
    if resume and previous is not None and previous.get("fingerprint") != stamp:
        raise GraphError(f"--resume: {out} holds a sweep of a different spec "
                         f"({_what_changed(previous, spec, ticks, hashes)});"
                         " run without --resume to start it afresh, or choose another --out", str(out / SWEEP_FILE))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise GraphError(f"cannot create the sweep directory: {exc.strerror or exc}", str(out)) from None
    lock = acquire_lock(out, what="sweep directory")      # a second sweep into OUT: refused, one line
    try:
        previous = _read_index(out) if (out / SWEEP_FILE).is_file() else None   # as it is now we hold it
        return _run_locked(spec, out, workers, ticks, progress, resume, record, executor, address, stamp,
                           previous, checkpoint_every, states, hashes)
    finally:
        release_lock(lock)


def _check_states(spec, record) -> dict:
    """``save_state``/``load_state`` checked (also in a spec dict built in code) and every run's
    state file found, before anything runs: run id -> its state file."""
    lines = spec.get("key_lines", {})
    spec.update(check_state_keys(spec, spec["spec"], lines))
    if spec["save_state"] and not record:
        raise located("save_state: each run keeps its final state in its recording; with --no-recordings "
                      "it would have nowhere to stay", spec["spec"], lines, "save_state")
    return state_files(spec, lines)


def _done_before(spec, out, previous) -> dict:
    """Runs an earlier sweep into ``out`` completed (``--resume``), with their recordings there."""
    done = {}
    for run in runs_of(spec):
        status = previous.get("runs", {}).get(run.id, {})
        if isinstance(status, dict) and status.get("status") == "complete" and \
                (not status.get("recorded") or is_recording(out / run.id)):
            done[run.id] = status
    return done


def _rebuild_rows(spec, out, table, done_before, by_id) -> None:
    """``--resume`` after results.csv was deleted or cut short: the rows of a complete run that
    the file no longer holds (fewer than its index entry counted) are made again from its
    recording; a run without one (``--no-recordings``) is run again."""
    for run_id, status in list(done_before.items()):
        have = len(table.rows.get(run_id, []))
        want = status.get("rows")
        if (have == want) if is_integer(want) else have > 0:
            continue
        table.rows.pop(run_id, None)
        rows = None
        if status.get("recorded") and is_recording(out / run_id):
            try:
                _, rows = results_rows(load_recording(out / run_id), status.get("results") or spec["results"])
            except Exception:        # a damaged recording, a results function that fails: run it again
                rows = None
        if rows is None:
            del done_before[run_id]
        else:
            table.add(by_id[run_id], jsonable(rows))


def _wait_unlocked(path: Path, seconds: float | None = None) -> bool:
    """Whether ``path`` is free of a live writer, waiting up to ``seconds`` (default
    ``pools._STOP_WAIT``) for one that is ending (a worker of a killed sweep flushing after SIGTERM)."""
    deadline = time.monotonic() + (pools._STOP_WAIT if seconds is None else seconds)
    while lock_is_held(path):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.1)
    return True


def _run_locked(spec, out, workers, ticks, progress, resume, record, executor, address, stamp, previous,
                checkpoint_every, states=None, hashes=None):
    runs = runs_of(spec)
    by_id = {r.id: r for r in runs}
    done_before = _done_before(spec, out, previous) if resume and previous is not None else {}
    table = ResultsTable(spec, out / RESULTS_FILE)
    table.load_existing(set(done_before))
    _rebuild_rows(spec, out, table, done_before, by_id)
    index = {k: v for k, v in spec.items() if k not in ("lines", "key_lines")}
    index.update(ticks=ticks, fingerprint=stamp, executor=executor, recorded=record,
                 runs={r.id: done_before.get(r.id, {"status": "pending"}) for r in runs})
    states = states or {}
    if states:                       # which file each run started from, and its content
        index["state_files"] = {run_id: {"path": str(path), "sha256": hashes[run_id]}
                                for run_id, path in states.items()}
    todo = [r for r in runs if r.id not in done_before]
    clean_scratch(out)
    if not resume and previous is not None:
        for stale in [p for p in out.iterdir() if p.is_dir() and not p.is_symlink()
                      and p.name not in spec["variants"] and p.name in previous.get("variants", {})]:
            _remove_variant(stale)                   # variants of the sweep this one replaces
    resumable = {r.id for r in todo if record and resume and _resumable(out / r.id)}   # from its checkpoint
    for run in todo:               # an older recording of a run about to be redone (made when it starts)
        if run.id not in resumable:
            remove_recording(out / run.id)
    _write_tables(out, table, index)
    bar = _bar(len(runs), len(done_before)) if progress else None
    failures = 0
    if executor == "local":          # every forked worker would scan the installed distributions again
        from ..runtime import _packages_distributions
        _packages_distributions()
        _prepare_batches(spec, todo)   # and load the compiled batches again: they inherit them
    pool = make_pool(executor, workers, address)
    old_term = signal.signal(signal.SIGTERM, _raise_sigterm) if _main_thread() else None
    pending = list(todo)
    # a remote Dask cluster's workers see another file system: their scratch stays in their temp folder
    scratch = None if record or address else str((out / SCRATCH_DIR).resolve())
    try:
        while pending or pool.running:
            while pending and len(pool.running) < pool.capacity:
                run = pending.pop(0)
                try:
                    if record:
                        folder = out / run.variant / f"seed{run.seed}"
                        _wait_unlocked(folder)
                        if run.id not in resumable:
                            prepare_directory(folder, overwrite=True)
                except GraphError as exc:        # a live writer holds it, a file is in the way: that run's
                    failures += 1
                    index["runs"][run.id] = {"status": "failed", "error": str(exc)}
                    _write_tables(out, None, index)
                    if bar is not None:
                        bar.update(1)
                    continue
                job = _job(spec, run, ticks, out if record else None, scratch, states.get(run.id))
                job.update(checkpoint_every=checkpoint_every, resume=run.id in resumable)
                where = pool.submit(run.id, job)
                index["runs"][run.id] = where
                _write_tables(out, None, index)
            stopped_by = None
            for run_id, result in pool.wait(0.5):
                rows = result.pop("rows", None)
                if result["status"] == "complete":
                    table.add(by_id[run_id], rows or [])
                    result["recorded"] = record
                    result["rows"] = len(rows or [])
                else:
                    failures += 1
                index["runs"][run_id] = result
                _write_tables(out, table if result["status"] == "complete" else None, index)
                if result["status"] == "stopped":       # Ctrl-C reached the workers (the whole process
                    stopped_by = Stopped(result.get("signal", "SIGINT"), result.get("exit_code", 130))  # group)
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(f"failed {failures}" if failures else "", refresh=True)
            if stopped_by is not None:
                raise stopped_by
    except (KeyboardInterrupt, Stopped, _WriteFailed) as exc:
        stop = exc if isinstance(exc, (Stopped, _WriteFailed)) else Stopped("SIGINT", 130)
        pool.stop()
        for run_id, status in index["runs"].items():     # also a run whose result the signal cut off
            if status.get("status") == "running":
                index["runs"][run_id] = {"status": "stopped", "error": str(stop)}
            elif status.get("status") == "queued":      # on Dask and not begun: never started
                index["runs"][run_id] = {"status": "pending"}
        try:
            _write_index(out, index)
        except OSError:
            pass                                        # the disk is still full: the error says so
        if isinstance(stop, _WriteFailed):
            raise RunError(str(stop)) from None
        raise stop from None
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        try:
            pool.close()
        finally:
            if bar is not None:
                bar.close()
            clean_scratch(out)
    return index


class _WriteFailed(Exception):
    """results.csv or sweep.json could not be written (disk full): the sweep stops."""


def _write_tables(out: Path, table, index) -> None:
    """results.csv (if ``table``) then sweep.json; a failed write stops the sweep with one message."""
    for name, write in ((RESULTS_FILE, table.write if table is not None else None),
                        (SWEEP_FILE, lambda: _write_index(out, index))):
        if write is None:
            continue
        try:
            write()
        except OSError as exc:
            raise _WriteFailed(f"{out}: cannot write {name}: {exc.strerror or exc}; the sweep stopped (what "
                               "ended is in the recordings: --resume makes the table again)") from None


def _remove_variant(folder: Path) -> None:
    """A variant folder of a replaced sweep: each seed's recording (recorder files only), then the
    folder if nothing is left in it."""
    for child in folder.iterdir():
        if child.is_dir() and not child.is_symlink() and child.name.startswith("seed"):
            remove_recording(child)
    try:
        folder.rmdir()
    except OSError:
        pass


def _prepare_batches(spec, todo) -> None:
    """Load, in this process, the compiled batches the runs' graphs use (``batched.prepare_batches``,
    one graph per variant): each forked run then starts with them, and batches from their
    per-tick break-even (multi_agent's 4 scouts: about 1.4x faster runs) instead of paying
    Numba's start-up (~0.65 s) itself."""
    from ..batched import prepare_batches
    from ..graph import load_graph
    for variant in dict.fromkeys(run.variant for run in todo):
        try:
            graph = load_graph(spec["graph"], overrides=spec["variants"][variant],
                               override_where=override_where(spec["spec"], spec["lines"][variant]))
        except Exception:                # the variant's runs report it
            continue
        prepare_batches(graph)


def _job(spec, run: Run, ticks, out, scratch=None, state=None) -> dict:
    load = spec.get("load_state")
    return {"graph": spec["graph"], "overrides": spec["variants"][run.variant], "lines": spec["lines"][run.variant],
            "spec": spec["spec"], "ticks": ticks, "seed": run.seed, "signals": spec["signals"],
            "record": None if out is None else str((out / run.variant / f"seed{run.seed}").resolve()),
            "results": spec["results"], "scratch": scratch, "save_state": bool(spec.get("save_state")),
            "load_state": None if state is None else {"path": str(state), "only": load and load.get("only")}}


def _what_changed(previous, spec, ticks, hashes=None) -> str:
    changed = [k for k, now in (("variants", jsonable(spec["variants"])), ("seeds", spec["seeds"]),
                                ("ticks", ticks), ("signals", spec["signals"]), ("results", spec["results"]),
                                ("save_state", spec.get("save_state") or False),
                                ("load_state", jsonable(spec.get("load_state"))))
               if (previous.get(k) or (False if k == "save_state" else None)) != now]
    if changed:
        return "changed: " + ", ".join(changed)
    before = {k: v.get("sha256") for k, v in (previous.get("state_files") or {}).items() if isinstance(v, dict)}
    if hashes and before != hashes:
        return "the state files it starts from changed"
    return "the graph files changed"


def _main_thread() -> bool:
    import threading
    return threading.current_thread() is threading.main_thread()


def _bar(total, initial):
    from tqdm import tqdm
    tqdm.monitor_interval = 0       # no monitor thread: the workers are forked
    return tqdm(total=total, initial=initial, unit="run", desc="sweep", file=sys.stderr, dynamic_ncols=True,
                leave=False)


def _resumable(path: Path) -> bool:
    """An interrupted run's recording with a checkpoint to continue from (sweep --resume)."""
    from ..runtime import checkpoints
    return is_recording(path) and bool(checkpoints(path))

