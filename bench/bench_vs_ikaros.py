"""ikaros-py against the Ikaros 3 binary, side by side: us per module-tick of Constant -> Scale chains.

    python bench/bench_vs_ikaros.py [/path/to/ikaros] [--repeats 3] [--quick]

The binary: the argument, else $IKAROS_BIN, else /work/ikaros_ref/src/Bin/ikaros (build one
with ../shared/tools/build_ikaros.sh). Not run in CI: the numbers depend on the machine.

Each graph is one .ikg file, run by both: a Constant feeding a chain of Scales (factor 1),
n modules in all (10, 100, 1000), of 1 or 100x100 elements, every connection of delay 0 or 1.
ikaros-py is timed in-process around ``Runtime.run(T)`` (load and build excluded); Ikaros
by its batch command line ``ikaros -b -sT model.ikg``, as it starts by default and pinned
to one core (``taskset -c 0``: its worker thread otherwise hands each tick to another core),
with the start-up taken out by subtracting a run of 10 ticks; T is sized by a probe run to
about 2 s of ticking (0.3 s with ``--quick``). The full run takes ~10 minutes. The best of ``--repeats``
runs is kept, so that other load on a shared machine shows less.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEFAULT_BIN = Path("/work/ikaros_ref/src/Bin/ikaros")
SIZES = {"1": (1, 1), "100x100": (100, 100)}


def find_binary(given: str | None) -> Path | None:
    for candidate in (given, os.environ.get("IKAROS_BIN"), DEFAULT_BIN):
        if candidate and Path(candidate).is_file() and os.access(candidate, os.X_OK):
            return Path(candidate)
    return None


def chain_ikg(n: int, size: str, delay: int) -> str:
    rows, cols = SIZES[size]
    data = "1" if size == "1" else "; ".join([", ".join(["1"] * cols)] * rows)
    lines = ['<group name="Chain">', f'  <module class="Constant" name="M0" data="{data}" />']
    for i in range(1, n):
        lines.append(f'  <module class="Scale" name="M{i}" factor="1" />')
        lines.append(f'  <connection source="M{i - 1}.OUTPUT" target="M{i}.INPUT" delay="{delay}" />')
    lines.append("</group>")
    return "\n".join(lines) + "\n"


def ticks_for(n: int, size: str, quick: bool) -> int:
    """About 2e6 module-ticks for one element, 2e5 for 100x100 (a second or so in ikaros-py)."""
    budget = (2_000_000 if size == "1" else 200_000) // (10 if quick else 1)
    return max(20, budget // n)


def time_ikaros_py(path: Path, ticks: int, repeats: int) -> float:
    from ikaros_py import Runtime, load_graph
    best = float("inf")
    for _ in range(repeats):
        rt = Runtime(load_graph(path))
        rt.run(5)                               # warm-up: first-tick costs out of the timing
        t0 = time.perf_counter()
        rt.run(ticks)
        best = min(best, time.perf_counter() - t0)
        rt.close()
    return best / ticks


def time_ikaros(binary: Path, path: Path, repeats: int, pinned: bool, seconds: float) -> tuple[float, int]:
    """(s per tick, ticks timed): a probe run sizes the timed run to about ``seconds`` of ticking."""
    prefix = ["taskset", "-c", "0"] if pinned else []

    def run(t):
        t0 = time.perf_counter()
        proc = subprocess.run([*prefix, str(binary), "-b", f"-s{t}", str(path)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True, timeout=600)
        if proc.returncode != 0:
            raise RuntimeError(f"ikaros failed on {path.name}: {proc.stderr.strip()[-300:]}")
        return time.perf_counter() - t0

    few, probe = 10, 2000
    base = min(run(few) for _ in range(repeats))            # start-up and set-up
    while True:                                              # a probe long enough to stand out of start-up noise
        spent = run(probe) - base
        if spent > 0.1 or probe >= 1_000_000:
            break
        probe *= 10
    per_tick = max(spent, 1e-3) / (probe - few)
    ticks = int(min(max(seconds / per_tick, probe), 5_000_000))
    full = min(run(ticks) for _ in range(repeats))
    return max(full - base, 0.0) / (ticks - few), ticks


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("binary", nargs="?", help="the Ikaros binary (else $IKAROS_BIN, else /work/ikaros_ref)")
    ap.add_argument("--repeats", type=int, default=3, help="runs per measurement; the best is kept")
    ap.add_argument("--quick", action="store_true", help="a tenth of the ticks (a rough look)")
    ap.add_argument("--modules", type=int, nargs="+", default=[10, 100, 1000], help="chain lengths to time")
    ap.add_argument("--elements", nargs="+", choices=list(SIZES), default=list(SIZES), help="element counts")
    args = ap.parse_args(argv)
    binary = find_binary(args.binary)
    if binary is None:
        print("no Ikaros binary: give its path, set IKAROS_BIN, or build one (../shared/tools/build_ikaros.sh); "
              "timing ikaros-py only", file=sys.stderr)
    pin = shutil.which("taskset") is not None
    print(f"us per module-tick (best of {args.repeats}); Ikaros: {binary or '-'}; {os.cpu_count()} cores")
    head = f"{'modules':>7} {'elements':>8} {'delay':>5} {'ticks':>6} | {'ikaros-py':>9} {'Ikaros':>8} " \
           f"{'pinned':>8} | {'x Ikaros':>8} {'x pinned':>8}"
    print(head)
    print("-" * len(head))
    with tempfile.TemporaryDirectory() as tmp:
        for size in args.elements:
            for n in args.modules:
                for delay in (0, 1):
                    path = Path(tmp) / f"chain_{n}_{size}_{delay}.ikg"
                    path.write_text(chain_ikg(n, size, delay))
                    ticks = ticks_for(n, size, args.quick)
                    ours = time_ikaros_py(path, ticks, args.repeats) / n * 1e6
                    ik = pinned = float("nan")
                    if binary is not None:
                        seconds = 0.3 if args.quick else 2.0
                        ik = time_ikaros(binary, path, args.repeats, False, seconds)[0] / n * 1e6
                        if pin:
                            pinned = time_ikaros(binary, path, args.repeats, True, seconds)[0] / n * 1e6
                    print(f"{n:>7} {size:>8} {delay:>5} {ticks:>6} | {ours:>9.3f} {ik:>8.3f} {pinned:>8.3f} | "
                          f"{ours / ik if ik else float('nan'):>8.1f} {ours / pinned if pinned else float('nan'):>8.1f}",
                          flush=True)


if __name__ == "__main__":
    main()
