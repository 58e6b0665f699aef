"""Parameter(default_when=...): a default that follows another parameter of the module."""
import pytest

from ikaros_py import Module, Output, Parameter, load_graph
from ikaros_py.class_docs import describe_class
from ikaros_py.errors import GraphError


class Ruled(Module):
    rules = Parameter(default="project", choices=["project", "paper"])
    window = Parameter(default=2.0, min=1.0, allow_nonfinite=True, default_when={"rules": {"paper": float("inf")}})
    lean = Parameter(default=True, default_when={"rules": {"paper": False}})
    out = Output(shape=(1,))

    def tick(self):
        self.out[0] = self.window


def graph(**top):
    doc = {"modules": {"a": {"class": "Ruled"}, "b": {"class": "Ruled", "params": {"lean": True}}}}
    if top:
        doc["params"] = top
    return doc


def load(doc, **kw):
    return load_graph(doc, plugins=[Ruled], **kw)


def test_the_default_follows_the_inherited_parameter():
    g = load(graph(rules="paper"))
    assert g.instances["a"].params["window"] == float("inf") and g.instances["a"].params["lean"] is False
    g = load(graph())
    assert g.instances["a"].params["window"] == 2.0 and g.instances["a"].params["lean"] is True


def test_a_value_set_anywhere_wins():
    g = load(graph(rules="paper"))
    assert g.instances["b"].params["lean"] is True                       # set on the module
    g = load(graph(), overrides={"rules": "paper", "a.window": "3"})
    assert g.instances["a"].params["window"] == 3.0                       # --set
    assert g.instances["b"].params["window"] == float("inf")


def test_describe_shows_the_conditional_default():
    text = describe_class(Ruled)
    assert "(rules=paper: inf)" in text and "(rules=paper: False)" in text


def test_a_bad_declaration_is_refused_when_the_class_is_made():
    with pytest.raises(TypeError, match="not another parameter"):
        class Bad(Module):
            x = Parameter(default=1, default_when={"nope": {"a": 2}})
    with pytest.raises(TypeError, match="refuses"):
        Parameter(default=1.0, min=0.0, default_when={"rules": {"paper": -1.0}})
    with pytest.raises(TypeError, match="maps another parameter"):
        Parameter(default=1.0, default_when={"rules": "paper"})


def test_the_controlling_value_is_still_checked():
    with pytest.raises(GraphError, match="must be one of"):
        load(graph(rules="papers"))
