"""Ikaros's ``IOModules/FileOutput/OutputFile``: its input as rows of a delimited text file (or JSON Lines)."""
import json
import math
import re
import time

import numpy as np

from ikaros_py import Input, Parameter, State, Transient

from .base import IkarosModule, format_shortest, format_shortest32

TIMESTAMPS = ("none", "line", "tick", "time", "real_time")


_HASHES = re.compile(r"(?<!\\)#+")


def sequence_name(pattern: str, index: int) -> str:
    """Ikaros's file-name sequences: the first run of ``#`` becomes ``index`` (``#``: unpadded,
    ``###``: zero-padded to three digits); ``\\#`` is a literal ``#``."""
    name = _HASHES.sub(lambda m: str(index) if len(m.group()) == 1 else str(index).zfill(len(m.group())),
                       pattern, count=1)
    return name.replace("\\#", "#")


def _quote(label: str, delimiter: str) -> str:
    if not any(c in label for c in (delimiter, '"', "\r", "\n")):
        return label
    return '"' + label.replace('"', '""') + '"'


class OutputFile(IkarosModule):
    """Writes INPUT, flattened, as one row per tick (Ikaros ``IOModules/FileOutput/OutputFile``).

    Ikaros's text formats: ``csv`` (``,``) or ``tsv`` (tab), or ``delimiter``; a header row
    (``header``) of the timestamp column (``time/1``, ``tick/1``, ``line/1``...) and each
    connection's label (its source port when unlabelled), ``NAME:0``, ``NAME:1``... for a
    connection of several elements; numbers ``fixed`` with ``decimals`` digits or ``full``
    (the shortest text that reads back as the float32). ``time`` is Ikaros's nominal time
    (tick * tick duration, the tick counted from 1), ``tick`` that tick, ``line`` the row
    number from 0. ``jsonl`` writes one JSON object a line, ``json`` a JSON array of them:
    the timestamp and each connection's values under its label (labels are required,
    unique, and not line/tick/time/real_time; numbers as in csv, NaN and infinities null). WRITE
    connected: a row only while WRITE[0] > 0 (``single_trigger``: on its rising edge).
    Bad settings are refused at start with Ikaros's messages.

    The file is ``filename`` inside the run's record directory (``-u DIR`` on the Ikaros
    command line, ``--record`` otherwise), as Ikaros writes inside UserData.
    ``#`` in the file name is ``start_index`` (``data_##.csv``: ``data_00.csv``). Not supported
    here: NEWFILE (the next file of a sequence), ``directory``, multi-dimensional JSON fields
    (each connection's values are written as a flat list).
    """

    filename = Parameter(default="output.csv", type="str", doc="file to write, inside the record directory")
    format = Parameter(default="csv", type="str", doc="csv, tsv, json or jsonl")
    delimiter = Parameter(default="", type="str", doc="one character overriding the csv/tsv delimiter")
    number_format = Parameter(default="fixed", type="str",
                              doc="fixed: `decimals` digits after the point; full: shortest exact float32 text")
    decimals = Parameter(default=4, min=0, max=20, doc="digits after the decimal point in fixed format")
    timestamp = Parameter(default="time", type="str",
                          doc="first column: none, line (row number), tick, time (nominal s) or real_time (s)")
    existing_file = Parameter(default="error", type="str", choices=("error", "overwrite", "append"),
                              doc="when the file exists: error, overwrite or append")
    header = Parameter(default=True, doc="write the column header (csv and tsv)")
    single_trigger = Parameter(default=False, doc="with WRITE connected, write only on its rising edge")
    flush_interval = Parameter(default=1, min=0, doc="flush after this many rows (0: only at the end)")
    start_index = Parameter(default=0, min=0, doc="the number put in place of the filename's # (## zero-pads to 2)")
    INPUT = Input(doc="values written as one flattened row")
    INPUT.use_label = True
    INPUT.flatten = True
    WRITE = Input(optional=True, doc="write while its first element is > 0 (disconnected: every tick)")
    # A resumed run writes its file anew from the loaded tick (a text file is not rewound), as VideoWriter does.
    _file = Transient(doc="the open output file")
    _line = State(doc="rows written (the 'tick' timestamp when it counts rows)")
    _rows = State(doc="rows since the last flush")
    _records = State(doc="JSON records written")
    _previous = State(doc="WRITE's state on the last tick (single_trigger)")
    _t0 = Transient(doc="wall-clock start of the file's timestamps")

    def init(self):
        def bad(param, message):
            return self.parameter_error(param, message)
        for param, options in (("format", ("csv", "tsv", "json", "jsonl")), ("number_format", ("fixed", "full")),
                               ("existing_file", ("error", "overwrite", "append"))):
            if getattr(self, param) not in options:
                raise bad(param, f'Invalid parameter value "{getattr(self, param)}" (one of {", ".join(options)})')
        if self.timestamp not in TIMESTAMPS:
            raise bad("timestamp", 'OutputFile timestamp must be "none", "line", "tick", "time", or "real_time"')
        if len(self.delimiter) > 1:
            raise bad("delimiter", "OutputFile delimiter must be exactly one character")
        if self.delimiter in ('"', "\n", "\r", "\0"):
            raise bad("delimiter", "OutputFile delimiter cannot be a line break, NUL, or quotation mark")
        if re.search(r"%[-+ #0]*\d*(\.\d+)?[dioux]", self.filename):
            raise bad("filename", "Image sequences do not support printf-style formats here; use # or ####")
        self._json = self.format in ("json", "jsonl")
        self._sep = self.delimiter or ("\t" if self.format == "tsv" else ",")
        self._file = None
        self._line = 0
        self._rows = 0
        self._records = 0
        self._previous = False
        self._t0 = None
        labels = self.input_label_list("INPUT") or [("", "INPUT", self.INPUT.size)]
        self._labels = []
        for label, source, n in labels:
            name = label or source
            self._labels += [name] if n == 1 else [f"{name}:{i}" for i in range(n)]
        if self._json:
            kind = "JSONL" if self.format == "jsonl" else "JSON"
            names = [label for label, _, _ in labels]
            if not all(names):
                raise bad("INPUT", f"OutputFile {kind} connections require explicit labels")
            for name in names:
                if name in TIMESTAMPS[1:]:
                    raise bad("INPUT", f'OutputFile {kind} connection label "{name}" is reserved')
                if names.count(name) > 1:
                    raise bad("INPUT", f'OutputFile {kind} connection label "{name}" is duplicated')
            self._fields, off = [], 0
            for label, _, n in labels:
                self._fields.append((json.dumps(label), off, n))
                off += n
        self._flat = self.INPUT.reshape(-1)
        if self.number_format == "full":
            self._fmt = format_shortest32
        else:
            spec = f".{int(self.decimals)}f"
            self._fmt = lambda v: format(float(np.float32(v)), spec)

    def _open(self):
        path = self.output_path("filename")
        path = path.with_name(sequence_name(path.name, int(self.start_index)))
        mode = {"error": "x", "overwrite": "w", "append": "a"}[self.existing_file]
        try:
            existed = path.exists() and path.stat().st_size > 0
            path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(path, mode, encoding="utf-8", newline="")
        except FileExistsError:
            raise self.parameter_error("filename", f"'{path}' exists (existing_file=\"error\"; "
                                       "give existing_file=\"overwrite\" or \"append\")") from None
        if self.format == "json":
            self._file.write("[\n")
        elif not self._json and self.header and not (mode == "a" and existed):
            head = ([f"{self.timestamp}/1"] if self.timestamp != "none" else []) + \
                   [_quote(x, self._sep) for x in self._labels]
            if head:
                self._file.write(self._sep.join(head) + "\n")
        self._t0 = time.perf_counter()

    def _stamp(self):
        kind = self.timestamp
        if kind == "line":
            return self._line
        if kind == "tick":
            return self.ikaros_tick()
        if kind == "time":
            return format_shortest(self.ikaros_time())
        return format_shortest(time.perf_counter() - self._t0)

    def _should_write(self) -> bool:
        if self.WRITE is None:
            return True
        active = bool(self.WRITE.flat[0] > 0)
        result = active and not self._previous if self.single_trigger else active
        self._previous = active
        return result

    def tick(self):
        if self._file is None:
            self._open()
        if not self._should_write():
            return
        if self._json:
            parts = [] if self.timestamp == "none" else [f'"{self.timestamp}":{self._stamp()}']
            values = ["null" if not math.isfinite(v) else self._fmt(v) for v in self._flat.tolist()]
            for key, off, n in self._fields:              # numbers in the data format, as Ikaros writes them
                parts.append(key + ":[" + ",".join(values[off:off + n]) + "]")
            row = "{" + ",".join(parts) + "}"
            if self.format == "json" and self._records:
                row = ",\n" + row
            self._records += 1
        else:
            fields = [] if self.timestamp == "none" else [str(self._stamp())]
            fields += [self._fmt(v) for v in self._flat.tolist()]
            row = self._sep.join(fields)
        self._file.write(row if self.format == "json" else row + "\n")
        self._line += 1
        self._rows += 1
        if self.flush_interval and self._rows >= self.flush_interval:
            self._file.flush()
            self._rows = 0

    def close(self):
        if self._file is not None:
            if self.format == "json":
                self._file.write("\n]\n" if self._records else "]\n")
            self._file.close()
            self._file = None
