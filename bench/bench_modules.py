"""Per-module speed against the baseline version, on the reference recordings' inputs.

    python bench/bench_modules.py [--repeats 5] [--baseline COMMIT] [--only CLASS]

For every instance in tests/modules/reference_recordings/*.npz, the module class as it is
now and as it was at the baseline commit (default: the last one before the speed
work; its source read with ``git show``, imported as a throw-away package) are each fed
the recorded inputs tick by tick; only the ``tick`` calls are timed.  Parameters and inputs the
baseline does not know (added since, e.g. VisualFilter's robots_occlude) are left out
for it, so it may do less work than today's version.  Both run in the same process, interleaved, best of
``--repeats``: the ratio baseline / now is what this benchmark reports (microseconds
depend on the machine and its load, printed too).  Needs the git history.
"""
from __future__ import annotations

import argparse
import importlib
import inspect
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
REFS = ROOT / "tests" / "modules" / "reference_recordings"
BASELINE = "16d7ac8df40a2fe728f3fa4768e295bcf3e41075"     # seeds added, nothing optimised yet


def baseline_class(cls, commit: str, cache: dict):
    """``cls`` as defined at ``commit``: its package directory extracted into a temporary
    package (with an empty ``__init__``, so that only what the module imports is loaded)."""
    src = Path(inspect.getsourcefile(cls)).resolve().relative_to(ROOT)
    tracked = subprocess.run(["git", "ls-tree", "-r", "--name-only", commit, "modules/"], cwd=ROOT,
                             capture_output=True, text=True, check=True).stdout.split()
    if str(src) not in tracked:          # moved since: the file of that name then
        src = Path(next(f for f in tracked if Path(f).name == src.name))
    pkg_dir = src.parent
    key = (commit, str(pkg_dir))
    if key not in cache:
        tmp = Path(tempfile.mkdtemp(prefix="baseline_"))
        name = f"_baseline_{len(cache)}"
        (tmp / name).mkdir()
        (tmp / name / "__init__.py").write_text("")
        files = subprocess.run(["git", "ls-tree", "--name-only", commit, f"{pkg_dir}/"], cwd=ROOT,
                               capture_output=True, text=True, check=True).stdout.split()
        for f in files:
            if f.endswith(".py") and not f.endswith("__init__.py"):
                text = subprocess.run(["git", "show", f"{commit}:{f}"], cwd=ROOT, capture_output=True,
                                      text=True, check=True).stdout
                (tmp / name / Path(f).name).write_text(text)
        sys.path.insert(0, str(tmp))
        cache[key] = name
    module = importlib.import_module(f"{cache[key]}.{src.stem}")
    return getattr(module, cls.__name__)


def time_instance(cls, entry, index, data) -> float:
    """Seconds per tick of one instance of ``cls`` fed its recorded inputs."""
    from ikaros_py.testing import ModuleHarness
    # inputs and parameters the baseline does not know (added since) are left out for it
    inputs = {port: data[key] for port, key in entry["inputs"].items() if port in cls.inputs}
    params = {k: v for k, v in entry["params"].items() if k in cls.parameters}
    h = ModuleHarness(cls, params=params, inputs={p: v[0] for p, v in inputs.items()},
                      seed=index["seed"], tick_duration=index["tick_duration"], name=entry["name"])
    h.step(**{p: v[0] for p, v in inputs.items()})        # first tick: rebinding check, caches
    tick, clock, spent = h.module.tick, time.perf_counter, 0.0
    for t in range(1, index["ticks"]):
        h.feed(**{p: v[t] for p, v in inputs.items()})
        t0 = clock()
        tick()
        spent += clock() - t0
    return spent / (index["ticks"] - 1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--baseline", default=BASELINE, help="commit to compare with (default: %(default).10s)")
    ap.add_argument("--only", metavar="CLASS", action="append", default=[],
                    help="time only this module class (repeatable; default: every class)")
    args = ap.parse_args(argv)
    from ikaros_py.plugins import Registry
    registry, cache = Registry(), {}
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for path in sorted(REFS.glob("*.npz")):
        data = np.load(path)
        index = json.loads(str(data["index"]))
        commit = args.baseline
        now, before = defaultdict(lambda: float("inf")), defaultdict(lambda: float("inf"))
        counts = defaultdict(int)
        for name, entry in index["instances"].items():
            if args.only and entry["class"] not in args.only:
                continue
            entry = {**entry, "name": name}
            cls = registry.get(entry["class"])
            old = baseline_class(cls, commit, cache)
            counts[entry["class"]] += 1
            for _ in range(args.repeats):
                now[name] = min(now[name], time_instance(cls, entry, index, data))
                before[name] = min(before[name], time_instance(old, entry, index, data))
        if not counts:
            continue
        print(f"{path.name} ({index['graph']}, {index['ticks']} ticks), baseline = commit {commit[:10]}")
        for cname in counts:
            names = [n for n, e in index["instances"].items() if e["class"] == cname]
            b = sum(before[n] for n in names) / len(names)
            n_ = sum(now[n] for n in names) / len(names)
            print(f"  {cname:18s} x{counts[cname]}: {b / n_:5.1f}x faster   ({b * 1e6:6.1f} -> {n_ * 1e6:5.1f} us "
                  "per instance and tick)")


if __name__ == "__main__":
    main()
