"""Ikaros's ``IOModules/FileInput/InputFile``: one record of a text, CSV, TSV or JSON Lines file per tick."""
from __future__ import annotations

import csv
import io
import json
import re
from pathlib import Path

import numpy as np

from ikaros_py import Output, Parameter, State

from .base import IkarosModule

MAX_BYTES = 64 * 2**20       # a data file, not a database: refuse bigger ones with a message
_INDEXED = re.compile(r"^(.+):(\d+)$")
_SIZED = re.compile(r"^(.+)/(\d+)$")


def _format_of(path: str, fmt: str) -> str:
    if fmt != "auto":
        return fmt
    ext = Path(path).suffix.lower()
    return {".json": "json", ".jsonl": "jsonl", ".csv": "csv", ".tsv": "tsv"}.get(ext, "text")


def _table(text: str, fmt: str, delimiter: str) -> list[list[str]]:
    if fmt == "text" and not delimiter:
        rows = []
        for line in text.splitlines():
            line = line.split("#", 1)[0].replace(",", " ").replace(";", " ")
            if line.split():
                rows.append(line.split())
        return rows
    sep = delimiter or ("\t" if fmt == "tsv" else ",")
    return [row for row in csv.reader(io.StringIO(text, newline=""), delimiter=sep, strict=True) if row]


def _fields(header: list[str]) -> list[tuple[str, int]]:
    """Ikaros's header rules: NAME:0, NAME:1... make one vector, NAME/3 takes three columns."""
    fields, col = [], 0
    while col < len(header):
        m = _INDEXED.match(header[col])
        if m and int(m.group(2)) == 0:
            width = 1
            while col + width < len(header):
                n = _INDEXED.match(header[col + width])
                if not n or n.group(1) != m.group(1) or int(n.group(2)) != width:
                    break
                width += 1
            fields.append((m.group(1), width))
            col += width
            continue
        m = _SIZED.match(header[col])
        if m:
            if int(m.group(2)) <= 0:
                raise ValueError(f"column '{header[col]}': a column size must be positive")
            fields.append((m.group(1), int(m.group(2))))
        else:
            fields.append((header[col] or f"column_{col}", 1))
        col += 1
    return fields


def _identifier(name: str, index: int) -> str:
    out = re.sub(r"[^A-Za-z0-9_]", "_", name or f"column_{index}") or f"column_{index}"
    return "_" + out if out[0].isdigit() else out


def read_records(path: str, fmt: str = "auto", delimiter: str = "", header: bool = True):
    """The fields [(name, shape)] and records (an (n, values) float32 array) of a file, as Ikaros's InputFile reads it."""
    p = Path(path)
    if p.stat().st_size > MAX_BYTES:
        raise ValueError(f"is larger than {MAX_BYTES // 2**20} MiB")
    text = p.read_text(encoding="utf-8")
    fmt = _format_of(path, fmt)
    if fmt in ("json", "jsonl"):
        objects = json.loads(text) if fmt == "json" else \
            [json.loads(line) for line in text.splitlines() if line.strip()]
        if not isinstance(objects, list) or not all(isinstance(o, dict) for o in objects):
            raise ValueError("must hold JSON objects (a top-level array of them for json, one a line for jsonl)")
        if not objects:
            return [], np.zeros((0, 0), np.float32)
        keys = sorted(objects[0], key=lambda k: (k not in ("line", "tick", "time", "real_time"), k))
        fields = [(k, np.shape(objects[0][k]) or (1,)) for k in keys]
        rows = []
        for i, o in enumerate(objects):
            if set(o) != set(keys):
                raise ValueError(f"record {i + 1} has different fields from the first record")
            vals = []
            for k, shape in fields:
                a = np.asarray([np.nan if v is None else v for v in np.ravel(np.array(o[k], dtype=object))],
                               dtype=np.float32)
                if a.size != int(np.prod(shape)):
                    raise ValueError(f'record {i + 1}: field "{k}" does not match its initial shape')
                vals.extend(a.tolist())
            rows.append(vals)
        return fields, np.asarray(rows, np.float32)
    table = _table(text, fmt, delimiter)
    if not table:
        return [], np.zeros((0, 0), np.float32)
    fields = [(n, (w,)) for n, w in _fields(table[0])] if header else [("OUTPUT", (len(table[0]),))]
    width = sum(int(np.prod(s)) for _, s in fields)
    data = table[1:] if header else table
    rows = []
    for r, row in enumerate(data, start=2 if header else 1):
        if len(row) != width:
            raise ValueError(f"record {r} has {len(row)} columns; expected {width}")
        try:
            rows.append([float(v) for v in row])
        except ValueError:
            bad = next(v for v in row if not _is_float(v))
            raise ValueError(f"record {r} is not numeric: \"{bad}\"") from None
    return fields, np.asarray(rows, np.float32).reshape(len(rows), width)


def _is_float(text) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


class InputFile(IkarosModule):
    """Outputs one record of ``filename`` per tick (Ikaros ``IOModules/FileInput/InputFile``).

    As Ikaros's: the file is read when the graph is built and its first line names the
    outputs (``header``): ``NAME/3`` makes a 3-element output from three columns,
    ``NAME:0, NAME:1...`` (what OutputFile writes) one vector; other names one element
    each, made identifiers (``a-b`` -> ``a_b``). ``header`` false: all columns in
    ``OUTPUT``. Formats: ``text`` (whitespace, commas or semicolons between values, ``#``
    comments), ``csv``, ``tsv``, ``json`` (an array of objects) and ``jsonl`` (one object
    a line, a field per key, ``null`` read as NaN); ``auto`` picks by extension.
    After the last record the outputs become 0 and, with ``send_end_of_file``, the run
    ends (Ikaros's end-of-file notification ends it too).
    """

    filename = Parameter(type="str", doc="file to read (relative to the current directory)")
    format = Parameter(default="auto", type="str", choices=("auto", "text", "csv", "tsv", "json", "jsonl"),
                       doc="input format; auto: by the extension (.json .jsonl .csv .tsv, else text)")
    delimiter = Parameter(default="", type="str", doc="one character overriding the text/csv/tsv delimiter")
    header = Parameter(default=True, doc="the first record names and sizes the outputs (false: one OUTPUT)")
    send_end_of_file = Parameter(default=True, doc="end the run after the final record (false: outputs 0 and go on)")
    fields: tuple = ()           # (output name, shape) per field, set by specialize

    @classmethod
    def specialize(cls, params, locate):
        name = params["filename"]
        if not name:
            raise locate("filename", "must not be empty")
        if len(params["delimiter"]) > 1:
            raise locate("delimiter", f"must be a single character, got {params['delimiter']!r}")
        try:
            fields, records = read_records(name, params["format"], params["delimiter"], params["header"])
        except FileNotFoundError:
            raise locate("filename", f"'{name}': no such file") from None
        except (OSError, ValueError, UnicodeDecodeError) as exc:
            raise locate("filename", f"'{name}': could not be read as Ikaros's InputFile does: {exc}") from None
        attrs = {"__doc__": cls.__doc__, "__module__": cls.__module__, "__qualname__": cls.__qualname__}
        names = []
        for i, (source, shape) in enumerate(fields):
            base = out = _identifier(source, i)
            k = 2
            while out in names:
                out, k = f"{base}_{k}", k + 1
            names.append(out)
            attrs[f"_out{i}"] = Output(shape=tuple(int(d) for d in shape), name=out,
                                       doc=f"values read from field \"{source}\"")
        attrs["fields"] = tuple(zip(names, [tuple(s) for _, s in fields]))
        attrs["_records"] = records
        return type(cls.__qualname__, (cls,), attrs)

    _next = State(doc="index of the next record to emit")

    def init(self):
        outs = type(self).outputs
        self._targets = [self.__dict__[outs[name].attr].reshape(-1) for name, _ in self.fields]
        self._next = 0

    def available_ticks(self):
        return None if not self.send_end_of_file else max(0, len(self._records) - self._next) + 1

    def tick(self):
        records = self._records
        if self._next < len(records):
            row, off = records[self._next], 0
            for target in self._targets:
                target[:] = row[off:off + target.size]
                off += target.size
            self._next += 1
            return
        if self._next == len(records):
            for target in self._targets:
                target[:] = 0.0
            self._next += 1
            if self.send_end_of_file:
                self.request_stop(f"{self.name}: end of file")
