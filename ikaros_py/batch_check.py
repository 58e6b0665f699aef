"""``ikaros-py check``'s comparison of a class's ``batch_tick`` with its ``tick``.

As gymnasium's ``check_env`` runs an env against its contract, this runs the batched
path against the plain one, which is the reference: N instances of the class
(N = max(4, 2 * ``batch_min_instances``), so that a class batching from a threshold is
batched), each with the parameters ``cls.check_params(rng, i)`` gives, fed every tick
with the values ``cls.check_inputs`` generates (default: random floats in [0, 1) of the
declared shapes, one source for all), are built twice into one graph and run for T
ticks, once by the serial executor and once by the batched one, on the same values.
After every tick every output of every instance and every declared ``State`` attribute
must be the same bit for bit; the first difference is reported with its output (or
attribute), instance and tick.
"""
from __future__ import annotations

import numpy as np

from .errors import GraphError, RunError, describe_exception

__all__ = ["check_batch", "BATCH_TICKS"]

BATCH_TICKS = 20      # ticks of each run (after the first, batch_tick's function is in use)


def instance_count(cls) -> int:
    """How many instances the check builds: enough that a class batching from
    ``batch_min_instances`` on is batched, and a second group can form."""
    return max(4, 2 * int(cls.batch_min_instances))


def _default_inputs(cls, rng, index):
    """Random floats in [0, 1) (integers 0..3, booleans) of the declared shapes, every input
    shared (``index`` None) and none per instance; open dimensions as the smoke run's."""
    if index is not None:
        return {}
    from .checker import _feed, _varied
    return _varied(_feed(cls), int(rng.integers(1 << 31)))


def _inputs(cls, rng, index) -> dict:
    values = cls.check_inputs(rng, index)
    if values is None:
        values = _default_inputs(cls, rng, index)
    if not isinstance(values, dict) or any(k not in cls.inputs for k in values):
        raise TypeError(f"{cls.__name__}.check_inputs(rng, {index!r}) must give a dict of input names to arrays, "
                        f"got {values!r}")
    return {k: np.asarray(v) for k, v in values.items()}


def _graph(cls, params, shared, own):
    """One graph: a feed per shared input, one per instance's own inputs, N instances m0..."""
    from .graph.loader import load_graph
    from .testing import _feed_class
    feeds, modules, connections = [], {}, []

    def feed(name, example):
        f = _feed_class(name, example)
        feeds.append(f)
        modules[name] = {"class": f.__name__}
        return f"{name}.y"

    for port, example in shared.items():
        source = feed(f"feed_{port}", example)
        connections += [{"from": source, "to": f"m{i}.{port}"} for i in range(len(params))]
    for i, values in enumerate(own):
        for port, example in values.items():
            connections.append({"from": feed(f"feed{i}_{port}", example), "to": f"m{i}.{port}"})
    for i, p in enumerate(params):
        modules[f"m{i}"] = {"class": cls.__name__, "params": p}
    return load_graph({"plugins": [cls, *feeds], "modules": modules, "connections": connections})


def check_batch(cls, report, ticks: int = BATCH_TICKS) -> None:
    """Compare ``cls.batch_tick`` with ``cls.tick`` (see the module docstring); problems and
    notes go into ``report`` (a checker.ClassReport), ``report.batch_checked`` says it ran."""
    from . import state
    from .batched import BatchedExecutor
    from .executor import SerialExecutor
    from .module import declared_state
    from .runtime import Runtime

    n = instance_count(cls)
    rng = np.random.default_rng(0)
    try:
        params = [dict(cls.check_params(rng, i)) for i in range(n)]
        feeds = []                                       # per tick: (shared, [own per instance])
        for _ in range(ticks):
            feeds.append((_inputs(cls, rng, None), [_inputs(cls, rng, i) for i in range(n)]))
    except Exception as exc:                             # the class's own generators
        report.problems.append(f"batch check: generating its inputs raised {describe_exception(exc)}")
        return
    shared, own = feeds[0]
    try:
        graph = _graph(cls, params, shared, own)
        runs = {"tick": Runtime(graph, seed=0, executor=SerialExecutor),
                "batch_tick": Runtime(graph, seed=0, executor=BatchedExecutor)}
    except GraphError as exc:
        report.notes.append(f"batch_tick not checked: {n} instances on its check inputs do not build: {exc.message}")
        return
    except (Exception, SystemExit) as exc:
        report.problems.append(f"batch check: building {n} instances raised {describe_exception(exc)}")
        return
    serial, batched = runs["tick"], runs["batch_tick"]
    names = [f"m{i}" for i in range(n)]
    declared = set(declared_state(cls))
    try:
        for t, (shared, own) in enumerate(feeds):
            for rt in (serial, batched):
                for port, value in shared.items():
                    rt.built.outputs[f"feed_{port}.y"][...] = value
                for i, values in enumerate(own):
                    for port, value in values.items():
                        rt.built.outputs[f"feed{i}_{port}.y"][...] = value
            try:
                serial.step()
            except RunError as exc:
                report.notes.append(f"batch_tick not checked: the plain tick stops on the check inputs: {exc}")
                return
            try:
                batched.step()
            except RunError as exc:
                report.problems.append(f"batch_tick raised where tick did not: {exc}")
                return
            for i, name in enumerate(names):
                for out in cls.outputs:
                    a, b = serial.outputs[f"{name}.{out}"], batched.outputs[f"{name}.{out}"]
                    if a.tobytes() != b.tobytes():
                        report.problems.append(
                            f"batch_tick differs from tick: output '{out}' of instance {i} ({name}) at tick {t}: "
                            f"tick wrote {_shown(a)}, batch_tick {_shown(b)}")
                        return
                if declared:
                    diff = [path for path in state.differences(serial.built.modules[name],
                                                               batched.built.modules[name])
                            if _root(path) in declared]
                    if diff:
                        report.problems.append(f"batch_tick differs from tick: State '{diff[0]}' of instance {i} "
                                               f"({name}) after tick {t}")
                        return
        batches = getattr(batched.executor, "batches", [])
        if not batches:
            report.notes.append(f"batch_tick declined all {n} instances (returned None): nothing compared")
            return
        report.batch_checked = n
    finally:
        for rt in (serial, batched):
            try:
                rt.close()
            except RunError as exc:
                report.problems.append(str(exc))


def _root(path: str) -> str:
    """The attribute a ``state.differences`` path starts at (``_seen[1]`` -> ``_seen``)."""
    for i, ch in enumerate(path):
        if ch in "[.":
            return path[:i]
    return path


def _shown(a: np.ndarray) -> str:
    return np.array2string(np.asarray(a).ravel(), precision=17, threshold=12)
