"""Ikaros .ikg files: read into the same description as YAML, with Ikaros's meanings."""
import subprocess
import sys
import warnings

import numpy as np
import pytest
from ikg_helpers import PROBES, load, run

from ikaros_py.errors import GraphError


@pytest.fixture
def ikg(tmp_path):
    """ikg(text, name="m.ikg") -> the path of a written .ikg file."""
    def write(text, name="m.ikg"):
        path = tmp_path / name
        path.write_text(text)
        return path
    return write


def test_default_delay_is_one_and_stop_is_the_tick_count(ikg):
    g, rt, seen = run(ikg('''<group name="T" stop="3">
        <module class="Src" name="A" data="1, 2" step="1" />
        <module class="Probe" name="P" />
        <module class="Probe" name="Q" />
        <connection source="A.OUTPUT" target="P.INPUT" />
        <connection source="A.OUTPUT" target="Q.INPUT" delay="0" />
    </group>'''))
    assert g.ticks == 3 and g.ikaros and rt.tick_index == 3
    assert [c.delay for c in g.connections] == [1, 0]
    assert [p.tolist() for p in seen["P"]] == [[0, 0], [1, 2], [2, 3]]      # one tick late, zeros first
    assert [q.tolist() for q in seen["Q"]] == [[1, 2], [2, 3], [3, 4]]


def test_stop_zero_and_minus_one(ikg):
    g = load(ikg('<group name="T" stop="0"><module class="Src" name="A" /></group>'))
    assert g.ticks is None and g.ikaros_stop == 0
    g = load(ikg('<group name="T" stop="-1"><module class="Src" name="A" /></group>'))
    assert g.ticks is None and g.ikaros_stop == -1
    with pytest.raises(GraphError) as e:
        load(ikg('<group name="T"\n stop="1.5"><module class="Src" name="A" /></group>'))
    assert e.value.line == 2 and 'Invalid stop tick "1.5"' in e.value.message


def test_ticks_override_beats_stop(ikg):
    g = load(ikg('<group name="T" stop="7"><module class="Src" name="A" /></group>'), overrides={"ticks": "2"})
    assert g.ticks == 2


def test_tick_duration(ikg):
    g = load(ikg('<group name="T" tick_duration="0.25"><module class="Src" name="A" /></group>'))
    assert g.tick_duration == 0.25
    with pytest.raises(GraphError, match="Invalid tick duration"):
        load(ikg('<group name="T" tick_duration="0"><module class="Src" name="A" /></group>'))


def test_attributes_are_inherited_and_indirect(ikg):
    g = load(ikg('''<group name="T" step="2" base="3" other="@base" data="4, 5">
        <group name="G" step="7">
            <module class="Src" name="A" />
            <module class="Src" name="B" step="@base" data="@other" />
            <module class="Src" name="C" step="@base*10+1" />
        </group>
        <module class="Src" name="D" ignored_editor_attribute="12" x="40" />
    </group>'''))
    p = {n: i.params for n, i in g.instances.items()}
    assert p["G.A"]["step"] == 7 and p["G.A"]["data"].tolist() == [4, 5]     # innermost group wins
    assert p["G.B"]["step"] == 3 and p["G.B"]["data"].tolist() == [3]   # a matrix string of one number
    assert p["G.C"]["step"] == 31
    assert p["D"]["step"] == 2                     # attributes a class does not declare are ignored


def test_dotted_path_indirection(ikg):
    g = load(ikg('''<group name="Top" which="Blue">
        <group name="Blue" kind="Full" />
        <group name="Settings" type=".Top.@which.@kind">
            <group name="Full" value="0.5, 1" />
        </group>
        <module class="Src" name="A" data="Settings.@type.@value" />
        <module class="Src" name="B" data="{.Top.Settings.Full.value}" />
    </group>'''))
    assert g.instances["A"].params["data"].tolist() == [0.5, 1]
    assert g.instances["B"].params["data"].tolist() == [0.5, 1]


def test_class_indirection_and_comment_elements(ikg):
    g = load(ikg('''<group name="T" cls="Src">
        <module class="@cls" name="A" />
        <_module class="NoSuchClass" name="B" />
        <!-- an XML comment -->
    </group>'''))
    assert list(g.instances) == ["A"] and g.instances["A"].class_name == "Src"


def test_matrix_strings_ragged_rows_padded_and_comments(ikg):
    g = load(ikg('''<group name="T">
        <module class="Src" name="A" data="1, 2; 3" />
        <module class="Src" name="B" data="1, 2; # first row
3, 4 # second row" />
        <module class="Src" name="C" data="[[[1, 2], [3, 4]], [[5, 6], [7, 8]]]" />
    </group>'''))
    assert g.instances["A"].params["data"].tolist() == [[1, 2], [3, 0]]
    assert g.instances["B"].params["data"].tolist() == [[1, 2], [3, 4]]
    assert g.instances["C"].params["data"].shape == (2, 2, 2)


def test_inline_group_ports_stack(ikg):
    g, rt, seen = run(ikg('''<group name="T" stop="1">
        <module class="Src" name="A" data="1,2;3,4" />
        <module class="Src" name="B" data="5,6;7,8" />
        <group name="S">
            <input name="INPUT" stack="yes" />
            <module class="Probe" name="P" />
            <connection source="INPUT" target="P.INPUT" delay="0" />
        </group>
        <connection source="A.OUTPUT" target="S.INPUT" delay="0" />
        <connection source="B.OUTPUT" target="S.INPUT" delay="0" />
    </group>'''))
    assert seen["S.P"][0].tolist() == [[[1, 2], [3, 4]], [[5, 6], [7, 8]]]


def test_group_output_port_and_external_group(ikg, tmp_path):
    ikg('''<group name="Inner">
        <output name="OUT" />
        <module class="Src" name="A" data="@value" />
        <connection source="A.OUTPUT" target="OUT" delay="0" />
    </group>''', name="inner.ikg")
    g, rt, seen = run(ikg('''<group name="T" stop="1">
        <group name="E" external="inner.ikg" value="9, 8" />
        <module class="Probe" name="P" />
        <connection source="E.OUT" target="P.INPUT" delay="0" />
    </group>'''))
    assert seen["P"][0].tolist() == [9, 8]
    assert "E.A" in g.instances and str(tmp_path / "inner.ikg") in g.sources


def test_connection_label_is_kept(ikg):
    g = load(ikg('''<group name="T"><module class="Src" name="A" /><module class="Probe" name="P" />
        <connection source="A.OUTPUT" target="P.INPUT" label="signal" /></group>'''))
    assert g.connections[0].label == "signal"


def test_views_from_widgets_and_the_rest_warned_once(ikg):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        g = load(ikg('''<group name="T">
            <module class="Src" name="A" data="1, 2" />
            <view name="V">
                <widget class="plot" source="A.OUTPUT" title="A" x="10" />
                <widget class="button" command="x" />
                <widget class="button" command="y" />
                <widget class="table" source="A.OUTPUT" />
            </view>
        </group>'''))
    assert [v["type"] for v in g.views] == ["plot", "table"]
    ignored = [str(x.message) for x in w if "ignored" in str(x.message)]
    assert len(ignored) == 1 and "button" in ignored[0]


def test_ikaros_widgets_with_a_page_counterpart_become_views(ikg):
    """Ikaros's WebUI classes -> the page's types; sliders set one parameter (relative or
    Ikaros's absolute ``.Top.Group.Module.param``); what the page cannot show is reported."""
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        g = load(ikg('''<group name="T">
            <module class="Constant" name="K" data="1, 2; 3, 4" />
            <group name="G">
                <module class="Scale" name="S" factor="2" />
                <widget class="slider-horizontal" parameter=".T.G.S.factor" min="0" max="5" step="0.5" title="gain" />
                <widget class="slider-vertical" parameter=".T.Elsewhere.factor" />
            </group>
            <connection source="K.OUTPUT" target="G.S.INPUT" />
            <view name="V">
                <widget class="bar-graph" source="K.OUTPUT" labels="a, b" auto_range="no" y_min="0" y_max="4" />
                <widget class="heat-map" source="K.OUTPUT" value_min="0" value_max="4" />
                <widget class="grid" source="K.OUTPUT" value_min="2" value_max="1" />
                <widget class="event-raster" source="K.OUTPUT" threshold="2.5" />
                <widget class="polar-plot" source="K.OUTPUT" />
                <widget class="slider" parameter="G.S.factor" />
                <widget class="slider-horizontal" parameter="G.S.factor" count="2" />
                <widget class="heat-map" source="K.OUTPUT, K.OUTPUT" />
                <widget class="button" command="x" />
            </view>
        </group>'''))
    assert g.views == [
        {"type": "slider", "parameter": "G.S.factor", "title": "gain", "min": 0.0, "max": 5.0, "step": 0.5},
        {"type": "bar", "signals": ["K.OUTPUT"], "labels": ["a", "b"], "ymin": 0.0, "ymax": 4.0},
        {"type": "heatmap", "signal": "K.OUTPUT", "vmin": 0.0, "vmax": 4.0},
        {"type": "grid", "signal": "K.OUTPUT"},                 # an empty Ikaros range: the page's own
        {"type": "raster", "signals": ["K.OUTPUT"], "threshold": 2.5},
        {"type": "polar", "signals": ["K.OUTPUT"]},
        {"type": "slider", "parameter": "G.S.factor"}]
    ignored = [str(x.message) for x in w if "ignored" in str(x.message)]
    assert len(ignored) == 1
    assert all(k in ignored[0] for k in ("button", "heat-map", "slider-horizontal", "slider-vertical"))


def test_a_slider_names_an_existing_parameter(ikg):
    with pytest.raises(GraphError, match="views: unknown parameter 'K.nothing'"):
        load(ikg('''<group name="T"><module class="Constant" name="K" data="1" />
            <widget class="slider" parameter="K.nothing" /></group>'''))


@pytest.mark.parametrize("text, line, words", [
    ('<?xml version="1.0"?>\n<!DOCTYPE g [<!ENTITY x "y">]>\n<group name="T"/>', 2, "DOCTYPE"),
    ('<group name="T">\n<module class="Src" name="A" data="&x;" />\n</group>', 2, "XML"),
    ('<group name="T">\n<module class="Src" name="A"\n</group>', 3, "not well-formed"),
    ('<module name="T" class="Src"/>', 1, "must be <group>"),
    ('<group name="T">\n  <wrong/>\n</group>', 2, "unknown element <wrong>"),
    ('<group name="T">\n<module class="Src" name="A"/>\n<module class="Src" name="A"/>\n</group>', 3,
     "duplicate name"),
])
def test_bad_files_are_located_errors(ikg, text, line, words):
    path = ikg(text)
    with pytest.raises(GraphError) as e:
        load(path)
    assert e.value.file == str(path) and e.value.line == line and words in e.value.message


def test_nesting_depth_is_bounded(ikg):
    from ikaros_py.graph.yaml_lines import MAX_DEPTH
    deep = "<group name='g'>" * (MAX_DEPTH + 1) + "</group>" * (MAX_DEPTH + 1)
    with pytest.raises(GraphError, match="nested more than"):
        load(ikg(deep))


def test_cli_validate_and_located_exit_2(ikg):
    good = ikg('<group name="T" stop="2"><module class="Src" name="A" /><module class="Probe" name="P" />'
               '<connection source="A.OUTPUT" target="P.INPUT" /></group>', name="good.ikg")
    bad = ikg('<group name="T">\n<module class="Src" name="A" data="1,2" />\n<module class="Probe" name="P" />\n'
              '<connection source="A.OUTPUT[0:5]" target="P.INPUT" />\n</group>', name="bad.ikg")
    cli = [sys.executable, "-m", "ikaros_py.cli"]
    ok = subprocess.run(cli + ["validate", str(good), "--plugin", PROBES], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    no = subprocess.run(cli + ["validate", str(bad), "--plugin", PROBES], capture_output=True, text=True)
    assert no.returncode == 2
    lines = [ln for ln in no.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"{bad}:4:") and "outside its output bounds" in lines[0]


def test_delay_0_whole_input_is_a_view_of_its_source(ikg):
    g, rt, _ = run(ikg('''<group name="T"><module class="Src" name="A" data="1,2;3,4" />
        <module class="Probe" name="P" /><connection source="A.OUTPUT" target="P.INPUT" delay="0" /></group>'''),
        ticks=0)
    assert np.shares_memory(rt.built.modules["P"].INPUT, rt.outputs["A.OUTPUT"])


def test_input_labels_name_each_connection(ikg):
    g, rt, _ = run(ikg('''<group name="T"><module class="Src" name="A" data="1, 2, 3" />
        <module class="Src" name="B" data="4" /><module class="FlatProbe" name="P" />
        <connection source="A.OUTPUT[0:2]" target="P.INPUT" label="first" delay="0:2" />
        <connection source="B.OUTPUT" target="P.INPUT" /></group>'''), ticks=0)
    assert rt.built.modules["P"].input_labels("INPUT") == [("first", "A.OUTPUT", 4), ("", "B.OUTPUT", 1)]
    assert rt.built.modules["A"].input_labels("nothing") == []
