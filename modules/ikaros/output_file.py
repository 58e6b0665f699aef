"""Ikaros's ``IOModules/FileOutput/OutputFile``: its input as rows of a delimited text file, a JSON array or JSON Lines."""
import json
import math
import re
import time
import warnings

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


class _Refused(Exception):
    """A file OutputFile cannot open or append to (Ikaros's ``runtime_error`` text)."""


# Ikaros's GetRunTime(): one wall-clock reading per tick for every module of a run (two
# OutputFiles writing real_time write the same numbers). Keyed by the run's clock.
_RUN_TIMES: dict = {}


def _run_time(clock) -> float:
    """Seconds since the run's first tick that asked, read once per tick (s; 0 on that tick)."""
    entry = _RUN_TIMES.get(id(clock))
    if entry is None or entry[0] is not clock:
        entry = _RUN_TIMES[id(clock)] = [clock, clock.tick, 0.0, time.perf_counter()]
    if entry[1] != clock.tick:
        entry[1], entry[2] = clock.tick, time.perf_counter() - entry[3]
    return entry[2]


def _first_record(text: str) -> tuple[str, int, bool]:
    """A delimited file's first record (quotes may hold line breaks), its number of records and
    whether it ends with a line break, as Ikaros's InspectExistingFile counts them."""
    first, done, quoted, records, i = [], False, False, 0, 0
    while i < len(text):
        c = text[i]
        if c == '"':
            if quoted and text[i + 1:i + 2] == '"':
                if not done:
                    first.append('""')
                i += 2
                continue
            quoted = not quoted
        if c == "\n" and not quoted:
            if not done:
                done = True
                if first and first[-1] == "\r":
                    first.pop()
            records += 1
        elif not done:
            first.append(c)
        i += 1
    if quoted:
        raise _Refused("Existing OutputFile has an unterminated quoted field")
    ends = not text or text.endswith("\n")
    if text and not ends:
        records += 1
        if not done and first and first[-1] == "\r":
            first.pop()
    return "".join(first), records, ends


class OutputFile(IkarosModule):
    """Writes INPUT as one record per tick (Ikaros ``IOModules/FileOutput/OutputFile``).

    Ikaros's text formats: ``csv`` (``,``) or ``tsv`` (tab), or ``delimiter``; a header row
    (``header``) of the timestamp column (``time/1``, ``tick/1``, ``line/1``...) and each
    connection's label (its source port when unlabelled), ``NAME:0``, ``NAME:1``... for a
    connection of several elements; numbers ``fixed`` with ``decimals`` digits or ``full``
    (the shortest text that reads back as the float32). ``time`` is Ikaros's nominal time
    (tick * tick duration, the tick counted from 1), ``tick`` that tick, ``line`` the record
    number in the file from 0, ``real_time`` the seconds since the first tick (one reading a
    tick, shared by every OutputFile). ``jsonl`` writes one JSON object a line, ``json`` a
    JSON array of them: the timestamp and each connection's values under its label, in the
    shape of its source selection (``[[1,2],[3,4]]``; a delay range adds the delays as the
    outer dimension); labels are required, unique, and not line/tick/time/real_time; numbers
    as in csv, NaN and infinities null. WRITE connected: a record only while WRITE[0] > 0
    (``single_trigger``: on its rising edge). NEWFILE's rising edge opens the next file of
    the ``#`` sequence (when it cannot be opened, a warning, and the current file goes on).

    ``existing_file``: ``error`` refuses a file that exists (``OutputFile already exists``),
    ``overwrite`` replaces it, ``append`` checks it first as Ikaros does (a csv/tsv header must
    be the configured one, a JSON array's records and JSONL lines must have the configured
    keys and shapes) and continues it (``line`` from its number of records). Bad settings are
    refused with Ikaros's messages.

    The file is ``filename`` inside the run's record directory (``-u DIR`` on the Ikaros
    command line, ``--record`` otherwise), as Ikaros writes inside UserData; it is opened at
    the first tick (Ikaros: at set-up, so ``-s0`` creates it there and not here).
    ``#`` in the file name is the file's number, from ``start_index`` (``data_##.csv``:
    ``data_00.csv``). Not supported here: ``directory``.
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
                              doc="when the file exists: error, overwrite or append (checked first)")
    header = Parameter(default=True, doc="write the column header (csv and tsv)")
    single_trigger = Parameter(default=False, doc="with WRITE connected, write only on its rising edge")
    flush_interval = Parameter(default=1, min=0, doc="flush after this many rows (0: only at the end)")
    start_index = Parameter(default=0, min=0, doc="the number put in place of the filename's # (## zero-pads to 2)")
    INPUT = Input(doc="values written as one flattened row, or as labelled, shape-keeping JSON fields")
    INPUT.use_label = True
    INPUT.flatten = True
    WRITE = Input(optional=True, doc="write while its first element is > 0 (disconnected: every tick)")
    NEWFILE = Input(optional=True, doc="on a rising edge of its first element, open the next file of the # sequence")
    # A resumed run writes its file anew from the loaded tick (a text file is not rewound), as VideoWriter does.
    _file = Transient(doc="the open output file")
    _opened = Transient(doc="whether the first file was opened (a resumed run opens its file anew)")
    _path = Transient(doc="the file being written")
    _index = State(doc="the number of the file being written (the filename's #)")
    _line = State(doc="the line timestamp: records in the file before the next")
    _rows = State(doc="rows since the last flush")
    _records = State(doc="JSON array records in the file")
    _previous = State(doc="WRITE's state on the last tick (single_trigger)")
    _previous_new = State(doc="NEWFILE's state on the last tick")
    _failed = State(doc="a write failed: nothing more is written")
    _warned = State(doc="the NEWFILE-without-# warning was given")

    def init(self):
        def bad(param, message):
            return self.parameter_error(param, message)
        for param, options in (("format", ("csv", "tsv", "json", "jsonl")), ("number_format", ("fixed", "full")),
                               ("existing_file", ("error", "overwrite", "append"))):
            if getattr(self, param) not in options:
                raise bad(param, f'Invalid parameter value "{getattr(self, param)}" (one of {", ".join(options)})')
        if self.timestamp not in TIMESTAMPS:
            raise bad("timestamp", 'OutputFile timestamp must be "none", "line", "tick", "time", or "real_time"')
        if not self.filename:
            raise bad("filename", "OutputFile filename must not be empty")
        self._json = self.format in ("json", "jsonl")
        if self.delimiter and self._json:
            raise bad("delimiter", "OutputFile delimiter is not used with JSON formats")
        if len(self.delimiter) > 1:
            raise bad("delimiter", "OutputFile delimiter must be exactly one character")
        if self.delimiter in ('"', "\n", "\r", "\0"):
            raise bad("delimiter", "OutputFile delimiter cannot be a line break, NUL, or quotation mark")
        if float(self.decimals) != int(self.decimals):
            raise bad("decimals", "OutputFile decimals must be an integer from 0 to 20")
        if float(self.start_index) != int(self.start_index):
            raise bad("start_index", "OutputFile start_index must be a non-negative integer")
        if re.search(r"%[-+ #0]*\d*(\.\d+)?[dioux]", self.filename):
            raise bad("filename", "Image sequences do not support printf-style formats here; use # or ####")
        for port in ("WRITE", "NEWFILE"):
            value = getattr(self, port)
            if value is not None and value.size != 1:
                raise bad(port, f"OutputFile {port} must be a scalar")
        self._sep = self.delimiter or ("\t" if self.format == "tsv" else ",")
        self._file = self._path = None
        self._opened = self._previous = self._previous_new = self._failed = self._warned = False
        self._index = int(self.start_index)
        self._line = self._rows = self._records = 0
        self._sequence = bool(_HASHES.search(self.filename))
        labels = self.input_label_list("INPUT") or [("", "INPUT", self.INPUT.size)]
        self._labels = []
        for label, source, n in labels:
            name = label or source
            self._labels += [name] if n == 1 else [f"{name}:{i}" for i in range(n)]
        self._fields = []
        if self._json:
            self._json_fields(labels)
        self._flat = self.INPUT.reshape(-1)
        if self.number_format == "full":
            self._fmt = format_shortest32
        else:
            spec = f".{int(self.decimals)}f"
            self._fmt = lambda v: format(float(np.float32(v)), spec)

    def _json_fields(self, labels):
        kind = "JSONL" if self.format == "jsonl" else "JSON"
        names = [label for label, _, _ in labels]
        if not all(names):
            raise self.parameter_error("INPUT", f"OutputFile {kind} connections require explicit labels")
        for name in names:
            if name in TIMESTAMPS[1:]:
                raise self.parameter_error("INPUT", f'OutputFile {kind} connection label "{name}" is reserved')
            if names.count(name) > 1:
                raise self.parameter_error("INPUT", f'OutputFile {kind} connection label "{name}" is duplicated')
        getter = getattr(self, "input_part_shapes", None)
        shapes = getter("INPUT") if getter is not None else []
        off = 0
        for i, (label, source, n) in enumerate(labels):
            shape = tuple(shapes[i]) if i < len(shapes) else (n,)
            if int(np.prod(shape)) != n:
                raise self.parameter_error("INPUT", f'OutputFile could not preserve the shape of connection "{source}"')
            self._fields.append((label, json.dumps(label), off, n, shape))
            off += n

    # --- files -------------------------------------------------------------------------

    def _file_path(self, index: int):
        path = self.output_path("filename")
        return path.with_name(sequence_name(path.name, index))

    def _header(self) -> str:
        if self._json or not self.header:
            return ""
        head = ([f"{self.timestamp}/1"] if self.timestamp != "none" else []) + \
            [_quote(x, self._sep) for x in self._labels]
        return self._sep.join(head)

    def _keys(self) -> list:
        return ([self.timestamp] if self.timestamp != "none" else []) + [f[0] for f in self._fields]

    def _check_record(self, record) -> None:
        """Ikaros's ValidateJSONObject: the configured keys, a numeric timestamp, shaped fields."""
        if not isinstance(record, dict):
            raise _Refused("record is not a JSON object")
        keys = self._keys()
        if len(record) != len(keys):
            raise _Refused("record keys do not match the configured fields")
        for key in keys:
            if key not in record:
                raise _Refused(f'record is missing key "{key}"')
        if self.timestamp != "none" and not _is_number(record[self.timestamp]):
            raise _Refused("timestamp field is not numeric")
        for label, _, _, _, shape in self._fields:
            if not _matches(record[label], shape):
                raise _Refused(f'field "{label}" does not match its configured shape')

    def _prepare(self, path):
        """Open ``path`` as Ikaros's PrepareFile does; returns (file, line number, JSON records)."""
        if path.exists() and not path.is_file():
            raise _Refused(f'OutputFile path is not a regular file: "{path}"')
        exists = path.exists()
        if self.existing_file == "error" and exists:
            raise _Refused(f'OutputFile already exists: "{path}"')
        append = self.existing_file == "append"
        line = records = 0
        prefix = ""
        nonempty = exists and path.stat().st_size > 0
        if append and nonempty:
            line, records, prefix, cut = self._inspect(path)
            if cut is not None:
                with open(path, "r+b") as f:
                    f.truncate(cut)
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            f = open(path, "a" if append else "w", encoding="utf-8", newline="")
        except OSError as exc:
            raise _Refused(f'Could not open OutputFile "{path}": {exc.strerror or exc}') from None
        if self.format == "json":
            if not (append and nonempty):
                f.write("[")
        else:
            f.write(prefix)
            if not (append and nonempty) and self._header():
                f.write(self._header() + "\n")
        f.flush()
        return f, line, records

    def _inspect(self, path):
        """An existing file to append to, checked: (line number, JSON records, text to write
        first, the byte length to cut the file to)."""
        data = path.read_bytes()
        text = data.decode("utf-8", errors="replace")
        if self.format == "json":
            try:
                records = json.loads(text)
                if not isinstance(records, list):
                    raise _Refused("top-level value is not an array")
                for record in records:
                    self._check_record(record)
            except (ValueError, _Refused) as exc:
                raise _Refused(f'Existing OutputFile is not a valid compatible JSON array: {exc}: "{path}"') from None
            body = data.rstrip()[:-1].rstrip()           # before the closing bracket
            return len(records), len(records), "", len(body)
        if self.format == "jsonl":
            lines = text.split("\n")
            if lines and lines[-1] == "":
                lines.pop()
            for i, line in enumerate(lines, start=1):
                line = line.removesuffix("\r")
                try:
                    if not line:
                        raise _Refused("empty record")
                    self._check_record(json.loads(line))
                except (ValueError, _Refused) as exc:
                    raise _Refused(f'Existing OutputFile has an invalid JSONL record at line {i}: {exc}: '
                                   f'"{path}"') from None
            return len(lines), 0, "" if text.endswith("\n") else "\n", None
        try:
            first, count, ends = _first_record(text)
        except _Refused as exc:
            raise _Refused(f'{exc}: "{path}"') from None
        header = self._header()
        if header and first != header:
            raise _Refused(f'Existing OutputFile header does not match the configured columns: "{path}"')
        return (count - 1 if header else count), 0, "" if ends else "\n", None

    def _close(self):
        if self._file is None:
            return
        if self.format == "json":
            self._file.write("]\n" if self._records == 0 else "\n]\n")
        self._file.close()
        self._file = None
        self._rows = self._records = 0

    def _activate(self, prepared, path, index):
        self._file, self._line, self._records = prepared
        self._path, self._index, self._rows, self._failed = path, index, 0, False

    def _open_first(self):
        self._opened = True
        path = self._file_path(self._index)
        try:
            self._activate(self._prepare(path), path, self._index)
        except _Refused as exc:
            raise self.parameter_error("filename", str(exc)) from None

    def _open_next(self):
        if not self._sequence:
            if not self._warned:
                warnings.warn(f"{self.name}: OutputFile NEWFILE was ignored because filename has no # placeholder",
                              RuntimeWarning, stacklevel=2)
                self._warned = True
            return
        path = self._file_path(self._index + 1)
        try:
            prepared = self._prepare(path)
        except _Refused as exc:
            warnings.warn(f'{self.name}: Could not open the next OutputFile; continuing with "{self._path}": {exc}',
                          RuntimeWarning, stacklevel=2)
            return
        self._close()
        self._activate(prepared, path, self._index + 1)

    # --- records -------------------------------------------------------------------------

    def _stamp(self):
        kind = self.timestamp
        if kind == "line":
            return self._line
        if kind == "tick":
            return self.ikaros_tick()
        if kind == "time":
            return format_shortest(self.ikaros_time())
        return format_shortest(_run_time(self._binding.clock))

    def _should_write(self) -> bool:
        if self.WRITE is None:
            return True
        active = bool(self.WRITE.flat[0] > 0)
        result = active and not self._previous if self.single_trigger else active
        self._previous = active
        return result

    def _new_file_requested(self) -> bool:
        if self.NEWFILE is None:
            return False
        active = bool(self.NEWFILE.flat[0] > 0)
        requested = active and not self._previous_new
        self._previous_new = active
        return requested

    def _json_record(self) -> str:
        parts = [] if self.timestamp == "none" else [f'"{self.timestamp}":{self._stamp()}']
        values = ["null" if not math.isfinite(v) else self._fmt(v) for v in self._flat.tolist()]
        for _, key, off, n, shape in self._fields:
            parts.append(key + ":" + _nested(values[off:off + n], shape))
        return "{" + ",".join(parts) + "}"

    def tick(self):
        if not self._opened:
            self._open_first()
        if self._new_file_requested():
            self._open_next()
        if not self._should_write() or self._failed or self._file is None:
            return
        if self.format == "json":
            row = ("\n" if self._records == 0 else ",\n") + self._json_record()
            self._records += 1
        elif self._json:
            row = self._json_record() + "\n"
        else:
            fields = [] if self.timestamp == "none" else [str(self._stamp())]
            fields += [self._fmt(v) for v in self._flat.tolist()]
            row = self._sep.join(fields) + "\n"
        try:
            self._file.write(row)
            self._rows += 1
            if self.flush_interval and self._rows >= self.flush_interval:
                self._file.flush()
                self._rows = 0
        except OSError as exc:           # Ikaros: a warning, and this module writes no more
            self._failed = True
            warnings.warn(f'{self.name}: Could not write OutputFile row to "{self._path}": {exc}',
                          RuntimeWarning, stacklevel=2)
            return
        if self.timestamp == "line":
            self._line += 1

    def close(self):
        self._close()


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _matches(value, shape) -> bool:
    if not shape:
        return value is None or _is_number(value)
    return isinstance(value, list) and len(value) == shape[0] and all(_matches(v, shape[1:]) for v in value)


def _nested(values: list, shape: tuple) -> str:
    """Flat value texts as a JSON array of ``shape`` (row-major), as Ikaros's WriteJSONArray writes them."""
    if len(shape) <= 1:
        return "[" + ",".join(values) + "]"
    step = len(values) // shape[0] if shape[0] else 0
    return "[" + ",".join(_nested(values[i * step:(i + 1) * step], shape[1:]) for i in range(shape[0])) + "]"
