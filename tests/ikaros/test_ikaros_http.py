"""Ikaros's HTTP routes, driven the way Ikaros's Python client (API/PythonClient/ikaros_client.py) drives
the Ikaros binary: start ``ikaros-py -wPORT model.ikg``, wait for /network, 100 steps, get, set, quit."""
import json
import math
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request

import pytest

MODEL = """<group name="ApiDemo" tick_duration="0.1">
   <module class="FunctionGenerator" name="Generator" type="0" amplitude="1.0" frequency="0.5" offset="0.0" />
   <module class="Constant" name="C" data="1, 2, 3" />
   <module class="Scale" name="S" factor="2" />
   <connection source="C.OUTPUT" target="S.INPUT" delay="0" />
</group>
"""


class Client:
    """Ours, written like Ikaros's IkarosClient (start, step, get, set, quit), on urllib."""

    def __init__(self, network_path, port, cwd):
        self.network_path, self.port, self.cwd = network_path, port, cwd
        self.base_url = f"http://127.0.0.1:{port}"
        self.process = None
        self.tick = self.time = None

    def request(self, endpoint):
        with urllib.request.urlopen(f"{self.base_url}{endpoint}", timeout=10) as response:
            return json.loads(response.read())

    def start(self):
        self.process = subprocess.Popen([sys.executable, "-m", "ikaros_py.cli", f"-w{self.port}",
                                         str(self.network_path)], cwd=self.cwd,
                                        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        deadline = time.time() + 30
        while time.time() < deadline:
            try:
                self.request("/network")
                return
            except (urllib.error.URLError, ConnectionError):
                if self.process.poll() is not None:
                    raise RuntimeError(self.process.stderr.read().decode()) from None
                time.sleep(0.1)
        raise RuntimeError("the HTTP server did not become ready")

    def step(self):
        data = self.request("/step")
        self.tick, self.time = data["tick"], data["time"]

    def get(self, path):
        return self.request(f"/json/{path}")["value"]

    def set(self, path, value, x=None, y=None):
        endpoint = f"/control/{path}?value={value}" + (f"&x={x}" if x is not None else "") + \
            (f"&y={y}" if y is not None else "")
        return self.request(endpoint)

    def quit(self):
        self.request("/quit")
        return self.process.wait(timeout=10)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def client(tmp_path):
    pytest.importorskip("starlette")
    pytest.importorskip("uvicorn")
    path = tmp_path / "demo.ikg"
    path.write_text(MODEL)
    c = Client(path, free_port(), tmp_path)
    c.start()
    yield c
    if c.process.poll() is None:
        c.process.kill()
        c.process.wait()


def test_ikaros_client_start_steps_get_set_quit(client):
    network = client.request("/network")
    assert {m["name"] for m in network["modules"]} == {"Generator", "C", "S"}
    assert client.request("/json/ApiDemo.Generator.OUTPUT")["value"] == [0.0]    # paused until asked
    samples = []
    for k in range(1, 101):
        client.step()
        assert client.tick == k and client.time == pytest.approx(0.1 * k)
        samples.append(client.get("ApiDemo.Generator.OUTPUT")[0])
    # Ikaros's FunctionGenerator: offset + amplitude * sin(frequency * t), t = tick * tick_duration
    assert samples == pytest.approx([math.sin(0.5 * 0.1 * k) for k in range(1, 101)], abs=1e-12)

    assert client.set("ApiDemo.Generator.amplitude", 2.5)["state"] == 2        # set between ticks, still paused
    assert client.get("ApiDemo.Generator.amplitude") == [[2.5]]
    client.step()
    assert client.get("Generator.OUTPUT")[0] == pytest.approx(2.5 * math.sin(0.5 * 0.1 * 101))

    client.set("ApiDemo.S.factor", -1)                                         # not a live parameter: set too
    client.set("ApiDemo.C.data", 10, x=1)                                       # one element of a matrix
    client.step()
    assert client.get("ApiDemo.C.data") == [1, 10, 3]
    assert client.get("ApiDemo.S.OUTPUT") == [-1, -10, -3]

    assert client.quit() == 0


def test_bad_requests_are_refused_and_play_pause_stop(client):
    with pytest.raises(urllib.error.HTTPError) as err:
        client.request("/json/ApiDemo.Nope.OUTPUT")
    assert err.value.code == 404
    with pytest.raises(urllib.error.HTTPError) as err:
        client.set("ApiDemo.Generator.amplitude", "loud")
    assert err.value.code == 400
    assert client.request("/play")["state"] == 3
    time.sleep(0.2)
    paused = client.request("/pause")
    assert paused["state"] == 2 and paused["tick"] > 0
    assert client.request("/realtime")["state"] == 4
    assert client.request("/stop")["state"] == 1
    assert client.process.poll() is None                    # stopped, still serving (as Ikaros's /stop)
    assert client.request("/network")["modules"]
    assert client.quit() == 0


def test_the_routes_exist_only_on_the_ikaros_command_line(tmp_path):
    pytest.importorskip("starlette")
    from ikaros_py import load_graph
    from ikaros_py.runtime import Runtime
    from ikaros_py.view.bridge import LiveBridge
    from ikaros_py.view.server import PageServer
    path = tmp_path / "demo.ikg"
    path.write_text(MODEL)
    rt = Runtime(load_graph(path))
    server = PageServer(LiveBridge(rt, paused=True), port=0).start()   # what `run --serve` starts
    try:
        for route in ("/step", "/quit", "/control/C.data?value=1", "/json/C.OUTPUT"):
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(f"http://127.0.0.1:{server.port}{route}", timeout=10)
            assert err.value.code == 404, route
    finally:
        server.close()
        rt.close()


def test_with_a_token_every_route_asks_for_it(tmp_path):
    """-aTOKEN (and any -B off loopback, which generates one): no route answers without the token."""
    pytest.importorskip("starlette")
    from ikaros_py import load_graph
    from ikaros_py.runtime import Runtime
    from ikaros_py.view.ikaros_routes import IkarosBridge, ikaros_routes
    from ikaros_py.view.server import PageServer
    path = tmp_path / "demo.ikg"
    path.write_text(MODEL)
    rt = Runtime(load_graph(path))
    bridge = IkarosBridge(rt, paused=True)
    server = PageServer(bridge, host="127.0.0.1", port=0, token="secret", extra_routes=ikaros_routes(bridge)).start()
    try:
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(f"http://127.0.0.1:{server.port}/network", timeout=10)
        assert err.value.code == 401
        with urllib.request.urlopen(f"http://127.0.0.1:{server.port}/network?token=secret", timeout=10) as r:
            assert r.status == 200
    finally:
        server.close()
        rt.close()
