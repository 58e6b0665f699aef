"""The live page in headless Chromium (Debian's chromium, driven by Playwright for Python).

Skipped on a developer machine without chromium; in CI (``CI=true``, see .ci/run, which
installs it) a missing browser is a failure, never a silent skip.
"""
from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]
ROOT = Path(__file__).resolve().parents[2]


def _unavailable(why):
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"browser tests cannot run in CI: {why}")
    pytest.skip(why)


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("playwright is not installed (pip install -e '.[dev]')")
    if not os.path.exists(CHROMIUM):
        _unavailable(f"{CHROMIUM} is missing (apt-get install chromium)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1500, "height": 1000})
    pg = context.new_page()
    pg.errors = []
    pg.requests = []
    pg.on("request", lambda r: pg.requests.append(r.url))
    pg.on("console", lambda m: pg.errors.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: pg.errors.append(str(e)))
    yield pg
    context.close()


@pytest.fixture
def served(tmp_path):
    from view_helpers import GRAPH, ServedRun
    graph = tmp_path / "g.yaml"
    graph.write_text(GRAPH)
    runs = []

    def start(path=graph, **kw):
        runs.append(ServedRun(path, **kw))
        return runs[-1]
    yield start
    for run in runs:
        run.close()


def _tick(page) -> int:
    return int(page.text_content("#tick"))


def test_live_page_shows_the_graph_plots_steps_and_edits(page, served):
    run = served(realtime=True)
    page.goto(run.base + "/")
    page.wait_for_selector("[data-module='noise']")
    page.wait_for_selector("body[data-ready='true']")          # every control wired
    tree = page.text_content("#tree")
    assert all(name in tree for name in ("ramp", "picture", "noise", "Ramp", "Picture"))
    assert page.locator(".widget").count() == 3                    # the graph's views, without clicking

    # pick an output (in the diagram, a module, then its output): a plot of it appears and fills
    page.click("svg#graph-diagram [data-module='noise']")
    page.click("[data-output='noise.y']")
    plot = page.locator(".widget.plot[data-signals='noise.y']")
    assert plot.count() == 1
    assert page.is_checked("#realtime")
    page.click("#play")                                             # real time: 20 ticks/s, sampled ~10/s
    page.wait_for_function("document.querySelector(\".widget.plot[data-signals='noise.y']\").dataset.samples > 5")
    assert page.text_content("#state") == "running"
    page.click("#realtime")                                         # as fast as possible
    page.wait_for_function("document.querySelector('#realtime').checked === false")
    deadline = time.monotonic() + 10          # the box changes at once, the POST that tells the run may lag
    while run.bridge.realtime and time.monotonic() < deadline:
        time.sleep(0.05)
    assert run.bridge.realtime is False

    # pause, then step: exactly one tick each
    page.click("#pause")
    page.wait_for_function("document.querySelector('#state').textContent === 'paused'")
    time.sleep(0.3)
    before = _tick(page)
    assert before == run.rt.clock.tick
    page.click("#step")
    page.wait_for_function(f"document.querySelector('#tick').textContent === '{before + 1}'")
    page.click("#step")
    page.wait_for_function(f"document.querySelector('#tick').textContent === '{before + 2}'")
    assert run.rt.clock.tick == before + 2

    # a parameter edit reaches the module at the next tick; a bad one shows a message and changes nothing
    field = page.locator("[data-param='ramp.gain']")
    field.fill("4.5")
    field.press("Enter")
    deadline = time.time() + 5
    while run.rt.built.modules["ramp"].gain != 4.5 and time.time() < deadline:
        time.sleep(0.05)
    assert run.rt.built.modules["ramp"].gain == 4.5
    page.wait_for_function("document.querySelector(\"[data-param='ramp.gain']\").dataset.applied === '4.5'")
    assert page.errors == []
    field.fill("lots")
    field.press("Enter")
    page.wait_for_selector("#param-error:not(.hidden)")
    assert "expects a number" in page.text_content("#param-error")
    assert run.rt.built.modules["ramp"].gain == 4.5
    assert len(page.errors) == 1 and "status of 400" in page.errors[0]     # the refused edit's answer
    page.errors.clear()
    page.click("#step")
    page.wait_for_function(f"document.querySelector('#tick').textContent === '{before + 3}'")
    assert run.rt["ramp.y"] == 4.5 * (before + 2)

    # the image view shows the picture's frames
    page.wait_for_function("document.querySelector('.widget.image img').naturalWidth === 32")
    assert page.errors == []

    page.click("#stop")
    page.wait_for_function("document.querySelector('#state').textContent === 'stopped'")
    assert "complete up to tick" in page.text_content("#message")
    assert page.errors == []
    # nothing is fetched from anywhere but the server (the favicon is a data: URL)
    assert page.requests and all(u.startswith(run.base + "/") or u.startswith("data:") for u in page.requests)


def test_replay_timeline_seeks(page, tmp_path):
    from view_helpers import GRAPH

    from ikaros_py import Runtime, load_graph
    from ikaros_py.view.recording_view import ReplaySource
    from ikaros_py.view.server import PageServer
    graph = tmp_path / "g.yaml"
    graph.write_text(GRAPH)
    rt = Runtime(load_graph(graph), seed=0)
    rt.run(80, record=tmp_path / "rec")
    rt.close()
    server = PageServer(ReplaySource(tmp_path / "rec"), "127.0.0.1", 0).start()
    try:
        page.goto(f"http://127.0.0.1:{server.port}/")
        page.wait_for_selector("[data-module='ramp']")
        page.wait_for_selector("body[data-ready='true']")      # the timeline listens from now on
        assert page.is_visible("#timeline") and not page.is_visible("#realtime")
        page.eval_on_selector("#timeline", "t => { t.value = 42; t.dispatchEvent(new Event('input')); "
                                           "t.dispatchEvent(new Event('change')); }")
        page.wait_for_function("document.querySelector('#tick').textContent === '42'")
        # the plot shows the recorded window up to the cursor (20 s = every tick so far)
        page.wait_for_function("document.querySelector('.widget.plot').dataset.samples === '43'")
        from ikaros_py import load_recording
        expected = load_recording(tmp_path / "rec")["noise.y"][42].tolist()
        page.wait_for_function("""exp => { const cell = document.querySelector('.widget.table td.v');
            const shown = cell.textContent.trim().split(/\\s+/).map(Number);
            return exp.every((e, i) => Math.abs(e - shown[i]) < 1e-3); }""", arg=expected)
        page.click("#step")
        page.wait_for_function("document.querySelector('#tick').textContent === '43'")
        page.select_option("#speed", "50")
        page.click("#play")
        page.wait_for_function("document.querySelector('#tick').textContent === '79'")   # plays to the end
        assert page.errors == []
    finally:
        server.close()


def _drawn_pixels(page, selector) -> int:
    """How many pixels of a canvas differ from its background (it shows something)."""
    return page.evaluate("""sel => { const c = document.querySelector(sel), g = c.getContext('2d');
        const d = g.getImageData(0, 0, c.width, c.height).data; let n = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i] !== d[0] || d[i+1] !== d[1] || d[i+2] !== d[2]) n++;
        return n; }""", selector)


def test_screenshot_during_the_multi_agent_run(page, served, tmp_path):
    """Fig. 5 live: the arena shows the robots moving; a screenshot is taken (IKAROS_SCREENSHOTS=DIR keeps it)."""
    # more ticks than the graph's 4600, paced at 20x real time: unpaced, the simulation now runs
    # thousands of ticks a second, more than the plot's window (90 s of sim time) between two of
    # the page's polls, so the plot never holds more than a sample or two
    run = served(ROOT / "graphs" / "multi_agent.yaml", paused=False, ticks=10**7, realtime=True, speed=20)
    deadline = time.time() + 20
    while run.rt.clock.tick < 300 and time.time() < deadline:
        time.sleep(0.05)
    page.goto(run.base + "/")
    page.wait_for_selector(".widget.arena canvas")
    page.wait_for_function("document.querySelectorAll('.widget.plot')[0].dataset.samples > 3")
    first = run.bridge.snapshot.values["sim.poses"].copy()
    assert _drawn_pixels(page, ".widget.arena canvas") > 5000
    time.sleep(0.5)
    assert not np.array_equal(run.bridge.snapshot.values["sim.poses"], first)    # the guards moved
    shot = tmp_path / "multi_agent.png"
    page.screenshot(path=str(shot), full_page=True)
    assert shot.stat().st_size > 20000 and page.errors == []
    keep = os.environ.get("IKAROS_SCREENSHOTS")
    if keep:
        shutil.copy(shot, Path(keep) / "live_multi_agent.png")
