"""Flat memoryviews of small arrays, for modules whose tick is plain-Python arithmetic.

Indexing a numpy array from Python costs ~80 ns per element (a numpy scalar is made);
a memoryview of the same buffer reads and writes Python floats in ~40 ns.  Below ~16
elements, plain float arithmetic on such reads is usually several times faster than
numpy calls (~1 us each whatever they compute).  Outputs and inputs keep their arrays
for the whole run (they are allocated once and never rebound), so their views are made
once.

The one scheme for a module's ports: ``self.flat.NAME`` (``Module.flat``, a
:class:`FlatPorts`) is the flat view of the port ``self.NAME`` (an input or an output, by
its attribute: an input that shares its port name with an output has its own attribute,
e.g. ``certainty_in``), None for an unconnected optional input; made on first use and
kept for the run.  An (n, m) port's element ``[i, j]`` is item ``i * m + j``.  Arrays a
module holds itself (its declared ``State``) keep their numpy array as the state and name
their view ``_f_NAME`` (``flat_view(self._NAME)``, made in ``init``).
"""
from __future__ import annotations

import numpy as np

__all__ = ["flat_view", "FlatPorts"]


def flat_view(array: np.ndarray) -> memoryview:
    """A 1-D memoryview over every element of a C-contiguous array, in C order (element
    ``[i, j]`` of an (n, m) array is item ``i * m + j``).  Read-only if the array is.
    The view shares memory with the array: writes show in it and vice versa."""
    if not array.flags.c_contiguous:
        raise ValueError("flat_view needs a C-contiguous array (outputs and inputs are)")
    fmt = {np.dtype(np.float64): "d", np.dtype(np.bool_): "?", np.dtype(np.int64): "q",
           np.dtype(np.uint8): "B", np.dtype(np.float32): "f", np.dtype(np.int32): "i"}.get(array.dtype)
    if fmt is None:
        raise ValueError(f"flat_view does not support dtype {array.dtype}")
    return memoryview(array.reshape(-1)).cast("B").cast(fmt)


class FlatPorts:
    """``module.flat``: one flat view per port, by the port's attribute name (module
    docstring).  A view is made when first asked for and cached as an attribute, so later
    reads are plain attribute reads."""

    def __init__(self, module):
        object.__setattr__(self, "_module", module)

    def __getattr__(self, attr: str):
        mod = self._module
        cls = type(mod)
        ports = {p.attr for p in (*cls.inputs.values(), *cls.outputs.values())}
        if attr not in ports:
            raise AttributeError(f"{cls.__name__} has no port attribute '{attr}' (ports: "
                                 f"{', '.join(sorted(ports)) or 'none'})")
        array = getattr(mod, attr)
        view = None if array is None else flat_view(array)
        object.__setattr__(self, attr, view)
        return view

    def __setattr__(self, name, value):
        raise AttributeError("module.flat is the kernel's: write through a view's items (flat.out[0] = x)")
