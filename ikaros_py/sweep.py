"""Sweeps: one graph run under several sets of overrides and seeds, one tidy results table.

A sweep spec (YAML, e.g. ``experiments/fig7.yaml``) is data, loaded and checked like a graph::

    description: Fig. 7 - width of the visual field
    graph: ../graphs/multi_agent.yaml     # relative to the spec file
    ticks: 4000                           # optional: else the graph's
    seeds: 10                             # a count (seeds 0..9) or a list [0, 3, 7]; default [seed] (0)
    signals: ["*.prediction"]             # optional: else the graph's record list
    set: {guards.speed: 0.1}              # overrides shared by every variant
    variants:                             # name -> overrides ...
      narrow: {scout1.visual_filter.fov: 30}
    grid:                                 # ... and/or the cartesian product of value lists
      scout1.visual_filter.fov: [60, 360]
    results: multi_agent                  # optional: which results function makes the table's rows
    figure: fig7                          # what `ikaros-py plot` draws from the sweep

Runs are variants × seeds.  ``run_sweep`` records run ``(variant, k)`` into
``OUT/<variant>/seed<k>/`` (unless ``record=False``), keeps the sweep index
``OUT/sweep.json`` (the spec, its fingerprint, every run's status) current, and writes
``OUT/results.csv`` as runs finish: the rows of every complete run, in the spec's order
(variant, then seed), so the file is the same whatever the number of workers or the
executor.  The rows are made in the worker by a *results function* and come back through
the executor, so the table needs no shared file system.

Results functions belong to the paper layer, not the kernel: an installed package
registers ``NAME = "pkg.module:function"`` in the entry-point group ``ikaros_py.results``;
``function(recording)`` returns a list of row dicts, or None when the recording does not
hold what it needs.  The spec's ``results:`` picks one; without it, the first (by name)
that returns rows is used.  The kernel adds the columns ``run, variant, seed`` and one
``NAME.PARAM`` column per overridden parameter in front.

Executors: ``local`` (default) runs each run in its own forked worker process, at most
``workers`` at once, so a killed worker is that run's failure and stopping the sweep stops
exactly the running runs; ``dask`` submits the runs to a Dask cluster (``address``, else a
``distributed.LocalCluster`` of ``workers`` processes).
"""
from __future__ import annotations

import csv
import hashlib
import importlib
import importlib.metadata
import io
import itertools
import json
import math
import os
import re
import shutil
import signal
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path, PurePosixPath, PureWindowsPath

from .errors import GraphError, IkarosError, RunError, Stopped, did_you_mean, shown
from .graph.model import Where
from .graph.yaml_lines import MarkedDict, MarkedList, line_of, load_yaml_file, load_yaml_text
from .parameters import is_integer
from .recording import (LOCK, acquire_lock, is_recording, jsonable, load_recording, lock_is_held,
                        prepare_directory, release_lock, remove_recording)

SPEC_KEYS = ("description", "graph", "ticks", "seed", "seeds", "signals", "set", "variants", "grid",
             "results", "figure")
SWEEP_FILE = "sweep.json"
RESULTS_FILE = "results.csv"
SCRATCH_DIR = ".ikaros-scratch"   # OUT/.ikaros-scratch/: the runs' recordings under --no-recordings
MAX_VARIANT_NAME = 100            # bytes of a variant name (a directory name: at most 255 on most systems)
RESULTS_GROUP = "ikaros_py.results"
ID_COLUMNS = ("run", "variant", "seed")
TEXT_COLUMNS = ("run", "variant")      # never read back as numbers (a variant may be called "1")
EXECUTORS = ("local", "dask")
_RESERVED = {SWEEP_FILE, RESULTS_FILE, SCRATCH_DIR, LOCK}
_STOP_WAIT = 5.0            # seconds a stopped worker gets to flush its recording before SIGKILL
_SELF_STOP_WAIT = 1.0       # seconds a worker interrupted with the sweep gets to end by itself


# -- the spec --------------------------------------------------------------------------------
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
        from .builtins import find_beside_or_builtin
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
    return {"spec": file, "description": doc.get("description", ""), "graph": str(graph), "ticks": ticks,
            "seeds": seeds, "signals": signals, "figure": doc.get("figure"), "results": results,
            "variants": {n: {**common, **o} for n, o in variants.items()},
            "lines": {n: {**common_lines, **lines[n]} for n in variants}}


def check_variants(spec: dict) -> dict:
    """Load the graph once per variant (cheap) so a typo fails before hours of running.

    Returns the content hashes of the graph files (for the sweep's fingerprint)."""
    from .build import _check_memory, check_inputs, incoming_connections, instantiate, order_modules, resolve_shapes
    from .graph import load_graph
    from .module import _Clock
    sources = {}
    for name, overrides in spec["variants"].items():
        try:
            graph = load_graph(spec["graph"], overrides=overrides)
            _locate_overrides(graph, spec["spec"], spec["lines"][name])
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


def fingerprint(spec: dict, ticks, sources: dict) -> str:
    """What makes two sweeps the same experiment: graph contents, runs, ticks, signals, results."""
    key = {"sources": sorted(sources.values()), "variants": jsonable(spec["variants"]), "seeds": spec["seeds"],
           "ticks": ticks, "signals": spec["signals"], "results": spec["results"]}
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]


# -- results functions (registered by the paper layer) --------------------------------------
def results_catalog() -> dict[str, str]:
    """Registered results functions: name -> "module:function" (entry-point group ikaros_py.results)."""
    return {ep.name: ep.value for ep in importlib.metadata.entry_points(group=RESULTS_GROUP)}


def _import(target: str):
    mod, _, attr = target.partition(":")
    return getattr(importlib.import_module(mod), attr)


def results_rows(rec, name: str | None = None) -> tuple[str | None, list[dict]]:
    """The rows of one run: the named results function's, else the first that applies."""
    catalog = results_catalog()
    for candidate in ([name] if name else sorted(catalog)):
        rows = _import(catalog[candidate])(rec)
        if rows is not None:
            return candidate, [dict(r) for r in rows]
    return None, []


# -- one run, in a worker --------------------------------------------------------------------
def _locate_overrides(graph, spec_file: str, lines: dict) -> None:
    """Parameters set by the spec are located at the spec's lines, not at ``--set``: a path in a
    sweep spec is data and is confined by ``Module.output_path`` as a path in a graph file is."""
    def line_for(instance, pname):
        exact = lines.get(f"{instance}.{pname}")
        if exact is not None:
            return exact
        # a group or graph parameter this instance inherits: the innermost override of that name
        inherited = [k for k in lines if k.rsplit(".", 1)[-1] == pname
                     and (k == pname or instance.startswith(k.rsplit(".", 1)[0] + "."))]
        return lines[max(inherited, key=len)] if inherited else None

    for inst in graph.instances.values():
        for pname, where in inst.param_where.items():
            if where.file == "--set":
                inst.param_where[pname] = Where(spec_file, line_for(inst.name, pname))


def run_one(job: dict) -> dict:
    """One run (a variant at a seed): returns its status and result rows; never raises.

    ``job`` holds plain data only (it travels to another process or machine): graph, overrides,
    lines, spec, ticks, seed, signals, record (a directory or None), results."""
    from .graph import load_graph
    from .runtime import Runtime
    t0 = time.perf_counter()
    scratch = None
    try:
        graph = load_graph(job["graph"], overrides=job["overrides"])
        _locate_overrides(graph, job["spec"], job["lines"])
        record = job["record"]
        if record is None:         # the rows still come from a recording: a private scratch one
            scratch = record = _scratch_dir(job.get("scratch"))
        rt = Runtime(graph, seed=job["seed"])
        try:
            ticks, more = job["ticks"], {}
            if job.get("checkpoint_every") and scratch is None:
                more["checkpoint_every"] = job["checkpoint_every"]
            at = _resume_from_checkpoint(rt, record) if job.get("resume") else None
            if at is not None:               # sweep --resume: an interrupted run from its checkpoint
                total = ticks if ticks is not None else graph.ticks
                ticks = None if total is None else total - at
                more["append_at"] = at
            # overwrite: a run folder is the sweep's, and may hold a user's files beside the recording
            # (overwrite never deletes what the recorder did not make)
            ran = 0 if ticks is not None and ticks <= 0 else \
                rt.run(ticks, record=record, signals=job["signals"], overwrite=True, **more)
        finally:
            rt.close()
        used, rows = results_rows(load_recording(record), job["results"])
        return {"status": "complete", "ticks": ran, "seconds": round(time.perf_counter() - t0, 3),
                "results": used, "rows": jsonable(rows)}
    except (Stopped, KeyboardInterrupt) as exc:
        stop = exc if isinstance(exc, Stopped) else Stopped("SIGINT", 130)
        return {"status": "stopped", "error": str(stop), "signal": stop.signal_name, "exit_code": stop.exit_code}
    except IkarosError as exc:
        return {"status": "failed", "error": str(exc)}
    except Exception as exc:  # a worker must report, not die: the other runs go on
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)


def _scratch_dir(root) -> str:
    """A run's scratch recording under ``OUT/.ikaros-scratch`` (a killed run leaves it where the
    next sweep into OUT removes it, never in the system's temp folder); the temp folder
    only when OUT cannot be reached (a Dask worker on another machine)."""
    if root:
        try:
            Path(root).mkdir(parents=True, exist_ok=True)
            return tempfile.mkdtemp(prefix="run-", dir=root)
        except OSError:
            pass
    return tempfile.mkdtemp(prefix="ikaros-run-")


def clean_scratch(out: Path) -> None:
    """Remove the scratch recordings of earlier sweeps into ``out`` that nobody writes any more
    (killed runs); a scratch recording a live worker holds stays."""
    root = out / SCRATCH_DIR
    if not root.is_dir() or root.is_symlink():
        return
    for child in root.iterdir():
        if child.is_dir() and not child.is_symlink() and not lock_is_held(child):
            shutil.rmtree(child, ignore_errors=True)
    try:
        root.rmdir()
    except OSError:
        pass
def _resume_from_checkpoint(rt, record) -> int | None:
    """Load the newest checkpoint in ``record`` that loads; its tick, or None (none there)."""
    from .runtime import checkpoints
    for tick, path in reversed(checkpoints(record)):
        try:
            rt.load_state(path)
        except GraphError:
            continue
        return tick
    return None


def _resumable(path: Path) -> bool:
    """An interrupted run's recording with a checkpoint to continue from (sweep --resume)."""
    from .runtime import checkpoints
    return is_recording(path) and bool(checkpoints(path))


# -- executors -------------------------------------------------------------------------------
PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    """A worker must not outlive its sweep (a SIGKILLed sweep would leave it writing while a
    resumed one starts the same run): on Linux the kernel sends it SIGTERM when the parent
    dies (prctl PR_SET_PDEATHSIG), elsewhere a thread watches the parent's pid.  SIGTERM
    stops the run cleanly: its recording is flushed and marked incomplete."""
    armed = False
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
    if os.getppid() != parent:             # the parent died before the request took effect
        os.kill(os.getpid(), signal.SIGTERM)
    if not armed:
        import threading

        def watch():
            while os.getppid() == parent:
                time.sleep(0.5)
            os.kill(os.getpid(), signal.SIGTERM)
        threading.Thread(target=watch, name="ikaros-parent-watch", daemon=True).start()


def _child(conn, job, parent=None):
    # a forked child inherits the sweep's handlers: Ctrl-C interrupts the run, SIGTERM ends it
    # (the runtime turns it into a clean stop once the run has started)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if parent is not None:
        _die_with_parent(parent)
    result = run_one(job)
    try:
        conn.send(result)
    finally:
        conn.close()


class LocalExecutor:
    """Each run in its own forked worker process, at most ``workers`` at once."""

    name = "local"

    def __init__(self, workers: int):
        import multiprocessing
        methods = multiprocessing.get_all_start_methods()
        self._mp = multiprocessing.get_context("fork" if "fork" in methods else methods[0])
        self.capacity = max(1, int(workers))
        self.running: dict[str, tuple] = {}

    def submit(self, run_id: str, job: dict) -> dict:
        recv, send = self._mp.Pipe(duplex=False)
        proc = self._mp.Process(target=_child, args=(send, job, os.getpid()), name=f"ikaros-run {run_id}",
                                daemon=True)
        proc.start()
        send.close()
        self.running[run_id] = (proc, recv)
        return {"status": "running", "pid": proc.pid}

    def wait(self, timeout: float) -> list[tuple[str, dict]]:
        from multiprocessing.connection import wait
        if not self.running:
            return []
        handles = [h for proc, conn in self.running.values() for h in (conn, proc.sentinel)]
        wait(handles, timeout)
        done = []
        for run_id, (proc, conn) in list(self.running.items()):
            result = None
            try:
                if conn.poll():
                    result = conn.recv()
            except (EOFError, OSError):
                result = None
            if result is None and proc.is_alive():
                continue
            proc.join(_STOP_WAIT)
            conn.close()
            del self.running[run_id]
            if result is None:
                code = proc.exitcode
                how = f"killed by signal {-code}" if code is not None and code < 0 else f"exit code {code}"
                result = {"status": "failed", "error": f"the worker process died ({how}) before the run ended"}
            done.append((run_id, result))
        return done

    def stop(self) -> list[str]:
        """Stop every running run (SIGTERM, then SIGKILL after a grace period); returns their ids.

        Ctrl-C in a terminal reaches the workers too: they are already stopping and flushing their
        recordings, so they get a moment to end by themselves before SIGTERM could cut that short."""
        from multiprocessing.connection import wait
        stopped = list(self.running)
        deadline = time.monotonic() + _SELF_STOP_WAIT
        alive = [proc for proc, _ in self.running.values() if proc.is_alive()]
        while alive and time.monotonic() < deadline:
            wait([p.sentinel for p in alive], max(0.0, deadline - time.monotonic()))
            alive = [p for p in alive if p.is_alive()]
        for proc in alive:
            proc.terminate()
        deadline = time.monotonic() + _STOP_WAIT
        for proc, conn in self.running.values():
            proc.join(max(0.0, deadline - time.monotonic()))
            if proc.is_alive():
                proc.kill()
                proc.join()
            conn.close()
        self.running.clear()
        return stopped

    def close(self):
        self.stop()


class DaskExecutor:
    """Runs on a Dask cluster: ``address`` (tcp://HOST:PORT), else a LocalCluster of ``workers``."""

    name = "dask"

    def __init__(self, workers: int, address: str | None = None):
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError:
            raise GraphError("--executor dask needs Dask: pip install 'ikaros-py[dask]' "
                             "(in a clone: pip install -e '.[dask]')", "--executor") from None
        import logging
        self.capacity = math.inf            # the scheduler queues and places the runs
        self.cluster = None
        self.futures: dict = {}
        # a worker that dies takes its run with it: report it, do not retry it elsewhere
        dask.config.set({"distributed.scheduler.allowed-failures": 0,
                         # the worker's sampling profiler walks every thread's stack each 10 ms:
                         # it doubles the time of a tick loop of small numpy calls
                         "distributed.worker.profile.enabled": False})
        try:
            if address:
                self.client = Client(address, timeout=10)
            else:
                self.cluster = LocalCluster(n_workers=max(1, int(workers)), threads_per_worker=1, processes=True,
                                            dashboard_address=":0", silence_logs=logging.ERROR)   # any free port: no clash
                self.client = Client(self.cluster)
        except (OSError, TimeoutError) as exc:
            raise GraphError(f"cannot reach the Dask scheduler: {exc}", address or "--executor") from None

    def submit(self, run_id: str, job: dict) -> dict:
        self.futures[run_id] = self.client.submit(run_one, job, key=f"ikaros-run-{run_id}-{os.getpid()}-"
                                                  f"{time.monotonic_ns()}", pure=False)
        return {"status": "queued"}      # the scheduler says when it starts; the index does not follow

    @property
    def running(self):
        return self.futures

    def wait(self, timeout: float) -> list[tuple[str, dict]]:
        from distributed import wait
        if not self.futures:
            return []
        try:
            wait(list(self.futures.values()), timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return []
        done = []
        for run_id, fut in list(self.futures.items()):
            if not fut.done():
                continue
            del self.futures[run_id]
            try:
                result = fut.result()
            except Exception as exc:  # KilledWorker, a lost connection: that run's failure
                result = {"status": "failed", "error": f"on the Dask cluster: {type(exc).__name__}: {exc}"}
            done.append((run_id, result))
        return done

    def stop(self) -> list[str]:
        stopped = list(self.futures)
        if self.futures:
            self.client.cancel(list(self.futures.values()), force=True)
        self.futures.clear()
        return stopped

    def close(self):
        self.stop()
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()        # ends the worker processes (and any run still in them)


def check_executor(name: str, address: str | None = None) -> None:
    """Refuse an unknown executor, an address without Dask, or Dask not installed, before anything runs."""
    if name not in EXECUTORS:
        raise GraphError(f"unknown executor '{name}'{did_you_mean(name, EXECUTORS)} (local or dask)", "--executor")
    if address and name != "dask":
        raise GraphError("--address is for --executor dask", "--address")
    if name == "dask":
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise GraphError("--executor dask needs Dask: pip install 'ikaros-py[dask]' "
                             "(in a clone: pip install -e '.[dask]')", "--executor") from None


def make_executor(name: str, workers: int, address: str | None = None):
    check_executor(name, address)
    return DaskExecutor(workers, address) if name == "dask" else LocalExecutor(workers)


# -- the results table -----------------------------------------------------------------------
def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value, separators=(",", ":"))
    return str(value)


class ResultsTable:
    """The rows of every complete run, kept in the spec's run order and written as a whole."""

    def __init__(self, spec: dict, path: Path):
        self.path = path
        self.order = [r.id for r in runs_of(spec)]
        self.params = list(dict.fromkeys(k for o in spec["variants"].values() for k in o))
        self.variants = spec["variants"]
        self.rows: dict[str, list[dict]] = {}

    def load_existing(self, keep: set) -> None:
        """Rows of earlier runs (``--resume``) as the text they were written as.  A file cut
        short loses its last, partial line (every row the table writes ends in a newline)
        and any row with fewer cells than the header; a file that cannot be read gives no
        rows (``rebuild`` makes them again from the recordings)."""
        try:
            text = self.path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            return
        if not text.endswith("\n"):
            text = text[: text.rfind("\n") + 1]
        try:
            for row in csv.DictReader(io.StringIO(text, newline="")):
                if None in row or None in row.values():       # too many or too few cells
                    continue
                if row.get("run") in keep:
                    self.rows.setdefault(row["run"], []).append(row)
        except csv.Error:
            self.rows.clear()

    def add(self, run: Run, rows: list[dict]) -> None:
        head = {"run": run.id, "variant": run.variant, "seed": run.seed}
        head.update({p: self.variants[run.variant].get(p) for p in self.params})
        self.rows[run.id] = [{**head, **{k: v for k, v in r.items() if k not in head}} for r in rows]

    def columns(self) -> list[str]:
        cols = list(ID_COLUMNS) + self.params
        for run_id in self.order:
            for row in self.rows.get(run_id, []):
                cols += [k for k in row if k not in cols]
        return cols

    def write(self) -> None:
        buf = io.StringIO()
        cols = self.columns()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(cols)
        for run_id in self.order:
            for row in self.rows.get(run_id, []):
                writer.writerow([_cell(row.get(c)) for c in cols])
        tmp = self.path.with_suffix(".tmp")
        try:
            tmp.write_text(buf.getvalue(), encoding="utf-8")
            os.replace(tmp, self.path)
        except OSError:
            tmp.unlink(missing_ok=True)
            raise


def _write_index(out: Path, index: dict) -> None:
    """sweep.json atomically; on a full disk (no block for a new file), rewritten in place."""
    text = json.dumps(jsonable(index), indent=1)
    tmp = out / (SWEEP_FILE + ".tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, out / SWEEP_FILE)
    except OSError:
        tmp.unlink(missing_ok=True)
        if not (out / SWEEP_FILE).is_file() or (out / SWEEP_FILE).is_symlink():
            raise
        (out / SWEEP_FILE).write_text(text, encoding="utf-8")


def _raise_sigterm(signum, frame):
    raise Stopped("SIGTERM", 143)


# -- the sweep ----------------------------------------------------------------------------------
def run_sweep(spec: dict, out, workers: int = 2, ticks: int | None = None, progress: bool = False,
              overwrite: bool = False, resume: bool = False, record: bool = True, executor: str = "local",
              address: str | None = None, checkpoint_every: int | None = None) -> dict:
    """Run every (variant, seed) of ``spec`` (from load_spec); returns the sweep index.

    ``resume`` skips runs already complete in ``out`` (the spec must be the same one; rows
    missing from a results.csv deleted or cut short are made again from the recordings) and
    continues an interrupted one from its last checkpoint (``checkpoint_every`` N: each run
    writes one into its recording every N ticks), appending to its recording;
    ``record=False`` keeps no recordings (results.csv still gets every row; the runs record
    into ``OUT/.ikaros-scratch``, removed as they end).  Raises Stopped on SIGINT/SIGTERM
    after stopping the running runs; what finished is in the index and in results.csv.

    One sweep at a time writes into ``out`` (the lock file ``OUT/.ikaros-lock``); a re-run
    deletes only the recorder's files in the run folders (a user's files stay) and never a
    recording a live process holds.  Every variant's graph is loaded and its shapes resolved
    before the first run starts.
    """
    check_executor(executor, address)
    sources = check_variants(spec)
    out = Path(out)
    ticks = ticks or spec["ticks"]
    stamp = fingerprint(spec, ticks, sources)
    previous = _read_index(out) if (out / SWEEP_FILE).is_file() else None
    if out.is_dir() and previous is None and not overwrite and \
            any(p.name not in (LOCK, SCRATCH_DIR) for p in out.iterdir()):
        raise GraphError(f"sweep directory {out} exists and is not a sweep; choose another or pass --overwrite",
                         str(out))
    if resume and previous is not None and previous.get("fingerprint") != stamp:
        raise GraphError(f"--resume: {out} holds a sweep of a different spec ({_what_changed(previous, spec, ticks)});"
                         " run without --resume to start it afresh, or choose another --out", str(out / SWEEP_FILE))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise GraphError(f"cannot create the sweep directory: {exc.strerror or exc}", str(out)) from None
    lock = acquire_lock(out, what="sweep directory")      # a second sweep into OUT: refused, one line
    try:
        previous = _read_index(out) if (out / SWEEP_FILE).is_file() else None   # as it is now we hold it
        return _run_locked(spec, out, workers, ticks, progress, resume, record, executor, address, stamp,
                           previous, checkpoint_every)
    finally:
        release_lock(lock)


def _done_before(spec, out, previous) -> dict:
    """Runs an earlier sweep into ``out`` completed (``--resume``), with their recordings there."""
    done = {}
    for run in runs_of(spec):
        status = previous.get("runs", {}).get(run.id, {})
        if isinstance(status, dict) and status.get("status") == "complete" and \
                (not status.get("recorded") or is_recording(out / run.id)):
            done[run.id] = status
    return done


def _rebuild_rows(spec, out, table, done_before, by_id) -> None:
    """``--resume`` after results.csv was deleted or cut short: the rows of a complete run that
    the file no longer holds (fewer than its index entry counted) are made again from its
    recording; a run without one (``--no-recordings``) is run again."""
    for run_id, status in list(done_before.items()):
        have = len(table.rows.get(run_id, []))
        want = status.get("rows")
        if (have == want) if is_integer(want) else have > 0:
            continue
        table.rows.pop(run_id, None)
        rows = None
        if status.get("recorded") and is_recording(out / run_id):
            try:
                _, rows = results_rows(load_recording(out / run_id), status.get("results") or spec["results"])
            except Exception:        # a damaged recording, a results function that fails: run it again
                rows = None
        if rows is None:
            del done_before[run_id]
        else:
            table.add(by_id[run_id], jsonable(rows))


def _wait_unlocked(path: Path, seconds: float | None = None) -> bool:
    """Whether ``path`` is free of a live writer, waiting up to ``seconds`` (default
    ``_STOP_WAIT``) for one that is ending (a worker of a killed sweep flushing after SIGTERM)."""
    deadline = time.monotonic() + (_STOP_WAIT if seconds is None else seconds)
    while lock_is_held(path):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.1)
    return True


def _run_locked(spec, out, workers, ticks, progress, resume, record, executor, address, stamp, previous,
                checkpoint_every):
    runs = runs_of(spec)
    by_id = {r.id: r for r in runs}
    done_before = _done_before(spec, out, previous) if resume and previous is not None else {}
    table = ResultsTable(spec, out / RESULTS_FILE)
    table.load_existing(set(done_before))
    _rebuild_rows(spec, out, table, done_before, by_id)
    index = {k: v for k, v in spec.items() if k != "lines"}
    index.update(ticks=ticks, fingerprint=stamp, executor=executor, recorded=record,
                 runs={r.id: done_before.get(r.id, {"status": "pending"}) for r in runs})
    todo = [r for r in runs if r.id not in done_before]
    clean_scratch(out)
    if not resume and previous is not None:
        for stale in [p for p in out.iterdir() if p.is_dir() and not p.is_symlink()
                      and p.name not in spec["variants"] and p.name in previous.get("variants", {})]:
            _remove_variant(stale)                   # variants of the sweep this one replaces
    resumable = {r.id for r in todo if record and resume and _resumable(out / r.id)}   # from its checkpoint
    for run in todo:               # an older recording of a run about to be redone (made when it starts)
        if run.id not in resumable:
            remove_recording(out / run.id)
    _write_tables(out, table, index)
    bar = _bar(len(runs), len(done_before)) if progress else None
    failures = 0
    if executor == "local":          # every forked worker would scan the installed distributions again
        from .runtime import _packages_distributions
        _packages_distributions()
    pool = make_executor(executor, workers, address)
    old_term = signal.signal(signal.SIGTERM, _raise_sigterm) if _main_thread() else None
    pending = list(todo)
    # a remote Dask cluster's workers see another file system: their scratch stays in their temp folder
    scratch = None if record or address else str((out / SCRATCH_DIR).resolve())
    try:
        while pending or pool.running:
            while pending and len(pool.running) < pool.capacity:
                run = pending.pop(0)
                try:
                    if record:
                        folder = out / run.variant / f"seed{run.seed}"
                        _wait_unlocked(folder)
                        if run.id not in resumable:
                            prepare_directory(folder, overwrite=True)
                except GraphError as exc:        # a live writer holds it, a file is in the way: that run's
                    failures += 1
                    index["runs"][run.id] = {"status": "failed", "error": str(exc)}
                    _write_tables(out, None, index)
                    if bar is not None:
                        bar.update(1)
                    continue
                job = _job(spec, run, ticks, out if record else None, scratch)
                job.update(checkpoint_every=checkpoint_every, resume=run.id in resumable)
                where = pool.submit(run.id, job)
                index["runs"][run.id] = where
                _write_tables(out, None, index)
            stopped_by = None
            for run_id, result in pool.wait(0.5):
                rows = result.pop("rows", None)
                if result["status"] == "complete":
                    table.add(by_id[run_id], rows or [])
                    result["recorded"] = record
                    result["rows"] = len(rows or [])
                else:
                    failures += 1
                index["runs"][run_id] = result
                _write_tables(out, table if result["status"] == "complete" else None, index)
                if result["status"] == "stopped":       # Ctrl-C reached the workers (the whole process
                    stopped_by = Stopped(result.get("signal", "SIGINT"), result.get("exit_code", 130))  # group)
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(f"failed {failures}" if failures else "", refresh=True)
            if stopped_by is not None:
                raise stopped_by
    except (KeyboardInterrupt, Stopped, _WriteFailed) as exc:
        stop = exc if isinstance(exc, (Stopped, _WriteFailed)) else Stopped("SIGINT", 130)
        pool.stop()
        for run_id, status in index["runs"].items():     # also a run whose result the signal cut off
            if status.get("status") == "running":
                index["runs"][run_id] = {"status": "stopped", "error": str(stop)}
            elif status.get("status") == "queued":      # on Dask and not begun: never started
                index["runs"][run_id] = {"status": "pending"}
        try:
            _write_index(out, index)
        except OSError:
            pass                                        # the disk is still full: the error says so
        if isinstance(stop, _WriteFailed):
            raise RunError(str(stop)) from None
        raise stop from None
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        try:
            pool.close()
        finally:
            if bar is not None:
                bar.close()
            clean_scratch(out)
    return index


class _WriteFailed(Exception):
    """results.csv or sweep.json could not be written (disk full): the sweep stops."""


def _write_tables(out: Path, table, index) -> None:
    """results.csv (if ``table``) then sweep.json; a failed write stops the sweep with one message."""
    for name, write in ((RESULTS_FILE, table.write if table is not None else None),
                        (SWEEP_FILE, lambda: _write_index(out, index))):
        if write is None:
            continue
        try:
            write()
        except OSError as exc:
            raise _WriteFailed(f"{out}: cannot write {name}: {exc.strerror or exc}; the sweep stopped (what "
                               "ended is in the recordings: --resume makes the table again)") from None


def _remove_variant(folder: Path) -> None:
    """A variant folder of a replaced sweep: each seed's recording (recorder files only), then the
    folder if nothing is left in it."""
    for child in folder.iterdir():
        if child.is_dir() and not child.is_symlink() and child.name.startswith("seed"):
            remove_recording(child)
    try:
        folder.rmdir()
    except OSError:
        pass


def _job(spec, run: Run, ticks, out, scratch=None) -> dict:
    return {"graph": spec["graph"], "overrides": spec["variants"][run.variant], "lines": spec["lines"][run.variant],
            "spec": spec["spec"], "ticks": ticks, "seed": run.seed, "signals": spec["signals"],
            "record": None if out is None else str((out / run.variant / f"seed{run.seed}").resolve()),
            "results": spec["results"], "scratch": scratch}


def _what_changed(previous, spec, ticks) -> str:
    changed = [k for k, now in (("variants", jsonable(spec["variants"])), ("seeds", spec["seeds"]),
                                ("ticks", ticks), ("signals", spec["signals"]), ("results", spec["results"]))
               if previous.get(k) != now]
    return "changed: " + ", ".join(changed) if changed else "the graph files changed"


def _main_thread() -> bool:
    import threading
    return threading.current_thread() is threading.main_thread()


def _bar(total, initial):
    from tqdm import tqdm
    tqdm.monitor_interval = 0       # no monitor thread: the workers are forked
    return tqdm(total=total, initial=initial, unit="run", desc="sweep", file=sys.stderr, dynamic_ncols=True,
                leave=False)


# -- reading a sweep back ---------------------------------------------------------------------
def _read_index(path: Path) -> dict:
    file = path / SWEEP_FILE
    try:
        meta = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise GraphError(f"not a sweep directory: {exc}", str(path)) from None
    if not isinstance(meta, dict) or not isinstance(meta.get("variants"), dict):
        raise GraphError("not a sweep index: it has no 'variants' mapping (written by ikaros-py sweep)", str(file))
    if not isinstance(meta.get("runs", {}), dict):
        raise GraphError("not a sweep index: 'runs' must be a mapping of run ids", str(file))
    return meta


class Sweep(dict):
    """Variant name -> Recording of its first complete seed, in the spec's order.

    ``runs[variant][seed]`` holds every complete run's recording; ``meta`` is sweep.json;
    ``path`` the sweep directory (``load_results(sweep.path)`` gives its table)."""

    meta: dict
    runs: dict
    path: Path


def is_sweep(path) -> bool:
    return (Path(path) / SWEEP_FILE).is_file()


def load_sweep(path) -> Sweep:
    """The complete runs of a (possibly partial) sweep directory."""
    path = Path(path)
    meta = _read_index(path)
    sweep = Sweep()
    sweep.meta, sweep.path, sweep.runs = meta, path, {}
    statuses = meta.get("runs", {})
    for name in meta["variants"]:
        check_variant_name(name, str(path / SWEEP_FILE), None)
        for seed in meta.get("seeds", [meta.get("seed", 0)]):
            run_id = f"{name}/seed{seed}"
            if statuses.get(run_id, {}).get("status") == "complete" and is_recording(path / run_id):
                sweep.runs.setdefault(name, {})[seed] = load_recording(path / run_id)
        if name in sweep.runs:
            sweep[name] = next(iter(sweep.runs[name].values()))
    return sweep


def _number(text: str):
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _results_file(path) -> Path:
    file = Path(path) / RESULTS_FILE if Path(path).is_dir() else Path(path)
    if not file.is_file():
        raise GraphError(f"no {RESULTS_FILE} here (written by ikaros-py sweep)", str(path))
    return file


def read_results(path) -> list[dict]:
    """``OUT/results.csv`` as a list of dicts, numbers converted (an empty cell is None)."""
    with open(_results_file(path), newline="", encoding="utf-8") as fh:
        return [{k: v if k in TEXT_COLUMNS else _number(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def load_results(path):
    """``OUT/results.csv`` of a sweep: a pandas DataFrame if pandas is installed (the ``results``
    extra), else a list of dicts with numbers converted (an empty cell is None)."""
    file = _results_file(path)
    try:
        import pandas
    except ImportError:
        return read_results(file)
    return pandas.read_csv(file)
