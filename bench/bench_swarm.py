"""Scaling of the multi-robot system with graphs/swarm.yaml: cost per scout and per
scout-target pair and tick, sweeping scouts 4 -> 40 and guards 2 -> 8.

    python bench/bench_swarm.py [--ticks 300] [--scouts 4 10 20 40] [--guards 2 4 8]
                                [--executor auto|serial|batched] [--robust]

For each (guards, scouts) the graph is built, warmed up for 50 ticks and timed over
``--ticks`` (best of ``--repeats``).  Per guard count, a least-squares line t(scouts) =
a + b * scouts gives b, the cost of one more scout per tick (goal with two guards: <= 15
us on the machine that measured 21.9, issue 17), and b / guards, the cost per scout-target-tick
(linear scaling: about the same for every guard count).  The fit's largest relative
residual says how straight the line is.  The load average is printed: the machine may be
shared; ``--robust`` times CPU time instead of wall time (time descheduled by other load
not counted).  ``--executor auto`` is the Runtime's own choice (batched from
VisualFilter.batch_min_instances scouts on).
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def tick_seconds(scouts, guards, ticks, repeats, executor=None, clock=time.perf_counter) -> float:
    from ikaros_py import Runtime, load_graph
    graph = load_graph(ROOT / "graphs" / "swarm.yaml", overrides={"scouts": str(scouts), "guards": str(guards)})
    best = float("inf")
    for _ in range(repeats):
        rt = Runtime(graph, seed=0, **({"executor": executor} if executor else {}))
        rt.run(50)
        t0 = clock()
        rt.run(ticks)
        best = min(best, (clock() - t0) / ticks)
        rt.close()
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--scouts", type=int, nargs="+", default=[4, 10, 20, 40])
    ap.add_argument("--guards", type=int, nargs="+", default=[2, 4, 8])
    ap.add_argument("--executor", choices=["auto", "serial", "batched"], default="serial",
                    help="the executor timed (default serial; auto: the Runtime's own choice)")
    ap.add_argument("--robust", action="store_true", help="CPU time instead of wall time (a shared machine)")
    args = ap.parse_args(argv)
    from ikaros_py import batched
    from ikaros_py.executor import SerialExecutor
    executors = {"serial": SerialExecutor, "batched": batched.BatchedExecutor}
    if hasattr(batched, "choose_executor"):        # (this script also times older checkouts)
        executors["auto"] = batched.choose_executor
    args.executor = executors[args.executor]
    clock = time.process_time if args.robust else time.perf_counter
    from bench_multi_agent import ufunc_cost
    unit = ufunc_cost()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; {args.ticks} ticks, best of "
          f"{args.repeats}; executor {args.executor.__name__}" + ("; CPU time" if args.robust else "")
          + f"; one small numpy ufunc call {unit * 1e6:.2f} us (the unit below)")
    print(f"{'guards':>6} {'scouts':>6} {'us/tick':>9} {'ticks/s':>8} {'x real time':>11}")
    for g in args.guards:
        ts = []
        for s in args.scouts:
            t = tick_seconds(s, g, args.ticks, args.repeats, args.executor, clock)
            ts.append(t)
            print(f"{g:6d} {s:6d} {t * 1e6:9.0f} {1 / t:8.0f} {0.1 / t:11.1f}")
        x, y = np.array(args.scouts, float), np.array(ts)
        b, a = np.polyfit(x, y, 1)
        worst = np.max(np.abs(a + b * x - y) / y)
        print(f"  guards {g}: {b * 1e6:.1f} us = {b / unit:.0f} units per scout and tick (goal with 2 guards <= 15 us "
              f"on the machine of 21.9), {b / g * 1e6:.1f} us per scout-target-tick, fixed {a * 1e6:.0f} us per "
              f"tick; line fit within {worst:.0%}")


if __name__ == "__main__":
    main()
