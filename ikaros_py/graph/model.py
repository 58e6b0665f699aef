"""The checked description of a graph: what the loader produces and the builder reads.

Names are full dotted instance paths (``scout1.filter``); ports are addressed as
``instance.port``.  Nothing here holds arrays: this is the description, not the
running system.
"""
from __future__ import annotations

from dataclasses import dataclass, field


OVERRIDE_WHERE = "--set"  # the "file" of a value given with --set or as an override
CODE_LABEL = "<graph>"    # the "file" of a graph given in code: a mapping or YAML text


@dataclass(frozen=True)
class Where:
    """A place in a graph file (or ``--set``/API for overrides)."""

    file: str | None
    line: int | None = None

    @property
    def user_given(self) -> bool:
        """Set by the user (``--set``, a graph given in code), not read from a data file."""
        return self.file in (OVERRIDE_WHERE, CODE_LABEL)

    def __str__(self) -> str:
        return f"{self.file}:{self.line}" if self.file and self.line else (self.file or "")


@dataclass
class InstanceSpec:
    name: str                     # full dotted name
    cls: type                     # the Module subclass
    params: dict                  # every declared parameter's converted value
    where: Where
    param_where: dict = field(default_factory=dict)   # parameter -> Where it was set
    group: str = ""               # enclosing group's full name ('' = top level)

    @property
    def class_name(self) -> str:
        return self.cls.__name__


@dataclass
class ConnectionSpec:
    source: str                   # instance full name
    output: str
    target: str
    input: str
    delay: int                    # the smallest delay (0: a same-tick edge, it orders the modules)
    where: Where
    source_sel: tuple = ()        # Ikaros selector on the output (graph/selectors.py Dims; () = whole)
    target_sel: tuple = ()        # ... on the input
    delays: tuple = ()            # a delay range's delays in order (() = just `delay`)
    label: str = ""               # Ikaros connection label
    ikaros: bool = False          # resolved by Ikaros's rules (from an .ikg, or a selector / delay range)

    @property
    def delay_values(self) -> tuple:
        """Every delay this connection delivers, in order (one, or a delay range's)."""
        return self.delays or (self.delay,)

    @property
    def max_delay(self) -> int:
        return max(self.delay_values)

    @property
    def ranged(self) -> bool:
        """Resolved through Ikaros's selector rules (graph/selectors.py), not as a whole array."""
        return bool(self.ikaros or self.source_sel or self.target_sel or len(self.delay_values) > 1)

    @property
    def source_port(self) -> str:
        return f"{self.source}.{self.output}"

    @property
    def target_port(self) -> str:
        return f"{self.target}.{self.input}"


@dataclass
class GroupSpec:
    name: str
    file: str
    params: dict
    where: Where


@dataclass
class Graph:
    """A loaded, checked graph description (see :func:`ikaros_py.load_graph`)."""

    path: str
    instances: dict[str, InstanceSpec]
    connections: list[ConnectionSpec]
    groups: dict[str, GroupSpec]
    record: list[tuple[str, Where]]
    params: dict                  # top-level graph parameters
    ticks: int | None
    tick_duration: float
    sources: dict[str, str]       # every file read -> sha256 of its text
    views: list = field(default_factory=list)   # the checked `views:` widgets (graph/views.py)
    ikaros: bool = False          # read from an Ikaros .ikg file (graph/ikg.py)
    ikaros_start: bool = False    # the .ikg root's start="true": run on start when served
    ikaros_stop: int = -1         # the .ikg root's stop= (ticks when batch; 0: set up only; -1: no limit)

    def describe_params(self) -> dict:
        """All resolved parameters, JSON-ready (for meta.json)."""
        from ..recording import jsonable
        return {name: {k: jsonable(v) for k, v in inst.params.items()}
                for name, inst in self.instances.items()}
