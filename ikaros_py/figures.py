"""Finding figures: what ``ikaros-py plot NAME`` and a sweep spec's ``figure:`` draw.

A figure is a function ``figure(recording_or_sweep, out_path) -> dict`` that draws an
image into ``out_path`` and returns the numbers behind it.  The kernel knows figures
only through

1. the entry points of the group ``ikaros_py.figures`` of the installed
   distributions (name = figure name, value = ``"package.module:function"``); the
   project's own paper figures are registered this way in its ``pyproject.toml``;
2. what the user names: ``"package.module:function"`` or ``"path/to/file.py:function"``.

Nothing is imported until a figure is drawn.
``summary_lines`` is the short text of a figure's numbers that ``plot`` and ``sweep --plot`` print.
"""
from __future__ import annotations

import importlib
import importlib.metadata

from .errors import GraphError, did_you_mean

FIGURE_GROUP = "ikaros_py.figures"


def figure_catalog() -> dict[str, str]:
    """Registered figures: name -> ``"module:function"`` (first distribution wins)."""
    found: dict[str, str] = {}
    for ep in importlib.metadata.entry_points(group=FIGURE_GROUP):
        found.setdefault(ep.name, ep.value)
    return found


def is_figure_reference(name: str) -> bool:
    """``"pkg.mod:function"`` or ``"file.py:function"``: a figure the user names directly."""
    return ":" in str(name)


def known_figure(name: str, catalog: dict[str, str] | None = None) -> bool:
    return is_figure_reference(name) or name in (figure_catalog() if catalog is None else catalog)


def unknown_figure_message(name: str, catalog: dict[str, str]) -> str:
    return (f"unknown figure '{name}'{did_you_mean(name, catalog)}; known: {', '.join(sorted(catalog))} "
            f"(or name one as 'package.module:function' or 'file.py:function')")


def load_figure(name: str, where: str = "plot"):
    """The figure function named ``name`` (a registered name or a reference)."""
    catalog = figure_catalog()
    if name in catalog:
        target = catalog[name]
    elif is_figure_reference(name):
        target = name
    else:
        raise GraphError(unknown_figure_message(name, catalog), where)
    source, _, attr = target.rpartition(":")
    try:
        if source.endswith(".py") or "/" in source:
            from .plugins import import_plugin
            module, _ = import_plugin(source, file=where)
        else:
            module = importlib.import_module(source)
        fn = getattr(module, attr)
    except GraphError:
        raise
    except Exception as exc:
        raise GraphError(f"figure '{name}' ({target}) failed to load: {type(exc).__name__}: {exc}", where) from None
    if not callable(fn):
        raise GraphError(f"figure '{name}' ({target}) is not a function", where)
    return fn


def summary_lines(result: dict, limit: int = 24) -> list[str]:
    """A short text summary of a figure's numbers: its ``table`` (columns, rows) if it has one,
    else its top-level scalar values (everything else is in the JSON file)."""
    table = result.get("table") if isinstance(result, dict) else None
    if isinstance(table, dict) and table.get("columns") and isinstance(table.get("rows"), list):
        cells = [[str(c) for c in table["columns"]]] + [[str(c) for c in row] for row in table["rows"][:limit]]
        widths = [max(len(r[i]) for r in cells if i < len(r)) for i in range(len(cells[0]))]
        lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in cells]
        lines.insert(1, "  ".join("-" * w for w in widths))
        if len(table["rows"]) > limit:
            lines.append(f"... {len(table['rows']) - limit} more rows")
        return lines
    lines = []
    for key, value in (result or {}).items():
        if isinstance(value, (int, float, str, bool)) or value is None:
            lines.append(f"{key}: {value}")
        elif isinstance(value, (list, dict)):
            lines.append(f"{key}: {len(value)} {'entries' if isinstance(value, dict) else 'items'}")
    return lines[:limit]
