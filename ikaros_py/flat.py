"""Flat memoryviews of small arrays, for modules whose tick is plain-Python arithmetic.

Indexing a numpy array from Python costs ~80 ns per element (a numpy scalar is made);
a memoryview of the same buffer reads and writes Python floats in ~40 ns.  Below ~16
elements, plain float arithmetic on such reads is usually several times faster than
numpy calls (~1 us each whatever they compute).  Outputs and inputs keep their arrays
for the whole run (they are allocated once and never rebound), so a module makes its
views once in ``init``.
"""
from __future__ import annotations

import numpy as np

__all__ = ["flat_view"]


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
