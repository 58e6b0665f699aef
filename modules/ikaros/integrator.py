import numpy as np

from ikaros_py import Input, Output, Parameter, Transient

from .base import IkarosModule


class Integrator(IkarosModule):
    """OUTPUT(t) = alpha * OUTPUT(t-1) + beta * INPUT(t), clipped to [min, max] (Ikaros ``UtilityModules/Integrator``).

    OUTPUT starts at 0. As Ikaros's, values below ``min`` become ``min`` and then values
    above ``max`` become ``max`` (so ``max`` wins when min > max); NaN passes through.
    """

    alpha = Parameter(default=0.9, doc="scale factor for the previous output")
    beta = Parameter(default=0.1, doc="scale factor for the current input")
    min = Parameter(default=-np.inf, doc="minimum output value (default unbounded)")
    max = Parameter(default=np.inf, doc="maximum output value (default unbounded)")
    INPUT = Input(doc="input to integrate")
    OUTPUT = Output(shape="INPUT", doc="integrated output, shape of INPUT")
    _tmp = Transient(doc="beta * INPUT, written before it is read each tick")

    def init(self):
        self.OUTPUT[...] = 0.0
        self._tmp = np.empty_like(self.OUTPUT)

    def tick(self):
        out, tmp = self.OUTPUT, self._tmp
        np.multiply(out, self.alpha, out=out)
        np.multiply(self.INPUT, self.beta, out=tmp)
        out += tmp
        if self.min > -np.inf:
            np.copyto(out, self.min, where=out < self.min)
        if self.max < np.inf:
            np.copyto(out, self.max, where=out > self.max)
