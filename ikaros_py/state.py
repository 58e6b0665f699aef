"""A run's state as data: capture, save, check, load (``Runtime.save_state``/``load_state``).

What the state is:

- the kernel's part: the clock (ticks completed), every delay buffer and ring of past
  values (rings in age order, so any executor can take them), and per instance every
  output array and ``self.rng``'s bit-generator state (JSON integers);
- each module's part: the attributes its class declares ``State`` (ikaros_py/module.py),
  recursively through helper objects whose classes declare ``State`` themselves.

The file is one zip (an ``.npz``: numpy's own format, read with ``allow_pickle=False``)
holding ``state.json`` and one ``.npy`` member per array.  ``state.json`` has the format
version, the tick, the seed, the versions of the distributions, the graph's digest (its
instances, classes, parameters and connections; not ``ticks`` or ``record:``) and per
instance its class, digest and state, every array named by its member with its dtype and
shape.  Never pickle, never executed: loading parses and checks everything (the zip's
CRCs catch a truncated or damaged file; shapes, dtypes and the type of every value are
compared with what the freshly built instance holds) before it changes anything, and a
bad file is a :class:`~ikaros_py.errors.GraphError` naming the file and the instance.

Value encoding in ``state.json``: JSON null, booleans, integers and strings as they are;
a finite float as a JSON number (Python writes the shortest repr, which reads back
exactly); ``{"float": "nan"|"inf"|"-inf"}``; ``[...]`` a list; ``{"tuple": [...]}``;
``{"dict": [[key, value], ...]}``; ``{"array": member, "dtype", "shape"}`` (a numpy
scalar has ``"scalar": true``); ``{"generator": bit_generator_state}``;
``{"object": class name, "state": {attr: value}}`` for a helper object; ``{"absent": true}``
for a declared attribute not set yet.  Every JSON object in a value is one of these tags.
"""
from __future__ import annotations

import fnmatch
import hashlib
import json
import math
import os
import zipfile
from pathlib import Path

import numpy as np

from .errors import GraphError, RunError, shown
from .module import declared_state

FORMAT = "ikaros-py state"
FORMAT_VERSION = 1
JSON_MEMBER = "state.json"


class StateFileError(GraphError):
    """A state file that cannot be loaded (bad input: exit 2)."""


# -- digests --------------------------------------------------------------------------------
def _canonical(value) -> str:
    from .recording import strict_json
    return json.dumps(strict_json(value), sort_keys=True, separators=(",", ":"))


def instance_digest(spec) -> str:
    """sha256 of an instance's class and resolved parameters."""
    cls = spec.cls
    text = _canonical({"class": f"{cls.__module__}.{cls.__qualname__}", "params": spec.params})
    return hashlib.sha256(text.encode()).hexdigest()


def graph_digest(graph) -> str:
    """sha256 of what a state belongs to: the instances (names, classes, parameters), the
    connections and the tick duration (not ``ticks``, ``record:`` or ``views:``)."""
    parts = {"tick_duration": graph.tick_duration,
             "instances": {n: instance_digest(s) for n, s in graph.instances.items()},
             "connections": [[c.source, c.output, c.target, c.input, c.delay] for c in graph.connections]}
    return hashlib.sha256(_canonical(parts).encode()).hexdigest()


# -- encoding ---------------------------------------------------------------------------------
class _Arrays:
    """The arrays of one state, each a zip member named a0, a1, ..."""

    def __init__(self):
        self.items: dict[str, np.ndarray] = {}

    def add(self, arr: np.ndarray) -> str:
        key = f"a{len(self.items)}"
        self.items[key] = np.array(arr, copy=True, order="C")     # a snapshot: the run goes on
        return key


class _Unsaveable(Exception):
    pass


def encode(value, arrays: _Arrays, what: str, seen=None):
    """The JSON node for ``value`` (arrays go into ``arrays``); raises _Unsaveable."""
    if isinstance(value, np.generic):       # before float: np.float64 is one, and keeps its type
        if value.dtype.hasobject or value.dtype.kind not in "biufc":
            raise _Unsaveable(f"{what} is a numpy {value.dtype} scalar (not a plain number)")
        return {"array": arrays.add(np.asarray(value)), "dtype": value.dtype.str, "shape": [], "scalar": True}
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return value if math.isfinite(value) else {"float": repr(value)}
    if isinstance(value, np.ndarray):
        if value.dtype.hasobject or value.dtype.fields is not None:
            raise _Unsaveable(f"{what} is an array of dtype {value.dtype} (not plain numbers)")
        return {"array": arrays.add(value), "dtype": value.dtype.str, "shape": list(value.shape)}
    if isinstance(value, list):
        return [encode(v, arrays, f"{what}[{i}]", seen) for i, v in enumerate(value)]
    if isinstance(value, tuple):
        return {"tuple": [encode(v, arrays, f"{what}[{i}]", seen) for i, v in enumerate(value)]}
    if isinstance(value, dict):
        return {"dict": [[encode(k, arrays, f"{what} key", seen), encode(v, arrays, f"{what}[{k!r}]", seen)]
                         for k, v in value.items()]}
    if isinstance(value, np.random.Generator):
        return {"generator": _plain(value.bit_generator.state)}
    declared = declared_state(type(value))
    if declared:
        seen = set() if seen is None else seen
        if id(value) in seen:
            raise _Unsaveable(f"{what} refers back to an object already saved (a cycle)")
        seen.add(id(value))
        return {"object": type(value).__name__,
                "state": {attr: _encode_attr(value, attr, decl, arrays, f"{what}.{attr}", seen)
                          for attr, decl in declared.items()}}
    raise _Unsaveable(f"{what} holds a {type(value).__name__}, which cannot be saved as data: declare its "
                      "class's State, or give State(save=..., load=...)")


def _plain(state):
    """A bit generator's state dict with numpy ints made Python ints (JSON)."""
    if isinstance(state, dict):
        return {str(k): _plain(v) for k, v in state.items()}
    if isinstance(state, np.ndarray):
        return [_plain(v) for v in state.tolist()]
    if isinstance(state, np.generic):
        return state.item()
    return state


def _method(obj, fn):
    return getattr(obj, fn) if isinstance(fn, str) else (lambda *a: fn(obj, *a))


def _encode_attr(obj, attr, decl, arrays, what, seen):
    if decl.save is not None:
        return {"saved": encode(_method(obj, decl.save)(), arrays, what, seen)}
    if attr not in obj.__dict__ if hasattr(obj, "__dict__") else not hasattr(obj, attr):
        return {"absent": True}
    return encode(getattr(obj, attr), arrays, what, seen)


# -- restoring -------------------------------------------------------------------------------
class _Bad(Exception):
    """A problem with one value of the file (the message says which and why)."""


def _kind(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    return type(value).__name__


class _Reader:
    """Decodes nodes against the freshly built values, first only checking (``apply``
    False), then changing them in place (``apply`` True)."""

    def __init__(self, npz, apply: bool, cache: dict):
        self.npz, self.apply, self.cache = npz, apply, cache

    def array(self, node, what) -> np.ndarray:
        key = node.get("array")
        if not isinstance(key, str) or key not in self.npz.files:
            raise _Bad(f"{what}: names array {shown(key)}, which the file does not hold")
        arr = self.cache.get(key)
        if arr is None:
            try:
                arr = self.cache[key] = self.npz[key]      # read once, for both passes
            except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
                raise _Bad(f"{what}: array {key} cannot be read ({exc})") from None
        if arr.dtype.str != node.get("dtype") or list(arr.shape) != node.get("shape"):
            raise _Bad(f"{what}: array {key} is {arr.dtype.str} {list(arr.shape)} but the file's index says "
                       f"{shown(node.get('dtype'))} {shown(node.get('shape'))}")
        return arr

    def value(self, node, fresh, what, missing_ok=False):
        """The value to hold after loading (``fresh`` changed in place where it is mutable)."""
        if isinstance(node, dict):
            if "array" in node:
                arr = self.array(node, what)
                if node.get("scalar"):
                    if arr.shape != () or arr.dtype.kind not in "biufc":
                        raise _Bad(f"{what}: a numpy scalar must be a 0-d array of numbers")
                    value = arr[()]
                    self._scalar(value.item(), fresh.item() if isinstance(fresh, np.generic) else fresh, what)
                    return value
                if isinstance(fresh, np.ndarray):
                    if fresh.shape != arr.shape or fresh.dtype != arr.dtype:
                        raise _Bad(f"{what}: the file holds shape {arr.shape} {arr.dtype}, the module "
                                   f"{fresh.shape} {fresh.dtype}")
                    if self.apply:
                        np.copyto(fresh, arr)          # in place: views over it stay valid
                    return fresh
                if fresh is None or missing_ok:
                    return arr.copy()
                raise _Bad(f"{what}: the file holds an array, the module {_kind(fresh)}")
            if "float" in node:
                text = node["float"]
                if text not in ("nan", "inf", "-inf"):
                    raise _Bad(f"{what}: {shown(text)} is not nan, inf or -inf")
                return self._scalar(float(text), fresh, what)
            if "tuple" in node:
                items = node["tuple"]
                if not isinstance(items, list):
                    raise _Bad(f"{what}: a tuple must hold a list")
                if fresh is not None and not isinstance(fresh, tuple):
                    raise _Bad(f"{what}: the file holds a tuple, the module {_kind(fresh)}")
                base = fresh or ()
                return tuple(self.value(v, base[i] if i < len(base) else None, f"{what}[{i}]", True)
                             for i, v in enumerate(items))
            if "dict" in node:
                return self._dict(node["dict"], fresh, what)
            if "generator" in node:
                return self._generator(node["generator"], fresh, what)
            if "object" in node:
                if fresh is None or type(fresh).__name__ != node["object"]:
                    raise _Bad(f"{what}: the file holds a {shown(node['object'])}, the module {_kind(fresh)}")
                self.restore_object(fresh, node.get("state"), what)
                return fresh
            raise _Bad(f"{what}: unknown value {shown(node)}")
        if isinstance(node, list):
            if fresh is not None and not isinstance(fresh, list):
                raise _Bad(f"{what}: the file holds a list, the module {_kind(fresh)}")
            base = fresh if fresh is not None else []
            items = [self.value(v, base[i] if i < len(base) else None, f"{what}[{i}]", True)
                     for i, v in enumerate(node)]
            if fresh is None:
                return items
            if self.apply:
                fresh[:] = items                      # in place: whoever holds the list sees it
            return fresh
        return self._scalar(node, fresh, what)

    def _scalar(self, value, fresh, what):
        """A plain value where the module holds ``fresh``: the same kind (numbers, int or
        float, stand for each other; a boolean is not a number); None either side is taken
        (an attribute that is None until something happens)."""
        if isinstance(fresh, np.generic):
            fresh = fresh.item()
        if fresh is None or value is None:
            return value
        def kind(v):
            return "number" if isinstance(v, (int, float)) and not isinstance(v, bool) else type(v)
        if isinstance(fresh, (np.ndarray, list, tuple, dict)) or kind(value) != kind(fresh):
            raise _Bad(f"{what}: the file holds {_kind(value)} ({shown(value)}), the module {_kind(fresh)}")
        return value

    def _dict(self, pairs, fresh, what):
        if not isinstance(pairs, list) or not all(isinstance(p, list) and len(p) == 2 for p in pairs):
            raise _Bad(f"{what}: a dict must hold a list of [key, value] pairs")
        if fresh is not None and not isinstance(fresh, dict):
            raise _Bad(f"{what}: the file holds a dict, the module {_kind(fresh)}")
        base = fresh if fresh is not None else {}
        out = {}
        for k, v in pairs:
            key = self.value(k, None, f"{what} key", True)
            if isinstance(key, (list, dict, np.ndarray)):
                raise _Bad(f"{what}: a key must be a number, string or null")
            out[key] = self.value(v, base.get(key), f"{what}[{key!r}]", True)
        if fresh is None:
            return out
        if self.apply:
            fresh.clear()
            fresh.update(out)
        return fresh

    def _generator(self, state, fresh, what):
        if not isinstance(fresh, np.random.Generator):
            raise _Bad(f"{what}: the file holds a random generator, the module {_kind(fresh)}")
        name = type(fresh.bit_generator).__name__
        if not isinstance(state, dict) or state.get("bit_generator") != name:
            raise _Bad(f"{what}: the file holds a {shown(state.get('bit_generator') if isinstance(state, dict) else state)}"
                       f" generator state, the module a {name}")
        probe = type(fresh.bit_generator)()
        try:
            probe.state = state                       # checks every field's type and range
        except (TypeError, ValueError, KeyError, OverflowError) as exc:
            raise _Bad(f"{what}: not a valid {name} state ({exc})") from None
        if self.apply:
            fresh.bit_generator.state = state
        return fresh

    def restore_object(self, obj, node, what):
        """Put the declared state of ``obj`` (a module or helper) back from ``node``."""
        declared = declared_state(type(obj))
        at = f"{what}: " if what else ""          # "" for the module itself: the caller names it
        if not isinstance(node, dict):
            raise _Bad(f"{at}its state must be an object")
        for attr in node:
            if attr not in declared:
                raise _Bad(f"{at}the file has state '{attr}', which {type(obj).__name__} does not declare")
        for attr, decl in declared.items():
            where = f"{what}.{attr}" if what else attr
            if attr not in node:
                raise _Bad(f"{where}: missing from the file")
            sub = node[attr]
            if decl.save is not None:
                if not isinstance(sub, dict) or "saved" not in sub:
                    raise _Bad(f"{where}: expected the module's saved form")
                current = _method(obj, decl.save)()
                data = self.value(sub["saved"], current, where)
                if self.apply:
                    _method(obj, decl.load)(data)
                continue
            if isinstance(sub, dict) and sub.get("absent"):
                if self.apply and attr in getattr(obj, "__dict__", {}):
                    delattr(obj, attr)
                continue
            has = attr in obj.__dict__ if hasattr(obj, "__dict__") else hasattr(obj, attr)
            fresh = getattr(obj, attr) if has else None
            new = self.value(sub, fresh, where, missing_ok=not has)
            if self.apply and new is not fresh:
                setattr(obj, attr, new)


# -- capture and save --------------------------------------------------------------------------
def capture(runtime) -> tuple[dict, dict]:
    """(index, arrays): the whole state of ``runtime`` now, arrays copied."""
    built, executor = runtime.built, runtime.executor
    if getattr(executor, "failed", None) is not None:
        raise RunError(f"cannot save the state: {executor.failed}: the tick was cut short, so the state is "
                       "half of one tick", executor.failed.instance, executor.failed.tick)
    arrays = _Arrays()
    names = {id(arr): name for name, arr in built.outputs.items()}
    delays = []
    for line, (buffers, ring) in zip(built.delay_lines, executor.delay_state()):
        delays.append({"source": names.get(id(line.source), "?"),
                       "delays": [d for _, d in line.targets],
                       "buffers": [encode(b, arrays, "delay buffer") for b in buffers],
                       "ring": None if ring is None else encode(ring, arrays, "delay ring")})
    instances = {}
    for name, mod in built.modules.items():
        spec = runtime.graph.instances[name]
        try:
            outputs = {port: encode(built.outputs[f"{name}.{port}"], arrays, f"output {port}")
                       for port in type(mod).outputs}
            state = {attr: _encode_attr(mod, attr, decl, arrays, attr, None)
                     for attr, decl in declared_state(type(mod)).items()}
            rng = encode(mod.rng, arrays, "rng")
        except _Unsaveable as exc:
            raise RunError(f"cannot save the state of module '{name}' ({type(mod).__name__}): {exc}", name,
                           runtime.clock.tick) from None
        instances[name] = {"class": type(mod).__name__, "digest": instance_digest(spec),
                           "outputs": outputs, "rng": rng, "state": state}
    index = {"format": FORMAT, "format_version": FORMAT_VERSION, "tick": runtime.clock.tick,
             "seed": runtime.seed, "graph": runtime.graph.path, "graph_digest": graph_digest(runtime.graph),
             "tick_duration": runtime.graph.tick_duration, "versions": runtime._versions(),
             "delays": delays, "instances": instances}
    return index, arrays.items


def write(path, index: dict, arrays: dict) -> Path:
    """Write a state file atomically (a temporary file beside it, then renamed over it)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "wb") as fh:
            with zipfile.ZipFile(fh, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
                for key, arr in arrays.items():
                    with zf.open(f"{key}.npy", "w", force_zip64=True) as member:
                        np.lib.format.write_array(member, arr, allow_pickle=False)
                zf.writestr(JSON_MEMBER, json.dumps(index, indent=1, allow_nan=False))
        os.replace(tmp, path)      # atomic: a crash or a kill leaves the old file or the new one, never half
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


# -- load --------------------------------------------------------------------------------------
class _File:
    """An opened, parsed state file."""

    def __init__(self, path):
        self.path = str(path)
        try:
            self._zip = zipfile.ZipFile(path)
            raw = self._zip.read(JSON_MEMBER)
        except FileNotFoundError:
            raise StateFileError("no such state file", self.path) from None
        except IsADirectoryError:
            raise StateFileError("is a directory, not a state file", self.path) from None
        except KeyError:
            raise StateFileError(f"not a state file (no {JSON_MEMBER} inside)", self.path) from None
        except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
            raise StateFileError(f"not a state file, or truncated or damaged ({exc})", self.path) from None
        try:
            self.index = json.loads(raw.decode("utf-8"))
        except ValueError:
            raise StateFileError(f"{JSON_MEMBER} is not valid JSON", self.path) from None
        ix = self.index
        if not isinstance(ix, dict) or ix.get("format") != FORMAT:
            raise StateFileError("not an ikaros-py state file", self.path)
        if ix.get("format_version") != FORMAT_VERSION:
            raise StateFileError(f"state format version {shown(ix.get('format_version'))}; this ikaros-py reads "
                                 f"version {FORMAT_VERSION}", self.path)
        tick = ix.get("tick")
        if isinstance(tick, bool) or not isinstance(tick, int) or not 0 <= tick < 2**63:
            raise StateFileError(f"'tick' must be a non-negative integer, got {shown(tick)}", self.path)
        if not isinstance(ix.get("instances"), dict) or not isinstance(ix.get("delays"), list):
            raise StateFileError("'instances' and 'delays' are missing or not an object and a list", self.path)
        for name, inst in ix["instances"].items():
            if not isinstance(inst, dict) or not {"class", "outputs", "rng", "state"} <= set(inst):
                raise StateFileError(f"instance '{name}': needs 'class', 'outputs', 'rng' and 'state'", self.path)
        try:
            self.npz = np.load(path, allow_pickle=False)
        except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
            raise StateFileError(f"the arrays cannot be read ({exc})", self.path) from None

    def error(self, message, instance=None, where=None) -> StateFileError:
        who = f"instance '{instance}': " if instance else ""
        if where is not None and where.file:
            return StateFileError(f"state file {self.path}: {who}{message}", where.file, where.line)
        return StateFileError(f"{who}{message}", self.path)

    def close(self):
        self.npz.close()
        self._zip.close()


def select(runtime, only, path) -> list[str] | None:
    """The instance names glob ``only`` patterns pick (None: all); a pattern matching no
    instance is an error."""
    if only is None:
        return None
    if isinstance(only, str):
        only = [only]
    chosen = []
    for pattern in only:
        hits = [n for n in runtime.built.modules if fnmatch.fnmatchcase(n, pattern)]
        if not hits:
            raise StateFileError(f"--load-only '{pattern}' matches no instance of the graph", str(path))
        chosen += [h for h in hits if h not in chosen]
    return chosen


def load(runtime, path, only=None) -> dict:
    """Check the state file at ``path`` against ``runtime`` and put it back (all of it, or
    with ``only`` the outputs, rng and declared state of the instances those glob patterns
    name, the clock and the rest as they are).  Nothing changes unless all of it checks."""
    chosen = select(runtime, only, path)
    f = _File(path)
    try:
        ix = f.index
        graph, built = runtime.graph, runtime.built
        names = list(built.modules) if chosen is None else chosen
        saved = ix["instances"]
        for name in names:
            spec = graph.instances[name]
            if name not in saved:
                raise f.error("missing from the state file (it was saved from another graph)", name)
            if saved[name]["class"] != spec.class_name:
                raise f.error(f"is a {spec.class_name} in the graph but a {shown(saved[name]['class'])} in the state "
                              "file", name, spec.where)
        if chosen is None:
            extra = [n for n in saved if n not in built.modules]
            if extra:
                raise f.error(f"the state file holds instance '{extra[0]}', which the graph does not have")
            for name in names:
                if saved[name].get("digest") != instance_digest(graph.instances[name]):
                    raise f.error("its parameters differ from the ones the state was saved with (use --load-only "
                                  "to carry chosen instances' state into a changed graph)", name,
                                  graph.instances[name].where)
            if ix.get("graph_digest") != graph_digest(graph):
                raise f.error("the state was saved from another graph (its connections or tick_duration differ)")
        cache: dict = {}
        for apply in (False, True):
            reader = _Reader(f.npz, apply, cache)
            for name in names:
                _restore_instance(reader, f, name, built.modules[name], saved[name], built)
            if chosen is None:
                _restore_delays(reader, f, runtime)
        if chosen is None:
            runtime.clock.tick = ix["tick"]
            runtime.clock.stop_reason = None
        for name in names:
            mod = built.modules[name]
            try:
                mod.state_restored()
            except (Exception, SystemExit) as exc:
                from .errors import describe_exception
                raise f.error(f"continuing from the loaded state failed: {describe_exception(exc)}", name) from exc
        return {"path": str(path), "tick": ix["tick"], "seed": ix.get("seed"), "graph": ix.get("graph"),
                "only": None if chosen is None else list(only if not isinstance(only, str) else [only]),
                "instances": len(names)}
    finally:
        f.close()


def _restore_instance(reader, f, name, mod, node, built):
    try:
        outputs = node["outputs"]
        if not isinstance(outputs, dict) or set(outputs) != set(type(mod).outputs):
            raise _Bad(f"outputs {sorted(outputs) if isinstance(outputs, dict) else shown(outputs)} are not the "
                       f"module's {sorted(type(mod).outputs)}")
        for port, sub in outputs.items():
            if not (isinstance(sub, dict) and "array" in sub):
                raise _Bad(f"output {port}: expected an array")
            reader.value(sub, built.outputs[f"{name}.{port}"], f"output {port}")
        reader.value(node["rng"], mod.rng, "rng")
        reader.restore_object(mod, node["state"], "")
    except _Bad as exc:
        raise f.error(str(exc), name) from None


def _restore_delays(reader, f, runtime):
    lines = runtime.built.delay_lines
    saved = f.index["delays"]
    if len(saved) != len(lines):
        raise f.error(f"the file holds {len(saved)} delay lines, the graph has {len(lines)}")
    restored = []
    for line, node in zip(lines, saved):
        try:
            if not isinstance(node, dict) or node.get("delays") != [d for _, d in line.targets]:
                raise _Bad("its delays differ from the graph's")
            bufs = node.get("buffers")
            if not isinstance(bufs, list) or len(bufs) != len(line.targets):
                raise _Bad("wrong number of buffers")
            for i, (b, (buf, _)) in enumerate(zip(bufs, line.targets)):
                reader.value(b, buf, f"delay buffer {i}")          # copied in place when applying
            ring = None
            if line.ring is not None:
                ring = reader.array(node.get("ring") or {}, "delay ring")
                if ring.shape != line.ring.shape or ring.dtype != line.ring.dtype:
                    raise _Bad(f"delay ring: the file holds {ring.shape} {ring.dtype}, the graph {line.ring.shape} "
                               f"{line.ring.dtype}")
            elif node.get("ring") is not None:
                raise _Bad("the file holds a ring of past values the graph has no use for")
        except _Bad as exc:
            raise f.error(f"delay line from '{node.get('source') if isinstance(node, dict) else '?'}': {exc}") \
                from None
        restored.append(ring)
    if reader.apply:
        runtime.executor.load_delay_state(restored)


# -- finding undeclared state (ikaros-py check, the tests) -------------------------------------
_DEPTH = 4


def _copy(value, depth=0, seen=None, views=False):
    """A comparable snapshot of ``value``: arrays copied (views skipped unless ``views``: they
    show memory something else owns, a port or a batch's block), containers and plain objects
    walked; None for what cannot be compared (memoryviews over arrays, foreign objects)."""
    seen = set() if seen is None else seen
    if isinstance(value, np.ndarray):
        keep = (views or value.base is None) and not value.dtype.hasobject
        return ("array", value.copy()) if keep else None
    if value is None or isinstance(value, (bool, int, float, str, bytes, np.generic)):
        return ("value", value)
    if isinstance(value, memoryview) or depth >= _DEPTH or id(value) in seen:
        return None
    seen.add(id(value))
    if isinstance(value, (list, tuple)):
        return ("seq", [_copy(v, depth + 1, seen, views) for v in value])
    if isinstance(value, dict):
        return ("map", {k: _copy(v, depth + 1, seen, views) for k, v in value.items()})
    if isinstance(value, (set, frozenset)):
        return ("value", frozenset(value)) if all(isinstance(v, (int, str, float)) for v in value) else None
    if isinstance(value, np.random.Generator):
        return ("value", _canonical(_plain(value.bit_generator.state)))
    if type(value).__module__ in ("builtins", "cv2") or callable(value):
        return None
    return ("object", _attrs(value, depth + 1, seen, views))


def _attrs(obj, depth, seen, views=False) -> dict:
    """A helper object's attributes, its class's Transient ones left out."""
    from .module import declared_transient
    skip = declared_transient(type(obj))
    names = [n for n in getattr(obj, "__dict__", {}) if n not in skip]
    for klass in type(obj).__mro__:
        names += [n for n in getattr(klass, "__slots__", ()) if hasattr(obj, n) and n not in skip]
    return {n: _copy(getattr(obj, n), depth, seen, views) for n in dict.fromkeys(names) if hasattr(obj, n)}


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    if a[0] != b[0]:
        return False
    kind, x, y = a[0], a[1], b[1]
    if kind == "array":
        return x.shape == y.shape and x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind in "fc")
    if kind == "value":
        return x == y or (x != x and y != y)
    if kind == "seq":
        return len(x) == len(y) and all(_same(p, q) for p, q in zip(x, y))
    return x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)


def _paths(a, b, prefix) -> list[str]:
    """The attribute paths where two snapshots differ."""
    if _same(a, b):
        return []
    if a is not None and b is not None and a[0] == b[0] and a[0] in ("object", "map"):
        out = []
        for k in dict.fromkeys(list(a[1]) + list(b[1])):
            out += _paths(a[1].get(k), b[1].get(k), f"{prefix}.{k}" if a[0] == "object" else f"{prefix}[{k!r}]")
        return out or [prefix]
    if a is not None and b is not None and a[0] == b[0] == "seq" and len(a[1]) == len(b[1]):
        return [p for i, (x, y) in enumerate(zip(a[1], b[1])) for p in _paths(x, y, f"{prefix}[{i}]")] or [prefix]
    return [prefix]


def _unmanaged(mod) -> list[str]:
    """The instance attributes that are no port, parameter or kernel attribute."""
    from .module import BINDING_ATTRIBUTE, FLAT_ATTRIBUTE
    cls = type(mod)
    skip = {BINDING_ATTRIBUTE, FLAT_ATTRIBUTE, "name", "rng"} | set(cls.parameters) | \
        {p.attr for p in cls.inputs.values()} | {p.attr for p in cls.outputs.values()}
    return [k for k in vars(mod) if k not in skip]


def snapshot(mod) -> dict:
    """What ``undeclared`` compares: every attribute the module set itself, copied."""
    return {k: _copy(getattr(mod, k)) for k in _unmanaged(mod)}


def undeclared(mod, before: dict) -> list[str]:
    """Attribute paths the module changed since ``before`` (a ``snapshot``) that its class
    declares neither ``State`` nor ``Transient``: memory a save would lose."""
    from .module import declared_transient
    cls = type(mod)
    declared = set(declared_state(cls)) | set(declared_transient(cls))
    now = snapshot(mod)
    out = []
    for k in dict.fromkeys(list(before) + list(now)):
        if k not in declared:
            out += _paths(before.get(k), now.get(k), k)
    return out


def differences(a, b) -> list[str]:
    """Attribute paths where two instances of one class differ (``Transient`` ones aside;
    a ``State(save=...)`` one compared by what its save method gives).  In declared ``State``,
    arrays that are views are compared by value too: one of the two may hold its state in a
    batch's block (views elsewhere are scratch over buffers, or ports)."""
    from .module import declared_transient
    skip = set(declared_transient(type(a)))
    sa, sb = snapshot(a), snapshot(b)
    for attr, decl in declared_state(type(a)).items():
        if decl.save is not None:
            sa[attr], sb[attr] = _copy(_method(a, decl.save)()), _copy(_method(b, decl.save)())
        elif attr in sa or attr in sb:
            sa[attr], sb[attr] = (_copy(getattr(m, attr), views=True) if attr in vars(m) else None for m in (a, b))
    out = []
    for k in dict.fromkeys(list(sa) + list(sb)):
        if k not in skip:
            out += _paths(sa.get(k), sb.get(k), k)
    return out
