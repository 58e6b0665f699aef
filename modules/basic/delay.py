import numpy as np

from ikaros_py import Input, Module, Output, Parameter, State


class Delay(Module):
    """y(t) = x(t - ticks): a delay line inside a module (0 before the start).

    A connection's ``delay:`` does the same without a module; this one is for
    delays chosen by a parameter that a sweep varies.
    """

    x = Input(doc="the signal")
    ticks = Parameter(default=1, min=1, doc="delay in ticks", unit="ticks")
    y = Output(shape="x", dtype="x", doc="x from `ticks` ticks ago, same shape and dtype as x")
    _ring = State(doc="the last `ticks` values of x, one row per tick")
    _pos = State(doc="the ring's row read and written next")

    def init(self):
        self._ring = np.zeros((self.ticks,) + self.y.shape, dtype=self.y.dtype)
        self._pos = 0

    def tick(self):
        slot = self._ring[self._pos, ...]    # a view, also for scalar () signals
        np.copyto(self.y, slot)
        np.copyto(slot, self.x)
        self._pos = (self._pos + 1) % self.ticks
