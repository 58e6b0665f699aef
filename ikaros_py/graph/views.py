"""The ``views:`` key of a graph file: which outputs the live page shows, and how.

As Ikaros graphs declare their WebUI widgets, a graph may declare a default layout.
Every widget is generic: it names outputs (full names or glob patterns) and graph or
module parameters, never a module class.  ::

    views:
      - {type: plot, title: certainty, signals: [color_tracker.certainty, attentive_tracker.certainty]}
      - type: image
        image: scene.image                        # an (h, w) or (h, w, 3) uint8 output, RGB
        overlays:                                 # points drawn over it, in its pixel frame
          - {output: attentive_tracker.prediction, marker: cross, color: "#00d0ff"}
      - type: arena                               # a 2-D scene in world units (x right, y up)
        bounds: [-1, -1, 1, 1]                    # [xmin, ymin, xmax, ymax]
        layers:
          - {kind: rects, param: obstacles}       # [[xmin, ymin, xmax, ymax], ...]
          - {kind: polygons, output: "scout*.visual_filter.field"}
          - {kind: bodies, output: sim.poses, radius: 0.037}   # rows [x, y(, heading rad)]
      - {type: table, signals: ["fusion.*"]}

Layer kinds: ``rects`` (rows [xmin, ymin, xmax, ymax]), ``polylines`` (a list of point
lists, or one (m, 2) output), ``polygons`` (each output one (k, 2) polygon), ``bodies``
(rows [x, y] or [x, y, heading]; ``radius`` in world units), ``points`` (rows [x, y]).
A layer takes its data from ``output:`` (a name or pattern) or ``param:`` (a graph
parameter ``NAME`` or a module parameter ``INSTANCE.PARAM``; constant during a run).
Optional everywhere: ``title``, ``color`` (a CSS colour or a list, one per row or output),
``label``/``labels``; ``marker`` (``cross``, ``circle``, ``dot``) for points and overlays;
``closed`` for polylines; ``window`` (seconds shown) and ``component`` (plot only this index
of each signal's last axis, e.g. 0 for the x of [x, y] points) for plots.

Six more widget types, after Ikaros's WebUI set::

      - {type: bar, signals: [scout1.attentive_tracker.attention], labels: [guard 0, guard 1], ymin: 0, ymax: 1}
      - {type: heatmap, signal: camera.grid, vmin: 0, vmax: 1}   # a 1-D or 2-D output, rows top down
      - {type: raster, signals: ["scout*.attentive_tracker.visible"], window: 60}   # events over time
      - {type: polar, signals: ["scout*.head.direction"]}        # angles, rad (0 = +x, counter-clockwise)
      - {type: text, signals: [fusion.method_index], title: pooling}
      - {type: slider, parameter: fusion.threshold, min: 0, max: 1, step: 0.05}

``bar``: one bar per element of each signal; ``heatmap`` (``grid`` is the same widget): one
cell per element, coloured from ``vmin`` to ``vmax`` (default the values' range);
``raster``: a mark at each sample where an element exceeds ``threshold`` (default 0.5),
one row per element; ``polar``: a ray per element on the unit circle; ``text``: the
values as text; ``slider``: sets one run-time (``live``) parameter, ``INSTANCE.PARAM`` or a
graph parameter, between ``min`` and ``max`` (default 0 and 1) by ``step`` (default 0.01),
as Ikaros's slider widgets do (``{type: slider, parameter: gain.factor, min: 0, max: 5}``).  ``labels`` (plot, bar, raster, polar, table) name the rows of each
signal's last axis (e.g. ``[guard 0, guard 1]`` for per-target outputs).  Plots and bars
take a fixed ``ymin``/``ymax``.  Every widget may carry its place on the page, ``x``, ``y``,
``width``, ``height`` (CSS pixels): the page's Save layout writes them.

The loader checks the structure and that every name exists (``file:line: ...``); the
page resolves patterns against the built outputs (:func:`resolve_views`).
"""
from __future__ import annotations

import fnmatch
import numbers

from ..errors import GraphError, did_you_mean
from .yaml_lines import line_of

WIDGETS = {
    "plot": {"signals": True, "window": False, "component": False, "labels": False, "ymin": False, "ymax": False},
    "table": {"signals": True, "labels": False},
    "image": {"image": True, "overlays": False},
    "arena": {"bounds": False, "layers": True},
    "bar": {"signals": True, "labels": False, "ymin": False, "ymax": False},
    "heatmap": {"signal": True, "vmin": False, "vmax": False},
    "grid": {"signal": True, "vmin": False, "vmax": False},
    "raster": {"signals": True, "window": False, "labels": False, "threshold": False},
    "polar": {"signals": True, "labels": False},
    "text": {"signals": True, "labels": False},
    "slider": {"parameter": True, "min": False, "max": False, "step": False},
}
COMMON_KEYS = ("type", "title", "x", "y", "width", "height")
LAYER_KINDS = ("rects", "polylines", "polygons", "bodies", "points")
LAYER_KEYS = ("kind", "output", "param", "color", "label", "labels", "radius", "marker", "closed")
OVERLAY_KEYS = ("output", "color", "label", "marker", "size")
MARKERS = ("cross", "circle", "dot")


def check_views(views, file, doc_line, prefix, outputs, params) -> list[dict]:
    """Check a graph file's ``views:`` list; returns plain dicts with names prefixed.

    ``outputs`` are the full output names the graph declares so far (all of them:
    called after every module is known), ``params`` a predicate telling whether a
    parameter name exists.
    """
    if views is None:
        return []
    if not isinstance(views, list):
        raise GraphError(f"'views' must be a list of widgets ({{type: {'|'.join(WIDGETS)}, ...}})",
                         file, doc_line)
    checked = []
    for i, view in enumerate(views):
        line = line_of(views, i, doc_line)
        checked.append(_Checker(file, line, prefix, outputs, params).widget(view))
    return checked


class _Checker:
    def __init__(self, file, line, prefix, outputs, params):
        self.file, self.line, self.prefix = file, line, prefix
        self.outputs, self.params = outputs, params

    def fail(self, message, node=None, key=None):
        line = line_of(node, key, self.line) if node is not None else self.line
        raise GraphError(f"views: {message}", self.file, line)

    def mapping(self, node, what, allowed):
        if not isinstance(node, dict):
            self.fail(f"{what} must be a mapping, got {node!r}")
        for key in node:
            if key not in allowed:
                self.fail(f"unknown key '{key}' in {what}{did_you_mean(key, allowed)}", node, key)

    def widget(self, view) -> dict:
        if not isinstance(view, dict) or "type" not in view:
            self.fail(f"each widget is a mapping with 'type' ({', '.join(WIDGETS)}), got {view!r}")
        kind = view["type"]
        if kind not in WIDGETS:
            self.fail(f"unknown widget type {kind!r}{did_you_mean(str(kind), WIDGETS)}; "
                      f"use one of {', '.join(WIDGETS)}", view, "type")
        keys = WIDGETS[kind]
        self.mapping(view, f"a {kind} widget", COMMON_KEYS + tuple(keys))
        for key, required in keys.items():
            if required and key not in view:
                self.fail(f"a {kind} widget needs '{key}'", view, "type")
        out = {"type": kind}
        if "title" in view:
            out["title"] = self.text(view, "title")
        if "signals" in view:
            signals = view["signals"]
            signals = [signals] if isinstance(signals, str) else signals
            if not isinstance(signals, list) or not signals:
                self.fail("'signals' must be a list of output names or patterns", view, "signals")
            out["signals"] = [self.output(signals, j) for j in range(len(signals))]
        if "window" in view:
            out["window"] = self.number(view, "window", positive=True)
        if "component" in view:
            c = view["component"]
            if not isinstance(c, int) or isinstance(c, bool) or c < 0:
                self.fail(f"'component' must be an index >= 0 along the signals' last axis, got {c!r}",
                          view, "component")
            out["component"] = c
        if "signal" in view:
            out["signal"] = self.output(view, "signal", pattern=False)
        if "parameter" in view:
            name = self.text(view, "parameter")
            if not self.params(self.prefix + name):
                self.fail(f"unknown parameter '{name}' (a graph parameter NAME or INSTANCE.PARAM)", view, "parameter")
            out["parameter"] = self.prefix + name
        if "step" in view:
            out["step"] = self.number(view, "step", positive=True)
        for key in ("ymin", "ymax", "vmin", "vmax", "threshold", "min", "max"):
            if key in view:
                out[key] = self.number(view, key)
        for lo, hi in (("ymin", "ymax"), ("vmin", "vmax"), ("min", "max")):
            if lo in out and hi in out and not out[lo] < out[hi]:
                self.fail(f"'{lo}' must be below '{hi}', got {out[lo]} and {out[hi]}", view, lo)
        for key in ("x", "y", "width", "height"):
            if key in view:
                value = view[key]
                if not _number(value) or value < 0 or value > 100000 or (key in ("width", "height") and value < 40):
                    self.fail(f"'{key}' is a place on the page in CSS pixels (0..100000, a size >= 40), "
                              f"got {value!r}", view, key)
                out[key] = int(round(value))
        if "labels" in view:
            labels = view["labels"]
            if not (isinstance(labels, list) and all(isinstance(v, str) for v in labels)):
                self.fail("'labels' must be a list of strings (one per row of the signals' last axis)",
                          view, "labels")
            out["labels"] = list(labels)
        if "image" in view:
            out["image"] = self.output(view, "image", pattern=False)
        if "overlays" in view:
            out["overlays"] = [self.overlay(o, view["overlays"], j)
                               for j, o in enumerate(self.items(view, "overlays"))]
        if "bounds" in view:
            b = view["bounds"]
            if not (isinstance(b, list) and len(b) == 4 and all(_number(v) for v in b)
                    and b[0] < b[2] and b[1] < b[3]):
                self.fail(f"'bounds' must be [xmin, ymin, xmax, ymax] with xmin < xmax, ymin < ymax, got {b!r}",
                          view, "bounds")
            out["bounds"] = [float(v) for v in b]
        if "layers" in view:
            out["layers"] = [self.layer(layer, view["layers"], j)
                             for j, layer in enumerate(self.items(view, "layers"))]
        return out

    def items(self, node, key):
        value = node[key]
        if not isinstance(value, list):
            self.fail(f"'{key}' must be a list", node, key)
        return value

    def overlay(self, node, parent, j) -> dict:
        self.line = line_of(parent, j, self.line)
        self.mapping(node, "an overlay", OVERLAY_KEYS)
        if "output" not in node:
            self.fail("an overlay needs 'output' (an output holding [x, y] points in image pixels)")
        out = {"output": self.output(node, "output")}
        self.styling(node, out)
        if "size" in node:
            out["size"] = self.number(node, "size", positive=True)
        return out

    def layer(self, node, parent, j) -> dict:
        self.line = line_of(parent, j, self.line)
        self.mapping(node, "an arena layer", LAYER_KEYS)
        kind = node.get("kind")
        if kind not in LAYER_KINDS:
            self.fail(f"an arena layer needs 'kind', one of {', '.join(LAYER_KINDS)}; got {kind!r}", node, "kind")
        if ("output" in node) == ("param" in node):
            self.fail("an arena layer takes its data from exactly one of 'output' or 'param'", node, "kind")
        out = {"kind": kind}
        if "output" in node:
            out["output"] = self.output(node, "output")
        else:
            name = self.text(node, "param")
            full = self.prefix + name
            if not self.params(full):
                self.fail(f"unknown parameter '{name}' (a graph parameter NAME or INSTANCE.PARAM)", node, "param")
            out["param"] = full
        self.styling(node, out)
        if "radius" in node:
            out["radius"] = self.number(node, "radius", positive=True)
        if "closed" in node:
            if not isinstance(node["closed"], bool):
                self.fail("'closed' must be true or false", node, "closed")
            out["closed"] = node["closed"]
        return out

    def styling(self, node, out):
        for key in ("color", "label"):
            if key in node:
                value = node[key]
                if key == "color" and isinstance(value, list) and all(isinstance(v, str) for v in value):
                    out[key] = list(value)
                else:
                    out[key] = self.text(node, key)
        if "labels" in node:
            labels = node["labels"]
            if not (isinstance(labels, list) and all(isinstance(v, str) for v in labels)):
                self.fail("'labels' must be a list of strings", node, "labels")
            out["labels"] = list(labels)
        if "marker" in node:
            if node["marker"] not in MARKERS:
                self.fail(f"'marker' must be one of {', '.join(MARKERS)}, got {node['marker']!r}", node, "marker")
            out["marker"] = node["marker"]

    def text(self, node, key) -> str:
        value = node[key]
        if not isinstance(value, str):
            self.fail(f"'{key}' must be a string, got {value!r}", node, key)
        return value

    def number(self, node, key, positive=False) -> float:
        value = node[key]
        if not _number(value) or (positive and value <= 0):
            self.fail(f"'{key}' must be a {'positive ' if positive else ''}number, got {value!r}", node, key)
        return float(value)

    def output(self, node, key, pattern=True) -> str:
        name = node[key]
        if not isinstance(name, str) or not name:
            self.fail(f"output names are strings, got {name!r}", node, key)
        full = self.prefix + name
        if any(c in full for c in "*?["):
            if not pattern:
                self.fail(f"'{name}': give one output here, not a pattern", node, key)
            if not any(fnmatch.fnmatchcase(o, full) for o in self.outputs):
                self.fail(f"pattern '{name}' matches no output", node, key)
        elif full not in self.outputs:
            self.fail(f"unknown output '{name}'{did_you_mean(full, self.outputs)}", node, key)
        return full


def _number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def resolve_views(views, output_names, param_value) -> list[dict]:
    """Views with output patterns expanded to full names and parameters to their values.

    ``output_names``: the names that can be shown (a run's outputs, or a recording's
    signals); a widget naming none of them is kept with empty lists, so the page can say
    what is missing.  ``param_value(name)`` returns a parameter's value or raises KeyError.
    """
    names = list(output_names)

    def expand(pattern):
        if any(c in pattern for c in "*?["):
            return [n for n in names if fnmatch.fnmatchcase(n, pattern)]
        return [pattern] if pattern in names else []

    resolved = []
    for view in views:
        v = dict(view)
        if "signals" in v:
            v["signals"] = [n for p in v["signals"] for n in expand(p)]
        if "image" in v:
            v["available"] = v["image"] in names
        if "signal" in v:
            v["available"] = v["signal"] in names
        if "parameter" in v:
            try:
                v["value"] = param_value(v["parameter"])
            except KeyError:
                v["value"] = None
        if "overlays" in v:
            v["overlays"] = [dict(o, outputs=expand(o["output"])) for o in v["overlays"]]
        if "layers" in v:
            layers = []
            for layer in v["layers"]:
                layer = dict(layer)
                if "output" in layer:
                    layer["outputs"] = expand(layer["output"])
                else:
                    try:
                        layer["value"] = param_value(layer["param"])
                    except KeyError:
                        layer["value"] = None
                layers.append(layer)
            v["layers"] = layers
        resolved.append(v)
    return resolved
