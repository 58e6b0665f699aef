"""A module that takes its time, for tests of stopping and killing sweeps."""
import time

from ikaros_py import Module, Output, Parameter


class Sleep(Module):
    """Sleeps `seconds` every tick; y = the tick index."""

    seconds = Parameter(default=0.01, min=0.0, doc="sleep per tick, s")
    y = Output(shape=(1,))

    def tick(self):
        time.sleep(self.seconds)
        self.y[0] = self.tick_index
