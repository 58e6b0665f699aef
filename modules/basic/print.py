import sys

import numpy as np

from ikaros_py import Input, Module, Parameter


class Print(Module):
    """Prints its input to stdout every `every` ticks (a sink, for debugging)."""

    x = Input(doc="the signal to print")
    every = Parameter(default=1, min=1, doc="print once every this many ticks", unit="ticks")
    label = Parameter(default="", doc="text before the value (default: the instance name)")

    def tick(self):
        if self.tick_index % self.every == 0:
            text = np.array2string(np.asarray(self.x), precision=4, separator=", ")
            sys.stdout.write(f"{self.tick_index} {self.label or self.name}: {text}\n")
