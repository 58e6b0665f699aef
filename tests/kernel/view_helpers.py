"""Shared helpers of the live-page tests: a served run in a thread, HTTP calls."""
from __future__ import annotations

import json
import threading
import urllib.error
import urllib.request
from pathlib import Path

PLUGIN = Path(__file__).parent / "plugins" / "view_modules.py"


def require_view_extra():
    """Skip without starlette/uvicorn (the 'view' extra) on a developer machine; fail in CI."""
    import os

    import pytest
    try:
        import starlette  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("the 'view' extra is missing in CI (the dev extra installs it)")
        pytest.skip("needs the 'view' extra: pip install -e '.[view]'")

GRAPH = f"""
tick_duration: 0.05
plugins: [{PLUGIN}]
modules:
  ramp:    {{class: Ramp}}
  picture: {{class: Picture}}
  noise:   {{class: Noisy}}
record: [ramp.y, noise.y, picture.spot]
views:
  - {{type: plot, title: ramp, signals: [ramp.y]}}
  - type: image
    image: picture.image
    overlays: [{{output: picture.spot, marker: cross}}]
  - {{type: table, signals: ["noise.*"]}}
"""


def call(base, path, body=None, headers=None):
    """(status, parsed JSON or bytes, headers) of GET (body None) or POST JSON."""
    data = None if body is None else json.dumps(body).encode()
    hdrs = {"Content-Type": "application/json"} if body is not None else {}
    hdrs.update(headers or {})
    req = urllib.request.Request(base + path, data=data, headers=hdrs, method="GET" if body is None else "POST")
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            raw, status, rh = resp.read(), resp.status, resp.headers
    except urllib.error.HTTPError as exc:
        raw, status, rh = exc.read(), exc.code, exc.headers
    if rh.get("content-type", "").startswith("application/json"):
        return status, json.loads(raw), rh
    return status, raw, rh


class ServedRun:
    """A Runtime run with a LiveBridge in a background thread, and its PageServer."""

    def __init__(self, graph_path, ticks=None, record=None, paused=True, realtime=False, token=None,
                 overrides=None, speed=None):
        from ikaros_py import Runtime, load_graph
        from ikaros_py.view.bridge import LiveBridge
        from ikaros_py.view.server import PageServer
        self.rt = Runtime(load_graph(graph_path, overrides=overrides or {}), seed=0)
        self.bridge = LiveBridge(self.rt, paused=paused, realtime=realtime, speed=speed)
        self.server = PageServer(self.bridge, "127.0.0.1", 0, token).start()
        self.base = f"http://127.0.0.1:{self.server.port}"
        self.error = None
        self._thread = threading.Thread(target=self._run, args=(ticks, record), daemon=True)
        self._thread.start()

    def _run(self, ticks, record):
        try:
            self.rt.run(ticks, record=record, controller=self.bridge)
        except BaseException as exc:  # noqa: BLE001 - reported by close()
            self.error = exc
        finally:
            self.bridge.finish(self.bridge.stop_reason or "all ticks run")

    def close(self):
        if not self.bridge.finished:
            self.bridge.control({"action": "stop"})
        self._thread.join(timeout=10)
        self.server.close()
        self.rt.close()
        if self.error is not None:
            raise self.error
