"""Getting signals out of what `ikaros-py plot` hands a figure: a recording or a sweep."""
from __future__ import annotations

import numpy as np


def single(rec):
    """A recording, or the one variant of a one-variant sweep (e.g. experiments/fig6.yaml)."""
    if isinstance(getattr(rec, "meta", None), dict) and "variants" in rec.meta:
        if len(rec) != 1:
            raise ValueError("this figure is drawn from one run: give a recording or a one-variant sweep")
        return next(iter(rec.values()))
    return rec


def find(rec, *names) -> np.ndarray:
    """The first of ``names`` the recording holds, as an array."""
    for name in names:
        if name in rec:
            return np.asarray(rec[name])
    raise KeyError(f"the recording has none of {', '.join(names)}; record them (see the graph's record:)")
