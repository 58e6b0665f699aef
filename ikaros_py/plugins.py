"""Finding module classes: built-ins, plugin files or import paths, entry points.

A class name is looked up in this order:

1. the built-in modules: the package named by ``BUILTIN_PACKAGE`` exposes a
   ``CATALOG`` mapping class names to ``"module.path:Class"`` (imported on use);
2. plugins a graph (``plugins:``) or the user (``--plugin``) names: a ``.py`` file
   or an importable module; every Module subclass defined in it is registered;
3. installed distributions' entry points in the group ``ikaros_py.modules``
   (name = class name, value = ``"pkg.mod:Class"``), loaded on use.

Nothing is imported that nothing names.
"""
from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import inspect
import sys
import traceback
from pathlib import Path

import numpy as np

from .errors import GraphError, describe_exception, did_you_mean
from .module import BINDING_ATTRIBUTE, FLAT_ATTRIBUTE, Module

BUILTIN_PACKAGE = "ikaros_py.modules"
ENTRY_POINT_GROUP = "ikaros_py.modules"


def check_module_class(cls) -> list[str]:
    """What is wrong with a module class, as sentences a plugin author can act on."""
    if not (inspect.isclass(cls) and issubclass(cls, Module)):
        return [f"{cls!r} is not a subclass of ikaros_py.Module"]
    problems = []
    ports = (*cls.inputs.values(), *cls.outputs.values())
    attrs, names = {p.attr for p in ports}, {p.name for p in ports}
    own = {k for klass in cls.__mro__[:cls.__mro__.index(Module)] for k in vars(klass)}   # not Module's own
    reserved = ((BINDING_ATTRIBUTE, attrs | names, "its per-instance state", ""),
                (FLAT_ATTRIBUTE, attrs, "the ports' flat views (self.flat.PORT)",
                 " (a port may keep the name with Input(name='flat') on another attribute)"))
    for name, taken, what, hint in reserved:
        if name in own or name in taken or name in cls.parameters:
            problems.append(f"{cls.__name__} uses the name '{name}', which the kernel reserves for {what}; "
                            f"rename it{hint}")
    if cls.tick is Module.tick:
        problems.append(f"{cls.__name__} does not implement tick(self)")
    attrs = [p.attr for p in cls.inputs.values()] + [p.attr for p in cls.outputs.values()] + list(cls.parameters)
    clashes = sorted({a for a in attrs if attrs.count(a) > 1})
    if clashes:
        problems.append(f"{cls.__name__} uses the attribute {', '.join(map(repr, clashes))} for two ports or "
                        "parameters (an input and an output may share a port name: give one "
                        "name='...' and another attribute)")
    shared = set(cls.parameters) & (set(cls.inputs) | set(cls.outputs))
    if shared:
        problems.append(f"{cls.__name__}: {', '.join(map(repr, sorted(shared)))} is both a parameter and a port")
    for out in cls.outputs.values():
        if out.shape is None:
            problems.append(f"output '{out.name}' of {cls.__name__} declares no shape "
                            "(give shape=(3,), shape='x' for 'same as input x', or a rule)")
        elif isinstance(out.shape, str) and out.shape not in cls.inputs and out.shape not in cls.parameters:
            problems.append(f"output '{out.name}' of {cls.__name__} has shape '{out.shape}', "
                            "which is neither an input nor a parameter")
        elif isinstance(out.shape, (tuple, list)):
            for dim in out.shape:
                if isinstance(dim, str) and dim not in cls.parameters:
                    problems.append(f"output '{out.name}' of {cls.__name__}: shape entry '{dim}' "
                                    "is not a parameter")
        if isinstance(out.dtype, str) and out.dtype in cls.inputs:
            continue
        try:
            np.dtype(out.dtype)
        except TypeError:
            problems.append(f"output '{out.name}' of {cls.__name__}: unknown dtype {out.dtype!r}")
    return problems


def builtin_catalog() -> dict[str, str]:
    """The built-in package's ``CATALOG``; its absence is an error saying how to install.

    The built-in modules live in the checkout's ``modules/`` folder, which only an
    install maps to ``ikaros_py.modules`` (``[tool.setuptools.package-dir]``): a kernel
    imported from an uninstalled checkout finds no built-in module at all.
    """
    try:
        package = importlib.import_module(BUILTIN_PACKAGE)
    except ModuleNotFoundError as exc:
        if exc.name is None or not BUILTIN_PACKAGE.startswith(exc.name):
            raise
        import ikaros_py
        raise GraphError(f"the built-in modules ({BUILTIN_PACKAGE}) are not installed: ikaros_py is imported "
                         f"from {Path(ikaros_py.__file__).parent}, which is not an installed ikaros-py; "
                         "install it (in the checkout: pip install -e .)", "ikaros_py") from None
    catalog = getattr(package, "CATALOG", None)
    if not isinstance(catalog, dict):
        raise GraphError(f"{BUILTIN_PACKAGE} ({package.__file__}) has no CATALOG of module classes",
                         "ikaros_py")
    return catalog


class Registry:
    """Module classes by name, in lookup order (built-ins, plugins, entry points)."""

    def __init__(self, entry_points: bool = True):
        self._builtin: dict[str, str] = {}
        self._plugin: dict[str, tuple[type, str]] = {}
        self._code: dict[str, tuple[type, str]] = {}       # classes given in code: looked up first
        self._entry: dict[str, importlib.metadata.EntryPoint] = {}
        self._loaded: dict[str, type] = {}
        self._plugin_sources: set[str] = set()
        self.plugin_hashes: dict[str, str] = {}    # plugin file -> sha256 of its content (meta.json sources)
        self._file_of: dict[str, str] = {}         # plugin key -> its file
        self._add_builtins()
        if entry_points:
            self._add_entry_points()

    # -- sources --------------------------------------------------------------------
    def _add_builtins(self):
        self._builtin.update(builtin_catalog())

    def _add_entry_points(self):
        for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
            self._entry.setdefault(ep.name, ep)

    def add_plugin(self, spec: str, base_dir=None, file=None, line=None) -> list[str]:
        """Import a plugin file or module and register its Module subclasses.

        Two plugins defining a class of the same name are refused, both named; the file's
        content hash is kept in ``plugin_hashes`` (a graph's ``sources``)."""
        key = plugin_key(spec, base_dir)
        if key in self._plugin_sources:
            return []
        module, origin = import_plugin(spec, base_dir, file, line)
        self._plugin_sources.add(key)
        found = []
        for cls in classes_defined_in(module):
            problems = check_module_class(cls)
            if problems:
                raise GraphError(f"plugin {origin}: " + "; ".join(problems), file, line)
            known = self._plugin.get(cls.__name__)
            if known is not None and known[0] is not cls:
                # keyed by class name, the second would silently run as the first everywhere
                raise GraphError(f"two plugins define a module class named '{cls.__name__}': {known[1]} and "
                                 f"{origin}; rename one of them", file, line)
            self._plugin[cls.__name__] = (cls, origin)
            found.append(cls.__name__)
        path = getattr(module, "__file__", None)
        if path and Path(path).is_file():
            path = origin if _is_file(spec) else str(path)
            self.plugin_hashes[path] = _hash_file(path)
            self._file_of[key] = path
        if not found:
            raise GraphError(f"plugin {origin} defines no Module subclass", file, line)
        return found

    def add_class(self, cls, file=None, line=None) -> str:
        """Register a Module class given in code (a graph mapping's ``plugins:``)."""
        problems = check_module_class(cls)
        if problems:
            raise GraphError(f"plugin class {getattr(cls, '__qualname__', cls)!r}: " + "; ".join(problems), file, line)
        origin = f"{cls.__module__}.{cls.__qualname__}"
        known = self._code.get(cls.__name__)
        if known is not None and known[0] is not cls:
            raise GraphError(f"two plugin classes are named '{cls.__name__}': {known[1]} and {origin}", file, line)
        self._code[cls.__name__] = (cls, origin)
        return cls.__name__

    # -- lookup ---------------------------------------------------------------------
    def names(self) -> list[str]:
        return sorted(set(self._code) | set(self._builtin) | set(self._plugin) | set(self._entry))

    def origin(self, name: str) -> str:
        if name in self._code:
            return self._code[name][1]
        if name in self._builtin:
            return "built-in"
        if name in self._plugin:
            return self._plugin[name][1]
        if name in self._entry:
            return f"entry point {self._entry[name].value}"
        return "?"

    def get(self, name: str, file=None, line=None) -> type:
        if name in self._loaded:
            return self._loaded[name]
        if name in self._code:              # the very class the caller gave: checked when added
            return self._code[name][0]
        try:
            if name in self._builtin:
                mod_path, _, attr = self._builtin[name].partition(":")
                cls = getattr(importlib.import_module(mod_path), attr)
            elif name in self._plugin:
                cls = self._plugin[name][0]
            elif name in self._entry:
                cls = self._entry[name].load()
            else:
                raise GraphError(f"unknown module class '{name}'{did_you_mean(name, self.names())}"
                                 " (see 'ikaros-py modules')", file, line)
        except GraphError:
            raise
        except BaseException as exc:    # sys.exit() in a plugin must not decide our exit code
            if isinstance(exc, KeyboardInterrupt):    # Ctrl-C keeps its meaning; the rest is theirs
                raise
            raise GraphError(f"module class '{name}' ({self.origin(name)}) failed to load: "
                             f"{_exc_summary(exc)}", file, line) from None
        problems = check_module_class(cls)
        if problems:
            raise GraphError(f"module class '{name}' ({self.origin(name)}): " + "; ".join(problems), file, line)
        self._loaded[name] = cls
        return cls


def _hash_file(path) -> str:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return "unreadable"


def plugin_source(registry, spec, base_dir=None):
    """(file, sha256) of a plugin ``spec`` already added to ``registry``, or None (a class
    given in code, a module without a file)."""
    if not isinstance(spec, (str, Path)):
        return None
    path = registry._file_of.get(plugin_key(str(spec), base_dir))
    return None if path is None else (path, registry.plugin_hashes[path])


def _is_file(spec: str) -> bool:
    return spec.endswith(".py") or "/" in spec or "\\" in spec


def plugin_key(spec, base_dir=None) -> str:
    spec = str(spec)
    if not _is_file(spec):
        return spec
    path = Path(spec)
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    return str(path.resolve())


def import_plugin(spec, base_dir=None, file=None, line=None):
    """Import a plugin file (relative to base_dir) or module; returns (module, origin)."""
    spec = str(spec)
    if _is_file(spec):
        path = Path(plugin_key(spec, base_dir))
        if not path.is_file():
            raise GraphError(f"plugin file not found: {path}", file, line)
        mod_name = "ikaros_plugin_" + path.stem + "_" + hashlib.sha1(str(path).encode()).hexdigest()[:8]
        try:
            module_spec = importlib.util.spec_from_file_location(mod_name, path)
            module = importlib.util.module_from_spec(module_spec)
            sys.modules[mod_name] = module
            module_spec.loader.exec_module(module)
        except BaseException as exc:  # any import failure is the plugin's, reported with its place
            sys.modules.pop(mod_name, None)
            if isinstance(exc, KeyboardInterrupt):    # Ctrl-C keeps its meaning; the rest is theirs
                raise
            raise GraphError(f"plugin {path} failed to import: {_exc_summary(exc, path)}", file, line) from None
        return module, str(path)
    try:
        module = importlib.import_module(spec)
    except BaseException as exc:
        if isinstance(exc, KeyboardInterrupt):    # Ctrl-C keeps its meaning; the rest is theirs
            raise
        raise GraphError(f"plugin module '{spec}' failed to import: {_exc_summary(exc)}",
                         file, line) from None
    return module, getattr(module, "__file__", spec) or spec


def classes_defined_in(module) -> list[type]:
    """The Module subclasses a module defines (not those it imports)."""
    return [obj for obj in vars(module).values()
            if inspect.isclass(obj) and issubclass(obj, Module) and obj is not Module
            and obj.__module__ == module.__name__]


def _exc_summary(exc: BaseException, path: Path | None = None) -> str:
    """``Type: message`` plus the line of the plugin file where it happened."""
    where = ""
    if isinstance(exc, SyntaxError) and exc.lineno:
        where = f" (line {exc.lineno})"
    else:
        for frame in reversed(traceback.extract_tb(exc.__traceback__)):
            if Path(frame.filename).resolve() == path:
                where = f" (line {frame.lineno})"
                break
    return f"{describe_exception(exc)}{where}"
