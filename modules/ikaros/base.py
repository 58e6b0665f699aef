"""What the Ikaros family shares: its registry names and Ikaros's number formats."""
from __future__ import annotations

import math

import numpy as np

from ikaros_py import Module, Parameter

from . import PREFIX

# Ikaros's log levels (Component::LogLevelParameterInfo), by name or by index.
LOG_LEVELS = ("inherit", "quiet", "exception", "end_of_file", "terminate", "fatal_error", "warning", "print",
              "debug", "trace")
MODULE_STARTS = ("at_tick", "first_data", "all_data")


class IkarosModule(Module):
    """Base of the Ikaros family: a subclass's ``__name__`` becomes ``ikaros.<Name>``.

    The name is what graphs, ``describe`` and error messages show, so a YAML graph's
    ``class: ikaros.Sum`` and a message about it say the same thing; ``__qualname__``
    (what pickling and the module's attribute use) stays the plain Ikaros name.
    """

    # The parameters Ikaros's kernel gives every module (kernel_setup.cc, AddModule), so that an
    # .ikg setting them loads, -i lists them as Ikaros's info does and describe shows them
    # (``async``, a Python keyword, is set on the class below).
    log_level = Parameter(default="inherit", type="str",
                          doc="Ikaros's log level (inherit, quiet ... warning, print, debug, trace, or its "
                              "index); ikaros-py's messages do not depend on it")
    module_start = Parameter(default="at_tick", type="str", choices=("at_tick",),
                             doc="when Ikaros starts the module; at_tick only here (Ikaros's first_data and "
                                 "all_data are not supported: every module ticks from the first tick)")
    start_tick = Parameter(default=0, type="int", min=0, max=0,
                           doc="the tick Ikaros starts the module at; 0 only here (every module ticks from the "
                               "first tick)")
    color = Parameter(default="black", type="str", doc="Ikaros's WebUI colour of the module (not used here)")

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.__name__ = PREFIX + cls.__qualname__

    def ikaros_info(self) -> dict:
        """Parameter values as Ikaros's info (``-i``) shows them: an inherited log level as the
        level it inherits (Ikaros's default, warning), a level's index as its name."""
        level = str(self.log_level).strip()
        if level.isdigit() and int(level) < len(LOG_LEVELS):
            level = LOG_LEVELS[int(level)]
        return {"log_level": "warning" if level in ("", "inherit") else level}

    def ikaros_check_values(self, texts: dict) -> list:
        """What Ikaros's check sum counts for this module (see ikaros_py/ikaros_checksum.py):
        each dimension of each output and input, then each parameter of its class file
        (``class_files.py``): a string by the sum of its bytes (``texts``: the .ikg's text of
        it), a matrix by its size, an option by its index, a bool or number as an integer."""
        from .class_files import IKC_PARAMETERS
        values = []
        for table in (type(self).outputs, type(self).inputs):
            for decl in table.values():
                arr = self.__dict__.get(decl.attr)
                values += [] if arr is None else [int(d) for d in np.shape(arr)]
        for name, kind, *more in IKC_PARAMETERS.get(type(self).__qualname__, ()):
            declared = name in type(self).parameters
            value = self.__dict__.get(name) if declared else None
            if kind == "string":
                text = texts.get(name, value if isinstance(value, str) else None)
                if text is None:
                    text = more[-1] if more else ""
                values.append(sum(str(text).encode("utf-8")))
            elif kind == "matrix":
                values.append(int(np.size(value)))
            elif more and isinstance(more[0], tuple) and isinstance(value, str):
                values.append(more[0].index(value) if value in more[0] else int(float(value)))
            else:
                values.append(int(value))          # C++'s (long) of the double: toward zero
        return values

    def ikaros_tick(self) -> int:
        """Ikaros's tick counter during this tick: it counts from 1 (ours from 0)."""
        return self.tick_index + 1

    def ikaros_time(self) -> float:
        """Ikaros's ``GetTime()`` during this tick (s): tick * tick_duration, tick counted from 1."""
        return (self.tick_index + 1) * self.dt

    def input_label_list(self, name: str) -> list:
        """The connections into input ``name`` as (label, source port, elements), when the kernel says."""
        getter = getattr(self, "input_labels", None)
        return list(getter(name)) if getter is not None else []



# Ikaros's ``async`` parameter: a Python keyword, so set by name (graphs and -i call it async).
setattr(IkarosModule, "async", Parameter(
    default=False, doc="Ikaros runs the module in a thread of its own; here it ticks in order with the others "
                       "(the same values, available in the same tick)"))

def format_float(value) -> str:
    """A number as C++ ``std::cout << float`` prints it (``%g``, six significant digits).

    Ikaros holds float32: the value is rounded to float32 first, so that a float64 result
    prints as Ikaros's float32 one does (0.1 + 0.2 prints ``0.3`` in both).
    """
    v = float(np.float32(value))
    if math.isnan(v):
        return "-nan" if math.copysign(1.0, v) < 0 else "nan"
    return f"{v:g}"


def format_matrix(a: np.ndarray, name: str) -> str:
    """The text Ikaros's ``matrix::print()`` writes for ``a`` named ``name`` (ends with a newline).

    Rank 1: ``NAME = {1, 2, 3}``. Higher ranks (Ikaros's ``print_matrix_recursive``): each
    level opens on a new line indented three spaces per level, rows separated by ``", "``,
    e.g. ``NAME = \\n{\\n   {1, 2}, \\n   {3, 4}\\n}``. A rank-0 value prints bare; an empty one ``{}``.
    """
    head = f"{name} = " if name else ""
    if a is None:
        return head + "{}\n"
    a = np.asarray(a)
    if a.ndim == 0:
        return head + format_float(a) + "\n"
    if a.ndim == 1:
        return head + "{" + ", ".join(format_float(v) for v in a) + "}\n"
    parts: list[str] = []

    def rec(sub, depth):
        parts.append("\n" + "   " * depth + "{")
        for i in range(sub.shape[0]):
            if i > 0:
                parts.append(", ")
            if sub.ndim == 1:
                parts.append(format_float(sub[i]))
            else:
                rec(sub[i], depth + 1)
        if sub.ndim == 1 and sub.shape[0] > 0:
            parts.append("}")
        else:
            parts.append("\n" + "   " * depth + "}")

    rec(a, 0)
    return head + "".join(parts) + "\n"


def format_shortest(value: float) -> str:
    """A double as C++17 ``std::to_chars`` writes it by default: the shortest text that reads back.

    Python's ``repr`` gives the same digits; only the integral ``1.0`` is written ``1``.
    """
    v = float(value)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    text = repr(v)
    if text.endswith(".0"):
        text = text[:-2]
    mantissa, e, exponent = text.partition("e")
    if e:
        exp = int(exponent)
        text = f"{mantissa}e{'-' if exp < 0 else '+'}{abs(exp):02d}"
    return text


def format_shortest32(value: float) -> str:
    """A float32 as ``std::to_chars(float)`` writes it: the shortest text that reads back as that float32."""
    v = np.float32(value)
    if not np.isfinite(v):
        return format_shortest(float(v))
    text = np.format_float_positional(v, unique=True, trim="-")
    sci = np.format_float_scientific(v, unique=True, trim="-", exp_digits=2)
    return sci if len(sci) < len(text) else text


def parse_choice(value, options: tuple, what: str) -> int:
    """Ikaros's ``options=`` parameters: an option name or its index -> the index (ValueError if neither)."""
    if isinstance(value, str):
        text = value.strip()
        if text in options:
            return options.index(text)
        try:
            value = float(text)
        except ValueError:
            raise ValueError(f"{what} must be one of {', '.join(options)} (or 0..{len(options) - 1})") from None
    return int(value)
