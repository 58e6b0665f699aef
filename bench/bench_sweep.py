"""What the sweep machinery costs: a sweep of 8 runs against the runs' own times.

    python bench/bench_sweep.py [--ticks 1500] [--runs 8] [--workers 2] [--no-dask]

Targets (the sweep machinery must cost little over the runs themselves):
- the process pool: 8 runs of graphs/multi_agent.yaml with 2 workers take at most 1.1 × (the
  sum of the runs' own times / 2) — "own time" is what each run reports in sweep.json (load,
  build, run, record, results rows), so the ratio is what the pool, the forks, the index and
  the results table add, plus any imbalance at the end of the sweep;
- Dask: the same sweep on a ``distributed.LocalCluster`` of 2 worker processes (started and
  closed inside the timing) within 1.2 × the process pool's wall time.

Both are measured in the same run of the bench, so the ratios mean something on a shared
machine; the runs are variants × seeds (4 × 2) of the paper's six-robot graph.
"""
from __future__ import annotations

import argparse
import tempfile
import textwrap
import time
from pathlib import Path

from ikaros_py.sweep import load_spec, run_sweep

ROOT = Path(__file__).resolve().parent.parent


def spec_file(tmp: Path, runs: int) -> Path:
    seeds = 2
    variants = "\n".join(f"  fov{60 + 20 * i}: {{scout1.visual_filter.fov: {60 + 20 * i}}}"
                         for i in range(max(1, runs // seeds)))
    path = tmp / "bench.yaml"
    path.write_text(textwrap.dedent(f"""\
        graph: {ROOT / 'graphs' / 'multi_agent.yaml'}
        seeds: {seeds}
        variants:
        """) + variants + "\n")
    return path


def timed(spec, out, **kw):
    t0 = time.perf_counter()
    index = run_sweep(spec, out, **kw)
    wall = time.perf_counter() - t0
    bad = [r for r, v in index["runs"].items() if v["status"] != "complete"]
    if bad:
        raise SystemExit(f"runs failed: {bad}")
    return wall, sum(v["seconds"] for v in index["runs"].values())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=1500, help="ticks per run (default 1500)")
    ap.add_argument("--runs", type=int, default=8, help="runs in the sweep (default 8)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-dask", action="store_true", help="only the process pool")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        spec = load_spec(spec_file(tmp, args.runs))
        n = len(spec["variants"]) * len(spec["seeds"])
        wall, own = timed(spec, tmp / "local", workers=args.workers, ticks=args.ticks)
        ideal = own / args.workers
        print(f"process pool: {n} runs x {args.ticks} ticks, {args.workers} workers: {wall:.2f} s wall; "
              f"runs' own times {own:.2f} s / {args.workers} = {ideal:.2f} s; ratio {wall / ideal:.3f} "
              f"(target <= 1.1)")
        if not args.no_dask:
            dwall, down = timed(spec, tmp / "dask", workers=args.workers, ticks=args.ticks, executor="dask")
            print(f"dask LocalCluster({args.workers}): {dwall:.2f} s wall (cluster start and close included; "
                  f"runs' own {down:.2f} s); ratio to the process pool {dwall / wall:.3f} (target <= 1.2)")


if __name__ == "__main__":
    main()
