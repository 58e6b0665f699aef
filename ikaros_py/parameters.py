"""Module parameters: declaration, typing and checked conversion of values.

Values reach a parameter from the graph file, from enclosing groups and from the
command line.  Command-line values arrive as :class:`RawText` and are parsed as YAML
scalars or lists (``--set a.gain=2`` gives an int, ``--set a.value=[1,2]`` a list),
except for ``str`` parameters, which take the text as it is.
"""
from __future__ import annotations

import math
import numbers
import re

import numpy as np

from .errors import GraphError, shown

REQUIRED = object()  # sentinel: the parameter has no default and must be given
INT_LIMIT = 2**63    # int parameters fit numpy's int64 (shapes, counts, seeds): |value| < 2**63

TYPES = ("float", "int", "bool", "str", "list", "array")
ITEM_TYPES = ("float", "int", "bool", "str")


def is_number(v) -> bool:
    """A real number that is not a bool (YAML's true is an int to Python)."""
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def is_integer(v) -> bool:
    """An integral number that is not a bool."""
    return isinstance(v, numbers.Integral) and not isinstance(v, (bool, np.bool_))


_ARTICLE = {"float": "a number", "int": "an integer", "bool": "true or false", "str": "a string"}


class RawText(str):
    """A value typed on the command line, not yet parsed."""


_EXPONENT_RE = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def parse_text(text: str):
    """Command-line text as a value: a YAML scalar or list (``2`` → int, ``[1, 2]`` → list).

    A number in exponent notation without a dot (``1e-3``), which YAML 1.1 reads as a
    string, is a float.  Parsed by the graph files' loader, with its limits; raises
    GraphError on text it cannot read."""
    from .graph.yaml_lines import load_yaml_text    # here, not at the top: graph imports us
    value = load_yaml_text(str(text), "--set")
    if isinstance(value, str) and _EXPONENT_RE.fullmatch(value.strip()):
        return float(value)
    return value


_DURATION_RE = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(s|ms)\s*")


def duration_seconds(value) -> float | None:
    """The seconds of a duration written as text (``"1.5 s"``, ``"200 ms"``), else None."""
    m = _DURATION_RE.fullmatch(value) if isinstance(value, str) else None
    if m is None:
        return None
    return float(m.group(1)) * (0.001 if m.group(2) == "ms" else 1.0)


class ConversionError(ValueError):
    """A value does not fit a parameter; the message says what was expected.

    ``index`` is the path of list indices to the entry at fault (``()``: the value)."""

    def __init__(self, message: str, index: tuple = ()):
        super().__init__(message)
        self.index = index


def _type_of_default(default) -> str:
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, numbers.Integral):
        return "int"
    if isinstance(default, numbers.Real):
        return "float"
    if isinstance(default, str):
        return "str"
    if isinstance(default, np.ndarray):
        return "array"
    if isinstance(default, (list, tuple)):
        return "list"
    raise TypeError(f"cannot infer a parameter type from default {default!r}; give type=")


class Parameter:
    """A declared parameter of a module class.

    ``type`` is one of ``float, int, bool, str, list, array`` (``array``: a number or a
    nested list of numbers, delivered as a float64 numpy array).  It is inferred from
    ``default`` when not given.  ``choices`` restricts the allowed values; ``min`` and
    ``max`` bound numeric ones (for a list or array: every number in it); a bounded
    parameter refuses NaN and infinity unless ``allow_nonfinite=True``.  Integers must fit
    in 64 bits.  A default of ``None`` makes the parameter optional.

    A list or array may declare what it holds:

    - ``shape``: a tuple, one entry per nesting level, an int for a fixed length or
      None for any, e.g. ``shape=(None, 4)`` for rows of four numbers (a list row may
      stop early as an empty list: ``paths`` of ``shape=(None, None, 2)`` takes ``[]``
      for a robot without a path);
    - ``items`` (lists): the type of the innermost values, ``float``, ``int``, ``bool``
      or ``str``, with a trailing ``?`` when null is allowed too (``"float?"``).  Items
      are converted (``1`` to ``1.0`` for ``float``); numbers must be finite.

    ``unit`` (e.g. ``"m"``, ``"px"``, ``"deg"``) is shown by ``describe``.  Values are
    checked when the graph is loaded, so a bad one is reported at its file and line.

    An ``int`` parameter with ``unit="ticks"`` also takes a duration, ``"1.5 s"`` or
    ``"200 ms"`` (in a file, on ``--set``, as the class's default): it becomes the nearest
    whole number of ticks of the graph's ``tick_duration``, so a rule stated in seconds
    keeps its meaning when the tick changes (``"1 s"`` is 10 ticks at 0.1 s a tick, 20 at
    0.05).  The bounds apply to the ticks.

    ``live=True`` declares the parameter changeable while the graph runs (the live page,
    ``POST /api/params``, :meth:`Runtime.set_params`): the new value is checked like
    ``--set``, stored between two ticks, and the module's ``parameters_changed(names)``
    is called so it can update what it derived from the value in ``init``.

    ``default_when={"other": {value: default}}`` makes the default depend on another
    parameter of the same module: while ``other`` has ``value`` and nothing (file, group
    or ``--set``) set this parameter, it takes that default instead (a module's
    ``rules: paper`` choosing the paper's value for each of its rules, say).  A value
    set anywhere still wins.  The defaults are checked like any value when the class is
    declared.
    """

    def __init__(self, default=REQUIRED, *, type: str | None = None, choices=None,
                 min=None, max=None, doc: str = "", items: str | None = None, shape=None,
                 unit: str | None = None, live: bool = False,
                 allow_nonfinite: bool = False, default_when: dict | None = None):
        if type is None:
            if default is REQUIRED or default is None:
                raise TypeError("a Parameter without a default needs type=")
            # a count of ticks given as a duration ("1 s") is an int
            type = "int" if unit == "ticks" and duration_seconds(default) is not None else _type_of_default(default)
        if type not in TYPES:
            raise TypeError(f"unknown parameter type {type!r}; use one of {', '.join(TYPES)}")
        if items is not None and (type != "list" or items.rstrip("?") not in ITEM_TYPES):
            raise TypeError(f"items= is for type='list', one of {', '.join(ITEM_TYPES)} (optionally with '?'), "
                            f"got {items!r}")
        if shape is not None:
            if type not in ("list", "array"):
                raise TypeError("shape= is for type='list' or 'array'")
            shape = tuple(shape)
            if not all(d is None or (is_integer(d) and d >= 0) for d in shape):
                raise TypeError(f"shape= entries are lengths (int >= 0) or None, got {shape!r}")
        self.type = type
        self.items = items
        self.shape = shape
        self.unit = unit
        self.choices = list(choices) if choices is not None else None
        self.min, self.max = min, max
        self.allow_nonfinite = allow_nonfinite
        self.doc = doc
        self.live = bool(live)
        self.name = None
        self.default = REQUIRED
        if default is not REQUIRED:
            self.default = default if default is None else self.convert(default)
        self.default_when = self._check_default_when(default_when)

    def _check_default_when(self, default_when) -> dict:
        """``default_when`` checked and converted: {other parameter: {its value: this default}}."""
        if default_when is None:
            return {}
        if not isinstance(default_when, dict) or not all(
                isinstance(k, str) and isinstance(v, dict) and v for k, v in default_when.items()):
            raise TypeError(f"default_when= maps another parameter's name to {{its value: default}}, "
                            f"got {default_when!r}")
        try:
            return {other: {value: (None if d is None and self.default is None else self.convert(d))
                            for value, d in table.items()}
                    for other, table in default_when.items()}
        except ConversionError as exc:
            raise TypeError(f"default_when= holds a default the parameter refuses: {exc}") from None

    def default_for(self, values: dict, tick_duration: float | None = None):
        """The default given the module's other parameter ``values`` (see ``default_when``),
        a duration in ticks of ``tick_duration`` (s) when one is given."""
        for other, table in self.default_when.items():
            try:
                if values.get(other) in table:
                    return self.resolve(table[values[other]], tick_duration)
            except TypeError:           # an unhashable value (a list) selects no default
                pass
        return self.resolve(self.default, tick_duration)

    def resolve(self, value, tick_duration: float | None):
        """A value as the module gets it: a duration kept from the class (``convert``
        without a tick) in ticks of ``tick_duration`` (s); any other value as it is."""
        if tick_duration is not None and self.takes_duration and isinstance(value, str):
            return self.convert(value, tick_duration)
        return value

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj, objtype=None):
        if obj is None:
            return self
        # Built modules hold their value in the instance dict, which shadows us.
        return self.default if self.default is not REQUIRED else None

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def describe_type(self) -> str:
        text = self.type
        if self.shape is not None:
            text += " " + self._shape_text()
        if self.items is not None:
            text += f" of {self.items.rstrip('?')}" + (" or null" if self.items.endswith("?") else "")
        if self.choices is not None:
            text += " in {" + ", ".join(map(str, self.choices)) + "}"
        if self.min is not None or self.max is not None:
            lo = "" if self.min is None else self.min
            hi = "" if self.max is None else self.max
            text += f" [{lo}, {hi}]"
        if self.unit:
            text += f" {self.unit}" + (" (or a duration: '1.5 s')" if self.takes_duration else "")
        if self.live:
            text += ", live"
        return text

    # -- conversion -----------------------------------------------------------------
    @property
    def takes_duration(self) -> bool:
        """An int count of ticks that may be written as a duration (class docstring)."""
        return self.type == "int" and self.unit == "ticks"

    def convert(self, value, tick_duration: float | None = None):
        """Return ``value`` as this parameter's type, or raise ConversionError.

        ``tick_duration`` (s): the graph's, which turns a duration into ticks; without it (a
        class default) a duration stays as its text until the graph is known (``resolve``)."""
        if value is None and self.default is None:
            return None
        if isinstance(value, RawText) and self.type != "str":
            try:
                value = parse_text(value)
            except GraphError as exc:
                raise ConversionError(f"expects {self._a()}, got {shown(str(value))} ({exc.message})") from None
            if value is None and self.default is None:
                return None
        if self.takes_duration and isinstance(value, str):
            seconds = duration_seconds(value)
            if seconds is None:
                raise ConversionError(f"expects an integer number of ticks or a duration ('1.5 s', '200 ms'), "
                                      f"got {shown(value)}")
            if not math.isfinite(seconds):
                raise ConversionError(f"must be a finite duration, got {shown(value)}")
            if tick_duration is None:
                return " ".join(value.split())        # resolved once the graph's tick is known
            ticks = math.floor(seconds / tick_duration + 0.5)       # the nearest tick
            try:
                return self.convert(ticks)
            except ConversionError as exc:               # say what the ticks came from
                raise ConversionError(f"{exc} ({' '.join(value.split())} is {ticks} ticks of "
                                      f"{tick_duration:g} s)") from None
        converted = getattr(self, "_to_" + self.type)(value)
        if self.choices is not None and converted not in self.choices:
            raise ConversionError(
                f"must be one of {', '.join(map(repr, self.choices))}, got {shown(value)}")
        if self.type in ("float", "int"):
            self._check_bounds(converted, "")
        elif self.type == "list" and (self.shape is not None or self.items is not None):
            converted = self._check_nested(converted, 0, "")
        elif self.type == "array":
            self._check_array(converted)
        return converted

    def _check_bounds(self, v, where: str):
        if self.min is None and self.max is None:
            return
        if not self.allow_nonfinite and not math.isfinite(v):
            raise ConversionError(f"{where}must be a finite number (it has a range), got {shown(v)}")
        if self.min is not None and v < self.min:
            raise ConversionError(f"{where}must be >= {self.min}, got {shown(v)}")
        if self.max is not None and v > self.max:
            raise ConversionError(f"{where}must be <= {self.max}, got {shown(v)}")

    def _check_nested(self, v, depth: int, path: str, index: tuple = ()):
        """The list ``v`` at nesting ``depth`` against ``shape`` and ``items``; returns it converted."""
        where = f"entry {path} " if path else ""
        shape = self.shape
        if shape is not None and depth < len(shape):
            if not isinstance(v, (list, tuple)):
                raise ConversionError(f"{where}must be a list{self._expected()}, got {shown(v)}", index)
            want = shape[depth]
            if want is not None and len(v) != want:
                raise ConversionError(f"{where}must have {want} entries{self._expected()}, got {shown(v)}", index)
            return [self._check_nested(x, depth + 1, f"{path}[{i}]", index + (i,)) for i, x in enumerate(v)]
        if self.items is None:
            return v
        if shape is None and isinstance(v, (list, tuple)):      # items without a shape: any nesting
            return [self._check_nested(x, depth + 1, f"{path}[{i}]", index + (i,)) for i, x in enumerate(v)]
        try:
            return self._check_item(v, where)
        except ConversionError as exc:
            exc.index = index
            raise

    def _check_item(self, v, where: str):
        kind = self.items.rstrip("?")
        if v is None and self.items.endswith("?"):
            return None
        ok = {"float": is_number, "int": lambda x: is_integer(x) or (is_number(x) and float(x).is_integer()),
              "bool": lambda x: isinstance(x, (bool, np.bool_)), "str": lambda x: isinstance(x, str)}[kind](v)
        if ok and kind in ("float", "int") and not math.isfinite(v) and not self.allow_nonfinite:
            ok = False
        if not ok:
            raise ConversionError(f"{where}must be {_ARTICLE[kind]}{' or null' if self.items.endswith('?') else ''}"
                                  f"{self._expected()}, got {shown(v)}")
        v = {"float": float, "int": int, "bool": bool, "str": str}[kind](v)
        if kind in ("float", "int"):
            self._check_bounds(v, where)
        return v

    def _check_array(self, arr):
        if self.shape is not None:
            dims = self.shape
            if arr.ndim != len(dims) or any(d is not None and n != d for n, d in zip(arr.shape, dims)):
                raise ConversionError(f"must have shape {self._shape_text()}, got {_shown_array(arr)}")
        if (self.min is not None or self.max is not None or self.shape is not None) and arr.size:
            if not self.allow_nonfinite and not np.all(np.isfinite(arr)):
                raise ConversionError(f"must hold finite numbers, got {_shown_array(arr)}")
            if self.min is not None and arr.min() < self.min:
                raise ConversionError(f"values must be >= {self.min}, got {_shown_array(arr)}")
            if self.max is not None and arr.max() > self.max:
                raise ConversionError(f"values must be <= {self.max}, got {_shown_array(arr)}")

    def _shape_text(self) -> str:
        return "(" + ", ".join("n" if d is None else str(d) for d in self.shape) + ("," if len(self.shape) == 1 else "") + ")"

    def _expected(self) -> str:
        """' (a list of shape (n, 2) of float)': the declaration, for error messages."""
        if self.shape is None and self.items is None:
            return ""
        text = " (a list"
        if self.shape is not None:
            text += f" of shape {self._shape_text()}"
        if self.items is not None:
            text += f" of {self.items.rstrip('?')}"
        return text + ")"

    def _a(self) -> str:
        return {"float": "a number", "int": "an integer", "bool": "true or false",
                "str": "a string", "list": "a list", "array": "a number or a list of numbers"}[self.type]

    def _fail(self, value):
        raise ConversionError(f"expects {self._a()}, got {shown(value)}")

    def _to_float(self, v):
        if not is_number(v):
            self._fail(v)
        try:
            return float(v)
        except OverflowError:
            raise ConversionError(f"is too large for a float, got {shown(v)}") from None

    def _to_int(self, v):
        if not is_number(v):
            self._fail(v)
        if not isinstance(v, numbers.Integral):
            if not (math.isfinite(v) and float(v).is_integer()):
                self._fail(v)
        if not -INT_LIMIT < int(v) < INT_LIMIT:
            raise ConversionError(f"must fit in 64 bits (|value| < 2**63), got {shown(v)}")
        return int(v)

    def _to_bool(self, v):
        if isinstance(v, (bool, np.bool_)):
            return bool(v)
        if isinstance(v, numbers.Integral) and v in (0, 1):
            return bool(v)
        self._fail(v)

    def _to_str(self, v):
        if isinstance(v, str):
            return str(v)
        self._fail(v)

    def _to_list(self, v):
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, (list, tuple)):
            return list(v)
        self._fail(v)

    def _to_array(self, v):
        if isinstance(v, (bool, str)) or v is None:
            self._fail(v)
        try:
            arr = np.array(v, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            self._fail(v)
        arr.setflags(write=False)  # shared by every tick: a module must copy to change it
        return arr


def _shown_array(arr) -> str:
    """An array for an error line: as a list when small, numpy's summary when large."""
    return shown(arr.tolist() if arr.size <= 1000 else arr)
