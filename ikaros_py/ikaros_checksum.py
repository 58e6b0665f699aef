"""Ikaros's check sum of a model (a root's ``check_sum="N"``), as Ikaros 3's kernel computes it.

Ikaros (``Kernel::CalculateCheckSum``, kernel_setup.cc) checks a model's set-up against a number
written in the file: with p1, p2, ... the primes 2, 3, 5 ..., the sum of p_i * v_i over

1. the number of tasks, then each task's size: Ikaros's scheduler (``SortTasks``) splits the
   network into connected parts of its components (the root, every group and module) joined
   through their zero-delay connections (each connection one node of its part); parts in the
   order of their first component by path;
2. for every component in path order (``Top``, ``Top.A``, ``Top.A.B`` ...): each dimension of
   each output, then of each input (an unconnected input has none), then each parameter of its
   class file (.ikc) in that file's order (strings: the sum of their bytes; matrices: their size;
   numbers and options: as integers; Ikaros's own component and WebUI parameters left out). A
   group's outputs and inputs are its ``<output>``/``<input>`` ports.

The shapes are the built graph's; the parameters come from each class (``ikaros_check_values``,
which the Ikaros family, modules/ikaros, gives); a class without it makes the sum unknown
(None). Only the Ikaros command line (ikaros_cli.py) checks it, as Ikaros's kernel does.
"""
from __future__ import annotations

from .graph.group_port import GroupPort


def primes():
    """2, 3, 5, 7 ... (Ikaros's ``prime::next``)."""
    n = 1
    while True:
        n += 1
        if all(n % d for d in range(2, int(n ** 0.5) + 1)):
            yield n


def check_sum(rt, root: str) -> int | None:
    """The check sum of a built .ikg model whose root group is named ``root``; None when a
    module's class cannot say what its Ikaros class file holds."""
    graph, modules = rt.graph, rt.built.modules

    def path(name):
        return f"{root}.{name}" if name else root

    components = {root: ("group", "")}
    ports: dict[str, list] = {}
    for gname in graph.groups:
        components[path(gname)] = ("group", gname)
    for name, mod in modules.items():
        if isinstance(mod, GroupPort):
            ports.setdefault(name.rpartition(".")[0], []).append(mod)
        else:
            components[path(name)] = ("module", name)

    def component_of(inst):
        return path(inst.rpartition(".")[0]) if isinstance(modules[inst], GroupPort) else path(inst)

    # 1. the tasks: parts connected through zero-delay connections
    nodes = sorted(components)
    links: dict = {n: [] for n in nodes}
    for i, c in enumerate(graph.connections):
        first = c.delays[0] if c.delays else getattr(c, "ikaros_delay", c.delay)
        if first != 0:
            continue
        node = ("connection", i)
        s, t = component_of(c.source), component_of(c.target)
        links[node] = [s, t]
        links[s].append(node)
        links[t].append(node)
    seen, sizes = set(), []
    for start in nodes + [n for n in links if isinstance(n, tuple)]:
        if start in seen:
            continue
        seen.add(start)
        todo, size = [start], 0
        while todo:
            n = todo.pop()
            size += 1
            for m in links[n]:
                if m not in seen:
                    seen.add(m)
                    todo.append(m)
        sizes.append(size)
    values = [len(sizes)] + sizes

    # 2. the components
    for full in nodes:
        kind, name = components[full]
        if kind == "group":
            mine = ports.get(name, []) if name else []
            for mod in [m for m in mine if m.kind == "output"] + [m for m in mine if m.kind == "input"]:
                values += [int(d) for d in mod.OUTPUT.shape]
            continue
        mod = modules[name]
        own = getattr(mod, "ikaros_check_values", None)
        if own is None:
            return None
        values += own(getattr(graph.instances[name], "ikaros_texts", {}))
    return sum(p * v for p, v in zip(primes(), values))
