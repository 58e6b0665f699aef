"""Typed list and array parameters: item type, shape, bounds and unit, checked at load."""
import pytest

from ikaros_py import Module, Output, Parameter, load_graph
from ikaros_py.class_docs import describe_class
from ikaros_py.cli import main
from ikaros_py.errors import GraphError
from ikaros_py.parameters import ConversionError

ROWS = Parameter(default=[], type="list", items="float", shape=(None, None, 2), unit="m")


def test_items_are_converted_and_shapes_checked():
    assert ROWS.convert([[[0, 1], [2, 3]], []]) == [[[0.0, 1.0], [2.0, 3.0]], []]
    assert type(ROWS.convert([[[0, 1]]])[0][0][0]) is float
    for bad, words in [([[[0, 1], [2]]], "entry [0][1] must have 2 entries"),
                       ([[[0, True]]], "entry [0][0][1] must be a number"),
                       ([[[0, float("nan")]]], "must be a number"),
                       ([1], "entry [0] must be a list"),
                       ("abc", "expects a list")]:
        with pytest.raises(ConversionError, match=__import__("re").escape(words)):
            ROWS.convert(bad)


def test_nullable_items_bounds_and_integers():
    fractions = Parameter(default=[], type="list", items="float?", min=0.0, max=1.0)
    assert fractions.convert([0.5, None, 1]) == [0.5, None, 1.0]
    with pytest.raises(ConversionError, match=r"entry \[0\] must be <= 1.0"):
        fractions.convert([2])
    rows = Parameter(default=[], type="list", items="int", shape=(None,), min=0)
    assert rows.convert([1, 2.0]) == [1, 2]
    for bad in ([1.5], [True], [-1], ["a"]):
        with pytest.raises(ConversionError):
            rows.convert(bad)


def test_array_shape_and_bounds():
    rgb = Parameter(default=[1, 2, 3], type="array", shape=(3,), min=0, max=255)
    assert rgb.convert([0, 128, 255]).tolist() == [0.0, 128.0, 255.0]
    with pytest.raises(ConversionError, match=r"must have shape \(3,\)"):
        rgb.convert([1, 2])
    with pytest.raises(ConversionError, match="must be <= 255"):
        rgb.convert([1, 2, 300])


def test_a_bad_declaration_is_refused_when_the_class_is_written():
    with pytest.raises(TypeError, match="items= is for type='list'"):
        Parameter(default=0.0, items="float")
    with pytest.raises(TypeError, match="shape= entries"):
        Parameter(default=[], type="list", shape=(-1,))
    with pytest.raises(ConversionError, match="must have 2 entries"):
        Parameter(default=[[1]], type="list", items="float", shape=(None, 2))   # the default must fit


class Walker(Module):
    """For the tests."""
    waypoints = Parameter(default=[[0.0, 0.0]], type="list", items="float", shape=(None, 2), unit="m",
                          doc="points")
    y = Output(shape=(1,), doc="nothing")

    def tick(self):
        pass


def test_describe_shows_item_type_shape_and_unit():
    text = describe_class(Walker)
    assert "list (n, 2) of float m" in text


@pytest.mark.parametrize("robots, line, words", [
    ("robots: [[0, 0, 0], [1, 2]]", 5, "parameter 'robots' entry [1] must have 3 entries"),
    # a block list: the entry's own line
    ("robots:\n        - [0, 0, 0]\n        - [1, 0, 0]\n        - [1, 2, true]", 8,
     "parameter 'robots' entry [2][2] must be a number"),
])
def test_a_bad_list_in_a_graph_is_reported_at_its_file_and_line(tmp_path, capsys, robots, line, words):
    graph = tmp_path / "g.yaml"
    graph.write_text(f"modules:\n  sim:\n    class: EpuckSim\n    params:\n      {robots}\n")
    with pytest.raises(GraphError) as info:
        load_graph(graph)
    assert str(info.value).startswith(f"{graph}:{line}: ")
    assert words in str(info.value)
    assert main(["validate", str(graph)]) == 2
    assert capsys.readouterr().err.strip().splitlines()[0].startswith(f"{graph}:{line}: ")
