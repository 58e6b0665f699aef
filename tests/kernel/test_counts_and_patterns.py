"""Graph files: `count:` instantiates an entry N times with ${i}, arithmetic in ${...},
list items {count: N, item: X}, and connections by glob pattern."""
import pytest

from ikaros_py import Runtime, load_graph
from ikaros_py.errors import GraphError
from ikaros_py.graph.arithmetic import ExpressionError, evaluate


def test_count_makes_numbered_instances_with_their_index(write, plugin_file):
    write("group.yaml", """
        params: {k: 0}
        modules:
          c: {class: Constant, params: {value: ["${k}", "${k * 10 + 1}"]}}
    """)
    path = write("top.yaml", f"""
        plugins: [{plugin_file}]
        params: {{n: 3}}
        modules:
          g: {{graph: group.yaml, count: "${{n}}", params: {{k: "${{i - 1}}"}}}}
          single: {{class: Constant, count: 2, params: {{value: ["${{i}}"]}}}}
          none: {{class: Constant, count: 0}}
          stack: {{class: Stacked}}
        connections:
          - {{from: "g*.c.y", to: stack.xs}}
          - {{from: "single*.y", to: stack.xs}}
    """)
    g = load_graph(path)
    assert [n for n in g.instances if n != "stack"] == ["g1.c", "g2.c", "g3.c", "single1", "single2"]
    assert [g.instances[f"g{k}.c"].params["value"].tolist() for k in (1, 2, 3)] == [[0, 1], [1, 11], [2, 21]]
    assert g.instances["single2"].params["value"].tolist() == [2]
    # the pattern connects every match, in graph order, to the multiple input
    assert [c.source for c in g.connections] == ["g1.c", "g2.c", "g3.c", "single1", "single2"]
    with pytest.raises(GraphError, match="stacks its connections, which must agree"):
        Runtime(g)                      # single*.y are (1,), g*.c.y (2,): the stack checks them
    g = load_graph(path, overrides={"single1.value": "[1, 1]", "single2.value": "[2, 2]"})
    rt = Runtime(g)
    rt.run(1)
    assert rt["stack.y"].tolist() == [[0, 1], [1, 11], [2, 21], [1, 1], [2, 2]]
    # --set reaches the count
    assert [n for n in load_graph(path, overrides={"n": "5"}).instances if n.startswith("g")] == \
        [f"g{k}.c" for k in range(1, 6)]


def test_one_output_to_many_inputs_by_pattern(write):
    path = write("top.yaml", """
        modules:
          src: {class: Constant, params: {value: [2.0]}}
          s: {class: Scale, count: 4, params: {factor: "${i / 2}"}}
        connections:
          - {from: src.y, to: "s*.x"}
    """)
    rt = Runtime(load_graph(path))
    rt.run(1)
    assert [float(rt[f"s{k}.y"][0]) for k in range(1, 5)] == [1.0, 2.0, 3.0, 4.0]


def test_list_items_with_count_expand_in_place(write):
    path = write("top.yaml", """
        params: {guards: 3}
        modules:
          c: {class: Constant, params: {value: [{count: "${guards}", item: "${(i - 1) / guards}"}, 7.0]}}
    """)
    assert load_graph(path).instances["c"].params["value"].tolist() == [0.0, 1 / 3, 2 / 3, 7.0]
    assert load_graph(path, overrides={"guards": "1"}).instances["c"].params["value"].tolist() == [0.0, 7.0]


def test_arithmetic_is_arithmetic_only():
    values = {"i": 3, "n": 10}
    assert evaluate("-0.9 + 0.2 * ((i - 1) % n)", values.__getitem__) == pytest.approx(-0.5)
    assert evaluate("i // 2", values.__getitem__) == 1 and evaluate("i / 2", values.__getitem__) == 1.5
    for text in ("i ** 99", "open('x')", "i.real", "[1, 2]", "i if n else 0", "i < n", "n / (i - 3)",
                 "True + 1", "x" * 300):
        with pytest.raises(ExpressionError):
            evaluate(text, values.__getitem__)


def test_pattern_errors_name_the_line(write):
    path = write("top.yaml", """
        modules:
          a: {class: Constant, count: 2}
          b: {class: Scale, count: 2}
        connections:
          - {from: "a*.y", to: "b*.x"}
    """)
    with pytest.raises(GraphError, match="pattern on one side only") as info:
        load_graph(path)
    assert info.value.line == 5
