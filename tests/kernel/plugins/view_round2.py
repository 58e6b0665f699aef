"""Module classes for the second round of live-page tests: one output per widget type."""
import numpy as np

from ikaros_py import Module, Output, Parameter


class Dial(Module):
    """Angles, a matrix, events and probabilities, from the tick and a bounded live rate."""

    angle = Output(shape=(2,), doc="rad: rate * 0.1 * tick (mod 2 pi), and 1.0")
    grid = Output(shape=(3, 4), doc="arange(12) * (tick % 5)")
    events = Output(shape=(2,), doc="1 every 3rd tick, 1 every 5th tick")
    probs = Output(shape=(3,), doc="constant [0.2, 0.3, 0.5]")
    rate = Parameter(default=0.5, min=0.0, max=2.0, live=True, doc="rad per 10 ticks")
    mode = Parameter(default="a", choices=["a", "b"], live=True, doc="a choice")

    def tick(self):
        t = self.tick_index
        self.angle[:] = ((self.rate * 0.1 * t) % (2 * np.pi), 1.0)
        self.grid[...] = np.arange(12.0).reshape(3, 4) * (t % 5)
        self.events[:] = (t % 3 == 0, t % 5 == 0)
        self.probs[:] = (0.2, 0.3, 0.5)
