"""Module classes for the live-page tests (loaded as a plugin file)."""
from ikaros_py import Module, Output, Parameter


class Ramp(Module):
    """y = gain * tick; a live gain that must stay below limit (checked in parameters_changed)."""

    y = Output(shape=())
    gain = Parameter(default=1.0, live=True, doc="slope per tick")
    offset = Parameter(default=0.0, live=True, doc="added to y")
    limit = Parameter(default=100.0, doc="gain must stay below this (not live)")

    def init(self):
        self.derived = self.gain * 2        # something init derives, kept current by parameters_changed

    def parameters_changed(self, names):
        if self.gain >= self.limit:
            raise self.parameter_error("gain", f"must be below {self.limit}, got {self.gain}")
        self.derived = self.gain * 2

    def tick(self):
        self.y[...] = self.gain * self.tick_index + self.offset


class Picture(Module):
    """A small RGB image whose red channel is the tick number."""

    image = Output(shape=(24, 32, 3), dtype="uint8")
    spot = Output(shape=(2,), doc="[x, y] pixels")

    def tick(self):
        self.image[...] = 0
        self.image[..., 0] = self.tick_index % 256
        self.spot[:] = (self.tick_index % 32, 12.0)


class Noisy(Module):
    """Seeded noise: any change to the run shows in a recording."""

    y = Output(shape=(3,))

    def tick(self):
        self.y[:] = self.rng.normal(size=3)
