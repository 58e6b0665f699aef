"""A run's state: the kernel's part (clock, outputs, delay buffers and rings,
generators), declared module state, the file (data only, checked), the CLI flags, the
page's save_state, checkpoints and --resume after SIGKILL, and `check` catching
undeclared state."""
import json
import os
import signal
import subprocess
import sys
import threading
import time
import zipfile

import numpy as np
import pytest

from ikaros_py import Input, Module, Output, Parameter, Runtime, State, Transient, load_graph, load_recording
from ikaros_py.checker import check_class
from ikaros_py.cli import main


class Walk(Module):
    """A random walk with a step counter and a Python-float memory (rng, plain state)."""

    size = Parameter(default=3, min=1)
    y = Output(shape=("size",))
    steps = State(doc="steps taken")
    _last = State(doc="the last step's first element, a float")
    _log = State(doc="the first elements of the last few steps")
    _work = Transient(doc="scratch")

    def init(self):
        self.steps = 0
        self._last = 0.0
        self._log = []
        self._work = np.zeros(self.size)

    def tick(self):
        self.rng.standard_normal(out=self._work)
        self.y += self._work + 0.001 * self._last
        self._last = float(self._work[0])
        self._log = (self._log + [self._last])[-4:]
        self.steps += 1


class Mix(Module):
    """y = a + b (b delayed in the graph)."""

    a = Input()
    b = Input()
    y = Output(shape="a")

    def tick(self):
        np.add(self.a, self.b, out=self.y)


class Forgetful(Module):
    """Keeps a running sum in an attribute it does not declare."""

    x = Input(shape=(2,))
    y = Output(shape=(2,))

    def init(self):
        self._sum = 0.0

    def tick(self):
        self._sum += float(self.x[0])
        self.y[0] = self._sum


GRAPH = """
tick_duration: 0.1
ticks: 60
modules:
  walk: {class: Walk, params: {size: 3}}
  mix: {class: Mix}
connections:
  - {from: walk.y, to: mix.a}
  - {from: mix.y, to: mix.b, delay: 3}
record: [walk.y, mix.y]
"""


@pytest.fixture
def graph_file(tmp_path):
    plugin = tmp_path / "walk_plugin.py"
    plugin.write_text(open(__file__).read().split("GRAPH = ")[0])     # the classes above, as a plugin file
    path = tmp_path / "walk.yaml"
    path.write_text(f"plugins: [{plugin}]\n" + GRAPH)
    return path


def test_save_then_load_continues_bit_for_bit(graph_file, tmp_path):
    graph = load_graph(graph_file)
    a = Runtime(graph, seed=4)
    a.run(17)                                   # not a multiple of the ring's length (2)
    a.save_state(tmp_path / "s.npz")
    b = Runtime(graph, seed=4)
    b.load_state(tmp_path / "s.npz")
    assert b.clock.tick == 17 and b.built.modules["walk"].steps == 17
    assert b.built.modules["walk"]._log == a.built.modules["walk"]._log
    a.run(30)
    b.run(30)
    for name, arr in a.outputs.items():
        assert arr.tobytes() == b.outputs[name].tobytes(), name
    c = Runtime(graph, seed=4)                  # without the load: another run (the test can fail)
    c.run(30)
    assert c.outputs["mix.y"].tobytes() != a.outputs["mix.y"].tobytes()


def test_the_file_is_data_only(graph_file, tmp_path):
    rt = Runtime(load_graph(graph_file), seed=0)
    rt.run(5)
    rt.save_state(tmp_path / "s.npz")
    with zipfile.ZipFile(tmp_path / "s.npz") as zf:
        index = json.loads(zf.read("state.json"))
        assert all(n == "state.json" or n.endswith(".npy") for n in zf.namelist())
    assert index["tick"] == 5 and set(index["instances"]) == {"walk", "mix"}
    assert index["instances"]["walk"]["state"]["steps"] == 5
    assert index["instances"]["walk"]["rng"]["generator"]["bit_generator"] == "PCG64"
    assert index["graph_digest"] and "ikaros-py" in index["versions"]
    arrays = np.load(tmp_path / "s.npz", allow_pickle=False)       # plain arrays, no pickle
    assert arrays[index["instances"]["walk"]["outputs"]["y"]["array"]].shape == (3,)


def test_cli_save_then_load_continues_the_clock(graph_file, tmp_path):
    state = tmp_path / "s.npz"
    assert main(["run", str(graph_file), "-q", "--ticks", "20", "--save-state", str(state)]) == 0
    assert main(["run", str(graph_file), "-q", "--ticks", "15", "--load-state", str(state),
                 "--record", str(tmp_path / "b")]) == 0
    assert main(["run", str(graph_file), "-q", "--ticks", "35", "--record", str(tmp_path / "a")]) == 0
    a, b = load_recording(tmp_path / "a"), load_recording(tmp_path / "b")
    assert b.meta["start_tick"] == 20 and b.meta["loaded_state"]["tick"] == 20
    np.testing.assert_array_equal(b.time, a.time[20:])
    for sig in a:
        assert np.asarray(a[sig])[20:].tobytes() == np.asarray(b[sig]).tobytes()


def _edit(path, change):
    """Rewrite state.json inside the state file with change(index)."""
    with zipfile.ZipFile(path) as zf:
        members = {n: zf.read(n) for n in zf.namelist()}
    index = json.loads(members["state.json"])
    change(index)
    members["state.json"] = json.dumps(index).encode()
    with zipfile.ZipFile(path, "w") as zf:
        for n, data in members.items():
            zf.writestr(n, data)


def _bad(graph_file, state, tmp_path, capsys, *extra):
    out = tmp_path / "rec"
    code = main(["run", str(graph_file), "-q", "--ticks", "5", "--load-state", str(state), "--record", str(out),
                 *extra])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "Traceback" not in err, err
    assert not out.exists()                      # nothing ran, nothing was written
    return err


@pytest.mark.parametrize("damage, says", [
    (lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]), "truncated"),
    (lambda p: _edit(p, lambda ix: ix["instances"]["walk"]["state"].update(steps="seven")), "instance 'walk'"),
    (lambda p: _edit(p, lambda ix: ix["instances"]["walk"]["state"].update(_log={"dict": []})), "instance 'walk'"),
    (lambda p: _edit(p, lambda ix: ix["instances"].pop("mix")), "instance 'mix'"),
    (lambda p: _edit(p, lambda ix: ix["instances"]["walk"]["outputs"]["y"].update(shape=[4])), "instance 'walk'"),
    (lambda p: _edit(p, lambda ix: ix["instances"]["walk"]["rng"]["generator"]["state"].update(state="x")),
     "instance 'walk'"),
    (lambda p: _edit(p, lambda ix: ix.update(format_version=99)), "version"),
    # a state an older version of the class declared (a renamed attribute): named, at the instance
    (lambda p: _edit(p, lambda ix: ix["instances"]["walk"]["state"].update(_old={"dict": []})),
     "instance 'walk': the file has state '_old', which"),
])
def test_a_bad_state_file_is_bad_input(graph_file, tmp_path, capsys, damage, says):
    state = tmp_path / "s.npz"
    assert main(["run", str(graph_file), "-q", "--ticks", "8", "--save-state", str(state)]) == 0
    damage(state)
    err = _bad(graph_file, state, tmp_path, capsys)
    assert str(state) in err and says in err


def test_a_state_of_another_graph_is_bad_input(graph_file, tmp_path, capsys):
    state = tmp_path / "s.npz"
    assert main(["run", str(graph_file), "-q", "--ticks", "8", "--save-state", str(state)]) == 0
    err = _bad(graph_file, state, tmp_path, capsys, "--set", "walk.size=4")     # another shape
    assert "instance 'walk'" in err and "walk.yaml:" in err and str(state) in err
    other = tmp_path / "other.yaml"
    other.write_text(graph_file.read_text().replace("delay: 3", "delay: 2"))
    err = _bad(other, state, tmp_path, capsys)
    assert str(state) in err and "another graph" in err


def test_load_only_carries_chosen_instances_into_a_fresh_run(graph_file, tmp_path, capsys):
    graph = load_graph(graph_file)
    a = Runtime(graph, seed=1)
    a.run(12)
    a.save_state(tmp_path / "s.npz")
    b = Runtime(graph, seed=9)
    b.load_state(tmp_path / "s.npz", only=["wa*"])
    assert b.clock.tick == 0 and b.built.modules["walk"].steps == 12
    assert b["walk.y"].tobytes() == a["walk.y"].tobytes()
    assert not b["mix.y"].any()                  # the rest starts fresh
    code = main(["run", str(graph_file), "-q", "--load-state", str(tmp_path / "s.npz"), "--load-only", "nope*"])
    assert code == 2 and "nope*" in capsys.readouterr().err


def test_check_catches_undeclared_state():
    report = check_class(Forgetful)
    assert any("'_sum'" in p and "neither State" in p for p in report.problems)
    assert any("differs from an uninterrupted run" in p for p in report.problems)
    assert check_class(Walk).problems == []


def test_the_page_saves_the_state_into_the_record_directory(graph_file, tmp_path):
    from ikaros_py.view.bridge import LiveBridge
    rt = Runtime(load_graph(graph_file), seed=2)
    bridge = LiveBridge(rt, paused=True, realtime=False)
    runner = threading.Thread(target=rt.run, kwargs=dict(ticks=50, record=tmp_path / "rec", controller=bridge))
    runner.start()
    try:
        bridge.control({"action": "step"})
        bridge.control({"action": "step"})
        answer = bridge.control({"action": "save_state"})
    finally:
        bridge.control({"action": "stop"})
        runner.join(10)
    assert answer["saved"] == "state-000000002.npz"
    saved = tmp_path / "rec" / answer["saved"]
    fresh = Runtime(load_graph(graph_file), seed=2)
    fresh.load_state(saved)
    assert fresh.clock.tick == 2 and fresh.built.modules["walk"].steps == 2
    assert answer["saved"] in load_recording(tmp_path / "rec").meta["files"]


SLOW = """
import time
from ikaros_py import Module, Output
class Slow(Module):
    '''Sleeps 3 ms a tick (so that a test can kill the run in the middle); outputs nothing random.'''
    y = Output(shape=(1,))
    def tick(self):
        time.sleep(0.003)
"""


def test_a_run_killed_with_sigkill_resumes_to_the_uninterrupted_recording(graph_file, tmp_path):
    slow = tmp_path / "slow.py"
    slow.write_text(SLOW)
    graph = tmp_path / "slow_walk.yaml"
    graph.write_text(graph_file.read_text().replace("plugins: [", f"plugins: [{slow}, ").replace(
        "modules:\n", "modules:\n  slow: {class: Slow}\n"))
    cmd = [sys.executable, "-m", "ikaros_py.cli", "run", str(graph), "-q", "--ticks", "400", "--seed", "7",
           "--checkpoint-every", "50"]
    killed = tmp_path / "killed"
    proc = subprocess.Popen(cmd + ["--record", str(killed)])
    try:
        for _ in range(3000):                   # until the second checkpoint is there (bounded)
            if (killed / "checkpoint-000000100.npz").exists() or proc.poll() is not None:
                break
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run ended before it could be killed"
    assert load_recording(killed).meta["status"] == "running"      # as a kill leaves it
    assert main(["run", "--resume", str(killed), "-q"]) == 0
    assert subprocess.run(cmd + ["--record", str(tmp_path / "whole")]).returncode == 0
    a, b = load_recording(tmp_path / "whole"), load_recording(killed)
    assert b.meta["status"] == "complete" and b.ticks == a.ticks == 400 and b.meta["resumed"]
    for sig in a:
        assert np.asarray(a[sig]).tobytes() == np.asarray(b[sig]).tobytes(), sig
    assert len(list(killed.glob("checkpoint-*.npz"))) == 2                      # the last two kept
    assert main(["run", "--resume", str(killed), "-q"]) == 0                      # complete: nothing to do


def test_sweep_resume_continues_an_interrupted_run_from_its_checkpoint(graph_file, tmp_path):
    from ikaros_py.sweep import load_spec, run_sweep
    spec_file = tmp_path / "sweep.yaml"
    spec_file.write_text(f"graph: {graph_file.name}\nticks: 60\nvariants:\n  a: {{walk.size: 2}}\nseeds: [0, 1]\n")
    out = tmp_path / "out"
    spec = load_spec(spec_file)
    run_sweep(spec, out, workers=1, checkpoint_every=25)
    run = out / "a" / "seed1"
    whole = {s: np.asarray(v).tobytes() for s, v in load_recording(run).items()}
    # interrupt it after its checkpoint at 50: the index says stopped, the recording was running
    index = json.loads((out / "sweep.json").read_text())
    index["runs"]["a/seed1"] = {"status": "stopped"}
    (out / "sweep.json").write_text(json.dumps(index))
    meta = json.loads((run / "meta.json").read_text())
    meta.update(status="running", ticks_recorded=55)
    (run / "meta.json").write_text(json.dumps(meta))
    again = run_sweep(spec, out, workers=1, resume=True, checkpoint_every=25)
    assert again["runs"]["a/seed1"]["status"] == "complete" and again["runs"]["a/seed0"] == index["runs"]["a/seed0"]
    rec = load_recording(run)
    assert rec.meta["resumed"][0]["tick"] == 50 and rec.ticks == 60
    assert {s: np.asarray(v).tobytes() for s, v in rec.items()} == whole
