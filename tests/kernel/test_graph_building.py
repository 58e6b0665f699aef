"""Shapes, delays, ordering, groups and parameters: the graph as a user writes it."""
import numpy as np
import pytest

from ikaros_py import GraphError, Runtime, load_graph


def run(path, ticks, **kw):
    rt = Runtime(load_graph(path, **kw))
    rt.run(ticks)
    return rt


def test_shape_propagation_same_as_input_param_sized_and_scalar(write, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          src:  {{class: Constant, params: {{value: [[1, 2, 3], [4, 5, 6]]}}}}
          acc:  {{class: Accumulate}}
          acc2: {{class: Accumulate}}
          pairs: {{class: Pairs, params: {{n: 5}}}}
          sc:   {{class: Scalar}}
        connections:
          - {{from: src.y, to: acc.x}}
          - {{from: acc.y, to: acc2.x}}
    """)
    rt = run(g, 2)
    assert rt["acc.y"].shape == (2, 3)
    assert rt["acc2.y"].shape == (2, 3)          # propagated through two modules
    assert rt["pairs.y"].shape == (5, 2)
    assert rt["sc.y"].shape == ()
    np.testing.assert_array_equal(rt["acc.y"], [[2, 4, 6], [8, 10, 12]])
    np.testing.assert_array_equal(rt["acc2.y"], [[3, 6, 9], [12, 15, 18]])


def test_shape_propagation_does_not_depend_on_declaration_order(write, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          last: {{class: Accumulate}}
          mid:  {{class: Accumulate}}
          src:  {{class: Constant, params: {{value: [1, 1, 1, 1]}}}}
        connections:
          - {{from: mid.y, to: last.x}}
          - {{from: src.y, to: mid.x}}
    """)
    rt = run(g, 1)
    assert rt.order == ["src", "mid", "last"]
    assert rt["last.y"].shape == (4,)


def test_shape_mismatch_names_both_ports(write, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          src: {{class: Constant, params: {{value: [1, 2]}}}}
          t:   {{class: TakesThree}}
        connections:
          - {{from: src.y, to: t.x}}
    """)
    with pytest.raises(GraphError) as e:
        Runtime(load_graph(g))
    msg = str(e.value)
    assert f"{g}:6:" in msg and "src.y" in msg and "t.x" in msg and "(2,)" in msg and "(3,)" in msg


def test_dtype_mismatch_names_both_ports(write, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          src: {{class: Constant, params: {{value: [1, 2, 3]}}}}
          t:   {{class: TakesThree}}
        connections:
          - {{from: src.y, to: t.x}}
    """)
    with pytest.raises(GraphError, match=r"dtype mismatch.*src\.y.*float64.*t\.x.*uint8"):
        Runtime(load_graph(g))


def test_matching_declared_input_is_accepted(write, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          src: {{class: Bytes}}
          t:   {{class: TakesThree}}
        connections:
          - {{from: src.y, to: t.x}}
    """)
    assert run(g, 1)["t.y"][0] == 6


def test_unconnected_required_input_is_an_error_optional_is_none(write, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          w: {{class: WantsInput}}
    """)
    with pytest.raises(GraphError, match=r"g.yaml:3: input 'x' of module 'w' \(WantsInput\) is not connected"):
        Runtime(load_graph(g))
    g2 = write("g2.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          c: {{class: Constant, params: {{value: [1, 2]}}}}
          w: {{class: WantsInput}}
        connections: [{{from: c.y, to: w.x}}]
    """)
    rt = run(g2, 1)
    assert rt.built.modules["w"].extra is None
    np.testing.assert_array_equal(rt["w.y"], [1, 2])


def test_three_tick_delay_line_gives_exact_values(write):
    g = write("g.yaml", """
        modules:
          ramp: {class: Counter, params: {start: 1}}
          d0:   {class: Scale}
          d1:   {class: Scale}
          d3:   {class: Scale}
        connections:
          - {from: ramp.y, to: d0.x}
          - {from: ramp.y, to: d1.x, delay: 1}
          - {from: ramp.y, to: d3.x, delay: 3}
    """)
    rt = Runtime(load_graph(g))
    seen = []
    for _ in range(8):
        rt.step()
        seen.append((float(rt["ramp.y"]), float(rt["d0.y"]), float(rt["d1.y"]), float(rt["d3.y"])))
    ramp = [1 + t for t in range(8)]
    assert [s[0] for s in seen] == ramp
    assert [s[1] for s in seen] == ramp                          # delay 0: same tick
    assert [s[2] for s in seen] == [0] + ramp[:-1]               # zero before the start
    assert [s[3] for s in seen] == [0, 0, 0] + ramp[:-3]


def test_delay_one_feedback_loop_runs_and_is_ordered(write, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          one: {{class: Constant, params: {{value: 1}}}}
          add: {{class: Sum}}
          acc: {{class: Scale}}
        connections:
          - {{from: one.y, to: add.a}}
          - {{from: acc.y, to: add.b, delay: 1}}
          - {{from: add.y, to: acc.x}}
    """)
    rt = Runtime(load_graph(g))
    values = []
    for _ in range(4):
        rt.step()
        values.append(float(rt["acc.y"]))
    assert values == [1, 2, 3, 4]       # a counter built from a delayed loop


def test_zero_delay_cycle_is_rejected_naming_the_cycle(write):
    g = write("g.yaml", """
        modules:
          a: {class: Scale}
          b: {class: Scale}
          c: {class: Scale}
        connections:
          - {from: a.y, to: b.x}
          - {from: b.y, to: c.x}
          - {from: c.y, to: a.x}
    """)
    with pytest.raises(GraphError) as e:
        Runtime(load_graph(g))
    msg = str(e.value)
    assert "zero-delay cycle" in msg and "delay: 1" in msg
    assert all(name in msg for name in ("a", "b", "c")) and f"{g}:" in msg


def test_group_instantiated_twice_with_different_parameters(write):
    write("scout.yaml", """
        params: {gain: 1.0, base: 0.0}
        modules:
          src:   {class: Constant, params: {value: "${base}"}}
          scale: {class: Scale}
          named: {class: Scale, params: {factor: "${gain}"}}
        connections:
          - {from: src.y, to: scale.x}
          - {from: src.y, to: named.x}
    """)
    g = write("top.yaml", """
        modules:
          both: {class: Sum}
          s1: {graph: scout.yaml, params: {gain: 2.0, base: 3.0}}
          s2: {graph: scout.yaml, params: {gain: -1.0, base: 10.0}}
        connections:
          - {from: s1.named.y, to: both.a}
          - {from: s2.named.y, to: both.b}
    """)
    rt = run(g, 1)
    assert float(rt["s1.named.y"]) == 6.0
    assert float(rt["s2.named.y"]) == -10.0
    assert float(rt["both.y"]) == -4.0
    assert rt.graph.groups["s1"].params == {"gain": 2.0, "base": 3.0}


def test_group_parameters_are_inherited_by_modules_that_declare_them(write):
    write("inner.yaml", """
        modules:
          c: {class: Constant}
          s: {class: Scale, params: {factor: 5}}
        connections: [{from: c.y, to: s.x}]
    """)
    g = write("top.yaml", """
        params: {offset: 1.0}
        modules:
          grp: {graph: inner.yaml, params: {value: 2.0}}
    """)
    rt = run(g, 1)
    assert float(rt["grp.c.y"]) == 2.0          # 'value' from the group entry
    assert float(rt["grp.s.y"]) == 11.0         # factor own value, offset from the top level


def test_overrides_of_module_group_and_top_level_parameters(write):
    write("inner.yaml", """
        params: {v: 1.0}
        modules:
          c: {class: Constant, params: {value: "${v}"}}
    """)
    g = write("top.yaml", """
        params: {k: 1.0}
        modules:
          grp: {graph: inner.yaml}
          s:   {class: Scale, params: {factor: "${k}"}}
        connections: [{from: grp.c.y, to: s.x}]
    """)
    rt = run(g, 1, overrides={"grp.v": "4", "k": "0.5"})
    assert float(rt["s.y"]) == 2.0
    rt = run(g, 1, overrides={"grp.c.value": "[1, 2]", "s.offset": 1})
    np.testing.assert_array_equal(rt["s.y"], [2.0, 3.0])


def test_override_where_locates_the_parameters_an_override_sets(write):
    """A sweep spec's overrides are data: the loader records the spec's line for each parameter
    they set (exact key, a group's key, a top-level key), not ``--set``."""
    from ikaros_py.graph.model import Where
    write("inner.yaml", "modules:\n  c: {class: Constant}\n")
    g = write("top.yaml", """
        modules:
          grp: {graph: inner.yaml}
          s:   {class: Scale}
        connections: [{from: grp.c.y, to: s.x}]
    """)
    overrides = {"grp.value": "[2.0]", "s.factor": "3", "offset": "1"}
    plain = load_graph(g, overrides=overrides)
    assert plain.instances["s"].param_where["factor"] == Where("--set")
    graph = load_graph(g, overrides=overrides,
                       override_where={"grp.value": ("spec.yaml", 4), "s.factor": ("spec.yaml", 5),
                                       "offset": ("spec.yaml", 6)})
    assert graph.instances["grp.c"].param_where["value"] == Where("spec.yaml", 4)     # a group's key
    assert graph.instances["s"].param_where["factor"] == Where("spec.yaml", 5)        # the exact key
    assert graph.instances["s"].param_where["offset"] == Where("spec.yaml", 6)        # a top-level key
    rt = Runtime(graph)
    rt.step()
    assert float(rt["s.y"][0]) == 7.0          # 3 * 2 + 1: the values are the overrides' all the same
    rt.close()


@pytest.mark.parametrize("key,value,words", [
    ("s.factor", "abc", ["parameter 'factor'", "expects a number", "'abc'"]),
    ("s.nope", "1", ["no parameter 'nope'"]),
    ("s.factr", "1", ["did you mean 'factor'"]),
    ("x.factor", "1", ["no module or group named 'x'"]),
])
def test_override_errors(write, key, value, words):
    g = write("g.yaml", """
        modules:
          c: {class: Constant}
          s: {class: Scale}
        connections: [{from: c.y, to: s.x}]
    """)
    with pytest.raises(GraphError) as e:
        load_graph(g, overrides={key: value})
    assert all(w in str(e.value) for w in words), str(e.value)
    assert str(e.value).startswith("--set")


def test_parameter_types_are_converted_and_checked(write, plugin_file):
    def load(params):
        g = write("g.yaml", f"""
            plugins: [{plugin_file}]
            modules:
              t: {{class: Typed, params: {params}}}
        """)
        return load_graph(g).instances["t"].params

    p = load("{f: 2, i: 3.0, b: true, s: b, lst: [3], arr: [[1, 2]]}")
    assert p["f"] == 2.0 and isinstance(p["f"], float)
    assert p["i"] == 3 and isinstance(p["i"], int)
    assert p["b"] is True and p["s"] == "b" and p["lst"] == [3]
    assert p["arr"].shape == (1, 2) and p["arr"].dtype == np.float64
    for bad, words in [("{f: abc}", "expects a number"), ("{i: 2.5}", "expects an integer"),
                       ("{i: 11}", "<= 10"), ("{b: 3}", "true or false"), ("{s: c}", "must be one of"),
                       ("{lst: 3}", "expects a list"), ("{arr: [a]}", "list of numbers")]:
        with pytest.raises(GraphError, match=words) as e:
            load(bad)
        assert "g.yaml:3:" in str(e.value)


def test_instance_rngs_are_seeded_from_seed_and_name(write, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          a: {{class: RandomWalk}}
          b: {{class: RandomWalk}}
    """)
    def final(seed):
        rt = Runtime(load_graph(g), seed=seed)
        rt.run(10)
        return rt["a.y"].copy(), rt["b.y"].copy()
    a0, b0 = final(0)
    a0b, _ = final(0)
    a1, _ = final(1)
    np.testing.assert_array_equal(a0, a0b)
    assert not np.array_equal(a0, b0)       # names differ -> streams differ
    assert not np.array_equal(a0, a1)       # seeds differ -> streams differ


def test_inputs_are_read_only_views_zero_copy_for_delay_zero(write, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          c: {{class: Constant, params: {{value: [1, 2]}}}}
          a: {{class: Accumulate}}
        connections: [{{from: c.y, to: a.x}}]
    """)
    rt = Runtime(load_graph(g))
    x = rt.built.modules["a"].x
    assert np.shares_memory(x, rt.built.outputs["c.y"])
    with pytest.raises(ValueError):
        x[0] = 5


def test_rebinding_an_output_is_caught_at_the_first_tick(write, plugin_file):
    from ikaros_py import RunError
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          r: {{class: Rebinds}}
    """)
    rt = Runtime(load_graph(g))
    with pytest.raises(RunError, match=r"'r' \(Rebinds\) replaced its output array 'y' at tick 0.*self\.y\[\.\.\.\]"):
        rt.run(5)


def test_an_input_and_an_output_may_share_a_port_name(write):
    write("p.py", """
        from ikaros_py import Input, Module, Output
        class Halve(Module):
            certainty_in = Input(name="certainty")
            certainty = Output(shape="certainty")
            def tick(self):
                self.certainty[...] = self.certainty_in / 2
    """)
    g = write("g.yaml", """
        plugins: [p.py]
        modules:
          c: {class: Constant, params: {value: [1.0, 4.0]}}
          h: {class: Halve}
          h2: {class: Halve}
        connections:
          - {from: c.y, to: h.certainty}
          - {from: h.certainty, to: h2.certainty}
    """)
    rt = run(g, 1)
    assert list(rt["h2.certainty"]) == [0.25, 1.0]
    from ikaros_py import Module, Input, Output, check_module_class

    class Clash(Module):
        x = Input()
        y = Output(shape="x", name="x")
        x2 = Output(shape="x", name="y")

        def tick(self):
            pass

    Clash.inputs["x"].attr = "y"        # two ports on one attribute
    assert any("attribute 'y'" in p for p in check_module_class(Clash))


def test_a_multiple_input_stacks_its_connections_in_order_with_delays(write, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          a: {{class: Counter, params: {{start: 10}}}}
          b: {{class: Counter, params: {{start: 20}}}}
          s: {{class: Stacked}}
        connections:
          - {{from: b.y, to: s.xs}}
          - {{from: a.y, to: s.xs}}
          - {{from: a.y, to: s.xs, delay: 2}}
    """)
    rt = Runtime(load_graph(g))
    rows = []
    for _ in range(4):
        rt.step()
        rows.append(list(rt["s.y"]))
    assert rt["s.y"].shape == (3,)
    assert rows == [[20, 10, 0], [21, 11, 0], [22, 12, 10], [23, 13, 11]]


def test_a_multiple_input_rejects_sources_that_disagree(write, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          a: {{class: Constant, params: {{value: [1, 2]}}}}
          b: {{class: Constant, params: {{value: [1, 2, 3]}}}}
          s: {{class: Stacked}}
        connections:
          - {{from: a.y, to: s.xs}}
          - {{from: b.y, to: s.xs}}
    """)
    with pytest.raises(GraphError, match=r"g.yaml:8: input 's.xs' stacks its connections.*'a.y' is \(2,\).*'b.y' is \(3,\)"):
        Runtime(load_graph(g))
