"""Executors: what runs a built graph tick by tick.

:class:`SerialExecutor` is the reference: one thread, one straight walk per tick:

1. for each module in tick order: gather its multiple inputs (one copy per
   connection into the input's stack), then call its bound ``tick`` (delay-0 inputs
   are views of their sources, so nothing else is copied);
2. copy delayed values: each delayed input's buffer gets the value its source had
   ``delay - 1`` ticks ago (one array copy per delayed connection), then push the
   source's current value into its ring (only for delays >= 2);
3. advance the clock, then call ``after_tick`` (the recorder's capture) if given.

Delayed values before the start are zero, so a delay-1 value produced at tick t is
seen at t+1 (as in Ikaros).

The interface another executor (batched, threaded, compiled) provides:
``step(n, after_tick=None) -> ticks run``, ``order`` (instance names in tick
order), ``outputs`` (full output name -> array), ``buffers`` (the delay buffers,
(buffer, source, delay) triples) and ``clock``.  The executor owns the module
contract inside the loop:

- an exception in a module (``sys.exit()`` included) becomes a :class:`RunError`
  naming it and the tick, even when the exception's own ``str()`` fails;
- an output rebound instead of written in place is caught after the first tick, then
  at the end of a ``step`` call once :data:`REBIND_CHECK_TICKS` ticks have passed since
  the last check, and whenever ``check_rebinding()`` is called (``Runtime.run`` does at
  the end of a run, so a recording never says complete over a frozen output): cheap,
  never per tick;
- an executor whose tick was cut short (a module raised, a rebinding, a signal) is
  *failed*: the modules before the culprit already ran that tick, so running on would
  run them twice.  ``step`` then refuses with a RunError saying so (inspecting outputs
  still works); a new Runtime starts afresh.

An exception raised by ``after_tick`` passes through as it is: it is the caller's, and
the tick it follows was complete.  Recording, progress, pacing, signals and metadata are the
:class:`~ikaros_py.runtime.Runtime`'s.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .build import BuiltGraph
from .errors import RunError, describe_exception, is_foreign_failure
from .flat import flat_view

__all__ = ["SerialExecutor"]

REBIND_CHECK_TICKS = 256    # at most this many ticks between two checks that outputs are not rebound


class SerialExecutor:
    """Runs a :class:`~ikaros_py.build.BuiltGraph` in tick order, in this thread."""

    def __init__(self, built: BuiltGraph):
        self.built = built
        self.clock = built.clock
        self._ticks: list[Callable[[], None]] = []
        for name, mod in built.modules.items():
            if name in built.gathers:     # stack a multiple input's sources just before it runs
                self._ticks.append(_Gather(built.gathers[name]).tick)
            self._ticks.append(mod.tick)
        direct, rings = [], []
        for line in built.delay_lines:
            direct += [(buf, line.source) for buf, d in line.targets if d == 1]
            if line.ring is not None:
                rings.append([line.source, line.ring, [(buf, d - 1) for buf, d in line.targets if d >= 2], 0])
        self._direct, self._rings = direct, rings
        self._direct_views, self._direct_arrays = byte_copies(direct)
        # per ring: its rows' views, the source's, and (buffer view, age) -- all or nothing per ring
        self._ring_views = [_ring_views(entry) for entry in rings]
        self._rebind_checked = False
        self._checked_at = 0                   # clock tick of the last rebinding check
        self.failed: RunError | None = None    # why the last tick was cut short (then step refuses)

    # -- what it runs -----------------------------------------------------------------
    @property
    def order(self) -> list[str]:
        """Instance names in tick order."""
        return self.built.order

    @property
    def outputs(self) -> dict[str, np.ndarray]:
        """Full output name ('inst.port') -> its array (written in place every tick)."""
        return self.built.outputs

    @property
    def buffers(self) -> list[tuple[np.ndarray, np.ndarray, int]]:
        """(buffer, source, delay) of every delayed connection: the buffer is what the
        target input views; it holds the source's value from ``delay`` ticks ago."""
        return [(buf, line.source, d) for line in self.built.delay_lines for buf, d in line.targets]

    # -- running --------------------------------------------------------------------------
    def step(self, n: int = 1, after_tick: Callable[[], None] | None = None) -> int:
        """Run up to ``n`` ticks; returns how many ran (fewer if a module requested stop)."""
        if self.failed is not None:
            raise self.refusal()
        ticks, clock = self._ticks, self.clock
        copy_delayed = self._copy_delayed if (self._direct or self._rings) else None
        done = 0
        try:
            for _ in range(n):
                for f in ticks:
                    f()
                if copy_delayed is not None:
                    copy_delayed()
                clock.tick += 1
                done += 1
                if after_tick is not None:
                    after_tick()
                if clock.stop_reason is not None:
                    break
                if not self._rebind_checked:
                    self._rebind_checked = True
                    self.check_rebinding(mark=False)     # the regular checks keep their 256-tick rhythm
            if clock.tick - self._checked_at >= REBIND_CHECK_TICKS:
                self.check_rebinding()
        except BaseException as exc:
            if after_tick is not None and _passed_through(exc.__traceback__, after_tick):
                raise                             # the caller's, after a complete tick
            error = exc if isinstance(exc, RunError) else \
                self.module_error(exc) if is_foreign_failure(exc) else None   # any BaseException but Ctrl-C
            self.failed = error or RunError(describe_exception(exc), None, clock.tick)   # a signal, a GraphError
            if error is None or error is exc:
                raise
            raise error from exc
        return done

    def refusal(self) -> RunError:
        """The error a failed executor's ``step`` raises."""
        f = self.failed
        return RunError(f"this run cannot go on: tick {f.tick} was cut short ({f}); the modules before the "
                        "failure already ran that tick, so a further step would run them twice. Build a new "
                        "Runtime to run again", f.instance, f.tick)

    def _copy_delayed(self):
        copyto = np.copyto
        for dst, src in self._direct_views:
            dst[:] = src
        for dst, src in self._direct_arrays:
            copyto(dst, src)
        for entry, views in zip(self._rings, self._ring_views):
            source, ring, aged, pos = entry
            n = ring.shape[0]
            if views is not None:
                rows, src, aged_views = views
                for dst, age in aged_views:
                    dst[:] = rows[(pos - age) % n]
                rows[pos][:] = src
            else:
                for dst, age in aged:
                    copyto(dst, ring[(pos - age) % n, ...])
                copyto(ring[pos, ...], source)
            entry[3] = (pos + 1) % n

    # -- state (ikaros_py/state.py) ------------------------------------------------------
    def delay_state(self) -> list[tuple[list[np.ndarray], np.ndarray | None]]:
        """Per delay line (``built.delay_lines`` order): its buffers, and its ring of past
        values in age order (row 0 the oldest), whatever slot this executor writes next."""
        pos = {id(entry[1]): entry[3] for entry in self._rings}
        out = []
        for line in self.built.delay_lines:
            ring = None
            if line.ring is not None:
                ring = np.roll(line.ring, -pos[id(line.ring)], axis=0)
            out.append(([buf for buf, _ in line.targets], ring))
        return out

    def load_delay_state(self, rings: list) -> None:
        """Put rings in age order (as ``delay_state`` gives them) back, in place; the
        buffers the caller copies itself."""
        pos = {id(entry[1]): entry[3] for entry in self._rings}
        for line, ring in zip(self.built.delay_lines, rings):
            if line.ring is not None:
                np.copyto(line.ring, np.roll(ring, pos[id(line.ring)], axis=0))

    # -- the module contract ------------------------------------------------------------
    def module_error(self, exc: BaseException) -> RunError:
        """A RunError naming the module whose code raised ``exc`` and the tick."""
        mod = _module_in_traceback(exc.__traceback__, self.built.modules.values())
        tick = self.clock.tick
        who = f"module '{mod.name}' ({type(mod).__name__})" if mod else "a module"
        hint = " (end a run with self.request_stop(reason))" if isinstance(exc, SystemExit) else ""
        return RunError(f"{who} raised at tick {tick}: {describe_exception(exc)}{hint}",
                        mod.name if mod else None, tick)

    def check_rebinding(self, mark: bool = True) -> None:
        """Outputs must be written in place; rebinding breaks every connection to them
        (their readers see the old array, frozen).  Raises RunError, and the executor is
        failed, if a module's output attribute is no longer the array allocated for it.
        ``mark``: count this as the last regular check."""
        since, tick = self._checked_at, self.clock.tick - 1
        if mark:
            self._checked_at = self.clock.tick
        for name, mod in self.built.modules.items():
            for oname, decl in type(mod).outputs.items():
                arr = self.built.outputs[f"{name}.{oname}"]
                if mod.__dict__.get(decl.attr) is not arr:
                    a = decl.attr
                    when = f"at tick {tick}" if since >= tick else f"between ticks {since} and {tick}"
                    self.failed = RunError(
                        f"module '{name}' ({type(mod).__name__}) replaced its output array '{oname}' {when} "
                        f"instead of writing into it (what reads it saw a frozen value since); write in place, "
                        f"e.g. self.{a}[...] = value or np.add(a, b, out=self.{a})", name, tick)
                    raise self.failed


class _Gather:
    """Copies the sources of a multiple input into its stack (one copy per connection),
    and an Ikaros-ranged input's parts: (dst, src) view pairs, or callables (build.IndexCopy)
    for index patterns no view expresses."""

    def __init__(self, pairs):
        self.views, self.pairs = byte_copies([p for p in pairs if isinstance(p, tuple)])
        self.calls = [p for p in pairs if not isinstance(p, tuple)]

    def tick(self):
        for dst, src in self.views:
            dst[:] = src
        copyto = np.copyto
        for dst, src in self.pairs:
            copyto(dst, src)
        for call in self.calls:
            call()


def _view(array):
    """A flat memoryview of ``array`` for a byte copy, or None (a dtype or layout it cannot take)."""
    try:
        return flat_view(array)
    except ValueError:
        return None


def _byte_pair(dst, src):
    """(dst view, src view) when ``np.copyto(dst, src)`` is a plain byte copy (one dtype, one
    shape, both C-contiguous, dst writable), else None."""
    if dst.dtype != src.dtype or dst.shape != src.shape:
        return None
    dv, sv = _view(dst), _view(src)
    return None if dv is None or sv is None or dv.readonly else (dv, sv)


def byte_copies(pairs) -> tuple[list, list]:
    """``(dst, src)`` array pairs split into (memoryview pairs, array pairs).  Where both arrays
    have one dtype and are C-contiguous, ``dst_view[:] = src_view`` copies the same bytes as
    ``np.copyto`` at a fraction of its cost on small arrays (~50 against ~350 ns: the
    connections between small modules are copied every tick); any other pair (a cast, strides)
    keeps ``np.copyto``."""
    views, arrays = [], []
    for dst, src in pairs:
        pair = _byte_pair(dst, src)
        (views if pair is not None else arrays).append(pair or (dst, src))
    return views, arrays


def _ring_views(entry):
    """(row views, source view, [(buffer view, age)]) of a ring of past values, or None when
    any of them cannot be a byte copy (then the ring is copied with np.copyto)."""
    source, ring, aged, _ = entry
    rows = [_view(ring[k, ...]) for k in range(ring.shape[0])]
    into = _byte_pair(ring[0, ...], source)                       # source -> a row
    out = [(_byte_pair(buf, ring[0, ...]), age) for buf, age in aged]   # a row -> each buffer
    if into is None or any(r is None for r in rows) or any(p is None for p, _ in out):
        return None
    return rows, into[1], [(p[0], age) for p, age in out]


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


def _passed_through(tb, fn) -> bool:
    """Whether the traceback passes through the code of ``fn`` (a function or bound method)."""
    code = getattr(getattr(fn, "__func__", fn), "__code__", None)
    while tb is not None:
        if tb.tb_frame.f_code is code:
            return True
        tb = tb.tb_next
    return False
