"""Recording: streaming to disk, determinism, and what survives a failure."""
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from ikaros_py import RunError, Runtime, load_graph, load_recording
from ikaros_py.recording import RecordingWriter


def test_recording_round_trip_with_shapes_and_meta(write, tmp_path, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          ramp:  {{class: Counter}}
          pairs: {{class: Pairs, params: {{n: 2}}}}
        record: [ramp.y, "pair*"]
    """)
    rt = Runtime(load_graph(g), seed=3)
    rt.run(50, record=tmp_path / "rec")
    rec = load_recording(tmp_path / "rec")
    assert set(rec) == {"ramp.y", "pairs.y"}
    assert rec["ramp.y"].shape == (50,) and rec["pairs.y"].shape == (50, 2, 2)
    np.testing.assert_array_equal(rec["ramp.y"], np.arange(50))
    np.testing.assert_array_equal(rec["pairs.y"][:, 0, 0], np.arange(50))
    assert rec.meta["status"] == "complete" and rec.meta["ticks_recorded"] == 50
    assert rec.meta["seed"] == 3 and rec.meta["params"]["pairs"]["n"] == 2
    assert rec.meta["sources"][str(g)] and "numpy" in rec.meta["versions"]


def test_same_seed_gives_an_identical_recording(write, tmp_path, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          w: {{class: RandomWalk}}
          n: {{class: Noise, params: {{size: 3}}}}
        record: ["*"]
    """)
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        Runtime(load_graph(g), seed=seed).run(100, record=tmp_path / name)
    a, b, c = (load_recording(tmp_path / n) for n in "abc")
    for key in a:
        assert a[key].tobytes() == b[key].tobytes()
        assert a[key].tobytes() != c[key].tobytes()


def test_recording_survives_a_module_that_raises(write, tmp_path, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          f: {{class: FailAt, params: {{at: 700}}}}
        record: [f.y]
    """)
    rt = Runtime(load_graph(g))
    with pytest.raises(RunError, match=r"module 'f' \(FailAt\) raised at tick 700: ValueError: boom") as e:
        rt.run(2000, record=tmp_path / "rec")
    assert e.value.instance == "f" and e.value.tick == 700
    rec = load_recording(tmp_path / "rec")
    assert rec.ticks == 700
    np.testing.assert_array_equal(rec["f.y"][:, 0], np.arange(700))
    assert rec.meta["status"] == "incomplete" and "boom" in rec.meta["reason"]


def test_memory_stays_flat_chunks_are_bounded(tmp_path):
    src = np.zeros((100, 100))
    w = RecordingWriter(tmp_path / "r", {"big": src}, {})
    assert w._buffers[0].nbytes <= 4 << 20       # one chunk, whatever the run length
    for t in range(1000):
        src[...] = t
        w.capture()
    w.close()
    rec = load_recording(tmp_path / "r")
    assert rec.ticks == 1000 and rec["big"][999, 5, 5] == 999


def _sigint_as_default():
    """preexec_fn of a child this test sends SIGINT to: a suite started in the background of a
    shell without job control ignores SIGINT, the child would inherit that, and a CLI respects an
    ignored SIGINT (as it should), so it would never see the signal."""
    import signal as _signal
    _signal.signal(_signal.SIGINT, _signal.SIG_DFL)


def start_ramp(write, tmp_path, tick_duration, wait):
    """A realtime CLI run recording a ramp, in a subprocess; returns it once it has recorded
    for `wait` seconds after its first flush."""
    g = write("g.yaml", f"""
        tick_duration: {tick_duration}
        modules:
          ramp: {{class: Counter}}
        record: [ramp.y]
    """)
    out = tmp_path / "rec"
    proc = subprocess.Popen([sys.executable, "-m", "ikaros_py.cli", "run", str(g), "--ticks", "100000000",
                             "--realtime", "-q", "--record", str(out)], stderr=subprocess.PIPE, text=True,
                            preexec_fn=_sigint_as_default)
    deadline = time.time() + 20
    while time.time() < deadline and not (out / "meta.json").exists():
        time.sleep(0.05)
    time.sleep(wait)
    return proc, out


def test_a_killed_run_loads_up_to_its_last_flushed_tick(write, tmp_path):
    # realtime at 500 ticks/s for 2.5 s: more than one time-based flush (every 1 s)
    proc, out = start_ramp(write, tmp_path, 0.002, 2.5)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    rec = load_recording(out)
    assert rec.meta["status"] == "running"       # never closed: killed
    assert rec.ticks > 100
    np.testing.assert_array_equal(rec["ramp.y"], np.arange(rec.ticks))


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_stops_cleanly_with_a_flushed_recording(write, tmp_path, sig, code):
    proc, out = start_ramp(write, tmp_path, 0.01, 0.5)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=20)
    name = signal.Signals(sig).name
    assert proc.returncode == code, err
    assert "Traceback" not in err and name in err
    rec = load_recording(out)
    assert rec.meta["status"] == "incomplete" and rec.meta["reason"] == f"stopped by {name}" and rec.ticks > 0
    np.testing.assert_array_equal(rec["ramp.y"], np.arange(rec.ticks))
    assert rec.meta["ticks_run"] == rec.ticks
