"""Small probe modules for the .ikg / selector tests (not Ikaros's modules: those are
modules/ikaros/).  ``Src`` outputs its ``data`` (a matrix string in an .ikg) plus the tick
times ``step``; ``Probe`` keeps a copy of its input every tick in ``Probe.seen``."""
import numpy as np

from ikaros_py import Input, Module, Output, Parameter


class Src(Module):
    """Outputs ``data + step * tick`` (tick counted from 0)."""

    data = Parameter(default=0.0, type="array", doc="the value at tick 0")
    step = Parameter(default=0.0, doc="added every tick")
    OUTPUT = Output(shape=lambda m: m.data.shape, doc="the value")

    def tick(self):
        self.OUTPUT[...] = self.data + self.step * self.tick_index


class Probe(Module):
    """Records its input every tick (``Probe.seen[name]``: a list of copies)."""

    seen: dict = {}
    INPUT = Input(optional=True, doc="anything")

    def init(self):
        Probe.seen[self.name] = []

    def tick(self):
        Probe.seen[self.name].append(None if self.INPUT is None else np.array(self.INPUT))


class FlatProbe(Probe):
    """A Probe whose input concatenates its connections (Ikaros flatten="yes")."""

    INPUT = Input(optional=True, doc="anything, flattened")
    INPUT.flatten = True


class StackProbe(Probe):
    """A Probe whose input stacks its connections (Ikaros stack="yes")."""

    INPUT = Input(optional=True, doc="anything, stacked")
    INPUT.stack = True
