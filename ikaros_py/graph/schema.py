"""A JSON Schema for graph files, so editors can autocomplete and check them.

``ikaros-py schema > ikaros-graph.schema.json``, then point the editor's YAML
plugin at it.  Module class names are listed from the registry when given.
"""
from __future__ import annotations

NAME = "^[A-Za-z_][A-Za-z0-9_]*$"
PORT = (r"^[A-Za-z_*?\[][A-Za-z0-9_*?\[\]!]*(\.[A-Za-z_*?\[][A-Za-z0-9_*?\[\]!]*)+"   # glob patterns too
        r"(\[[-0-9: ]*\])*$")                          # an Ikaros selector: OUTPUT[2][1:3], INPUT[]


def _params() -> dict:
    return {"type": "object", "description": "parameter values; strings may use ${name}",
            "propertyNames": {"pattern": NAME}}


def _module_properties(class_prop=None) -> dict:
    """The keys of a module entry (the loader accepts exactly these)."""
    return {
        "class": class_prop or {"type": "string", "description": "module class (see `ikaros-py modules`)"},
        "graph": {"type": "string", "description": "a group: another graph file, relative to this one"},
        "params": _params(),
        "description": {"type": "string"},
        "count": {"anyOf": [{"type": "integer", "minimum": 0}, {"type": "string"}],
                  "description": "make N instances NAME1..NAMEN; ${i} is 1..N in the entry"},
    }


def _connection_properties() -> dict:
    """The keys of a connection (the loader accepts exactly these)."""
    return {
        "from": {"type": "string", "pattern": PORT, "description": "INSTANCE.OUTPUT, or a glob pattern over "
                 "outputs (scout*.attentive_tracker.prediction) feeding a multiple input"},
        "to": {"type": "string", "pattern": PORT, "description": "INSTANCE.INPUT, or a glob pattern over inputs "
               "(scout*.visual_filter.poses) that one output feeds"},
        "delay": {"anyOf": [{"type": "integer", "minimum": 0}, {"type": "string"}],
                  "description": "ticks; 0 = same tick (default); a range 'a:b' (Ikaros) makes the input "
                                 "the stack of the delays a..b-1"},
        "label": {"type": "string", "description": "a name for the connection (Ikaros's label; Print shows it)"},
    }


def views_schema() -> dict:
    """The ``views:`` list (see ikaros_py/graph/views.py for what each key means)."""
    from .views import LAYER_KEYS, LAYER_KINDS, MARKERS, OVERLAY_KEYS, WIDGETS
    names = {"anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]}
    color = {"anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]}
    known = {"type": {"enum": list(WIDGETS)}, "title": {"type": "string"}, "signals": names,
             "window": {"type": "number", "exclusiveMinimum": 0, "description": "seconds shown"},
             "component": {"type": "integer", "minimum": 0, "description": "plot this index of the last axis"},
             "image": {"type": "string", "description": "an image output (h, w[, 3]) uint8"},
             "bounds": {"type": "array", "items": {"type": "number"}, "minItems": 4, "maxItems": 4,
                        "description": "[xmin, ymin, xmax, ymax], world units"},
             "overlays": {"type": "array", "items": {
                 "type": "object", "additionalProperties": False, "required": ["output"],
                 "properties": {k: {"type": "number"} if k == "size" else {"enum": list(MARKERS)}
                                if k == "marker" else color if k == "color" else {"type": "string"}
                                for k in OVERLAY_KEYS}}},
             "layers": {"type": "array", "items": {
                 "type": "object", "additionalProperties": False, "required": ["kind"],
                 "properties": {k: {"enum": list(LAYER_KINDS)} if k == "kind" else {"enum": list(MARKERS)}
                                if k == "marker" else {"type": "number"} if k == "radius" else
                                {"type": "boolean"} if k == "closed" else color if k == "color" else
                                {"type": "array", "items": {"type": "string"}} if k == "labels" else
                                {"type": "string"} for k in LAYER_KEYS}}}}
    known.update({k: {"type": "number"} for k in ("ymin", "ymax", "vmin", "vmax", "threshold")})
    known.update({k: {"type": "number", "minimum": 0, "description": "place on the page, CSS px"}
                  for k in ("x", "y", "width", "height")})
    known["labels"] = {"type": "array", "items": {"type": "string"}, "description": "names of the rows"}
    known["signal"] = {"type": "string", "description": "one output (heatmap/grid)"}
    known["parameter"] = {"type": "string", "description": "the parameter a slider sets (INSTANCE.PARAM or NAME)"}
    known.update({k: {"type": "number", "description": f"a slider's {k}imum"} for k in ("min", "max")})
    known["step"] = {"type": "number", "exclusiveMinimum": 0, "description": "a slider's step"}
    widget = {"type": "object", "required": ["type"], "properties": known, "additionalProperties": False}
    return {"type": "array", "items": widget,
            "description": "the live page's default widgets: " + ", ".join(WIDGETS)}


def _top_properties(module=None, connection=None) -> dict:
    """The top-level keys of a graph file (the loader accepts exactly these)."""
    return {
        "description": {"type": "string"},
        "params": dict(_params(), description="graph (group) parameters, inherited by modules inside"),
        "tick_duration": {"type": "number", "exclusiveMinimum": 0, "description": "seconds per tick"},
        "ticks": {"type": "integer", "minimum": 1, "description": "default run length"},
        "plugins": {"type": "array", "items": {"type": "string"},
                    "description": "plugin files (relative to this file) or module names"},
        "modules": {"type": "object", "propertyNames": {"pattern": NAME}, "additionalProperties": module or {}},
        "connections": {"type": "array", "items": connection or {}},
        "record": {"anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}],
                   "description": "glob patterns over full output names"},
        "views": views_schema(),
    }


# The one list of keys: the loader checks graph files against these.
TOP_KEYS = tuple(_top_properties())
MODULE_KEYS = tuple(_module_properties())
CONNECTION_KEYS = tuple(_connection_properties())


def graph_schema(class_names=None) -> dict:
    class_prop = {"type": "string", "description": "module class (see `ikaros-py modules`)"}
    if class_names:
        # Built-ins are offered for completion; plugin classes (any name) stay valid.
        class_prop["anyOf"] = [{"enum": sorted(class_names)}, {"pattern": NAME}]
    module = {
        "type": "object",
        "additionalProperties": False,
        "properties": _module_properties(class_prop),
        "oneOf": [{"required": ["class"], "not": {"required": ["graph"]}},
                  {"required": ["graph"], "not": {"required": ["class"]}}],
    }
    connection = {
        "type": "object",
        "additionalProperties": False,
        "required": ["from", "to"],
        "properties": _connection_properties(),
    }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "ikaros-py graph file",
        "type": "object",
        "additionalProperties": False,
        "properties": _top_properties(module, connection),
    }
