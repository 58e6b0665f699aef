"""The page as an instrument, in headless Chromium: one test per feature (Debian's chromium, Playwright).

As tests/kernel/test_view_browser.py: skipped without chromium on a developer machine, a
failure in CI (``CI=true``).  IKAROS_SCREENSHOTS=DIR keeps the README's screenshots.
"""
from __future__ import annotations

import os
import re
import shutil
import time
from pathlib import Path

import pytest

import test_view_browser
from test_view_browser import ROOT, _drawn_pixels
from test_view_round2_api import DIAL_GRAPH
from view_helpers import GRAPH, ServedRun, call

MULTI = ROOT / "graphs" / "multi_agent.yaml"
browser = test_view_browser.browser          # the same fixtures: chromium, fail-not-skip under CI=true
page = test_view_browser.page


@pytest.fixture
def served(tmp_path):
    runs = []

    def start(text_or_path=GRAPH, **kw):
        path = text_or_path
        if isinstance(text_or_path, str):
            path = tmp_path / f"g{len(runs)}.yaml"
            path.write_text(text_or_path)
        runs.append(ServedRun(path, **kw))
        return runs[-1]
    yield start
    for run in runs:
        run.close()


def _wait_ticks(run, n, seconds=30):
    deadline = time.time() + seconds
    while run.rt.clock.tick < n and time.time() < deadline:
        time.sleep(0.05)
    assert run.rt.clock.tick >= n


def _keep(shot: Path, name: str):
    keep = os.environ.get("IKAROS_SCREENSHOTS")
    if keep:
        shutil.copy(shot, Path(keep) / name)


# 1 -----------------------------------------------------------------------------------------
def test_1_diagram_nodes_wires_groups_and_clicks(page, served):
    from ikaros_py import load_graph
    g = load_graph(MULTI)
    run = served(MULTI, paused=True)
    page.goto(run.base + "/?expand=all")
    page.wait_for_selector("body[data-ready='true']")
    svg = page.locator("svg#graph-diagram")
    assert svg.count() == 1
    shown = sorted(page.eval_on_selector_all("svg#graph-diagram [data-module]", "es => es.map(e => e.dataset.module)"))
    assert shown == sorted(g.instances)
    wires = page.eval_on_selector_all("svg#graph-diagram [data-connection]",
                                      "es => es.map(e => [e.dataset.connection, e.textContent])")
    assert sorted(w for w, _ in wires) == sorted(f"{c.source_port}->{c.target_port}" for c in g.connections)
    delayed = {f"{c.source_port}->{c.target_port}" for c in g.connections if c.delay}
    assert delayed and all(("delay 1" in text) == (w in delayed) for w, text in wires)
    # a laid-out picture: modules at many different places, groups as boxes around their members
    boxes = page.eval_on_selector_all("svg#graph-diagram [data-module] rect",
                                      "es => es.map(e => [e.x.baseVal.value, e.y.baseVal.value])")
    assert len({x for x, _ in boxes}) >= 5 and len({y for _, y in boxes}) >= 5

    # closing a group: one box, its members gone; opening it again brings them back
    page.click("svg#graph-diagram [data-group='scout2'] .head")
    page.wait_for_selector("svg#graph-diagram [data-group='scout2'][data-collapsed='true']")
    assert page.locator("svg#graph-diagram [data-module='scout2.head']").count() == 0
    page.click("svg#graph-diagram [data-group='scout2'][data-collapsed='true']")
    page.wait_for_selector("svg#graph-diagram [data-module='scout2.head']")

    # clicking a node lists its outputs and parameters; clicking an output opens its widget
    page.click("svg#graph-diagram [data-module='scout1.attentive_tracker']")
    info = page.locator("#node-info")
    assert "AttentiveTracker" in info.text_content()
    assert "matching_radius" in info.text_content() and "alpha" in info.text_content()
    outs = page.eval_on_selector_all("#node-info [data-output]", "es => es.map(e => e.dataset.output)")
    assert "scout1.attentive_tracker.certainty" in outs
    before = page.locator(".widget").count()
    page.click("#node-info [data-output='scout1.attentive_tracker.certainty']")
    page.wait_for_selector(".widget.plot[data-signals='scout1.attentive_tracker.certainty']")
    assert page.locator(".widget").count() == before + 1
    assert page.errors == []


def test_1_groups_start_closed(page, served):
    run = served(MULTI, paused=True)
    page.goto(run.base + "/")
    page.wait_for_selector("body[data-ready='true']")
    closed = page.eval_on_selector_all("svg#graph-diagram [data-collapsed='true']", "es => es.map(e => e.dataset.group)")
    assert sorted(closed) == ["scout1", "scout2", "scout3", "scout4"]
    assert page.locator("svg#graph-diagram [data-module='fusion']").count() == 1


# 2 -----------------------------------------------------------------------------------------
def test_2_a_page_opened_mid_run_shows_full_plots(page, served):
    run = served(GRAPH, paused=False, realtime=True, speed=4)       # 80 ticks/s, no client yet
    _wait_ticks(run, 200)
    t_open = run.rt.clock.tick
    page.goto(run.base + "/")
    page.wait_for_selector("body[data-ready='true']")
    # at once: the samples kept before the page existed (~10 a second since the start)
    n = int(page.get_attribute(".widget.plot[data-signals='ramp.y']", "data-samples"))
    assert n >= 15
    first_t = page.evaluate("S.widgets.find(w => w.spec.type === 'plot').samples[0][0]")
    assert first_t < 0.3 * t_open * 0.05
    assert page.errors == []


# 3 -----------------------------------------------------------------------------------------
def _rgb(css: str):
    css = css.strip()
    if css.startswith("#"):
        return tuple(int(css[i:i + 2], 16) for i in (1, 3, 5))
    return tuple(int(v) for v in re.findall(r"\d+", css)[:3])


def test_3_one_colour_per_group_everywhere(page, served, tmp_path):
    run = served(MULTI, paused=False, ticks=10**7, realtime=True, speed=20)
    _wait_ticks(run, 200)
    page.goto(run.base + "/")
    page.wait_for_selector("body[data-ready='true']")
    page.wait_for_selector(".widget.arena [data-legend=scout1] [data-swatch]")
    page.wait_for_selector(".widget.plot [data-legend=scout1] [data-swatch]")

    def swatch(sel):
        return _rgb(page.eval_on_selector(sel, "e => getComputedStyle(e).getPropertyValue('--c')"))
    arena = {u: swatch(f".widget.arena [data-legend={u}] [data-swatch]") for u in ("scout1", "scout2", "scout3", "scout4")}
    assert len(set(arena.values())) == 4                                 # four scouts, four colours
    for u, c in arena.items():
        assert swatch(f".widget.plot [data-legend={u}] [data-swatch]") == c   # the plots agree
        box = page.eval_on_selector(f"svg#graph-diagram [data-group='{u}'] rect:last-of-type",
                                    "e => e.getAttribute('stroke') || e.style.stroke")
        assert _rgb(box) == c                                            # so does the diagram
    # the pooled prediction is in the legend, in fusion's colour
    pooled = swatch('.widget.arena [data-legend="pooled prediction"] [data-swatch]')
    assert pooled == _rgb(page.evaluate("S.graph.colors.fusion"))
    # per-target lines named by target
    labels = page.evaluate("""() => [...document.querySelectorAll('.widget.plot')[0]
        .querySelectorAll('[data-legend=scout1]')].map(e => e.textContent)""")
    assert any(t.endswith("guard 0") for t in labels) and any(t.endswith("guard 1") for t in labels)
    # the arena really draws each scout in its colour (the body's fill)
    for c in arena.values():
        n = page.evaluate("""c => { const cv = document.querySelector('.widget.arena canvas'), g = cv.getContext('2d');
            const d = g.getImageData(0, 0, cv.width, cv.height).data; let n = 0;
            for (let i = 0; i < d.length; i += 4) if (d[i] === c[0] && d[i+1] === c[1] && d[i+2] === c[2]) n++;
            return n; }""", list(c))
        assert n > 20
    time.sleep(1.0)
    out = tmp_path / "live_multi_agent.png"
    page.screenshot(path=str(out), full_page=True)
    _keep(out, "live_multi_agent.png")
    assert page.errors == []


# 4 -----------------------------------------------------------------------------------------
def test_4_sliders_selects_and_a_refused_value_goes_back(page, served):
    run = served(DIAL_GRAPH, paused=True)
    page.goto(run.base + "/")
    page.wait_for_selector("body[data-ready='true']")
    slider = page.locator("input[type=range][data-param='dial.rate']")
    assert slider.get_attribute("min") == "0" and slider.get_attribute("max") == "2"
    number = page.locator("[data-param-number='dial.rate']")
    assert number.input_value() == "0.5" and slider.input_value() == "0.5"
    slider.fill("1.5")                       # a range input's fill sets the value and fires input/change
    deadline = time.time() + 5
    while run.rt.built.modules["dial"].rate != 1.5 and time.time() < deadline:
        time.sleep(0.05)
    assert run.rt.built.modules["dial"].rate == 1.5
    page.wait_for_function("document.querySelector(\"[data-param-number='dial.rate']\").value === '1.5'")
    # choices are a select
    page.select_option("select[data-param='dial.mode']", "b")
    deadline = time.time() + 5
    while run.rt.built.modules["dial"].mode != "b" and time.time() < deadline:
        time.sleep(0.05)
    assert run.rt.built.modules["dial"].mode == "b"
    # a refused value: the message, and the box goes back to the running value
    number.fill("5")
    number.press("Enter")
    page.wait_for_selector("#param-error:not(.hidden)")
    assert "<= 2" in page.text_content("#param-error")
    page.wait_for_function("document.querySelector(\"[data-param-number='dial.rate']\").value === '1.5'")
    assert slider.input_value() == "1.5" and run.rt.built.modules["dial"].rate == 1.5
    assert all("status of 400" in e for e in page.errors)


# 5 -----------------------------------------------------------------------------------------
def test_5_layouts_move_resize_close_save_and_load_back(page, served, tmp_path):
    from ikaros_py import load_graph
    text = DIAL_GRAPH
    run = served(text, paused=False, realtime=True, speed=2)
    _wait_ticks(run, 40)
    page.goto(run.base + "/")
    page.wait_for_selector("body[data-ready='true']")
    n = page.locator(".widget").count()
    assert n == 6
    plot = page.locator(".widget.plot")
    place = "() => { const r = document.querySelector('.widget.plot'); return [r.offsetLeft, r.offsetTop]; }"
    left0, top0 = page.evaluate(place)
    box = plot.bounding_box()
    head = plot.locator("h3").bounding_box()
    # move: drag by the title
    page.mouse.move(head["x"] + 20, head["y"] + 5)
    page.mouse.down()
    page.mouse.move(head["x"] + 120, head["y"] + 65, steps=5)
    page.mouse.up()
    moved = plot.bounding_box()
    assert abs(moved["x"] - box["x"] - 100) < 2 and abs(moved["y"] - box["y"] - 60) < 2
    # resize: drag the lower right corner
    grip = plot.locator("[data-action=resize]")
    grip.scroll_into_view_if_needed()
    moved, g = plot.bounding_box(), grip.bounding_box()
    page.mouse.move(g["x"] + 7, g["y"] + 7)
    page.mouse.down()
    page.mouse.move(g["x"] + 107, g["y"] + 57, steps=5)
    page.mouse.up()
    resized = plot.bounding_box()
    assert resized["width"] > moved["width"] + 60 and resized["height"] > moved["height"] + 30
    page.wait_for_function("""() => { const c = document.querySelector('.widget.plot canvas');
        return c.width > 600; }""")                              # the canvas follows the frame
    # per-widget window and y range
    page.fill(".widget.plot [data-control=window]", "5")
    page.press(".widget.plot [data-control=window]", "Enter")
    page.fill(".widget.plot [data-control=ymax]", "500")
    page.press(".widget.plot [data-control=ymax]", "Enter")
    # hover readout
    page.locator(".widget.plot canvas").scroll_into_view_if_needed()
    cv = page.locator(".widget.plot canvas").bounding_box()
    page.mouse.move(cv["x"] + cv["width"] - 20, cv["y"] + cv["height"] / 2)
    page.wait_for_function("document.querySelector('.widget.plot [data-readout]').textContent.includes('ramp.y =')")
    readout = page.text_content(".widget.plot [data-readout]")
    shown = float(readout.split("ramp.y =")[1])
    assert shown == round(float(readout.split("t =")[1].split("s")[0]) / 0.05)     # y = t / dt on the ramp
    # close one
    page.click(".widget.polar [data-action=close]")
    assert page.locator(".widget").count() == n - 1
    # save: a views: block the graph file takes as it is
    with page.expect_download() as dl:
        page.click("[data-action=save-layout]")
    block = Path(dl.value.path()).read_text()
    assert block.startswith("views:\n")
    saved = tmp_path / "saved.yaml"
    saved.write_text(text.split("views:")[0] + block)
    views = load_graph(saved).views
    assert [v["type"] for v in views] == ["bar", "heatmap", "raster", "text", "plot"]
    p = views[-1]
    assert p["window"] == 5 and p["ymax"] == 500 and p["signals"] == ["ramp.y"]
    assert [p["x"], p["y"]] == [left0 + 100, top0 + 60]
    assert abs(p["width"] - resized["width"]) <= 2 and abs(p["height"] - resized["height"]) <= 2
    assert views[0]["labels"] == ["a", "b", "c"]
    # and a page on that graph puts the widgets back where they were
    run2 = served(saved, paused=True)
    page.goto(run2.base + "/")
    page.wait_for_selector("body[data-ready='true']")
    again = page.locator(".widget.plot").bounding_box()
    assert abs(again["width"] - resized["width"]) <= 2 and page.evaluate(place) == [left0 + 100, top0 + 60]
    assert page.errors == []


# 6 -----------------------------------------------------------------------------------------
def test_6_bar_heatmap_raster_polar_text(page, served):
    run = served(DIAL_GRAPH, paused=False, realtime=True, speed=2)
    _wait_ticks(run, 30)
    page.goto(run.base + "/")
    page.wait_for_selector("body[data-ready='true']")
    time.sleep(1.0)
    for kind in ("bar", "heatmap", "raster", "polar"):
        assert _drawn_pixels(page, f".widget.{kind} canvas") > 300, kind
    # text: the values as text
    page.wait_for_function("document.querySelector('.widget.text td.v').textContent.trim() === '0.2  0.3  0.5'")
    # bar heights follow the values (0.2 < 0.3 < 0.5 of a fixed 0..1 axis): hover reads them out
    bb = page.locator(".widget.bar canvas").bounding_box()
    page.mouse.move(bb["x"] + bb["width"] * 0.9, bb["y"] + bb["height"] / 2)
    page.wait_for_function("document.querySelector('.widget.bar [data-readout]').textContent.endsWith('= 0.5')")
    assert "dial.probs c" in page.text_content(".widget.bar [data-readout]")
    # the heatmap's cell under the pointer: row 2, column 3 of arange(12) * (tick % 5)
    hb = page.locator(".widget.heatmap canvas").bounding_box()
    page.mouse.move(hb["x"] + hb["width"] * 0.9, hb["y"] + 5)
    page.wait_for_function("document.querySelector('.widget.heatmap [data-readout]').textContent.startsWith('[0, 3] =')")
    # the raster marks events: a third of the ticks in row one, a fifth in row two
    marks = page.evaluate("""() => { const w = S.widgets.find(w => w.spec.type === 'raster');
        return w.samples.filter(s => s[1]['dial.events'] && s[1]['dial.events'][0] > 0.5).length; }""")
    total = page.evaluate("S.widgets.find(w => w.spec.type === 'raster').samples.length")
    assert total >= 5 and 0 < marks < total
    legend = page.eval_on_selector_all(".widget.raster [data-legend]", "es => es.map(e => e.textContent)")
    assert legend == ["dial.events third", "dial.events fifth"]
    assert page.errors == []


# 7 -----------------------------------------------------------------------------------------
def test_7_replay_marks_param_edits_on_the_timeline(page, served, tmp_path):
    from ikaros_py.view.recording_view import ReplaySource
    from ikaros_py.view.server import PageServer
    run = served(GRAPH, paused=True, record=tmp_path / "rec")
    for _ in range(10):
        call(run.base, "/api/control", {"action": "step"})
    assert call(run.base, "/api/params", {"ramp.gain": 3})[0] == 200
    for _ in range(10):
        call(run.base, "/api/control", {"action": "step"})
    call(run.base, "/api/control", {"action": "stop"})
    run.close()
    server = PageServer(ReplaySource(tmp_path / "rec"), "127.0.0.1", 0).start()
    try:
        page.goto(f"http://127.0.0.1:{server.port}/")
        page.wait_for_selector("body[data-ready='true']")
        mark = page.locator("[data-param-change-tick='10']")
        mark.wait_for()
        assert "ramp.gain = 3" in mark.get_attribute("title")
        assert "values at the cursor" in page.text_content("#params").lower() + page.text_content("#param-note")
        page.wait_for_function("document.querySelector(\"[data-param='ramp.gain']\").value === '1'")  # cursor at 0
        assert page.locator("[data-param='ramp.gain']").is_disabled()
        mark.click()
        page.wait_for_function("document.querySelector('#tick').textContent === '10'")
        page.wait_for_function("document.querySelector(\"[data-param='ramp.gain']\").value === '3'", timeout=5000)
        assert page.errors == []
    finally:
        server.close()


# 8 -----------------------------------------------------------------------------------------
def test_8_after_stop_the_page_says_so_and_stops_polling(page, served):
    run = served(GRAPH, paused=False, realtime=True, speed=2)
    _wait_ticks(run, 20)
    page.goto(run.base + "/")
    page.wait_for_selector("body[data-ready='true']")
    page.click("#stop")
    page.wait_for_selector("body[data-ended='true']")
    run._thread.join(10)
    final = run.rt.clock.tick
    page.wait_for_function(f"document.querySelector('#message').textContent.includes('ended at tick {final}')")
    assert page.text_content("#tick") == str(final)
    time.sleep(0.5)
    run.server.close()                        # as `run --serve` does after Stop
    asked = len(page.requests)
    time.sleep(2.5)
    assert len(page.requests) - asked <= 1     # no more polling
    assert len(page.errors) <= 3
