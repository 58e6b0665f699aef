"""Property tests of hostile input (graphs, parameters, recordings from anyone), one generator per family: whatever is generated
either works as documented or is our own error with a place — never a traceback of another
kind, a hang, a huge allocation or silently wrong data.  Example counts stay modest (the whole
file runs in a few seconds); `--hypothesis-seed` / HYPOTHESIS_PROFILE widen a search locally."""
import json
import math
import os
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ikaros_py import GraphError, Runtime, load_graph, load_recording
from ikaros_py.graph.yaml_lines import MAX_DEPTH, MAX_VALUES
from ikaros_py.parameters import INT_LIMIT

FAST = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                       HealthCheck.function_scoped_fixture])


def _file(text: str) -> Path:
    path = Path(tempfile.mkdtemp(prefix="ikhostile")) / "g.yaml"
    path.write_text(text)
    return path


def _located(exc: GraphError, path) -> None:
    text = str(exc)
    assert exc.file, text
    assert text.startswith(f"{path}:") or text.startswith("--"), text
    assert len(text) < 1200, text[:200]


# -- family 1: resource bombs and huge values ---------------------------------------------------
@FAST
@given(levels=st.integers(1, 9), fan=st.integers(1, 12), leaf=st.sampled_from(['"${x}"', "1.5", "[1, 2]"]))
def test_alias_trees_load_exactly_when_they_fit_the_budget(levels, fan, leaf):
    lines = [f"    a0: &a0 [{leaf}]"] + [f"    a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * fan) + "]"
                                      for i in range(1, levels + 1)]
    path = _file("params: {x: 1}\nmodules:\n  g:\n    graph: inner.yaml\n    params:\n      v:\n" +
                 "".join(f"    {line}\n" for line in lines))
    (path.parent / "inner.yaml").write_text("modules:\n  c: {class: Counter}\n")
    leaf_size = 1 + (2 if leaf == "[1, 2]" else 0)
    size, biggest = 1 + leaf_size, 1 + leaf_size         # a0's list
    for _ in range(levels):
        biggest = 1 + fan * biggest
        size += biggest + 1                               # the level's list and its key
    try:
        graph = load_graph(path)
    except GraphError as exc:
        _located(exc, path)
        assert "alias bomb" in str(exc)
        assert biggest > MAX_VALUES or size > MAX_VALUES
        return
    assert size <= MAX_VALUES + 10
    top = graph.groups["g"].params["v"][f"a{levels}"]
    assert top[0] is top[-1]                              # shared, never copied


@FAST
@given(depth=st.integers(1, 3000), flow=st.booleans())
def test_any_nesting_depth_loads_or_is_a_located_error(depth, flow):
    if flow:
        value = "[" * depth + "1" + "]" * depth
    else:
        value = "".join(f"\n{'  ' * (i + 3)}- " for i in range(min(depth, 400))) + "1"
        depth = min(depth, 400)
    path = _file("modules:\n  c: {class: Constant, params: {value: " + value + "}}\n" if flow else
                 "modules:\n  c:\n    class: Constant\n    params:\n      value:" + value + "\n")
    try:
        graph = load_graph(path)
    except GraphError as exc:
        _located(exc, path)
        assert "nest" in str(exc) or "invalid YAML" in str(exc)
        assert depth + 4 > MAX_DEPTH
        return
    assert depth + 4 <= MAX_DEPTH + 1
    assert np.asarray(graph.instances["c"].params["value"]).ndim == depth


HUGE = st.one_of(st.integers(-(2**70), 2**70), st.integers(2**62, 2**64), st.integers(-(10**400), 10**400),
                 st.floats(allow_nan=True, allow_infinity=True))


@FAST
@given(where=st.sampled_from(["size", "delay", "ticks", "value", "std", "step"]), number=HUGE)
def test_huge_numbers_anywhere_are_used_or_refused_with_a_place(where, number):
    text = repr(number) if not isinstance(number, float) or math.isfinite(number) else \
        {"nan": ".nan", "inf": ".inf", "-inf": "-.inf"}[repr(number)]
    params = {"size": f"n: {{class: Noise, params: {{size: {text}}}}}",
              "std": f"n: {{class: Noise, params: {{std: {text}}}}}",
              "value": f"n: {{class: Constant, params: {{value: {text}}}}}",
              "step": f"n: {{class: Counter, params: {{step: {text}}}}}"}
    module = params.get(where, "n: {class: Counter}")
    delay = text if where == "delay" else 1
    ticks = f"ticks: {text}\n" if where == "ticks" else ""
    path = _file(f"{ticks}modules:\n  {module}\n  s: {{class: Scale}}\n"
                 f"connections:\n  - {{from: n.y, to: s.x, delay: {delay}}}\n")
    try:
        rt = Runtime(load_graph(path))
        rt.run(2)
    except GraphError as exc:
        _located(exc, path)
        return
    if where in ("size", "delay"):
        assert 0 <= number < INT_LIMIT


# -- family 2: NaN and infinity ---------------------------------------------------------------
RANGED = [("Noise", "std", 0.0, None), ("TrackScene", "lighting", 0.0, 0.95),
          ("AttentiveTracker", "alpha", 0.0, 1.0), ("KalmanTracker", "process_noise", 0.0, None)]


@FAST
@given(case=st.sampled_from(RANGED), value=st.floats(allow_nan=True, allow_infinity=True),
       by_set=st.booleans())
def test_ranged_parameters_take_finite_values_in_range_only(case, value, by_set):
    cls, param, lo, hi = case
    text = {"nan": ".nan", "inf": ".inf", "-inf": "-.inf"}.get(repr(value), repr(value))
    path = _file(f"modules:\n  m: {{class: {cls}, params: {{{param}: {text}}}}}\n" if not by_set else
                 f"modules:\n  m: {{class: {cls}}}\n")
    ok = math.isfinite(value) and value >= lo and (hi is None or value <= hi)
    try:
        graph = load_graph(path, overrides={f"m.{param}": text} if by_set else None)
    except GraphError as exc:
        _located(exc, path)
        assert not ok, str(exc)
        assert f"parameter '{param}'" in str(exc)
        return
    assert ok, f"{value} accepted for {cls}.{param}"
    assert graph.instances["m"].params[param] == value


@FAST
@given(dt=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-3, 3)))
def test_tick_duration_is_a_positive_finite_number(dt):
    text = {"nan": ".nan", "inf": ".inf", "-inf": "-.inf"}.get(repr(dt), repr(dt))
    path = _file(f"tick_duration: {text}\nmodules:\n  c: {{class: Counter}}\n")
    try:
        graph = load_graph(path)
    except GraphError as exc:
        _located(exc, path)
        assert not (math.isfinite(dt) and dt > 0)
        return
    assert math.isfinite(graph.tick_duration) and graph.tick_duration > 0


# -- family 3: recordings -----------------------------------------------------------------------
JUNK = st.one_of(st.none(), st.booleans(), st.integers(-3, 2**64), st.text(max_size=12),
                 st.lists(st.integers(-2, 2**40), max_size=3), st.sampled_from(["|O", "V8", "<f8", "|u1", "f8,i4",
                                                                                "../x.bin", "/etc/hostname"]))


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pristine")
    g = folder / "g.yaml"
    g.write_text("modules:\n  c: {class: Counter}\n  v: {class: Constant, params: {value: [1, 2, 3]}}\n"
                 "  b: {class: Constant, params: {value: [[1, 2], [3, 4]]}}\nrecord: ['*']\n")
    Runtime(load_graph(g)).run(40, record=folder / "rec")
    return folder / "rec", {k: np.array(v) for k, v in load_recording(folder / "rec").items()}


@FAST
@given(data=st.data())
def test_a_damaged_recording_loads_correctly_or_is_a_clear_error(pristine, data):
    source, original = pristine
    rec = Path(tempfile.mkdtemp(prefix="ikrec")) / "rec"
    shutil.copytree(source, rec)
    index = json.loads((rec / "signals.json").read_text())
    for _ in range(data.draw(st.integers(1, 3))):
        kind = data.draw(st.sampled_from(["entry", "truncate", "json", "delete", "status", "ticks", "link"]))
        name = data.draw(st.sampled_from(sorted(index)))
        if kind == "entry":
            index[name][data.draw(st.sampled_from(["dtype", "shape", "file"]))] = data.draw(JUNK)
            (rec / "signals.json").write_text(json.dumps(index))
        elif kind == "truncate":
            f = rec / original_file(source, name)
            if f.exists():
                content = f.read_bytes()
                f.unlink()                                # a link to the pristine copy is replaced, not written
                f.write_bytes(content[:data.draw(st.integers(0, len(content)))])
        elif kind == "json":
            target = rec / data.draw(st.sampled_from(["meta.json", "signals.json"]))
            target.write_bytes(data.draw(st.binary(max_size=40)))
        elif kind == "delete":
            victim = rec / data.draw(st.sampled_from(["meta.json", "signals.json", original_file(source, name)]))
            victim.unlink(missing_ok=True)
        elif kind in ("status", "ticks"):
            try:
                meta = json.loads((rec / "meta.json").read_text())
            except (OSError, ValueError):
                continue
            if isinstance(meta, dict):
                meta["status" if kind == "status" else "ticks_recorded"] = data.draw(
                    st.sampled_from(["complete", "incomplete", "running"]) if kind == "status" else JUNK)
                (rec / "meta.json").write_text(json.dumps(meta))
        elif kind == "link":
            f = rec / original_file(source, name)
            f.unlink(missing_ok=True)
            os.symlink(source / original_file(source, name), f)
    try:
        loaded = load_recording(rec)
    except GraphError as exc:
        assert str(exc).startswith(str(rec)) and "\n" not in str(exc), str(exc)
        return
    for key, arr in loaded.items():                       # what loads is the truth, up to its ticks
        assert arr.shape[0] == loaded.ticks
        if key in original and arr.dtype == original[key].dtype and arr.shape[1:] == original[key].shape[1:]:
            assert loaded.ticks <= len(original[key])
            np.testing.assert_array_equal(arr, original[key][:loaded.ticks])


def original_file(source, name):
    return json.loads((source / "signals.json").read_text())[name]["file"]


# -- family 5: names from data files --------------------------------------------------------------
@FAST
@given(name=st.text(min_size=1, max_size=8))
def test_instance_names_are_letters_digits_and_underscore_or_refused(name):
    path = _file(yaml.safe_dump({"modules": {name: {"class": "Counter"}}}))
    try:
        graph = load_graph(path)
    except GraphError as exc:
        _located(exc, path)
        assert not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name)
        return
    assert re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name) and list(graph.instances) == [name]


# -- family 4: the module contract ------------------------------------------------------------------
PLUGIN = '''
import sys
from ikaros_py import Module, Output

class BadStr(Exception):
    def __str__(self):
        raise RuntimeError("no str")

def act(what):
    if what == "raise":
        raise ValueError("broken")
    if what == "badstr":
        raise BadStr()
    if what == "exit":
        sys.exit(5)

{at_import}
class Misbehaves(Module):
    y = Output(shape=(1,))
    def __init__(self):
        super().__init__()
        {in_new}
    def init(self):
        {in_init}
    def tick(self):
        if self.tick_index == {at}:
            {in_tick}
        else:
            self.y[0] = self.tick_index
    def close(self):
        {in_close}
'''


@FAST
@given(stage=st.sampled_from(["import", "new", "init", "tick", "close"]),
       what=st.sampled_from(["raise", "badstr", "exit", "rebind"]), at=st.integers(0, 600))
def test_a_plugin_breaking_the_contract_anywhere_gets_a_clear_exit_code(stage, what, at):
    from ikaros_py.cli import main
    if what == "rebind" and stage != "tick":
        what = "raise"
    action = "self.y = self.y + 1" if what == "rebind" else f"act({what!r})"
    code = {s: "pass" for s in ("at_import", "in_new", "in_init", "in_tick", "in_close")}
    code["at_import" if stage == "import" else f"in_{stage}"] = action if stage != "import" else f"act({what!r})"
    path = _file("plugins: [bad.py]\nmodules:\n  m: {class: Misbehaves}\n  c: {class: Counter}\n"
                 "record: [m.y, c.y]\n")
    (path.parent / "bad.py").write_text(PLUGIN.format(at=at, **code))
    import contextlib
    import io
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = main(["run", str(path), "--ticks", "700", "-q", "--record", str(path.parent / "rec")])
    text = err.getvalue()
    lines = [line for line in text.splitlines() if not line.startswith("warning:")]
    assert "Traceback" not in text, text
    if stage in ("import", "new", "init"):
        assert rc == 2 and len(lines) == 1 and lines[0].startswith(f"{path}:"), text
        return
    assert rc == 1, text
    assert lines[0].startswith("error: module 'm' (Misbehaves)"), text
    rec = load_recording(path.parent / "rec")
    if stage == "tick":                    # a rebinding is found within 256 ticks (REBIND_CHECK_TICKS)
        assert rec.meta["status"] == "incomplete" and rec.ticks <= at + (256 if what == "rebind" else 0) + 1
        np.testing.assert_array_equal(rec["c.y"], np.arange(rec.ticks))
    else:                                  # close(): the run itself was complete
        assert rec.meta["status"] == "complete" and rec.ticks == 700


# -- family 6: the rest ---------------------------------------------------------------------------
@FAST
@given(seed=st.one_of(st.integers(-(2**65), 2**65), st.integers(-3, 3)))
def test_any_seed_runs_or_is_refused_as_bad_input(seed):
    from ikaros_py.cli import main
    path = _file("modules:\n  n: {class: Noise}\n")
    rc = main(["run", str(path), "--ticks", "1", "-q", "--seed", str(seed)])
    assert rc == (0 if 0 <= seed < 2**63 else 2)


PARAM_VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-(2**70), 2**70),
                         st.dates().map(str), st.datetimes().map(lambda d: d.isoformat()),
                         st.text(max_size=8), st.lists(st.floats(allow_nan=True), max_size=3))


@FAST
@given(values=st.dictionaries(st.from_regex(r"[a-z][a-z0-9_]{0,5}", fullmatch=True), PARAM_VALUES, max_size=4),
       base_step=st.integers(-5, 5), override=st.one_of(st.none(), st.integers(-5, 5)))
def test_graph_params_and_merge_keys_always_give_a_strictly_valid_meta_json(values, base_step, override):
    text = yaml.safe_dump({"params": values}, default_flow_style=False).replace("'", "")  # dates unquoted
    own = "" if override is None else f", params: {{step: {override}}}"
    path = _file(f"{text}modules:\n  b: &b {{class: Counter, params: {{step: {base_step}}}}}\n"
                 f"  c: {{<<: *b{own}}}\nrecord: [c.y]\n")
    try:
        graph = load_graph(path)
    except GraphError as exc:
        _located(exc, path)
        return
    assert graph.instances["c"].params["step"] == (base_step if override is None else override)
    Runtime(graph).run(3, record=path.parent / "rec")

    def refuse(name):
        raise AssertionError(f"meta.json holds {name}, which is not JSON")
    meta = json.loads((path.parent / "rec" / "meta.json").read_text(), parse_constant=refuse)
    assert meta["status"] == "complete" and set(meta["graph_params"]) == set(graph.params)
