"""EpistemicAction's compiled batch (modules/attention/epistemic_action_batch.py): the plain
tick's results and state bit for bit, through every mode, across a state file, and the same
results without Numba."""
import inspect
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import Runtime, load_graph
from ikaros_py.batched import BatchedExecutor
from ikaros_py.checker import check_class
from ikaros_py.executor import SerialExecutor
from ikaros_py.modules.attention import epistemic_action_batch as batch
from ikaros_py.modules.attention.epistemic_action import EpistemicAction, Mode

GRAPHS = Path(__file__).parents[2] / "graphs"
KERNEL_ARGS = list(inspect.signature(batch.epistemic_actions).parameters)


@pytest.fixture
def few(monkeypatch):
    """Batch from 2 instances (the default, 16, counts Numba's start-up): multi_agent's 4 batch."""
    monkeypatch.setattr(EpistemicAction, "batch_min_instances", 2)


def test_the_source_digest_is_the_compiled_helpers_source():
    """A change to the geometry the batch compiles in must update SOURCE_DIGEST (in the batch's
    file, which makes Numba drop its cached copy): the value to write is this one."""
    assert batch.source_digest() == batch.SOURCE_DIGEST, batch.source_digest()


def test_the_check_passes_and_catches_a_batch_that_differs(monkeypatch):
    report = check_class(EpistemicAction)
    assert report.problems == [] and report.batch_checked == 32          # 2 x batch_min_instances
    kernel = batch.compiled_epistemic_actions()

    def a_little_off(*args):                   # every direction one ulp further counter-clockwise
        kernel(*args)
        direction = dict(zip(KERNEL_ARGS, args))["direction"]
        direction[...] = np.nextafter(direction, 4.0)
    monkeypatch.setattr(batch, "_COMPILED", [a_little_off])
    report = check_class(EpistemicAction)
    assert report.problems and "batch_tick differs from tick: output 'target_direction'" in report.problems[0]


def test_every_mode_runs_in_the_batch_and_gives_the_plain_results(monkeypatch, few, lockstep):
    """multi_agent, 1200 ticks: the batched heads go through all six modes, bit for bit."""
    kernel = batch.compiled_epistemic_actions()
    modes = set()

    def recording(*args):
        kernel(*args)
        modes.update(dict(zip(KERNEL_ARGS, args))["mode"].tolist())
    monkeypatch.setattr(batch, "_COMPILED", [recording])
    _, batched = lockstep(load_graph(GRAPHS / "multi_agent.yaml"), 1200)
    assert ("EpistemicAction", [f"scout{i}.epistemic_action" for i in range(1, 5)]) in batched.executor.batches
    assert modes == {float(m) for m in Mode}, modes


def test_the_paper_s_rules_batch_too(few, lockstep):
    _, batched = lockstep(load_graph(GRAPHS / "multi_agent.yaml", overrides={"rules": "paper"}), 600)
    assert "EpistemicAction" in dict(batched.executor.batches)


def test_a_state_loaded_into_a_running_batch_continues_as_the_plain_run(tmp_path, few):
    graph = load_graph(GRAPHS / "multi_agent.yaml")
    a = Runtime(graph, seed=3, executor=SerialExecutor)
    a.run(700)
    a.save_state(tmp_path / "s.npz")
    b = Runtime(graph, seed=3, executor=BatchedExecutor)
    b.run(50)
    b.load_state(tmp_path / "s.npz")
    assert "EpistemicAction" in dict(b.executor.batches)
    for t in range(300):
        a.step()
        b.step()
        for name, arr in a.outputs.items():
            assert arr.tobytes() == b.outputs[name].tobytes(), (name, t)
    from ikaros_py import state
    for i in range(1, 5):
        name = f"scout{i}.epistemic_action"
        assert state.differences(a.built.modules[name], b.built.modules[name]) == [], name
    # the scalar state keeps its Python types (a state file stores 3, not 3.0)
    mod = b.built.modules["scout1.epistemic_action"]
    assert type(mod._explore_k) is int and type(mod._searching) is bool and type(mod._left.target) is int


def test_without_numba_the_heads_tick_one_by_one(monkeypatch, few, lockstep):
    monkeypatch.setattr(batch, "_COMPILED", [None])
    _, batched = lockstep(load_graph(GRAPHS / "multi_agent.yaml"), 100)
    assert all(cls != "EpistemicAction" for cls, _ in batched.executor.batches)
