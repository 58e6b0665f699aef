"""A module whose tick at `hold_at` waits until the test opens a gate: a slow tick of any
length, without sleeping (for the tests that the page's server never waits on a tick)."""
import os
import threading
from pathlib import Path

from ikaros_py import Module, Output, Parameter

GATE = threading.Event()        # set by the test: the held tick may end
ENTERED = threading.Event()     # set here: the held tick has begun

if os.environ.get("IKAROS_TEST_IMPORT_MARKER"):          # proves whether this file was imported
    Path(os.environ["IKAROS_TEST_IMPORT_MARKER"]).write_text("imported")


class GatedTick(Module):
    """y = gain * tick; the tick ``hold_at`` waits for ``GATE`` (at most 60 s)."""

    y = Output(shape=())
    other = Output(shape=(2,), doc="an output nobody looked at before the held tick")
    gain = Parameter(default=1.0, live=True, doc="slope per tick")
    hold_at = Parameter(default=-1, doc="the tick that waits for the gate (-1: none)")

    def tick(self):
        if self.tick_index == self.hold_at:
            ENTERED.set()
            GATE.wait(60)
        self.y[...] = self.gain * self.tick_index
        self.other[:] = (self.tick_index, -self.tick_index)
