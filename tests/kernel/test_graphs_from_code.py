"""One way in: load_graph takes a file, a mapping or YAML text, with the same checks;
plugins may be classes; the JSON Schema and the loader share their keys."""
import numpy as np
import pytest

from ikaros_py import GraphError, Input, Module, ModuleHarness, Output, Parameter, Runtime, load_graph
from ikaros_py.graph import schema
from ikaros_py.graph.loader import CONNECTION_KEYS, MODULE_KEYS, TOP_KEYS


class Twice(Module):
    """y = 2 x."""
    x = Input()
    y = Output(shape="x", doc="2 x")
    offset = Parameter(default=0.0, doc="added")

    def tick(self):
        np.multiply(self.x, 2.0, out=self.y)
        self.y += self.offset


GRAPH = {
    "plugins": [Twice],
    "modules": {"c": {"class": "Constant", "params": {"value": [1.0, 2.0]}},
                "t": {"class": "Twice", "params": {"offset": 0.5}}},
    "connections": [{"from": "c.y", "to": "t.x"}],
    "record": ["t.y"],
}


def test_a_mapping_with_a_class_plugin_runs():
    rt = Runtime(load_graph(GRAPH))
    rt.step()
    assert rt["t.y"].tolist() == [2.5, 4.5]
    assert rt.built.modules["t"].__class__ is Twice


def test_yaml_text_is_a_graph_too(plugin_file):
    text = f"plugins: [{plugin_file}]\nmodules:\n  c: {{class: Counter}}\n  a: {{class: Accumulate}}\n" \
           "connections:\n  - {from: c.y, to: a.x}\n"
    rt = Runtime(load_graph(text))
    rt.run(4)
    assert rt["a.y"][()] == 0 + 1 + 2 + 3


@pytest.mark.parametrize("change, words", [
    (lambda g: g["modules"]["t"].update(klass="x"), "unknown key 'klass'"),
    (lambda g: g["modules"]["t"]["params"].update(ofset=1), "has no parameter 'ofset'; did you mean 'offset'"),
    (lambda g: g["connections"].append({"from": "c.y", "to": "t.z"}), "unknown input 'z'"),
    (lambda g: g.update(tick_duration=-1), "'tick_duration' must be a positive number"),
    (lambda g: g["plugins"].append(3), "plugin entries are file paths, module names or Module classes"),
])
def test_a_mapping_gets_the_loaders_checks(change, words):
    import copy
    graph = copy.deepcopy({k: v for k, v in GRAPH.items() if k != "plugins"})
    graph["plugins"] = [Twice]
    change(graph)
    with pytest.raises(GraphError, match=words) as info:
        load_graph(graph)
    assert str(info.value).startswith("<graph>: ")


def test_bad_yaml_text_is_located():
    with pytest.raises(GraphError) as info:
        load_graph("modules:\n  a: {class: Counter\n")
    assert str(info.value).startswith("<graph>:")


def test_a_malformed_plugin_class_is_refused():
    class NoTick(Module):
        """No tick."""
        y = Output(shape=(1,))

    with pytest.raises(GraphError, match="does not implement tick"):
        load_graph({"plugins": [NoTick], "modules": {"n": {"class": "NoTick"}}})


def test_a_graph_in_code_writes_files_where_it_says(tmp_path):
    """A mapping is the user's, like --set: a path in it is used as given (not confined)."""
    out = tmp_path / "clip.avi"
    graph = {"tick_duration": 0.04,
             "modules": {"scene": {"class": "TrackScene", "params": {"width": 64, "height": 48}},
                         "writer": {"class": "VideoWriter", "params": {"path": str(out)}}},
             "connections": [{"from": "scene.image", "to": "writer.image"}]}
    with Runtime(load_graph(graph)) as rt:
        rt.run(3)
    assert out.stat().st_size > 0


def test_the_schema_and_the_loader_share_their_keys():
    s = schema.graph_schema(["Constant"])
    assert tuple(s["properties"]) == TOP_KEYS
    assert tuple(s["properties"]["modules"]["additionalProperties"]["properties"]) == MODULE_KEYS
    assert tuple(s["properties"]["connections"]["items"]["properties"]) == CONNECTION_KEYS


def test_the_module_harness_is_public_and_checks_parameters():
    h = ModuleHarness(Twice, params={"offset": 1.0}, inputs={"x": np.zeros(3)})
    h.step(x=[1.0, 2.0, 3.0])
    assert h["y"].tolist() == [3.0, 5.0, 7.0]
    with pytest.raises(GraphError, match="parameter 'offset' expects a number"):
        ModuleHarness(Twice, params={"offset": "abc"}, inputs={"x": np.zeros(3)})
