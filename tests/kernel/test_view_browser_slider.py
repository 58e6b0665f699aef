"""The page's slider widget (an Ikaros ``<widget class="slider-horizontal">`` in an .ikg), in headless
Chromium, as tests/kernel/test_view_browser.py: skipped without chromium, a failure under CI=true."""
from __future__ import annotations

import time

import pytest

import test_view_browser
from view_helpers import ServedRun, call

browser = test_view_browser.browser
page = test_view_browser.page

MODEL = """<group name="Top" stop="-1">
  <module class="Constant" name="K" data="1" />
  <module class="Scale" name="S" factor="2" />
  <module class="Constant" name="C" data="3" />
  <connection source="K.OUTPUT" target="S.INPUT" />
  <view name="V">
    <widget class="slider-horizontal" parameter=".Top.S.factor" min="0" max="5" step="0.5" title="gain" />
    <widget class="slider-horizontal" parameter="C.data" min="0" max="9" />
  </view>
</group>
"""


@pytest.fixture
def served(tmp_path):
    path = tmp_path / "slider.ikg"
    path.write_text(MODEL)
    run = ServedRun(path, paused=True)
    yield run
    run.close()


def test_graph_json_gives_the_slider_its_parameter_value(served):
    status, graph, _ = call(served.base, "/api/graph")
    assert status == 200
    views = graph["views"]
    assert views[0] == {"type": "slider", "parameter": "S.factor", "title": "gain", "min": 0.0, "max": 5.0,
                        "step": 0.5, "value": 2.0}
    assert views[1]["parameter"] == "C.data" and views[1]["value"] == [3.0]


def test_moving_an_ikaros_slider_sets_its_parameter_and_a_refusal_is_shown(page, served):
    page.goto(served.base + "/")
    page.wait_for_selector("body[data-ready='true']")
    slider = page.locator("input[type=range][data-slider='S.factor']")
    assert slider.get_attribute("min") == "0" and slider.get_attribute("max") == "5"
    assert slider.get_attribute("step") == "0.5" and slider.input_value() == "2"
    slider.fill("3.5")
    deadline = time.time() + 5
    while served.rt.built.modules["S"].factor != 3.5 and time.time() < deadline:
        time.sleep(0.05)
    assert served.rt.built.modules["S"].factor == 3.5
    page.wait_for_function("document.querySelector(\"[data-slider-number='S.factor']\").value === '3.5'")
    # Constant's data is not a run-time parameter here: the widget says so, the value stays
    page.locator("input[type=range][data-slider='C.data']").fill("7")
    page.wait_for_function("document.querySelectorAll('.widget.slider .readout')[1].textContent.includes('live')")
    assert served.rt.built.modules["C"].data.tolist() == [3.0]
    assert all("status of 400" in e for e in page.errors)
