"""``run --serve``: a run steered from the live page.

The page's server runs beside the tick loop, which a ``LiveBridge`` steers from between
batches; after the last tick the page stays up until Stop (from the page) or Ctrl-C.
"""
from __future__ import annotations

import sys

from .bridge import LiveBridge
from .server import PageServer


def run_served(rt, ticks, run: dict, *, paused: bool, speed, host: str, port: int, token) -> int:
    """Run ``rt`` for ``ticks`` (None: the graph's) under the page at ``host:port``; returns the
    ticks run.  ``run``: the other keyword arguments of ``Runtime.run`` (record, signals...);
    ``paused``: start paused; ``speed``: times real time (None: 1)."""
    bridge = LiveBridge(rt, paused=paused, realtime=True, speed=speed)
    server = PageServer(bridge, host, port, token)
    server.start()
    print(f"live page: {server.url}", flush=True)
    try:
        done = rt.run(ticks, controller=bridge, **run)
        ended = rt.clock.stop_reason or bridge.stop_reason or "all ticks run"
        bridge.finish(ended)
        if bridge.stop_reason is None:
            print(f"the run has ended ({ended}); the page stays up until Stop or Ctrl-C", file=sys.stderr, flush=True)
            try:
                bridge.wait_for_stop()
            except KeyboardInterrupt:
                pass
        return done
    finally:
        if not bridge.finished:
            bridge.finish("failed")
        server.close()
