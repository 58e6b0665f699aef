"""A JSON Schema for graph files, so editors can autocomplete and check them.

``ikaros-py schema > ikaros-graph.schema.json``, then point the editor's YAML
plugin at it.  Module class names are listed from the registry when given.
"""
from __future__ import annotations

NAME = "^[A-Za-z_][A-Za-z0-9_]*$"
PORT = r"^[A-Za-z_*?\[][A-Za-z0-9_*?\[\]!]*(\.[A-Za-z_*?\[][A-Za-z0-9_*?\[\]!]*)+$"   # glob patterns too


def graph_schema(class_names=None) -> dict:
    class_prop = {"type": "string", "description": "module class (see `ikaros-py modules`)"}
    if class_names:
        # Built-ins are offered for completion; plugin classes (any name) stay valid.
        class_prop["anyOf"] = [{"enum": sorted(class_names)}, {"pattern": NAME}]
    params = {"type": "object", "description": "parameter values; strings may use ${name}",
              "propertyNames": {"pattern": NAME}}
    module = {
        "type": "object",
        "additionalProperties": False,
        "properties": {
            "class": class_prop,
            "graph": {"type": "string", "description": "a group: another graph file, relative to this one"},
            "params": params,
            "description": {"type": "string"},
            "count": {"anyOf": [{"type": "integer", "minimum": 0}, {"type": "string"}],
                      "description": "make N instances NAME1..NAMEN; ${i} is 1..N in the entry"},
        },
        "oneOf": [{"required": ["class"], "not": {"required": ["graph"]}},
                  {"required": ["graph"], "not": {"required": ["class"]}}],
    }
    connection = {
        "type": "object",
        "additionalProperties": False,
        "required": ["from", "to"],
        "properties": {
            "from": {"type": "string", "pattern": PORT, "description": "INSTANCE.OUTPUT, or a glob pattern over outputs "
                     "(scout*.attentive_tracker.prediction) feeding a multiple input"},
            "to": {"type": "string", "pattern": PORT, "description": "INSTANCE.INPUT, or a glob pattern over inputs "
                   "(scout*.visual_filter.poses) that one output feeds"},
            "delay": {"anyOf": [{"type": "integer", "minimum": 0}, {"type": "string"}],
                      "description": "ticks; 0 = same tick (default)"},
        },
    }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "ikaros-py graph file",
        "type": "object",
        "additionalProperties": False,
        "properties": {
            "description": {"type": "string"},
            "params": dict(params, description="graph (group) parameters, inherited by modules inside"),
            "tick_duration": {"type": "number", "exclusiveMinimum": 0, "description": "seconds per tick"},
            "ticks": {"type": "integer", "minimum": 1, "description": "default run length"},
            "plugins": {"type": "array", "items": {"type": "string"},
                        "description": "plugin files (relative to this file) or module names"},
            "modules": {"type": "object", "propertyNames": {"pattern": NAME},
                        "additionalProperties": module},
            "connections": {"type": "array", "items": connection},
            "record": {"anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}],
                       "description": "glob patterns over full output names"},
        },
    }
