"""A class's compiled batch against its plain ticks, inside graphs/swarm.yaml.

    python bench/bench_batches.py [--class AttentiveTracker|VisualFilter|EpistemicAction] [--scouts 2 4 16 40]
                                  [--ticks 600] [--rounds 3]

For each scout count the graph is run twice, alternating (serial executor, then batched with
the class batched from 2 instances on), and only that class's calls are timed: each
instance's tick, or the one batched call for all of them (including the plain code it runs
for some, as the trackers' with an event).  The ratio of the two is what the class's
``batch_min_instances`` is chosen from; the one-off cost of importing Numba and loading the
compiled code (about 0.9 s a process) is not in it: see bench_startup.py.
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def class_seconds(cls, scouts: int, batched: bool, ticks: int) -> float:
    """Seconds a tick spent in ``cls`` (its instances' ticks, or the batched call)."""
    from ikaros_py import Runtime, load_graph
    from ikaros_py.batched import BatchedExecutor, _Batch
    from ikaros_py.executor import SerialExecutor
    graph = load_graph(ROOT / "graphs" / "swarm.yaml", overrides={"scouts": str(scouts)})
    rt = Runtime(graph, seed=0, executor=BatchedExecutor if batched else SerialExecutor)
    rt.run(100)                              # planned, compiled, warmed up
    ex, spent, clock = rt.executor, [0.0], time.perf_counter

    def timed(call):
        def run():
            t0 = clock()
            call()
            spent[0] += clock() - t0
        return run
    ex._ticks = [timed(f) if isinstance(getattr(f, "__self__", None), cls)
                 or (isinstance(getattr(f, "__self__", None), _Batch) and f.__self__.cls is cls)
                 else f for f in ex._ticks]
    rt.run(ticks)
    rt.close()
    return spent[0] / ticks


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--class", dest="cls", choices=["AttentiveTracker", "VisualFilter", "EpistemicAction"], default="AttentiveTracker")
    ap.add_argument("--scouts", type=int, nargs="+", default=[2, 4, 16, 40])
    ap.add_argument("--ticks", type=int, default=600)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    import importlib

    from ikaros_py import modules
    where, _, name = modules.CATALOG[args.cls].partition(":")          # "module:Class"
    cls = getattr(importlib.import_module(where), name)
    try:
        import numba  # noqa: F401
    except ImportError:
        raise SystemExit("Numba is not installed: pip install -e '.[fast]'") from None
    cls.batch_min_instances = 2
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; {args.ticks} ticks, "
          f"{args.rounds} alternating rounds; {cls.__name__}'s us per tick, plain / batched")
    for scouts in args.scouts:
        pairs = [(class_seconds(cls, scouts, False, args.ticks), class_seconds(cls, scouts, True, args.ticks))
                 for _ in range(args.rounds)]
        shown = "  ".join(f"{a * 1e6:.0f}/{b * 1e6:.0f}" for a, b in pairs)
        best = min(a for a, _ in pairs) / min(b for _, b in pairs)
        print(f"{scouts:4d} scouts: {shown}   best plain / best batched {best:.1f}x")


if __name__ == "__main__":
    main()
