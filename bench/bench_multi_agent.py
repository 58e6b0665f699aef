"""Speed of the multi-robot system (the goal: 800x real time): graphs/multi_agent.yaml, whole and per module.

    python bench/bench_multi_agent.py [--ticks 3000] [--repeats 3] [--robust] [--batch-from N]
    python bench/bench_multi_agent.py --hot CLASS [--ticks 4700]
    python bench/bench_multi_agent.py --against OTHER_PYTHON[:OTHER_CHECKOUT] [--rounds 10] [--ticks 3000]
                                      [--chunk 100] [--baseline-was 512]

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

``--against PYTHON[:CHECKOUT]`` compares with another checkout's code (PYTHON: an interpreter
with it installed; its graph from CHECKOUT, default this checkout's) *interleaved*: one worker
process of each runs the graph, and they take turns of ``--chunk`` ticks (100), the order
swapped every turn, ``--ticks`` ticks each per round (``--rounds`` rounds; a worker starts
the next seed's run when its graph's ``ticks`` are done, so events and every phase of a run
are in).  Both codes meet the same machine within a fraction of a second, where alternating
whole processes met it 10 s apart: on this shared machine that took the ratio's spread from
0.65-1.6x to about +-2%.  It prints each round's ratio of CPU times and the whole one;
``--baseline-was X`` (the baseline's real-time factor where a goal was set, e.g. 512 for the
code of the day issue 17 was filed) turns it into this code's factor on that machine.
``--batch-from`` applies to this checkout's runs only.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import NamedTuple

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
        overhead = timed_call_overhead()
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
                    help="interleave with another checkout's code in turns of --chunk ticks (PYTHON has it "
                         "installed; its graph from CHECKOUT, default this one's) and print the ratio of the "
                         "two CPU times")
    ap.add_argument("--rounds", type=int, default=10, help="with --against: rounds of --ticks ticks each (default 10)")
    ap.add_argument("--chunk", type=int, default=100,
                    help="with --against: ticks per turn of each checkout (default 100)")
    ap.add_argument("--baseline-was", type=float, metavar="X",
                    help="with --against: the baseline's real-time factor where the goal was set (e.g. 512)")
    ap.add_argument("--root", default=None, help=argparse.SUPPRESS)     # the checkout whose graph to load
    ap.add_argument("--hot", metavar="CLASS",
                    help="the tick of the graph's first CLASS instance timed hot at the run's states, in "
                         "ufunc units (e.g. CooperativeFusion; see hot_cost)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)  # one side of --against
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
    if args.worker:
        return worker(args)
    if args.hot:
        h = hot_cost(args.graph, args.hot, args.ticks)
        print(f"{args.hot} in {args.graph}, {args.ticks}-tick run:")
        print(f"  hot (at {h.states} states, the median of 20 calls at each, the mean): {h.hot * 1e6:.2f} us "
              f"= {h.hot / h.hot_unit:.1f} ufunc calls (one, timed the same way at the same states: "
              f"{h.hot_unit * 1e6:.3f} us)")
        print(f"  in the graph (its other ticks, each run once as the graph runs it, the median): "
              f"{h.in_graph * 1e6:.2f} us = {h.in_graph / h.graph_unit:.1f} ufunc calls in the graph (one, "
              f"made right before it in the same cold state: {h.graph_unit * 1e6:.3f} us) = "
              f"{h.in_graph / h.hot_unit:.1f} hot ufunc calls")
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


def timed_call_overhead(clock=time.perf_counter) -> float:
    """Seconds that timing an empty call takes (the median of 20,000): what a timed tick's
    median is measured less."""
    def nothing():
        pass
    empty = []
    for _ in range(20000):
        t0 = clock()
        nothing()
        empty.append(clock() - t0)
    return float(np.median(empty))


class HotCost(NamedTuple):
    """What ``hot_cost`` measured, in seconds (each less the cost of timing an empty call)."""
    states: int           # the run's states the tick was timed hot at
    hot: float            # the tick hot: the mean over those states of the median of its calls there
    hot_unit: float       # one unit call, timed the same way at the same states, right after
    in_graph: float       # the tick as the graph runs it (once a tick, cold): the median
    graph_unit: float     # one unit call made right before it, in the same cold state: the median


def hot_cost(graph_file, class_name, ticks, every=10, calls=20) -> HotCost:
    """The tick of the first instance of ``class_name`` weighed like with like, both ways.

    Hot, as a ufunc unit is timed: during a run of ``ticks`` ticks, at every ``every``-th tick
    (after the first 50) the median of ``calls`` calls at that state (its outputs and declared
    state restored before each), then the median of ``calls`` unit calls; the mean of each over
    those states.  In the graph each tick runs once, after the other modules, with cold caches:
    at the other ticks (after the first 50) the tick is timed once as the graph runs it, and so is
    one unit call made right before it, in the same cold state; the median of each.  Hot is the
    cost of the arithmetic itself; a cold numpy call costs 2-3 times a hot one, plain Python
    1.5-2 times."""
    from ikaros_py import Runtime, load_graph
    from ikaros_py.module import declared_state
    graph = load_graph(Path(ROOT) / graph_file)
    cls = next((spec.cls for spec in graph.instances.values() if spec.class_name == class_name), None)
    if cls is None:
        sys.exit(f"--hot: {graph_file} has no instance of {class_name}")
    names = [o.attr for o in cls.outputs.values()] + list(declared_state(cls))
    own, plain = cls.__dict__.get("tick"), cls.tick
    target, clock, count = [None], time.perf_counter, [0]
    a, b, c = np.ones(3), np.ones(3), np.empty(3)
    add = np.add
    hot, hot_unit, in_graph, graph_unit = [], [], [], []

    def tick(self):                       # patched on the class before the build, as per_class does
        if self is not target[0]:
            return plain(self)
        count[0] += 1
        if count[0] <= 50:
            return plain(self)
        if count[0] % every:              # as the graph runs it, after one unit call in the same state
            t0 = clock()
            add(a, b, out=c)
            t1 = clock()
            plain(self)
            t2 = clock()
            graph_unit.append(t1 - t0)
            in_graph.append(t2 - t1)
            return None
        saved = {n: (v.copy() if isinstance(v, np.ndarray) else v) for n in names for v in [getattr(self, n)]}
        times, units = [], []
        for _ in range(calls):
            for n, v in saved.items():
                if isinstance(v, np.ndarray):
                    getattr(self, n)[...] = v
                else:
                    setattr(self, n, v)
            t0 = clock()
            plain(self)
            times.append(clock() - t0)
        for _ in range(calls):
            t0 = clock()
            add(a, b, out=c)
            units.append(clock() - t0)
        hot.append(float(np.median(times)))
        hot_unit.append(float(np.median(units)))
    cls.tick = tick
    try:
        rt = Runtime(graph, seed=0)
        mod = target[0] = next(m for m in rt.built.modules.values() if type(m) is cls)
        odd = [f"{n} ({type(getattr(mod, n)).__name__})" for n in names
               if not isinstance(getattr(mod, n), (np.ndarray, int, float, bool, type(None)))]
        if odd:
            sys.exit(f"--hot restores arrays and plain numbers; {class_name} also holds {', '.join(odd)}")
        rt.run(ticks)
        rt.close()
    finally:
        if own is None:
            del cls.tick
        else:
            cls.tick = own
    overhead = timed_call_overhead(clock)
    return HotCost(len(hot), float(np.mean(hot)) - overhead, float(np.mean(hot_unit)) - overhead,
                   float(np.median(in_graph)) - overhead, float(np.median(graph_unit)) - overhead)


def worker(args) -> None:
    """``--worker`` (for ``--against``): build the graph, then per line on stdin run that many
    ticks and print the CPU seconds they took; a run that reached its graph's ``ticks`` is
    followed by the next seed's (the first 50 ticks of each are not timed)."""
    from ikaros_py import Runtime, load_graph
    graph = load_graph(Path(ROOT) / args.graph)
    length = getattr(graph, "ticks", None) or 2**62
    seed, done = 0, 0
    rt = Runtime(graph, seed=seed)
    rt.run(50)
    import ikaros_py
    print("ready", Path(ikaros_py.__file__).parent, flush=True)
    for line in sys.stdin:
        n = int(line)
        if 50 + done + n > length:
            rt.close()
            seed, done = seed + 1, 0
            rt = Runtime(graph, seed=seed)
            rt.run(50)
        t0 = time.process_time()
        rt.run(n)
        print(time.process_time() - t0, flush=True)
        done += n
    rt.close()


def against(args) -> None:
    """``--against``: this checkout and the other one interleaved in turns of ``--chunk`` ticks."""
    other, _, other_root = args.against.partition(":")
    common = ["--worker", "--graph", args.graph]
    here = [sys.executable, __file__, *common, "--root", str(ROOT)]
    if args.batch_from is not None:
        here += ["--batch-from", str(args.batch_from)]
    there = [other, __file__, *common, "--root", other_root or str(ROOT)]

    # both on one CPU (Linux): the cores of a shared machine are not equally loaded
    pin = getattr(os, "sched_setaffinity", None)
    cpu = min(os.sched_getaffinity(0)) if pin else None

    def start(cmd):
        err = tempfile.TemporaryFile("w+")    # a file, not a pipe: warnings cannot fill it and stall the worker
        try:
            p = subprocess.Popen(cmd, preexec_fn=(lambda: pin(0, {cpu})) if pin else None, stdin=subprocess.PIPE,
                                 stdout=subprocess.PIPE, stderr=err, text=True)
        except OSError as exc:
            sys.exit(f"--against: cannot run {cmd[0]}: {exc.strerror or exc}")
        p.err = err
        for line in p.stdout:                 # (--batch-from says what it batches first)
            if line.startswith("ready "):
                return p, line.split(" ", 1)[1].strip()
        failed(p, cmd)

    def failed(p, cmd):
        p.wait()
        p.err.seek(0)
        sys.exit(f"{' '.join(cmd)} failed:\n{p.err.read().strip()}")

    def turn(p, n):
        p.stdin.write(f"{n}\n")
        p.stdin.flush()
        line = p.stdout.readline()
        if not line:
            failed(p, p.args)
        return float(line)

    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; {args.rounds} rounds of "
          f"{args.ticks} ticks each, interleaved in turns of {args.chunk}, CPU time"
          + (f", both on CPU {cpu}" if pin else ""))
    (a, code_a), (b, code_b) = start(here), start(there)
    print(f"this: {code_a}\nbaseline: {code_b}")
    dt = build(args.graph).clock.dt
    try:
        mine, theirs, k = [], [], 0
        for r in range(args.rounds):
            ta = tb = 0.0
            for _ in range(max(1, args.ticks // args.chunk)):
                if k % 2:
                    tb += turn(b, args.chunk)
                    ta += turn(a, args.chunk)
                else:
                    ta += turn(a, args.chunk)
                    tb += turn(b, args.chunk)
                k += 1
            mine.append(ta)
            theirs.append(tb)
            n = max(1, args.ticks // args.chunk) * args.chunk
            print(f"round {r + 1}: this {n / ta * dt:.0f}x real time, baseline {n / tb * dt:.0f}x: {tb / ta:.3f}x")
    finally:
        for p in (a, b):
            p.stdin.close()
            p.wait()
    ratios = [tb / ta for ta, tb in zip(mine, theirs)]
    whole = sum(theirs) / sum(mine)
    print(f"this checkout against the baseline: {whole:.3f}x (rounds {min(ratios):.3f}-{max(ratios):.3f}x)")
    if args.baseline_was:
        print(f"where the baseline ran at {args.baseline_was:.0f}x real time, this code would run at "
              f"{whole * args.baseline_was:.0f}x (rounds {min(ratios) * args.baseline_was:.0f}-"
              f"{max(ratios) * args.baseline_was:.0f}x; issue 17's goal: 800x)")


if __name__ == "__main__":
    main()
