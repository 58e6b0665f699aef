import numpy as np

from ikaros_py import Input, Output, Parameter

from .base import IkarosModule


class Scale(IkarosModule):
    """OUTPUT = factor * INPUT, times SCALE[0] when SCALE is connected (Ikaros ``UtilityModules/Scale``)."""

    factor = Parameter(default=1.0, live=True, doc="the scale factor (may change while running, as in Ikaros: read every tick)")
    INPUT = Input(doc="the input")
    SCALE = Input(optional=True, doc="a scaling value (its first element), used in addition to factor if connected")
    OUTPUT = Output(shape="INPUT", doc="the scaled input, shape of INPUT")

    def init(self):
        self._one = self.INPUT.size == 1      # one element: plain floats are ~10x faster than a numpy call

    def tick(self):
        if self._one:
            f = self.flat
            v = f.INPUT[0] * self.factor
            if f.SCALE is not None:
                v *= f.SCALE[0]
            f.OUTPUT[0] = v
            return
        np.multiply(self.INPUT, self.factor, out=self.OUTPUT)
        if self.SCALE is not None:
            self.OUTPUT *= self.SCALE.flat[0]
