"""Sweeps: one graph run under several sets of overrides, each into its own recording.

A sweep spec (YAML, e.g. ``experiments/fig7.yaml``)::

    description: Fig. 7 - width of the visual field
    graph: ../graphs/multi_agent.yaml     # relative to the spec file
    ticks: 4000                           # optional: else the graph's
    seed: 0
    signals: ["*.prediction"]             # optional: else the graph's record list
    set: {guards.speed: 0.1}              # overrides shared by every variant
    variants:                             # name -> overrides ...
      narrow: {scout1.visual_filter.fov: 30}
    grid:                                 # ... and/or the cartesian product of value lists
      scout1.visual_filter.fov: [60, 360]
    figure: fig7                          # what `ikaros-py plot` draws from the sweep

``run_sweep`` records each variant into ``OUT/<variant>/`` and writes ``OUT/sweep.json``;
``load_sweep(OUT)`` gives the recordings by variant name.  Variants run in parallel in
worker processes; a variant that fails is reported and the others still run.
"""
from __future__ import annotations

import itertools
import json
import re
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from .errors import GraphError, IkarosError, did_you_mean
from .graph.yaml_lines import MarkedDict, line_of, load_yaml_file
from .recording import is_recording, jsonable, load_recording, prepare_directory

SPEC_KEYS = ("description", "graph", "ticks", "seed", "signals", "set", "variants", "grid", "figure")
SWEEP_FILE = "sweep.json"


def _label(value) -> str:
    text = json.dumps(jsonable(value), separators=(",", ":"))
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", text).strip("_") or "x"


def load_spec(path) -> dict:
    """Read and check a sweep spec; returns a plain dict with 'variants' expanded."""
    path = Path(path)
    doc, _ = load_yaml_file(path)
    file = str(path)
    if not isinstance(doc, MarkedDict):
        raise GraphError("a sweep spec must be a mapping with 'graph:' and 'variants:' or 'grid:'", file, 1)
    for key in doc:
        if key not in SPEC_KEYS:
            raise GraphError(f"unknown key '{key}'{did_you_mean(key, SPEC_KEYS)}", file, line_of(doc, key))
    if "graph" not in doc:
        raise GraphError("a sweep spec needs 'graph:' (the graph file, relative to the spec)", file, 1)
    graph = (path.parent / str(doc["graph"])).resolve()
    if not graph.is_file():
        raise GraphError(f"graph file not found: {graph}", file, line_of(doc, "graph"))
    common = doc.get("set", {}) or {}
    if not isinstance(common, dict):
        raise GraphError("'set' must map NAME.PARAM to values", file, line_of(doc, "set"))
    variants: dict[str, dict] = {}
    for name, overrides in (doc.get("variants") or {}).items():
        if not isinstance(overrides, dict):
            raise GraphError(f"variant '{name}' must map NAME.PARAM to values", file,
                             line_of(doc["variants"], name))
        variants[str(name)] = dict(overrides)
    grid = doc.get("grid") or {}
    if not isinstance(grid, dict) or not all(isinstance(v, list) and v for v in grid.values()):
        raise GraphError("'grid' must map NAME.PARAM to non-empty lists of values", file, line_of(doc, "grid"))
    if grid:
        keys = list(grid)
        for combo in itertools.product(*(grid[k] for k in keys)):
            name = "__".join(f"{k.rsplit('.', 1)[-1]}={_label(v)}" for k, v in zip(keys, combo))
            variants[name] = dict(zip(keys, combo))
    if not variants:
        raise GraphError("a sweep spec needs 'variants:' or 'grid:'", file, 1)
    ticks = doc.get("ticks")
    if ticks is not None and (isinstance(ticks, bool) or not isinstance(ticks, int) or ticks <= 0):
        raise GraphError(f"'ticks' must be a positive integer, got {ticks!r}", file, line_of(doc, "ticks"))
    seed = doc.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise GraphError(f"'seed' must be an integer, got {seed!r}", file, line_of(doc, "seed"))
    signals = doc.get("signals")
    if signals is not None and not (isinstance(signals, list) and all(isinstance(s, str) for s in signals)):
        raise GraphError("'signals' must be a list of output patterns", file, line_of(doc, "signals"))
    return {"spec": file, "description": doc.get("description", ""), "graph": str(graph), "ticks": ticks,
            "seed": seed, "signals": signals, "figure": doc.get("figure"),
            "variants": {n: {**common, **o} for n, o in variants.items()}}


def _run_variant(graph, overrides, ticks, seed, signals, out) -> dict:
    """One variant, in a worker process: returns its status (never raises)."""
    from .graph import load_graph
    from .runtime import Runtime
    t0 = time.perf_counter()
    try:
        rt = Runtime(load_graph(graph, overrides=overrides), seed=seed)
        try:
            ran = rt.run(ticks, record=out, signals=signals)
        finally:
            rt.close()
        return {"status": "complete", "ticks": ran, "seconds": round(time.perf_counter() - t0, 2)}
    except IkarosError as exc:
        return {"status": "failed", "error": str(exc)}
    except Exception as exc:  # a worker must report, not die: the other variants go on
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}


def check_variants(spec: dict) -> None:
    """Load the graph once per variant (cheap) so a typo fails before hours of running."""
    from .graph import load_graph
    for name, overrides in spec["variants"].items():
        try:
            load_graph(spec["graph"], overrides=overrides)
        except GraphError as exc:
            raise GraphError(f"variant '{name}': {exc}", spec["spec"]) from None


def run_sweep(spec: dict, out, workers: int = 2, ticks: int | None = None, progress: bool = False,
              overwrite: bool = False) -> dict:
    """Run every variant of ``spec`` (from load_spec) into ``out/<variant>``."""
    check_variants(spec)
    out = Path(out)
    if out.is_dir() and any(out.iterdir()) and not (out / SWEEP_FILE).exists() and not overwrite:
        raise GraphError(f"sweep directory {out} exists and is not a sweep; choose another or pass --overwrite",
                         str(out))
    out.mkdir(parents=True, exist_ok=True)
    ticks = ticks or spec["ticks"]
    summary = {**spec, "ticks": ticks, "results": {}}
    jobs = {}
    for name in spec["variants"]:
        prepare_directory(out / name, overwrite=True)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(spec["variants"]), unit="run", desc="sweep", leave=False)
    with ProcessPoolExecutor(max_workers=max(1, workers)) as pool:
        for name, overrides in spec["variants"].items():
            jobs[pool.submit(_run_variant, spec["graph"], overrides, ticks, spec["seed"], spec["signals"],
                             str(out / name))] = name
        for fut in as_completed(jobs):
            summary["results"][jobs[fut]] = fut.result()
            (out / SWEEP_FILE).write_text(json.dumps(jsonable(summary), indent=1))
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    summary["results"] = {n: summary["results"][n] for n in spec["variants"]}
    (out / SWEEP_FILE).write_text(json.dumps(jsonable(summary), indent=1))
    return summary


class Sweep(dict):
    """Variant name -> Recording, in the spec's order; ``meta`` is sweep.json."""

    meta: dict


def is_sweep(path) -> bool:
    return (Path(path) / SWEEP_FILE).is_file()


def load_sweep(path) -> Sweep:
    path = Path(path)
    try:
        meta = json.loads((path / SWEEP_FILE).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise GraphError(f"not a sweep directory: {exc}", str(path)) from None
    sweep = Sweep()
    for name in meta["variants"]:
        if is_recording(path / name) and meta.get("results", {}).get(name, {}).get("status") == "complete":
            sweep[name] = load_recording(path / name)
    sweep.meta = meta
    return sweep
