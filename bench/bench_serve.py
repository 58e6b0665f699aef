"""Ticks per second of multi_agent.yaml served to a polling client vs no server (target >= 0.9).

    python bench/bench_serve.py [--ticks 2000] [--repeats 3] [--graph graphs/multi_agent.yaml]

Both runs record as `--record` does.  The served run is steered by the live page's bridge
(as fast as possible) while a client in another process (as a browser is) polls
``/api/state`` and every output of every view of the graph, plus its images, 10 times a
second.  Runs alternate (plain, served, served, plain, ...) and the best of each is kept, so
both see the same machine load; the ratio is served / plain (per pair too: on a loaded machine
the spread is wide).
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import tempfile
import time
import urllib.request
from pathlib import Path

from ikaros_py import Runtime, load_graph

ROOT = Path(__file__).resolve().parent.parent


def poll(base: str, names: list, images: list, stop, hz: float, counter):
    """The client: every view's outputs (and images) at ``hz``, until ``stop`` is set."""
    period = 1.0 / hz
    url = f"{base}/api/outputs?names={','.join(names)}"
    while not stop.is_set():
        t0 = time.perf_counter()
        for u in [f"{base}/api/state", url] + [f"{base}/api/image/{n}.jpg" for n in images]:
            with urllib.request.urlopen(u, timeout=10) as resp:
                body = resp.read()
            if u == url:
                json.loads(body)
        counter.value += 1
        time.sleep(max(0.0, period - (time.perf_counter() - t0)))


def plain(graph, ticks, out) -> float:
    rt = Runtime(load_graph(graph), seed=0)
    t0 = time.perf_counter()
    rt.run(ticks, record=out)
    dt = time.perf_counter() - t0
    rt.close()
    return ticks / dt


def served(graph, ticks, out, hz) -> tuple[float, int]:
    from ikaros_py.view.bridge import LiveBridge
    from ikaros_py.view.server import PageServer
    rt = Runtime(load_graph(graph), seed=0)
    bridge = LiveBridge(rt, paused=True, realtime=False)
    server = PageServer(bridge, "127.0.0.1", 0).start()
    base = f"http://127.0.0.1:{server.port}"
    desc = bridge.graph()
    names, images = set(), set()
    for view in desc["views"]:
        names.update(view.get("signals", []))
        for part in view.get("layers", []) + view.get("overlays", []):
            names.update(part.get("outputs", []))
        if view.get("image"):
            images.add(view["image"])
    stop, counter = mp.Event(), mp.Value("i", 0)
    client = mp.Process(target=poll, args=(base, sorted(names), sorted(images), stop, hz, counter), daemon=True)
    client.start()
    time.sleep(0.5)                          # the client is polling before the first tick
    bridge.control({"action": "play"})
    t0 = time.perf_counter()
    rt.run(ticks, record=out, controller=bridge)
    dt = time.perf_counter() - t0
    stop.set()
    client.join(5)
    server.close()
    rt.close()
    return ticks / dt, counter.value


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--graph", default=str(ROOT / "graphs" / "multi_agent.yaml"))
    ap.add_argument("--ticks", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--hz", type=float, default=10.0, help="client polls per second (default 10)")
    args = ap.parse_args(argv)
    plains, serveds, polls = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            order = ("plain", "served") if i % 2 == 0 else ("served", "plain")   # no order bias
            for which in order:
                if which == "plain":
                    plains.append(plain(args.graph, args.ticks, Path(tmp) / f"p{i}"))
                else:
                    rate, n = served(args.graph, args.ticks, Path(tmp) / f"s{i}", args.hz)
                    serveds.append(rate)
                    polls.append(n)
    best_plain, best_served = max(plains), max(serveds)
    pairs = sorted(s / p for s, p in zip(serveds, plains))
    print(f"{Path(args.graph).name}, {args.ticks} ticks, recording, best of {args.repeats}")
    print(f"  no server                    {best_plain:8.0f} ticks/s")
    print(f"  --serve, client at {args.hz:g} Hz   {best_served:8.0f} ticks/s   (client polls per run: {polls})")
    print(f"  ratio {best_served / best_plain:.3f} (best of each; target >= 0.9); "
          f"per pair: {', '.join(f'{r:.2f}' for r in pairs)} (median {pairs[len(pairs) // 2]:.2f})")


if __name__ == "__main__":
    main()
