"""Scheduler overhead: the runtime against a bare Python loop over the same tick methods.

    python bench/bench_scheduler.py [--ticks 20000] [--modules 100]

Target (the runtime must cost little over a bare loop): a graph of 100 trivial modules ticks at no less than half the rate
of a bare loop calling the same 100 bound tick methods.  Both are measured in the same
run, best of several repetitions, so the ratio is meaningful on a noisy shared machine.
Also reports what one delayed connection costs per tick (a chain of Scale modules
connected with delay 1 against the same chain with delay 0).
"""
from __future__ import annotations

import argparse
import time

from ikaros_py import Module, Output, Runtime, load_graph


class Trivial(Module):
    """Does the least a module can: one in-place write."""

    y = Output(shape=(1,))

    def tick(self):
        self.y[0] = 1.0


def best(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=20000)
    ap.add_argument("--modules", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    modules = {f"m{i}": {"class": "Trivial"} for i in range(args.modules)}
    rt = Runtime(load_graph({"plugins": [Trivial], "modules": modules}))
    bound = [m.tick for m in rt.built.modules.values()]

    def bare():
        for _ in range(args.ticks):
            for f in bound:
                f()

    t_bare = best(bare, args.repeats)
    t_rt = best(lambda: rt.executor.step(args.ticks), args.repeats)
    t_run = best(lambda: rt.run(args.ticks), args.repeats)

    # delayed connections: a chain of Scale modules, delay 0 vs delay 1
    n = args.modules
    def chain(delay):
        modules = {"m0": {"class": "Trivial"}}
        conns = []
        for i in range(1, n):
            modules[f"s{i}"] = {"class": "Scale", "params": {"factor": 1.0, "offset": 0.0}}
            conns.append({"from": f"{'m0' if i == 1 else f's{i - 1}'}.y", "to": f"s{i}.x", "delay": delay})
        return Runtime(load_graph({"plugins": [Trivial], "modules": modules, "connections": conns}))
    c0, c1 = chain(0), chain(1)
    t_c0 = best(lambda: c0.executor.step(args.ticks), args.repeats)
    t_c1 = best(lambda: c1.executor.step(args.ticks), args.repeats)

    rate = lambda t: args.ticks / t
    print(f"{args.modules} trivial modules, {args.ticks} ticks, best of {args.repeats}")
    print(f"  bare loop over bound ticks : {rate(t_bare):10.0f} ticks/s")
    print(f"  runtime tick loop          : {rate(t_rt):10.0f} ticks/s   ratio {t_bare / t_rt:.3f}")
    print(f"  Runtime.run (housekeeping) : {rate(t_run):10.0f} ticks/s   ratio {t_bare / t_run:.3f}"
          "   (target >= 0.5)")
    per_conn = (t_c1 - t_c0) / args.ticks / (n - 1) * 1e9
    print(f"  chain of {n - 1} Scale modules: delay 0 {rate(t_c0):.0f} ticks/s, delay 1 {rate(t_c1):.0f} ticks/s"
          f" -> {per_conn:.0f} ns per delayed connection per tick")
    return t_bare / t_run


if __name__ == "__main__":
    main()
