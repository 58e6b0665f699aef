"""Tracking capacity (issue 22, 5a): the error of four scouts against the number of guards.

    ikaros-py sweep experiments/capacity.yaml --no-recordings --out runs/capacity
    python -m ikaros_paper.capacity runs/capacity            # the Markdown table of beyond.md

Reads the sweep's ``results.csv`` (the ``multi_agent`` results function: one row per observer
x guard x lap, ``mean_error`` the README's per-lap error) and gives, per number of guards (the
variant ``guards_<n>``): the scouts' late error (laps 5-10, mean over the four scouts and every
guard, mean ± sd over seeds), the best and the worst scout, the pooled prediction, lap 1, and the
share of the lap's ticks at which a scout saw a given guard (its attention is shared out).
"""
from __future__ import annotations

import argparse
import sys

import numpy as np


def table(rows) -> list[dict]:
    """Per number of guards: the measures above (metres; ``seen`` a fraction), from results rows."""
    by_n: dict = {}
    for r in rows:
        n = int(str(r["variant"]).rsplit("_", 1)[-1])
        by_n.setdefault(n, []).append(r)
    out = []
    for n in sorted(by_n):
        rs = by_n[n]
        def mean_of(pred, rs=rs):
            v = [float(r["mean_error"]) for r in rs if pred(r) and r["mean_error"] not in (None, "")]
            return float(np.mean(v)) if v else float("nan")
        scout = [r for r in rs if str(r["observer"]).startswith("scout")]
        late = [r for r in scout if 5 <= int(r["lap"]) <= 10 and r["mean_error"] not in (None, "")]
        seeds = sorted({int(r["seed"]) for r in rs})
        per_seed = [np.mean([float(r["mean_error"]) for r in late if int(r["seed"]) == s]) for s in seeds]
        per_scout = {o: np.mean([float(r["mean_error"]) for r in late if r["observer"] == o])
                     for o in sorted({r["observer"] for r in late})}
        out.append({"guards": n, "seeds": len(seeds), "late": float(np.mean(per_seed)),
                    "late_sd": float(np.std(per_seed, ddof=1)) if len(seeds) > 1 else 0.0,
                    "best": min(per_scout.values()), "worst": max(per_scout.values()),
                    "fusion": mean_of(lambda r: r["observer"] == "fusion" and 5 <= int(r["lap"]) <= 10),
                    "lap1": mean_of(lambda r: str(r["observer"]).startswith("scout") and int(r["lap"]) == 1),
                    "seen": float(np.mean([float(r["seen_fraction"]) for r in scout]))})
    return out


def markdown(measures: list[dict]) -> str:
    lines = ["| guards | scouts, laps 5-10 (m) | best scout | worst scout | pooled | scouts, lap 1 | "
             "a guard in a scout's view |", "|---|---|---|---|---|---|---|"]
    for m in measures:
        lines.append(f"| {m['guards']} | {m['late']:.3f} ± {m['late_sd']:.3f} | {m['best']:.3f} | {m['worst']:.3f} | "
                     f"{m['fusion']:.3f} | {m['lap1']:.3f} | {100 * m['seen']:.0f}% |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ikaros_paper.capacity", description=__doc__.splitlines()[0])
    ap.add_argument("sweep", help="the sweep directory of experiments/capacity.yaml (its results.csv)")
    args = ap.parse_args(argv)
    from ikaros_py import GraphError
    from ikaros_py.sweep import read_results
    try:
        rows = read_results(args.sweep)
    except (GraphError, OSError) as e:
        print(f"{args.sweep}: {e}", file=sys.stderr)
        return 2
    print(markdown(table(rows)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
