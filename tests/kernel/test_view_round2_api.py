"""The page's instruments without a browser: the diagram (page and `graph -o x.svg`), live history, the
new widget types checked at load, unit colours, slider bounds."""
from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import load_graph
from ikaros_py.errors import GraphError
from view_helpers import GRAPH, PLUGIN, ServedRun, call, require_view_extra

ROOT = Path(__file__).resolve().parents[2]
ROUND2 = Path(__file__).parent / "plugins" / "view_round2.py"

DIAL_GRAPH = f"""
tick_duration: 0.05
plugins: [{PLUGIN}, {ROUND2}]
modules:
  ramp: {{class: Ramp}}
  dial: {{class: Dial}}
views:
  - {{type: bar, signals: [dial.probs], labels: [a, b, c], ymin: 0, ymax: 1}}
  - {{type: heatmap, signal: dial.grid}}
  - {{type: raster, signals: [dial.events], labels: [third, fifth], window: 5}}
  - {{type: polar, signals: [dial.angle]}}
  - {{type: text, title: probabilities, signals: [dial.probs]}}
  - {{type: plot, signals: [ramp.y], window: 30}}
"""


@pytest.fixture(autouse=True)
def _view_extra():
    require_view_extra()


def test_graph_svg_is_the_pages_diagram(tmp_path):
    """`ikaros-py graph -o x.svg` writes the diagram the page shows: one node per instance,
    one wire per connection, delays labelled, groups as boxes."""
    from ikaros_py.cli import main
    from ikaros_py.view.bridge import LiveBridge
    from ikaros_py.view.server import PageServer
    from ikaros_py import Runtime
    path = ROOT / "graphs" / "multi_agent.yaml"
    out = tmp_path / "x.svg"
    assert main(["graph", str(path), "-o", str(out)]) == 0
    svg = out.read_text()
    g = load_graph(path)
    assert svg.startswith("<svg") and 'id="graph-diagram"' in svg
    assert sorted(re.findall(r'data-module="([^"]+)"', svg)) == sorted(g.instances)
    wires = re.findall(r'data-connection="([^"]+)" data-delay="(\d+)"', svg)
    want = sorted((f"{c.source_port}-&gt;{c.target_port}", str(c.delay)) for c in g.connections)
    assert sorted(wires) == want and len(wires) == 86
    assert svg.count(">delay 1</text>") == sum(1 for c in g.connections if c.delay == 1) > 0
    assert sorted(re.findall(r'data-group="([^"]+)" data-collapsed="false"', svg)) == sorted(g.groups)
    # the page's route serves the same drawing
    rt = Runtime(g, seed=0)
    server = PageServer(LiveBridge(rt, paused=True), "127.0.0.1", 0).start()
    try:
        base = f"http://127.0.0.1:{server.port}"
        status, body, headers = call(base, "/api/diagram.svg?expand=all")
        assert status == 200 and headers["content-type"].startswith("image/svg+xml")
        assert body.decode() == svg
        # closed groups: one box each, wires to their members end on it, wires inside are not drawn
        closed = call(base, "/api/diagram.svg?expand=scout1")[1].decode()
        assert 'data-group="scout2" data-collapsed="true"' in closed
        assert 'data-module="scout1.head"' in closed and 'data-module="scout2.head"' not in closed
        inside = sum(1 for c in g.connections if c.source.startswith("scout2.") and c.target.startswith("scout2."))
        assert closed.count("data-connection=") == 86 - 3 * inside
    finally:
        server.close()
        rt.close()


def test_a_recordings_diagram_is_drawn_from_its_own_description(tmp_path):
    """`view` draws the same diagram as the live page from what the recording keeps of its
    graph (meta.json's description): every module, every wire and its delay, no graph load."""
    from ikaros_py import Runtime
    from ikaros_py.diagram import to_svg
    from ikaros_py.view.recording_view import ReplaySource
    from ikaros_py.view.server import PageServer
    g = load_graph(ROOT / "graphs" / "multi_agent.yaml")
    rt = Runtime(g, seed=0)
    rt.run(3, record=tmp_path / "rec")
    rt.close()
    live = to_svg(g, "all")
    server = PageServer(ReplaySource(tmp_path / "rec"), "127.0.0.1", 0).start()
    try:
        status, body, _ = call(f"http://127.0.0.1:{server.port}", "/api/diagram.svg?expand=all")
    finally:
        server.close()
    assert status == 200
    svg = body.decode()
    for pattern in (r'data-module="([^"]+)"', r'data-connection="([^"]+)" data-delay="(\d+)"',
                    r'data-group="([^"]+)"'):
        assert sorted(re.findall(pattern, svg)) == sorted(re.findall(pattern, live)), pattern
    assert len(re.findall(r'data-module="', svg)) == len(g.instances)


def test_layers_follow_the_delay0_order():
    """Left to right along every delay-0 wire inside a group (the layered layout)."""
    from ikaros_py.diagram import layout
    g = load_graph(ROOT / "graphs" / "multi_agent.yaml")
    _, where = layout(g)
    for c in g.connections:
        if c.delay == 0 and where[c.source].kind == where[c.target].kind == "module":
            assert where[c.source].x + where[c.source].w <= where[c.target].x, (c.source, c.target)
    # boxes of different groups never overlap
    boxes = [b for b in layout(g)[0].walk() if b.kind == "group" and b.name]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert a.x + a.w <= b.x or b.x + b.w <= a.x or a.y + a.h <= b.y or b.y + b.h <= a.y


def test_unit_colours_are_distinct_and_claimed_by_single_unit_layers():
    from ikaros_py.diagram import unit_colors
    g = load_graph(ROOT / "graphs" / "multi_agent.yaml")
    colors = unit_colors(g, g.views)
    scouts = [colors[f"scout{i}"] for i in range(1, 5)]
    assert len(set(scouts)) == 4
    assert colors["fusion"] == "#2ca02c"                  # the pooled prediction's own green
    assert len(set(colors.values())) == len(colors)


def test_live_history_serves_the_past_at_once(tmp_path):
    """A live run keeps what the views show: the ramp's kept values are its own (y = t / dt)."""
    graph = tmp_path / "g.yaml"
    graph.write_text(GRAPH)
    run = ServedRun(graph, paused=False, realtime=True, speed=4)
    try:
        deadline = time.time() + 20
        while run.rt.clock.tick < 120 and time.time() < deadline:
            time.sleep(0.05)
        status, body, _ = call(run.base, "/api/history?names=ramp.y,noise.y&seconds=60")
        assert status == 200
        times, ys = np.array(body["time"]), np.array(body["values"]["ramp.y"], dtype=float)
        assert len(times) >= 8 and np.all(np.diff(times) > 0)          # ~10 a second since the start
        assert np.allclose(ys[:, 0], times / 0.05)             # the values of those ticks, not a copy of now
        assert times[-1] <= (run.rt.clock.tick - 1) * 0.05
        assert np.array(body["values"]["noise.y"], dtype=float).shape[1] == 3
        assert call(run.base, "/api/history?names=nope.y")[0] == 404
    finally:
        run.close()


def test_history_is_bounded_to_60_simulated_seconds(tmp_path, monkeypatch):
    from ikaros_py.view import bridge as bridge_mod
    monkeypatch.setattr(bridge_mod, "SNAPSHOT_HZ", 1e9)        # a snapshot every batch (one tick, paced)
    monkeypatch.setattr(bridge_mod, "HISTORY_SNAPSHOTS", 10**5)
    graph = tmp_path / "g.yaml"
    graph.write_text(GRAPH)
    run = ServedRun(graph, paused=False, realtime=True, speed=2000, ticks=2000)
    try:
        deadline = time.time() + 30
        while not run.bridge.finished and time.time() < deadline:
            time.sleep(0.05)
        h = list(run.bridge._history)
        times = [t for t, _ in h]
        assert times[-1] - times[0] <= bridge_mod.HISTORY_SECONDS
        assert times[-1] - times[0] >= bridge_mod.HISTORY_SECONDS - 5      # and it did keep about that
        assert all("picture.image" not in kept for _, kept in h)          # images have no history
        assert "ramp.y" in h[-1][1]
    finally:
        run.close()


def test_live_params_carry_their_bounds(tmp_path):
    graph = tmp_path / "g.yaml"
    graph.write_text(DIAL_GRAPH)
    run = ServedRun(graph)
    try:
        params = call(run.base, "/api/params")[1]
        assert params["dial.rate"]["min"] == 0.0 and params["dial.rate"]["max"] == 2.0
        assert params["dial.mode"]["choices"] == ["a", "b"]
        assert params["ramp.gain"]["min"] is None
        desc = call(run.base, "/api/graph")[1]
        assert [v["type"] for v in desc["views"]] == ["bar", "heatmap", "raster", "polar", "text", "plot"]
        assert desc["views"][1]["available"] is True
        assert set(desc["colors"]) == {"ramp", "dial"} and desc["colors"]["ramp"] != desc["colors"]["dial"]
    finally:
        run.close()


@pytest.mark.parametrize("view, message", [
    ("{type: bars, signals: [dial.probs]}", "unknown widget type 'bars'"),
    ("{type: heatmap, signals: [dial.grid]}", "unknown key 'signals'"),
    ("{type: heatmap, signal: dial.nope}", "unknown output 'dial.nope'"),
    ("{type: heatmap, signal: 'dial.*'}", "give one output here"),
    ("{type: bar, signals: [dial.probs], ymin: 1, ymax: 0}", "'ymin' must be below 'ymax'"),
    ("{type: raster, signals: [dial.events], threshold: high}", "'threshold' must be a number"),
    ("{type: polar, signals: [dial.angle], labels: one}", "'labels' must be a list of strings"),
    ("{type: text, signals: [dial.probs], width: 10}", "'width' is a place on the page"),
    ("{type: polar}", "a polar widget needs 'signals'"),
])
def test_new_widget_types_are_checked_at_load(tmp_path, view, message):
    text = DIAL_GRAPH.split("views:")[0] + f"views:\n  - {{type: plot, signals: [ramp.y]}}\n  - {view}\n"
    path = tmp_path / "g.yaml"
    path.write_text(text)
    with pytest.raises(GraphError) as err:
        load_graph(path)
    assert message in err.value.message
    assert err.value.line == text.splitlines().index(f"  - {view}") + 1


def test_every_widget_type_is_documented_in_the_readme():
    from ikaros_py.graph.views import WIDGETS
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## The live page"):]
    for kind in WIDGETS:
        assert f"`{kind}`" in section, kind
