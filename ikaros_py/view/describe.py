"""What ``GET /api/graph`` returns: modules, groups, connections, outputs and views, as JSON."""
from __future__ import annotations

from ..graph.views import resolve_views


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
