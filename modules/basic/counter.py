from ikaros_py import Module, Output, Parameter


class Counter(Module):
    """Outputs start + step * tick_index: a ramp, handy for checking delays and recordings."""

    start = Parameter(default=0.0, doc="value at tick 0")
    step = Parameter(default=1.0, doc="increment per tick")
    y = Output(shape=(), doc="the current count")

    def tick(self):
        self.y[...] = self.start + self.step * self.tick_index
