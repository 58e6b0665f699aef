"""Recordings read back.

Every field of ``meta.json`` a reader uses is validated like the data (a located
GraphError: exit 2 in ``plot``, a message in ``view``); ``view`` reads values from the
files with checked lengths, so a data file cut short under it is a message, not SIGBUS;
``view SWEEP_OUT`` finds the seed folders inside the variants.  Fault injection: damaged
fields written into real recordings; a property test over arbitrary JSON in each field.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ikaros_py import Runtime, load_graph, load_recording
from ikaros_py.cli import main
from ikaros_py.errors import GraphError
from view_helpers import GRAPH, call, require_view_extra


def record(path, ticks=30, graph_dir=None, overrides=None):
    graph_dir = graph_dir or path.parent
    g = graph_dir / "g.yaml"
    if not g.exists():
        g.write_text(GRAPH)
    rt = Runtime(load_graph(g, overrides=overrides or {}), seed=0)
    rt.run(ticks, record=path)
    rt.close()
    return path


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    """One recording (30 ticks, 3 signals) copied for each damage."""
    return record(tmp_path_factory.mktemp("pristine") / "rec")


def damaged(pristine, tmp_path, **fields):
    """A copy of the pristine recording with ``fields`` of meta.json replaced (None: removed)."""
    out = tmp_path / "rec"
    out.mkdir(exist_ok=True)
    for f in pristine.iterdir():
        (out / f.name).write_bytes(f.read_bytes())
    meta = json.loads((out / "meta.json").read_text())
    for key, value in fields.items():
        if value is None:
            meta.pop(key, None)
        else:
            meta[key] = value
    (out / "meta.json").write_text(json.dumps(meta))
    return out


BAD_FIELDS = [
    ("tick_duration", -0.05, "'tick_duration' must be a positive number of seconds, got -0.05"),
    ("tick_duration", "0.05", "'tick_duration' must be a positive number of seconds, got '0.05'"),
    ("tick_duration", 0, "'tick_duration' must be a positive number"),
    ("tick_duration", True, "'tick_duration' must be a positive number"),
    ("start_tick", "20", "'start_tick' must be an integer in 0.."),
    ("start_tick", -20, "'start_tick' must be an integer in 0.."),
    ("ticks_recorded", 10**30, "'ticks_recorded' must be an integer in 0.."),
    ("ticks_recorded", 2.5, "'ticks_recorded' must be an integer in 0.."),
    ("status", "finished", "'status' must be running or complete or incomplete or stopped"),
    ("param_changes", "gain=2", "'param_changes' must be a list of {tick, values}"),
    ("param_changes", [{"tick": "3", "values": {"ramp.gain": 2}}], "'param_changes[0].tick' must be an integer"),
    ("param_changes", [{"tick": -1, "values": {"ramp.gain": 2}}], "'param_changes[0].tick' must be an integer"),
    ("param_changes", [{"tick": 3}], "'param_changes[0]' must be an object {tick, values}"),
    ("param_changes", [{"tick": 3, "values": [1]}], "'param_changes[0].values' must be an object"),
    ("views", "plot", "'views' must be a list of widgets"),
    ("views", [{"type": "chart"}], "views: unknown widget type 'chart'"),
    ("views", [{"type": "plot"}], "views: a plot widget needs 'signals'"),
    ("views", [{"type": "plot", "signals": [3]}], "views: output names are strings, got 3"),
    ("views", [{"type": "arena", "layers": [{"kind": "rects"}]}], "views: an arena layer takes its data"),
    ("params", {"ramp": 3}, "'params' must be an object of INSTANCE -> {PARAM: value}"),
    ("graph_params", [1], "'graph_params' must be an object"),
    ("graph", 7, "'graph' must be the graph file's path"),
    ("graph_params", {"x": float("nan")}, "meta.json is not valid JSON"),
]


@pytest.mark.parametrize("key, value, message", BAD_FIELDS, ids=[f"{k}={v!r}"[:40] for k, v, _ in BAD_FIELDS])
def test_a_bad_meta_field_is_a_located_error_in_load_plot_and_view(pristine, tmp_path, capsys, key, value, message):
    rec = damaged(pristine, tmp_path, **{key: value})
    with pytest.raises(GraphError) as info:
        load_recording(rec)
    assert message in info.value.message and str(rec) in str(info.value)
    assert main(["plot", "signals", str(rec), "--signals", "ramp.y", "-o", str(tmp_path / "p.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err
    assert not (tmp_path / "p.png").exists()
    assert main(["view", str(rec), "--port", "0"]) == 2              # refused before serving
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_ticks_of_zero_size_signals_only_are_bounded(tmp_path):
    from ikaros_py.recording import MAX_TICKS_WITHOUT_DATA
    rec = tmp_path / "rec"
    rec.mkdir()
    (rec / "0000_a.y.bin").write_bytes(b"")
    (rec / "signals.json").write_text(json.dumps({"a.y": {"dtype": "<f8", "shape": [0], "file": "0000_a.y.bin"}}))
    meta = {"status": "complete", "ticks_recorded": MAX_TICKS_WITHOUT_DATA + 1, "tick_duration": 0.1}
    (rec / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(GraphError, match="every signal is zero-size"):
        load_recording(rec)
    (rec / "meta.json").write_text(json.dumps(dict(meta, ticks_recorded=7)))
    assert load_recording(rec)["a.y"].shape == (7, 0)


JSON = st.recursive(st.none() | st.booleans() | st.integers(-10**40, 10**40) | st.floats() | st.text(max_size=8),
                    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
                    max_leaves=12)
KEYS = ("tick_duration", "start_tick", "ticks_recorded", "status", "param_changes", "views", "params",
        "graph_params", "graph", "description")


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(KEYS), value=JSON)
def test_any_json_in_any_meta_field_loads_and_views_or_is_a_graph_error(pristine, tmp_path, key, value):
    """Property: whatever a field holds, load_recording and the view's API either work (a
    tick >= 0, JSON answers) or raise GraphError: never another exception."""
    rec = damaged(pristine, tmp_path, **{key: value})
    from ikaros_py.view.recording_view import ReplaySource
    try:
        source = ReplaySource(rec)
    except GraphError:
        return
    state = source.state_dict()
    assert state["tick"] >= 0 and state["first_tick"] >= 0
    json.dumps(state, allow_nan=False)                  # what the page's strict JSON must encode
    json.dumps(source.graph(), allow_nan=False)
    json.dumps(source.params(), allow_nan=False)
    if source.rec.ticks:
        tick, values, seconds = source.outputs(["ramp.y"])
        assert tick >= 0 and seconds >= 0
        source.history(["ramp.y"], 1.0)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.lists(st.integers(0, 29), max_size=40))
def test_rows_read_from_the_files_equal_the_memory_map(pristine, rows):
    rec = load_recording(pristine)
    for name in rec:
        assert np.array_equal(rec.rows(name, rows), np.asarray(rec[name])[rows])


def test_a_data_file_cut_short_under_a_running_view_is_a_message_not_sigbus(pristine, tmp_path):
    require_view_extra()
    from ikaros_py.view.server import PageServer
    from ikaros_py.view.recording_view import ReplaySource
    rec = damaged(pristine, tmp_path, status="running")        # still being written: re-read as it changes
    source = ReplaySource(rec)
    page = PageServer(source, "127.0.0.1", 0).start()
    base = f"http://127.0.0.1:{page.port}"
    try:
        assert call(base, "/api/control", {"action": "seek", "tick": 25})[0] == 200
        assert call(base, "/api/outputs?names=ramp.y")[1]["ramp.y"]["value"] == 25.0
        data = rec / json.loads((rec / "signals.json").read_text())["ramp.y"]["file"]
        with open(data, "r+b") as fh:
            fh.truncate(8 * 10)                                    # 10 ticks of one float64 left
        status, body, _ = call(base, "/api/outputs?names=ramp.y")
        assert status == 409 and "cut short" in body["error"]
        status, body, _ = call(base, "/api/history?names=ramp.y&seconds=100")
        assert status in (200, 409)
        status, state, _ = call(base, "/api/state")                # re-read: what is on disk now
        assert status == 200 and state["ticks"] == 10 and state["tick"] == 9
        assert call(base, "/api/outputs?names=ramp.y")[1]["ramp.y"]["value"] == 9.0
        os.truncate(data, 0)                                       # and again, to nothing
        assert call(base, "/api/outputs?names=ramp.y")[0] in (404, 409)
        assert call(base, "/api/state")[0] == 200
    finally:
        page.close()


def test_a_recording_damaged_on_a_re_read_keeps_the_last_good_one_and_says_why(pristine, tmp_path):
    from ikaros_py.view.recording_view import ReplaySource
    rec = damaged(pristine, tmp_path, status="running")
    source = ReplaySource(rec)
    meta = json.loads((rec / "meta.json").read_text())
    (rec / "meta.json").write_text(json.dumps(dict(meta, tick_duration="fast")))
    source._loaded = -float("inf")                                 # the next request re-reads
    state = source.state_dict()
    assert "'tick_duration' must be a positive number" in state["problem"] and state["ticks"] == 30


def test_view_of_a_sweep_finds_the_seed_folders_inside_the_variants(tmp_path):
    out = tmp_path / "sweep"
    for variant, gain in (("a", 1.0), ("b", 2.0)):
        for seed in (0, 1):
            record(out / variant / f"seed{seed}", ticks=5, graph_dir=tmp_path, overrides={"ramp.gain": gain})
    (out / "notes").mkdir()
    from ikaros_py.view.recording_view import ReplaySource
    source = ReplaySource(out)
    assert source.variants == ["a/seed0", "a/seed1", "b/seed0", "b/seed1"]
    assert source.control({"action": "open", "variant": "b/seed1"})["variant"] == "b/seed1"
    source.control({"action": "seek", "tick": 3})
    assert source.outputs(["ramp.y"])[1]["ramp.y"] == 6.0
    for bad in ("b", "../sweep/a/seed0", "notes"):
        with pytest.raises(ValueError, match="no variant"):
            source.control({"action": "open", "variant": bad})


def test_an_old_recording_without_a_description_is_shown_from_its_signal_names(pristine, tmp_path):
    from ikaros_py.view.recording_view import ReplaySource
    source = ReplaySource(damaged(pristine, tmp_path, description=None))
    graph = source.graph()
    assert {m["name"] for m in graph["modules"]} == {"ramp", "noise", "picture"} and source.params() == {}


def test_a_malformed_description_is_a_located_error(pristine, tmp_path):
    from ikaros_py.view.recording_view import ReplaySource
    bad = {"modules": [{"name": "x", "class": 3, "group": "", "outputs": [], "inputs": []}]}
    with pytest.raises(GraphError, match=r"'description' modules\[0\]\.class: must be a string"):
        ReplaySource(damaged(pristine, tmp_path, description=bad))
    assert Path(damaged(pristine, tmp_path, description=None)).is_dir()


def test_a_meta_json_nested_too_deep_is_a_graph_error(pristine, tmp_path):
    rec = damaged(pristine, tmp_path)
    (rec / "meta.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(GraphError, match="meta.json is not valid JSON"):
        load_recording(rec)
