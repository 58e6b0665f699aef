"""Built-in graphs and specs by name, copies that run anywhere, group/plugin lookup, sweep --set."""
import shutil
from pathlib import Path

import pytest

from ikaros_py import load_graph
from ikaros_py.builtins import builtin_dir, names, resolve
from ikaros_py.cli import main
from ikaros_py.errors import GraphError
from ikaros_py.sweep import load_spec

ROOT = Path(__file__).parents[2]


@pytest.fixture
def empty(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("IKAROS_PY_PATH", raising=False)
    return tmp_path


def test_names_are_the_shipped_files():
    assert set(names("graphs")) == {p.stem for p in (ROOT / "graphs").glob("*.yaml")}
    assert set(names("experiments")) == {p.stem for p in (ROOT / "experiments").glob("*.yaml")}
    assert {"multi_agent", "car_color", "scout"} <= set(names("graphs"))
    assert {"fig6", "fig3", "claims"} <= set(names("experiments"))


def test_a_name_finds_the_builtin_from_an_empty_folder(empty, capsys):
    assert resolve("car_color", "graphs") == str(builtin_dir("graphs") / "car_color.yaml")
    assert resolve("graphs/car_color.yaml", "graphs") == str(builtin_dir("graphs") / "car_color.yaml")
    assert main(["validate", "car_color"]) == 0
    assert "4 modules" in capsys.readouterr().out


def test_a_path_wins_over_a_name(empty, capsys):
    (empty / "car_color.yaml").write_text("modules:\n  c: {class: Constant, params: {value: [1.0]}}\n")
    assert resolve("car_color.yaml", "graphs") == "car_color.yaml"
    assert main(["validate", "car_color.yaml"]) == 0
    assert "1 modules" in capsys.readouterr().out


def test_an_unknown_name_lists_the_names(empty, capsys):
    assert main(["run", "car_colour"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "did you mean 'car_color'?" in err and "multi_agent" in err and "swarm" in err
    assert main(["sweep", "fig66"]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'fig6'?" in err and "fig9" in err


def test_graphs_lists_every_builtin_with_its_description(capsys):
    assert main(["graphs"]) == 0
    out = capsys.readouterr().out
    for kind in ("graphs", "experiments"):
        for name in names(kind):
            line = next(row for row in out.splitlines() if row.split()[:1] == [name])
            assert len(line.split(None, 1)[1]) > 10, line          # a description, not just the name
    assert "four scouts learning to predict two guards" in out       # multi_agent.yaml's description:


def test_a_copied_graph_runs_from_another_folder(empty, capsys):
    assert main(["copy", "multi_agent", "mywork"]) == 0
    assert sorted(p.name for p in (empty / "mywork").iterdir()) == ["multi_agent.yaml", "scout.yaml"]
    # editable: the copy's own group file is the one used
    scout = empty / "mywork" / "scout.yaml"
    scout.write_text(scout.read_text().replace("fov: 60", "fov: 90"))
    elsewhere = empty / "elsewhere"
    elsewhere.mkdir()
    graph = load_graph(str(empty / "mywork" / "multi_agent.yaml"))
    assert graph.instances["scout1.visual_filter"].params["fov"] == 90
    assert str(empty / "mywork" / "scout.yaml") in {str(Path(g.file)) for g in graph.groups.values()}
    assert main(["run", str(empty / "mywork" / "multi_agent.yaml"), "--ticks", "3", "-q"]) == 0
    # nothing is overwritten
    assert main(["copy", "multi_agent", "mywork"]) == 2
    assert "would overwrite" in capsys.readouterr().err


def test_a_copied_spec_rewrites_its_graph_reference(empty, capsys):
    assert main(["copy", "fig6", "specs"]) == 0
    text = (empty / "specs" / "fig6.yaml").read_text()
    assert "graph: multi_agent.yaml" in text and "../graphs" not in text
    assert (empty / "specs" / "scout.yaml").is_file()
    spec = load_spec(empty / "specs" / "fig6.yaml")
    assert spec["graph"] == str((empty / "specs" / "multi_agent.yaml").resolve())


def test_a_copied_plugin_graph_keeps_its_plugin(empty):
    assert main(["copy", "demo", "d"]) == 0
    assert (empty / "d" / "plugins" / "accumulate.py").is_file()
    assert main(["run", "d/demo.yaml", "--ticks", "2", "-q"]) == 0


def test_a_group_or_plugin_missing_beside_the_graph_is_found_among_the_builtins(empty):
    shutil.copy(ROOT / "graphs" / "multi_agent.yaml", empty / "my_multi.yaml")
    graph = load_graph("my_multi.yaml")
    assert Path(graph.groups["scout1"].file) == builtin_dir("graphs") / "scout.yaml"
    shutil.copy(ROOT / "graphs" / "demo.yaml", empty / "my_demo.yaml")
    assert "acc" in load_graph("my_demo.yaml").instances


def test_ikaros_py_path_comes_before_the_builtins(empty, monkeypatch):
    shutil.copy(ROOT / "graphs" / "multi_agent.yaml", empty / "my_multi.yaml")
    mine = empty / "lib"
    mine.mkdir()
    (mine / "scout.yaml").write_text((ROOT / "graphs" / "scout.yaml").read_text().replace("fov: 60", "fov: 120"))
    monkeypatch.setenv("IKAROS_PY_PATH", str(mine))
    graph = load_graph("my_multi.yaml")
    assert graph.instances["scout2.visual_filter"].params["fov"] == 120


def test_a_missing_group_says_where_it_looked(empty, monkeypatch):
    (empty / "g.yaml").write_text("modules:\n  s: {graph: nowhere.yaml}\n")
    monkeypatch.setenv("IKAROS_PY_PATH", str(empty / "lib"))
    with pytest.raises(GraphError) as err:
        load_graph("g.yaml")
    text = str(err.value)
    assert text.startswith("g.yaml:2: group file not found")
    assert "IKAROS_PY_PATH" in text and "built-in graphs" in text and str(builtin_dir("graphs")) in text
    (empty / "p.yaml").write_text("plugins: [plugins/nothing.py]\nmodules: {}\n")
    with pytest.raises(GraphError) as err:
        load_graph("p.yaml")
    assert "p.yaml:1: plugin file not found" in str(err.value) and "built-in graphs" in str(err.value)


def test_sweep_set_overrides_spec_keys_with_the_files_checks():
    spec = load_spec(ROOT / "experiments" / "fig6.yaml", overrides={"seeds": "2", "ticks": "920"})
    assert spec["seeds"] == [0, 1] and spec["ticks"] == 920
    plain = load_spec(ROOT / "experiments" / "fig6.yaml")
    assert plain["seeds"] == list(range(10))
    with pytest.raises(GraphError) as err:
        load_spec(ROOT / "experiments" / "fig6.yaml", overrides={"ticks": "-5"})
    assert str(err.value).startswith("--set: --set ticks=-5: 'ticks' must be a positive integer")
    with pytest.raises(GraphError) as err:
        load_spec(ROOT / "experiments" / "fig6.yaml", overrides={"sedes": "2"})
    assert "did you mean 'seeds'?" in str(err.value)


def test_sweep_set_on_the_command_line(empty, capsys):
    code = main(["sweep", "fig3", "--set", "ticks=300", "--set", "seeds=[3]", "--no-recordings", "-q"])
    assert code == 0
    index = (empty / "runs" / "fig3" / "sweep.json").read_text()
    assert '"default/seed3"' in index and '"ticks": 300' in index
    assert main(["sweep", "fig3", "--set", "seeds=x", "-q"]) == 2
    assert "--set seeds=x" in capsys.readouterr().err


def test_an_unknown_port_gets_a_did_you_mean():
    base = {"modules": {"c": {"class": "Constant", "params": {"value": [1.0]}}, "s": {"class": "Scale"},
                        "t": {"class": "AttentiveTracker"}}}

    def error(src, dst):
        with pytest.raises(GraphError) as err:
            load_graph({**base, "connections": [{"from": src, "to": dst}]})
        return err.value.message

    assert error("c.y", "s.input") == "unknown input 'input' of module 's' (Scale); did you mean 'x'?"
    assert error("c.yy", "s.x") == "unknown output 'yy' of module 'c' (Constant); did you mean 'y'?"
    assert error("c.y", "t.certainy") == ("unknown input 'certainy' of module 't' (AttentiveTracker); "
                                          "did you mean 'certainty'?")
    assert error("c.y", "t.input") == ("unknown input 'input' of module 't' (AttentiveTracker); "
                                       "its inputs: positions, certainties, position, certainty, observable")
