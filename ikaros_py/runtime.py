"""The runtime: a built graph, its executor, and what goes around the tick loop.

``Runtime(graph, seed)`` builds the graph (:mod:`ikaros_py.build`), makes an executor
over it (the tick loop: order, gathers, delayed copies, the module contract; by default
:func:`~ikaros_py.batched.choose_executor`: the serial one, or the batched one where a
class's batch is faster) and calls every module's ``init``.  ``run``
adds what is not the loop's: recording, progress, real-time pacing, NaN checks,
signals and the recording's metadata.  Housekeeping runs between batches of
``HOUSEKEEPING_TICKS`` ticks (every tick with pacing or NaN checks).
"""
from __future__ import annotations

import contextlib
import fnmatch
import functools
import os
import re
import signal
import sys
import threading
import time
import warnings
from importlib import metadata
from pathlib import Path

import numpy as np

from .build import BuiltGraph, build, init_modules
from .errors import GraphError, RunError, Stopped, describe_exception, shown
from .batched import choose_executor
from .graph.model import Graph
from .pacing import Pacer
from .parameters import is_integer
from .recording import RecordingWriter

HOUSEKEEPING_TICKS = 256   # progress, stop and rebinding checks happen this often
CHECKPOINT_PREFIX = "checkpoint"


def checkpoints(record_dir) -> list[tuple[int, Path]]:
    """(tick, path) of the checkpoint files in a record directory, oldest first."""
    found = []
    for p in Path(record_dir).glob(f"{CHECKPOINT_PREFIX}-*.npz"):
        tick = p.stem.partition("-")[2]
        if tick.isdigit():
            found.append((int(tick), p))
    return sorted(found)


class Runtime:
    """A built, runnable graph.

    >>> rt = Runtime(load_graph("graphs/demo.yaml"), seed=0)
    >>> rt.run(100, record="runs/demo")
    >>> rt["acc.y"]           # the live output array (read-only view)

    ``executor`` makes the executor from the built graph (default
    :func:`~ikaros_py.batched.choose_executor`: a
    :class:`~ikaros_py.batched.BatchedExecutor` where some class declaring ``batch_tick``
    has at least its ``batch_min_instances`` instances on one level, else a
    :class:`~ikaros_py.executor.SerialExecutor`; the same results either way; pass
    ``executor=SerialExecutor`` to force it; see :mod:`ikaros_py.executor` for the
    interface another one provides).  ``built`` is the built graph, ``executor`` runs it.
    """

    def __init__(self, graph: Graph, seed: int = 0, executor=choose_executor):
        self.graph = graph
        if not (is_integer(seed) and 0 <= seed < 2**63):
            raise GraphError(f"the seed must be an integer from 0 to 2**63 - 1, got {shown(seed)}", "--seed")
        self.seed = int(seed)
        self.built: BuiltGraph = build(graph, self.seed)
        self.executor = executor(self.built)
        self.clock = self.built.clock
        self.recorder: RecordingWriter | None = None
        self.pacer: Pacer | None = None      # the last run's pacing numbers (realtime runs)
        self._closed = False
        self._busy = threading.Lock()        # one Runtime is not re-entrant: run/step one thread at a time
        self.loaded_state: dict | None = None   # what load_state loaded (goes into meta.json)
        init_modules(self.built)

    # -- inspection ---------------------------------------------------------------------
    @property
    def tick_index(self) -> int:
        return self.clock.tick

    order = property(lambda self: self.executor.order, doc="Instance names in tick order.")
    outputs = property(lambda self: self.executor.outputs, doc="Full output name -> its live array.")

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            view = self.built.outputs[name].view()
        except KeyError:
            from .errors import did_you_mean
            raise KeyError(f"no output '{name}'{did_you_mean(name, self.built.outputs)}") from None
        view.flags.writeable = False
        return view

    def match_signals(self, patterns) -> list[str]:
        """Full output names matching glob ``patterns`` (in graph order, no repeats).

        A pattern that matches nothing is a warning, not an error: a sweep may
        record a superset of what one graph variant has.
        """
        chosen = []
        for item in patterns:
            pattern, where = item if isinstance(item, tuple) else (item, None)
            hits = [n for n in self.built.outputs if fnmatch.fnmatchcase(n, pattern)]
            if not hits:
                loc = f"{where}: " if where is not None and str(where) else ""
                warnings.warn(f"{loc}record pattern '{pattern}' matches no output", RuntimeWarning, stacklevel=2)
            chosen.extend(h for h in hits if h not in chosen)
        return chosen

    # -- running ----------------------------------------------------------------------------
    def step(self) -> None:
        """Run exactly one tick.

        A Runtime whose tick was cut short (a module raised, rebound an output, a signal)
        is failed: ``step`` and ``run`` then raise RunError, since running on would run
        the modules before the culprit twice in that tick.  Its outputs can still be read;
        build a new Runtime to start again."""
        with self._exclusive("step"):
            self._step(1, None)

    @contextlib.contextmanager
    def _exclusive(self, what: str):
        """Refuse a second ``run``/``step`` while one is going on (another thread, or a module
        calling back into its own Runtime): interleaved ticks would go into two recordings
        that both say complete."""
        if not self._busy.acquire(blocking=False):
            raise RuntimeError(f"Runtime.{what}: this Runtime is already running (in another thread, or "
                               "called from inside its own run); one Runtime runs one loop at a time: wait "
                               "for it to return, or build a second Runtime")
        try:
            yield
        finally:
            self._busy.release()

    def _step(self, n: int, recorder) -> int:
        """``n`` ticks through the executor, the recorder capturing after each; a failure
        of the recorder (disk full, directory gone) is the run's, not a module's."""
        try:
            return self.executor.step(n, recorder.capture if recorder is not None else None)
        except OSError as exc:
            tick = self.clock.tick
            raise RunError(f"recording failed at tick {tick}: {exc.strerror or exc}"
                           f"{' (' + exc.filename + ')' if isinstance(exc.filename, str) else ''}",
                           None, tick) from exc

    # -- state (ikaros_py/state.py) ----------------------------------------------------------
    def save_state(self, path) -> Path:
        """Write the run's whole state now (between ticks) to the file ``path`` (one .npz of
        arrays and JSON, written atomically); returns the path.  ``load_state`` on a Runtime
        of the same graph continues from it, bit for bit."""
        from . import state
        index, arrays = state.capture(self)
        return state.write(path, index, arrays)

    def load_state(self, path, only=None) -> dict:
        """Continue from the state file ``path``: every output, delay buffer, generator and
        declared ``State`` as saved, and the clock at the saved tick (a recording made next
        starts there).  ``only``: glob patterns over instance names; then only those
        instances' outputs, rng and state are loaded (their class must match, their
        parameters may differ) and the clock and the rest stay as they are.  A bad file is a
        GraphError naming the file and the instance, and changes nothing."""
        from . import state
        info = state.load(self, path, only)
        if info["only"] is None and getattr(self.executor, "_checked_at", None) is not None:
            self.executor._checked_at = self.clock.tick     # rebinding checks keep their rhythm from here
        self.loaded_state = info
        return info

    def save_state_in_record_dir(self, prefix: str = "state") -> str:
        """Save the state into the record directory of the run going on, as
        ``PREFIX-TICK.npz`` (counted among the recorder's files); returns the file's name."""
        recorder = self.recorder
        if recorder is None:
            raise GraphError("saving the state from a run needs its record directory: run with --record DIR")
        name = f"{prefix}-{self.clock.tick:09d}.npz"
        recorder.flush()             # the recording holds every tick up to the state's
        self.save_state(Path(recorder.path) / name)
        recorder.add_file(name)
        return name

    def _checkpoint(self, recorder) -> None:
        """A checkpoint at this tick; the older ones but the last (two kept) are removed."""
        self.save_state_in_record_dir(CHECKPOINT_PREFIX)
        for old in checkpoints(recorder.path)[:-2]:
            try:
                os.unlink(old[1])
            except OSError:
                pass
            recorder.remove_file(old[1].name)

    def _versions(self) -> dict:
        """The distribution versions of meta.json (computed once: reading metadata takes ~0.5 s)."""
        if getattr(self, "_versions_seen", None) is None:
            classes = {type(m) for m in self.built.modules.values()}
            self._versions_seen = distribution_versions({__name__.partition(".")[0]} |
                                                        {c.__module__.partition(".")[0] for c in classes})
        return dict(self._versions_seen)

    def set_params(self, changes: dict) -> dict:
        """Change live parameters (``{"INSTANCE.PARAM": value}``) between ticks; all or nothing.

        Checked like ``--set``; raises GraphError and changes nothing on a bad value.  A
        recording being written notes every change with its tick in ``meta.json``
        (``param_changes``: the first tick that runs with the new value).
        """
        from .live import set_live_parameters
        applied = set_live_parameters(self.built, changes)
        if self.recorder is not None:
            self.recorder.note("param_changes", {"tick": self.clock.tick, "values": applied})
        return applied

    def run(self, ticks: int | None = None, record=None, signals=None, progress: bool = False,
            realtime: bool = False, check_finite: bool = False, overwrite: bool = False,
            speed: float | None = None, controller=None, checkpoint_every: int | None = None,
            append_at: int | None = None, run_info: dict | None = None, final_state: str | None = None) -> int:
        """Run ``ticks`` ticks (default: the graph's ``ticks``; None = until a module stops it).

        ``record`` is a directory to stream ``signals`` (glob patterns; default the
        graph's ``record:``) into.  ``realtime`` keeps ticks on the wall clock at
        ``tick_duration``; ``speed`` (implies realtime) at ``speed`` times real time.
        Falling behind is warned about once; ``self.pacer`` holds the lag numbers,
        which also go into the recording's ``meta.json`` (``realtime``).  Returns the
        number of ticks run.  Raises RunError if a module raises (the recording stays
        readable up to the tick before) and Stopped on SIGINT/SIGTERM.

        ``controller`` (e.g. the live page's bridge, ikaros_py/view) steers the run from
        between batches of ticks: ``controller.next_batch(runtime, n)`` returns how many
        ticks to run next (it may wait while paused, and paces real time itself); 0
        ends the run, marked ``stopped`` with ``controller.stop_reason``.

        One Runtime runs in one thread at a time: a second ``run`` or ``step`` while this one
        goes on raises RuntimeError (before it touches anything).

        ``checkpoint_every`` N: every N ticks (clock ticks that are multiples of N) the state
        is written into the record directory as ``checkpoint-TICK.npz`` (atomically; the last
        two kept), what ``ikaros-py run --resume`` continues from.  ``append_at``: continue
        the recording in ``record`` from that many ticks (a resumed run).  ``run_info``: how
        the run was started, kept in meta.json (``run``) for ``--resume``.  ``final_state``
        PREFIX: after the last tick (a run not stopped by its controller), the state is saved into
        the record directory as ``PREFIX-TICK.npz`` (``save_state_in_record_dir``), before the
        recording is closed (a sweep's ``save_state``).
        """
        with self._exclusive("run"):
            return self._run(ticks, record, signals, progress, realtime, check_finite, overwrite, speed,
                             controller, checkpoint_every, append_at, run_info, final_state)

    def _run(self, ticks, record, signals, progress, realtime, check_finite, overwrite, speed, controller,
             checkpoint_every, append_at, run_info, final_state=None):
        ticks = self.graph.ticks if ticks is None else ticks
        if ticks is not None and not (is_integer(ticks) and 0 < ticks < 2**63):
            raise GraphError(f"ticks must be a positive integer, got {shown(ticks)}", "--ticks")
        if final_state is not None and (record is None or not isinstance(final_state, str) or not final_state):
            raise GraphError("the final state is saved into the record directory: give --record DIR and a "
                             f"file prefix, got {shown(final_state)}", "final_state")
        if getattr(self.executor, "failed", None) is not None:
            raise self.executor.refusal()        # before a recorder would replace an earlier recording
        self._warn_short_sources(ticks)
        realtime = (realtime or speed is not None) and controller is None   # a controller paces itself
        pacer = self.pacer = Pacer(self.clock.dt, 1.0 if speed is None else speed, self.clock.tick) \
            if realtime else None
        recorder = None
        if record is not None:
            names = self.match_signals(self.graph.record if signals is None else signals)
            places = {n: self.graph.instances[n.rpartition(".")[0]].where for n in names}
            meta = self._meta()
            if run_info is not None:
                meta["run"] = _jsonable(run_info)
            if self.loaded_state is not None:
                meta["loaded_state"] = self.loaded_state
            recorder = RecordingWriter(record, {n: self.built.outputs[n] for n in names},
                                       meta, overwrite=overwrite, places=places, append_at=append_at)
        self.recorder = recorder
        self.clock.record_dir = None if record is None else str(record)
        if checkpoint_every is not None:
            if not (is_integer(checkpoint_every) and 0 < checkpoint_every < 2**63):
                raise GraphError(f"--checkpoint-every must be a positive integer, got {shown(checkpoint_every)}",
                                 "--checkpoint-every")
            if recorder is None:
                raise GraphError("--checkpoint-every writes into the record directory: give --record DIR",
                                 "--checkpoint-every")
        bar = _progress(ticks) if progress else None
        start_tick, t0 = self.clock.tick, time.perf_counter()
        status, reason = "complete", None
        close_failure = None
        old_term = _install_sigterm()
        if pacer is not None:
            pacer.start()
        try:
            remaining = ticks
            while remaining is None or remaining > 0:
                n = HOUSEKEEPING_TICKS if remaining is None else min(remaining, HOUSEKEEPING_TICKS)
                if controller is not None:
                    n = controller.next_batch(self, n if not check_finite else 1)
                    if n == 0:
                        status, reason = "stopped", controller.stop_reason
                        break
                elif realtime or check_finite:
                    n = 1      # pacing and NaN checks are per tick
                if checkpoint_every is not None:
                    n = min(n, checkpoint_every - self.clock.tick % checkpoint_every)   # stop at the next one
                done = self._step(n, recorder)
                if checkpoint_every is not None and done and self.clock.tick % checkpoint_every == 0:
                    self._checkpoint(recorder)
                if check_finite:
                    self._check_finite()
                if remaining is not None:
                    remaining -= done
                if bar is not None:
                    if pacer is not None:
                        bar.set_postfix_str(pacer.status(), refresh=False)
                    bar.update(done)
                if self.clock.stop_reason is not None:
                    reason = self.clock.stop_reason
                    break
                if pacer is not None:
                    pacer.after_tick(self.clock.tick - start_tick)
            check_rebinding = getattr(self.executor, "check_rebinding", None)
            if check_rebinding is not None:
                check_rebinding()                # the last batch too: "complete" never covers a frozen output
            if final_state is not None and status == "complete":
                self.save_state_in_record_dir(final_state)
        except KeyboardInterrupt:
            status, reason = "incomplete", "stopped by SIGINT"
            raise Stopped("SIGINT", 130) from None
        except BaseException as exc:   # RunError, Stopped, a GraphError found at the first tick
            status, reason = "incomplete", str(exc)
            raise
        finally:
            _restore_sigterm(old_term)
            if bar is not None:
                bar.close()
            if recorder is not None:
                ran = self.clock.tick - (start_tick if append_at is None else recorder.meta.get("start_tick", 0))
                elapsed = time.perf_counter() - t0
                extra = {"realtime": pacer.report()} if pacer is not None else {}
                try:
                    recorder.close(status, reason, ticks_run=ran, seconds=round(elapsed, 3), **extra)
                except OSError as exc:   # the disk is full, the directory vanished: what was flushed stays
                    close_failure = exc
        if close_failure is not None:    # only when the run itself went well: its own error comes first
            tick = self.clock.tick
            raise RunError(f"recording failed at the end of the run (tick {tick}): "
                           f"{close_failure.strerror or close_failure}", None, tick) from close_failure
        return self.clock.tick - start_tick

    def _warn_short_sources(self, ticks):
        """Say before the first tick that a source's data ends before the run would (it then
        ends the run, as a video file does)."""
        if ticks is None:
            return
        for name, mod in self.built.modules.items():
            left = mod.available_ticks()
            if left is not None and left < ticks:
                place = str(self.graph.instances[name].where)
                where = f"{place}: " if place else ""
                warnings.warn(f"{where}module '{name}' ({type(mod).__name__}) has data for {left} ticks, fewer "
                              f"than the {ticks} this run asks for: the run ends after {left}",
                              RuntimeWarning, stacklevel=3)

    def _check_finite(self):
        """Report the first output (in tick order) holding NaN or Inf after this tick."""
        tick = self.clock.tick - 1
        for name, arr in self.built.outputs.items():
            if arr.dtype.kind in "fc" and not np.isfinite(arr).all():
                inst = name.rpartition(".")[0]
                cls = type(self.built.modules[inst]).__name__
                raise RunError(f"output '{name}' of module '{inst}' ({cls}) holds a non-finite value "
                               f"(NaN or Inf) after tick {tick}", inst, tick)

    def _meta(self) -> dict:
        from .view.describe import recorded_description
        classes = {type(m) for m in self.built.modules.values()}
        versions = distribution_versions({__name__.partition(".")[0]} | {c.__module__.partition(".")[0] for c in classes})
        return {"graph": self.graph.path, "sources": self.graph.sources, "seed": self.seed,
                "tick_duration": self.graph.tick_duration, "start_tick": self.clock.tick,
                "params": self.graph.describe_params(), "graph_params": _jsonable(self.graph.params),
                "views": self.graph.views,
                "description": recorded_description(self.graph),     # what `view` shows: data, no plugins
                "python": sys.version.split()[0], "versions": versions}

    def close(self, on_error: str = "raise") -> None:
        """Call every module's close() once (files, devices).

        Every module is closed even if one's close() raises; the first failure is then
        raised as a RunError naming the module (``on_error="warn"``: a warning instead,
        for closing after a run that already failed)."""
        if self._closed:
            return
        self._closed = True
        failures = []
        for mod in self.built.modules.values():
            try:
                mod.close()
            except BaseException as exc:
                if isinstance(exc, KeyboardInterrupt):    # Ctrl-C keeps its meaning; the rest is theirs
                    raise
                failures.append(f"module '{mod.name}' ({type(mod).__name__}) raised in close(): "
                                f"{describe_exception(exc)}")
        if failures and on_error == "warn":
            for text in failures:
                warnings.warn(text, RuntimeWarning, stacklevel=2)
        elif failures:
            more = f" (and {len(failures) - 1} more)" if len(failures) > 1 else ""
            raise RunError(failures[0] + more)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def distribution_versions(packages) -> dict[str, str]:
    """Versions of the distributions that provide the top-level import ``packages``
    (the kernel's and those of the module classes used) and of their direct
    requirements (not extras): what a recording needs to be reproduced.  A plugin
    file belongs to no distribution (its content hash is in ``sources``)."""
    providers = _packages_distributions()
    versions: dict[str, str] = {}
    for name in sorted({d for p in packages for d in providers.get(p, ())}):
        dist = metadata.distribution(name)
        versions[dist.metadata["Name"]] = dist.version
        for req in dist.requires or ():
            if "extra ==" in req:
                continue
            try:
                dep = metadata.distribution(re.split(r"[\s;<>=!~\[(]", req, maxsplit=1)[0])
            except metadata.PackageNotFoundError:
                continue
            versions[dep.metadata["Name"]] = dep.version
    return dict(sorted(versions.items()))


@functools.lru_cache(maxsize=1)
def _packages_distributions():
    return metadata.packages_distributions()     # ~50 ms: scans every installed distribution once


def _jsonable(v):
    from .recording import jsonable
    return jsonable(v)


def _progress(total):
    from tqdm import tqdm
    return tqdm(total=total, unit="tick", file=sys.stderr, dynamic_ncols=True, mininterval=0.5,
                leave=False)


def _raise_sigterm(signum, frame):
    raise Stopped("SIGTERM", 143)


def _install_sigterm():
    try:
        return signal.signal(signal.SIGTERM, _raise_sigterm)
    except ValueError:  # not the main thread (e.g. a Dask worker): leave signals alone
        return None


def _restore_sigterm(old):
    if old is not None:
        try:
            signal.signal(signal.SIGTERM, old)
        except ValueError:
            pass
