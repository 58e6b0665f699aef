"""The scheduler: runs a built network tick by tick.

One tick is one straight walk:

1. call every module's bound ``tick`` in topological order (delay-0 inputs are
   views of their sources, so nothing is copied);
2. copy delayed values: each delayed input's buffer gets the value its source had
   ``delay - 1`` ticks ago (one array copy per delayed connection), then push the
   source's current value into its ring (only for delays ≥ 2);
3. advance the clock; the recorder copies the recorded outputs into its chunk.

Delayed values before the start are zero, so a delay-1 value produced at tick t
is seen at t+1 (as in Ikaros).
"""
from __future__ import annotations

import fnmatch
import functools
import re
import signal
import sys
import time
import warnings
from importlib import metadata

import numpy as np

from .build import Network, build, init_modules
from .errors import GraphError, RunError, Stopped
from .graph.model import Graph
from .pacing import Pacer
from .recording import RecordingWriter

HOUSEKEEPING_TICKS = 256   # progress, stop and rebinding checks happen this often


class Runtime:
    """A built, runnable graph.

    >>> rt = Runtime(load_graph("graphs/demo.yaml"), seed=0)
    >>> rt.run(100, record="runs/demo")
    >>> rt["acc.y"]           # the live output array (read-only view)
    """

    def __init__(self, graph: Graph, seed: int = 0):
        self.graph = graph
        self.seed = int(seed)
        self.net: Network = build(graph, self.seed)
        self._ticks = []
        for name, mod in self.net.modules.items():
            if name in self.net.gathers:     # stack a multiple input's sources just before it runs
                self._ticks.append(_Gather(self.net.gathers[name]).tick)
            self._ticks.append(mod.tick)
        self._plan = self._delay_plan()
        self._rebind_checked = False
        self.clock = self.net.clock
        self.recorder: RecordingWriter | None = None
        self.pacer: Pacer | None = None      # the last run's pacing numbers (realtime runs)
        self._closed = False
        init_modules(self.net)

    # -- inspection ---------------------------------------------------------------------
    @property
    def tick_index(self) -> int:
        return self.clock.tick

    @property
    def order(self) -> list[str]:
        return self.net.order

    @property
    def outputs(self) -> dict[str, np.ndarray]:
        return self.net.outputs

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            view = self.net.outputs[name].view()
        except KeyError:
            from .errors import did_you_mean
            raise KeyError(f"no output '{name}'{did_you_mean(name, self.net.outputs)}") from None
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
            hits = [n for n in self.net.outputs if fnmatch.fnmatchcase(n, pattern)]
            if not hits:
                loc = f"{where}: " if where is not None and str(where) else ""
                warnings.warn(f"{loc}record pattern '{pattern}' matches no output", RuntimeWarning, stacklevel=2)
            chosen.extend(h for h in hits if h not in chosen)
        return chosen

    # -- the tick loop --------------------------------------------------------------------
    def _delay_plan(self):
        """Flat (buffer, source) pairs for delay 1; ring entries for deeper delays."""
        direct, rings = [], []
        for line in self.net.delay_lines:
            direct += [(buf, line.source) for buf, d in line.targets if d == 1]
            if line.ring is not None:
                rings.append([line.source, line.ring, [(buf, d - 1) for buf, d in line.targets if d >= 2], 0])
        self._direct, self._rings = direct, rings
        return direct or rings

    def _copy_delayed(self):
        copyto = np.copyto
        for dst, src in self._direct:
            copyto(dst, src)
        for entry in self._rings:
            source, ring, aged, pos = entry
            n = ring.shape[0]
            for dst, age in aged:
                copyto(dst, ring[(pos - age) % n, ...])
            copyto(ring[pos, ...], source)
            entry[3] = (pos + 1) % n

    def step(self) -> None:
        """Run exactly one tick."""
        self._run_ticks(1, None)

    def _run_ticks(self, n: int, recorder) -> int:
        """Run up to n ticks; returns how many ran (fewer if a module requested stop)."""
        ticks, clock = self._ticks, self.clock
        copy_delayed = self._copy_delayed if self._plan else None
        capture = recorder.capture if recorder is not None else None
        done = 0
        try:
            for _ in range(n):
                for f in ticks:
                    f()
                if copy_delayed is not None:
                    copy_delayed()
                clock.tick += 1
                done += 1
                if capture is not None:
                    capture()
                if clock.stop_reason is not None:
                    break
                if not self._rebind_checked:
                    self._check_rebinding()
        except (GraphError, RunError, Stopped, KeyboardInterrupt):
            raise
        except OSError as exc:
            if recorder is not None and _from_recorder(exc.__traceback__):
                raise RunError(f"recording failed at tick {clock.tick}: {exc}", None, clock.tick) from exc
            raise self._module_error(exc) from exc
        except Exception as exc:
            raise self._module_error(exc) from exc
        return done

    def _module_error(self, exc: BaseException) -> RunError:
        mod = _module_in_traceback(exc.__traceback__, self.net.modules.values())
        tick = self.clock.tick
        who = f"module '{mod.name}' ({type(mod).__name__})" if mod else "a module"
        return RunError(f"{who} raised at tick {tick}: {type(exc).__name__}: {exc}",
                        mod.name if mod else None, tick)

    def _check_rebinding(self):
        """Outputs must be written in place; rebinding breaks every connection to them."""
        self._rebind_checked = True
        for name, mod in self.net.modules.items():
            for oname, decl in type(mod).outputs.items():
                arr = self.net.outputs[f"{name}.{oname}"]
                if mod.__dict__.get(decl.attr) is not arr:
                    tick, a = self.clock.tick - 1, decl.attr
                    raise RunError(
                        f"module '{name}' ({type(mod).__name__}) replaced its output array '{oname}' at tick "
                        f"{tick} instead of writing into it; write in place, e.g. self.{a}[...] = value "
                        f"or np.add(a, b, out=self.{a})", name, tick)

    def run(self, ticks: int | None = None, record=None, signals=None, progress: bool = False,
            realtime: bool = False, check_finite: bool = False, overwrite: bool = False,
            speed: float | None = None) -> int:
        """Run ``ticks`` ticks (default: the graph's ``ticks``; None = until a module stops it).

        ``record`` is a directory to stream ``signals`` (glob patterns; default the
        graph's ``record:``) into.  ``realtime`` keeps ticks on the wall clock at
        ``tick_duration``; ``speed`` (implies realtime) at ``speed`` times real time.
        Falling behind is warned about once; ``self.pacer`` holds the lag numbers,
        which also go into the recording's ``meta.json`` (``realtime``).  Returns the
        number of ticks run.  Raises RunError if a module raises (the recording stays
        readable up to the tick before) and Stopped on SIGINT/SIGTERM.
        """
        ticks = self.graph.ticks if ticks is None else ticks
        if ticks is not None and (isinstance(ticks, bool) or not isinstance(ticks, int) or ticks <= 0):
            raise GraphError(f"ticks must be a positive integer, got {ticks!r}", "--ticks")
        realtime = realtime or speed is not None
        pacer = self.pacer = Pacer(self.clock.dt, 1.0 if speed is None else speed, self.clock.tick) \
            if realtime else None
        recorder = None
        if record is not None:
            names = self.match_signals(self.graph.record if signals is None else signals)
            recorder = RecordingWriter(record, {n: self.net.outputs[n] for n in names},
                                       self._meta(), overwrite=overwrite)
        self.recorder = recorder
        self.clock.record_dir = None if record is None else str(record)
        bar = _progress(ticks) if progress else None
        start_tick, t0 = self.clock.tick, time.perf_counter()
        status, reason = "complete", None
        old_term = _install_sigterm()
        if pacer is not None:
            pacer.start()
        try:
            remaining = ticks
            while remaining is None or remaining > 0:
                n = HOUSEKEEPING_TICKS if remaining is None else min(remaining, HOUSEKEEPING_TICKS)
                if realtime or check_finite:
                    n = 1      # pacing and NaN checks are per tick
                done = self._run_ticks(n, recorder)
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
                ran = self.clock.tick - start_tick
                elapsed = time.perf_counter() - t0
                extra = {"realtime": pacer.report()} if pacer is not None else {}
                try:
                    recorder.close(status, reason, ticks_run=ran, seconds=round(elapsed, 3), **extra)
                except OSError:
                    pass  # the directory vanished or the disk is full: what was flushed stays
        return self.clock.tick - start_tick

    def _check_finite(self):
        """Report the first output (in tick order) holding NaN or Inf after this tick."""
        tick = self.clock.tick - 1
        for name, arr in self.net.outputs.items():
            if arr.dtype.kind in "fc" and not np.isfinite(arr).all():
                inst = name.rpartition(".")[0]
                cls = type(self.net.modules[inst]).__name__
                raise RunError(f"output '{name}' of module '{inst}' ({cls}) holds a non-finite value "
                               f"(NaN or Inf) after tick {tick}", inst, tick)

    def _meta(self) -> dict:
        classes = {type(m) for m in self.net.modules.values()}
        versions = distribution_versions({__name__.partition(".")[0]} | {c.__module__.partition(".")[0] for c in classes})
        return {"graph": self.graph.path, "sources": self.graph.sources, "seed": self.seed,
                "tick_duration": self.graph.tick_duration, "start_tick": self.clock.tick,
                "params": self.graph.describe_params(), "graph_params": _jsonable(self.graph.params),
                "python": sys.version.split()[0], "versions": versions}

    def close(self) -> None:
        """Call every module's close() once (files, devices)."""
        if self._closed:
            return
        self._closed = True
        for mod in self.net.modules.values():
            mod.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _Gather:
    """Copies the sources of a multiple input into its stack (one copy per connection)."""

    def __init__(self, pairs):
        self.pairs = pairs

    def tick(self):
        copyto = np.copyto
        for dst, src in self.pairs:
            copyto(dst, src)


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


def _module_in_traceback(tb, modules):
    """The module whose method raised: the first frame below the tick loop with a
    ``self`` that is one of our modules (free: costs nothing on the hot path)."""
    ids = {id(m): m for m in modules}
    while tb is not None:
        obj = tb.tb_frame.f_locals.get("self")
        if obj is not None and id(obj) in ids:
            return ids[id(obj)]
        tb = tb.tb_next
    return None


def _from_recorder(tb) -> bool:
    """Whether the exception passed through the recording module's code."""
    from . import recording
    namespace = vars(recording)
    while tb is not None:
        if tb.tb_frame.f_globals is namespace:
            return True
        tb = tb.tb_next
    return False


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
