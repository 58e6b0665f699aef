"""Results functions: what makes a run's rows of results.csv (registered by the paper layer).

An installed package registers ``NAME = "pkg.module:function"`` in the entry-point group
``ikaros_py.results``; ``function(recording)`` returns a list of row dicts, or None when the
recording does not hold what it needs.
"""
from __future__ import annotations

import importlib
import importlib.metadata

RESULTS_GROUP = "ikaros_py.results"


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

