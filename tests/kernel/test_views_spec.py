"""The `views:` key of graph files: checked with file:line, in the schema, shipped by the paper graphs."""
from __future__ import annotations

from pathlib import Path

import pytest

from ikaros_py import GraphError, load_graph
from ikaros_py.graph.views import resolve_views

ROOT = Path(__file__).resolve().parents[2]
PLUGIN = ROOT / "tests" / "kernel" / "plugins" / "view_modules.py"

HEAD = f"""\
plugins: [{PLUGIN}]
params: {{walls: [[0, 0, 1, 1]]}}
modules:
  ramp:    {{class: Ramp}}
  picture: {{class: Picture}}
views:
"""


@pytest.mark.parametrize("views, line, message", [
    ("  - {type: plott, signals: [ramp.y]}\n", 7, "unknown widget type 'plott'; did you mean 'plot'?"),
    ("  - {type: plot, signals: [ramp.yy]}\n", 7, "unknown output 'ramp.yy'; did you mean 'ramp.y'?"),
    ("  - {type: plot}\n", 7, "a plot widget needs 'signals'"),
    ("  - {type: table, signals: ['nope.*']}\n", 7, "pattern 'nope.*' matches no output"),
    ("  - type: image\n    image: picture.image\n    overlays:\n      - {output: picture.spot}\n"
     "      - {output: picture.spt}\n", 11, "unknown output 'picture.spt'"),
    ("  - {type: image, image: 'picture.*'}\n", 7, "give one output here, not a pattern"),
    ("  - type: arena\n    bounds: [0, 0, 1]\n    layers: []\n", 8, "'bounds' must be [xmin, ymin, xmax, ymax]"),
    ("  - type: arena\n    layers:\n      - {kind: rects, param: wals}\n", 9, "unknown parameter 'wals'"),
    ("  - type: arena\n    layers:\n      - {kind: blobs, output: ramp.y}\n", 9, "needs 'kind', one of rects"),
    ("  - type: arena\n    layers:\n      - {kind: points, output: picture.spot, param: walls}\n", 9,
     "exactly one of 'output' or 'param'"),
    ("  - {type: plot, signals: [ramp.y], colour: red}\n", 7, "unknown key 'colour' in a plot widget"),
    ("  {type: plot}\n", 6, "'views' must be a list"),
])
def test_bad_views_are_reported_with_their_line(tmp_path, views, line, message):
    path = tmp_path / "g.yaml"
    path.write_text(HEAD + views)
    with pytest.raises(GraphError) as err:
        load_graph(path)
    assert err.value.line == line and message in err.value.message, str(err.value)
    assert err.value.file == str(path)


def test_views_are_resolved_against_outputs_and_parameters(tmp_path):
    path = tmp_path / "g.yaml"
    path.write_text(HEAD + "  - type: arena\n    bounds: [0, 0, 2, 2]\n    layers:\n"
                    "      - {kind: rects, param: walls, color: '#888'}\n"
                    "      - {kind: points, output: 'picture.*', marker: cross}\n"
                    "      - {kind: bodies, param: ramp.gain}\n")
    graph = load_graph(path)
    assert graph.views[0]["layers"][1] == {"kind": "points", "output": "picture.*", "marker": "cross"}
    views = resolve_views(graph.views, ["picture.spot", "picture.image", "ramp.y"],
                          lambda n: graph.params[n] if n in graph.params else graph.instances["ramp"].params["gain"])
    layers = views[0]["layers"]
    assert layers[0]["value"] == [[0, 0, 1, 1]] and layers[1]["outputs"] == ["picture.spot", "picture.image"]
    assert layers[2]["value"] == 1.0


def test_paper_graphs_ship_views_and_the_schema_accepts_them():
    jsonschema = pytest.importorskip("jsonschema")
    import yaml

    from ikaros_py.graph.schema import graph_schema
    schema = graph_schema()
    for name, kinds in (("car_color.yaml", {"image", "plot"}), ("multi_agent.yaml", {"arena", "plot"})):
        graph = load_graph(ROOT / "graphs" / name)
        assert kinds <= {v["type"] for v in graph.views}, name
        jsonschema.validate(yaml.safe_load((ROOT / "graphs" / name).read_text()), schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"views": [{"type": "plot", "signals": ["a.b"], "colour": "red"}]}, schema)
    from ikaros_py.graph.views import COMMON_KEYS, WIDGETS
    assert set(schema["properties"]["views"]["items"]["properties"]) == \
        set(COMMON_KEYS) | {k for keys in WIDGETS.values() for k in keys}


def test_describe_shows_live_parameters(capsys):
    from ikaros_py.cli import main
    assert main(["describe", "CooperativeFusion"]) == 0
    assert "str in {reliability, certainty, best, mean}, live" in capsys.readouterr().out
    assert main(["describe", "EpuckSim"]) == 0
    assert ", live" not in capsys.readouterr().out
