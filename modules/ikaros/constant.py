import numpy as np

from ikaros_py import Output, Parameter

from .base import IkarosModule


def _data_shape(module):
    """shape of data (a single number: (1,))"""
    return np.atleast_1d(module.data).shape


class Constant(IkarosModule):
    """Outputs the matrix ``data`` every tick (Ikaros ``UtilityModules/Constant``).

    As Ikaros's: ``OUTPUT`` has the shape of ``data`` and is copied from it each tick, so a
    changed ``data`` (``/control``) shows on the next tick.  A single number is a 1-element vector.
    """

    data = Parameter(default=[1, 2, 3, 4, 5, 6], type="array", doc="output from module (an Ikaros matrix: '1, 2; 3, 4')")
    OUTPUT = Output(shape=_data_shape, doc="the data, every tick")

    def init(self):
        self._flat = self.OUTPUT.reshape(-1)
        self.tick()

    def tick(self):
        np.copyto(self._flat, np.ravel(self.data))
