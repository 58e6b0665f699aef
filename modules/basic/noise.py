from ikaros_py import Module, Output, Parameter


class Noise(Module):
    """Gaussian or uniform noise of a given shape, drawn from the instance's seeded rng."""

    size = Parameter(default=1, min=0, doc="number of elements")
    distribution = Parameter(default="gaussian", choices=["gaussian", "uniform"], doc="noise distribution")
    mean = Parameter(default=0.0, doc="mean (gaussian) or centre of the interval (uniform)")
    std = Parameter(default=1.0, min=0.0, doc="standard deviation (gaussian) or half-width (uniform)")
    y = Output(shape=("size",), doc="a fresh sample every tick")

    def tick(self):
        if self.distribution == "gaussian":
            self.rng.standard_normal(out=self.y)
            self.y *= self.std
            self.y += self.mean
        else:
            self.rng.random(out=self.y)
            self.y *= 2.0 * self.std
            self.y += self.mean - self.std
