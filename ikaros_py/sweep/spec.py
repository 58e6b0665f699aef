"""A sweep spec: loaded and checked like a graph (file and line on every error); its runs.

``load_spec`` reads a spec (see the package docstring), ``check_variants`` loads every
variant's graph through the builder's checks before anything runs, ``runs_of`` lists the
runs (variants × seeds, in the spec's order) and ``fingerprint`` says when two sweeps are
the same experiment.  The names of the sweep directory's own files live here too: a
variant name (a directory name) may not be one of them.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import re
from dataclasses import dataclass
from pathlib import Path, PurePosixPath, PureWindowsPath

from ..errors import GraphError, did_you_mean, shown
from ..graph.yaml_lines import MarkedDict, MarkedList, line_of, load_yaml_file, load_yaml_text
from ..parameters import is_integer
from ..recording import LOCK, jsonable
from .results import RESULTS_GROUP, results_catalog
from .states import check_state_keys, state_key_lines

SPEC_KEYS = ("description", "graph", "ticks", "seed", "seeds", "signals", "set", "variants", "grid",
             "results", "figure", "save_state", "load_state")
SWEEP_FILE = "sweep.json"
RESULTS_FILE = "results.csv"
SCRATCH_DIR = ".ikaros-scratch"   # OUT/.ikaros-scratch/: the runs' recordings under --no-recordings
MAX_VARIANT_NAME = 100            # bytes of a variant name (a directory name: at most 255 on most systems)
_RESERVED = {SWEEP_FILE, RESULTS_FILE, SCRATCH_DIR, LOCK}


def _label(value) -> str:
    text = json.dumps(jsonable(value), separators=(",", ":"))
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", text).strip("_") or "x"


def _short(name: str) -> str:
    """A grid variant's name as a directory name: long values keep a readable prefix and a
    hash of the whole name (two long names never meet)."""
    if len(name.encode()) <= MAX_VARIANT_NAME:
        return name
    digest = hashlib.sha256(name.encode()).hexdigest()[:12]
    prefix = name.encode()[:MAX_VARIANT_NAME - 14].decode("utf-8", "ignore").rstrip("_")
    return f"{prefix}~{digest}"


def check_variant_name(name, file, line) -> str:
    """A variant name becomes a directory name: one plain path component, nothing else."""
    text = str(name)
    bad = (not text or text in (".", "..") or text in _RESERVED or "\0" in text
           or PurePosixPath(text).is_absolute() or PureWindowsPath(text).is_absolute()
           or len(PurePosixPath(text).parts) != 1 or len(PureWindowsPath(text).parts) != 1
           or text.startswith("-") or any(ord(c) < 32 for c in text))
    if not bad and len(text.encode()) > MAX_VARIANT_NAME:
        raise GraphError(f"variant name {shown(text)} is longer than {MAX_VARIANT_NAME} bytes: it becomes a "
                         "directory name; choose a shorter one", file, line)
    if bad:
        raise GraphError(f"variant name {text!r} cannot be a directory name: use letters, digits and . _ - "
                         "(no path separators, no '..', not absolute"
                         f"{', not ' + ' or '.join(sorted(_RESERVED)) if text in _RESERVED else ''})", file, line)
    return text


def _seeds(doc, file) -> list[int]:
    if "seeds" in doc and "seed" in doc:
        raise GraphError("give 'seeds:' (a count or a list) or 'seed:', not both", file, line_of(doc, "seeds"))
    if "seeds" not in doc:
        seed = doc.get("seed", 0)
        if not (is_integer(seed) and 0 <= seed < 2**63):
            raise GraphError(f"'seed' must be an integer from 0 to 2**63 - 1, got {shown(seed)}", file,
                             line_of(doc, "seed"))
        return [seed]
    seeds, line = doc["seeds"], line_of(doc, "seeds")
    if is_integer(seeds):
        if seeds <= 0:
            raise GraphError(f"'seeds' as a count must be positive, got {seeds}", file, line)
        if seeds > 100_000:
            raise GraphError(f"'seeds' as a count must be at most 100000, got {shown(seeds)}", file, line)
        return list(range(seeds))
    if (isinstance(seeds, list) and seeds
            and all(is_integer(s) and 0 <= s < 2**63 for s in seeds)):
        if len(set(seeds)) != len(seeds):
            raise GraphError(f"'seeds' lists a seed twice: {seeds}", file, line)
        return list(seeds)
    raise GraphError(f"'seeds' must be a count (10 = seeds 0..9) or a non-empty list of non-negative "
                     f"integers, got {seeds!r}", file, line)


def _overrides(mapping, what, file, line) -> tuple[dict, dict]:
    """Check NAME.PARAM -> value; returns the values and the spec line of each."""
    if not isinstance(mapping, dict):
        raise GraphError(f"{what} must map NAME.PARAM to values", file, line)
    values, lines = {}, {}
    for key, value in mapping.items():
        if not isinstance(key, str) or not key:
            raise GraphError(f"{what}: {key!r} is not a NAME.PARAM", file, line_of(mapping, key, line))
        values[key] = value
        lines[key] = line_of(mapping, key, line)
    return values, lines


def load_spec(path, overrides: dict | None = None) -> dict:
    """Read and check a sweep spec; returns a plain dict with 'variants' expanded.

    ``overrides`` (``sweep --set KEY=VALUE``: key -> YAML text) replace top-level keys of the
    spec before it is checked, with the same checks as in the file; a bad one is reported as
    ``--set KEY: ...``.  Every other problem is a GraphError naming the spec file and line
    (exit 2 on the command line).
    """
    keys = list(overrides or {})
    try:
        return _load_spec(Path(path), overrides or {})
    except GraphError as exc:
        if exc.line is not None and exc.line < 0 and -exc.line <= len(keys):   # a line _set_spec_keys marked
            key = keys[-exc.line - 1]
            raise GraphError(f"--set {key}={overrides[key]}: {exc.message}", "--set") from None
        raise


def _set_spec_keys(doc, overrides: dict) -> None:
    """Put ``--set`` values into the spec, each at line -(k + 1) so errors name the override."""
    for k, (key, text) in enumerate(overrides.items()):
        if key not in SPEC_KEYS:
            raise GraphError(f"--set {key}: a sweep spec has no key '{key}'{did_you_mean(key, SPEC_KEYS)} "
                             f"(keys: {', '.join(SPEC_KEYS)})", "--set")
        doc[key] = load_yaml_text(text, "--set") if text.strip() else None
        doc.lines[key] = -(k + 1)


def _load_spec(path: Path, overrides: dict) -> dict:
    doc, _ = load_yaml_file(path)
    file = str(path)
    if not isinstance(doc, MarkedDict):
        raise GraphError("a sweep spec must be a mapping with 'graph:' and 'variants:' or 'grid:'", file, 1)
    _set_spec_keys(doc, overrides)
    for key in doc:
        if key not in SPEC_KEYS:
            raise GraphError(f"unknown key '{key}'{did_you_mean(key, SPEC_KEYS)}", file, line_of(doc, key))
    if "graph" not in doc:
        raise GraphError("a sweep spec needs 'graph:' (the graph file, relative to the spec)", file, 1)
    if not isinstance(doc["graph"], str):
        raise GraphError("'graph' must be a file name", file, line_of(doc, "graph"))
    graph = (path.parent / doc["graph"]).resolve()
    if not graph.is_file():         # a spec copied away from its graphs: look among IKAROS_PY_PATH and built-ins
        from ..builtins import find_beside_or_builtin
        ref = Path(doc["graph"])
        found, looked = find_beside_or_builtin(ref.name, path.parent / ref.parent)
        if found is None:
            raise GraphError(f"graph file not found: {graph} ({looked})", file, line_of(doc, "graph"))
        graph = found.resolve()
    common, common_lines = _overrides(doc.get("set") or {}, "'set'", file, line_of(doc, "set"))
    variants: dict[str, dict] = {}
    lines: dict[str, dict] = {}
    given = doc.get("variants")
    if given is not None and not isinstance(given, dict):
        kind = "a list" if isinstance(given, (list, MarkedList)) else type(given).__name__
        raise GraphError(f"'variants' must map variant names to overrides (name: {{NAME.PARAM: value}}), "
                         f"got {kind}", file, line_of(doc, "variants"))
    for name, overrides in (given or {}).items():
        line = line_of(given, name, line_of(doc, "variants"))
        name = check_variant_name(name, file, line)
        values, where = _overrides(overrides if overrides is not None else {}, f"variant '{name}'", file, line)
        variants[name], lines[name] = values, where
    grid = doc.get("grid") or {}
    if not isinstance(grid, dict) or not all(isinstance(v, list) and v for v in grid.values()):
        raise GraphError("'grid' must map NAME.PARAM to non-empty lists of values", file, line_of(doc, "grid"))
    if grid:
        keys = list(grid)
        for combo in itertools.product(*(grid[k] for k in keys)):
            name = _short("__".join(f"{k.rsplit('.', 1)[-1]}={_label(v)}" for k, v in zip(keys, combo)))
            name = check_variant_name(name, file, line_of(doc, "grid"))
            if name in variants:
                raise GraphError(f"grid variant '{name}' has the name of a variant above", file, line_of(doc, "grid"))
            variants[name] = dict(zip(keys, combo))
            lines[name] = {k: line_of(grid, k, line_of(doc, "grid")) for k in keys}
    if not variants:
        raise GraphError("a sweep spec needs 'variants:' or 'grid:'", file, 1)
    ticks = doc.get("ticks")
    if ticks is not None and not (is_integer(ticks) and ticks > 0):
        raise GraphError(f"'ticks' must be a positive integer, got {ticks!r}", file, line_of(doc, "ticks"))
    seeds = _seeds(doc, file)
    signals = doc.get("signals")
    if signals is not None and not (isinstance(signals, list) and all(isinstance(s, str) for s in signals)):
        raise GraphError("'signals' must be a list of output patterns", file, line_of(doc, "signals"))
    for key in ("figure", "results"):
        if doc.get(key) is not None and not isinstance(doc[key], str):
            raise GraphError(f"'{key}' must be one name, got {doc[key]!r}", file, line_of(doc, key))
    results = doc.get("results")
    if results is not None and results not in results_catalog():
        known = results_catalog()
        raise GraphError(f"unknown results function '{results}'{did_you_mean(results, known)} (registered in "
                         f"the entry-point group {RESULTS_GROUP}: {', '.join(sorted(known)) or 'none'})",
                         file, line_of(doc, "results"))
    key_lines = state_key_lines(doc)
    states = check_state_keys(doc, file, key_lines)
    return {"spec": file, "description": doc.get("description", ""), "graph": str(graph), "ticks": ticks,
            "seeds": seeds, "signals": signals, "figure": doc.get("figure"), "results": results,
            "variants": {n: {**common, **o} for n, o in variants.items()},
            "lines": {n: {**common_lines, **lines[n]} for n in variants}, **states, "key_lines": key_lines}


def check_variants(spec: dict) -> dict:
    """Load the graph once per variant (cheap) so a typo fails before hours of running.

    Returns the content hashes of the graph files (for the sweep's fingerprint)."""
    from ..build import _check_memory, check_inputs, incoming_connections, instantiate, order_modules, resolve_shapes
    from ..graph import load_graph
    from ..module import _Clock
    sources = {}
    for name, overrides in spec["variants"].items():
        try:
            graph = load_graph(spec["graph"], overrides=overrides,
                               override_where=override_where(spec["spec"], spec["lines"][name]))
            # the builder's checks too (order, shapes, inputs), without allocating a single array:
            # a bad value in the 57th run is exit 2 before the first run, not a failure after 56
            modules = instantiate(graph, 0, _Clock(graph.tick_duration))
            order = order_modules(graph, modules)
            incoming = incoming_connections(graph, modules)
            shapes, dtypes = resolve_shapes(graph, modules, incoming)
            check_inputs(graph, modules, incoming, shapes)
            _check_memory(graph, modules, order, shapes, dtypes)
        except GraphError as exc:
            line = _line_of_error(spec, name, exc)
            raise GraphError(f"variant '{name}': {exc}", spec["spec"], line) from None
        sources.update(graph.sources)
    return sources


def _line_of_error(spec, name, exc) -> int | None:
    """The spec line of the override an error names (``--set KEY: ...``)."""
    lines = spec.get("lines", {}).get(name, {})
    text = str(exc)
    for key, line in lines.items():
        if key in text:
            return line
    for key, line in lines.items():          # an error of the module an override sets (its shapes)
        if f"'{key.rpartition('.')[0]}'" in text:
            return line
    return None


@dataclass(frozen=True)
class Run:
    variant: str
    seed: int

    @property
    def id(self) -> str:
        return f"{self.variant}/seed{self.seed}"


def runs_of(spec: dict) -> list[Run]:
    """Variants × seeds, in the spec's order: variant, then seed."""
    return [Run(v, s) for v in spec["variants"] for s in spec["seeds"]]


def fingerprint(spec: dict, ticks, sources: dict, states: dict | None = None) -> str:
    """What makes two sweeps the same experiment: graph contents, runs, ticks, signals, results,
    and the learned state the runs keep or start from (``states``: run id -> the content hash of
    its state file, states.state_hashes)."""
    key = {"sources": sorted(sources.values()), "variants": jsonable(spec["variants"]), "seeds": spec["seeds"],
           "ticks": ticks, "signals": spec["signals"], "results": spec["results"]}
    if spec.get("save_state"):          # only when set: a sweep without them keeps its fingerprint
        key["save_state"] = True
    if spec.get("load_state"):
        key["load_state"] = jsonable(spec["load_state"])
        key["states"] = dict(sorted((states or {}).items()))
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]


def override_where(spec_file: str, lines: dict) -> dict:
    """``load_graph(override_where=)`` for a variant: each override at its line of the spec, so
    a path a sweep spec sets is data and is confined by ``Module.output_path`` as a path in a
    graph file is (not taken as the user's own ``--set``)."""
    return {key: (spec_file, line) for key, line in lines.items()}
