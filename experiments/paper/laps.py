"""Per-lap means, and *the* per-lap error of the paper layer: defined here once.

The per-lap error (README, "The per-lap error") of an observer (a scout, or a pooling of
scouts) for one guard and one lap is the mean distance (metres, world frame) between its
predicted and the true position of that guard over the ticks of that lap at which the
observer has seen that guard at least once since the run began (``seen`` > 0.5 at some
tick up to and including this one; the ticks before the first sighting are left out, and a
lap before it has no value).  Laps are the guard's own (``sim.laps`` column of that guard),
complete laps only: lap k (1-based) is the ticks at which the counter reads k - 1, so the
lap still running at the end of a run is not counted.

``lap_errors`` computes it from signals (``ikaros_paper.results.multi_agent`` puts it into
results.csv as ``mean_error``); ``seed_curves`` pools the rows of several observers or
guards into one curve per seed, which every figure (multi_agent_figures.py) and every claim
(claims.py) reads.  Nothing else in the paper layer averages errors over laps.
"""
from __future__ import annotations

import math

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


def lap_errors(error, seen, lap) -> list[float]:
    """The per-lap error (module doc) of one observer for one guard: ``error`` (ticks,) the
    distance of its prediction from the guard (m), ``seen`` (ticks,) its certainty of seeing
    the guard (> 0.5: in sight), ``lap`` (ticks,) the guard's lap counter.  One value per
    complete lap; NaN for a lap that ends before the first sighting."""
    error = np.asarray(error, dtype=float).reshape(len(error))
    ever = np.maximum.accumulate(np.asarray(seen, dtype=float).reshape(len(seen)) > 0.5)
    return lap_means(np.where(ever, error, np.nan), lap)


def _value(row) -> float | None:
    v = row.get("mean_error")
    if v is None or v == "" or (isinstance(v, float) and math.isnan(v)):
        return None
    return float(v)


def seed_curves(rows, observers=None, targets=None, variant=None) -> dict:
    """Per seed, the per-lap error pooled over the chosen rows: {seed: [m per lap, ...]}.

    ``rows`` are results rows (``observer, target, lap, mean_error``, and ``variant``,
    ``seed`` in a sweep's results.csv); ``observers``/``targets``/``variant`` choose (None: all).
    A seed's lap k is the mean of ``mean_error`` over its chosen (observer, guard) pairs that
    have a value in lap k (a pair that has not seen its guard yet is left out; NaN if none
    has); its laps are those every chosen pair completed (both guards' lap k)."""
    pairs: dict = {}
    for r in rows:
        if variant is not None and r.get("variant") != variant:
            continue
        if observers is not None and r["observer"] not in observers:
            continue
        if targets is not None and int(r["target"]) not in targets:
            continue
        pairs.setdefault(r.get("seed", 0), {}).setdefault((r["observer"], int(r["target"])), {})[int(r["lap"])] = \
            _value(r)
    out = {}
    for seed, by_pair in pairs.items():
        laps = min(max(p) for p in by_pair.values())
        curve = []
        for k in range(1, laps + 1):
            vals = [p[k] for p in by_pair.values() if p.get(k) is not None]
            curve.append(float(np.mean(vals)) if vals else float("nan"))
        out[seed] = curve
    return dict(sorted(out.items()))
