import numpy as np

from ikaros_py import Input, Module, Output, Parameter


class Scale(Module):
    """y = factor * x + offset."""

    x = Input(doc="the signal")
    factor = Parameter(default=1.0, doc="multiplier")
    offset = Parameter(default=0.0, doc="added after scaling")
    y = Output(shape="x", doc="factor * x + offset, same shape as x")

    def tick(self):
        np.multiply(self.x, self.factor, out=self.y)
        if self.offset:
            self.y += self.offset
