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

import numpy as np

from .errors import GraphError
from .graph.model import ConnectionSpec, Graph, InstanceSpec, Where
from .module import Module, Output
from .parameters import ConversionError
from .runtime import Runtime


def _feed_class(example: np.ndarray) -> type:
    shape, dtype = tuple(example.shape), example.dtype

    class Feed(Module):
        """Holds a value the test writes (see ModuleHarness)."""

        y = Output(shape=shape, dtype=dtype)

        def tick(self):
            pass

    return Feed


class ModuleHarness:
    def __init__(self, cls: type, params: dict | None = None, inputs: dict | None = None,
                 seed: int = 0, tick_duration: float = 1.0, name: str = "m"):
        where = Where("<harness>", None)
        values = {}
        for pname, decl in cls.parameters.items():
            if params and pname in params:
                try:
                    values[pname] = decl.convert(params[pname])
                except ConversionError as exc:       # as the loader reports it
                    raise GraphError(f"module '{name}' ({cls.__name__}): parameter '{pname}' {exc}",
                                     where.file) from None
            elif decl.required:
                raise ValueError(f"parameter '{pname}' of {cls.__name__} is required")
            else:
                values[pname] = decl.default
        unknown = set(params or {}) - set(cls.parameters)
        if unknown:
            raise ValueError(f"{cls.__name__} has no parameters {sorted(unknown)}")
        instances, connections = {}, []
        for iname, example in (inputs or {}).items():
            if iname not in cls.inputs:
                raise ValueError(f"{cls.__name__} has no input '{iname}'")
            feed = f"feed_{iname}"
            instances[feed] = InstanceSpec(feed, _feed_class(np.asarray(example)), {}, where)
            connections.append(ConnectionSpec(feed, "y", name, iname, 0, where))
        instances[name] = InstanceSpec(name, cls, values, where)
        graph = Graph(path="<harness>", instances=instances, connections=connections, groups={},
                      record=[], params={}, ticks=None, tick_duration=tick_duration, sources={})
        self.runtime = Runtime(graph, seed=seed)
        self.module = self.runtime.built.modules[name]
        self._name = name
        self._feeds = {i: self.runtime.built.outputs[f"feed_{i}.y"] for i in (inputs or {})}
        for iname, example in (inputs or {}).items():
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
