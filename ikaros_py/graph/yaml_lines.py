"""Safe YAML loading that remembers where every mapping, key and list item stood.

Mappings load as :class:`MarkedDict` and sequences as :class:`MarkedList`; both
carry ``line`` (1-based, of the node itself) and ``lines`` (of each key or item),
so errors found long after parsing can still point at ``file:line``.  Only
SafeLoader's plain types are constructed: a graph file is data, never code.
"""
from __future__ import annotations

import yaml

from ..errors import GraphError


class MarkedDict(dict):
    line: int = 0
    lines: dict


class MarkedList(list):
    line: int = 0
    lines: list


class _Loader(yaml.SafeLoader):
    pass


def _mapping(loader, node):
    loader.flatten_mapping(node)
    out = MarkedDict()
    out.line = node.start_mark.line + 1
    out.lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            raise GraphError("a mapping key must be a plain value", None, key_node.start_mark.line + 1) from None
        if key in out:
            raise GraphError(f"duplicate key '{key}'", None, key_node.start_mark.line + 1)
        out[key] = loader.construct_object(value_node, deep=True)
        out.lines[key] = key_node.start_mark.line + 1
    return out


def _sequence(loader, node):
    out = MarkedList(loader.construct_object(child, deep=True) for child in node.value)
    out.line = node.start_mark.line + 1
    out.lines = [child.start_mark.line + 1 for child in node.value]
    return out


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _sequence)


def load_yaml_text(text: str, file: str):
    """Parse ``text``; syntax errors become GraphError with line and column."""
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader derives from SafeLoader
    except GraphError as exc:
        exc.file = file
        raise
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        col = f" (column {mark.column + 1})" if mark else ""
        problem = exc.problem or exc.context or "syntax error"
        raise GraphError(f"invalid YAML: {problem}{col}", file, line) from None
    except yaml.YAMLError as exc:
        raise GraphError(f"invalid YAML: {exc}", file) from None


def load_yaml_file(path):
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise GraphError("file not found", str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise GraphError(f"cannot read file: {exc}", str(path)) from None
    return load_yaml_text(text, str(path)), text


def line_of(node, key=None, default: int = 0) -> int:
    """Line of ``node[key]`` (or of ``node`` itself when key is None)."""
    if key is not None:
        lines = getattr(node, "lines", None)
        if isinstance(lines, dict) and key in lines:
            return lines[key]
        if isinstance(lines, list) and isinstance(key, int) and 0 <= key < len(lines):
            return lines[key]
    return getattr(node, "line", default) or default
