"""Speed of the multi-robot system (the goal: 800x real time): graphs/multi_agent.yaml, whole and per module.

    python bench/bench_multi_agent.py [--ticks 3000] [--repeats 3] [--robust] [--batch-from N]
    python bench/bench_multi_agent.py --against OTHER_PYTHON[:OTHER_CHECKOUT] [--rounds 4] [--baseline-was 512]

Prints the tick rate of the whole graph (goal, issue 17: >= 8000 ticks/s = 800x real time at
0.1 s ticks, on a quiet machine), the cost per instance and tick of each module class (timed by wrapping each
instance's tick in a separate pass), and, as a machine-independent unit measured in the
same run, the cost of one small numpy ufunc call (np.add on 3 elements with out=): the
tick's cost in those calls is a ratio that holds from machine to machine better than
microseconds do.  Best of ``--repeats``; the load average is printed because the machine
may be shared.

``--robust`` (for a shared, loaded machine): the whole graph's rate from CPU time (time
the process spends descheduled by other load is not counted), and per call the *median*
of each instance's tick times and of 1000-call chunks of the unit call, less the cost of
timing an empty call: a preempted call is an outlier the median ignores, where a mean or
a best-of-5 over long loops takes the load in.  Run this script with another checkout's
interpreter (its ``ikaros_py`` installed) to measure that code the same way, e.g. the
commit a change started from, alternating with this one.

``--against PYTHON[:CHECKOUT]`` does that alternation itself: ``--rounds`` times, the whole
graph's rate by CPU time (``--robust``) in a fresh process of this checkout and in one of
``PYTHON`` (an interpreter with the other code installed) on CHECKOUT's own graph file
(default: this checkout's), and prints each round's ratio.  The ratio to a baseline measured
in the same minutes is what holds on a shared machine whose speed changes by 2x within an
hour; ``--baseline-was X`` (the baseline's real-time factor where a goal was set, e.g. 512 for
the code of the day issue 17 was filed) turns it into this code's factor on that machine.
``--batch-from`` applies to this checkout's runs only.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def ufunc_cost(n=200_000) -> float:
    """Seconds per np.add(a, b, out=c) on 3-element arrays (best of 5)."""
    a, b, c = np.ones(3), np.ones(3), np.empty(3)
    add = np.add
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            add(a, b, out=c)
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def ufunc_cost_median(chunks=400, size=1000) -> float:
    """Seconds per np.add(a, b, out=c) on 3 elements: the median over 1000-call chunks
    (each far shorter than a scheduler time slice)."""
    a, b, c = np.ones(3), np.ones(3), np.empty(3)
    add, clock, times = np.add, time.perf_counter, []
    for _ in range(chunks):
        t0 = clock()
        for _ in range(size):
            add(a, b, out=c)
        times.append((clock() - t0) / size)
    return float(np.median(times))


def cpu_rate(graph_file, ticks, repeats, overrides=None, executor=None) -> float:
    """Ticks per CPU second (process time) of ``run(ticks)``, best of ``repeats``."""
    best = float("inf")
    for _ in range(repeats):
        rt = build(graph_file, overrides, executor)
        rt.run(50)
        t0 = time.process_time()
        rt.run(ticks)
        best = min(best, time.process_time() - t0)
        rt.close()
    return ticks / best


def build(graph_file, overrides=None, executor=None):
    from ikaros_py import Runtime, load_graph
    graph = load_graph(Path(ROOT) / graph_file, overrides=overrides or {})
    kwargs = {"executor": executor} if executor else {}
    return Runtime(graph, seed=0, **kwargs)


def whole_rate(graph_file, ticks, repeats, overrides=None, executor=None) -> float:
    from timing import best_tick_rate
    return best_tick_rate(lambda: build(graph_file, overrides, executor), ticks, repeats, warmup=50)


def per_class(graph_file, ticks, overrides=None, median=False) -> dict[str, tuple[int, float]]:
    """class name -> (instances, seconds per instance and tick): each class's tick, and its
    batched call where the executor batches it, wrapped in a timer (patched on the class
    before the build, so every executor calls it).
    ``median``: the median call (per instance and tick) less the cost of timing an empty
    call, instead of the mean."""
    from ikaros_py import Runtime, load_graph
    graph = load_graph(Path(ROOT) / graph_file, overrides=overrides or {})
    classes = {spec.cls for spec in graph.instances.values()}
    spent, count = defaultdict(float), defaultdict(int)
    for spec in graph.instances.values():
        count[spec.class_name] += 1
    clock = time.perf_counter
    originals = {cls: cls.__dict__.get("tick") for cls in classes}

    calls = defaultdict(list)
    inside = [False]                  # in a batched call: its instances' own ticks are not counted again

    def timed(cls, original):
        name = cls.__name__
        if median:
            record = calls[name].append

            def tick(self):
                t0 = clock()
                original(self)
                if not inside[0]:
                    record(clock() - t0)
            return tick

        def tick(self):
            t0 = clock()
            original(self)
            if not inside[0]:
                spent[name] += clock() - t0
        return tick
    batch_originals = {cls: cls.__dict__["batch_tick"] for cls in classes if "batch_tick" in cls.__dict__}

    def timed_batch(cls, original):
        """A batched call (ikaros_py/batched.py) counts for its class, shared by its instances
        (those it ticks one by one inside it included, not counted again)."""
        name = cls.__name__

        def batch_tick(klass, instances):
            run = original.__get__(None, klass)(instances)
            if run is None:
                return None
            share = len(instances)

            def timed_run():
                inside[0] = True
                t0 = clock()
                run()
                took = clock() - t0
                inside[0] = False
                if median:
                    calls[name].extend([took / share] * share)
                else:
                    spent[name] += took
            return timed_run
        return classmethod(batch_tick)
    try:
        for cls in classes:
            cls.tick = timed(cls, cls.tick)
        for cls, original in batch_originals.items():
            cls.batch_tick = timed_batch(cls, original)
        rt = Runtime(graph, seed=0)
        rt.run(50)
        spent.clear()
        for v in calls.values():           # in place: the timers hold these lists
            v.clear()
        rt.run(ticks)
    finally:
        for cls, original in originals.items():
            if original is None:
                del cls.tick
            else:
                cls.tick = original
        for cls, original in batch_originals.items():
            cls.batch_tick = original
    if median:
        empty = []

        def nothing():
            pass
        for _ in range(20000):
            t0 = clock()
            nothing()
            empty.append(clock() - t0)
        overhead = float(np.median(empty))
        return {c: (count[c], float(np.median(v)) - overhead) for c, v in calls.items()}
    return {c: (count[c], spent[c] / ticks / count[c]) for c in spent}


def _subclasses(cls) -> list:
    """Every subclass of ``cls`` imported so far (the built-in modules: after ikaros_py.modules)."""
    import ikaros_py.modules  # noqa: F401
    from ikaros_py.modules import CATALOG
    import importlib
    for spec in CATALOG.values():
        importlib.import_module(spec.partition(":")[0])
    out, todo = [], list(cls.__subclasses__())
    while todo:
        c = todo.pop()
        out.append(c)
        todo.extend(c.__subclasses__())
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--graph", default="graphs/multi_agent.yaml")
    ap.add_argument("--batch-from", type=int, default=None, metavar="N",
                    help="batch every class that has a batched path from N instances on (the default "
                         "executor then batches multi_agent's 4 scouts: the per-tick speed of the compiled "
                         "batches, without weighing Numba's start-up)")
    ap.add_argument("--robust", action="store_true",
                    help="CPU time for the whole graph, medians per call (for a shared, loaded machine)")
    ap.add_argument("--against", metavar="PYTHON[:CHECKOUT]",
                    help="alternate with another checkout's code (PYTHON has it installed; its graph from "
                         "CHECKOUT, default this one's) and print the ratio of the two rates")
    ap.add_argument("--rounds", type=int, default=4, help="with --against: alternating rounds (default 4)")
    ap.add_argument("--baseline-was", type=float, metavar="X",
                    help="with --against: the baseline's real-time factor where the goal was set (e.g. 512)")
    ap.add_argument("--root", default=None, help=argparse.SUPPRESS)     # the checkout whose graph to load
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)   # one rate as JSON (--against)
    args = ap.parse_args(argv)
    global ROOT
    if args.root is not None:
        ROOT = Path(args.root)
    if args.against:
        return against(args)
    import ikaros_py
    if args.batch_from is not None:
        from ikaros_py import Module
        batching = [c for c in _subclasses(Module) if getattr(c, "batch_tick", None) is not None]
        for cls in batching:
            cls.batch_min_instances = args.batch_from
        print("batching from", args.batch_from, "instances:", ", ".join(sorted(c.__name__ for c in batching)))
    if args.json:                        # one measurement for --against
        rate = (cpu_rate if args.robust else whole_rate)(args.graph, args.ticks, args.repeats)
        print(json.dumps({"rate": rate, "dt": build(args.graph).clock.dt,
                          "ikaros_py": str(Path(ikaros_py.__file__).parent)}))
        return
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; python {sys.version.split()[0]}, "
          f"numpy {np.__version__}; ikaros_py from {Path(ikaros_py.__file__).parent}"
          + ("; robust: CPU time, medians" if args.robust else ""))
    unit = ufunc_cost_median() if args.robust else ufunc_cost()
    print(f"one small numpy ufunc call: {unit * 1e6:.2f} us (the unit below)")
    rate = (cpu_rate if args.robust else whole_rate)(args.graph, args.ticks, args.repeats)
    dt = build(args.graph).clock.dt
    tick = 1.0 / rate
    print(f"{args.graph}: {rate:.0f} ticks/s = {rate * dt:.0f}x real time (goal >= 800x on a quiet machine); "
          f"{tick * 1e6:.0f} us per tick = {tick / unit:.0f} ufunc calls")
    for cname, (n, sec) in sorted(per_class(args.graph, args.ticks, median=args.robust).items(),
                                  key=lambda kv: -kv[1][1]):
        print(f"  {cname:18s} x{n}: {sec * 1e6:7.1f} us per instance and tick = {sec / unit:6.1f} ufunc calls")


def against(args) -> None:
    """``--against``: alternate fresh processes of this checkout and of the other one."""
    other, _, other_root = args.against.partition(":")
    common = ["--json", "--robust", "--ticks", str(args.ticks), "--repeats", str(args.repeats),
              "--graph", args.graph]
    here = [sys.executable, __file__, *common, "--root", str(ROOT)]
    if args.batch_from is not None:
        here += ["--batch-from", str(args.batch_from)]
    there = [other, __file__, *common, "--root", other_root or str(ROOT)]

    def measure(cmd):
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            sys.exit(f"{' '.join(cmd)} failed:\n{done.stderr.strip()}")
        return json.loads(done.stdout.strip().splitlines()[-1])

    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; {args.rounds} rounds, CPU time, "
          f"{args.ticks} ticks best of {args.repeats}")
    ratios = []
    for r in range(args.rounds):
        a, b = measure(here), measure(there)
        if r == 0:
            print(f"this: {a['ikaros_py']}\nbaseline: {b['ikaros_py']}")
        ratios.append(a["rate"] / b["rate"])
        print(f"round {r + 1}: this {a['rate'] * a['dt']:.0f}x real time, baseline {b['rate'] * b['dt']:.0f}x: "
              f"{ratios[-1]:.2f}x")
    lo, hi = min(ratios), max(ratios)
    print(f"this checkout against the baseline: {lo:.2f}-{hi:.2f}x")
    if args.baseline_was:
        print(f"where the baseline ran at {args.baseline_was:.0f}x real time, this code would run at "
              f"{lo * args.baseline_was:.0f}-{hi * args.baseline_was:.0f}x (issue 17's goal: 800x)")


if __name__ == "__main__":
    main()
