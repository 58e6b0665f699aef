"""AttentiveTracker's compiled batch (modules/attention/attentive_tracker_batch.py): the plain
tick's results bit for bit, on the check's generated inputs and on whole runs, through both of
its paths (the compiled steady state, and the plain code for a tracker with an event), through
a state file, and the same results without Numba."""
import inspect
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import Runtime, load_graph
from ikaros_py.batched import BatchedExecutor
from ikaros_py.checker import check_class
from ikaros_py.executor import SerialExecutor
from ikaros_py.modules.attention import attentive_tracker_batch as batch
from ikaros_py.modules.attention.attentive_tracker import AttentiveTracker

GRAPHS = Path(__file__).parents[2] / "graphs"
KERNEL_ARGS = list(inspect.signature(batch.steady_state).parameters)


def named(args) -> dict:
    """The kernel's arguments by name."""
    return dict(zip(KERNEL_ARGS, args))


@pytest.fixture
def few(monkeypatch):
    """Batch from 2 trackers (the default, 16, counts Numba's start-up): multi_agent's 4 batch."""
    monkeypatch.setattr(AttentiveTracker, "batch_min_instances", 2)


def test_numba_is_installed_where_the_tests_run():
    """dev includes the extra 'fast': the compiled path is the one tested here, not skipped."""
    assert batch.compiled_steady_state() is not None


def test_the_check_passes_and_catches_a_batch_that_differs(monkeypatch):
    report = check_class(AttentiveTracker)
    assert report.problems == [] and report.batch_checked == 32          # 2 x batch_min_instances
    kernel = batch.compiled_steady_state()

    def off_by_a_bit(*args):                 # the steady state's certainty one ulp up
        kernel(*args)
        a = named(args)
        plain = np.repeat(~a["special"], a["n"])
        a["cert_out"][plain] = np.nextafter(a["cert_out"][plain], 2.0)
    monkeypatch.setattr(batch, "_COMPILED", [off_by_a_bit])
    report = check_class(AttentiveTracker)
    assert report.problems and "batch_tick differs from tick: output 'certainty'" in report.problems[0]


def test_both_paths_run_in_a_swarm_and_give_the_plain_results(monkeypatch, lockstep):
    """16 scouts, 4 guards, 400 ticks: trackers in the compiled steady state predict hidden guards
    from learned associations, and trackers with an event run their plain code, in the same ticks."""
    kernel = batch.compiled_steady_state()
    seen = {"predicting": 0, "special": 0}

    def counting(*args):
        kernel(*args)
        a = named(args)
        plain = np.repeat(~a["special"], a["n"])
        seen["predicting"] += int(np.sum(plain & ~a["vis"] & a["ever_seen"] & (a["chosen"] >= 0)))
        seen["special"] += int(a["special"].sum())
    monkeypatch.setattr(batch, "_COMPILED", [counting])
    graph = load_graph(GRAPHS / "swarm.yaml", overrides={"scouts": "16", "guards": "4"})
    _, batched = lockstep(graph, 400)
    assert ("AttentiveTracker", [f"scout{i}.attentive_tracker" for i in range(1, 17)]) in batched.executor.batches
    assert seen["predicting"] > 1000 and seen["special"] > 50, seen


def test_a_state_loaded_into_a_running_batch_continues_as_the_plain_run(tmp_path, few):
    """The trackers' arrays live in the batch's block: a state file loads into them in place,
    also after the batch was planned, and the associations learned before go on predicting."""
    graph = load_graph(GRAPHS / "multi_agent.yaml")
    a = Runtime(graph, seed=3, executor=SerialExecutor)
    a.run(600)
    a.save_state(tmp_path / "s.npz")
    b = Runtime(graph, seed=3, executor=BatchedExecutor)
    b.run(50)                                           # planned: the block exists
    b.load_state(tmp_path / "s.npz")
    assert b.built.modules["scout1.attentive_tracker"].memory.size > 0
    assert "AttentiveTracker" in dict(b.executor.batches)
    for t in range(300):
        a.step()
        b.step()
        for name, arr in a.outputs.items():
            assert arr.tobytes() == b.outputs[name].tobytes(), (name, t)


def test_without_numba_the_trackers_tick_one_by_one_with_the_same_results(monkeypatch, few, lockstep):
    monkeypatch.setattr(batch, "_COMPILED", [None])
    graph = load_graph(GRAPHS / "swarm.yaml", overrides={"scouts": "8"})
    _, batched = lockstep(graph, 150)
    assert all(cls != "AttentiveTracker" for cls, _ in batched.executor.batches)


def test_trackers_with_other_settings_form_their_own_batches(monkeypatch, few, lockstep):
    """anticipate differs: two batches (4 and 4); a ninth alone with other settings ticks plainly."""
    sizes = []
    made = batch.AttentiveTrackerBatch.__init__

    def recording(self, instances, kernel=None):
        sizes.append(len(instances))
        made(self, instances, kernel)
    monkeypatch.setattr(batch.AttentiveTrackerBatch, "__init__", recording)
    overrides = {f"scout{i}.attentive_tracker.anticipate": "most_probable" for i in range(5, 9)}
    overrides["scout9.attentive_tracker.continue_certainty"] = "false"
    graph = load_graph(GRAPHS / "swarm.yaml", overrides={"scouts": "9", **overrides})
    lockstep(graph, 200)
    assert sizes == [4, 4]


@pytest.mark.parametrize("field", ["continue_certainty", "certainty_p"])
def test_the_paper_s_certainty_rules_batch_too(field, few, lockstep):
    overrides = {f"scout{i}.attentive_tracker.{field}": "false" for i in range(1, 5)}
    _, batched = lockstep(load_graph(GRAPHS / "multi_agent.yaml", overrides=overrides), 600)
    assert "AttentiveTracker" in dict(batched.executor.batches)
