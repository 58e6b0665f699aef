"""Module parameters: declaration, typing and checked conversion of values.

Values reach a parameter from the graph file, from enclosing groups and from the
command line.  Command-line values arrive as :class:`RawText` and are parsed as YAML
scalars or lists (``--set a.gain=2`` gives an int, ``--set a.value=[1,2]`` a list),
except for ``str`` parameters, which take the text as it is.
"""
from __future__ import annotations

import numbers
import re

import numpy as np
import yaml

REQUIRED = object()  # sentinel: the parameter has no default and must be given

TYPES = ("float", "int", "bool", "str", "list", "array")


class RawText(str):
    """A value typed on the command line, not yet parsed."""


_EXPONENT_RE = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def parse_text(text: str):
    """Command-line text as a value: a YAML scalar or list (``2`` → int, ``[1, 2]`` → list).

    A number in exponent notation without a dot (``1e-3``), which YAML 1.1 reads as a
    string, is a float.  Raises yaml.YAMLError on text YAML cannot read."""
    value = yaml.safe_load(str(text))
    if isinstance(value, str) and _EXPONENT_RE.fullmatch(value.strip()):
        return float(value)
    return value


class ConversionError(ValueError):
    """A value does not fit a parameter; the message says what was expected."""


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
    ``max`` bound numeric ones.  A default of ``None`` makes the parameter optional.
    """

    def __init__(self, default=REQUIRED, *, type: str | None = None, choices=None,
                 min=None, max=None, doc: str = ""):
        if type is None:
            if default is REQUIRED or default is None:
                raise TypeError("a Parameter without a default needs type=")
            type = _type_of_default(default)
        if type not in TYPES:
            raise TypeError(f"unknown parameter type {type!r}; use one of {', '.join(TYPES)}")
        self.type = type
        self.choices = list(choices) if choices is not None else None
        self.min, self.max = min, max
        self.doc = doc
        self.name = None
        self.default = REQUIRED
        if default is not REQUIRED:
            self.default = default if default is None else self.convert(default)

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
        if self.choices is not None:
            text += " in {" + ", ".join(map(str, self.choices)) + "}"
        if self.min is not None or self.max is not None:
            lo = "" if self.min is None else self.min
            hi = "" if self.max is None else self.max
            text += f" [{lo}, {hi}]"
        return text

    # -- conversion -----------------------------------------------------------------
    def convert(self, value):
        """Return ``value`` as this parameter's type, or raise ConversionError."""
        if value is None and self.default is None:
            return None
        if isinstance(value, RawText) and self.type != "str":
            try:
                value = parse_text(value)
            except yaml.YAMLError:
                raise ConversionError(f"expects {self._a()}, got {str(value)!r}") from None
            if value is None and self.default is None:
                return None
        converted = getattr(self, "_to_" + self.type)(value)
        if self.choices is not None and converted not in self.choices:
            raise ConversionError(
                f"must be one of {', '.join(map(repr, self.choices))}, got {value!r}")
        if self.type in ("float", "int"):
            if self.min is not None and converted < self.min:
                raise ConversionError(f"must be >= {self.min}, got {converted!r}")
            if self.max is not None and converted > self.max:
                raise ConversionError(f"must be <= {self.max}, got {converted!r}")
        return converted

    def _a(self) -> str:
        return {"float": "a number", "int": "an integer", "bool": "true or false",
                "str": "a string", "list": "a list", "array": "a number or a list of numbers"}[self.type]

    def _fail(self, value):
        raise ConversionError(f"expects {self._a()}, got {value!r}")

    def _to_float(self, v):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
            self._fail(v)
        return float(v)

    def _to_int(self, v):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
            self._fail(v)
        if isinstance(v, numbers.Integral):
            return int(v)
        if float(v).is_integer():
            return int(v)
        self._fail(v)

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
        except (TypeError, ValueError):
            self._fail(v)
        arr.setflags(write=False)  # shared by every tick: a module must copy to change it
        return arr
