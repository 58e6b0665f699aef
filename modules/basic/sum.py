import numpy as np

from ikaros_py import Input, Module, Output


class Sum(Module):
    """y = a + b (b optional; shapes must broadcast to a's shape)."""

    a = Input(doc="first term")
    b = Input(optional=True, doc="second term (optional)")
    y = Output(shape="a", doc="a + b, same shape as a")

    def tick(self):
        if self.b is None:
            np.copyto(self.y, self.a)
        else:
            np.add(self.a, self.b, out=self.y)
