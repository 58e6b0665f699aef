"""The Module base class and its port declarations.

A module class declares inputs, outputs and parameters as class attributes and
implements ``tick`` (and optionally ``init`` and ``close``)::

    class Accumulate(Module):
        x = Input()
        y = Output(shape="x")
        gain = Parameter(default=1.0, doc="multiplier applied to x")

        def tick(self):
            self.y += self.gain * self.x

When a graph is built the kernel stores, in each instance's ``__dict__``: every
parameter's converted value, every output's preallocated numpy array and every
input's read-only view (``None`` for an unconnected optional input).  Plain
attribute access is therefore as fast as Python allows, and modules write outputs
in place (``self.y[:] = ...``, ``self.y += ...``, ``np.add(a, b, out=self.y)``).

A module's memory -- anything a tick changes that a later tick reads -- is part of the
run's state (``Runtime.save_state``/``load_state``, ikaros_py/state.py).  The kernel saves
every output, delay buffer and ``self.rng`` itself; everything else a tick changes is
declared next to the ports, as one of two kinds::

    class Delay(Module):
        x = Input()
        y = Output(shape="x")
        _ring = State(doc="the last `ticks` values of x")      # saved and restored
        _pos = State(doc="the ring's slot read and written next")
        _work = Transient(doc="scratch: written before it is read, every tick")

``State`` attributes are saved as data (numpy arrays, Python numbers, strings, None,
lists/tuples/dicts of those, numpy Generators, and objects whose own class declares
``State``/``Transient`` attributes, e.g. a helper table) and restored *in place*: an
array is copied into the array ``init`` made (same shape and dtype, so flat views over
it stay valid), a list or dict has its contents replaced, a Generator its bit state, a
helper object its declared attributes; a plain number or string is set.  For an object
that is none of these (an OpenCV filter), ``State(save=..., load=...)`` names two
methods: ``save(self) -> data`` and ``load(self, data)``.  After loading, the kernel calls
``state_restored()`` (seek a file, re-derive a cache).  ``Transient`` attributes change
during a run but are not state: work arrays every tick overwrites before reading, an
open file.  ``ikaros-py check`` runs a class, flags any attribute a tick changed that
is neither, and checks that save -> load -> tick gives what an uninterrupted tick gives.
"""
from __future__ import annotations

import functools

import numpy as np

from .errors import GraphError
from .parameters import Parameter

__all__ = ["Module", "Input", "Output", "Parameter", "Unresolved", "State", "Transient"]


class Unresolved(Exception):
    """Raised inside a shape rule when what it needs is not known yet."""


class _Port:
    """A port has a *name* (what graph files connect to) and an *attr* (the Python
    attribute).  They are the same unless ``name=`` is given: inputs and outputs are
    separate namespaces in a connection (``from: A.OUT``, ``to: B.IN``), so a module may
    have an input and an output both called ``certainty`` by giving one of them
    another attribute, e.g. ``certainty_in = Input(name="certainty")``."""

    kind = "port"

    def __init__(self, shape=None, dtype=None, doc: str = "", name: str | None = None):
        self.shape = shape
        self.dtype = dtype
        self.doc = doc
        self.name = name
        self.attr = None

    def __set_name__(self, owner, attr):
        self.attr = attr
        if self.name is None:
            self.name = attr

    def describe_shape(self) -> str:
        s = self.shape
        if s is None:
            return "from connection" if self.kind == "input" else "?"
        if callable(s):
            return (s.__doc__ or "computed").strip().splitlines()[0]
        if isinstance(s, str):
            return f"same as {s}"
        if isinstance(s, int):
            s = (s,)
        return "(" + ", ".join("*" if d is None else str(d) for d in s) + ("," if len(s) == 1 else "") + ")"


class Input(_Port):
    """An input port.

    ``shape``/``dtype`` (optional) declare what the input accepts: a tuple whose
    entries are ints, parameter names or ``None`` (any size).  Without them the
    input takes the shape and dtype of the output connected to it.  An
    ``optional`` input may stay unconnected; it then reads as ``None``.  A
    ``multiple`` input takes any number of connections (as an Ikaros input does): it
    reads as their values stacked along a new first axis, in the order the graph lists
    the connections, so k sources of shape s give shape (k, *s); all must agree in
    shape and dtype.  Stacking costs one copy per connection per tick.
    """

    kind = "input"

    def __init__(self, shape=None, dtype=None, optional: bool = False, doc: str = "", name: str | None = None,
                 multiple: bool = False):
        super().__init__(shape, dtype, doc, name)
        self.optional = optional
        self.multiple = multiple

    def __get__(self, obj, objtype=None):
        return self if obj is None else None


class Output(_Port):
    """An output port: a numpy array preallocated by the kernel.

    ``shape`` is one of: an int or a tuple of ints and parameter names
    (``("n", 2)``); the name of an input (same shape as that input); ``()`` for
    a scalar; or a callable ``rule(module) -> tuple`` that may use
    ``module.input_shape(name)`` and parameters.  ``dtype`` defaults to float64;
    the name of an input means "same dtype as that input".
    """

    kind = "output"

    def __init__(self, shape=None, dtype="float64", doc: str = "", name: str | None = None):
        super().__init__(shape, dtype, doc, name)

    def __get__(self, obj, objtype=None):
        if obj is None:
            return self
        raise AttributeError(f"output '{self.name}' is allocated when the graph is built")


class _Declared:
    """A class-level declaration of an instance attribute the module sets itself (in
    ``init`` or ``tick``): the instance's value shadows it (a non-data descriptor, as
    ports are), so reading it before it is set is an error naming it."""

    kind = "declared"

    def __init__(self, doc: str = ""):
        self.doc = doc
        self.attr = None

    def __set_name__(self, owner, attr):
        self.attr = attr

    def __get__(self, obj, objtype=None):
        if obj is None:
            return self
        raise AttributeError(f"{type(obj).__name__}.{self.attr} ({self.kind}) is read before it is set "
                             "(set it in init)")


class State(_Declared):
    """Declares an attribute as part of the run's state: saved by ``Runtime.save_state``
    and restored in place by ``load_state`` (see the module docstring for what it may
    hold).  ``save``/``load``: names of methods (or functions) ``save(self) -> data`` and
    ``load(self, data)`` for a value the kernel cannot save itself."""

    kind = "state"

    def __init__(self, doc: str = "", save=None, load=None):
        super().__init__(doc)
        if (save is None) != (load is None):
            raise TypeError("State(save=..., load=...): give both or neither")
        self.save, self.load = save, load


class Transient(_Declared):
    """Declares an attribute that changes during a run but is not state: a work array a
    tick writes before it reads it, an open file or device the module reopens."""

    kind = "transient"


def declared_state(cls) -> dict[str, State]:
    """attr -> State of ``cls`` (any class: modules and the helper objects they hold)."""
    return {k: v for klass in reversed(cls.__mro__) for k, v in vars(klass).items() if isinstance(v, State)}


def declared_transient(cls) -> dict[str, Transient]:
    return {k: v for klass in reversed(cls.__mro__) for k, v in vars(klass).items() if isinstance(v, Transient)}


class _Clock:
    """Run-wide state shared by every module of one runtime."""

    __slots__ = ("tick", "dt", "stop_reason", "record_dir")

    def __init__(self, dt: float):
        self.tick = 0
        self.dt = dt
        self.stop_reason = None
        self.record_dir = None     # set by Runtime.run(record=...)


BINDING_ATTRIBUTE = "_binding"   # the attribute name the kernel reserves on a module instance ...
FLAT_ATTRIBUTE = "flat"          # ... and the one Module.flat caches the ports' flat views in


class Binding:
    """The kernel's per-instance state of a built module, kept in one reserved attribute
    (``BINDING_ATTRIBUTE``) so that nothing else the kernel needs lands on a user's
    object: the shared clock, the resolved input shapes and dtypes, the connected
    inputs, and where the instance and each of its parameters were set (for errors)."""

    __slots__ = ("clock", "input_shapes", "input_dtypes", "connected", "where", "param_where", "labels",
                 "label_shapes")

    def __init__(self, clock: _Clock, where, param_where: dict):
        self.clock = clock
        self.input_shapes: dict[str, tuple] = {}
        self.input_dtypes: dict[str, np.dtype] = {}
        self.connected: set[str] = set()
        self.where = where
        self.param_where = param_where
        self.labels: dict[str, list] = {}      # input -> [(label, source port, elements)] (build.py)
        self.label_shapes: dict[str, list] = {}    # input -> [shape of each connection's part] (build.py)


class Module:
    """Base class of every module.

    Provided to subclasses once built: ``self.name`` (full instance name),
    ``self.rng`` (a numpy Generator seeded from the run seed and the name),
    ``self.tick_index`` (ticks completed before this one), ``self.dt`` (seconds per
    tick), ``self.flat`` (flat views of the ports: ikaros_py/flat.py) and
    ``self.request_stop(reason)`` to end the run cleanly after this tick.
    """

    inputs: dict[str, Input] = {}
    outputs: dict[str, Output] = {}
    parameters: dict[str, Parameter] = {}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        inputs, outputs, params = {}, {}, {}
        for klass in reversed(cls.__mro__):
            for key, value in vars(klass).items():
                if isinstance(value, Input):
                    inputs[value.name] = value          # keyed by port name (graph files)
                elif isinstance(value, Output):
                    outputs[value.name] = value
                elif isinstance(value, Parameter):
                    params[key] = value
        cls.inputs, cls.outputs, cls.parameters = inputs, outputs, params
        for key, p in params.items():
            for other in p.default_when:
                if other not in params or other == key:
                    raise TypeError(f"{cls.__name__}.{key}: default_when names '{other}', which is not "
                                    f"another parameter of the class")

    # Filled in by the builder; defaults make an unbuilt instance inspectable.
    name: str = "?"
    rng: np.random.Generator
    _binding: Binding              # BINDING_ATTRIBUTE: set by the builder, reserved

    @property
    def tick_index(self) -> int:
        return self._binding.clock.tick

    @property
    def dt(self) -> float:
        return self._binding.clock.dt

    @functools.cached_property
    def flat(self):
        """Flat memoryviews of this module's ports by attribute name, for a plain-Python tick:
        ``self.flat.poses[3 * row + 1]`` reads element ``[row, 1]`` of input ``poses`` as a
        Python float (ikaros_py/flat.py); None for an unconnected optional input.  Made on
        first use (in ``init`` or ``tick``) and valid for the whole run; cached in the
        instance (``FLAT_ATTRIBUTE``), so a read after the first is a plain attribute read."""
        from .flat import FlatPorts
        return FlatPorts(self)

    def input_labels(self, name: str) -> list:
        """The connections into input ``name``, in file order, as ``(label, source port,
        elements)`` (``label`` is a connection's Ikaros ``label``, "" if none; ``elements``
        how many values it delivers): what Ikaros's Print and OutputFile name their data by."""
        return list(self._binding.labels.get(name, ()))

    def input_part_shapes(self, name: str) -> list:
        """The shape of what each connection into input ``name`` delivers, in file order, as
        Ikaros's OutputFile keeps it in JSON: the number of delays first when a delay range
        gives several, then the sizes of the source selection (the whole output: its shape)."""
        return list(self._binding.label_shapes.get(name, ()))

    def request_stop(self, reason: str = "") -> None:
        """End the run cleanly once the current tick is complete."""
        self._binding.clock.stop_reason = reason or f"{self.name} requested stop"

    def input_shape(self, name: str) -> tuple:
        """The resolved shape of input ``name`` (for shape rules); raises Unresolved."""
        shape = self._binding.input_shapes.get(name)
        if shape is None:
            raise Unresolved(f"input '{name}'")
        return shape

    def is_connected(self, name: str) -> bool:
        """Whether input ``name`` has a connection (usable in shape rules and init)."""
        return name in self._binding.connected

    def input_dtype(self, name: str) -> np.dtype:
        dtype = self._binding.input_dtypes.get(name)
        if dtype is None:
            raise Unresolved(f"input '{name}'")
        return dtype

    def parameter_error(self, param: str, message: str) -> GraphError:
        """An error about parameter ``param`` that points at where it was set.

        Raise it from ``init`` (``raise self.parameter_error("path", "file not found")``):
        the CLI reports it as bad input (exit 2) with the graph file and line.
        """
        where = self._binding.param_where.get(param) or self._binding.where
        return GraphError(f"module '{self.name}' ({type(self).__name__}): parameter '{param}' {message}",
                          where.file, where.line)

    def output_path(self, param: str):
        """Where this module may write the file named by parameter ``param``.

        A graph is data and must not write where the user did not ask: a path the user
        gave (``--set``, the Python API) is used as given; a path written in a graph file
        must be relative and lands inside the record directory of the run.  A parameter
        left at its default counts as written where the module is declared: a default
        file name of a module in a graph file lands inside the record directory too, not
        in the working directory.  Call it when the file is opened (the first tick, since
        the record directory is known only once the run starts).  Raises GraphError
        otherwise.
        """
        from pathlib import Path
        value = str(self.__dict__[param])
        given = self._binding.param_where.get(param)
        where = given or self._binding.where
        if where is None or where.user_given:
            return Path(value)
        named = f"'{value}'" + ("" if given else f" (the default of '{param}')")
        rel = Path(value)
        if rel.is_absolute() or ".." in rel.parts:
            raise self.parameter_error(param, f"{named}: a graph file may only name files inside the record "
                                       "directory (a relative path without '..'); give an absolute path with --set")
        if self._binding.clock.record_dir is None:
            raise self.parameter_error(param, f"{named}: a file named in a graph is written inside the record "
                                       "directory; run with --record DIR (Ikaros's command line: -u DIR), or give "
                                       "the path with --set")
        root = Path(self._binding.clock.record_dir).resolve()
        target = (root / rel).resolve()          # follows links already there, e.g. one planted in a reused directory
        if target != root and root not in target.parents:
            raise self.parameter_error(param, f"{named}: inside the record directory it leads to {target} through "
                                       "a symbolic link; a graph file may only name files inside the record directory")
        return Path(self._binding.clock.record_dir) / rel

    @classmethod
    def specialize(cls, params: dict, locate) -> type:
        """The class to build for these parameters (called by the loader once per instance).

        A module whose ports depend on its parameters (RecordingSource: one output per
        recorded signal, as an Ikaros file-input module has a column per output) returns a
        subclass declaring them.  ``params`` are the converted parameter values;
        ``locate(param, message)`` gives the GraphError to raise for a bad one (placed
        where the parameter was set).  Default: the class itself.
        """
        return cls

    def available_ticks(self) -> int | None:
        """How many ticks of data this module has to give (None: no end).

        A source that plays finite data (a recording) says so after ``init``; the runtime
        warns before the first tick when a run asks for more.
        """
        return None

    def init(self) -> None:
        """Called once after shapes are resolved and outputs allocated."""

    def state_restored(self) -> None:
        """Called after ``Runtime.load_state`` put back this instance's outputs, ``rng`` and
        declared ``State``: re-derive what depends on them (seek a file, refill a cache)."""

    def parameters_changed(self, names: set) -> None:
        """Called between two ticks after parameters declared ``live=True`` got new values.

        ``names`` are the parameters that changed (already in ``self``).  Update what
        ``init`` derived from them; raise ``self.parameter_error(name, ...)`` to refuse a
        value (the old values are then restored and this is called again with them).
        """

    def tick(self) -> None:
        """Called once per tick; read inputs, write outputs in place."""
        raise NotImplementedError

    def close(self) -> None:
        """Called once when the run ends, however it ends (release files, devices)."""

    # -- the batched fast path (optional; ikaros_py/batched.py) -------------------------------
    # As gymnasium keeps a vectorised env beside the plain one, a class may keep a fast path
    # for many instances beside its plain tick, declared here in the class body (never
    # attached afterwards).  The plain tick stays the reference: `ikaros-py check` runs both
    # on generated inputs and reports the first output or State that differs.
    batch_tick = None
    """None, or a classmethod ``batch_tick(cls, instances) -> Callable[[], None] | None``:
    given two or more initialised instances of the class (in tick order) that may tick at
    the same moment, a function doing what their ``tick`` calls in that order would do
    (the same outputs and State, bit for bit), or None to let them tick one by one.
    Usually it groups the instances (``ikaros_py.batched.batch_groups``) and builds an object
    of a separate batch class per group (``VisualFilter`` -> ``VisualFilterBatch``)."""

    batch_min_instances: int = 2
    """From how many instances on one level ``batch_tick`` is faster than their ticks (a
    measured number): the default executor batches a graph only where this many meet."""

    batch_break_even: int | None = None
    """For a batch with a one-off cost a process (compiled code to import and load): from how
    many instances it is faster per tick once that is paid (``batch_ready``); then this, not
    ``batch_min_instances`` (which also repays the load in one run of
    ``ikaros_py.batched.BATCH_RUN_TICKS`` ticks; a longer run needs proportionally fewer, down to
    this), is the threshold (``ikaros_py.batched.min_instances``).  None: no such cost."""

    @classmethod
    def batch_ready(cls) -> bool:
        """Whether the batched path's one-off cost is paid in this process (its compiled code
        loaded; a sweep loads it before forking its runs: ``ikaros_py.batched.prepare_batches``).
        Default True (nothing to load)."""
        return True

    @classmethod
    def check_params(cls, rng: np.random.Generator, index: int) -> dict:
        """Parameters of instance ``index`` in ``ikaros-py check``'s comparison of
        ``batch_tick`` with ``tick`` (default: the defaults).  Vary here what a batch must
        handle per instance; ``rng`` is seeded, so every check builds the same instances."""
        return {}

    @classmethod
    def check_inputs(cls, rng: np.random.Generator, index: int | None) -> dict | None:
        """Valid values for one tick of ``ikaros-py check``'s runs, or None (the default):
        random floats in [0, 1) of the declared shapes, every input from one source shared
        by all instances.  ``index=None`` asks for the inputs all instances read from one
        source ({input: array}); ``index=i`` for instance i's own inputs, fed from a source
        of its own (an input in neither is left unconnected).  Called every tick; the keys
        and shapes must be the same each time."""
        return None

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name}>"
