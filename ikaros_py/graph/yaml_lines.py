"""Safe YAML loading that remembers where every mapping, key and list item stood.

Mappings load as :class:`MarkedDict` and sequences as :class:`MarkedList`; both
carry ``line`` (1-based, of the node itself) and ``lines`` (of each key or item),
so errors found long after parsing can still point at ``file:line``.

A graph file is data, never code, and may come from anyone, so loading is bounded:

- only plain types are built: null, bool, int, float, str, lists and mappings; a date
  stays the text it was written as (it would not survive ``meta.json`` otherwise) and
  the other YAML types (``!!binary``, ``!!set``, ``!!python/...``) are refused;
- the document is parsed by libyaml (PyYAML's C parser, when installed) into nodes, and
  values are built from them by :class:`_Builder`: nesting deeper than :data:`MAX_DEPTH`
  and aliases that expand to more than :data:`MAX_VALUES` values (an "alias bomb") are
  refused with the line of the node that crosses the limit, and so is a recursive alias
  (``&a [*a]``);
- an alias is built once and shared, never copied;
- a number in exponent notation without a dot (``1e-9``) is a float, not the text YAML 1.1
  makes of it;
- merge keys (``<<: *base``) work as YAML says: keys written in the mapping override
  merged ones; a key written twice is an error;
- a file is read only up to :data:`MAX_FILE_BYTES` (checked with ``stat`` and a bounded
  read, so ``/dev/zero`` or a pipe that never ends is refused, not read forever); a
  character YAML does not allow (a NUL byte) is one located line; an integer written with
  more than :data:`MAX_INT_DIGITS` digits is refused by its length before it is converted
  (64-bit bounds are the parameters' check, which needs the value; Python itself refuses
  to convert more than 4300 digits).
"""
from __future__ import annotations

import os
import re
import stat

import yaml

from ..errors import GraphError, shown

MAX_DEPTH = 64               # nested lists/mappings; real graph files need fewer than 10
MAX_VALUES = 2_000_000       # values a document may expand to, aliases counted every time used
MAX_FILE_BYTES = 64 << 20    # a graph or spec file; the largest real graphs are a few hundred kB
MAX_INT_DIGITS = 1000        # digits of one integer literal (2**63 has 19; more is refused by length)

_Base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)   # libyaml when PyYAML was built with it
MERGE_TAG = "tag:yaml.org,2002:merge"
STR_TAG, FLOAT_TAG = "tag:yaml.org,2002:str", "tag:yaml.org,2002:float"
_EXPONENT_RE = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")
INT_TAG = "tag:yaml.org,2002:int"


class MarkedDict(dict):
    line: int = 0
    lines: dict


class MarkedList(list):
    line: int = 0
    lines: list


class _Loader(_Base):
    """libyaml's parser and composer (nodes with marks); :class:`_Builder` makes the values."""

    def __init__(self, stream):
        super().__init__(stream)
        self._plain_tags: dict[str, str] = {}

    def resolve(self, kind, value, implicit):
        # The implicit tag of a plain scalar depends on its text alone: names, "class",
        # "from", "to" repeat thousands of times in a big graph, so resolve each text once.
        if kind is yaml.ScalarNode and implicit[0]:
            tag = self._plain_tags.get(value)
            if tag is None:
                tag = super().resolve(kind, value, implicit)
                if tag == STR_TAG and _EXPONENT_RE.fullmatch(value):
                    tag = FLOAT_TAG          # YAML 1.1 reads 1e-9 (no dot) as text; every user means a number
                self._plain_tags[value] = tag
            return tag
        return super().resolve(kind, value, implicit)


def _line(node) -> int:
    return node.start_mark.line + 1


class _Builder:
    """Nodes → plain values, MarkedDict and MarkedList.

    Recursive, but never deeper than MAX_DEPTH (checked on the way in); every node is
    built once (an alias returns the object already built, shared, with its expanded size
    remembered), so the cost is linear in the distinct nodes while the expanded size is
    counted as if every alias were written out.
    """

    def __init__(self, loader):
        self.loader = loader
        self.done: dict[int, tuple] = {}      # id(node) -> (value, expanded size)
        self.open: set[int] = set()
        self.scalars = {"tag:yaml.org,2002:str": None, "tag:yaml.org,2002:null": None,
                        "tag:yaml.org,2002:timestamp": None,      # a date stays its text
                        INT_TAG: self._integer,
                        "tag:yaml.org,2002:float": loader.construct_yaml_float,
                        "tag:yaml.org,2002:bool": loader.construct_yaml_bool}

    def build(self, node, depth: int = 1):
        key = id(node)
        hit = self.done.get(key)
        if hit is not None:
            return hit
        if type(node) is yaml.ScalarNode:
            tag = node.tag
            if tag not in self.scalars:
                self._refuse(node)
            make = self.scalars[tag]
            value = None if tag == "tag:yaml.org,2002:null" else node.value if make is None else make(node)
            out = (value, 1)
        else:
            if depth > MAX_DEPTH:
                raise GraphError(f"YAML nested more than {MAX_DEPTH} levels deep", None, _line(node))
            if key in self.open:
                raise GraphError("a YAML alias refers to a node that contains it (a recursive structure)",
                                 None, _line(node))
            self.open.add(key)
            if type(node) is yaml.SequenceNode and node.tag == "tag:yaml.org,2002:seq":
                out = self._sequence(node, depth)
            elif type(node) is yaml.MappingNode and node.tag == "tag:yaml.org,2002:map":
                out = self._mapping(node, depth)
            else:
                self._refuse(node)
            self.open.discard(key)
            if out[1] > MAX_VALUES:
                raise GraphError(f"YAML aliases expand to more than {MAX_VALUES} values here (an alias "
                                 "bomb?); write the values out or use fewer aliases", None, _line(node))
        self.done[key] = out
        return out

    def _integer(self, node):
        # the length first: converting a huge decimal literal is quadratic in its digits (and
        # Python refuses more than 4300 with a ValueError that names no line)
        digits = sum(c.isdigit() for c in node.value)
        if digits > MAX_INT_DIGITS:
            raise GraphError(f"integer with {digits} digits: far outside the 64-bit range of numbers a graph "
                             f"may hold (at most {MAX_INT_DIGITS} digits are read)", None, _line(node))
        try:
            return self.loader.construct_yaml_int(node)
        except ValueError as exc:
            raise GraphError(f"invalid integer {shown(node.value)}: {exc}", None, _line(node)) from None

    def _sequence(self, node, depth):
        items, lines, size = MarkedList(), [], 1
        for child in node.value:
            value, n = self.build(child, depth + 1)
            items.append(value)
            lines.append(child.start_mark.line + 1)
            size += n
        items.line, items.lines = _line(node), lines
        return items, size

    def _mapping(self, node, depth):
        explicit = sum(1 for k, _ in node.value if k.tag != MERGE_TAG)
        if explicit != len(node.value):
            self.loader.flatten_mapping(node)       # merged pairs first, then the mapping's own
        merged = len(node.value) - explicit
        out, lines, own, size = MarkedDict(), {}, set(), 1
        for i, (key_node, value_node) in enumerate(node.value):
            key, n = self.build(key_node, depth + 1)
            try:
                hash(key)
            except TypeError:
                raise GraphError("a mapping key must be a plain value", None, _line(key_node)) from None
            if i >= merged:                          # written here: may override a merged key, once
                if key in own:
                    raise GraphError(f"duplicate key {shown(key)}", None, _line(key_node))
                own.add(key)
            value, m = self.build(value_node, depth + 1)
            out[key] = value
            lines[key] = key_node.start_mark.line + 1
            size += n + m
        out.line, out.lines = _line(node), lines
        return out, size

    @staticmethod
    def _refuse(node):
        raise GraphError(f"invalid YAML: unsupported type {node.tag} (graph files hold numbers, strings, "
                         "true/false, null, lists and mappings)", None, _line(node))


def load_yaml_text(text: str, file: str):
    """Parse ``text``; syntax errors and the limits above become GraphError with a line."""
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        return _Builder(loader).build(node)[0]
    except GraphError as exc:
        exc.file = file
        raise
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        col = f" (column {mark.column + 1})" if mark else ""
        problem = exc.problem or exc.context or "syntax error"
        raise GraphError(f"invalid YAML: {problem}{col}", file, line) from None
    except yaml.reader.ReaderError as exc:       # a character YAML refuses (NUL, other controls)
        pos = exc.position if isinstance(exc.position, int) and 0 <= exc.position <= len(text) else 0
        line = text.count("\n", 0, pos) + 1
        col = pos - (text.rfind("\n", 0, pos) + 1) + 1
        raise GraphError(f"invalid YAML: character #x{exc.character:04x} is not allowed in a YAML file "
                         f"(column {col}; {exc.reason})" if isinstance(exc.character, int) else
                         f"invalid YAML: {exc.reason} (column {col})", file, line) from None
    except yaml.YAMLError as exc:
        raise GraphError("invalid YAML: " + " ".join(str(exc).split()), file) from None
    except RecursionError:       # the pure-Python parser (no libyaml) recursing into deep nesting
        raise GraphError(f"YAML nested more than {MAX_DEPTH} levels deep", file) from None
    finally:
        loader.dispose()


def read_text_bounded(path, limit: int | None = None) -> str:
    """The UTF-8 text of ``path``, refused (GraphError) when larger than ``limit`` bytes: the
    size is checked with ``stat`` before reading and the read itself stops after ``limit + 1``
    bytes (a device or a pipe has no size to stat)."""
    limit = MAX_FILE_BYTES if limit is None else limit
    too_big = f"file larger than {_size(limit)}: not a graph or spec file (is it a device or a data file?)"
    try:
        with open(path, "rb") as fh:
            st = os.fstat(fh.fileno())
            if stat.S_ISREG(st.st_mode) and st.st_size > limit:
                raise GraphError(too_big, str(path))
            if stat.S_ISDIR(st.st_mode):
                raise GraphError("is a directory, not a file", str(path))
            data = fh.read(limit + 1)
    except FileNotFoundError:
        raise GraphError("file not found", str(path)) from None
    except IsADirectoryError:
        raise GraphError("is a directory, not a file", str(path)) from None
    except OSError as exc:
        raise GraphError(f"cannot read file: {exc.strerror or exc}", str(path)) from None
    if len(data) > limit:
        raise GraphError(too_big, str(path))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise GraphError(f"cannot read file: not UTF-8 text (byte {exc.start + 1})", str(path), line) from None
    return text.replace("\r\n", "\n").replace("\r", "\n")      # as text mode reads it (universal newlines)


def _size(n: int) -> str:
    return f"{n >> 20} MB" if n >= 1 << 20 else f"{n} bytes"


def load_yaml_file(path):
    text = read_text_bounded(path)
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
