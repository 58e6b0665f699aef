"""Helpers for the .ikg tests: load an .ikg with the probe modules, run it (``ikg`` writes one)."""
from pathlib import Path

import numpy as np

PROBES = str(Path(__file__).with_name("ikaros_probe_modules.py"))


def load(path, **kw):
    from ikaros_py.graph import load_graph
    return load_graph(path, plugins=[PROBES], **kw)


def run(path, ticks=None, **kw):
    """Load and run; returns (graph, runtime, {probe name: [input copies per tick]})."""
    from ikaros_py.runtime import Runtime
    graph = load(path, **kw)
    rt = Runtime(graph)
    seen_cls = next(c for c in (graph.instances[n].cls for n in graph.instances) if hasattr(c, "seen")) \
        if any(hasattr(i.cls, "seen") for i in graph.instances.values()) else None
    n = ticks if ticks is not None else graph.ticks
    if n:
        rt.run(ticks=n)
    seen = {k: [None if v is None else np.array(v) for v in vals]
            for k, vals in (seen_cls.seen.items() if seen_cls else [])}
    return graph, rt, seen
