"""Run one module class outside a graph file: for unit tests of modules and plugins.

    h = ModuleHarness(ColorTracker, params={"target_rgb": [255, 0, 0]},
                      inputs={"image": np.zeros((480, 640, 3), np.uint8)})
    h.step(image=frame)          # copy values into the inputs, run one tick
    h["position"]                # the module's output array

Each input is fed by a hidden source module whose output has the shape and dtype
of the example array given; ``step`` copies new values into it, then ticks the
whole (two-module) graph through the ordinary builder and scheduler.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .errors import GraphError, shown
from .graph.loader import NAME_RE, load_graph
from .graph.model import CODE_LABEL
from .module import Module, Output
from .runtime import Runtime

__all__ = ["ModuleHarness"]


def _feed_class(input_name: str, example: np.ndarray) -> type:
    shape, dtype = tuple(example.shape), example.dtype

    class Feed(Module):
        """Holds a value the test writes (see ModuleHarness)."""

        y = Output(shape=shape, dtype=dtype)

        def tick(self):
            pass

    Feed.__name__ = Feed.__qualname__ = f"HarnessFeed_{input_name}"
    return Feed


def _check_arguments(cls, params, inputs, name) -> None:
    """What the harness is given, checked before anything is read from it: a clear TypeError
    for the wrong kind of argument, a GraphError for a name a graph would refuse."""
    if not (isinstance(cls, type) and issubclass(cls, Module)):
        raise TypeError(f"ModuleHarness expects a Module subclass (the class, not an instance or a name), "
                        f"got {shown(cls)}")
    for what, value in (("params", params), ("inputs", inputs)):
        if value is not None and not isinstance(value, Mapping):
            raise TypeError(f"ModuleHarness {what}= expects a mapping of names to values, got {shown(value)}")
    if not isinstance(name, str) or not all(NAME_RE.match(part) for part in name.split(".")):
        raise GraphError(f"ModuleHarness name= must be an instance name (letters, digits and _, groups joined "
                         f"by single dots, e.g. 'scout1.tracker'), got {shown(name)}", CODE_LABEL)


class ModuleHarness:
    """One module class in a graph of its own, its inputs fed from the test.

    ``params`` are the module's parameter values (checked and converted as a graph
    file's are; a bad one is a GraphError), ``inputs`` an example array per input
    (its shape and dtype are the feed's).  The graph goes through ``load_graph`` (a
    mapping, the class in ``plugins:``), the builder and the executor like any other.
    ``module`` is the built instance, ``runtime`` the Runtime, ``h["out"]`` an output.
    """

    def __init__(self, cls: type, params: dict | None = None, inputs: dict | None = None,
                 seed: int = 0, tick_duration: float = 1.0, name: str = "m"):
        _check_arguments(cls, params, inputs, name)
        inputs = {k: np.asarray(v) for k, v in (inputs or {}).items()}
        for iname in inputs:
            if not isinstance(iname, str) or iname not in cls.inputs:
                raise ValueError(f"{cls.__name__} has no input '{iname}'")
        feeds = {iname: _feed_class(iname, example) for iname, example in inputs.items()}
        # a dotted name (a module inside groups): the graph is loaded under its groups' prefix,
        # so the module has its full name, which seeds its rng as in the graph it is from
        prefix, _, local = name.rpartition(".")
        prefix += "." if prefix else ""
        modules = {f"feed_{i}": {"class": f.__name__} for i, f in feeds.items()}
        modules[local] = {"class": cls.__name__, "params": dict(params or {})}
        graph = load_graph({"tick_duration": tick_duration, "plugins": [cls, *feeds.values()],
                            "modules": modules,
                            "connections": [{"from": f"feed_{i}.y", "to": f"{local}.{i}"} for i in feeds]},
                           prefix=prefix)
        self.runtime = Runtime(graph, seed=seed)
        self.module = self.runtime.built.modules[name]
        self._name = name
        self._feeds = {i: self.runtime.built.outputs[f"{prefix}feed_{i}.y"] for i in inputs}
        for iname, example in inputs.items():
            self._feeds[iname][...] = example

    def feed(self, **values) -> "ModuleHarness":
        """Copy values into the inputs without ticking."""
        for iname, value in values.items():
            self._feeds[iname][...] = value
        return self

    def step(self, **values) -> "ModuleHarness":
        """Feed values (if any), then run one tick."""
        self.feed(**values)
        self.runtime.step()
        return self

    def __getitem__(self, output: str) -> np.ndarray:
        return self.runtime[f"{self._name}.{output}"]

    def close(self):
        self.runtime.close()
