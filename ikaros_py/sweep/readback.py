"""Reading a sweep back: ``load_sweep`` (the runs' recordings), ``load_results`` / ``read_results``
(the table), ``is_sweep``.  A partial sweep reads as far as it got."""
from __future__ import annotations

import csv
import json
from pathlib import Path

from ..errors import GraphError
from ..recording import is_recording, load_recording
from .spec import RESULTS_FILE, SWEEP_FILE, check_variant_name

TEXT_COLUMNS = ("run", "variant")      # never read back as numbers (a variant may be called "1")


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
