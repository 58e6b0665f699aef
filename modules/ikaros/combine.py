"""Ikaros's element-wise combine functions (``UtilityModules/CombineFunctions``)."""
import numpy as np

from ikaros_py import Input, Output

from .base import IkarosModule


class _Combine(IkarosModule):
    """Shared: OUTPUT = op(INPUT1, INPUT2), element by element; the inputs must have one size."""

    INPUT1 = Input(doc="the first input")
    INPUT2 = Input(doc="the second input")
    OUTPUT = Output(shape="INPUT1", doc="the result, element by element, shape of INPUT1")
    _op = None

    def init(self):
        if self.INPUT2 is not None and self.INPUT2.size != self.INPUT1.size:
            raise self.parameter_error("INPUT2", f"has {self.INPUT2.size} elements and INPUT1 {self.INPUT1.size}: "
                                       "Ikaros requires matrices of the same size")
        self._b = None if self.INPUT2 is None else self.INPUT2.reshape(self.INPUT1.shape)

    def tick(self):
        type(self)._op(self.INPUT1, self._b, out=self.OUTPUT)


class Add(_Combine):
    """OUTPUT = INPUT1 + INPUT2 (Ikaros ``CombineFunctions/Add``: ``output.add(input1, input2)``).

    INPUT2 is optional as in Ikaros's class file; unconnected, OUTPUT is INPUT1.
    """

    INPUT2 = Input(optional=True, doc="the second input (optional: OUTPUT = INPUT1 without it)")

    def tick(self):
        if self._b is None:
            np.copyto(self.OUTPUT, self.INPUT1)
        else:
            np.add(self.INPUT1, self._b, out=self.OUTPUT)


class Subtract(_Combine):
    """OUTPUT = INPUT1 - INPUT2 (Ikaros ``CombineFunctions/Subtract``)."""

    _op = np.subtract


class Multiply(_Combine):
    """OUTPUT = INPUT1 * INPUT2, element by element (Ikaros ``CombineFunctions/Multiply``)."""

    _op = np.multiply


class Divide(_Combine):
    """OUTPUT = INPUT1 / INPUT2, element by element (Ikaros ``CombineFunctions/Divide``).

    As float division in C++: x / 0 is inf (or nan for 0 / 0), without a warning.
    """

    def tick(self):
        with np.errstate(divide="ignore", invalid="ignore"):
            np.divide(self.INPUT1, self._b, out=self.OUTPUT)
