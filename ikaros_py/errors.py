"""The kernel's error types.

Every problem with user input (a graph file, a parameter, a plugin, a path) is a
:class:`GraphError` that carries where it was found, so the CLI can print one line
``file:line: message`` and exit 2 without a traceback.  A module that raises while
the graph runs becomes a :class:`RunError` (exit 1) naming the instance, class and tick.
"""
from __future__ import annotations

import difflib

MESSAGE_LIMIT = 1000      # characters of one error line; longer ones are cut in the middle


class IkarosError(Exception):
    """Base class of every error the kernel raises on purpose."""


class GraphError(IkarosError):
    """Bad input, found while loading or building a graph.

    ``file`` and ``line`` (1-based) say where; either may be None when the problem
    has no place in a file (a command-line option, say).
    """

    def __init__(self, message: str, file: str | None = None, line: int | None = None):
        super().__init__(message)
        self.message = message
        self.file = None if file is None else str(file)
        self.line = line

    @property
    def location(self) -> str:
        if self.file and self.line:
            return f"{self.file}:{self.line}"
        return self.file or ""

    def __str__(self) -> str:
        loc = self.location
        message = cap(self.message)
        return f"{loc}: {message}" if loc else message


class RunError(IkarosError):
    """A module raised during the run; the original exception is ``__cause__``."""

    def __init__(self, message: str, instance: str | None = None, tick: int | None = None):
        super().__init__(cap(message))
        self.instance = instance
        self.tick = tick


class Stopped(IkarosError):
    """The run was interrupted by a signal (SIGINT or SIGTERM)."""

    def __init__(self, signal_name: str, exit_code: int):
        super().__init__(f"stopped by {signal_name}")
        self.signal_name = signal_name
        self.exit_code = exit_code


def did_you_mean(word: str, candidates) -> str:
    """Return ``"; did you mean 'x'?"`` for the closest candidate, or ``""``."""
    close = difflib.get_close_matches(str(word), [str(c) for c in candidates], n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


def shown(value, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters, for echoing a bad value in an error
    line: the value may be megabytes (a pasted array, an alias-expanded list)."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


def cap(message: str, limit: int = MESSAGE_LIMIT) -> str:
    """An error line cut in the middle to ``limit`` characters (its start says what and
    where, its end often the hint)."""
    message = str(message)
    if len(message) <= limit:
        return message
    keep = limit // 2
    return f"{message[:keep]} ...({len(message) - 2 * keep} characters cut)... {message[-keep:]}"


def is_foreign_failure(exc: BaseException) -> bool:
    """Whether ``exc``, raised inside a module's tick, is that module's failure to report (a
    RunError naming it): anything but KeyboardInterrupt (Ctrl-C keeps its meaning) and the
    kernel's own errors, so ``sys.exit()`` and BaseException subclasses that are not
    Exceptions too."""
    return not isinstance(exc, (KeyboardInterrupt, IkarosError))


def describe_exception(exc: BaseException) -> str:
    """``Type: message`` of an exception from someone else's code, even when its
    ``__str__`` raises, and never longer than one readable line."""
    if isinstance(exc, SystemExit):
        return f"sys.exit({shown(exc.code)}) was called"
    try:
        text = str(exc)
    except Exception as inner:       # a plugin's exception class with a broken __str__
        text = f"<str() of this exception raised {type(inner).__name__}>"
    name = type(exc).__name__
    return cap(f"{name}: {text}" if text else name, MESSAGE_LIMIT // 2)
