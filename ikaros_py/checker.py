"""``ikaros-py check``: tell a plugin author exactly what is wrong with their module classes.

For every Module subclass a file or module defines: the static checks of
:func:`~ikaros_py.plugins.check_module_class` (tick implemented, shapes declared, names
distinct), then a smoke run: the class is built with its default parameters, its required
inputs fed with zeros of their declared shapes (open dimensions small), and ticked a few times through the ordinary
builder and scheduler, so rebinding an output, a crash in ``init`` or ``tick`` and
allocation mistakes show up before the class is used in a graph.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import GraphError, RunError, describe_exception
from .plugins import check_module_class, classes_defined_in, import_plugin


@dataclass
class ClassReport:
    name: str
    problems: list = field(default_factory=list)     # things to fix
    notes: list = field(default_factory=list)        # what the checker could not try, and why
    ticked: int = 0


SMALL = 8          # the size the checker gives a dimension an input leaves open (None)
UNDECLARED = (2,)  # and the shape it feeds an input that declares none


def _feed(cls) -> dict:
    """Zeros for every required input: its declared shape, open dimensions made SMALL,
    parameter-sized ones from the parameter's default."""
    inputs = {}
    for name, decl in cls.inputs.items():
        if decl.optional:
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


def check_class(cls, ticks: int = 3) -> ClassReport:
    from .testing import ModuleHarness
    report = ClassReport(cls.__name__, problems=check_module_class(cls))
    if report.problems:
        return report
    required = [n for n, p in cls.parameters.items() if p.required]
    if required:
        report.notes.append(f"not run: parameters {', '.join(required)} have no default")
        return report
    inputs = _feed(cls)
    if inputs:
        report.notes.append("fed zeros: " + ", ".join(f"{n} {tuple(a.shape)} {a.dtype}" for n, a in inputs.items()))
    try:
        harness = ModuleHarness(cls, inputs=inputs)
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
    return report


def check_plugin(spec, ticks: int = 3) -> list[ClassReport]:
    module, origin = import_plugin(spec, Path.cwd(), file=str(spec))
    classes = classes_defined_in(module)
    if not classes:
        raise GraphError(f"plugin {origin} defines no Module subclass", str(spec))
    return [check_class(cls, ticks) for cls in classes]
