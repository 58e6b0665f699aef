"""`ikaros-py view RUN_DIR` (the page's API over a recording), `plot signals`, `rec.time`."""
from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import Runtime, load_graph, load_recording
from ikaros_py.cli import main
from view_helpers import require_view_extra

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def recorded(tmp_path):
    from view_helpers import GRAPH
    graph = tmp_path / "g.yaml"
    graph.write_text(GRAPH)
    for name, gain in (("a", 1.0), ("b", 2.0)):
        rt = Runtime(load_graph(graph, overrides={"ramp.gain": gain}), seed=0)
        rt.run(50, record=tmp_path / "sweep" / name)
        rt.close()
    return tmp_path / "sweep"


def test_rec_time_is_seconds_per_recorded_tick(recorded):
    rec = load_recording(recorded / "a")
    assert rec.time.shape == (50,) and rec.time[0] == 0.0 and rec.time[-1] == pytest.approx(49 * 0.05)


def test_replay_api_seek_step_play_and_variants(recorded):
    require_view_extra()
    from view_helpers import call

    from ikaros_py.view.recording_view import ReplaySource
    from ikaros_py.view.server import PageServer
    source = ReplaySource(recorded)
    server = PageServer(source, "127.0.0.1", 0).start()
    base = f"http://127.0.0.1:{server.port}"
    try:
        _, state, _ = call(base, "/api/state")
        assert state["mode"] == "replay" and state["ticks"] == 50 and state["variants"] == ["a", "b"]
        assert state["tick"] == 0 and state["state"] == "paused"
        _, graph, _ = call(base, "/api/graph")
        assert "ramp" in {m["name"] for m in graph["modules"]} and set(graph["outputs"]) == \
            {"ramp.y", "noise.y", "picture.spot"}                     # what the recording holds
        assert [v["type"] for v in graph["views"]] == ["plot", "image", "table"]
        assert graph["views"][1]["available"] is False                  # the image was not recorded

        _, state, _ = call(base, "/api/control", {"action": "seek", "tick": 20})
        assert state["tick"] == 20
        _, out, _ = call(base, "/api/outputs?names=ramp.y,noise.y")
        rec = load_recording(recorded / "a")
        assert out["ramp.y"]["value"] == 20.0 and out["noise.y"]["value"] == rec["noise.y"][20].tolist()
        _, hist, _ = call(base, "/api/history?names=ramp.y,picture.spot&seconds=0.5")   # 0.5 s = 10 ticks
        assert hist["time"] == pytest.approx([t * 0.05 for t in range(10, 21)])
        assert hist["values"]["ramp.y"] == [[float(t)] for t in range(10, 21)]
        assert hist["values"]["picture.spot"][-1] == [20.0, 12.0]
        assert call(base, "/api/history?names=ramp.q&seconds=1")[0] == 404
        assert call(base, "/api/history?names=ramp.y&seconds=-1")[0] == 400
        assert call(base, "/api/control", {"action": "step"})[1]["tick"] == 21
        for bad in ({"action": "seek", "tick": 50}, {"action": "seek", "tick": "3"}, {"action": "open",
                    "variant": "../a"}, {"action": "play", "speed": -1}):
            assert call(base, "/api/control", bad)[0] == 400, bad
        assert call(base, "/api/params", {"ramp.gain": 2})[0] == 400    # a recording cannot change

        _, state, _ = call(base, "/api/control", {"action": "play", "speed": 20})   # 20x real time: 400 ticks/s
        time.sleep(0.05)
        assert call(base, "/api/state")[1]["tick"] > 21
        time.sleep(0.2)
        _, state, _ = call(base, "/api/state")
        assert state["tick"] == 49 and state["state"] == "paused"        # stops at the end

        _, state, _ = call(base, "/api/control", {"action": "open", "variant": "b"})
        assert state["variant"] == "b" and state["tick"] == 0
        call(base, "/api/control", {"action": "seek", "tick": 10})
        assert call(base, "/api/outputs?names=ramp.y")[1]["ramp.y"]["value"] == 20.0    # gain 2
        assert call(base, "/api/params")[1]["ramp.gain"]["value"] == 2.0
        assert call(base, "/api/control", {"action": "stop"})[1]["state"] == "stopped"
        assert source.stop_requested.is_set()
    finally:
        server.close()


def test_view_of_a_growing_recording_and_the_command(tmp_path, recorded):
    require_view_extra()
    from view_helpers import call
    meta_path = recorded / "a" / "meta.json"
    meta = json.loads(meta_path.read_text())
    meta["status"] = "running"                       # as if still being written
    meta_path.write_text(json.dumps(meta))
    proc = subprocess.Popen([sys.executable, "-m", "ikaros_py.cli", "view", recorded / "a", "--port", "0"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    base = line.split()[-1].rstrip("/")
    assert base.startswith("http://127.0.0.1:"), line + proc.stderr.read()
    assert call(base, "/api/state")[1]["ticks"] == 50
    with open(recorded / "a" / "0000_ramp.y.bin", "ab") as fh:   # ten more ticks arrive (every signal)
        fh.write(np.arange(50, 60, dtype=np.float64).tobytes())
    for f in sorted((recorded / "a").glob("*.bin"))[1:]:
        row = f.stat().st_size // 50
        with open(f, "ab") as fh:
            fh.write(b"\0" * row * 10)
    time.sleep(1.1)
    assert call(base, "/api/state")[1]["ticks"] == 60
    assert call(base, "/api/control", {"action": "stop"})[0] == 200
    assert proc.wait(10) == 0


def test_plot_signals(recorded, tmp_path, capsys):
    out = tmp_path / "s.png"
    assert main(["plot", "signals", str(recorded / "a"), "--signals", "ramp.y,noise.*", "--from", "0.5",
                 "--to", "1.5", "-o", str(out)]) == 0
    assert out.stat().st_size > 5000 and "2 signals" in capsys.readouterr().err
    import matplotlib.image
    assert matplotlib.image.imread(out).shape[0] > 300
    assert main(["plot", "signals", str(recorded / "a"), "--signals", "ramp.z", "-o", str(out)]) == 2
    assert "no recorded signal matches 'ramp.z'; did you mean 'ramp.y'?" in capsys.readouterr().err
    assert main(["plot", "signals", str(recorded / "a"), "--signals", "ramp.y", "--from", "9", "-o", str(out)]) == 2
    assert "spans 0..2.45 s" in capsys.readouterr().err
    assert main(["plot", "signals", str(recorded / "a"), "-o", str(out)]) == 2


def test_plot_signals_draws_the_recorded_values(recorded, tmp_path, monkeypatch):
    """The lines drawn are the recorded values against rec.time."""
    import matplotlib.axes
    drawn = []
    real = matplotlib.axes.Axes.plot
    monkeypatch.setattr(matplotlib.axes.Axes, "plot", lambda ax, x, y, **kw: drawn.append((x, y)) or real(ax, x, y, **kw))
    from ikaros_py.signal_plot import plot_signals
    rec = load_recording(recorded / "b")
    assert plot_signals(rec, ["ramp.y"], tmp_path / "r.png", t_from=1.0) == ["ramp.y"]
    (x, y), = drawn
    assert np.array_equal(x, rec.time[20:]) and np.array_equal(y, 2.0 * np.arange(20, 50))
