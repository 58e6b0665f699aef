"""One run (a variant at a seed) in a worker process, and its scratch recording.

``run_one`` takes plain data (it travels to a forked process or a Dask worker) and returns
the run's status and result rows; it never raises.
"""
from __future__ import annotations

import json
import shutil
import tempfile
import time
from pathlib import Path

from ..errors import GraphError, IkarosError, Stopped
from ..recording import jsonable, load_recording, lock_is_held
from .results import results_rows
from .spec import SCRATCH_DIR, override_where
from .states import STATE_PREFIX


def run_one(job: dict) -> dict:
    """One run (a variant at a seed): returns its status and result rows; never raises.

    ``job`` holds plain data only (it travels to another process or machine): graph, overrides,
    lines, spec, ticks, seed, signals, record (a directory or None), results; load_state ({path,
    only}: the state to start from, or None), save_state (keep the final state in the recording).
    A state that fails to load is this run's failure (the loader's message)."""
    from ..graph import load_graph
    from ..runtime import Runtime
    t0 = time.perf_counter()
    scratch = None
    try:
        graph = load_graph(job["graph"], overrides=job["overrides"],
                           override_where=override_where(job["spec"], job["lines"]))
        record = job["record"]
        if record is None:         # the rows still come from a recording: a private scratch one
            scratch = record = _scratch_dir(job.get("scratch"))
        rt = Runtime(graph, seed=job["seed"])
        try:
            ticks, more = job["ticks"], {}
            if job.get("checkpoint_every") and scratch is None:
                more["checkpoint_every"] = job["checkpoint_every"]
            at = _resume_from_checkpoint(rt, record) if job.get("resume") else None
            if at is not None:               # sweep --resume: an interrupted run from its checkpoint
                total = ticks if ticks is not None else graph.ticks
                # the run began at its recording's start_tick (a loaded state's tick, else 0)
                done = at - _start_tick(record)
                ticks = None if total is None else total - done
                more["append_at"] = done         # rows of the recording kept
            elif job.get("load_state"):      # the spec's load_state (a checkpoint above already holds it)
                rt.load_state(job["load_state"]["path"], only=job["load_state"].get("only"))
            if job.get("save_state"):        # kept in the recording, after the last tick
                more["final_state"] = STATE_PREFIX
            # overwrite: a run folder is the sweep's, and may hold a user's files beside the recording
            # (overwrite never deletes what the recorder did not make)
            ran = 0 if ticks is not None and ticks <= 0 else \
                rt.run(ticks, record=record, signals=job["signals"], overwrite=True, **more)
        finally:
            rt.close()
        used, rows = results_rows(load_recording(record), job["results"])
        return {"status": "complete", "ticks": ran, "seconds": round(time.perf_counter() - t0, 3),
                "results": used, "rows": jsonable(rows)}
    except (Stopped, KeyboardInterrupt) as exc:
        stop = exc if isinstance(exc, Stopped) else Stopped("SIGINT", 130)
        return {"status": "stopped", "error": str(stop), "signal": stop.signal_name, "exit_code": stop.exit_code}
    except IkarosError as exc:
        return {"status": "failed", "error": str(exc)}
    except Exception as exc:  # a worker must report, not die: the other runs go on
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)


def _scratch_dir(root) -> str:
    """A run's scratch recording under ``OUT/.ikaros-scratch`` (a killed run leaves it where the
    next sweep into OUT removes it, never in the system's temp folder); the temp folder
    only when OUT cannot be reached (a Dask worker on another machine)."""
    if root:
        try:
            Path(root).mkdir(parents=True, exist_ok=True)
            return tempfile.mkdtemp(prefix="run-", dir=root)
        except OSError:
            pass
    return tempfile.mkdtemp(prefix="ikaros-run-")


def clean_scratch(out: Path) -> None:
    """Remove the scratch recordings of earlier sweeps into ``out`` that nobody writes any more
    (killed runs); a scratch recording a live worker holds stays."""
    root = out / SCRATCH_DIR
    if not root.is_dir() or root.is_symlink():
        return
    for child in root.iterdir():
        if child.is_dir() and not child.is_symlink() and not lock_is_held(child):
            shutil.rmtree(child, ignore_errors=True)
    try:
        root.rmdir()
    except OSError:
        pass


def _start_tick(record) -> int:
    """The tick a recording began at (meta.json ``start_tick``; 0 if it does not say)."""
    try:
        tick = json.loads((Path(record) / "meta.json").read_text(encoding="utf-8")).get("start_tick", 0)
    except (OSError, ValueError, AttributeError):
        return 0
    return tick if isinstance(tick, int) and not isinstance(tick, bool) and tick >= 0 else 0


def _resume_from_checkpoint(rt, record) -> int | None:
    """Load the newest checkpoint in ``record`` that loads; its tick, or None (none there)."""
    from ..runtime import checkpoints
    for tick, path in reversed(checkpoints(record)):
        try:
            rt.load_state(path)
        except GraphError:
            continue
        return tick
    return None

