"""The live page's HTTP/JSON API against a real server on a free port."""
from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import io

import numpy as np
import pytest

from ikaros_py import load_recording
from view_helpers import GRAPH, ServedRun, call, require_view_extra


@pytest.fixture(autouse=True)
def _view_extra():
    require_view_extra()

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def served(tmp_path):
    graph = tmp_path / "g.yaml"
    graph.write_text(GRAPH)
    runs = []

    def start(**kw):
        run = ServedRun(graph, **kw)
        runs.append(run)
        return run
    yield start
    for run in runs:
        run.close()


def test_state_graph_outputs_step_play_pause_stop(served, tmp_path):
    run = served(record=tmp_path / "rec")
    base = run.base
    status, state, _ = call(base, "/api/state")
    assert status == 200 and state["tick"] == 0 and state["state"] == "paused"
    assert isinstance(state["ticks_per_s"], float)

    status, graph, _ = call(base, "/api/graph")
    assert {m["name"] for m in graph["modules"]} == {"ramp", "picture", "noise"}
    assert graph["outputs"]["picture.image"] == {"shape": [24, 32, 3], "dtype": "uint8"}
    kinds = [v["type"] for v in graph["views"]]
    assert kinds == ["plot", "image", "table"] and graph["views"][2]["signals"] == ["noise.y"]

    for expected in (1, 2, 3):                       # step: exactly one tick each
        status, state, _ = call(base, "/api/control", {"action": "step"})
        assert status == 200 and state["tick"] == expected and state["state"] == "paused"
    status, out, headers = call(base, "/api/outputs?names=ramp.y,picture.spot")
    assert out["ramp.y"] == {"shape": [], "dtype": "float64", "value": 2.0}   # ran ticks 0, 1, 2
    assert out["picture.spot"]["value"] == [2.0, 12.0] and headers["X-Ikaros-Tick"] == "3"

    status, png, headers = call(base, "/api/image/picture.image.png")
    from PIL import Image
    img = np.array(Image.open(io.BytesIO(png)))
    assert status == 200 and img.shape == (24, 32, 3) and img[0, 0, 0] == 2 and img[0, 0, 1] == 0   # red = tick 2
    status, jpg, headers = call(base, "/api/image/picture.image.jpg")
    assert status == 200 and headers["content-type"] == "image/jpeg" and jpg[:2] == b"\xff\xd8"

    call(base, "/api/control", {"action": "play"})
    time.sleep(0.3)
    _, s1, _ = call(base, "/api/state")
    assert s1["state"] == "running" and s1["tick"] > 3
    _, s2, _ = call(base, "/api/control", {"action": "pause"})
    time.sleep(0.2)
    _, s3, _ = call(base, "/api/state")
    assert s3["state"] == "paused" and s3["tick"] == call(base, "/api/state")[1]["tick"]  # nothing moves

    _, stopped, _ = call(base, "/api/control", {"action": "stop"})
    assert stopped["state"] == "stopped"
    run._thread.join(5)
    meta = json.loads((tmp_path / "rec" / "meta.json").read_text())
    assert meta["status"] == "stopped" and meta["reason"] == "stopped from the page"
    rec = load_recording(tmp_path / "rec")
    assert rec.ticks == meta["ticks_recorded"] == s3["tick"]           # complete up to that tick
    assert rec["ramp.y"][-1] == s3["tick"] - 1


def test_bad_requests(served):
    base = served().base
    assert call(base, "/api/outputs?names=ramp.nope")[0] == 404
    assert call(base, "/api/outputs")[0] == 400
    assert call(base, "/api/image/ramp.y.png")[0] == 400          # not an image
    assert call(base, "/api/image/picture.image.gif")[0] == 404
    assert call(base, "/api/control", {"action": "jump"})[0] == 400
    assert call(base, "/api/control", {"action": "seek", "tick": 3})[0] == 400   # only in view
    assert call(base, "/api/history?names=ramp.nope")[0] == 404                  # live runs keep history too
    assert call(base, "/api/history?names=ramp.y&seconds=-1")[0] == 400
    assert call(base, "/etc/passwd")[0] == 404 and call(base, "/static/../../pyproject.toml")[0] == 404
    status, body, _ = call(base, "/static/app.js")
    assert status == 200 and len(body) > 0
    # a POST that is not JSON (e.g. a form from another site) is refused
    import urllib.request
    req = urllib.request.Request(base + "/api/control", data=b'{"action": "stop"}', method="POST",
                                 headers={"Content-Type": "text/plain"})
    with pytest.raises(urllib.error.HTTPError) as err:
        urllib.request.urlopen(req, timeout=5)
    assert err.value.code == 400 and call(base, "/api/state")[1]["state"] == "paused"


def test_param_edit_reaches_the_module_and_bad_edit_changes_nothing(served, tmp_path):
    run = served(record=tmp_path / "rec")
    base = run.base
    ramp = run.rt.built.modules["ramp"]
    status, params, _ = call(base, "/api/params")
    assert set(params) == {"ramp.gain", "ramp.offset"} and params["ramp.gain"]["value"] == 1.0
    call(base, "/api/control", {"action": "step"})
    status, body, _ = call(base, "/api/params", {"ramp.gain": 3, "ramp.offset": "0.5"})   # text as --set takes it
    assert status == 200 and body["applied"] == {"ramp.gain": 3.0, "ramp.offset": 0.5}
    assert ramp.gain == 3.0 and ramp.derived == 6.0
    call(base, "/api/control", {"action": "step"})
    _, out, _ = call(base, "/api/outputs?names=ramp.y")
    assert out["ramp.y"]["value"] == 3.0 * 1 + 0.5          # tick 1 ran with the new values

    for bad, word in (({"ramp.gain": 500, "ramp.offset": 9}, "below"),       # refused by the module
                      ({"ramp.offset": 9, "ramp.gain": "abc"}, "expects a number"),
                      ({"ramp.limit": 5}, "cannot change while running"),
                      ({"ramp.gian": 5}, "did you mean 'ramp.gain'")):
        status, body, _ = call(base, "/api/params", bad)
        assert status == 400 and word in body["error"], body
        assert (ramp.gain, ramp.offset, ramp.derived, ramp.limit) == (3.0, 0.5, 6.0, 100.0)   # nothing changed
    call(base, "/api/control", {"action": "stop"})
    run._thread.join(5)
    meta = json.loads((tmp_path / "rec" / "meta.json").read_text())
    assert meta["param_changes"] == [{"tick": 1, "values": {"ramp.gain": 3.0, "ramp.offset": 0.5}}]


def test_live_parameters_of_the_paper_modules_take_effect():
    """fov, alpha, matching_radius and fusion.method are live and read at the next tick."""
    from ikaros_py import Runtime, load_graph
    from ikaros_py.live import live_parameters
    rt = Runtime(load_graph(ROOT / "graphs" / "multi_agent.yaml"), seed=0)
    live = live_parameters(rt.built)
    for name in ("scout1.visual_filter.fov", "scout1.attentive_tracker.alpha",
                 "scout1.attentive_tracker.matching_radius", "fusion.method"):
        assert name in live
    rt.run(200)
    weights_before = rt["fusion.weights"].copy()
    rt.set_params({"scout1.visual_filter.fov": 360, "scout1.attentive_tracker.matching_radius": 0.3,
                   "fusion.method": "best"})
    vf = rt.built.modules["scout1.visual_filter"]
    assert vf._half == pytest.approx(np.pi) and rt.built.modules["scout1.attentive_tracker"].memory.radius == 0.3
    rt.run(1)
    # fov 360: the field's two corners coincide; 'best' gives one scout all the weight
    assert np.allclose(rt["scout1.visual_filter.field"][1], rt["scout1.visual_filter.field"][2])
    assert not np.isin(weights_before, [0.0, 1.0]).all() and np.isin(rt["fusion.weights"], [0.0, 1.0]).all()
    with pytest.raises(Exception, match="must be in"):
        rt.set_params({"scout1.visual_filter.fov": 0})
    assert vf.fov == 360.0
    rt.close()


def test_token_is_required_when_given(served):
    run = served(token="s3cret")
    base = run.base
    assert call(base, "/api/state")[0] == 401
    assert call(base, "/")[0] == 401
    assert call(base, "/api/control", {"action": "stop"})[0] == 401 and not run.bridge._stop
    assert call(base, "/api/state", headers={"X-Ikaros-Token": "wrong"})[0] == 401
    assert call(base, "/api/state", headers={"X-Ikaros-Token": "s3cret"})[0] == 200
    assert call(base, "/api/state", headers={"Authorization": "Bearer s3cret"})[0] == 200
    status, _, headers = call(base, "/?token=s3cret")
    assert status == 200 and "ikaros_token=s3cret" in headers["set-cookie"]       # the page's own requests
    assert call(base, "/api/state", headers={"Cookie": "ikaros_token=s3cret"})[0] == 200


def test_other_hosts_get_a_generated_token():
    from ikaros_py.view.bridge import LiveBridge
    from ikaros_py.view.server import PageServer, is_loopback
    assert is_loopback("127.0.0.1") and is_loopback("::1") and not is_loopback("0.0.0.0")
    server = PageServer(LiveBridge.__new__(LiveBridge), "0.0.0.0", 0)
    try:
        assert server.token and len(server.token) >= 20 and f"?token={server.token}" in server.url
    finally:
        server.close()
    local = PageServer(LiveBridge.__new__(LiveBridge), "127.0.0.1", 0)
    assert local.token is None
    local.close()


def _cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "ikaros_py.cli", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT, **kw)


def _address(proc) -> str:
    line = proc.stdout.readline()
    match = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
    assert match, line + proc.stderr.read()
    return f"http://127.0.0.1:{match.group(1)}"


def test_serve_with_a_polling_client_records_the_same_bits(tmp_path):
    """The page changes nothing in the run: --serve and a client polling every view vs no server."""
    graph = tmp_path / "g.yaml"
    graph.write_text(GRAPH)
    plain = subprocess.run([sys.executable, "-m", "ikaros_py.cli", "run", graph, "--ticks", "1500",
                            "--record", tmp_path / "plain", "-q"], cwd=ROOT, capture_output=True, text=True)
    assert plain.returncode == 0, plain.stderr
    proc = _cli("run", graph, "--ticks", "1500", "--record", tmp_path / "served", "--serve", "--paused",
                "--port", "0", "-q")
    base = _address(proc)
    names = ",".join(call(base, "/api/graph")[1]["outputs"])

    def poll():
        assert call(base, f"/api/outputs?names={names}")[0] == 200
        assert call(base, "/api/image/picture.image.png")[0] == 200
    for _ in range(5):                    # while paused, stepping, then running flat out
        poll()
        call(base, "/api/control", {"action": "step"})
    call(base, "/api/control", {"action": "realtime", "on": False})
    call(base, "/api/control", {"action": "play"})
    while call(base, "/api/state")[1]["state"] != "stopped":
        poll()
    call(base, "/api/control", {"action": "stop"})
    assert proc.wait(10) == 0
    for f in sorted((tmp_path / "plain").glob("*.bin")):
        assert (tmp_path / "served" / f.name).read_bytes() == f.read_bytes(), f.name
    meta = json.loads((tmp_path / "served" / "meta.json").read_text())
    assert meta["status"] == "complete" and meta["ticks_recorded"] == 1500


def test_stop_from_the_page_ends_the_command_cleanly(tmp_path):
    proc = _cli("run", ROOT / "graphs" / "car_color.yaml", "--record", tmp_path / "car", "--serve", "--paused",
                "--port", "0", "-q")
    base = _address(proc)
    for _ in range(3):
        call(base, "/api/control", {"action": "step"})
    status, body, _ = call(base, "/api/params", {"attentive_tracker.alpha": 0.5})
    assert status == 200
    call(base, "/api/control", {"action": "step"})
    assert call(base, "/api/control", {"action": "stop"})[1]["state"] == "stopped"
    assert proc.wait(10) == 0, proc.stderr.read()
    rec = load_recording(tmp_path / "car")
    assert rec.ticks == 4 and rec.meta["status"] == "stopped"
    assert rec.meta["param_changes"] == [{"tick": 3, "values": {"attentive_tracker.alpha": 0.5}}]


def test_port_in_use_is_bad_input(tmp_path):
    import socket
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen(1)
        port = sock.getsockname()[1]
        proc = subprocess.run([sys.executable, "-m", "ikaros_py.cli", "run", ROOT / "graphs" / "car_color.yaml",
                               "--serve", "--port", str(port), "-q"], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 2 and f"cannot listen on 127.0.0.1:{port}" in proc.stderr
    assert "Traceback" not in proc.stderr
