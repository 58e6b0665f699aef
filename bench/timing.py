"""What the benchmarks share: the best tick rate of a runtime over several repetitions.

Imported by the scripts in bench/ (run as ``python bench/NAME.py``, so this folder is on
the path).
"""
from __future__ import annotations

import time


def best_tick_rate(make_runtime, ticks: int, repeats: int, warmup: int) -> float:
    """Ticks per second of ``make_runtime()``'s ``run(ticks)``, best of ``repeats`` fresh
    runtimes, each warmed up with ``warmup`` ticks first (first-tick checks, caches)."""
    best = float("inf")
    for _ in range(repeats):
        rt = make_runtime()
        rt.run(warmup)
        t0 = time.perf_counter()
        rt.run(ticks)
        best = min(best, time.perf_counter() - t0)
        rt.close()
    return ticks / best
