"""Redraw the README's screenshots of the live page (needs the dev extra and /usr/bin/chromium).

    python docs/screenshots.py            # writes docs/live_multi_agent.png and docs/live_car.png
    ikaros-py graph graphs/multi_agent.yaml -o docs/multi_agent.svg     # the diagram alone

Each graph is run as fast as possible up to an interesting tick (the car in the tunnel on
lap 2, as in Fig. 2; the scouts after some laps of learning), then in real time (the scouts
at 4x) for a while before the page opens: the server keeps the last 60 s of what the
views show, so the page's plots are full at once.  The page of multi_agent.yaml is
opened with scout1's group open in the diagram (``?expand=scout1``).
"""
from __future__ import annotations

import sys

# docs/ first on sys.path would let docs/numbers.py stand in for the standard library's `numbers`
if sys.path and sys.path[0] and __file__.startswith(sys.path[0]):
    del sys.path[0]

import os  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from playwright.sync_api import sync_playwright  # noqa: E402

from ikaros_py import Runtime, load_graph  # noqa: E402
from ikaros_py.view.bridge import LiveBridge  # noqa: E402
from ikaros_py.view.server import PageServer  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]
SHOTS = [("multi_agent.yaml", 1500, 16.0, 4.0, "?expand=scout1", "live_multi_agent.png"),
         ("car_color.yaml", 530, 7.4, 1.0, "", "live_car.png")]


def shoot(browser, graph, fast_until, watch_seconds, speed, query, out):
    rt = Runtime(load_graph(f"graphs/{graph}"), seed=0)       # relative: the page shows the path
    bridge = LiveBridge(rt, paused=False, realtime=False)
    server = PageServer(bridge, "127.0.0.1", 0).start()
    thread = threading.Thread(target=rt.run, kwargs={"controller": bridge}, daemon=True)
    thread.start()
    while rt.clock.tick < fast_until:
        time.sleep(0.01)
    bridge.speed = speed
    bridge.control({"action": "realtime", "on": True})
    time.sleep(watch_seconds)
    page = browser.new_page(viewport={"width": 1500, "height": 1000})
    page.goto(f"http://127.0.0.1:{server.port}/{query}")
    page.wait_for_selector("body[data-ready='true']")
    time.sleep(2.0)
    page.screenshot(path=str(ROOT / "docs" / out), full_page=True)
    print(f"wrote docs/{out} at tick {rt.clock.tick}")
    page.close()
    bridge.control({"action": "stop"})
    thread.join(10)
    server.close()
    rt.close()


def main():
    os.chdir(ROOT)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        for graph, fast_until, seconds, speed, query, out in SHOTS:
            shoot(browser, graph, fast_until, seconds, speed, query, out)
        browser.close()


if __name__ == "__main__":
    main()
