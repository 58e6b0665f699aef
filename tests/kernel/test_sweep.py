"""Sweeps: variants and grids of overrides, run in parallel, each into its own recording."""
import json

import pytest

from ikaros_py import GraphError
from ikaros_py.cli import main
from ikaros_py.sweep import load_spec, load_sweep, run_sweep


@pytest.fixture
def graph(write, plugin_file):
    return write("g.yaml", f"""
        plugins: [{plugin_file}]
        ticks: 20
        modules:
          c:   {{class: Constant, params: {{value: 1.0}}}}
          s:   {{class: Scale}}
          f:   {{class: FailAt, params: {{at: 1000}}}}
        connections: [{{from: c.y, to: s.x}}]
        record: [s.y, f.y]
    """)


def test_variants_and_grid_run_into_their_own_recordings(write, graph, tmp_path):
    spec = write("sweep.yaml", """
        graph: g.yaml
        ticks: 10
        set: {s.offset: 0.5}
        variants:
          double: {s.factor: 2}
        grid:
          s.factor: [3, -1]
          c.value: [1, 10]
    """)
    loaded = load_spec(spec)
    assert list(loaded["variants"]) == ["double", "factor=3__value=1", "factor=3__value=10",
                                        "factor=-1__value=1", "factor=-1__value=10"]
    summary = run_sweep(loaded, tmp_path / "out", workers=2)
    assert all(r["status"] == "complete" for r in summary["results"].values())
    sweep = load_sweep(tmp_path / "out")
    assert list(sweep) == list(loaded["variants"])
    assert sweep["double"].ticks == 10
    assert float(sweep["double"]["s.y"][-1]) == 2.5
    assert float(sweep["factor=-1__value=10"]["s.y"][-1]) == -9.5
    assert json.loads((tmp_path / "out" / "sweep.json").read_text())["results"]["double"]["ticks"] == 10


def test_a_failing_variant_is_reported_and_the_others_still_run(write, graph, tmp_path, capsys):
    spec = write("sweep.yaml", """
        graph: g.yaml
        variants:
          fine: {}
          breaks: {f.at: 5}
    """)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "-q"]) == 1
    err = capsys.readouterr().err
    assert "variant 'breaks'" in err and "raised at tick 5" in err
    sweep = load_sweep(tmp_path / "out")
    assert list(sweep) == ["fine"] and sweep["fine"].ticks == 20


def test_a_bad_override_fails_before_anything_runs(write, graph, tmp_path, capsys):
    spec = write("sweep.yaml", """
        graph: g.yaml
        variants:
          typo: {s.factr: 2}
    """)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "-q"]) == 2
    err = capsys.readouterr().err
    assert "variant 'typo'" in err and "did you mean 'factor'" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text,words", [
    ("variants: {a: {}}\n", "needs 'graph:'"),
    ("graph: g.yaml\n", "needs 'variants:' or 'grid:'"),
    ("graph: g.yaml\nvariants: {a: {}}\ntiks: 3\n", "did you mean 'ticks'"),
    ("graph: nowhere.yaml\nvariants: {a: {}}\n", "graph file not found"),
    ("graph: g.yaml\ngrid: {s.factor: 3}\n", "non-empty lists"),
])
def test_bad_specs(write, graph, text, words):
    spec = write("sweep.yaml", text)
    with pytest.raises(GraphError, match=words):
        load_spec(spec)


def test_every_shipped_experiment_loads_and_names_a_known_figure():
    from pathlib import Path

    from ikaros_py.figures import figure_catalog
    from ikaros_py.sweep import check_variants
    specs = sorted((Path(__file__).parents[2] / "experiments").glob("*.yaml"))
    assert {p.stem for p in specs} >= {"fig3", "fig6", "fig7", "fig8", "fig9", "uturn"}
    for path in specs:
        spec = load_spec(path)
        assert spec["figure"] in figure_catalog(), path
        check_variants(spec)                 # every override names a real parameter
