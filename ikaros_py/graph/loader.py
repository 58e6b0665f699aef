"""YAML graph files → a checked :class:`Graph` description.

The loader expands groups (a module entry with ``graph:`` instantiates another
file under a prefix), resolves parameter values (own value → ``--set`` override →
enclosing groups, innermost first → class default), substitutes ``${name}`` as
plain text, and checks every name, port and connection against the module
classes.  Shapes are the builder's business (see ``build.py``).
"""
from __future__ import annotations

import fnmatch
import hashlib
import math
import re
import warnings
from pathlib import Path

from ..errors import GraphError, did_you_mean, shown
from ..parameters import INT_LIMIT, ConversionError, RawText, is_integer, is_number, parse_text
from ..plugins import Registry, plugin_source
from .arithmetic import ExpressionError, evaluate
from .model import CODE_LABEL, OVERRIDE_WHERE, ConnectionSpec, Graph, GroupSpec, InstanceSpec, Where
from .schema import CONNECTION_KEYS, MODULE_KEYS, TOP_KEYS
from .selectors import SelectorError, parse_delay, parse_range, split_port
from .views import check_views
from .yaml_lines import MAX_DEPTH, MAX_VALUES, MarkedDict, MarkedList, line_of, load_yaml_file, load_yaml_text

NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")    # \Z, not $: "a\n" is not a name
SUBST_RE = re.compile(r"\$\{([^{}]*)\}")           # ${name} or ${arithmetic}, see arithmetic.py
NAME_ONLY_RE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*$")
GLOB_CHARS = re.compile(r"[*?\[]")
COUNT_KEYS = {"count", "item"}         # a list item {count: N, item: X} becomes N items (see _substitute)
MAX_COUNT = 100_000
MAX_INSTANCES = 100_000    # module instances one graph may build (each costs a few kB before any array)
GRAPH_KEYS = ("tick_duration", "ticks")   # top-level keys that --set reaches too
IKAROS_MAX_DELAY = 100                     # Ikaros's maximum_connection_delay (an .ikg's delays)


class _Scope:
    """The parameters of one group (or the top-level graph) during expansion."""

    def __init__(self, name: str, parent: "_Scope | None"):
        self.name, self.parent = name, parent
        self.values: dict = {}
        self.where: dict = {}
        self.declared: set = set()
        self.used: set = set()

    def lookup(self, key):
        scope = self
        while scope is not None:
            if key in scope.values:
                scope.used.add(key)
                return True, scope.values[key], scope.where[key]
            scope = scope.parent
        return False, None, None


class _Index(_Scope):
    """The scope of one copy of a ``count:`` entry (or list item): ``i`` = 1..N, all else
    from the enclosing scope."""

    def __init__(self, parent: "_Scope | None", i: int):
        super().__init__(parent.name if parent is not None else "", parent)
        self.values["i"], self.where["i"] = i, Where("count")
        self.declared.add("i")


def specialize(cls, full: str, values: dict, param_where: dict, where: Where) -> type:
    """``cls.specialize`` for one instance: the class whose ports fit its parameters."""
    def locate(param, message):
        at = param_where.get(param, where)
        return GraphError(f"module '{full}' ({cls.__name__}): parameter '{param}' {message}", at.file, at.line)
    return cls.specialize(values, locate)


def load_graph(source, overrides: dict | None = None, plugins=(), registry: Registry | None = None,
               base_dir=None, override_where: dict | None = None, prefix: str = "") -> Graph:
    """Load and check a graph: the one way in, for files, code and tests alike.

    ``source`` is a graph file (a path), a mapping with the keys of a graph file, or
    YAML text (a string holding a newline or starting with ``{``).  A mapping or
    text is checked exactly as a file is; its relative plugin files and group graph
    files are found from ``base_dir`` (default: the current directory) and errors
    name it ``<graph>``.  ``overrides`` maps ``instance.param`` (or ``group.param``,
    or a top-level graph parameter name) to a value; strings are parsed like
    command-line text.  ``plugins`` are extra plugin files, import paths or Module
    classes (as ``--plugin`` gives them; a mapping's ``plugins:`` may list classes
    too).  Raises :class:`~ikaros_py.errors.GraphError` with a file and line on bad
    input.  ``override_where`` maps an override's key to the ``(file, line)`` it was
    written at (a sweep spec's lines): the instances record that place, as for a value
    in a graph file, for the parameters it sets, instead of ``--set``.  ``prefix``
    (``"outer.inner."``) loads the graph as a group at that place: every instance,
    connection and record name under it, override keys too (``ModuleHarness`` gives a
    module the full name it has in its graph so, which seeds its ``rng``).
    """
    registry = registry or Registry()
    for spec in plugins:
        _add_plugin(registry, spec, Path.cwd(), "--plugin", None)
    loader = _Loader(registry, overrides or {})
    loader.override_where = dict(override_where or {})     # override key -> (file, line)
    loader.prefix = prefix
    for spec in plugins:
        loader.add_plugin_source(spec, Path.cwd())
    if base_dir is not None:
        loader.code_dir = Path(base_dir)
    if isinstance(source, dict):
        doc = _marked(source)
        return loader.load(CODE_LABEL, doc=doc, text=_fingerprint(doc))
    if isinstance(source, str) and ("\n" in source or source.lstrip().startswith("{")):
        return loader.load(CODE_LABEL, doc=load_yaml_text(source, CODE_LABEL), text=source)
    return loader.load(Path(source))


def _marked(value):
    """A mapping from code as the YAML loader's containers (no lines: errors give none).

    Held to the YAML loader's limits, since code may hand over anything: nesting deeper than
    ``MAX_DEPTH`` and a value that contains itself are GraphErrors (not RecursionError),
    mapping keys must be plain scalars as in YAML, and a container shared at many places is
    converted once and shared, its expanded size counted up to ``MAX_VALUES``."""
    done: dict[int, tuple] = {}          # id -> (converted, expanded size); keeps the originals alive
    open_ids: set[int] = set()

    def convert(v, depth):
        if not isinstance(v, (dict, list, tuple)):
            return v, 1
        key = id(v)
        if key in done:
            return done[key][0], done[key][1]
        if key in open_ids:
            raise GraphError(f"a {type(v).__name__} given in code contains itself (a recursive structure)",
                             CODE_LABEL)
        if depth > MAX_DEPTH:
            raise GraphError(f"a value given in code is nested more than {MAX_DEPTH} levels deep", CODE_LABEL)
        open_ids.add(key)
        size = 1
        if isinstance(v, dict):
            out = MarkedDict()
            for k, item in v.items():
                if not (k is None or isinstance(k, (str, int, float, bool))):
                    raise GraphError(f"mapping keys given in code must be plain values (text, numbers), got "
                                     f"{shown(k)} ({type(k).__name__})", CODE_LABEL)
                out[k], n = convert(item, depth + 1)
                size += n + 1
            out.lines = {}
        else:
            out = MarkedList()
            for item in v:
                converted, n = convert(item, depth + 1)
                out.append(converted)
                size += n
            out.lines = []
        open_ids.discard(key)
        if size > MAX_VALUES:
            raise GraphError(f"a value given in code expands to more than {MAX_VALUES} values", CODE_LABEL)
        done[key] = (out, size, v)
        return out, size

    return convert(value, 1)[0]


def _marked_override(key, value):
    """An override value given in code, held to the same limits as a mapping's (depth, cycles)."""
    if not isinstance(value, (dict, list, tuple)) or isinstance(value, (MarkedDict, MarkedList)):
        return value                      # a value from YAML (a sweep spec) is bounded already
    try:
        return _marked(value)
    except GraphError as exc:
        raise GraphError(f"--set {key}: {exc.message}", OVERRIDE_WHERE) from None


def _entry_line(value, index, line):
    """The line of the list entry at ``index`` (list indices) inside ``value``, as deep
    as the YAML recorded lines (a flow list ``[1, 2]`` has the line of its start)."""
    for i in index:
        if not isinstance(value, list) or i >= len(value):
            break
        line = line_of(value, i, line) or line
        value = value[i]
    return line


def _fingerprint(doc) -> str:
    """Text standing for a mapping's content in the recording's ``sources`` hashes."""
    import json
    def default(v):
        return f"{getattr(v, '__module__', '')}.{getattr(v, '__qualname__', repr(v))}"
    try:
        return json.dumps(doc, sort_keys=True, default=default)
    except TypeError:                     # keys of mixed types (1 and "a") cannot be sorted
        return json.dumps(doc, default=default)


def _port_hint(port, ports, word) -> str:
    """A did-you-mean for a port name, as for modules and parameters; with no close name,
    the class's ports of that kind (a class has a handful)."""
    hint = did_you_mean(port, ports)
    if hint or not ports:
        return hint or f"; the class has no {word}s"
    near = [p for p in ports if str(port).lower() in p.lower() or p.lower() in str(port).lower()]
    if len(ports) == 1:                       # the class's only input (or output) is the one meant
        near = list(ports)
    if len(near) == 1:
        return f"; did you mean '{near[0]}'?"
    return f"; its {word}s: {', '.join(ports)}"


def _add_plugin(registry: Registry, spec, base_dir, file, line):
    """A plugin file or import path (a string), or a Module class given in code.  A plugin
    file not found beside the graph is looked for in IKAROS_PY_PATH and the built-in graphs."""
    if isinstance(spec, type):
        registry.add_class(spec, file=file, line=line)
    elif isinstance(spec, (str, Path)):
        from ..plugins import _is_file
        if file != "--plugin" and _is_file(str(spec)) and base_dir is not None and not (Path(base_dir) / spec).is_file():
            from ..builtins import find_beside_or_builtin
            found, looked = find_beside_or_builtin(str(spec), Path(base_dir))
            if found is None:
                raise GraphError(f"plugin file not found: {Path(base_dir) / spec} ({looked})", file, line)
            spec = found
        registry.add_plugin(str(spec), base_dir=base_dir, file=file, line=line)
    else:
        raise GraphError(f"plugin entries are file paths, module names or Module classes, got {shown(spec)}",
                         file, line)


class _Loader:
    def __init__(self, registry: Registry, overrides: dict):
        self.registry = registry
        self.overrides = {k: (RawText(v) if isinstance(v, str) and not isinstance(v, RawText) else
                              _marked_override(k, v)) for k, v in overrides.items()}
        # `--set ticks=N` / `--set tick_duration=S` set the graph's own keys, not parameters.
        self.key_overrides = {k: self.overrides.pop(k) for k in GRAPH_KEYS if k in self.overrides}
        for key in self.overrides:
            if not isinstance(key, str) or not all(NAME_RE.match(p) for p in key.split(".")):
                raise GraphError(f"--set {key}: expected NAME.PARAM=VALUE with dotted names", OVERRIDE_WHERE)
        self.consumed: set = set()
        self.counted = 0                 # modules and list items made by count: so far
        self.instances: dict[str, InstanceSpec] = {}
        self.groups: dict[str, GroupSpec] = {}
        self.connections: list[ConnectionSpec] = []
        self.targets: dict[str, Where] = {}
        self.ranged_targets: dict[str, bool] = {}   # input -> every connection into it so far is Ikaros-ranged
        self.record: list = []
        self.views: list = []          # (views node, file, line, prefix), checked once every module is known
        self.sources: dict[str, str] = {}
        self._parsed: dict[str, tuple] = {}          # resolved path -> (document, text)
        self.code_dir = Path.cwd()        # the base of relative files named by a graph given in code
        self.ikaros_files: set = set()    # .ikg files read: Ikaros meanings (see _ikaros_* below)

    def add_plugin_source(self, spec, base_dir) -> None:
        """The plugin file's content hash joins the graph files' in ``sources`` (meta.json)."""
        found = plugin_source(self.registry, spec, base_dir)
        if found is not None:
            self.sources[found[0]] = found[1]

    # -- entry ----------------------------------------------------------------------
    def load(self, path: Path, doc=None, text=None) -> Graph:
        top = _Scope("", None)
        doc, file = self._read(path, stack=()) if doc is None else self._check_top(doc, str(path), text)
        dt = self._graph_key(doc, file, "tick_duration", 1.0)
        if not (is_number(dt) and math.isfinite(dt) and dt > 0):
            raise self._key_error("tick_duration", f"'tick_duration' must be a positive number of seconds, "
                                  f"got {shown(dt)}", doc, file)
        self.tick_duration = float(dt)      # known before the modules: a duration in ticks needs it
        self._expand(doc, file, prefix=getattr(self, "prefix", ""), scope=top, entry_params=None, entry_file=None, stack=(file,))
        self._check_overrides(top)
        self._place_overrides()
        ticks = self._graph_key(doc, file, "ticks", None)
        if ticks is not None and not (is_integer(ticks) and 0 < ticks < INT_LIMIT):
            raise self._key_error("ticks", f"'ticks' must be a positive integer, got {shown(ticks)}", doc, file)
        views = self._check_views(top)
        return Graph(path=str(path), instances=self.instances, connections=self.connections,
                     groups=self.groups, record=self.record, params=dict(top.values), ticks=ticks,
                     tick_duration=self.tick_duration, sources=self.sources, views=views,
                     ikaros=bool(getattr(doc, "ikaros", False)),
                     ikaros_start=bool(getattr(doc, "ikaros_start", False)),
                     ikaros_stop=int(getattr(doc, "ikaros_stop", -1)))

    def _check_views(self, top) -> list[dict]:
        outputs = [f"{name}.{o}" for name, inst in self.instances.items() for o in inst.cls.outputs]

        def has_param(full):
            inst, _, param = full.rpartition(".")
            if not inst:
                return full in top.values
            return inst in self.instances and param in self.instances[inst].params

        views = []
        for node, file, line, prefix in self.views:
            views += check_views(node, file, line, prefix, outputs, has_param)
        return views

    def _graph_key(self, doc, file, key, default):
        """A top-level key's value: ``--set KEY=VALUE`` over the file's over ``default``."""
        if key not in self.key_overrides:
            return doc.get(key, default)
        value = self.key_overrides[key]
        if isinstance(value, RawText):
            try:
                value = parse_text(value)
            except GraphError:
                pass         # stays text: the key's check names it
        return value

    def _key_error(self, key, message, doc, file) -> GraphError:
        """A bad graph key, located where it was set (the file's line, or --set)."""
        if key in self.key_overrides:
            return GraphError(f"{message} (--set {key}={self.key_overrides[key]})", OVERRIDE_WHERE)
        return GraphError(message, file, line_of(doc, key))

    def _place_overrides(self) -> None:
        """Each instance's ``--set`` parameters at the place ``override_where`` gives for their
        override: the exact ``INSTANCE.PARAM`` key, else the innermost group or graph override
        of that name the instance inherits.  Done once every instance is loaded, so the
        loader's own errors name ``--set`` as before."""
        where_of = getattr(self, "override_where", None)
        if not where_of:
            return
        for full, inst in self.instances.items():
            for pname, where in list(inst.param_where.items()):
                if where.file != OVERRIDE_WHERE:
                    continue
                at = where_of.get(f"{full}.{pname}")
                if at is None:
                    inherited = [k for k in where_of if k.rsplit(".", 1)[-1] == pname
                                 and (k == pname or full.startswith(k.rsplit(".", 1)[0] + "."))]
                    at = where_of[max(inherited, key=len)] if inherited else None
                if at is not None:
                    inst.param_where[pname] = Where(*at)

    def _read(self, path: Path, stack):
        # A group file instantiated many times (count: 40) is parsed once: the expansion
        # only reads the parsed document, never changes it.
        key = str(Path(path).resolve())
        if key not in self._parsed:
            if Path(path).suffix.lower() == ".ikg":
                from .ikg import read_ikg          # Ikaros's XML: the same document, Ikaros meanings
                self._parsed[key] = read_ikg(path)
                self.ikaros_files.add(str(path))
            else:
                self._parsed[key] = load_yaml_file(path)
        doc, text = self._parsed[key]
        return self._check_top(doc, str(path), text)

    def _check_top(self, doc, file, text):
        self.sources[file] = hashlib.sha256(text.encode()).hexdigest()
        if not isinstance(doc, MarkedDict):
            raise GraphError("a graph file must be a mapping with 'modules:' (and optionally "
                             "'connections:', 'record:', 'params:' ...)", file, line_of(doc, default=1))
        for key in doc:
            if key not in TOP_KEYS:
                raise GraphError(f"unknown key '{key}'{did_you_mean(key, TOP_KEYS)}", file, line_of(doc, key))
        return doc, file

    # -- expansion ------------------------------------------------------------------
    def _dir_of(self, file) -> Path:
        """Where relative plugin and group files of ``file`` are found."""
        return self.code_dir if file == CODE_LABEL else Path(file).parent

    def _expand(self, doc, file, prefix, scope, entry_params, entry_file, stack):
        base_dir = self._dir_of(file)
        plugins = doc.get("plugins", [])
        if not isinstance(plugins, list):
            raise GraphError("'plugins' must be a list of files or module names", file, line_of(doc, "plugins"))
        for i, spec in enumerate(plugins):
            _add_plugin(self.registry, spec, base_dir, file, line_of(plugins, i))
            self.add_plugin_source(spec, base_dir)

        self._fill_scope(doc, file, prefix, scope, entry_params, entry_file)

        modules = doc.get("modules", MarkedDict())
        if not isinstance(modules, dict):
            raise GraphError("'modules' must be a mapping of instance names to {class: ...} or "
                             "{graph: ...}", file, line_of(doc, "modules"))
        for name, entry in modules.items():
            line = line_of(modules, name)
            if not isinstance(name, str) or not NAME_RE.match(name):
                raise GraphError(f"invalid instance name {shown(name)}: use letters, digits and _", file, line)
            if not isinstance(entry, dict):
                raise GraphError(f"module '{prefix + name}' must be a mapping with 'class:' or 'graph:'", file, line)
            if "count" in entry:
                # count: N makes instances NAME1 .. NAMEN; ${i} is 1 .. N inside the entry
                at = Where(file, line_of(entry, "count", line))
                n = self._count(entry["count"], scope, at, f"'count' of module '{prefix + name}'")
                if "class" in entry and len(self.instances) + n > MAX_INSTANCES:   # before making any
                    self._too_many(at, f"'count' of module '{prefix + name}' ({n})")
                before = len(self.instances)
                for k in range(1, n + 1):
                    self._add_entry(prefix, f"{name}{k}", entry, file, line, _Index(scope, k), stack)
                    if k == 1 and before + n * (len(self.instances) - before) > MAX_INSTANCES:
                        # the first copy tells what every copy costs: refuse the estimate, not at the end
                        self._too_many(at, f"'count' of group '{prefix + name}' ({n} copies of "
                                       f"{len(self.instances) - before} modules, estimated from the first)")
            else:
                self._add_entry(prefix, name, entry, file, line, scope, stack)

        connections = doc.get("connections", [])
        if not isinstance(connections, list):
            raise GraphError("'connections' must be a list of {from: A.OUT, to: B.IN}",
                             file, line_of(doc, "connections"))
        for i, conn in enumerate(connections):
            self._add_connection(conn, file, line_of(connections, i), prefix, scope)

        record = doc.get("record", [])
        if isinstance(record, str):
            record = [record]
        if not isinstance(record, list):
            raise GraphError("'record' must be a list of output name patterns", file, line_of(doc, "record"))
        for i, pattern in enumerate(record):
            if not isinstance(pattern, str):
                raise GraphError(f"record patterns are strings, got {shown(pattern)}", file, line_of(record, i))
            self.record.append((prefix + pattern, Where(file, line_of(record, i, line_of(doc, "record")))))
        if "views" in doc:
            self.views.append((doc["views"], file, line_of(doc, "views"), prefix))

    def _add_entry(self, prefix, name, entry, file, line, scope, stack):
        """One module or group entry of a ``modules:`` mapping under its (full) name."""
        full = prefix + name
        if full in self.instances or full in self.groups:
            raise GraphError(f"duplicate instance name '{full}'", file, line)
        for key in entry:
            if key not in MODULE_KEYS:
                raise GraphError(f"unknown key '{key}' in module '{full}'{did_you_mean(key, MODULE_KEYS)}",
                                 file, line_of(entry, key, line))
        has_class, has_graph = "class" in entry, "graph" in entry
        if has_class == has_graph:
            what = "both 'class' and 'graph'" if has_class else "neither 'class' nor 'graph'"
            raise GraphError(f"module '{full}' has {what}: give exactly one", file, line)
        params = entry.get("params", MarkedDict())
        if params is None:
            params = MarkedDict()
        if not isinstance(params, dict):
            raise GraphError(f"'params' of '{full}' must be a mapping", file, line_of(entry, "params", line))
        if has_class:
            self._add_instance(full, entry, params, file, line, scope)
        else:
            self._add_group(full, entry, params, file, line, scope, stack)

    def _too_many(self, where, what):
        raise GraphError(f"{what}: the graph would build more than {MAX_INSTANCES} module instances "
                         f"({len(self.instances)} so far), the budget of one graph (it would take minutes and "
                         "gigabytes before the first tick); use fewer or array-valued modules", where.file,
                         where.line)

    def _count(self, value, scope, where, what) -> int:
        """A repetition count: a non-negative integer, or ${...} giving one."""
        value = self._substitute(value, scope, where)
        if isinstance(value, RawText):
            try:
                value = parse_text(value)
            except GraphError:
                pass
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_COUNT:
            raise GraphError(f"{what} must be an integer in 0..{MAX_COUNT}, got {shown(value)}", where.file,
                             where.line)
        self.counted += value        # counts nest (a counted group of counted modules): bound their product
        if self.counted > MAX_VALUES:
            raise GraphError(f"{what}: the counts of this graph make more than {MAX_VALUES} modules and items "
                             "in all", where.file, where.line)
        return value

    def _fill_scope(self, doc, file, prefix, scope, entry_params, entry_file):
        """A group's parameters: file defaults < instantiating entry < --set."""
        defaults = doc.get("params", MarkedDict())
        if defaults is None:
            defaults = MarkedDict()
        if not isinstance(defaults, dict):
            raise GraphError("'params' must be a mapping of parameter names to values", file, line_of(doc, "params"))
        layers = [(defaults, file, scope.parent)]
        if entry_params is not None:
            layers.append((entry_params, entry_file, scope.parent))
        for values, vfile, lookup_scope in layers:
            for key, value in values.items():
                where = Where(vfile, line_of(values, key))
                if not isinstance(key, str) or not NAME_RE.match(key):
                    raise GraphError(f"invalid parameter name {shown(key)}", where.file, where.line)
                try:
                    scope.values[key] = self._substitute(value, lookup_scope, where)
                except GraphError:
                    if vfile not in self.ikaros_files:
                        raise
                    scope.values[key] = value     # Ikaros: may name a sibling attribute (_ikaros_own_refs)
                scope.where[key] = where
                scope.declared.add(key)
        if file in self.ikaros_files:
            self._ikaros_own_refs(defaults, scope)
        for key, value in self.overrides.items():
            head, _, param = key.rpartition(".")
            if head + ("." if head else "") == prefix and "." not in param:
                scope.values[param] = value
                scope.where[param] = Where(OVERRIDE_WHERE)
                self.consumed.add(key)

    def _add_instance(self, full, entry, params, file, line, scope):
        if len(self.instances) >= MAX_INSTANCES:
            self._too_many(Where(file, line), f"module '{full}'")
        cls_name = entry["class"]
        if not isinstance(cls_name, str):
            raise GraphError(f"'class' of '{full}' must be a class name", file, line_of(entry, "class", line))
        ikaros = file in self.ikaros_files
        if ikaros:
            cls_name, cls, params = self._ikaros_class(full, entry, params, file, line, scope)
        else:
            cls = self.registry.get(cls_name, file, line_of(entry, "class", line))
        label = f"module '{full}' ({cls_name})"
        for key in params:
            if key not in cls.parameters:
                raise GraphError(f"{label} has no parameter '{key}'{did_you_mean(key, cls.parameters)}",
                                 file, line_of(params, key, line))
        values, param_where = {}, {}
        texts = {}
        for pname, decl in cls.parameters.items():
            okey = f"{full}.{pname}"
            if okey in self.overrides:
                self.consumed.add(okey)
                raw, where = self.overrides[okey], Where(OVERRIDE_WHERE)
            elif pname in params:
                where = Where(file, line_of(params, pname, line))
                raw = self._substitute(params[pname], scope, where)
            else:
                found, raw, where = scope.lookup(pname)
                if not found:
                    if decl.required:
                        raise GraphError(f"{label}: parameter '{pname}' is required", file, line)
                    values[pname] = decl.resolve(decl.default, self.tick_duration)
                    continue
            if ikaros and where.file in self.ikaros_files:
                from .ikg import ikaros_value
                if isinstance(raw, str):
                    texts[pname] = raw           # Ikaros's text of it (its check sum counts a string's bytes)
                raw = ikaros_value(decl, raw)
            try:
                values[pname] = decl.convert(raw, self.tick_duration)
            except ConversionError as exc:
                shown = f" (--set {okey})" if where.file == OVERRIDE_WHERE else ""
                raise GraphError(f"{label}: parameter '{pname}' {exc}{shown}", where.file,
                                 _entry_line(raw, exc.index, where.line)) from None
            param_where[pname] = where
        for pname, decl in cls.parameters.items():     # defaults that follow another parameter
            if decl.default_when and pname not in param_where:
                values[pname] = decl.default_for(values, self.tick_duration)
        for key in self.overrides:
            if key.startswith(full + ".") and key not in self.consumed:
                param = key[len(full) + 1:]
                raise GraphError(f"--set {key}: {label} has no parameter '{param}'"
                                 f"{did_you_mean(param, cls.parameters)}", OVERRIDE_WHERE)
        cls = specialize(cls, full, values, param_where, Where(file, line))
        self.instances[full] = InstanceSpec(full, cls, values, Where(file, line), param_where,
                                            group=scope.name)
        if texts:
            self.instances[full].ikaros_texts = texts     # not a field: only ikaros_checksum.py reads it

    def _ikaros_own_refs(self, defaults, scope):
        """Ikaros looks ``@name`` up from the element itself: ``zz="@z" z="123"`` on one group.
        The group's attributes that named another were left as text; resolve them in this
        scope now (a few passes: chains, in any order)."""
        for _ in range(8):
            pending = [k for k in defaults if isinstance(scope.values.get(k), str) and "${" in scope.values[k]]
            if not pending:
                return
            for key in pending:
                try:
                    scope.values[key] = self._substitute(scope.values[key], scope, scope.where[key])
                except GraphError:
                    pass                  # still unresolved: reported where it is used

    def _ikaros_class(self, full, entry, params, file, line, scope):
        """An .ikg module's class (``class="Add"`` is ``ikaros.Add`` when that exists, ``@x``
        indirection allowed) and its parameters, without the attributes the class does not
        declare (Ikaros ignores those: editor positions, notes)."""
        from .group_port import GroupPort
        from .ikg import PORT_CLASS
        cline = line_of(entry, "class", line)
        name = self._substitute(entry["class"], scope, Where(file, cline))
        if not isinstance(name, str) or not name.strip():
            raise GraphError(f"'class' of '{full}' must be a class name, got {shown(name)}", file, cline)
        name = name.strip()
        if name == PORT_CLASS:
            cls = GroupPort
        else:
            try:
                cls = self.registry.get("ikaros." + name, file, cline)
            except GraphError:
                cls = self.registry.get(name, file, cline)
        kept = MarkedDict((k, v) for k, v in params.items() if k in cls.parameters)
        kept.line, kept.lines = getattr(params, "line", line), getattr(params, "lines", {})
        return name, cls, kept

    def _add_group(self, full, entry, params, file, line, scope, stack):
        ref = entry["graph"]
        gline = line_of(entry, "graph", line)
        if isinstance(ref, dict) and getattr(ref, "ikaros", False):
            # an inline <group> of an .ikg file: its document is already parsed
            sub = _Scope(full, scope)
            self.groups[full] = GroupSpec(full, file, {}, Where(file, line))
            self._expand(ref, file, full + ".", sub, params, file, stack)
            self.groups[full].params = dict(sub.values)
            self._check_group_overrides(full, sub)
            return
        if not isinstance(ref, str):
            raise GraphError(f"'graph' of '{full}' must be a file path", file, gline)
        child = self._dir_of(file) / self._substitute(ref, scope, Where(file, gline))
        child_key = str(child.resolve())
        if any(str(Path(s).resolve()) == child_key for s in stack):
            chain = " -> ".join(Path(s).name for s in stack + (str(child),))
            raise GraphError(f"group file includes itself: {chain}", file, gline)
        if not child.is_file():         # not beside the graph: IKAROS_PY_PATH, then the built-in graphs
            from ..builtins import find_beside_or_builtin
            found, looked = find_beside_or_builtin(self._substitute(ref, scope, Where(file, gline)),
                                                   self._dir_of(file))
            if found is None:
                raise GraphError(f"group file not found: {child} ({looked})", file, gline)
            child = found
        doc, child_file = self._read(child, stack)
        sub = _Scope(full, scope)
        self.groups[full] = GroupSpec(full, child_file, {}, Where(file, line))
        self._expand(doc, child_file, full + ".", sub, params, file, stack + (child_file,))
        self.groups[full].params = dict(sub.values)
        self._check_group_overrides(full, sub)

    def _check_group_overrides(self, full, sub):
        for key, where in sub.where.items():
            if where.file == OVERRIDE_WHERE and key not in sub.declared and key not in sub.used:
                known = sorted(sub.declared | {p for i in self.instances.values()
                                               if i.name.startswith(full + ".") for p in i.cls.parameters})
                raise GraphError(f"--set {full}.{key}: group '{full}' has no parameter '{key}' and no "
                                 f"module inside it uses one{did_you_mean(key, known)}", OVERRIDE_WHERE)

    # -- connections ----------------------------------------------------------------
    def _endpoint(self, text, kind, file, line, prefix):
        if not isinstance(text, str) or "." not in text:
            raise GraphError(f"connection '{kind}' must be INSTANCE.PORT, got {shown(text)}", file, line)
        inst_name, _, port = text.rpartition(".")
        full = prefix + inst_name
        inst = self.instances.get(full)
        if inst is None:
            hint = did_you_mean(full, list(self.instances) + list(self.groups))
            what = "a group, not a module: name a module inside it" if full in self.groups else "no such module"
            raise GraphError(f"connection {kind} '{text}': {what} '{full}'{hint}", file, line)
        ports = inst.cls.outputs if kind == "from" else inst.cls.inputs
        if port not in ports:
            word = "output" if kind == "from" else "input"
            raise GraphError(f"unknown {word} '{port}' of module '{full}' ({inst.class_name})"
                             f"{_port_hint(port, ports, word)}", file, line)
        return full, port

    def _add_connection(self, conn, file, line, prefix, scope):
        if not isinstance(conn, dict):
            raise GraphError("a connection must be a mapping {from: A.OUT, to: B.IN, delay: 0}", file, line)
        for key in conn:
            if key not in CONNECTION_KEYS:
                raise GraphError(f"unknown key '{key}' in connection{did_you_mean(key, CONNECTION_KEYS)}",
                                 file, line_of(conn, key, line))
        for key in ("from", "to"):
            if key not in conn:
                raise GraphError(f"connection without '{key}'", file, line)
        ikaros = file in self.ikaros_files
        dline = line_of(conn, "delay", line)
        delay = self._substitute(conn.get("delay", 1 if ikaros else 0), scope, Where(file, line))
        if isinstance(delay, RawText):
            delay = int(delay) if delay.isdigit() else delay
        if isinstance(delay, str) and not isinstance(delay, RawText) and (ikaros or ":" in delay or "[" in delay):
            try:
                delays = parse_delay(delay, IKAROS_MAX_DELAY if ikaros else None)   # "3", "10:20" (Ikaros)
            except SelectorError as exc:
                raise GraphError(str(exc), file, dline) from None
            if len(delays) == 1 and delays[0] < INT_LIMIT:
                delay, delays = delays[0], ()
        else:
            delays = ()
        if delays:
            delay = min(delays)
        elif not (is_integer(delay) and 0 <= delay < INT_LIMIT):
            raise GraphError(f"delay must be a non-negative integer number of ticks, got {shown(delay)}",
                             file, dline)
        label = conn.get("label", "")
        if not isinstance(label, str):
            raise GraphError(f"a connection's label is text, got {shown(label)}", file, line_of(conn, "label", line))
        ends, sels = {}, {}
        missing = []
        for kind in ("from", "to"):
            text = self._substitute(conn[kind], scope, Where(file, line))
            kline = line_of(conn, kind, line)
            if isinstance(text, str) and text.rstrip().endswith("]") and "." not in text[text.find("["):]:
                text, sel_text = split_port(text)
                try:
                    sels[kind] = parse_range(sel_text.strip(), f"{'source' if kind == 'from' else 'target'} "
                                                               "selector")
                except SelectorError as exc:
                    raise GraphError(f"connection {kind} '{conn[kind]}': {exc}", file, kline) from None
            else:
                sels[kind] = ()
            if ikaros and isinstance(text, str):
                text = self._ikaros_port(text, kind, prefix)
                why = self._ikaros_missing(text, kind, prefix)
                if why is not None:
                    missing.append(why)
                    continue
            ends[kind] = self._endpoints(text, kind, file, kline, prefix)
        if missing:
            # Ikaros's PruneConnections: a connection from or to a port that does not exist is
            # dropped with a note ("Pruning A=>B"), not an error (an input left unconnected may be)
            warnings.warn(f"{file}:{line}: Pruning {prefix}{conn['from']}=>{prefix}{conn['to']} "
                          f"({'; '.join(missing)})", RuntimeWarning, stacklevel=2)
            return
        ranged = ikaros or bool(sels["from"] or sels["to"] or delays)
        if len(ends["from"]) > 1 and len(ends["to"]) > 1:
            raise GraphError("a connection may use a pattern on one side only (many outputs to one multiple "
                             "input, or one output to many inputs)", file, line)
        if len(ends["from"]) > 1:
            for dst, inp in ends["to"]:
                if not self.instances[dst].cls.inputs[inp].multiple:
                    raise GraphError(f"connection from '{conn['from']}': the pattern matches {len(ends['from'])} "
                                     f"outputs, but input '{dst}.{inp}' ({self.instances[dst].class_name}) takes "
                                     "one connection (it is not a multiple input)", file, line_of(conn, "from", line))
        written = delay
        if ikaros and delay == 1 and not delays:
            delay = self._ikaros_port_delay(ends["from"])
        for src, out in ends["from"]:
            for dst, inp in ends["to"]:
                target = f"{dst}.{inp}"
                # Ikaros: several connections into one input each write their part (selectors,
                # flatten, stack); a YAML whole-array connection may feed a plain input once.
                if target in self.targets and not self.instances[dst].cls.inputs[inp].multiple and \
                        not (ranged and self.ranged_targets.get(target, True)):
                    raise GraphError(f"input '{target}' is connected twice (first at {self.targets[target]})",
                                     file, line)
                self.targets[target] = Where(file, line)
                self.ranged_targets[target] = self.ranged_targets.get(target, True) and ranged
                self.connections.append(ConnectionSpec(src, out, dst, inp, delay, Where(file, line),
                                                       source_sel=sels["from"], target_sel=sels["to"],
                                                       delays=delays, label=label, ikaros=ikaros))
                if written != delay:
                    self.connections[-1].ikaros_delay = written     # as Ikaros schedules it (its check sum)

    def _ikaros_port_delay(self, sources) -> int:
        """Ikaros's delay 1 out of a group <output> already fed through a delayed connection
        acts as delay 0 (its port buffer was filled earlier in the same tick; measured against
        Ikaros 3: delays 1 then 1 give 1, 2 then 1 give 2, 1 then 2 give 3)."""
        from .group_port import GroupPort
        for src, _ in sources:
            inst = self.instances.get(src)
            if inst is None or not issubclass(inst.cls, GroupPort) or inst.params.get("kind") != "output":
                return 1
            feeding = [c for c in self.connections if c.target == src]
            if not feeding or min(c.delay for c in feeding) < 1:
                return 1
        return 0

    def _ikaros_port(self, text, kind, prefix):
        """An .ikg endpoint naming a group's <input>/<output> (``INPUT`` inside the group,
        ``Group.INPUT`` outside) -> that port module's OUTPUT (as a source) or INPUT (as a target)."""
        from .group_port import GroupPort
        inst = self.instances.get(prefix + text)
        if inst is not None and issubclass(inst.cls, GroupPort):
            return f"{text}.{'OUTPUT' if kind == 'from' else 'INPUT'}"
        return text

    def _ikaros_missing(self, text, kind, prefix) -> str | None:
        """Why an .ikg connection's end names no port (no such module or port), None if it does."""
        if GLOB_CHARS.search(text):
            return None
        inst_name, _, port = text.rpartition(".")
        inst = self.instances.get(prefix + inst_name) if inst_name else None
        if inst is None:
            if inst_name and prefix + inst_name not in self.groups:
                return f"no module '{prefix}{inst_name}'"
            return f"no group port '{prefix}{text}'"      # a group's <input>/<output> it does not declare
        ports = inst.cls.outputs if kind == "from" else inst.cls.inputs
        if port not in ports:
            return f"no {'output' if kind == 'from' else 'input'} '{port}' of '{prefix}{inst_name}'"
        return None

    def _endpoints(self, text, kind, file, line, prefix):
        """[(instance, port)] named by ``text``: one INSTANCE.PORT, or a glob pattern over
        full port names (``scout*.attentive_tracker.prediction``) in graph order."""
        if not isinstance(text, str) or not GLOB_CHARS.search(text):
            return [self._endpoint(text, kind, file, line, prefix)]
        pattern = prefix + text
        found = []
        for full, inst in self.instances.items():
            if not full.startswith(prefix):
                continue
            for port in (inst.cls.outputs if kind == "from" else inst.cls.inputs):
                if fnmatch.fnmatchcase(f"{full}.{port}", pattern):
                    found.append((full, port))
        if not found:
            word = "output" if kind == "from" else "input"
            raise GraphError(f"connection {kind} '{text}': the pattern matches no {word}", file, line)
        return found

    # -- substitution ---------------------------------------------------------------
    def _substitute(self, value, scope, where: Where, memo=None):
        """Replace ``${name}`` by a group parameter and ``${expression}`` by its value
        (arithmetic over numbers and parameters, see arithmetic.py): the typed value when it
        is the whole string, plain text otherwise.  In a list, an item ``{count: N, item:
        X}`` becomes N copies of X with ``${i}`` = 1..N.  Never evaluates code.

        A list or mapping without ``${}`` or counts is returned as it is, not copied, and
        one that YAML aliases share is substituted once per scope (``memo``): an
        alias-heavy value stays linear in what the file holds."""
        if isinstance(value, (list, dict)):
            memo = {} if memo is None else memo
            key = id(value)
            if key not in memo:
                memo[key] = self._substitute_container(value, scope, where, memo)
            return memo[key]
        if isinstance(value, str):
            if "${" not in value:
                return value
            whole = SUBST_RE.fullmatch(value)
            if whole:
                return self._value_of(whole.group(1), scope, where)

            def text(match):
                return str(self._value_of(match.group(1), scope, where))
            return type(value)(SUBST_RE.sub(text, value)) if isinstance(value, RawText) else SUBST_RE.sub(text, value)
        return value

    def _substitute_container(self, value, scope, where, memo):
        if isinstance(value, list):
            items = []
            for v in value:
                if isinstance(v, dict) and set(v) == COUNT_KEYS:
                    n = self._count(v["count"], scope, where, "'count' of a list item {count: N, item: X}")
                    items.extend(self._substitute(v["item"], _Index(scope, k), where) for k in range(1, n + 1))
                else:
                    items.append(self._substitute(v, scope, where, memo))
            if len(items) == len(value) and all(a is b for a, b in zip(items, value)):
                return value
            out = MarkedList(items)
            out.line, out.lines = getattr(value, "line", 0), getattr(value, "lines", [])
            return out
        items = {k: self._substitute(v, scope, where, memo) for k, v in value.items()}
        if all(items[k] is v for k, v in value.items()):
            return value
        out = MarkedDict(items)
        out.line, out.lines = getattr(value, "line", 0), getattr(value, "lines", {})
        return out

    def _value_of(self, text, scope, where):
        """What ``${text}`` stands for: a parameter's value, or an arithmetic result."""
        name = NAME_ONLY_RE.fullmatch(text)
        if name:
            return self._lookup(name.group(1), scope, where)

        def number(n):
            value = self._lookup(n, scope, where)
            if isinstance(value, RawText):           # from --set: read as YAML
                try:
                    value = parse_text(value)
                except GraphError:
                    pass
            elif isinstance(value, str) and where.file in self.ikaros_files:
                try:
                    value = float(value)             # an .ikg attribute is text: "3" in @base*10
                    value = int(value) if value.is_integer() else value
                except ValueError:
                    pass
            return value
        try:
            return evaluate(text, number)
        except ExpressionError as exc:
            raise GraphError(f"'${{{text}}}': {exc}", where.file, where.line) from None

    def _lookup(self, name, scope, where):
        found, value, _ = scope.lookup(name) if scope is not None else (False, None, None)
        if not found:
            raise GraphError(f"'${{{name}}}' has no value: no enclosing group or graph defines "
                             f"parameter '{name}'", where.file, where.line)
        return value

    # -- leftovers ------------------------------------------------------------------
    def _check_overrides(self, top):
        for key, where in top.where.items():
            if where.file == OVERRIDE_WHERE and key not in top.declared and key not in top.used:
                raise GraphError(f"--set {key}: the graph has no parameter '{key}' and no module "
                                 f"inherits one{did_you_mean(key, top.declared)}", OVERRIDE_WHERE)
        for key in self.overrides:
            if key in self.consumed:
                continue
            head = key.rpartition(".")[0]
            names = list(self.instances) + list(self.groups)
            raise GraphError(f"--set {key}: no module or group named '{head}'{did_you_mean(head, names)}",
                             OVERRIDE_WHERE)
