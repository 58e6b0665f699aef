from ikaros_py import Module, Output, Parameter


def _value_shape(module):
    """same shape as parameter value"""
    return module.value.shape


class Constant(Module):
    """Outputs a fixed value every tick (a number gives shape (), a list its own shape)."""

    value = Parameter(default=0.0, type="array", doc="the value to output (number or nested list)")
    y = Output(shape=_value_shape, doc="the value, unchanged every tick")

    def init(self):
        self.y[...] = self.value

    def tick(self):
        pass
