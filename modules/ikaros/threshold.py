import numpy as np

from ikaros_py import Input, Output, Parameter

from .base import IkarosModule, parse_choice

TYPES = ("binary", "linear")


class Threshold(IkarosModule):
    """An element-wise threshold (Ikaros ``UtilityModules/Threshold``).

    binary: 1 where INPUT > threshold, else 0; linear: INPUT - threshold where INPUT >
    threshold, else 0; ``bypass``: OUTPUT is a copy of INPUT.
    """

    bypass = Parameter(default=False, doc="copy INPUT to OUTPUT without thresholding")
    threshold = Parameter(default=0.0, doc="threshold value")
    type = Parameter(default="binary", type="str", choices=TYPES + ("0", "1"), doc="threshold mode: binary or linear (0 or 1)")
    INPUT = Input(doc="input values")
    OUTPUT = Output(shape="INPUT", doc="thresholded output, shape of INPUT")

    def init(self):
        self._linear = parse_choice(self.type, TYPES, "type") == 1

    def parameters_changed(self, names):      # /control may set type between ticks
        self.init()

    def tick(self):
        x, y, t = self.INPUT, self.OUTPUT, self.threshold
        if self.bypass:
            np.copyto(y, x)
        elif self._linear:
            np.subtract(x, t, out=y)
            y[~(x > t)] = 0.0
        else:
            np.greater(x, t, out=y, casting="unsafe")
