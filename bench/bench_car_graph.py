"""Ticks per second of the car graphs with rendering (target: car_color >= 200 ticks/s).

    python bench/bench_car_graph.py [--ticks 1000]

Also times TrackScene alone (a graph of just the scene), the baseline in the same run,
so the share of rendering in the whole graph is visible.
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from timing import best_tick_rate

from ikaros_py import Runtime, load_graph

GRAPHS = Path(__file__).resolve().parent.parent / "graphs"


def rate(graph, ticks, repeats, **overrides):
    return best_tick_rate(lambda: Runtime(load_graph(graph, overrides=overrides)), ticks, repeats, warmup=20)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        scene_only = Path(tmp) / "scene_only.yaml"
        scene_only.write_text("modules:\n  scene: {class: TrackScene}\n")
        rows = [("TrackScene alone", rate(scene_only, args.ticks, args.repeats))]
    for name in ("car_color", "car_motion", "car_uturn"):
        rows.append((name, rate(GRAPHS / f"{name}.yaml", args.ticks, args.repeats)))
    print(f"640x480, {args.ticks} ticks, best of {args.repeats}")
    for name, r in rows:
        print(f"  {name:18s} {r:8.0f} ticks/s  {1000 / r:6.2f} ms/tick")
    print("  target: car_color >= 200 ticks/s")


if __name__ == "__main__":
    main()
