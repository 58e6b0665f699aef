"""Module classes used by the kernel tests (loaded as a plugin file)."""
import numpy as np

from ikaros_py import Input, Module, Output, Parameter


class Accumulate(Module):
    """y(t) = y(t-1) + gain * x(t)."""

    x = Input()
    y = Output(shape="x")
    gain = Parameter(default=1.0, doc="multiplier applied to x")

    def tick(self):
        self.y += self.gain * self.x


class Pairs(Module):
    """An (n, 2) output sized by a parameter."""

    n = Parameter(default=3)
    y = Output(shape=("n", 2))

    def tick(self):
        self.y[:, 0] = self.tick_index
        self.y[:, 1] = np.arange(self.n)


class Scalar(Module):
    """A () output."""

    y = Output(shape=())

    def tick(self):
        self.y[...] = self.tick_index


class TakesThree(Module):
    """Accepts only a (3,) uint8 input."""

    x = Input(shape=(3,), dtype="uint8")
    y = Output(shape=(1,))

    def tick(self):
        self.y[0] = self.x.sum()


class Bytes(Module):
    """A (3,) uint8 source."""

    y = Output(shape=(3,), dtype="uint8")

    def tick(self):
        self.y[:] = (1, 2, 3)


class FailAt(Module):
    """Raises at tick `at`; outputs the tick index before that."""

    at = Parameter(default=5)
    y = Output(shape=(1,))

    def tick(self):
        if self.tick_index == self.at:
            raise ValueError("boom")
        self.y[0] = self.tick_index


class Rebinds(Module):
    """Wrongly replaces its output array instead of writing into it."""

    y = Output(shape=(2,))

    def tick(self):
        self.y = self.y + 1


class RandomWalk(Module):
    """Uses self.rng: a seeded random walk."""

    y = Output(shape=(4,))

    def tick(self):
        self.y += self.rng.standard_normal(4)


class Typed(Module):
    """One parameter of each type, for conversion tests."""

    f = Parameter(default=1.0)
    i = Parameter(default=1, min=0, max=10)
    b = Parameter(default=False)
    s = Parameter(default="a", choices=["a", "b"])
    lst = Parameter(default=[1, 2])
    arr = Parameter(default=[0.0], type="array")
    y = Output(shape=(1,))

    def tick(self):
        pass


class WantsInput(Module):
    """A required input and an optional one."""

    x = Input()
    extra = Input(optional=True)
    y = Output(shape="x")

    def tick(self):
        self.y[...] = self.x if self.extra is None else self.x + self.extra


class Stacked(Module):
    """A multiple input, passed through."""

    xs = Input(multiple=True, doc="any number of signals")
    y = Output(shape="xs")

    def tick(self):
        self.y[...] = self.xs


class FileWriter(Module):
    """Writes 'data' at tick 0 to the file parameter ``path`` names (through output_path)."""

    path = Parameter(default="", doc="where to write")
    y = Output(shape=(1,))

    def tick(self):
        if self.tick_index == 0:
            self.output_path("path").write_text("data")
