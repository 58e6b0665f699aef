"""Per-lap means: the one implementation behind the results table and the lap figures."""
from __future__ import annotations

import numpy as np


def lap_means(values: np.ndarray, lap: np.ndarray) -> list[float]:
    """Mean of ``values`` (ticks,) over each complete lap, laps 0..max-1 of the counter ``lap``
    (ticks,) (the last lap is still running).  NaN values are left out; a lap with no finite
    value gives NaN."""
    values = np.asarray(values, dtype=float).reshape(len(values))
    lap = np.asarray(lap).reshape(len(lap)).astype(int)
    out = []
    for k in range(int(lap.max()) if len(lap) else 0):
        v = values[lap == k]
        v = v[~np.isnan(v)]
        out.append(float(v.mean()) if len(v) else float("nan"))
    return out
