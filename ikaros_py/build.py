"""Graph description -> a built graph: instances, resolved shapes, buffers, order.

``build`` runs these steps, in this order (each a function below):

1. ``instantiate``: every module class, with its parameters, ``rng`` (seeded from
   the run seed and the full instance name) and its :class:`~ikaros_py.module.Binding`
   (the kernel's per-instance state, in the one reserved attribute ``_binding``);
2. ``order_modules``: topological order over the delay-0 edges (checked first: a
   delay-0 cycle would otherwise look like an unresolved shape);
3. ``resolve_shapes``: output shapes and dtypes by propagation until nothing changes
   (an output may depend on parameters, on connected inputs, on a rule);
4. ``check_inputs``: inputs against what they declare; every output resolved;
5. ``allocate_outputs``: every output once, in tick order;
6. ``bind_inputs``: delay 0 -> a read-only view of the source array (zero copy);
   delay d >= 1 -> a read-only view of a per-connection buffer the executor fills;
   a multiple input -> a view of a stack the executor gathers into;
7. ``init_modules`` (called by the Runtime once its executor exists): each module's
   ``init`` in tick order.

The result, a :class:`BuiltGraph`, is data: what an executor runs.
"""
from __future__ import annotations

import collections
import hashlib
import heapq
import os
from dataclasses import dataclass, field

import numpy as np

from .errors import GraphError, describe_exception, is_foreign_failure
from .graph.model import ConnectionSpec, Graph
from .graph.selectors import Dim, SelectorError, flat_indices, resolve, text_of
from .module import BINDING_ATTRIBUTE, Binding, Module, Unresolved, _Clock
from .parameters import is_integer


@dataclass
class DelayLine:
    """One source output feeding one or more delayed inputs.

    ``targets`` are (buffer, delay) pairs; a ring of ``depth - 1`` past values of the
    source is needed only for delays >= 2 (``ring`` is None otherwise).
    """

    source: np.ndarray
    depth: int
    ring: np.ndarray | None
    targets: list = field(default_factory=list)   # (buffer, delay)


@dataclass
class BuiltGraph:
    """A graph built for running: instances in tick order, their arrays and buffers.

    (Not the description: that is :class:`~ikaros_py.graph.model.Graph`.)
    """

    graph: Graph
    modules: dict[str, Module]          # in tick order
    outputs: dict[str, np.ndarray]      # 'inst.port' -> the output array
    delay_lines: list[DelayLine]
    clock: _Clock
    seed: int
    gathers: dict = field(default_factory=dict)   # module -> [(stack row, source)] for multiple inputs

    @property
    def order(self) -> list[str]:
        return list(self.modules)


def instance_seed(seed: int, name: str) -> np.random.SeedSequence:
    """A SeedSequence from the run seed and the instance's full name (stable across runs)."""
    digest = hashlib.sha256(name.encode()).digest()
    key = [int.from_bytes(digest[i:i + 4], "little") for i in range(0, 16, 4)]
    return np.random.SeedSequence(entropy=int(seed), spawn_key=key)


def _label(inst) -> str:
    return f"'{inst.name}' ({type(inst).__name__})"


def _param_dim(module, spec_where, pname) -> int:
    value = module.__dict__.get(pname)
    if is_integer(value) and value >= 0:
        return int(value)
    if isinstance(value, float) and value.is_integer() and value >= 0:
        return int(value)
    where = spec_where.get(pname)
    raise GraphError(f"module {_label(module)}: parameter '{pname}' is used as a size and must be a "
                     f"non-negative integer, got {value!r}", getattr(where, "file", None), getattr(where, "line", None))


def _eval_shape(rule, module, spec_where, allow_wildcards=False) -> tuple:
    cls = type(module)
    if callable(rule):
        shape = rule(module)
    elif isinstance(rule, str):
        if rule in cls.inputs:
            shape = module.input_shape(rule)
        else:
            shape = (_param_dim(module, spec_where, rule),)
    elif isinstance(rule, (int, np.integer)):
        shape = (int(rule),)
    else:
        shape = tuple(
            None if (d is None and allow_wildcards) else
            _param_dim(module, spec_where, d) if isinstance(d, str) else int(d)
            for d in rule)
    return tuple(None if d is None else int(d) for d in shape)


def _incoming_shape(conns, decl, shapes, dtypes):
    """Shape and dtype an input receives: its source's, or for a multiple input the
    stack (k, *shape) of k sources that must agree."""
    first = conns[0]
    shape, dtype = shapes[first.source_port], dtypes[first.source_port]
    if not decl.multiple:
        return shape, dtype
    for c in conns[1:]:
        if shapes[c.source_port] != shape or dtypes[c.source_port] != dtype:
            raise GraphError(f"input '{c.target_port}' stacks its connections, which must agree: "
                             f"'{first.source_port}' is {shape} {dtype} but '{c.source_port}' is "
                             f"{shapes[c.source_port]} {dtypes[c.source_port]}", c.where.file, c.where.line)
    return (len(conns),) + shape, dtype


def _located(conn, message) -> GraphError:
    return GraphError(f"connection '{conn.source_port}' -> '{conn.target_port}': {message}",
                      conn.where.file, conn.where.line)


def ikaros_simple(incoming, conns, decl) -> bool:
    """Ikaros's "old style simple connection" (kernel_setup.cc SetInputShape_Index): when the
    whole network has one connected input, fed by one .ikg connection without selectors and
    with one delay, the input takes its source's shape as it is, dimensions of one element
    kept (Ikaros's selector rules drop them otherwise; measured against Ikaros 3: a (1, 2, 3)
    output into Print is (1, 2, 3) alone, (2, 3) once anything else is connected)."""
    if len(incoming) != 1 or len(conns) != 1:
        return False
    c = conns[0]
    return bool(c.ikaros and not c.source_sel and not c.target_sel and len(c.delay_values) == 1
                and not getattr(decl, "flatten", False) and not getattr(decl, "stack", False)
                and not decl.multiple and getattr(decl, "fixed_shape", None) is None)


def ranged_plan(conns, decl, source_shape, simple: bool = False) -> tuple[tuple, list]:
    """An input fed by Ikaros-resolved connections (selectors, delay ranges, several
    connections, an .ikg file): its shape, and per connection the copies that fill it,
    ``(conn, delay, source flat indices, input flat indices)``, in file order.

    As Ikaros's kernel (kernel_setup.cc): an input declared ``flatten`` concatenates its
    connections flattened; one declared ``stack`` (or ``multiple``) gives each its slice
    along a new first dimension; otherwise each writes its resolved target range and the
    input spans them all.  ``decl.fixed_shape`` (a group input's ``size=``) fixes the
    shape; a target outside it is an error.  ``simple`` (see ``ikaros_simple``): the one
    connection's source shape, whole."""
    if simple:
        c = conns[0]
        shape = tuple(source_shape(c))
        everything = np.arange(int(np.prod(shape)) if shape else 1, dtype=np.intp)
        return shape, [(c, c.delay_values[0], everything, everything)]
    flatten = getattr(decl, "flatten", False)
    stack = not flatten and (getattr(decl, "stack", False) or decl.multiple)
    fixed = getattr(decl, "fixed_shape", None)
    placed = []                                 # (conn, resolved, target dims, delay axis)
    offset = 0
    for i, c in enumerate(conns):
        shape = source_shape(c)
        delays = c.delay_values
        try:
            r = resolve(c.source_sel, c.target_sel, shape, len(delays))
        except SelectorError as exc:
            raise _located(c, str(exc)) from None
        if flatten:
            n = len(delays) * int(np.prod([d.size for d in r.source])) if r.source else len(delays)
            placed.append((c, r, (Dim(offset, offset + n, 1),), None))
            offset += n
        elif stack:
            placed.append((c, r, (Dim(i, i + 1, 1),) + r.target, 1))
        else:
            placed.append((c, r, r.target, 0))
    rank = max(len(t) for _, _, t, _ in placed)
    if stack:
        placed = [(c, r, t + (Dim(0, 1, 1),) * (rank - len(t)), a) for c, r, t, a in placed]
    for k, (c, _, t, _) in enumerate(placed):
        if len(t) != rank:
            before = len(placed[k - 1][2]) if k else rank
            raise _located(c, f"rank mismatch: it writes {text_of(t)} ({len(t)} dimensions) into an input that "
                              f"other connections give {rank}: Cannot extend a rank-{before} range with a "
                              f"rank-{len(t)} range")
    if fixed is not None:
        shape = tuple(fixed)
        for c, _, t, _ in placed:
            if len(t) != len(shape) or any(d.stop > n for d, n in zip(t, shape)):
                raise _located(c, f"it writes {text_of(t)}, outside the input's fixed size {shape}")
    else:
        shape = tuple(max(t[k].stop for _, _, t, _ in placed) for k in range(rank))
    copies = []
    for c, r, t, axis in placed:
        src_shape = source_shape(c)
        src = flat_indices(r.source, src_shape) if src_shape else np.zeros(1, np.intp)
        delays = c.delay_values
        if flatten:
            start, n = t[0].start, src.size
            for k, d in enumerate(delays):
                copies.append((c, d, src, np.arange(start + k * n, start + (k + 1) * n, dtype=np.intp)))
        elif len(delays) == 1:
            copies.append((c, delays[0], src, flat_indices(t, shape)))
        else:
            for k, d in enumerate(delays):
                tk = t[:axis] + (Dim(k, k + 1, 1),) + t[axis + 1:]
                copies.append((c, d, src, flat_indices(tk, shape)))
    if not (flatten or stack):
        # Where parts overlap, the connection written first in the file wins: Ikaros runs
        # them in reverse file order (measured against Ikaros 3, tests/ikaros/conformance).
        copies.reverse()
    return shape, copies


def _resolve(dtype_rule, module):
    if isinstance(dtype_rule, str) and dtype_rule in type(module).inputs:
        return module.input_dtype(dtype_rule)
    return np.dtype(dtype_rule)


def memory_budget() -> int:
    """Bytes a graph's arrays may take: the machine's physical memory (1 TiB if unknown)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return 2**40


def _nbytes(shape, dtype) -> int:
    n = dtype.itemsize
    for d in shape:
        n *= int(d)                  # Python ints: exact however large
    return n


def _gib(nbytes: int) -> str:
    try:
        return f"{nbytes / 2**30:.1f} GiB"
    except OverflowError:
        return f"about 2**{nbytes.bit_length() - 30} GiB"


def _check_memory(graph, modules, order, shapes, dtypes) -> None:
    """Outputs and delay buffers, counted before anything is allocated: a delay of 10**9
    ticks on a 1000-element output is a located error, not a 7 TiB allocation."""
    budget = memory_budget()
    total, biggest = 0, (0, None, "")
    for name in order:
        mod = modules[name]
        for oname in type(mod).outputs:
            size = _nbytes(shapes[f"{name}.{oname}"], dtypes[f"{name}.{oname}"])
            where = graph.instances[name].where
            if size > budget:
                raise GraphError(f"module {_label(mod)}: output '{oname}' of shape {shapes[f'{name}.{oname}']} "
                                 f"would need {_gib(size)}, more than this machine's memory ({_gib(budget)}); "
                                 "check the parameters that size it", where.file, where.line)
            total += size
            biggest = max(biggest, (size, where, f"output '{name}.{oname}'"), key=lambda b: b[0])
    deepest: dict[str, ConnectionSpec] = {}
    for c in graph.connections:
        if c.max_delay:
            size = _nbytes(shapes[c.source_port], dtypes[c.source_port])
            total += size * sum(1 for d in c.delay_values if d)      # the connection's own buffers
            if c.source_port not in deepest or c.max_delay > deepest[c.source_port].max_delay:
                deepest[c.source_port] = c
    for port, c in deepest.items():
        size = _nbytes(shapes[port], dtypes[port])
        depth = c.max_delay
        ring = (depth - 1) * size          # past values kept for delays >= 2
        if ring > budget:
            raise GraphError(f"delay {depth} on '{port}' needs {_gib(ring)} of past values ({depth - 1} "
                             f"x {size} bytes), more than this machine's memory ({_gib(budget)})",
                             c.where.file, c.where.line)
        total += ring
        biggest = max(biggest, (ring, c.where, f"the delay {depth} on '{port}'"), key=lambda b: b[0])
    if total > budget:
        size, where, what = biggest
        raise GraphError(f"the graph's outputs and delay buffers need {_gib(total)}, more than this machine's "
                         f"memory ({_gib(budget)}); the largest is {what} ({_gib(size)})",
                         where.file, where.line)


def _resolve_module(name, mod, spec, incoming, shapes, dtypes) -> list[str]:
    """Resolve what can be resolved of one module's input and output shapes; returns
    the outputs ('inst.port') that resolved now."""
    for iname, decl in type(mod).inputs.items():
        conns = incoming.get((name, iname))
        bound = mod._binding
        if conns and iname not in bound.input_shapes and all(c.source_port in shapes for c in conns):
            if any(c.ranged for c in conns):
                bound.input_shapes[iname] = ranged_plan(conns, decl, lambda c: shapes[c.source_port],
                                                        ikaros_simple(incoming, conns, decl))[0]
                bound.input_dtypes[iname] = dtypes[conns[0].source_port]
            else:
                bound.input_shapes[iname], bound.input_dtypes[iname] = _incoming_shape(conns, decl, shapes, dtypes)
    resolved = []
    for oname, out in type(mod).outputs.items():
        key = f"{name}.{oname}"
        if key in shapes:
            continue
        try:
            shape = _eval_shape(out.shape, mod, spec.param_where)
            dtype = _resolve(out.dtype, mod)
        except Unresolved:
            continue
        except GraphError:
            raise
        except BaseException as exc:               # a plugin's own BaseException too; Ctrl-C stays Ctrl-C
            if not is_foreign_failure(exc):
                raise
            raise GraphError(f"module {_label(mod)}: the shape rule of output '{oname}' failed: "
                             f"{describe_exception(exc)}", spec.where.file, spec.where.line) from None
        if any(d is None or d < 0 for d in shape):
            raise GraphError(f"module {_label(mod)}: output '{oname}' resolved to an invalid "
                             f"shape {shape}", spec.where.file, spec.where.line)
        shapes[key], dtypes[key] = shape, dtype
        resolved.append(key)
    return resolved


def build(graph: Graph, seed: int = 0) -> BuiltGraph:
    """The steps of the module docstring, 1-6 (``init_modules`` comes later)."""
    clock = _Clock(graph.tick_duration)
    modules = instantiate(graph, seed, clock)
    order = order_modules(graph, modules)
    incoming = incoming_connections(graph, modules)
    shapes, dtypes = resolve_shapes(graph, modules, incoming)
    check_inputs(graph, modules, incoming, shapes)
    outputs = allocate_outputs(graph, modules, order, shapes, dtypes)
    delay_lines, gathers = bind_inputs(modules, incoming, outputs)
    ordered = {name: modules[name] for name in order}
    return BuiltGraph(graph, ordered, outputs, delay_lines, clock, seed, gathers)


def instantiate(graph: Graph, seed: int, clock: _Clock) -> dict[str, Module]:
    """1. One instance per spec: parameters, name, rng, binding (in graph order)."""
    modules: dict[str, Module] = {}
    for spec in graph.instances.values():
        try:
            obj = spec.cls()
        except BaseException as exc:               # a plugin's __init__: bad input, at the instance's place
            if not is_foreign_failure(exc):
                raise
            raise GraphError(f"module '{spec.name}' ({spec.class_name}): creating it failed: "
                             f"{describe_exception(exc)}", spec.where.file, spec.where.line) from None
        obj.__dict__.update(spec.params)
        obj.name = spec.name
        obj.rng = np.random.default_rng(instance_seed(seed, spec.name))
        obj.__dict__[BINDING_ATTRIBUTE] = Binding(clock, spec.where, spec.param_where)
        modules[spec.name] = obj
    return modules


def order_modules(graph: Graph, modules: dict[str, Module]) -> list[str]:
    """2. Tick order: topological over delay-0 edges, ties in graph order; a cycle is an error.

    Kahn's algorithm with a heap on the graph order (what networkx's
    lexicographical_topological_sort does); networkx, slow to import (~75 ms of a
    run's start-up), is loaded only to name a cycle."""
    index = {name: i for i, name in enumerate(modules)}
    succ: dict[str, set] = {name: set() for name in modules}
    indegree = dict.fromkeys(modules, 0)
    for c in graph.connections:
        if c.delay == 0 and c.target not in succ[c.source]:
            succ[c.source].add(c.target)
            indegree[c.target] += 1
    ready = [index[name] for name, d in indegree.items() if d == 0]
    heapq.heapify(ready)
    names = list(modules)
    order = []
    while ready:
        name = names[heapq.heappop(ready)]
        order.append(name)
        for nxt in succ[name]:
            indegree[nxt] -= 1
            if indegree[nxt] == 0:
                heapq.heappush(ready, index[nxt])
    if len(order) == len(modules):
        return order
    import networkx as nx
    dag = nx.DiGraph()
    dag.add_nodes_from(modules)
    for c in graph.connections:
        if c.delay == 0:
            dag.add_edge(c.source, c.target, where=c.where)
    cycle = nx.find_cycle(dag)
    names = [u for u, _ in cycle] + [cycle[0][0]]
    where = dag.edges[cycle[-1][0], cycle[-1][1]]["where"]
    also = " (Ikaros: Network has zero-delay loops)" if getattr(graph, "ikaros", False) else ""
    raise GraphError("zero-delay cycle: " + " -> ".join(names) +
                     "; give one of these connections 'delay: 1'" + also, where.file, where.line)


def incoming_connections(graph: Graph, modules: dict[str, Module]) -> dict[tuple[str, str], list[ConnectionSpec]]:
    """(target, input) -> its connections, in file order; marks the inputs connected."""
    incoming: dict[tuple[str, str], list[ConnectionSpec]] = {}
    for c in graph.connections:
        incoming.setdefault((c.target, c.input), []).append(c)
        modules[c.target]._binding.connected.add(c.input)
    return incoming


def resolve_shapes(graph: Graph, modules: dict[str, Module], incoming) -> tuple[dict, dict]:
    """3. Output shapes and dtypes ('inst.port' -> ...) by propagation until nothing changes;
    inputs learn theirs from their sources on the way (``Binding.input_shapes``)."""
    shapes: dict[str, tuple] = {}
    dtypes: dict[str, np.dtype] = {}
    # A worklist, not sweeps over every module until nothing changes: a module is
    # (re)visited only when one of its sources has just resolved, so a chain costs the
    # same listed in any order (sweeping was quadratic for one listed against the flow).
    consumers: dict[str, dict] = {}          # source port -> its targets (a dict: ordered, deterministic)
    for c in graph.connections:
        consumers.setdefault(c.source_port, {})[c.target] = None
    pending = collections.deque(modules)
    queued = set(modules)
    while pending:
        name = pending.popleft()
        queued.discard(name)
        for key in _resolve_module(name, modules[name], graph.instances[name], incoming, shapes, dtypes):
            for target in consumers.get(key, ()):
                if target not in queued:
                    queued.add(target)
                    pending.append(target)
    return shapes, dtypes


def check_inputs(graph: Graph, modules: dict[str, Module], incoming, shapes) -> None:
    """4. Required inputs connected, inputs as they declare, every output resolved."""
    for name, mod in modules.items():
        spec = graph.instances[name]
        bound = mod._binding
        for iname, decl in type(mod).inputs.items():
            conns = incoming.get((name, iname))
            if conns is None:
                if not decl.optional:
                    raise GraphError(f"input '{iname}' of module {_label(mod)} is not connected "
                                     "(connect it, or declare it Input(optional=True))",
                                     spec.where.file, spec.where.line)
                continue
            if iname not in bound.input_shapes:
                continue  # its source is unresolved: reported below
            conn = conns[0]
            got, got_dtype = bound.input_shapes[iname], bound.input_dtypes[iname]
            if decl.shape is not None:
                try:
                    want = _eval_shape(decl.shape, mod, spec.param_where, allow_wildcards=True)
                except Unresolved:
                    want = None
                if want is not None and (len(want) != len(got) or
                                         any(w is not None and w != g for w, g in zip(want, got))):
                    shown = "(" + ", ".join("*" if w is None else str(w) for w in want) + \
                        ("," if len(want) == 1 else "") + ")"
                    raise GraphError(f"shape mismatch: output '{conn.source_port}' has shape {got} but input "
                                     f"'{conn.target_port}' expects {shown}",
                                     conn.where.file, conn.where.line)
            if decl.dtype is not None and np.dtype(decl.dtype) != got_dtype:
                raise GraphError(f"dtype mismatch: output '{conn.source_port}' is {got_dtype} but input "
                                 f"'{conn.target_port}' expects {np.dtype(decl.dtype)}",
                                 conn.where.file, conn.where.line)
        for oname, out in type(mod).outputs.items():
            if f"{name}.{oname}" not in shapes:
                needs = out.shape if isinstance(out.shape, str) else "its inputs"
                raise GraphError(f"cannot resolve the shape of output '{oname}' of module {_label(mod)}: "
                                 f"it depends on {needs}, whose shape is unknown (is it connected, and "
                                 "is its source resolvable?)", spec.where.file, spec.where.line)


def allocate_outputs(graph: Graph, modules: dict[str, Module], order, shapes, dtypes) -> dict[str, np.ndarray]:
    """5. Every output array once ('inst.port' -> array), in tick order (so "the first bad
    output" means something), stored on its module under the port's attribute."""
    _check_memory(graph, modules, order, shapes, dtypes)
    outputs: dict[str, np.ndarray] = {}
    for name in order:
        mod = modules[name]
        for oname, decl in type(mod).outputs.items():
            key = f"{name}.{oname}"
            try:
                arr = np.zeros(shapes[key], dtype=dtypes[key])
            except (MemoryError, ValueError) as exc:
                where = graph.instances[name].where
                raise GraphError(f"module {_label(mod)}: output '{oname}' of shape {shapes[key]} would need "
                                 f"{_gib(_nbytes(shapes[key], dtypes[key]))} ({type(exc).__name__}); check the "
                                 "parameters that size it", where.file, where.line) from None
            mod.__dict__[decl.attr] = arr
            outputs[key] = arr
    return outputs


def bind_inputs(modules: dict[str, Module], incoming, outputs) -> tuple[list[DelayLine], dict]:
    """6. Every input's read-only view (None for an unconnected optional one); returns the
    delay lines and the gathers (module -> [(stack row, source)]) an executor keeps filled."""
    lines: dict[str, DelayLine] = {}
    gathers: dict[str, list] = {}

    def delivered(conn, delay=None):
        """What a connection delivers: the source array itself (delay 0) or a buffer the
        executor fills with the delayed value."""
        delay = conn.delay if delay is None else delay
        src = outputs[conn.source_port]
        if delay == 0:
            return src
        buf = np.zeros_like(src)
        line = lines.setdefault(conn.source_port, DelayLine(src, 0, None))
        line.targets.append((buf, delay))
        line.depth = max(line.depth, delay)
        return buf

    for name, mod in modules.items():
        bound = mod._binding
        for iname, decl in type(mod).inputs.items():
            conns = incoming.get((name, iname))
            if conns is None:
                mod.__dict__[decl.attr] = None
                continue
            bound.labels[iname] = [(c.label, c.source_port, _elements(c, outputs)) for c in conns]
            bound.label_shapes[iname] = [_part_shape(c, outputs) for c in conns]
            if any(c.ranged for c in conns):
                view = _bind_ranged(conns, decl, bound.input_shapes[iname], bound.input_dtypes[iname],
                                    outputs, delivered, gathers.setdefault(name, []),
                                    ikaros_simple(incoming, conns, decl))
                if not gathers[name]:
                    del gathers[name]
            elif decl.multiple:
                stack = np.zeros(bound.input_shapes[iname], dtype=bound.input_dtypes[iname])
                gathers.setdefault(name, []).extend((stack[i, ...], delivered(c)) for i, c in enumerate(conns))
                view = stack.view()
            else:
                view = delivered(conns[0]).view()
            view.flags.writeable = False
            mod.__dict__[decl.attr] = view
    for line in lines.values():
        if line.depth >= 2:
            line.ring = np.zeros((line.depth - 1,) + line.source.shape, dtype=line.source.dtype)
    return list(lines.values()), gathers


def _elements(conn, outputs) -> int:
    """How many values a connection delivers (its selection, times its delays)."""
    shape = outputs[conn.source_port].shape
    if not conn.ranged:
        return int(np.prod(shape))
    try:
        r = resolve(conn.source_sel, conn.target_sel, shape, len(conn.delay_values))
    except SelectorError:
        return 0
    n = int(np.prod([d.size for d in r.source])) if r.source else 1
    return n * len(conn.delay_values)


def _part_shape(conn, outputs) -> tuple:
    """The shape of what a connection delivers: (delays,) + the source selection's sizes."""
    shape = tuple(int(n) for n in outputs[conn.source_port].shape)
    if not conn.ranged:
        return shape
    try:
        r = resolve(conn.source_sel, conn.target_sel, shape, len(conn.delay_values))
    except SelectorError:
        return ()
    ndelays = len(conn.delay_values)
    return ((ndelays,) if ndelays > 1 else ()) + tuple(int(d.size) for d in r.source)


class IndexCopy:
    """One Ikaros-ranged copy that no pair of views can do: ``dst[dst_idx] = src[src_idx]``
    over flat views (an executor's gather calls it before the module ticks)."""

    __slots__ = ("dst", "dst_idx", "src", "src_idx")

    def __init__(self, dst, dst_idx, src, src_idx):
        self.dst, self.dst_idx, self.src, self.src_idx = dst, dst_idx, src, src_idx

    def __call__(self):
        self.dst[self.dst_idx] = self.src[self.src_idx]


def _as_slice(idx: np.ndarray):
    """``idx`` as a slice when it is an arithmetic run (a view can then do the copy)."""
    n = idx.size
    if n == 0:
        return slice(0, 0)
    if n == 1:
        return slice(int(idx[0]), int(idx[0]) + 1)
    step = int(idx[1] - idx[0])
    if step <= 0 or not np.array_equal(np.diff(idx), np.full(n - 1, step)):
        return None
    return slice(int(idx[0]), int(idx[0]) + step * (n - 1) + 1, step)


def _bind_ranged(conns, decl, shape, dtype, outputs, delivered, gather, simple=False):
    """The read-only view of an Ikaros-ranged input; its copies go into ``gather``.  A lone
    connection delivering its source whole (no selector, one delay) stays a view of the
    source (zero copy at delay 0), reshaped to the input's shape."""
    _, copies = ranged_plan(conns, decl, lambda c: outputs[c.source_port].shape, simple)
    size = int(np.prod(shape)) if shape else 1
    if len(copies) == 1:
        c, d, src_idx, dst_idx = copies[0]
        src = outputs[c.source_port]
        if src.size == size and np.array_equal(src_idx, np.arange(size)) and np.array_equal(dst_idx, np.arange(size)):
            return delivered(c, d).reshape(shape).view()
    target = np.zeros(shape, dtype=dtype)
    flat = target.reshape(-1)
    for c, d, src_idx, dst_idx in copies:
        sample = delivered(c, d).reshape(-1)
        s_sl, d_sl = _as_slice(src_idx), _as_slice(dst_idx)
        if s_sl is not None and d_sl is not None:
            gather.append((flat[d_sl], sample[s_sl]))
        else:
            gather.append(IndexCopy(flat, dst_idx, sample, src_idx))
    return target.view()


def init_modules(net: BuiltGraph) -> None:
    """7. Call every module's init() in tick order.

    A failure here means the graph cannot be set up, so it is reported as bad input at the
    instance's place in the graph file: a GraphError gets that place if it has none; any
    other exception (a parameter that sizes a buffer too large, a bug in a plugin's init)
    becomes a GraphError naming the instance and the original exception.
    """
    for mod in net.modules.values():
        try:
            mod.init()
        except GraphError as exc:
            where = mod._binding.where
            if exc.file is None:
                exc.file, exc.line = where.file, where.line
                exc.message = f"module {_label(mod)}: {exc.message}"
            raise
        except BaseException as exc:
            if not is_foreign_failure(exc):
                raise
            where = mod._binding.where
            raise GraphError(f"module {_label(mod)}: init failed: {describe_exception(exc)}",
                             where.file, where.line) from exc
