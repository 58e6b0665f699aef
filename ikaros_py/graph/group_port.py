"""An Ikaros group's ``<input>`` / ``<output>``: a named port that passes values through.

In Ikaros a group port is a buffer of its own: connections into it resolve as into a
module's input (``stack="yes"`` stacks them along a new first dimension, ``flatten="yes"``
concatenates them, ``size="2,2,2"`` fixes its shape), and connections out of it read it
as an output.  Here it is a small kernel module, ``GroupPort``, named after the port
inside its group (``Stacked.INPUT``); the loader points ``Stacked.INPUT`` outside and
``INPUT`` inside the group at its ``INPUT`` and ``OUTPUT`` ports.
"""
from __future__ import annotations

import re

from ..module import Input, Module, Output
from ..parameters import Parameter

_TRUE = {"true", "yes", "on", "1"}


class GroupPort(Module):
    """Passes its input through unchanged (an Ikaros group's input or output port)."""

    kind = Parameter("input", choices=("input", "output"), doc="an Ikaros <input> or <output> element")
    stack = Parameter("", type="str", doc="Ikaros stack=: yes stacks the connections along a new first dimension")
    flatten = Parameter("", type="str", doc="Ikaros flatten=: yes concatenates the connections flattened")
    size = Parameter("", type="str", doc="Ikaros size=: a fixed shape, e.g. '2,2,2'")

    INPUT = Input(optional=True, doc="what the group receives (or what inside feeds the group's output)")
    OUTPUT = Output(shape=lambda m: m.input_shape("INPUT") if "INPUT" in m._binding.connected else (0,),
                    doc="the same values (empty when nothing is connected: Ikaros leaves it unsized)")

    @classmethod
    def specialize(cls, params: dict, locate) -> type:
        stack = params["stack"].strip().lower() in _TRUE
        flatten = params["flatten"].strip().lower() in _TRUE
        size = params["size"].strip()
        if not (stack or flatten or size):
            return cls
        shape = None
        if size:
            parts = [p for p in re.split(r"[,\s]+", size) if p]
            if not parts or not all(p.isdigit() for p in parts):
                raise locate("size", f"must be a list of sizes like '2,2,2', got '{size}'")
            shape = tuple(int(p) for p in parts)
        port = Input(optional=True, doc=cls.INPUT.doc, name="INPUT")
        port.stack, port.flatten, port.fixed_shape = stack, flatten, shape
        return type(cls.__name__, (cls,), {"INPUT": port, "__module__": cls.__module__,
                                           "__doc__": cls.__doc__})

    def tick(self):
        if self.INPUT is not None:
            self.OUTPUT[...] = self.INPUT
