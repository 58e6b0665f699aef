"""What ``GET /api/graph`` returns: modules, groups, connections, outputs and views, as JSON."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import GraphError, shown
from ..graph.model import ConnectionSpec, Where
from ..graph.views import resolve_views
from ..parameters import is_integer, is_number


def describe_graph(graph, shapes: dict, views=None) -> dict:
    """The wiring of ``graph`` (a loaded Graph, or None when only a recording is known).

    ``shapes``: the outputs that can be shown, name -> (shape, dtype name): a run's every
    output, or a recording's signals.  ``views``: the widgets (default: the graph's).
    """
    from ..recording import jsonable
    modules, connections, groups, params = [], [], [], {}
    if graph is not None:
        for name, inst in graph.instances.items():
            modules.append({"name": name, "class": inst.class_name, "group": inst.group,
                            "outputs": [f"{name}.{o}" for o in inst.cls.outputs if f"{name}.{o}" in shapes],
                            "inputs": list(inst.cls.inputs), "params": jsonable(inst.params)})
            params[name] = inst.params
        connections = [{"from": c.source_port, "to": c.target_port, "delay": c.delay} for c in graph.connections]
        groups = [{"name": g.name, "file": g.file} for g in graph.groups.values()]
        views = graph.views if views is None else views
    else:                               # only a recording: modules from the signal names
        by_inst: dict = {}
        for name in shapes:
            by_inst.setdefault(name.rpartition(".")[0], []).append(name)
        modules = [{"name": n, "class": "", "group": n.rpartition(".")[0], "outputs": outs, "inputs": []}
                   for n, outs in by_inst.items()]
        names = sorted({m["group"] for m in modules if m["group"]})
        groups = [{"name": g, "file": ""} for g in names]
    from ..diagram import unit_colors, unit_of
    colors = unit_colors(graph, views or [], units=[unit_of(m["name"]) for m in modules])
    return {"path": None if graph is None else graph.path,
            "colors": colors,
            "tick_duration": None if graph is None else graph.tick_duration,
            "modules": modules, "groups": groups, "connections": connections,
            "outputs": {n: {"shape": list(s), "dtype": d} for n, (s, d) in shapes.items()},
            "views": views or []}


def param_lookup(graph_params: dict, module_params: dict):
    """``param_value(name)`` for resolve_views: a graph parameter, or INSTANCE.PARAM."""
    def value(name):
        if name in graph_params:
            return graph_params[name]
        inst, _, p = name.rpartition(".")
        return module_params[inst][p]
    return value


def resolved(desc: dict, graph_params: dict, module_params: dict) -> dict:
    """``desc`` with its views' patterns expanded against its outputs (JSON-ready)."""
    from ..recording import jsonable
    desc = dict(desc)
    desc["views"] = jsonable(resolve_views(desc["views"], desc["outputs"], param_lookup(graph_params, module_params)))
    return desc


# -- the recording's own copy ------------------------------------------------------------------
def recorded_description(graph) -> dict:
    """What a recording keeps of its graph (``meta.json`` → ``description``), as plain data,
    so that ``view`` never loads the graph file or imports a plugin: modules (class name,
    group, declared inputs and outputs), groups, connections, and the live parameters'
    declarations (type, doc, choices)."""
    from ..recording import strict_json
    modules, live = [], {}
    for name, inst in graph.instances.items():
        modules.append({"name": name, "class": inst.class_name, "group": inst.group,
                        "outputs": [f"{name}.{o}" for o in inst.cls.outputs], "inputs": list(inst.cls.inputs)})
        for p, decl in inst.cls.parameters.items():
            if decl.live:
                live[f"{name}.{p}"] = {"type": decl.describe_type(), "doc": decl.doc or "",
                                       "choices": decl.choices, "min": decl.min, "max": decl.max}
    return strict_json({"path": graph.path, "modules": modules,
                        "groups": [{"name": g.name, "file": g.file} for g in graph.groups.values()],
                        "connections": [{"from": c.source_port, "to": c.target_port, "delay": c.delay}
                                        for c in graph.connections],
                        "live": live})


def check_description(desc, where: str) -> dict:
    """A recorded ``description`` checked as data (GraphError at ``where`` naming the field)."""
    def bad(field, problem):
        raise GraphError(f"meta.json: 'description' {field}: {problem}", where)

    def text(v, field, optional=False):
        if not (isinstance(v, str) or (optional and v is None)):
            bad(field, f"must be a string, got {shown(v)}")
        return v

    def strings(v, field):
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            bad(field, f"must be a list of strings, got {shown(v)}")
        return list(v)

    def records(key, fields):
        items = desc.get(key, [])
        if not isinstance(items, list):
            bad(key, f"must be a list, got {shown(items)}")
        for i, item in enumerate(items):
            if not isinstance(item, dict) or not set(fields) <= set(item):
                bad(f"{key}[{i}]", f"must be an object with {', '.join(fields)}")
        return items
    if not isinstance(desc, dict):
        bad("", f"must be an object, got {shown(desc)}")
    text(desc.get("path"), "path", optional=True)
    modules = []
    for i, m in enumerate(records("modules", ("name", "class", "group", "outputs", "inputs"))):
        modules.append({"name": text(m["name"], f"modules[{i}].name"), "class": text(m["class"], f"modules[{i}].class"),
                        "group": text(m["group"], f"modules[{i}].group"),
                        "outputs": strings(m["outputs"], f"modules[{i}].outputs"),
                        "inputs": strings(m["inputs"], f"modules[{i}].inputs")})
    groups = [{"name": text(g["name"], f"groups[{i}].name"), "file": text(g["file"], f"groups[{i}].file", True)}
              for i, g in enumerate(records("groups", ("name", "file")))]
    connections = []
    for i, c in enumerate(records("connections", ("from", "to", "delay"))):
        if not is_integer(c["delay"]) or c["delay"] < 0:
            bad(f"connections[{i}].delay", f"must be a non-negative integer, got {shown(c['delay'])}")
        connections.append({"from": text(c["from"], f"connections[{i}].from"),
                            "to": text(c["to"], f"connections[{i}].to"), "delay": c["delay"]})
    live = desc.get("live", {})
    if not isinstance(live, dict):
        bad("live", f"must be an object, got {shown(live)}")
    checked_live = {}
    for key, decl in live.items():
        if not isinstance(decl, dict):
            bad(f"live.{key}", "must be an object with type, doc, choices")
        choices = decl.get("choices")
        if choices is not None and not isinstance(choices, list):
            bad(f"live.{key}.choices", f"must be a list or null, got {shown(choices)}")
        bounds = {}
        for end in ("min", "max"):
            v = decl.get(end)
            if v is not None and not (is_number(v) and math.isfinite(v)):
                bad(f"live.{key}.{end}", f"must be a finite number or null, got {shown(v)}")
            bounds[end] = v
        checked_live[key] = {"type": text(decl.get("type", ""), f"live.{key}.type"),
                             "doc": text(decl.get("doc", ""), f"live.{key}.doc"), "choices": choices, **bounds}
    return {"path": desc.get("path"), "modules": modules, "groups": groups, "connections": connections,
            "live": checked_live}


def describe_recorded(desc: dict | None, shapes: dict, tick_duration: float, views) -> dict:
    """``/api/graph`` of a recording from its checked description (None: only the signal
    names are known); outputs are the recorded ones."""
    base = describe_graph(None, shapes, views=views)
    if desc is None:
        return dict(base, tick_duration=tick_duration)
    from ..diagram import unit_colors, unit_of
    modules = [dict(m, outputs=[o for o in m["outputs"] if o in shapes]) for m in desc["modules"]]
    colors = unit_colors(RecordedGraph(desc, views), views or [], units=[unit_of(m["name"]) for m in modules])
    return dict(base, path=desc["path"], tick_duration=tick_duration, modules=modules, groups=desc["groups"],
                connections=desc["connections"], colors=colors)


# -- the recorded description as the diagram reads a graph -------------------------------------
class _Ports:
    """A module class as far as the diagram needs one: its port names, in declaration order."""

    def __init__(self, outputs, inputs):
        self.outputs = dict.fromkeys(outputs)
        self.inputs = dict.fromkeys(inputs)


@dataclass
class _RecordedInstance:
    name: str
    class_name: str
    group: str
    cls: _Ports


class RecordedGraph:
    """What ``diagram.py`` reads of a Graph (instances, groups, connections, views, path),
    made from a recording's checked ``description``: ``view`` draws the diagram without
    loading the graph file or importing a plugin."""

    def __init__(self, desc: dict, views=None):
        self.path = desc.get("path")
        self.views = list(views or [])
        self.instances = {}
        for m in desc["modules"]:
            prefix = m["name"] + "."
            outs = [o[len(prefix):] if o.startswith(prefix) else o for o in m["outputs"]]
            self.instances[m["name"]] = _RecordedInstance(m["name"], m["class"], m["group"], _Ports(outs, m["inputs"]))
        self.groups = {g["name"]: g for g in desc["groups"]}
        self.connections = []
        for c in desc["connections"]:
            (src, _, out), (dst, _, inp) = c["from"].rpartition("."), c["to"].rpartition(".")
            if src in self.instances and dst in self.instances:
                self.connections.append(ConnectionSpec(src, out, dst, inp, c["delay"], Where(self.path)))
