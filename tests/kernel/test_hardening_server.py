"""Who gets into the page's server, a slow tick and the server, and pacing at its edge
values.

Fault injection: clients that never finish their headers, bodies too large or too deep,
a tick held open by the test (``plugins/gated_tick.py``), options that must be refused
before anything is created.  No timed assertions: a request that would wait on the tick
would fail by its client timeout, not by a measured duration.
"""
from __future__ import annotations

import asyncio
import json
import os
import resource
import socket
import subprocess
import sys
import threading
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ikaros_py import Runtime, load_graph, load_recording
from ikaros_py.cli import main
from ikaros_py.errors import GraphError
from view_helpers import call, require_view_extra

PLUGINS = Path(__file__).parent / "plugins"
GATED = PLUGINS / "gated_tick.py"


def gated_graph(tmp_path, hold_at=-1, name="g.yaml", tick_duration=0.05):
    path = tmp_path / name
    path.write_text(f"tick_duration: {tick_duration}\nplugins: [{GATED}]\n"
                    f"modules:\n  g: {{class: GatedTick, params: {{hold_at: {hold_at}}}}}\nrecord: [g.y, g.other]\n")
    return path


def gate_of(run):
    """The gated plugin module of a served run (its GATE and ENTERED events)."""
    return sys.modules[type(run.rt.built.modules["g"]).__module__]


def recorded(tmp_path, ticks=20):
    rec = tmp_path / "rec"
    rt = Runtime(load_graph(gated_graph(tmp_path)), seed=0)
    rt.run(ticks, record=rec)
    rt.close()
    return rec


def start_view(rec, *extra, nofile=None):
    """`ikaros-py view REC --port 0` in its own process; (process, base URL)."""
    def limits():
        if nofile:
            resource.setrlimit(resource.RLIMIT_NOFILE, (nofile, resource.getrlimit(resource.RLIMIT_NOFILE)[1]))
    proc = subprocess.Popen([sys.executable, "-m", "ikaros_py.cli", "view", str(rec), "--port", "0", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=limits)
    line = proc.stdout.readline()
    if not line.startswith("replay page: "):
        proc.kill()
        raise AssertionError(f"no page: {line!r} {proc.stderr.read()}")
    return proc, line.split(": ", 1)[1].strip().rstrip("/")


# -- family 1: who gets in ---------------------------------------------------------------------
def test_an_empty_token_is_refused_before_anything_is_created(tmp_path, capsys):
    require_view_extra()
    rec = recorded(tmp_path)
    for host in ("0.0.0.0", "127.0.0.1"):
        assert main(["view", str(rec), "--host", host, "--token", ""]) == 2
        err = capsys.readouterr().err
        assert err.startswith("--token: an empty token would let anyone in") and err.count("\n") == 1
    out = tmp_path / "R"
    assert main(["run", str(gated_graph(tmp_path)), "--serve", "--host", "0.0.0.0", "--token", "  ",
                 "--record", str(out), "-q", "--ticks", "2"]) == 2
    assert "--token" in capsys.readouterr().err and not out.exists()
    from ikaros_py.view.server import PageServer
    with pytest.raises(GraphError, match="empty token"):
        PageServer(None, "0.0.0.0", 0, "")


def test_view_executes_no_code_and_shows_the_recorded_description(tmp_path):
    """The graph file is changed after recording (so loading it would differ) and its plugin
    writes a marker when imported: `view` must show the recorded wiring and import nothing."""
    require_view_extra()
    rec = recorded(tmp_path)
    meta = json.loads((rec / "meta.json").read_text())
    assert meta["description"]["modules"][0]["class"] == "GatedTick"
    gated_graph(tmp_path).write_text(f"plugins: [{GATED}]\nmodules:\n  other: {{class: GatedTick}}\n")
    marker = tmp_path / "imported.flag"
    script = ("import json, sys; from ikaros_py.view.recording_view import ReplaySource; s = ReplaySource(sys.argv[1]); "
              "print(json.dumps([s.graph(), s.params(), sorted(m for m in sys.modules if 'gated' in m)]))")
    out = subprocess.run([sys.executable, "-c", script, str(rec)], capture_output=True, text=True, check=True,
                         env=dict(os.environ, IKAROS_TEST_IMPORT_MARKER=str(marker)))
    graph, params, imported = json.loads(out.stdout)
    assert not marker.exists() and imported == []
    assert [(m["name"], m["class"]) for m in graph["modules"]] == [("g", "GatedTick")]
    assert set(graph["outputs"]) == {"g.y", "g.other"}
    assert params == {"g.gain": {"type": "float, live", "doc": "slope per tick", "choices": None, "min": None,
                                 "max": None, "value": 1.0}}


def test_1100_clients_that_never_finish_their_headers_do_not_silence_the_server(tmp_path):
    require_view_extra()
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if hard != resource.RLIM_INFINITY and hard < 1300:
        pytest.skip("needs 1,300 file descriptors for the clients")
    resource.setrlimit(resource.RLIMIT_NOFILE, (max(soft, 1300), hard))
    rec = recorded(tmp_path)
    proc, base = start_view(rec, nofile=1024)        # the server keeps the usual limit
    host, port = base.split("//")[1].split(":")
    socks = []
    try:
        for _ in range(1100):
            s = socket.create_connection((host, int(port)), timeout=10)
            s.sendall(b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")    # never finished
            socks.append(s)
        status, state, _ = call(base, "/api/state")
        assert status == 200 and state["mode"] == "replay"
        assert call(base, "/api/control", {"action": "stop"})[0] == 200
        assert proc.wait(timeout=30) == 0
    finally:
        for s in socks:
            s.close()
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        resource.setrlimit(resource.RLIMIT_NOFILE, (soft, hard))


def test_headers_not_finished_in_time_close_the_connection(tmp_path, monkeypatch):
    require_view_extra()
    from ikaros_py.view import server as srv
    from ikaros_py.view.recording_view import ReplaySource
    monkeypatch.setattr(srv, "HEADER_SECONDS", 0.2)
    page = srv.PageServer(ReplaySource(recorded(tmp_path)), "127.0.0.1", 0).start()
    try:
        with socket.create_connection(("127.0.0.1", page.port), timeout=20) as s:
            s.sendall(b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            assert s.recv(1024) == b""              # closed by the server (a timeout would raise here)
        with socket.create_connection(("127.0.0.1", page.port), timeout=20) as s:   # a finished request is served
            s.sendall(b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
            assert s.recv(1024).startswith(b"HTTP/1.1 200")
    finally:
        page.close()


def test_bodies_are_bounded_and_refused_early(tmp_path):
    require_view_extra()
    from ikaros_py.view import app
    from ikaros_py.view.recording_view import ReplaySource
    from ikaros_py.view.server import PageServer
    page = PageServer(ReplaySource(recorded(tmp_path)), "127.0.0.1", 0).start()
    base = f"http://127.0.0.1:{page.port}"
    try:
        with socket.create_connection(("127.0.0.1", page.port), timeout=20) as s:    # 256 MB announced, none sent
            s.sendall(b"POST /api/control HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                      b"Content-Length: 268435456\r\n\r\n")
            assert s.recv(4096).startswith(b"HTTP/1.1 413")
        deep = "[" * 100_000 + "]" * 100_000
        for body, words in ((deep, "nests 100000 levels"), ('{"action": ' + "9" * 5000 + "}", "5000 characters"),
                            ('{"action": NaN}', "NaN is not JSON"), ("{", "not valid JSON")):
            req = urllib.request.Request(base + "/api/params", data=body.encode(),
                                         headers={"Content-Type": "application/json"})
            try:
                urllib.request.urlopen(req, timeout=20)
                raise AssertionError("accepted")
            except urllib.error.HTTPError as exc:
                assert exc.code == 400 and words in json.loads(exc.read())["error"], body[:40]
    finally:
        page.close()

    # a chunked body (no Content-Length) is counted while it arrives: refused after MAX_BODY, not read whole
    pulled = []

    async def endless():
        pulled.append(64 * 1024)
        return {"type": "http.request", "body": b" " * (64 * 1024), "more_body": True}
    sent = []

    async def send(message):
        sent.append(message)

    async def reached(scope, receive, send):
        raise AssertionError("the route must not run")
    scope = {"type": "http", "method": "POST", "headers": [(b"content-type", b"application/json")]}
    asyncio.run(app._BodyLimit(reached)(scope, endless, send))
    assert sent[0]["status"] == 413 and sum(pulled) <= app.MAX_BODY + 64 * 1024


@settings(max_examples=200, deadline=None)
@given(st.one_of(st.binary(max_size=300), st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False), st.text(max_size=5)),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=3), inner, max_size=3),
    max_leaves=30).map(lambda v: json.dumps(v).encode())))
def test_parse_json_answers_a_value_or_a_bad_body_for_any_bytes(raw):
    from ikaros_py.view.app import BadBody, parse_json
    try:
        value = parse_json(raw)
    except BadBody as exc:
        assert str(exc)
    else:
        assert json.loads(raw) == value


# -- family 2: a slow tick and the server ------------------------------------------------------
def test_reads_never_wait_on_a_slow_tick_and_an_edit_not_taken_is_not_applied(tmp_path, monkeypatch):
    require_view_extra()
    from view_helpers import ServedRun

    from ikaros_py.view import app, bridge
    monkeypatch.setattr(app, "OUTPUT_WAIT", 0.2)
    monkeypatch.setattr(bridge, "REQUEST_TIMEOUT", 0.3)
    run = ServedRun(gated_graph(tmp_path, hold_at=3), ticks=6, record=tmp_path / "rec", paused=False)
    gate = gate_of(run)
    try:
        assert gate.ENTERED.wait(30)                       # tick 3 is running, held open by the test
        paths = ["/api/outputs?names=g.other"] * 24 + ["/api/image/g.other.png"] * 8 + ["/api/state"] * 8 + \
            ["/api/params"] * 4 + ["/api/graph"] * 4
        with ThreadPoolExecutor(len(paths)) as pool:
            answers = list(pool.map(lambda p: call(run.base, p), paths))
        assert not gate.GATE.is_set()                      # every answer came while the tick was held
        statuses = {p: {a[0] for a, q in zip(answers, paths) if q == p} for p in set(paths)}
        assert statuses["/api/outputs?names=g.other"] <= {200, 503}     # it exists: never 404
        assert statuses["/api/state"] == {200} and statuses["/api/params"] == {200}
        assert {a[1]["tick"] for a, p in zip(answers, paths) if p == "/api/state"} == {3}
        status, body, _ = call(run.base, "/api/params", {"g.gain": 5.0})        # not taken in time: withdrawn
        assert status == 400 and "not applied" in body["error"]
        gate.GATE.set()
        run._thread.join(30)                               # the run ends by itself after its 6 ticks
    finally:
        gate.GATE.set()
        run.close()
    rec = load_recording(tmp_path / "rec")
    assert "param_changes" not in rec.meta and rec["g.y"].tolist() == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]


def test_an_edit_pending_when_the_run_stops_is_refused_not_logged(tmp_path):
    require_view_extra()
    from view_helpers import ServedRun
    run = ServedRun(gated_graph(tmp_path, hold_at=2), ticks=10, record=tmp_path / "rec", paused=False)
    gate = gate_of(run)
    answer = {}
    try:
        assert gate.ENTERED.wait(30)
        editor = threading.Thread(target=lambda: answer.update(r=call(run.base, "/api/params", {"g.gain": 3.0})))
        editor.start()
        for _ in range(3000):                              # until the edit is queued for the loop
            if run.bridge._edits:
                break
            threading.Event().wait(0.01)
        assert run.bridge._edits
        assert call(run.base, "/api/control", {"action": "stop"})[0] == 200
        gate.GATE.set()
        editor.join(30)
    finally:
        gate.GATE.set()
        run.close()
    status, body, _ = answer["r"]
    assert status == 400 and "not applied" in body["error"]
    rec = load_recording(tmp_path / "rec")
    assert rec.meta["status"] == "stopped" and "param_changes" not in rec.meta
    assert rec["g.y"].tolist() == [0.0, 1.0, 2.0]


def test_an_edit_answered_200_is_logged_at_the_tick_that_runs_with_it(tmp_path):
    require_view_extra()
    from view_helpers import ServedRun
    run = ServedRun(gated_graph(tmp_path), ticks=10, record=tmp_path / "rec", paused=True)
    try:
        call(run.base, "/api/control", {"action": "step"})
        status, body, _ = call(run.base, "/api/params", {"g.gain": 3.0})
        assert status == 200 and body["tick"] == 1
        call(run.base, "/api/control", {"action": "step"})
    finally:
        run.close()
    rec = load_recording(tmp_path / "rec")
    assert rec.meta["param_changes"] == [{"tick": 1, "values": {"g.gain": 3.0}}]
    assert rec["g.y"].tolist() == [0.0, 3.0]


# -- family 6: pacing edge values --------------------------------------------------------------
@pytest.mark.parametrize("args, where", [
    (["--speed", "1e-300"], "--speed"), (["--realtime", "--set", "tick_duration=1e308"], "--realtime"),
    (["--serve", "--speed", "0"], "--speed"), (["--serve", "--speed", "1e-300"], "--speed"),
    (["--serve", "--set", "tick_duration=1e308"], "--serve"), (["--serve", "--port", "70000"], "--port")])
def test_pacing_and_page_options_are_checked_before_anything_is_created(tmp_path, capsys, args, where):
    out = tmp_path / "R"
    assert main(["run", str(gated_graph(tmp_path)), "--ticks", "2", "-q", "--record", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{where}: ") and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=1e-12, max_value=1e308), st.floats(min_value=1e-320, max_value=1e308))
def test_a_pacer_is_made_with_a_bounded_period_or_refused(tick_duration, speed):
    from ikaros_py.pacing import MAX_PERIOD, Pacer
    try:
        pacer = Pacer(tick_duration, speed)
    except GraphError as exc:
        assert exc.file == "--speed" and "cannot pace" in exc.message or "speed must be" in exc.message
    else:
        assert 0 <= pacer.period <= MAX_PERIOD


def test_an_edit_made_while_paused_at_the_tick_where_the_run_stops_is_not_logged(tmp_path):
    require_view_extra()
    from view_helpers import ServedRun
    run = ServedRun(gated_graph(tmp_path), ticks=10, record=tmp_path / "rec", paused=True)
    try:
        call(run.base, "/api/control", {"action": "step"})
        assert call(run.base, "/api/params", {"g.gain": 2.0})[0] == 200       # ran from tick 1
        call(run.base, "/api/control", {"action": "step"})
        assert call(run.base, "/api/params", {"g.gain": 4.0})[0] == 200       # tick 2 never runs
        call(run.base, "/api/control", {"action": "stop"})
    finally:
        run.close()
    rec = load_recording(tmp_path / "rec")
    assert rec.meta["param_changes"] == [{"tick": 1, "values": {"g.gain": 2.0}}]
    assert rec["g.y"].tolist() == [0.0, 2.0]
