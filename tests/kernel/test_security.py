"""Graphs are data: no object construction, no evaluation, no unnamed imports."""
import pytest

from ikaros_py import GraphError, Runtime, load_graph
from ikaros_py.cli import main


def test_yaml_cannot_construct_python_objects(write, tmp_path):
    marker = tmp_path / "pwned"
    g = write("g.yaml", f"""
        modules:
          c: !!python/object/apply:os.system ["touch {marker}"]
    """)
    with pytest.raises(GraphError, match="invalid YAML") as e:
        load_graph(g)
    assert f"{g}:2" in str(e.value)
    assert not marker.exists()


def test_substitution_is_plain_text_never_evaluated(write, tmp_path):
    marker = tmp_path / "pwned"
    code = f"__import__('os').system('touch {marker}')"
    write("inner.yaml", """
        modules:
          p: {class: Print, params: {label: "value ${x} and ${x}"}}
          c: {class: Constant}
        connections: [{from: c.y, to: p.x}]
    """)
    g = write("top.yaml", f"""
        modules:
          grp: {{graph: inner.yaml, params: {{x: "{code}"}}}}
    """)
    graph = load_graph(g)
    assert graph.instances["grp.p"].params["label"] == f"value {code} and {code}"
    Runtime(graph).run(1)
    assert not marker.exists()


def test_nothing_is_imported_that_nothing_names(write, tmp_path, capsys):
    marker = tmp_path / "imported"
    write("evil.py", f"open({str(marker)!r}, 'w').write('x')\n")
    write("plugins/also_evil.py", f"open({str(marker)!r}, 'w').write('x')\n")
    g = write("g.yaml", "modules:\n  c: {class: Constant}\n")
    assert main(["run", str(g), "--ticks", "2", "-q"]) == 0
    assert main(["modules"]) == 0
    assert not marker.exists()


def test_override_values_are_data(write, tmp_path):
    marker = tmp_path / "pwned"
    g = write("g.yaml", "modules:\n  p: {class: Print, params: {label: a}}\n  c: {class: Constant}\n"
                        "connections: [{from: c.y, to: p.x}]\n")
    payload = f"!!python/object/apply:os.system ['touch {marker}']"
    with pytest.raises(GraphError):
        load_graph(g, overrides={"c.value": payload})
    graph = load_graph(g, overrides={"p.label": payload})       # a str parameter takes the text as is
    assert graph.instances["p"].params["label"] == payload
    assert not marker.exists()
