"""Ikaros ``.ikg`` files -> the same document the YAML loader reads.

An ``.ikg`` file is Ikaros's XML: a root ``<group>`` whose attributes are parameters
inherited by everything inside, ``<module name= class= ...attributes>``,
``<connection source= target= delay= label=>``, nested (inline) ``<group>``s or
``external=`` group files, group ``<input>``/``<output>`` ports, and ``<view>``s of
``<widget>``s.  :func:`read_ikg` parses one safely and returns a document with the
keys of a YAML graph file (``params``, ``modules``, ``connections``, ``ticks``,
``tick_duration``, ``views``), every key and item carrying its line, marked
``ikaros = True`` so that the loader gives it Ikaros's meanings (default delay 1,
``class="Add"`` is ``ikaros.Add``, attributes a class does not declare are ignored,
values are Ikaros text: matrix strings, ``yes``/``no``; see loader.py).

Safety: expat with every DTD, entity and external reference refused (``<!DOCTYPE``
and ``<!ENTITY`` are errors, not expanded), and bounds on size, depth and element
count; errors are :class:`GraphError` at the file and line.
"""
from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

from ..errors import GraphError
from .yaml_lines import MAX_DEPTH, MAX_VALUES, MarkedDict, MarkedList

MAX_BYTES = 64 * 2**20          # an .ikg file larger than this is refused before parsing
MAX_ELEMENTS = MAX_VALUES       # elements and attributes in one file
PORT_CLASS = "ikaros-group-port"    # the class name the loader gives a group's <input>/<output>

# Root and group attributes that are Ikaros settings, not parameters (kept out of params).
GROUP_SETTINGS = {"name", "stop", "tick_duration", "start", "real_time", "external", "description", "threads"}
MODULE_SETTINGS = {"name", "class", "description"}
IKAROS_TRUE = {"true", "yes", "on", "1"}
IKAROS_FALSE = {"false", "no", "off", "0", ""}

# The page's widgets an Ikaros widget class maps onto (the rest are reported once, ignored):
# Ikaros's WebUI class -> the page's type. The sliders set one parameter (the page's ``slider``).
WIDGET_MAP = {"plot": "plot", "table": "table", "image": "image", "bar-graph": "bar", "heat-map": "heatmap",
              "grid": "grid", "event-raster": "raster", "polar-plot": "polar",
              "slider-horizontal": "slider", "slider-vertical": "slider", "slider": "slider"}
# Ikaros widget attribute -> the page's key, per page type (numbers; a value Ikaros computes, "@x", is left out)
WIDGET_NUMBERS = {"bar": (("y_min", "ymin"), ("y_max", "ymax")), "heatmap": (("value_min", "vmin"), ("value_max", "vmax")),
                  "grid": (("value_min", "vmin"), ("value_max", "vmax")), "raster": (("threshold", "threshold"),),
                  "slider": (("min", "min"), ("max", "max"), ("step", "step"))}
ONE_SIGNAL = ("heatmap", "grid")        # the page's types that show one output (``signal``)

_INDIRECT = re.compile(r"@([A-Za-z_][A-Za-z0-9_]*)")
_ARITH = re.compile(r"[0-9A-Za-z_@.\s+\-*/()%]+\Z")


@dataclass
class Element:
    """One XML element: tag, attributes, the line of the tag and of each attribute."""

    tag: str
    attrs: dict
    line: int
    attr_lines: dict
    children: list = field(default_factory=list)
    parent: "Element | None" = field(default=None, repr=False)

    def lookup(self, name):
        """An attribute here or on an enclosing element (Ikaros's inheritance), else None."""
        el = self
        while el is not None:
            if name in el.attrs:
                return el.attrs[name]
            el = el.parent
        return None

    def child_group(self, name):
        for c in self.children:
            if c.tag == "group" and c.attrs.get("name") == name:
                return c
        return None


def parse_xml(text: str, file: str) -> Element:
    """The element tree of ``text``, parsed by expat with DTDs, entities and external
    references refused; depth and element count bounded."""
    if len(text) > MAX_BYTES:
        raise GraphError(f"the file is larger than {MAX_BYTES // 2**20} MiB", file, 1)
    data = text.encode("utf-8")
    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[Element] = []
    roots: list[Element] = []
    count = [0]
    line_starts = [0] + [m.end() for m in re.finditer(rb"\n", data)]

    def line_at(offset):
        import bisect
        return bisect.bisect_right(line_starts, offset)

    def refuse(what):
        def handler(*_args):
            raise GraphError(f"{what} are not allowed in a graph file (no DTD, no entities, no external "
                             "references)", file, parser.CurrentLineNumber)
        return handler

    def start(tag, attrs):
        count[0] += 1 + len(attrs)
        line = parser.CurrentLineNumber
        if count[0] > MAX_ELEMENTS:
            raise GraphError(f"more than {MAX_ELEMENTS} elements and attributes", file, line)
        if len(stack) >= MAX_DEPTH:
            raise GraphError(f"XML nested more than {MAX_DEPTH} levels deep", file, line)
        attr_lines = {}
        begin = parser.CurrentByteIndex
        end = data.find(b">", begin)
        tag_text = data[begin:end if end >= 0 else len(data)]
        for name in attrs:
            m = re.search(rb"[\s]" + re.escape(name.encode()) + rb"\s*=\s*(\"[^\"]*\"|'[^']*')", tag_text)
            attr_lines[name] = line_at(begin + m.start() + 1) if m else line
            raw = m.group(1)[1:-1] if m else b""
            if b"\n" in raw and b"&" not in raw:
                # XML turns a new line in an attribute into a space; an Ikaros matrix string's
                # '#' comment runs to the end of the line, so keep the lines as written.
                attrs[name] = raw.decode("utf-8")
        el = Element(tag, dict(attrs), line, attr_lines, parent=stack[-1] if stack else None)
        (stack[-1].children if stack else roots).append(el)
        stack.append(el)

    def end(_tag):
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = refuse("DOCTYPE declarations")
    parser.EntityDeclHandler = refuse("entity declarations")
    parser.UnparsedEntityDeclHandler = refuse("entity declarations")
    parser.ExternalEntityRefHandler = refuse("external entity references")
    parser.SkippedEntityHandler = refuse("entity references")
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        raise GraphError(f"not well-formed XML: {expat.errors.messages[exc.code]}", file, exc.lineno) from None
    if not roots:
        raise GraphError("an .ikg file must hold one <group> element", file, 1)
    return roots[0]


def read_ikg(path) -> tuple[MarkedDict, str]:
    """An .ikg file as (document, text): the document has the keys of a YAML graph file."""
    path = Path(path)
    file = str(path)
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise GraphError(f"the file is larger than {MAX_BYTES // 2**20} MiB", file, 1)
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise GraphError(f"not UTF-8 text ({exc.reason})", file, 1) from None
    except OSError as exc:
        raise GraphError(f"cannot read the graph file: {exc.strerror}", file) from None
    root = parse_xml(text, file)
    if root.tag != "group":
        raise GraphError(f"the main element is <{root.tag}> but must be <group> in an .ikg file", file, root.line)
    return Translator(file, path.parent).group(root, top=True), text


def _md(items=(), line=0) -> MarkedDict:
    d = MarkedDict()
    d.line, d.lines = line, {}
    for k, v, ln in items:
        d[k] = v
        d.lines[k] = ln
    return d


def _ml(line=0) -> MarkedList:
    out = MarkedList()
    out.line, out.lines = line, []
    return out


def ikaros_text(value: str) -> str:
    """An attribute's text with Ikaros's ``@name`` indirection as the loader's ``${name}``:
    ``"@gain"`` is the parameter ``gain`` of an enclosing group, ``"@cc+1000"`` arithmetic on it.
    Dotted paths (``.Group.@name``, ``@a.@b``) stay as they are (not supported: the text is
    then the value, and a typed parameter reports it)."""
    if "@" not in value:
        return value
    if re.fullmatch(r"\s*@[A-Za-z_][A-Za-z0-9_]*\s*", value):
        return "${" + value.strip()[1:] + "}"
    if "." not in value and _ARITH.fullmatch(value):
        return "${" + _INDIRECT.sub(r"\1", value) + "}"
    return value


_PATH = re.compile(r"\s*(\.?)(@?[A-Za-z_][A-Za-z0-9_]*(?:\.@?[A-Za-z_][A-Za-z0-9_]*)*)\.@([A-Za-z_][A-Za-z0-9_]*)\s*")


def resolve_path(value: str, where: Element, depth: int = 0):
    """Ikaros's dotted indirection: ``.Epi.@EpiName.@robotType`` (from the root),
    ``Settings.@type.@data`` (from the nearest enclosing group so named, or holding a group
    so named): each ``@name`` on the way is the attribute ``name`` looked up from there
    outwards, naming the next group; the last ``@name`` is the value (itself resolved again
    if it is a path).  None when ``value`` is not such a path or does not resolve."""
    braced = re.fullmatch(r"\s*\{(.*)\}\s*", value)
    if braced:                 # {.Group.@name.attr}: the same path, its last part a plain attribute name
        inner = braced.group(1)
        head, _, tail = inner.rpartition(".")
        if head and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", tail):
            value = f"{head}.@{tail}"
    m = _PATH.fullmatch(value)
    if not m or depth > 16:
        return None
    absolute, parts, last = m.group(1), m.group(2).split("."), m.group(3)

    def name_of(part, at):
        if part.startswith("@"):
            v = at.lookup(part[1:])
            if v is None:
                return None
            r = resolve_path(v, at, depth + 1)
            return (r if r is not None else v).strip()
        return part

    root = where
    while root.parent is not None:
        root = root.parent
    first = name_of(parts[0], where)
    if first is None:
        return None
    if absolute:
        at = root if root.attrs.get("name") == first else root.child_group(first)
    else:
        at, el = None, where
        while el is not None and at is None:
            if el.tag == "group" and el.attrs.get("name") == first:
                at = el
            else:
                at = el.child_group(first)
            el = el.parent
    for part in parts[1:]:
        if at is None:
            return None
        name = name_of(part, at)
        at = at.child_group(name) if name is not None else None
    if at is None:
        return None
    v = at.lookup(last)
    while v is not None and re.fullmatch(r"\s*@[A-Za-z_][A-Za-z0-9_]*\s*", v) and depth < 16:
        v, depth = at.lookup(v.strip()[1:]), depth + 1      # "@y" there: y as seen from there
    if v is None:
        return None
    again = resolve_path(v, at, depth + 1)
    return again if again is not None else v


def _attribute_params(el: Element, settings) -> MarkedDict:
    """An element's attributes as parameters, less its own settings and ``_`` comments, with
    ``.@name`` paths and ``{...}`` resolved where they point (each at its attribute's line)."""
    params = _md(line=el.line)
    for k, v in el.attrs.items():
        if k in settings or k.startswith("_"):
            continue
        path = resolve_path(v, el) if ".@" in v or v.lstrip().startswith("{") else None
        params[k] = ikaros_text(path if path is not None else v)
        params.lines[k] = el.attr_lines[k]
    return params


class Translator:
    """Ikaros elements -> the YAML loader's document (one per group)."""

    def __init__(self, file: str, base: Path):
        self.file, self.base = file, base
        self.ignored_widgets: set = set()
        self.path: list[str] = []          # the names of the groups being translated, outermost first

    def group(self, el: Element, top=False) -> MarkedDict:
        f = self.file
        self.path.append(el.attrs.get("name", "?"))
        try:
            return self._group(el, top, f)
        finally:
            self.path.pop()

    def _group(self, el, top, f) -> MarkedDict:
        doc = _md(line=el.line)
        doc.ikaros = True
        doc.ikaros_file = f
        doc["params"], doc.lines["params"] = _attribute_params(el, GROUP_SETTINGS), el.line
        if top:
            doc.ikaros_stop = -1
            if "stop" in el.attrs:
                stop = _stop_ticks(el.attrs["stop"], f, el.attr_lines["stop"])
                doc.ikaros_stop = stop
                if stop > 0:          # 0: set up and stop (no tick), -1: no limit
                    doc["ticks"], doc.lines["ticks"] = stop, el.attr_lines["stop"]
            if "tick_duration" in el.attrs:
                text = el.attrs["tick_duration"]
                try:
                    dt = float(text)
                except ValueError:
                    dt = float("nan")
                if not (math.isfinite(dt) and dt > 0):
                    raise GraphError(f'Invalid tick duration "{text}". Expected a finite positive number of '
                                     "seconds.", f, el.attr_lines["tick_duration"])
                doc["tick_duration"], doc.lines["tick_duration"] = dt, el.attr_lines["tick_duration"]
            doc.ikaros_start = el.attrs.get("start", "").strip().lower() in IKAROS_TRUE
            threads = el.attrs.get("threads")
            if threads is not None and not re.fullmatch(r"\s*\+?[1-9]\d*\s*", threads):
                # Ikaros's worker threads: one executor thread here, but a bad value is still bad
                raise GraphError(f'Invalid thread pool size "{threads}". Expected a positive integer.',
                                 f, el.attr_lines["threads"])
        modules = _md(line=el.line)
        connections = _ml(el.line)
        views = _ml(el.line)
        for child in el.children:
            tag = child.tag
            if tag.startswith("_"):
                continue                  # Ikaros: an element whose tag starts with _ is a comment
            if tag == "module":
                name = self._name(child, "module")
                self._unique(modules, name, child)
                entry = _md(line=child.line)
                cls = child.attrs.get("class")
                if cls is None:
                    raise GraphError(f"module '{name}' has no class", f, child.line)
                entry["class"], entry.lines["class"] = ikaros_text(cls), child.attr_lines["class"]
                entry["params"], entry.lines["params"] = _attribute_params(child, MODULE_SETTINGS), child.line
                modules[name], modules.lines[name] = entry, child.line
            elif tag == "group":
                name = self._name(child, "group")
                self._unique(modules, name, child)
                if "external" in child.attrs:
                    ext = child.attrs["external"]
                    entry = _md([("graph", ext, child.attr_lines["external"])], child.line)
                    gparams = _md(line=child.line)
                    for k, v in child.attrs.items():
                        if k in GROUP_SETTINGS or k.startswith("_"):
                            continue
                        gparams[k] = ikaros_text(v)
                        gparams.lines[k] = child.attr_lines[k]
                    entry["params"], entry.lines["params"] = gparams, child.line
                else:
                    entry = _md([("graph", self.group(child), child.line)], child.line)
                modules[name], modules.lines[name] = entry, child.line
            elif tag in ("input", "output"):
                name = self._name(child, tag)
                for bad in ("size", "shape") if tag == "output" else ():
                    if bad in child.attrs:
                        raise GraphError(f'Output "{name}" in group "{".".join(self.path)}" can not have a '
                                         f"{bad} attribute (a group output takes the shape of what feeds it)",
                                         f, child.attr_lines[bad])
                self._unique(modules, name, child)
                entry = _md([("class", PORT_CLASS, child.line)], child.line)
                pparams = _md([("kind", tag, child.line)], child.line)
                for k in ("stack", "flatten", "size"):
                    if k in child.attrs:
                        pparams[k] = ikaros_text(child.attrs[k])
                        pparams.lines[k] = child.attr_lines[k]
                entry["params"], entry.lines["params"] = pparams, child.line
                modules[name], modules.lines[name] = entry, child.line
            elif tag == "connection":
                conn = _md(line=child.line)
                for key, attr in (("from", "source"), ("to", "target")):
                    if attr not in child.attrs:
                        raise GraphError(f"connection without '{attr}'", f, child.line)
                    conn[key], conn.lines[key] = child.attrs[attr], child.attr_lines[attr]
                for attr in ("delay", "label"):
                    if attr in child.attrs:
                        conn[attr], conn.lines[attr] = child.attrs[attr], child.attr_lines[attr]
                connections.append(conn)
                connections.lines.append(child.line)
            elif tag in ("view", "widget"):
                self._views(child, views)
            elif tag in ("parameter", "description", "author", "files", "link", "limitation", "bug"):
                continue                  # documentation elements of class files
            else:
                raise GraphError(f"unknown element <{tag}> in an .ikg group (expected module, group, "
                                 "connection, input, output, view; an element whose tag starts with _ "
                                 "is a comment)", f, child.line)
        doc["modules"], doc.lines["modules"] = modules, el.line
        doc["connections"], doc.lines["connections"] = connections, el.line
        if views:
            doc["views"], doc.lines["views"] = views, el.line
        if top and self.ignored_widgets:
            warnings.warn(f"{f}: Ikaros widgets ignored (no widget of the page matches): "
                          f"{', '.join(sorted(self.ignored_widgets))}", stacklevel=2)
        return doc

    def _views(self, el, views):
        for w in ([el] if el.tag == "widget" else el.children):
            if w.tag.startswith("_") or w.tag != "widget":
                continue
            kind = w.attrs.get("class", "")
            view = self._widget(w, WIDGET_MAP.get(kind))
            if view is None:
                self.ignored_widgets.add(kind or "(no class)")
                continue
            views.append(view)
            views.lines.append(w.line)

    def _widget(self, w, mapped):
        """One Ikaros ``<widget>`` as a ``views:`` entry, None when the page has no counterpart
        for it (its class, or a source or parameter Ikaros computes: ``@x``, selections, several)."""
        if mapped is None:
            return None
        view = _md([("type", mapped, w.line)], w.line)
        if w.attrs.get("title"):
            view["title"], view.lines["title"] = w.attrs["title"], w.attr_lines["title"]
        if mapped == "slider":
            name = self._parameter_name(w.attrs.get("parameter", ""))
            count = w.attrs.get("count", w.attrs.get("control_count", "1")).strip()
            select = w.attrs.get("select", w.attrs.get("select_x", "0")).strip()
            if name is None or count not in ("", "1") or select not in ("", "0"):
                return None
            view["parameter"], view.lines["parameter"] = name, w.attr_lines["parameter"]
        else:
            source = w.attrs.get("source", "")
            if not source or "@" in source or "[" in source:
                return None
            names = [s.strip() for s in source.split(",") if s.strip()]
            if mapped == "image":
                view["image"], view.lines["image"] = names[0], w.attr_lines["source"]
            elif mapped in ONE_SIGNAL:
                if len(names) != 1:
                    return None
                view["signal"], view.lines["signal"] = names[0], w.attr_lines["source"]
            else:
                sig = _ml(w.line)
                for s in names:
                    sig.append(s)
                    sig.lines.append(w.attr_lines["source"])
                view["signals"], view.lines["signals"] = sig, w.attr_lines["source"]
        for attr, key in WIDGET_NUMBERS.get(mapped, ()):
            if attr == "y_min" and w.attrs.get("auto_range", "yes").strip().lower() in IKAROS_TRUE:
                break                      # Ikaros's bar graph ignores y_min/y_max while auto_range is on
            try:
                value = float(w.attrs[attr])
            except (KeyError, ValueError):
                continue
            if math.isfinite(value):
                view[key], view.lines[key] = value, w.attr_lines[attr]
        for lo, hi in (("ymin", "ymax"), ("vmin", "vmax"), ("min", "max")):
            if lo in view and hi in view and not view[lo] < view[hi]:
                del view[lo], view[hi]     # an empty range in an Ikaros file: the page's own range instead
        if mapped in ("bar", "raster", "polar", "table", "plot") and w.attrs.get("labels", "").strip():
            labels = _ml(w.line)
            for text in w.attrs["labels"].split(","):
                labels.append(text.strip())
                labels.lines.append(w.attr_lines["labels"])
            view["labels"], view.lines["labels"] = labels, w.attr_lines["labels"]
        return view

    def _parameter_name(self, text):
        """A widget's ``parameter``: ``Module.param`` (relative to this group) or Ikaros's
        absolute ``.Top.Group.Module.param`` inside this group; None otherwise."""
        text = text.strip()
        if not text or "@" in text or "," in text or "[" in text:
            return None
        if text.startswith("."):
            parts, here = text[1:].split("."), self.path
            if parts[:len(here)] != here or len(parts) < len(here) + 2:
                return None
            return ".".join(parts[len(here):])
        return text if "." in text else None

    def _name(self, el, what):
        name = el.attrs.get("name")
        if not name:
            raise GraphError(f"a <{what}> must have a name", self.file, el.line)
        return name

    def _unique(self, modules, name, el):
        if name in modules:
            raise GraphError(f"duplicate name '{name}' in this group (first at line {modules.lines[name]})",
                             self.file, el.line)


def _stop_ticks(text, file, line) -> int:
    """Ikaros's ``stop``: run ticks 0 .. stop-1; 0 sets up and stops, -1 means no limit."""
    t = text.strip()
    if not re.fullmatch(r"\+?\d+|-1", t):
        raise GraphError(f'Invalid stop tick "{text}". Expected -1 or a non-negative integer.', file, line)
    return int(t)


def ikaros_bool(text: str):
    t = text.strip().lower()
    if t in IKAROS_TRUE:
        return True
    if t in IKAROS_FALSE:
        return False
    return text


def parse_matrix(text: str):
    """An Ikaros matrix string as nested lists of floats: ``"1, 2; 3, 4"`` -> [[1, 2], [3, 4]],
    ``"1, 2, 3"`` -> [1, 2, 3] (one row: a vector); rows are separated by ``;`` (a new line
    is white space), ``#`` starts a comment to the end of the line, ragged rows are padded
    with 0 to the longest, as Ikaros pads them.  Raises ValueError on an entry that is not
    a number, or values not separated by ``,`` or ``;``."""
    t = text.strip()
    if t == "":
        return []
    if t.startswith("["):              # a bracketed literal: [[[1, 2], [3, 4]], [[5, 6], [7, 8]]]
        import json
        if not re.fullmatch(r"[\[\]0-9eE+\-.,\s]*", t):
            raise ValueError(f"not a matrix literal: {text!r}")
        value = json.loads(t)
        return value
    t = "\n".join(line.split("#", 1)[0] for line in t.split("\n")).strip()   # '#': comment to end of line
    rows = [r for r in t.split(";") if r.strip()]      # rows by ';' only: a new line is white space
    parsed = []
    for r in rows:
        items = [x.strip() for x in r.split(",")]
        if any(x == "" for x in items) and len(items) > 1:
            items = [x for x in items if x != ""]
        for x in items:
            if re.search(r"\s", x):
                raise ValueError(f"'{x}': values must be separated by ',' or ';' (as Ikaros requires)")
        parsed.append([float(x) for x in items if x != ""])
    if len(parsed) == 1 and ";" not in t:
        return parsed[0]
    width = max((len(r) for r in parsed), default=0)
    return [r + [0.0] * (width - len(r)) for r in parsed]


def ikaros_value(decl, value):
    """An attribute's text as what parameter ``decl`` takes, read as Ikaros reads it:
    numbers (and arithmetic), ``yes``/``no`` booleans, matrix strings for lists/arrays.
    Anything else (already typed, or text that does not read) is returned unchanged, for
    the parameter's own check to report."""
    if not isinstance(value, str):
        return value
    kind = decl.type
    if kind == "str":
        return value
    if kind == "bool":
        return ikaros_bool(value)
    if kind in ("float", "int"):
        t = value.strip()
        try:
            number = float(t)
        except ValueError:
            return _arithmetic(t, value)
        if kind == "int" and number.is_integer():
            return int(number)
        return number
    if kind in ("list", "array"):
        try:
            m = parse_matrix(value)
        except ValueError:
            return value
        if kind == "list" and decl.items == "str":
            return [s.strip() for s in value.split(",")]
        return m
    return value


def _arithmetic(t, value):
    """``5*10+1`` as Ikaros evaluates it (through the loader's safe arithmetic)."""
    from .arithmetic import ExpressionError, evaluate
    if not _ARITH.fullmatch(t) or not re.search(r"\d", t):
        return value
    try:
        return evaluate(t, lambda name: (_ for _ in ()).throw(ExpressionError(f"unknown name '{name}'")))
    except Exception:
        return value
