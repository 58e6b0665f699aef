"""A deliberately slow module for the real-time tests: it sleeps in some ticks."""
import time

from ikaros_py import Module, Output, Parameter


class SlowTick(Module):
    """Sleeps `seconds` in the ticks from `first` to `last` (inclusive); outputs the wall clock.

    Not deterministic (it records time.perf_counter): a test fixture, not a model.
    """

    seconds = Parameter(default=0.1, min=0.0, doc="how long a slow tick sleeps, s")
    first = Parameter(default=5, min=0, doc="first slow tick")
    last = Parameter(default=5, min=0, doc="last slow tick")
    wall = Output(shape=(1,), doc="time.perf_counter() at the start of the tick, s")

    def tick(self):
        self.wall[0] = time.perf_counter()
        if self.first <= self.tick_index <= self.last:
            time.sleep(self.seconds)
