"""Ikaros's connection selectors and delay ranges: parsing, resolution, YAML and .ikg."""
import numpy as np
import pytest
from ikg_helpers import PROBES

from ikaros_py.errors import GraphError
from ikaros_py.graph import load_graph
from ikaros_py.graph.selectors import Dim, SelectorError, parse_delay, parse_range, resolve
from ikaros_py.runtime import Runtime


def test_parse_range_forms():
    assert parse_range("") == ()
    assert parse_range("[2][1:3]") == (Dim(2, 3, 1), Dim(1, 3, 1))
    assert parse_range("[0:5:2]") == (Dim(0, 5, 2),)
    assert parse_range("[]")[0].placeholder
    assert Dim(0, 16, -7).indices() == [14, 7, 0]          # Ikaros: the same indices, reversed
    assert Dim(0, 16, 7).indices() == [0, 7, 14]


@pytest.mark.parametrize("text", ["2", "[a]", "[1:2:3:4]", "[0:0:0]", "[1][", "[1]x]"])
def test_parse_range_rejects(text):
    with pytest.raises(SelectorError):
        parse_range(text)


def test_parse_delay():
    assert parse_delay(3) == (3,)
    assert parse_delay("10:13") == (10, 11, 12)
    assert parse_delay("[0:6:2]") == (0, 2, 4)
    for bad, words in [("-1", "non-negative"), ("[0:3:0]", "positive increment"), ("[3:0]", "ascending"),
                       ("[0][1]", "one-dimensional"), ("[]", "not be empty"), ("5:x", "malformed")]:
        with pytest.raises(SelectorError, match=words):
            parse_delay(bad)
    with pytest.raises(SelectorError, match="exceed 100"):
        parse_delay("101", limit=100)


def test_resolve_strips_single_dims_and_fills_placeholders():
    r = resolve(parse_range("[1][0:2]"), (), (2, 2), 1)             # one row -> a vector
    assert r.target == (Dim(0, 2, 1),)
    r = resolve((), parse_range("[]"), (2, 2), 1)                    # INPUT[]: flattened
    assert r.target == (Dim(0, 4, 1),)
    r = resolve((), parse_range("[][]"), (2, 3), 1)
    assert r.target == (Dim(0, 2, 1), Dim(0, 3, 1))
    r = resolve((), (), (2, 2), 10)                                  # a delay range adds a dimension
    assert r.target == (Dim(0, 10, 1), Dim(0, 2, 1), Dim(0, 2, 1))
    with pytest.raises(SelectorError, match="outside its output bounds"):
        resolve(parse_range("[0:3]"), (), (2,), 1)
    with pytest.raises(SelectorError, match="Cannot fill a rank-2 range from a rank-1"):
        resolve(parse_range("[][]"), (), (3,), 1)
    with pytest.raises(SelectorError, match="could not be resolved"):
        resolve(parse_range("[0:2]"), parse_range("[0:3]"), (2,), 1)


def _yaml(conns, probe="Probe", ticks=3):
    mods = f"""modules:
  a: {{class: Src, params: {{data: [[1, 2, 3], [4, 5, 6]], step: 10}}}}
  b: {{class: Src, params: {{data: [7, 8]}}}}
  p: {{class: {probe}}}
connections:
""" + "".join(f"  - {c}\n" for c in conns)
    g = load_graph(f"plugins: [{PROBES}]\nticks: {ticks}\n" + mods)
    rt = Runtime(g)
    rt.run(ticks=ticks)
    seen_cls = g.instances["p"].cls
    return [np.array(x) for x in seen_cls.seen["p"]], g, rt


def test_yaml_selectors_on_both_ends():
    seen, g, _ = _yaml(["{from: 'a.OUTPUT[1][0:3:2]', to: 'p.INPUT[2:4]'}"])
    assert seen[0].tolist() == [0, 0, 4, 6] and seen[1].tolist() == [0, 0, 14, 16]
    assert g.connections[0].delay == 0                       # YAML keeps its default delay 0


def test_yaml_negative_step_reverses():
    seen, _, _ = _yaml(["{from: 'a.OUTPUT[0][0:3:-1]', to: 'p.INPUT[0:3]'}"])
    # both sides iterate their own order: a reversed source into a forward target reverses
    assert seen[0].tolist() == [3, 2, 1]


def test_yaml_several_selected_connections_fill_one_input():
    seen, _, _ = _yaml(["{from: 'a.OUTPUT[0]', to: 'p.INPUT[0:3]'}", "{from: 'b.OUTPUT[]', to: 'p.INPUT[3:5]'}"])
    assert seen[0].tolist() == [1, 2, 3, 7, 8]


def test_yaml_whole_connections_still_connect_once():
    with pytest.raises(GraphError, match="connected twice"):
        _yaml(["{from: a.OUTPUT, to: p.INPUT}", "{from: b.OUTPUT, to: p.INPUT}"])


def test_yaml_flatten_input_concatenates_in_file_order():
    seen, _, _ = _yaml(["{from: 'b.OUTPUT[]', to: p.INPUT}", "{from: 'a.OUTPUT[0:2][1]', to: p.INPUT}"],
                       probe="FlatProbe")
    assert seen[0].tolist() == [7, 8, 2, 5]


def test_yaml_delay_range_stacks_delayed_values():
    seen, g, _ = _yaml(["{from: 'a.OUTPUT[0][0]', to: p.INPUT, delay: '0:3'}"], ticks=4)
    assert g.connections[0].delays == (0, 1, 2)
    # row k is the value k ticks ago (0 before the start); a(t)[0][0] = 1 + 10 t
    assert [s.ravel().tolist() for s in seen] == [[1, 0, 0], [11, 1, 0], [21, 11, 1], [31, 21, 11]]


@pytest.mark.parametrize("conn, words", [
    ("{from: 'a.OUTPUT[0:3]', to: p.INPUT}", "outside its output bounds"),
    ("{from: 'a.OUTPUT[0][0:2]', to: 'p.INPUT[0:3]'}", "could not be resolved"),
    ("{from: 'a.OUTPUT[1:0]', to: p.INPUT}", "non-negative, ordered bounds"),
    ("{from: 'a.OUTPUT[0:2:0]', to: p.INPUT}", "zero increment"),
    ("{from: 'a.OUTPUT[0][0][0]', to: p.INPUT}", "rank mismatch"),
    ("{from: 'a.OUTPUT[x]', to: p.INPUT}", "malformed"),
    ("{from: a.OUTPUT, to: p.INPUT, delay: '3:1'}", "ascending"),
])
def test_yaml_bad_selectors_are_located(conn, words):
    with pytest.raises(GraphError) as e:
        _yaml([conn])
    assert words in e.value.message and e.value.line is not None


def test_selector_copies_use_views_when_they_can():
    _, _, rt = _yaml(["{from: 'a.OUTPUT[1]', to: p.INPUT}"])
    pairs = rt.built.gathers["p"]
    assert len(pairs) == 1 and isinstance(pairs[0], tuple)       # a pair of views, not an index copy
    assert np.shares_memory(pairs[0][1], rt.outputs["a.OUTPUT"])
