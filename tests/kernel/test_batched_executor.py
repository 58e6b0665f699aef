"""BatchedExecutor: the same run as the serial executor, bit for bit, with the scouts'
VisualFilters and AttentiveTrackers ticked as batches."""
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import Runtime, load_graph
from ikaros_py.batched import BatchedExecutor, batching_wins, levels
from ikaros_py.errors import RunError
from ikaros_py.executor import SerialExecutor

GRAPHS = Path(__file__).parents[2] / "graphs"


@pytest.mark.parametrize("graph, overrides, ticks", [
    ("multi_agent.yaml", {}, 700),
    ("swarm.yaml", {"scouts": "8", "guards": "4"}, 500),
    ("multi_agent.yaml", {"scout2.visual_filter.robots_occlude": "false", "scout3.visual_filter.fov": "360",
                          "scout4.visual_filter.obstacles": "[]"}, 300),
])
def test_batched_runs_are_the_serial_runs(graph, overrides, ticks, monkeypatch, lockstep):
    from ikaros_py.modules.attention.attentive_tracker import AttentiveTracker
    from ikaros_py.modules.robots.visual_filter import VisualFilter
    monkeypatch.setattr(VisualFilter, "batch_min_instances", 2)      # batch even a few (default: 16)
    from ikaros_py.modules.attention.epistemic_action import EpistemicAction
    monkeypatch.setattr(AttentiveTracker, "batch_min_instances", 2)  # (default: 16)
    monkeypatch.setattr(EpistemicAction, "batch_min_instances", 2)
    _, rt = lockstep(load_graph(GRAPHS / graph, overrides=overrides), ticks)
    batches = dict((cls, names) for cls, names in rt.executor.batches)
    # every scout's filter in the batched call (scout4, with other obstacles, on its own inside it),
    # every tracker in the compiled one
    assert batches["VisualFilter"] == [n for n in rt.order if n.endswith(".visual_filter")]
    assert batches["AttentiveTracker"] == [n for n in rt.order if n.endswith(".attentive_tracker")]
    assert batches["EpistemicAction"] == [n for n in rt.order if n.endswith(".epistemic_action")]
    # and the scouts did see the guards (the comparison is not of empty outputs)
    seen = [rt[n].sum() for n in rt.outputs if n.endswith("visual_filter.certainties")]
    assert sum(seen) > 0


def test_a_live_fov_change_reaches_the_batch(monkeypatch):
    """fov is live: the batch reads each instance's field angle every tick, as tick does."""
    from ikaros_py.modules.robots.visual_filter import VisualFilter
    monkeypatch.setattr(VisualFilter, "batch_min_instances", 2)
    graph = load_graph(GRAPHS / "multi_agent.yaml")
    serial = Runtime(graph, seed=3, executor=SerialExecutor)
    batched = Runtime(graph, seed=3, executor=BatchedExecutor)
    for rt in (serial, batched):
        rt.run(200)
        rt.set_params({"scout1.visual_filter.fov": 360, "scout2.visual_filter.fov": 10})
    for t in range(200):
        serial.step()
        batched.step()
        for name, arr in serial.outputs.items():
            assert arr.tobytes() == batched.outputs[name].tobytes(), (name, t)
    assert batched.executor.batches[0] == ("VisualFilter", [f"scout{i}.visual_filter" for i in range(1, 5)])
    field = batched["scout1.visual_filter.field"]
    assert np.allclose(field[1], field[2])          # 360 degrees: both corners behind the scout


def test_levels_follow_the_delay_0_connections():
    rt = Runtime(load_graph(GRAPHS / "multi_agent.yaml"))
    lv = levels(rt.built)
    assert lv["sim"] == 0
    assert lv["scout1.visual_filter"] == lv["scout4.visual_filter"] == 1
    assert lv["scout1.attentive_tracker"] == 2 and lv["fusion"] > lv["scout1.attentive_tracker"]


def test_an_error_in_a_batch_names_its_instances(monkeypatch):
    from ikaros_py.modules.robots import visual_filter, visual_filter_batch
    monkeypatch.setattr(visual_filter.VisualFilter, "batch_min_instances", 2)
    rt = Runtime(load_graph(GRAPHS / "multi_agent.yaml"), executor=BatchedExecutor)

    def broken(self):
        raise ValueError("boom")
    monkeypatch.setattr(visual_filter_batch.VisualFilterBatch, "tick", broken)
    with pytest.raises(RunError, match=r"scout1.visual_filter, .*scout4.visual_filter \(VisualFilter, ticked as a "
                                       r"batch\) raised at tick 0: ValueError: boom"):
        rt.step()
    assert np.all(rt["scout1.visual_filter.certainties"] == 0)


def test_run_executor_batched_records_what_serial_records(tmp_path):
    from ikaros_py import load_recording
    from ikaros_py.cli import main
    for name in ("serial", "batched"):            # 40 scouts: the filters are batched by default
        assert main(["run", str(GRAPHS / "swarm.yaml"), "--ticks", "120", "-q", "--executor", name,
                     "--record", str(tmp_path / name)]) == 0
    a, b = load_recording(tmp_path / "serial"), load_recording(tmp_path / "batched")
    assert set(a) == set(b) and all(a[k].tobytes() == b[k].tobytes() for k in a)


COMPILED = ("ikaros_py.modules.robots.visual_filter:VisualFilter",
            "ikaros_py.modules.attention.attentive_tracker:AttentiveTracker",
            "ikaros_py.modules.attention.epistemic_action:EpistemicAction")


def _compiled_classes():
    import importlib
    return [getattr(importlib.import_module(m), c) for m, c in (s.split(":") for s in COMPILED)]


@pytest.fixture
def cold(monkeypatch):
    """As in a fresh process: the compiled batches not loaded (other tests of this session may have)."""
    for cls in _compiled_classes():
        monkeypatch.setattr(cls, "batch_ready", classmethod(lambda c: False))


def test_the_default_executor_batches_where_batching_wins_with_the_same_results(tmp_path, cold):
    """No flag: a class batches where it has at least its batch_min_instances on one level
    (VisualFilter, AttentiveTracker and EpistemicAction: 16): 4 scouts run serially, 16 and 40
    batch all three; each recording is the forced serial executor's, bit for bit."""
    from ikaros_py import load_recording
    from ikaros_py.cli import main
    from ikaros_py.modules.attention.attentive_tracker import AttentiveTracker
    from ikaros_py.modules.robots.visual_filter import VisualFilter
    from ikaros_py.modules.attention.epistemic_action import EpistemicAction
    assert AttentiveTracker.batch_min_instances == VisualFilter.batch_min_instances == \
        EpistemicAction.batch_min_instances == 16
    for scouts, wins_expected in (("4", []), ) + tuple(
            (n, [("VisualFilter", 1, int(n)), ("AttentiveTracker", 2, int(n)), ("EpistemicAction", 3, int(n))])
            for n in ("16", "40")):
        graph = load_graph(GRAPHS / "swarm.yaml", overrides={"scouts": scouts})
        rt = Runtime(graph)
        assert isinstance(rt.executor, BatchedExecutor) is bool(wins_expected), scouts
        assert sorted(batching_wins(rt.built)) == sorted(wins_expected), scouts
    # the command line's default is the same choice; --executor serial forces the reference
    ticks = "60"
    for name, flag in (("auto", []), ("serial", ["--executor", "serial"])):
        assert main(["run", str(GRAPHS / "swarm.yaml"), "--ticks", ticks, "-q", *flag, "--signals", "*",
                     "--record", str(tmp_path / name)]) == 0
    a, b = load_recording(tmp_path / "serial"), load_recording(tmp_path / "auto")
    assert set(a) == set(b) and all(a[k].tobytes() == b[k].tobytes() for k in a)
    seen = [a[k].sum() for k in a if k.endswith("visual_filter.certainties")]
    assert len(seen) == 40 and sum(seen) > 0


def test_forcing_an_executor_overrides_the_choice(cold):
    graph = load_graph(GRAPHS / "swarm.yaml")                # 40 scouts: the default batches
    assert type(Runtime(graph, executor=SerialExecutor).executor) is SerialExecutor
    small = load_graph(GRAPHS / "multi_agent.yaml")
    assert type(Runtime(small).executor) is SerialExecutor
    assert type(Runtime(small, executor=BatchedExecutor).executor) is BatchedExecutor


def test_tick_order_is_networkx_lexicographic_topological_order():
    """build.order_modules sorts without importing networkx: the same order on random DAGs."""
    import random

    import networkx as nx

    from ikaros_py.build import order_modules
    from ikaros_py.graph.model import ConnectionSpec, Graph, Where
    rnd = random.Random(4)
    for _ in range(30):
        names = [f"m{i}" for i in range(rnd.randint(1, 25))]
        rnd.shuffle(names)
        conns = [ConnectionSpec(a, "y", b, "x", rnd.choice([0, 0, 1]), Where("t"))
                 for i, a in enumerate(names) for b in names[i + 1:] if rnd.random() < 0.2]
        graph = Graph(path="t", instances={}, connections=conns, groups={}, record=[], params={}, ticks=None,
                      tick_duration=1.0, sources={})
        dag = nx.DiGraph()
        dag.add_nodes_from(names)
        dag.add_edges_from((c.source, c.target) for c in conns if c.delay == 0)
        index = {n: i for i, n in enumerate(names)}
        want = list(nx.lexicographical_topological_sort(dag, key=index.__getitem__))
        assert order_modules(graph, dict.fromkeys(names)) == want


def test_with_the_compiled_batches_loaded_a_process_batches_from_their_break_even(monkeypatch, lockstep):
    """prepare_batches loads what multi_agent's batches need (one tick); from then on this process
    batches its 4 scouts by default (break-even 2 / 4 / 4 instead of 16), with the same results."""
    from ikaros_py.batched import min_instances, prepare_batches
    classes = _compiled_classes()
    graph = load_graph(GRAPHS / "multi_agent.yaml")
    ready = prepare_batches(graph)
    assert set(ready) <= {c.__name__ for c in classes}
    assert all(c.batch_ready() for c in classes)                 # loaded now (if not already)
    assert [min_instances(c) for c in classes] == [2, 4, 4]
    rt = Runtime(graph)
    assert isinstance(rt.executor, BatchedExecutor)
    assert sorted(batching_wins(rt.built)) == [("AttentiveTracker", 2, 4), ("EpistemicAction", 3, 4),
                                               ("VisualFilter", 1, 4)]
    _, batched = lockstep(graph, 300)
    assert [c for c, _ in batched.executor.batches] == ["VisualFilter", "AttentiveTracker", "EpistemicAction"]
    for cls in classes:                                         # and cold again: 16
        monkeypatch.setattr(cls, "batch_ready", classmethod(lambda c: False))
    assert [min_instances(c) for c in classes] == [16, 16, 16]
    # one scout: no class has its break-even of instances, so nothing is built or run
    built = []
    monkeypatch.setattr(BatchedExecutor, "_plan", lambda self: built.append(self))
    assert prepare_batches(load_graph(GRAPHS / "swarm.yaml", overrides={"scouts": "1"})) == [] and built == []


def test_a_sweep_loads_the_batches_before_forking_its_runs(tmp_path, monkeypatch):
    """The local pool's runs are forked from the sweep: it prepares each variant's graph once, so
    that every run batches from the break-even; the results are those of runs that do not."""
    from ikaros_py.cli import main
    from ikaros_py.sweep import runner
    prepared = []
    real = runner._prepare_batches

    def spy(spec, todo):
        prepared.append(sorted({run.variant for run in todo}))
        real(spec, todo)
    monkeypatch.setattr(runner, "_prepare_batches", spy)
    spec = tmp_path / "s.yaml"
    spec.write_text(f"graph: {GRAPHS / 'multi_agent.yaml'}\nseeds: [0, 1]\nticks: 1000\n"
                    "variants:\n  default: {}\n  wide: {scout1.visual_filter.fov: 90}\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "on"), "-q"]) == 0
    assert prepared == [["default", "wide"]]
    monkeypatch.setattr(runner, "_prepare_batches", lambda spec, todo: None)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "off"), "-q"]) == 0
    on, off = ((tmp_path / d / "results.csv").read_text() for d in ("on", "off"))
    assert on == off and on.count("\n") > 2


def test_a_slow_first_step_of_batches_not_loaded_before_says_they_were_compiled(monkeypatch, cold):
    from ikaros_py import batched
    monkeypatch.setattr(batched, "SLOW_FIRST_STEP", -1.0)        # every first step counts as slow
    rt = Runtime(load_graph(GRAPHS / "swarm.yaml", overrides={"scouts": "16"}))
    with pytest.warns(RuntimeWarning, match=r"the first 1 tick\(s\) took .* s: the batched ticks of AttentiveTracker, "
                                            r"EpistemicAction, VisualFilter were compiled"):
        rt.step()
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rt.step()                                                # once only
    monkeypatch.setattr(batched, "SLOW_FIRST_STEP", 1e9)         # a quick first step: nothing said
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Runtime(load_graph(GRAPHS / "swarm.yaml", overrides={"scouts": "16"})).step()


def test_a_long_run_batches_with_fewer_instances(cold, monkeypatch):
    """In a fresh process a compiled batch pays its one-off cost back with batch_min_instances
    (16) instances in a run of BATCH_RUN_TICKS; a run k times longer needs 16 / k of them, never
    fewer than batch_break_even; a shorter or unknown one still 16.  So multi_agent's 4 scouts
    batch in a run of 20,000 ticks and not in its own 4,700, and `ikaros-py run` chooses by --ticks
    (or the graph's ticks)."""
    from functools import partial

    from ikaros_py import Module
    from ikaros_py.batched import BATCH_RUN_TICKS, choose_executor, min_instances
    from ikaros_py.cli import main
    vf, at, ea = _compiled_classes()
    assert [min_instances(c) for c in (vf, at, ea)] == [16, 16, 16]
    for cls in (vf, at, ea):
        assert min_instances(cls, 1000) == min_instances(cls, BATCH_RUN_TICKS) == 16
        assert min_instances(cls, 2 * BATCH_RUN_TICKS) == 8
        assert min_instances(cls, 20_000) == 4
        assert min_instances(cls, 10 ** 7) == cls.batch_break_even
    assert [vf.batch_break_even, at.batch_break_even, ea.batch_break_even] == [2, 4, 4]

    class NoOneOffCost(Module):                 # a batch with nothing to load: its own threshold always
        batch_min_instances = 8
    assert min_instances(NoOneOffCost, 10 ** 7) == 8

    graph = load_graph(GRAPHS / "multi_agent.yaml")
    assert graph.ticks == 4700
    assert type(Runtime(graph).executor) is SerialExecutor
    assert type(Runtime(graph, executor=partial(choose_executor, ticks=4700)).executor) is SerialExecutor
    long_run = Runtime(graph, executor=partial(choose_executor, ticks=20_000))
    assert isinstance(long_run.executor, BatchedExecutor)
    long_run.step()                              # the batches are planned at the first step
    assert sorted(c for c, _ in long_run.executor.batches) == ["AttentiveTracker", "EpistemicAction",
                                                                "VisualFilter"]
    chosen = []

    def run(self, ticks=None, **kwargs):         # what the command line would run, without running it
        chosen.append((type(self.executor), ticks))
        return 0
    monkeypatch.setattr(Runtime, "run", run)
    for flags in ([], ["--ticks", "20000"], ["--ticks", "20000", "--executor", "serial"],
                  ["--executor", "batched"]):
        assert main(["run", str(GRAPHS / "multi_agent.yaml"), "-q", *flags]) == 0
    assert chosen == [(SerialExecutor, None), (BatchedExecutor, 20000), (SerialExecutor, 20000),
                      (BatchedExecutor, None)]
