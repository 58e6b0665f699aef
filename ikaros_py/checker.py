"""``ikaros-py check``: tell a plugin author exactly what is wrong with their module classes.

For every Module subclass a file or module defines: the static checks of
:func:`~ikaros_py.plugins.check_module_class` (tick implemented, shapes declared, names
distinct), then a smoke run: the class is built with its default parameters, its required
inputs fed with zeros of their declared shapes (open dimensions small), and ticked a few times through the ordinary
builder and scheduler, so rebinding an output, a crash in ``init`` or ``tick`` and
allocation mistakes show up before the class is used in a graph.  Then its state
declaration (:func:`check_state`): undeclared memory, and save -> load -> tick against an
uninterrupted tick.  Then, for a class declaring ``batch_tick``, the batched path against
the plain tick on generated inputs, bit for bit (ikaros_py/batch_check.py).

Every module the checker builds is built, ticked and closed in a scratch folder of its own
(removed afterwards): a file it writes under a default, relative name (OutputFile's
``output.csv``) neither lands in the user's directory nor meets another instance's.
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import GraphError, RunError, describe_exception
from .plugins import check_module_class, classes_defined_in, import_plugin
from .workdir import working_directory


@dataclass
class ClassReport:
    name: str
    problems: list = field(default_factory=list)     # things to fix
    notes: list = field(default_factory=list)        # what the checker could not try, and why
    ticked: int = 0
    state_checked: bool = False                      # save -> load -> tick compared with an uninterrupted run
    batch_checked: int = 0                           # instances on which batch_tick was compared with tick


SMALL = 8          # the size the checker gives a dimension an input leaves open (None)
UNDECLARED = (2,)  # and the shape it feeds an input that declares none


def _feed(cls, optional: bool = False) -> dict:
    """Zeros for every required input (``optional``: every input): its declared shape, open
    dimensions made SMALL, parameter-sized ones from the parameter's default."""
    inputs = {}
    for name, decl in cls.inputs.items():
        if decl.optional and not optional:
            continue
        shape = decl.shape
        if isinstance(shape, int):
            shape = (shape,)
        if not isinstance(shape, (tuple, list)):
            shape = UNDECLARED
        if decl.multiple:
            shape = tuple(shape)[1:]     # the declared shape is the stack; the harness feeds one source
        dims = []
        for d in shape:
            if isinstance(d, str) and d in cls.parameters and isinstance(cls.parameters[d].default, int):
                d = cls.parameters[d].default
            dims.append(d if isinstance(d, int) else SMALL)
        inputs[name] = np.zeros(tuple(dims), dtype=np.dtype(decl.dtype or "float64"))
    return inputs


class _Scratch:
    """A ModuleHarness built, stepped and closed in a new folder inside ``root`` (its working
    directory while it does so)."""

    def __init__(self, cls, inputs: dict, root: str):
        from .testing import ModuleHarness
        self.folder = tempfile.mkdtemp(dir=root)
        with working_directory(self.folder):
            self.harness = ModuleHarness(cls, inputs=inputs)
        self.module, self.runtime = self.harness.module, self.harness.runtime

    def step(self, **values) -> None:
        with working_directory(self.folder):
            self.harness.step(**values)

    def close(self) -> None:
        with working_directory(self.folder):
            self.harness.close()

    def __getitem__(self, output: str) -> np.ndarray:
        return self.harness[output]


def check_class(cls, ticks: int = 3) -> ClassReport:
    """The static checks, the smoke run, the state declaration and, for a class declaring
    ``batch_tick``, its batched path against its tick (ikaros_py/batch_check.py)."""
    report = ClassReport(cls.__name__, problems=check_module_class(cls))
    if report.problems:
        return report
    with tempfile.TemporaryDirectory(prefix="ikaros-py-check-") as root:
        _smoke_run(cls, ticks, report, root)
        if getattr(cls, "batch_tick", None) is not None and not report.problems:
            from .batch_check import check_batch
            with working_directory(root):
                check_batch(cls, report)
    return report


def _smoke_run(cls, ticks: int, report: ClassReport, root: str) -> ClassReport:
    required = [n for n, p in cls.parameters.items() if p.required]
    if required:
        report.notes.append(f"not run: parameters {', '.join(required)} have no default")
        return report
    inputs = _feed(cls)
    if inputs:
        report.notes.append("fed zeros: " + ", ".join(f"{n} {tuple(a.shape)} {a.dtype}" for n, a in inputs.items()))
    try:
        harness = _Scratch(cls, inputs, root)
    except GraphError as exc:
        report.notes.append(f"not run: with its default parameters it does not build: {exc.message}")
        return report
    except (Exception, SystemExit) as exc:
        report.problems.append(f"building it raised {describe_exception(exc)}")
        return report
    try:
        for _ in range(ticks):
            harness.step()
            report.ticked += 1
    except RunError as exc:
        report.problems.append(str(exc))
    except GraphError as exc:
        report.notes.append(f"stopped at tick {report.ticked} with its default parameters: {exc.message}")
    finally:
        try:
            harness.close()
        except RunError as exc:                 # names the module and says "raised in close()"
            report.problems.append(str(exc))
    if report.ticked == ticks and not report.problems:
        every = _feed(cls, optional=True)      # optional inputs too, so that more of the class runs
        try:
            _Scratch(cls, every, root).close()
        except (GraphError, RunError):
            every = inputs                     # they do not go together (either-or inputs): the required ones
        check_state(cls, every, max(ticks, 2), report, root)
    return report


def _varied(inputs: dict, tick: int) -> dict:
    """Inputs that change from tick to tick (seeded: the same for both runs), so that state
    has something to remember: floats in [0, 1), integers 0..3, booleans."""
    rng = np.random.default_rng(tick)
    out = {}
    for name, a in inputs.items():
        if a.dtype.kind == "f":
            out[name] = rng.random(a.shape).astype(a.dtype)
        elif a.dtype.kind in "iu":
            out[name] = rng.integers(0, 4, a.shape).astype(a.dtype)
        elif a.dtype.kind == "b":
            out[name] = rng.random(a.shape) < 0.5
        else:
            out[name] = a
    return out


def check_state(cls, inputs: dict, ticks: int, report: ClassReport, root: str) -> None:
    """The class's state declaration (ikaros_py/module.py: State, Transient): run it on
    varied inputs; an attribute a tick changed that is declared neither is a problem (a save
    would lose it); then save after ``ticks`` ticks, load into a fresh instance and tick both
    ``ticks`` more: any output or attribute (Transient ones aside) that differs is a problem.
    Each instance runs in a scratch folder of its own inside ``root``."""
    from . import state

    def harness():
        return _Scratch(cls, inputs, root)

    feeds = [_varied(inputs, t) for t in range(2 * ticks)]
    a = harness()
    try:
        before = state.snapshot(a.module)
        try:
            for t in range(ticks):
                a.step(**feeds[t])
        except (RunError, GraphError):           # varied inputs are not what it takes: zeros then
            a.close()
            a, feeds = harness(), [inputs] * (2 * ticks)
            before = state.snapshot(a.module)
            for t in range(ticks):
                a.step(**feeds[t])
            report.notes.append("state checked with zero inputs (varied ones stop it)")
        for path in state.undeclared(a.module, before):
            report.problems.append(f"attribute '{path}' changed during the run but is declared neither State "
                                   "(saved) nor Transient (scratch): a saved state would lose it")
        with tempfile.TemporaryDirectory() as tmp:
            try:
                a.runtime.save_state(f"{tmp}/s.npz")
            except RunError as exc:
                report.problems.append(str(exc))
                return
            b = harness()
            try:
                b.runtime.load_state(f"{tmp}/s.npz")
                for t in range(ticks, 2 * ticks):
                    a.step(**feeds[t])
                    b.step(**feeds[t])
                    for out in cls.outputs:
                        if a[out].tobytes() != b[out].tobytes():
                            report.problems.append(f"after save -> load, output '{out}' differs from an "
                                                   f"uninterrupted run at tick {t}: undeclared state?")
                            return
                for path in state.differences(a.module, b.module):
                    report.problems.append(f"after save -> load -> {ticks} ticks, attribute '{path}' differs "
                                           "from an uninterrupted run: declare it State, or Transient if it is "
                                           "scratch")
                report.state_checked = True
            finally:
                b.close()
    except (RunError, GraphError) as exc:
        report.notes.append(f"state not checked: {exc}")
    finally:
        a.close()


def check_plugin(spec, ticks: int = 3) -> list[ClassReport]:
    module, origin = import_plugin(spec, Path.cwd(), file=str(spec))
    classes = classes_defined_in(module)
    if not classes:
        raise GraphError(f"plugin {origin} defines no Module subclass", str(spec))
    return [check_class(cls, ticks) for cls in classes]
