"""``--replay INSTANCE=RUN_DIR``: a graph description with one instance played from a recording.

A transformation of the checked description, done before the build, so the builder
and runtime stay as they are: the instance is replaced by a ``RecordingSource`` (a
built-in module class, looked up by name like any other) that plays the instance's
*connected* outputs from the recording, under the same name, so every connection
from it, every record pattern and every downstream module's seed stay the same.
Connections into the instance are dropped (what fed it no longer matters).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import GraphError, did_you_mean
from ..parameters import is_integer
from ..plugins import Registry
from ..recording import load_recording
from .model import Graph, InstanceSpec, Where

SOURCE_CLASS = "RecordingSource"


def parse_replay(item: str) -> tuple[str, str]:
    """``INSTANCE=RUN_DIR`` → (instance, run_dir)."""
    name, sep, run_dir = item.partition("=")
    if not sep or not name.strip() or not run_dir.strip():
        raise GraphError("expected INSTANCE=RUN_DIR", f"--replay {item}")
    return name.strip(), run_dir.strip()


def _static_shape(decl, cls, params):
    """An output's declared shape when it needs no inputs (a literal or parameter sizes), else None."""
    rule = decl.shape
    if callable(rule) or rule is None or (isinstance(rule, str) and rule in cls.inputs):
        return None              # a rule, or 'same as input ...': known only once built
    if isinstance(rule, str):
        rule = (rule,)
    elif isinstance(rule, (int, np.integer)):
        rule = (rule,)
    dims = []
    for d in rule:
        value = params.get(d) if isinstance(d, str) else d
        if not is_integer(value):          # a parameter that is not set, or not a size
            return None
        dims.append(int(value))
    return tuple(dims)


def _static_dtype(decl, cls):
    if isinstance(decl.dtype, str) and decl.dtype in cls.inputs:
        return None              # 'same dtype as input ...'
    return np.dtype(decl.dtype)


def replay(graph: Graph, instance: str, run_dir, registry: Registry | None = None) -> Graph:
    """``graph`` with ``instance`` replaced by a RecordingSource playing it from ``run_dir``.

    Raises GraphError (one line, exit 2 in the CLI) for an unknown instance, a recording
    that lacks one of the instance's connected outputs (saying what to record), or one
    whose shapes or dtypes differ from what the instance's class declares.
    """
    label = f"--replay {instance}={run_dir}"     # where every error is located
    inst = graph.instances.get(instance)
    if inst is None:
        what = ("is a group: replay a module inside it" if instance in graph.groups
                else f"names no module of the graph{did_you_mean(instance, graph.instances)}")
        raise GraphError(f"'{instance}' {what}", label)
    conns = [c for c in graph.connections if c.source == instance]
    ports = [p for p in inst.cls.outputs if any(c.output == p for c in conns)]
    if not ports:
        raise GraphError(f"nothing in the graph reads an output of '{instance}', so there is "
                         "nothing to replay", label)
    try:
        rec = load_recording(run_dir)
    except GraphError as exc:
        raise GraphError(exc.message, label) from None
    names = [f"{instance}.{p}" for p in ports]
    missing = [n for n in names if n not in rec]
    if missing:
        readers = {n: sorted(c.target_port for c in conns if f"{instance}.{c.output}" == n) for n in missing}
        said = "; ".join(f"'{n}' (read by {', '.join(readers[n])})" for n in missing)
        raise GraphError(f"the recording lacks {said}; record the run with "
                         f"--signals '{instance}.*' (or add '{instance}.*' to the graph's record:)", label)
    for port, name in zip(ports, names):
        decl, got = inst.cls.outputs[port], rec[name]
        shape, dtype = _static_shape(decl, inst.cls, inst.params), _static_dtype(decl, inst.cls)
        if (shape is not None and tuple(got.shape[1:]) != shape) or (dtype is not None and got.dtype != dtype):
            want = f"{shape if shape is not None else '(any shape)'} {dtype if dtype is not None else ''}".strip()
            raise GraphError(f"recorded '{name}' is {tuple(got.shape[1:])} {got.dtype} but output "
                             f"'{port}' of {inst.class_name} is {want}", label)
    from .loader import specialize
    cls = (registry or Registry()).get(SOURCE_CLASS, file=label)
    params = {"path": str(run_dir), "signals": names}
    param_where = {"path": Where(label), "signals": Where(label)}
    source = InstanceSpec(instance, specialize(cls, instance, params, param_where, inst.where), params,
                          inst.where, param_where, group=inst.group)
    instances = {name: (source if name == instance else spec) for name, spec in graph.instances.items()}
    connections = [c for c in graph.connections if c.target != instance]
    return dataclasses.replace(graph, instances=instances, connections=connections)
