"""An example plugin: a module class defined outside ikaros-py, named by a graph."""
from ikaros_py import Input, Module, Output, Parameter


class Accumulate(Module):
    """y(t) = y(t-1) + gain * x(t)."""

    x = Input(doc="the increment")
    y = Output(shape="x", doc="running sum, same shape as x")
    gain = Parameter(default=1.0, doc="multiplier applied to x")

    def tick(self):
        self.y += self.gain * self.x
