"""Start-up time: `ikaros-py run graphs/multi_agent.yaml --ticks 1` from a fresh process
(import, load, build, one tick; goal <= 1 s), against bare interpreters in the same run.

    python bench/bench_startup.py [--repeats 7] [--graph graphs/multi_agent.yaml]

Each command runs ``--repeats`` times, alternating; best and median wall times are
printed, and the run's time as a multiple of ``python -c "import numpy"`` (the floor
any numpy program pays), a ratio that holds better across machines than seconds.  The
import breakdown (``-X importtime``) lists the slowest top-level imports.
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def wall(cmd) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--graph", default="graphs/multi_agent.yaml")
    args = ap.parse_args(argv)
    exe = shutil.which("ikaros-py") or "ikaros-py"
    cmds = {"python -c pass": [sys.executable, "-c", "pass"],
            "python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
            f"ikaros-py run {args.graph} --ticks 1": [exe, "run", args.graph, "--ticks", "1", "-q"]}
    times = {k: [] for k in cmds}
    for _ in range(args.repeats):
        for k, cmd in cmds.items():
            times[k].append(wall(cmd))
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; {args.repeats} runs each")
    floor = min(times["python -c 'import numpy'"])
    for k, ts in times.items():
        print(f"  {k:55s} best {min(ts):6.3f} s  median {statistics.median(ts):6.3f} s  "
              f"= {min(ts) / floor:4.1f}x import numpy")
    out = subprocess.run([sys.executable, "-X", "importtime", "-m", "ikaros_py.cli", "run", args.graph,
                          "--ticks", "1", "-q"], cwd=ROOT, capture_output=True, text=True).stderr
    rows = []
    for line in out.splitlines():
        if line.startswith("import time:") and "|" in line:
            _, cum, name = line.split("|")
            if cum.strip().isdigit() and len(name) - len(name.lstrip()) == 1:     # top level
                rows.append((int(cum), name.strip()))
    print("  slowest top-level imports (cumulative ms):",
          ", ".join(f"{n} {c / 1000:.0f}" for c, n in sorted(rows, reverse=True)[:8]))


if __name__ == "__main__":
    main()
