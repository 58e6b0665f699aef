import numpy as np

from ikaros_py import Output, Parameter

from .base import IkarosModule


def _data_shape(module):
    """shape of data (a single number: (1,))"""
    return np.atleast_1d(module.data).shape


class Constant(IkarosModule):
    """Outputs the matrix ``data`` every tick (Ikaros ``UtilityModules/Constant``).

    As Ikaros's: ``OUTPUT`` has the shape of ``data`` (a single number: a 1-element vector) and
    follows it, so a changed ``data`` (``/control``) shows on the next tick. Ikaros copies it
    every tick; here it is copied when it changes (``parameters_changed``), the same outputs.
    """

    data = Parameter(default=[1, 2, 3, 4, 5, 6], type="array", doc="output from module (an Ikaros matrix: '1, 2; 3, 4')")
    OUTPUT = Output(shape=_data_shape, doc="the data, every tick")

    def init(self):
        self._flat = self.OUTPUT.reshape(-1)
        np.copyto(self._flat, np.ravel(self.data))

    def parameters_changed(self, names):
        np.copyto(self._flat, np.ravel(self.data))

    def tick(self):
        pass
