"""The Python API held to the command line's promises: whatever code
hands over is a GraphError or a clear TypeError, never a TypeError/RecursionError/
AttributeError from deep inside; one Runtime runs one loop at a time."""
import threading

import numpy as np
import pytest

from ikaros_py import GraphError, Module, Output, Runtime, load_graph
from ikaros_py.graph.yaml_lines import MAX_DEPTH, MAX_VALUES
from ikaros_py.testing import ModuleHarness


def constant(value):
    return {"modules": {"c": {"class": "Constant", "params": {"value": value}}}}


def test_non_string_keys_are_graph_errors():
    with pytest.raises(GraphError, match="unknown key '1'"):
        load_graph({"modules": {"c": {"class": "Constant"}}, 1: 2})
    with pytest.raises(GraphError, match="invalid instance name 1"):
        load_graph({"modules": {1: {"class": "Constant"}}})
    with pytest.raises(GraphError, match=r"mapping keys given in code must be plain values.*\(1, 2\)"):
        load_graph({"modules": {"c": {"class": "Constant", "params": {(1, 2): 3}}}})
    with pytest.raises(GraphError, match="expects a number or a list of numbers"):
        load_graph(constant({1: 2, "a": 3}))                  # keys of mixed types: no sort TypeError


def test_a_value_that_contains_itself_is_a_graph_error():
    loop = {}
    loop["a"] = loop
    with pytest.raises(GraphError, match="contains itself"):
        load_graph(constant(loop))
    ring = []
    ring.append([ring])
    with pytest.raises(GraphError, match="contains itself"):
        load_graph(constant(ring))


@pytest.mark.parametrize("depth", [MAX_DEPTH + 1, 5000])
def test_deep_values_are_graph_errors_not_recursion_errors(depth):
    deep = [1.0]
    for _ in range(depth):
        deep = [deep]
    with pytest.raises(GraphError, match=f"nested more than {MAX_DEPTH} levels"):
        load_graph(constant(deep))


def test_override_values_given_in_code_are_held_to_the_same_limits():
    deep = [1.0]
    for _ in range(5000):
        deep = [deep]
    loop = {}
    loop["a"] = loop
    for value, words in ((deep, "nested more than"), (loop, "contains itself")):
        with pytest.raises(GraphError, match=f"--set c.value: .*{words}"):
            load_graph(constant([0.0]), overrides={"c.value": value})
    graph = load_graph(constant([0.0]), overrides={"c.value": (1.0, 2.0)})
    assert graph.instances["c"].params["value"].tolist() == [1.0, 2.0]


def test_a_shared_value_is_converted_once_and_its_expansion_bounded():
    leaf = [1.0, 2.0]
    table = [leaf] * 3
    graph = load_graph(constant(table))
    value = graph.instances["c"].params["value"]
    assert np.asarray(value).tolist() == [[1.0, 2.0]] * 3
    bomb = [1.0]
    for _ in range(40):                                    # 2**40 leaves, 41 distinct lists
        bomb = [bomb, bomb]
    with pytest.raises(GraphError, match=f"more than {MAX_VALUES} values"):
        load_graph(constant(bomb))


class Echo(Module):
    """One output."""
    y = Output(shape=(1,))

    def tick(self):
        self.y[0] += 1


@pytest.mark.parametrize("bad", [42, "Echo", Echo(), None])
def test_module_harness_says_what_it_expects(bad):
    with pytest.raises(TypeError, match="ModuleHarness expects a Module subclass"):
        ModuleHarness(bad)


def test_module_harness_checks_params_inputs_and_name():
    with pytest.raises(TypeError, match="params= expects a mapping"):
        ModuleHarness(Echo, params=[1, 2])
    with pytest.raises(TypeError, match="inputs= expects a mapping"):
        ModuleHarness(Echo, inputs=3)
    for name in ("a..b", "", ".a", "a.", "a b", "1a", 7):
        with pytest.raises(GraphError, match="name= must be an instance name"):
            ModuleHarness(Echo, name=name)
    h = ModuleHarness(Echo, name="outer.inner")           # a dotted name is fine
    assert h.step()["y"][0] == 1
    # loaded under the groups' prefix: the module has its full name everywhere (its rng's seed)
    assert h.runtime.graph.instances["outer.inner"].name == "outer.inner"
    assert h.module.rng.random() == ModuleHarness(Echo, name="outer.inner").module.rng.random() != \
        ModuleHarness(Echo, name="inner").module.rng.random()


class Gate(Module):
    """Waits in its tick until the test lets it go (the run is then busy for sure)."""
    y = Output(shape=(1,))
    entered = threading.Event()
    release = threading.Event()

    def tick(self):
        Gate.entered.set()
        assert Gate.release.wait(30)


def test_a_second_run_of_one_runtime_is_refused_while_the_first_runs(tmp_path):
    Gate.entered.clear()
    Gate.release.clear()
    rt = Runtime(load_graph({"plugins": [Gate], "modules": {"g": {"class": "Gate"}}}))
    result = {}
    first = threading.Thread(target=lambda: result.setdefault("ran", rt.run(3, record=tmp_path / "a")))
    first.start()
    try:
        assert Gate.entered.wait(30)
        with pytest.raises(RuntimeError, match="already running"):
            rt.run(3, record=tmp_path / "b")
        with pytest.raises(RuntimeError, match="already running"):
            rt.step()
    finally:
        Gate.release.set()
        first.join(30)
    assert result["ran"] == 3 and not (tmp_path / "b").exists()   # the refused run made nothing
    assert rt.run(2) == 2                                          # and the lock is released after
