"""RecordingSource: plays recorded signals back into a graph, tick by tick."""
from __future__ import annotations

import fnmatch

import numpy as np

from ikaros_py import Module, Output, Parameter, State
from ikaros_py.errors import GraphError
from ikaros_py.recording import load_recording


def _read(path, locate):
    try:
        return load_recording(path)
    except GraphError as exc:
        raise locate("path", f"'{path}': {exc.message}") from None


def chosen_signals(rec, patterns, locate) -> list[str]:
    """The recorded names that ``patterns`` (names or glob patterns; [] = all) pick, in
    recording order."""
    if not patterns:
        return list(rec)
    chosen = []
    for pattern in patterns:
        hits = [n for n in rec if fnmatch.fnmatchcase(n, pattern)]
        if not hits:
            known = ", ".join(rec) or "none"
            raise locate("signals", f"names '{pattern}', which the recording does not hold (it holds: {known})")
        chosen.extend(h for h in hits if h not in chosen)
    return chosen


class RecordingSource(Module):
    """Plays signals of a recording (a `--record` directory) back, one recorded tick per tick.

    Each signal played becomes an output named by its last dotted part
    (`color_tracker.position` → output `position`), with the shape and dtype it was
    recorded with, and the recorded values bit for bit. The tick that plays the last
    recorded tick ends the run cleanly (like VideoSource at the end of a file), so a
    recording of N ticks gives exactly N ticks. `ikaros-py run --replay INSTANCE=RUN_DIR`
    puts one in place of an instance of a graph.
    """

    path = Parameter(type="str", doc="the recording directory (written by --record), relative to the "
                                     "current directory")
    signals = Parameter(default=[], type="list", items="str", shape=(None,),
                        doc="recorded names or glob patterns to play ([] = every recorded signal); "
                            "outputs are named by the part after the last dot")

    played: dict = {}          # output name -> recorded signal name (set by specialize)
    _next = State(doc="the recorded tick played next (the cursor)")

    @classmethod
    def specialize(cls, params, locate):
        rec = _read(params["path"], locate)
        if rec.ticks == 0:
            raise locate("path", f"'{params['path']}' holds no recorded tick")
        attrs = {"__doc__": cls.__doc__, "__module__": cls.__module__, "__qualname__": cls.__qualname__,
                 "played": {}}
        for i, name in enumerate(chosen_signals(rec, params["signals"], locate)):
            port = name.rpartition(".")[2]
            if port in attrs["played"]:
                raise locate("signals", f"plays '{attrs['played'][port]}' and '{name}', which would both be "
                                        f"output '{port}'; play them from two RecordingSources")
            arr = rec[name]
            attrs["played"][port] = name
            attrs[f"_out{i}"] = Output(shape=tuple(arr.shape[1:]), dtype=arr.dtype.str, name=port,
                                       doc=f"recorded '{name}'")
        return type(cls.__name__, (cls,), attrs)

    def init(self):
        rec = load_recording(self.path)
        # (output array, recorded rows): each tick copies one row into the output, in place.
        self._plays = [(self.__dict__[type(self).outputs[port].attr], rec[name])
                       for port, name in self.played.items()]
        self._ticks = min(data.shape[0] for _, data in self._plays) if self._plays else rec.ticks
        self._next = 0

    def available_ticks(self):
        return self._ticks - self._next

    def tick(self):
        t = self._next
        if t >= self._ticks:
            return                        # the run was asked to stop; keep the last values
        copyto = np.copyto
        for out, data in self._plays:
            copyto(out, data[t])
        self._next = t + 1
        if self._next == self._ticks:
            self.request_stop(f"end of recording {self.path}")
