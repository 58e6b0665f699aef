"""Regenerate and print the numbers README.md quotes from runs of the shipped graphs and specs.

    python docs/numbers.py                 # the README's numbers: ~10 runs of the car, 120 of the robots
    python docs/numbers.py --quick         # a trimmed check that the script works (seconds; tests run it)

Prints, at the commit it ran on:
- Fig. 3 (``experiments/fig3.yaml``: car_color.yaml, 1040 ticks, seed 0) per tunnel passage: lap,
  hidden ticks, certainty minimum and end, mean error while hidden, prediction travel, attention
  latency; and the same error for car_motion.yaml.
- the tracker comparison on car_uturn.yaml (``experiments/uturn.yaml``) and on the default oval
  with its straight tunnel;
- the table of "Reproducing the paper": per-lap error of fig6, fig7, fig8, fig9 (10 seeds, 4700
  ticks), mean ± sd over seeds at laps 1, 2, 10 and the mean over laps 2-10, as results.csv has
  it, with each sweep's wall time.

The claims over seeds (claims.md, beyond.md) have their own script:
``python -m ikaros_paper.claims experiments/claims.yaml``.  Benchmark numbers come from bench/.
Runs go into a temporary folder (or ``--out``); nothing is written in the checkout.
"""
from __future__ import annotations

import sys

# `python docs/numbers.py` puts docs/ first on sys.path, where this file would stand in for the
# standard library's `numbers` (numpy imports it): drop that entry before anything else loads.
if sys.path and sys.path[0] and __file__.startswith(sys.path[0]):
    del sys.path[0]

import argparse  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def commit() -> str:
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True).stdout.strip()
        return head + (" (with uncommitted changes)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def record(graph: str, ticks: int, out: Path, overrides=None, seed: int = 0):
    from ikaros_py import Runtime, load_graph, load_recording
    rt = Runtime(load_graph(str(ROOT / "graphs" / graph), overrides=overrides or {}), seed=seed)
    try:
        rt.run(ticks, record=str(out), progress=False)
    finally:
        rt.close()
    return load_recording(str(out))


def car(tmp: Path, ticks: int) -> None:
    from ikaros_paper import fig3
    for graph in ("car_color.yaml", "car_motion.yaml"):
        rec = record(graph, ticks, tmp / graph.replace(".yaml", ""))
        eps = fig3.numbers(rec)["episodes"]
        laps = int(np.asarray(rec["scene.lap"]).max()) + 1
        print(f"\n## Fig. 3: {graph}, {ticks} ticks, seed 0: {len(eps)} passages over {laps} laps")
        print("passage  lap  hidden  cert_min  cert_end  error_px  travel_px  latency  tunnel_px")
        for i, e in enumerate(eps):
            latency = "-" if e["attention_latency_ticks"] is None else e["attention_latency_ticks"]
            print(f"{i + 1:7d}  {e['lap']:3d}  {e['hidden_ticks']:6d}  {e['certainty_min']:8.3f}  "
                  f"{e['certainty_end']:8.2f}  {e['error_mean_px']:8.1f}  {e['prediction_travel_px']:9.0f}  "
                  f"{latency!s:>7}  {e['tunnel_length_px']:9.0f}")
        later = [e for e in eps if e["lap"] >= 2]
        first = [e for e in eps if e["lap"] == 1]
        if first:
            print(f"lap 1: certainty minimum {min(e['certainty_min'] for e in first):.3f}, "
                  f"mean error {np.mean([e['error_mean_px'] for e in first]):.1f} px")
        if later:
            print(f"lap 2 on ({len(later)} passages): certainty minimum {min(e['certainty_min'] for e in later):.3f}"
                  f"-{max(e['certainty_min'] for e in later):.3f}, at the exit "
                  f"{min(e['certainty_end'] for e in later):.2f}-{max(e['certainty_end'] for e in later):.2f}, "
                  f"mean error {np.mean([e['error_mean_px'] for e in later]):.1f} px, attention latency "
                  f"{sorted({e['attention_latency_ticks'] for e in later}, key=str)} ticks")


def trackers(tmp: Path, ticks: int) -> None:
    from ikaros_paper import tracker_comparison
    oval = {"scene.track": "null", "scene.tunnels": "[[0.07, 0.19]]"}
    for label, overrides in (("car_uturn.yaml", {}), ("car_uturn.yaml on the default oval", oval)):
        rec = record("car_uturn.yaml", ticks, tmp / f"uturn{len(overrides)}", overrides)
        result = tracker_comparison.numbers(rec)
        errors = ", ".join(f"{k} {v:.1f}" for k, v in result["mean_hidden_error_px"].items())
        print(f"\n## trackers: {label}, {ticks} ticks: mean error while hidden from lap {result['from_lap']} "
              f"({result['episodes']} passages), px: {errors}")


def sweeps(tmp: Path, seeds: int, ticks: int | None, workers: int, figures) -> None:
    import ikaros_py
    from ikaros_py.sweep import load_spec, run_sweep
    length = ticks or "the graph's own"
    print(f"\n## Reproducing the paper: {seeds} seeds, {length} ticks, {workers} workers; "
          "per-lap mean_error (m), mean ± sd over seeds")
    print("| figure | observer / condition | lap 1 | lap 2 | lap 10 | laps 2–10 |")
    print("|---|---|---|---|---|---|")
    took = {}
    for name in figures:
        spec = load_spec(ROOT / "experiments" / f"{name}.yaml", overrides={"seeds": str(seeds)})
        start = time.perf_counter()
        run_sweep(spec, str(tmp / name), workers=workers, ticks=ticks, progress=False, record=False)
        took[name] = time.perf_counter() - start
        rows = ikaros_py.load_results(str(tmp / name))
        for label, per_seed in _curves(name, rows).items():
            print(f"| {name} | {label} | " + " | ".join(_cell(per_seed, lap) for lap in (1, 2, 10))
                  + f" | {_later(per_seed)} |")
    print("sweep wall times: " + ", ".join(f"{k} {v:.0f} s" for k, v in took.items())
          + f" (total {sum(took.values()):.0f} s)")


def _curves(name: str, df) -> dict:
    """label -> {seed: {lap: error}}, chosen as the README's table says."""
    scouts = df[df.observer.str.startswith("scout")]
    if name == "fig6":
        groups = {o: scouts[scouts.observer == o] for o in sorted(scouts.observer.unique())}
    elif name == "fig7":
        s1 = scouts[scouts.observer == "scout1"]
        col = "scout1.visual_filter.fov"
        groups = {f"{v:g}°": s1[s1[col] == v] for v in sorted(s1[col].unique())}
    elif name == "fig8":
        groups = {f"openings {v}": scouts[scouts.variant == v] for v in df.variant.unique()}
    else:                                           # fig9: guard 0, the scouts of one variant, each pooling
        g0 = df[df.target == 0]
        first = df.variant.unique()[0]
        groups = {o: g0[(g0.variant == first) & (g0.observer == o)] for o in sorted(scouts.observer.unique())}
        groups.update({f"fusion {v}": g0[(g0.variant == v) & (g0.observer == "fusion")] for v in df.variant.unique()})
    out = {}
    for label, part in groups.items():
        per = part.groupby(["seed", "lap"]).mean_error.mean()
        out[label] = {s: per[s].to_dict() for s in per.index.get_level_values(0).unique()}
    return out


def _cell(per_seed: dict, lap: int) -> str:
    values = [laps[lap] for laps in per_seed.values() if lap in laps and np.isfinite(laps[lap])]
    if not values:
        return "-"
    sd = np.std(values, ddof=1) if len(values) > 1 else 0.0
    note = f" ({len(values)} seeds)" if len(values) != len(per_seed) else ""
    return f"{np.mean(values):.3f} ± {sd:.3f}{note}"


def _later(per_seed: dict) -> str:
    values = [np.nanmean([v for lap, v in laps.items() if 2 <= lap <= 10]) for laps in per_seed.values()
              if any(2 <= lap <= 10 for lap in laps)]
    return f"{np.mean(values):.3f}" if values else "-"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="a trimmed run (2 seeds, short runs, fig6 only)")
    p.add_argument("--workers", type=int, default=2, help="sweep runs at once (default 2)")
    p.add_argument("--out", help="keep the runs in this folder (default: a temporary one)")
    args = p.parse_args(argv)
    print(f"# numbers of README.md, measured at commit {commit()}")
    with tempfile.TemporaryDirectory() as scratch:
        tmp = Path(args.out) if args.out else Path(scratch)
        tmp.mkdir(parents=True, exist_ok=True)
        if args.quick:
            car(tmp, 600)
            trackers(tmp, 800)
            sweeps(tmp, 2, 1000, args.workers, ["fig6"])
        else:
            car(tmp, 1040)
            trackers(tmp, 1300)
            sweeps(tmp, 10, None, args.workers, ["fig6", "fig7", "fig8", "fig9"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
