"""BatchedExecutor: ticks the instances of a class together where the class offers it.

As Nengo's builder merges identical operators, the description keeps the instances
apart (one VisualFilter per scout, with its own ports and parameters) while this
executor calls one batched tick for all of them, paying Python's per-call costs once
per group instead of once per instance.

A module class opts in by declaring, in its class body, the classmethod
``Module.batch_tick`` stands for (None there: no batched path)::

    @classmethod
    def batch_tick(cls, instances) -> Callable[[], None] | None

and ``batch_min_instances``, from how many instances on one level its batch is faster
(see ikaros_py/module.py; usually the work is done by a separate batch class beside the
plain one, e.g. modules/robots/visual_filter_batch.py).  ``batch_tick`` is called once,
after every ``init``, with two or more initialised instances of that class
(in tick order) that may run at the same moment.  It returns a function that does what
calling each instance's ``tick`` in that order would do (the same outputs, bit for bit,
and the same state), or None when it cannot batch these instances (different parameter
shapes, inputs from different sources ...), and then they run one by one.

Which instances may run together: the delay-0 connections order the modules; a
module's level is the length of the longest delay-0 path into it.  Modules on one level
have no delay-0 path between them, so each level's modules may run in any order once
the levels below have run.  The executor runs level by level; within a level, every
class with a ``batch_tick`` gets one call for all its instances there (multiple inputs
are gathered first), the other modules tick one by one in tick order.  Delayed copies,
the clock, the recorder's capture and the module contract are the serial executor's.

Which executor runs a graph: :func:`choose_executor`, the Runtime's default, takes this
one where some class has at least :func:`min_instances` instances on one level (where its
batch is faster), else the serial one; ``Runtime(graph, executor=...)`` and
``run --executor serial|batched`` force either.  :func:`min_instances` is the class's
``batch_min_instances``, or, for a batch with a one-off cost a process (compiled code) that
is already paid (``batch_ready``), its ``batch_break_even``; :func:`prepare_batches` pays it
for a graph, as a sweep does before forking its runs.  A run known to be longer than
:data:`BATCH_RUN_TICKS` (``choose_executor(built, ticks=...)``, which ``ikaros-py run`` uses)
repays that one-off cost with proportionally fewer instances, down to the break-even.
"""
from __future__ import annotations

import functools
import math
import time
import warnings
from collections import Counter, defaultdict

from .build import BuiltGraph
from .errors import RunError
from .executor import SerialExecutor, _Gather

__all__ = ["BatchedExecutor", "levels", "choose_executor", "batching_wins", "one_call", "batch_groups",
           "share_arrays", "min_instances", "prepare_batches", "BATCH_RUN_TICKS"]

BATCH_RUN_TICKS = 4700
"""The run length (ticks) a class's ``batch_min_instances`` is measured for: a run of the paper's
multi-robot graphs (ten laps of the guards).  The one-off cost is repaid by instances x ticks, so a
run ``k`` times longer needs about ``batch_min_instances / k`` instances (each class on its own: the
classes that batch together share the cost, which makes the rule err toward running serially)."""


def levels(built: BuiltGraph) -> dict[str, int]:
    """Instance -> its level: the longest delay-0 path into it (sources are level 0)."""
    preds = defaultdict(list)
    for c in built.graph.connections:
        if c.delay == 0:
            preds[c.target].append(c.source)
    level: dict[str, int] = {}
    for name in built.modules:           # tick order is a topological order of the delay-0 edges
        level[name] = max((level[p] + 1 for p in preds[name]), default=0)
    return level


_RUN_TICKS = []          # inside BatchedExecutor._plan for a run of known length: that length
SLOW_FIRST_STEP = 3.0    # s: a first step slower than this, with batches not loaded before, is said


def min_instances(cls, ticks: float | None = None) -> int:
    """From how many instances on one level ``cls`` batches: ``batch_break_even`` where its
    one-off cost is paid in this process (``cls.batch_ready()``), else ``batch_min_instances``;
    for a run of ``ticks`` ticks longer than :data:`BATCH_RUN_TICKS`, that many times fewer (as
    many as repay the one-off cost in that run), but never below the break-even (``math.inf``, a
    run without end, as :func:`prepare_batches` plans: the break-even).  A class with
    no one-off cost (no ``batch_break_even``) batches from ``batch_min_instances`` whatever the run."""
    even = getattr(cls, "batch_break_even", None)
    if even is not None and cls.batch_ready():
        return max(2, int(even))
    n = max(2, int(cls.batch_min_instances))
    if ticks is None and _RUN_TICKS:           # planning the batches of a run of known length
        ticks = _RUN_TICKS[-1]
    if even is not None and ticks is not None and ticks > BATCH_RUN_TICKS:
        n = max(2, int(even), min(n, math.ceil(n * BATCH_RUN_TICKS / ticks)))
    return n


def prepare_batches(graph) -> list[str]:
    """Pay, in this process, the one-off cost of the batches ``graph`` would use from their
    break-even (one tick of it, batched so): processes forked after this (a sweep's runs) start
    with the compiled code loaded and batch from ``batch_break_even``.  Returns the names of the
    classes now ready; [] (and nothing built) when no class of the graph has such a batch
    with enough instances.  Never raises: a graph that does not build is the run's to report."""
    counts = Counter(spec.cls for spec in graph.instances.values())
    wanted = [cls for cls, n in counts.items() if getattr(cls, "batch_tick", None) is not None
              and getattr(cls, "batch_break_even", None) is not None and n >= cls.batch_break_even
              and not cls.batch_ready()]
    if not wanted:
        return []
    from .runtime import Runtime
    try:                             # as a run without end: every class batches from its break-even
        rt = Runtime(graph, seed=0, executor=functools.partial(BatchedExecutor, ticks=math.inf))
        try:
            rt.step()
        finally:
            rt.close()
    except Exception:                # the runs report their own errors
        pass
    return [cls.__name__ for cls in wanted if cls.batch_ready()]


def batching_wins(built: BuiltGraph, ticks: int | None = None) -> list[tuple[str, int, int]]:
    """Where batching is faster than ticking one by one: (class name, level, instances) for
    every class declaring ``batch_tick`` with at least :func:`min_instances` instances on one
    level (numbers each class measured for itself; ``ticks``: the run's length when known).
    Empty: run serially."""
    count: dict = defaultdict(int)
    for name, level in levels(built).items():
        cls = type(built.modules[name])
        if getattr(cls, "batch_tick", None) is not None:
            count[cls, level] += 1
    return [(cls.__name__, level, n) for (cls, level), n in count.items() if n >= min_instances(cls, ticks)]


def choose_executor(built: BuiltGraph, ticks: int | None = None) -> SerialExecutor:
    """The default executor (``Runtime(graph)``, ``run --executor auto``): the batched one
    where :func:`batching_wins` finds a class to batch, else the serial one.  Either gives
    the same results bit for bit; this picks the faster.  ``ticks``: how long the run will be,
    when known (``ikaros-py run`` passes ``--ticks`` or the graph's ``ticks``; from Python,
    ``Runtime(graph, executor=functools.partial(choose_executor, ticks=50_000))``): a long
    run batches with fewer instances (:func:`min_instances`)."""
    return BatchedExecutor(built, ticks) if batching_wins(built, ticks) else SerialExecutor(built)


def batch_groups(instances, key, make, min_instances: int):
    """What a ``batch_tick`` usually returns: ``instances`` grouped by ``key(instance)`` (None:
    it cannot batch), each group of at least ``min_instances`` ticked by ``make(group)`` (a
    function), the others one by one; one function for all, or None when no group batches.
    (Instances handed to ``batch_tick`` are independent: any order is tick order's.)"""
    groups: dict = {}
    alone = []
    for m in instances:
        k = key(m)
        if k is None:
            alone.append(m)
        else:
            groups.setdefault(k, []).append(m)
    calls = []
    for group in groups.values():
        if len(group) >= min_instances:
            calls.append(make(group))
        else:
            alone.extend(group)
    if not calls:
        return None
    return one_call(calls + [m.tick for m in alone])


def one_call(calls: list):
    """One function calling ``calls`` in order (the first itself when it is the only one): what a
    ``batch_tick`` returns when it splits its instances into several batches and single ticks."""
    if len(calls) == 1:
        return calls[0]

    def call_all():
        for call in calls:
            call()
    return call_all


def share_arrays(owner, names, arrays: dict) -> None:
    """Rebind each attribute ``names`` of ``owner`` to ``arrays[name]`` (same shape and dtype,
    its values copied in): how a batch class keeps many instances' arrays in one block, each
    instance holding views of its rows (they stay its state: a state file loads into them in
    place)."""
    for name in names:
        mine, into = getattr(owner, name), arrays[name]
        if into.shape != mine.shape or into.dtype != mine.dtype:
            raise ValueError(f"{type(owner).__name__}.{name} must be shared as {mine.dtype} {mine.shape}, got "
                             f"{into.dtype} {into.shape}")
        into[...] = mine
        setattr(owner, name, into)


class _Batch:
    """One batched call standing for several instances (named in errors)."""

    def __init__(self, cls, instances, run):
        self.cls, self.instances, self.run = cls, instances, run

    def tick(self):
        self.run()


class BatchedExecutor(SerialExecutor):
    """A :class:`~ikaros_py.executor.SerialExecutor` whose tick list batches instances of
    classes with ``batch_tick`` (see the module docstring).  ``batches`` lists, after the
    first step, (class name, instance names) of every batched call.  ``ticks``: the run's
    length when known (the classes' ``batch_tick`` then batch from :func:`min_instances` for it)."""

    def __init__(self, built: BuiltGraph, ticks: float | None = None):
        super().__init__(built)
        self._ticks = ticks
        self._planned = False
        self.batches: list[tuple[str, list[str]]] = []

    def step(self, n: int = 1, after_tick=None) -> int:
        if self._planned:
            return super().step(n, after_tick)
        self._plan()                     # modules are initialised after the executor is made
        # compiled batches compile (or load from their cache) on their first call: say so when
        # that made the user wait (a first run after installing: ~10 s for the scouts' three)
        cold = {type(self.built.modules[names[0]]) for _, names in self.batches}
        cold = [cls for cls in cold if getattr(cls, "batch_break_even", None) is not None and not cls.batch_ready()]
        t0 = time.perf_counter()
        done = super().step(n, after_tick)
        took = time.perf_counter() - t0
        if cold and took > SLOW_FIRST_STEP:
            names = ", ".join(sorted(cls.__name__ for cls in cold))
            warnings.warn(f"the first {done} tick(s) took {took:.1f} s: the batched ticks of {names} were compiled "
                          f"(Numba caches them: later runs start in about a second)", RuntimeWarning, stacklevel=2)
        return done

    def _plan(self):
        self._planned = True
        built = self.built
        by_level = defaultdict(list)
        for name, level in levels(built).items():
            by_level[level].append(name)
        ticks = []
        for level in sorted(by_level):
            names = by_level[level]                    # in tick order
            groups = defaultdict(list)
            for name in names:
                cls = type(built.modules[name])
                if getattr(cls, "batch_tick", None) is not None:
                    groups[cls].append(name)
            batched = {}
            for cls, members in groups.items():
                if len(members) < 2:
                    continue
                _RUN_TICKS.append(self._ticks)
                try:
                    run = cls.batch_tick([built.modules[m] for m in members])
                finally:
                    _RUN_TICKS.pop()
                if run is not None:
                    batched[cls] = _Batch(cls, [built.modules[m] for m in members], run)
                    self.batches.append((cls.__name__, members))
            for name in names:                          # gathers first: their sources ran on lower levels
                if name in built.gathers:
                    ticks.append(_Gather(built.gathers[name]).tick)
            done = set()
            for name in names:
                cls = type(built.modules[name])
                if cls in batched:
                    if cls not in done:
                        done.add(cls)
                        ticks.append(batched[cls].tick)
                else:
                    ticks.append(built.modules[name].tick)
        self._ticks = ticks

    def module_error(self, exc: BaseException):
        """As the serial executor's; an exception inside a batched call names its instances."""
        err = super().module_error(exc)
        if err.instance is None:
            tb = exc.__traceback__
            while tb is not None:
                batch = tb.tb_frame.f_locals.get("self")
                if isinstance(batch, _Batch):
                    names = ", ".join(m.name for m in batch.instances)
                    return RunError(f"one of the modules {names} ({batch.cls.__name__}, ticked as a batch) raised "
                                    f"at tick {self.clock.tick}: {type(exc).__name__}: {exc}", None, self.clock.tick)
                tb = tb.tb_next
        return err
