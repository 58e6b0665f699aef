"""Hostile input, fixed at the root: resource bombs, non-finite values, YAML corners.

The one-line `file:line` reports of bad files are in tests/bad_graphs/; these tests cover
what that harness cannot: that values are shared, not copied; that work stays linear;
the Python API; values that must load and be stored correctly.
"""
import json
import os

import numpy as np
import pytest

from ikaros_py import GraphError, Parameter, RunError, Runtime, load_graph, load_recording
from ikaros_py import build as build_module
from ikaros_py.cli import main
from ikaros_py.graph.yaml_lines import MAX_DEPTH, load_yaml_text
from ikaros_py.parameters import ConversionError, RawText


# -- family 1: resource bombs and huge values ---------------------------------------------
def test_aliases_are_shared_not_copied_by_substitution(write):
    # 5 levels of 10 aliases: 10**5 leaves, each a "${x}" substitution.  Substituting each alias
    # once keeps the result shared like the YAML: the same object at every place it is used.
    levels = ['a0: &a0 ["${x}", 2]'] + [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]"
                                        for i in range(1, 6)]
    write("inner.yaml", "modules:\n  c: {class: Constant, params: {value: [0]}}\n")
    g = write("g.yaml", "params: {x: 1}\nmodules:\n  g:\n    graph: inner.yaml\n    params:\n      v:\n" +
              "".join(f"        {line}\n" for line in levels))
    graph = load_graph(g)
    big = graph.groups["g"].params["v"]["a5"]
    assert big[0] is big[9] and big[0][0] is big[9][9]          # shared, as YAML built it
    assert big[0][0][0][0][0] == [1, 2]                           # and substituted


def test_a_document_without_substitutions_is_not_copied(write):
    g = write("g.yaml", "params:\n  table: &t [[1, 2], [3, 4]]\n  same: *t\nmodules:\n  c: {class: Constant}\n")
    graph = load_graph(g)
    assert graph.params["table"] is graph.params["same"]


@pytest.mark.parametrize("depth,ok", [(MAX_DEPTH - 3, True), (MAX_DEPTH + 1, False)])
def test_nesting_depth_is_bounded_without_recursion_errors(depth, ok):
    text = "v: " + "[" * depth + "1" + "]" * depth
    if ok:
        value = load_yaml_text(text, "f.yaml")["v"]
        for _ in range(depth - 1):
            value = value[0]
        assert value == [1]
    else:
        with pytest.raises(GraphError, match=f"f.yaml:1: YAML nested more than {MAX_DEPTH} levels"):
            load_yaml_text(text, "f.yaml")


def test_set_values_are_parsed_with_the_same_limits():
    deep = "[" * 100 + "]" * 100
    with pytest.raises(ConversionError, match="nested more than"):
        Parameter(default=[0.0], type="array").convert(RawText(deep))
    assert Parameter(default=[0.0]).convert(RawText("[1, 2]")) == [1, 2]


def test_integers_are_bounded_to_64_bits():
    p = Parameter(default=1)
    assert p.convert(2**63 - 1) == 2**63 - 1 and p.convert(-(2**63) + 1) == -(2**63) + 1
    for bad in (2**63, -(2**63), 10**400, float("inf"), float("nan")):
        with pytest.raises(ConversionError):
            p.convert(bad)
    with pytest.raises(ConversionError, match="too large for a float"):
        Parameter(default=1.0).convert(10**400)
    with pytest.raises(ConversionError, match="expects a number or a list of numbers"):
        Parameter(default=[0.0], type="array").convert([10**400])


def test_shape_propagation_is_linear_in_a_chain_listed_against_the_data_flow(write, monkeypatch):
    n = 300
    names = list(range(1, n))[::-1]                      # every module listed before its source
    g = write("g.yaml", "modules:\n  m0: {class: Constant}\n" +
              "".join(f"  m{i}: {{class: Scale}}\n" for i in names) +
              "connections:\n" + "".join(f"  - {{from: m{i - 1}.y, to: m{i}.x}}\n" for i in names))
    calls = []
    real = build_module._resolve_module
    monkeypatch.setattr(build_module, "_resolve_module", lambda *a: calls.append(a[0]) or real(*a))
    rt = Runtime(load_graph(g))
    assert rt["m299.y"].shape == ()
    assert len(calls) <= 2 * n                           # sweeping until nothing changes took ~n**2 / 2


def test_delays_and_outputs_are_budgeted_before_allocation(write, monkeypatch):
    monkeypatch.setattr(build_module, "memory_budget", lambda: 1000 * 8 * 50)
    g = write("g.yaml", """
        modules:
          n: {class: Noise, params: {size: 1000}}
          a: {class: Scale}
          b: {class: Scale}
        connections:
          - {from: n.y, to: a.x, delay: 30}
          - {from: n.y, to: b.x, delay: 60}
    """)
    with pytest.raises(GraphError, match=r"g.yaml:7: delay 60 on 'n.y' needs 0.0 GiB of past values \(59 x 8000"):
        Runtime(load_graph(g))
    monkeypatch.setattr(build_module, "memory_budget", lambda: 1000 * 8 * 40)
    g2 = write("g2.yaml", """
        modules:
          n: {class: Noise, params: {size: 1000}}
          a: {class: Scale}
        connections:
          - {from: n.y, to: a.x, delay: 39}
    """)
    with pytest.raises(GraphError, match="g2.yaml:5: the graph's outputs and delay buffers need .* the largest is "
                                         "the delay 39 on 'n.y'"):
        Runtime(load_graph(g2))


# -- family 2: NaN and infinity ---------------------------------------------------------------
def test_non_finite_values_are_refused_where_a_parameter_has_a_range():
    ranged = Parameter(default=0.5, min=0.0, max=1.0)
    lower_only = Parameter(default=1.0, min=0.0)
    free = Parameter(default=0.0)
    for bad in (float("nan"), float("inf"), RawText(".nan"), RawText(".inf")):
        for p in (ranged, lower_only):
            with pytest.raises(ConversionError, match="must be a finite number"):
                p.convert(bad)
    assert np.isnan(free.convert(float("nan"))) and free.convert(RawText("-.inf")) == float("-inf")
    opted = Parameter(default=1.0, min=0.0, allow_nonfinite=True)
    assert opted.convert(float("inf")) == float("inf")
    with pytest.raises(ConversionError, match=">= 0.0"):
        opted.convert(-1.0)


def test_array_parameters_with_a_range_are_checked_element_by_element():
    p = Parameter(default=[0.5], type="array", min=0.0, max=1.0)
    assert p.convert([0.0, 1.0]).tolist() == [0.0, 1.0]
    for bad in ([0.5, 2.0], [[0.5], [-1.0]], [float("nan")]):
        with pytest.raises(ConversionError):
            p.convert(bad)


def test_realtime_with_an_infinite_tick_duration_is_refused_at_load(write, capsys):
    g = write("g.yaml", "tick_duration: .inf\nmodules:\n  c: {class: Counter}\n")
    assert main(["run", str(g), "--realtime", "--ticks", "2", "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{g}:1: 'tick_duration' must be a positive number of seconds, got inf")
    assert "Traceback" not in err


# -- family 6 (YAML and meta.json) ------------------------------------------------------------
def test_yaml_merge_keys_override_as_yaml_says(write):
    g = write("g.yaml", """
        base: &b {class: Counter, params: {step: 2}}
        modules:
          c: {<<: *b, params: {step: 3}}
          d: *b
    """.replace("base:", "description:"))
    graph = load_graph(g)
    assert graph.instances["c"].params["step"] == 3 and graph.instances["d"].params["step"] == 2
    with pytest.raises(GraphError, match=r"g2.yaml:3: duplicate key 'params'"):
        load_graph(write("g2.yaml", "modules:\n  c: {class: Counter, params: {step: 2},\n"
                                    "      params: {step: 3}}\n"))


def test_dates_in_graph_params_stay_text_and_meta_json_stays_valid(write, tmp_path):
    write("inner.yaml", "modules:\n  p: {class: Print, params: {label: '${day}'}}\n  c: {class: Constant}\n"
                        "connections: [{from: c.y, to: p.x}]\n")
    g = write("g.yaml", "params:\n  day: 2024-01-31\n  when: 2001-12-14t21:59:43.10-05:00\n"
                        "modules:\n  g: {graph: inner.yaml}\nrecord: [g.c.y]\n")
    graph = load_graph(g)
    assert graph.params["day"] == "2024-01-31" and graph.instances["g.p"].params["label"] == "2024-01-31"
    Runtime(graph).run(2, record=tmp_path / "rec")
    meta = json.loads((tmp_path / "rec" / "meta.json").read_text())
    assert meta["graph_params"]["when"] == "2001-12-14t21:59:43.10-05:00"
    assert load_recording(tmp_path / "rec").meta["status"] == "complete"


# -- family 5 and 6: names, CLI arguments, messages ---------------------------------------------
def test_a_negative_or_huge_seed_is_bad_input(write, capsys):
    g = write("g.yaml", "modules:\n  c: {class: Counter}\n")
    for seed in ("-1", str(2**64)):
        assert main(["run", str(g), "--ticks", "1", "-q", "--seed", seed]) == 2
        err = capsys.readouterr().err
        assert err.startswith("--seed: the seed must be an integer from 0 to 2**63 - 1") and "Traceback" not in err
    with pytest.raises(GraphError, match="the seed must be an integer"):
        Runtime(load_graph(g), seed=-5)


def test_a_crash_in_the_first_tick_says_no_ticks_are_held(write, tmp_path, capsys):
    write("boom.py", """
        from ikaros_py import Module, Output
        class Boom(Module):
            y = Output(shape=(1,))
            def tick(self):
                raise ValueError("at once")
    """)
    g = write("g.yaml", "plugins: [boom.py]\nmodules:\n  b: {class: Boom}\nrecord: [b.y]\n")
    assert main(["run", str(g), "--ticks", "5", "-q", "--record", str(tmp_path / "r")]) == 1
    err = capsys.readouterr().err
    assert "raised at tick 0" in err and "holds no ticks" in err and "0..-1" not in err
    assert load_recording(tmp_path / "r").ticks == 0


def test_plot_writes_the_numbers_beside_the_image_whatever_the_folder_is_called(write, tmp_path, capsys):
    write("figs.py", """
        def ramp(rec, out):
            open(out, "w").write("image")
            return {"ticks": int(rec.ticks)}
    """)
    g = write("g.yaml", "modules:\n  c: {class: Counter}\nrecord: [c.y]\n")
    Runtime(load_graph(g)).run(4, record=tmp_path / "rec")
    (tmp_path / "DIR.d").mkdir()
    for out in (tmp_path / "DIR.d" / "fig", tmp_path / "DIR.d" / "fig.png"):
        assert main(["plot", f"{tmp_path / 'figs.py'}:ramp", str(tmp_path / "rec"), "-o", str(out)]) == 0
        assert json.loads(out.with_suffix(".json").read_text()) == {"ticks": 4}
    assert not (tmp_path / "DIR.json").exists()


def test_video_source_says_what_a_path_that_is_not_a_file_is(write, tmp_path, capsys):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for path, what in ((tmp_path, "names a directory, not a video file"),
                       (fifo, "names a FIFO (named pipe), not a video file"),
                       (tmp_path / "none.mp4", "names a file that does not exist")):
        g = write("g.yaml", f"modules:\n  v: {{class: VideoSource, params: {{path: '{path}'}}}}\n")
        assert main(["validate", str(g)]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"{g}:2: ") and what in err, err


def test_error_lines_stay_short_whatever_a_plugin_raises(write, capsys):
    write("loud.py", """
        from ikaros_py import Module, Output
        class Loud(Module):
            y = Output(shape=(1,))
            def tick(self):
                raise ValueError("x" * 5_000_000)
    """)
    g = write("g.yaml", "plugins: [loud.py]\nmodules:\n  l: {class: Loud}\n")
    assert main(["run", str(g), "--ticks", "2", "-q"]) == 1
    err = capsys.readouterr().err
    assert "module 'l' (Loud) raised at tick 0: ValueError: xxx" in err and len(err) < 2000


def test_exponent_notation_without_a_dot_is_a_number_in_graph_files(write):
    # YAML 1.1 makes `1e-9` a string; a graph author means 1e-9 (found by the property tests)
    g = write("g.yaml", "modules:\n  n: {class: Noise, params: {std: 1e-09, mean: -2E+3}}\n"
                        "  p: {class: Print, params: {label: '1e-9'}}\n  c: {class: Constant}\n"
                        "connections: [{from: c.y, to: p.x}]\n")
    graph = load_graph(g)
    assert graph.instances["n"].params["std"] == 1e-9 and graph.instances["n"].params["mean"] == -2000.0
    assert graph.instances["p"].params["label"] == "1e-9"            # quoted: text


# -- family 4: the module contract (set-up and tear-down) ------------------------------------------
MISBEHAVING = '''
import sys
from ikaros_py import Module, Output

class BadStr(Exception):
    def __str__(self):
        raise RuntimeError("no str for you")

class ExitsInInit(Module):
    y = Output(shape=(1,))
    def __init__(self):
        sys.exit(4)
    def tick(self):
        pass

class RaisesInInit(Module):
    y = Output(shape=(1,))
    def __init__(self):
        raise BadStr()
    def tick(self):
        pass

class ExitsInSetup(Module):
    y = Output(shape=(1,))
    def init(self):
        sys.exit("bye")
    def tick(self):
        pass

class RaisesInClose(Module):
    y = Output(shape=(1,))
    def tick(self):
        self.y[0] = self.tick_index
    def close(self):
        raise OSError("device gone")

class BadStrInTick(Module):
    y = Output(shape=(1,))
    def tick(self):
        if self.tick_index == 2:
            raise BadStr()
'''


@pytest.mark.parametrize("cls,rc,expected", [
    ("ExitsInInit", 2, "module 'm' (ExitsInInit): creating it failed: sys.exit(4) was called"),
    ("RaisesInInit", 2, "module 'm' (RaisesInInit): creating it failed: BadStr: <str() of this exception raised "
                        "RuntimeError>"),
    ("ExitsInSetup", 2, "module 'm' (ExitsInSetup): init failed: sys.exit('bye') was called"),
    ("RaisesInClose", 1, "error: module 'm' (RaisesInClose) raised in close(): OSError: device gone"),
    ("BadStrInTick", 1, "error: module 'm' (BadStrInTick) raised at tick 2: BadStr: <str() of this exception"),
])
def test_a_plugin_that_breaks_the_contract_outside_tick_is_reported_not_a_traceback(write, capsys, cls, rc,
                                                                                   expected):
    write("bad.py", MISBEHAVING)
    g = write("g.yaml", f"plugins: [bad.py]\nmodules:\n  m: {{class: {cls}}}\n")
    assert main(["run", str(g), "--ticks", "5", "-q"]) == rc
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err, err
    if rc == 2:
        assert err.startswith(f"{g}:3: "), err


def test_a_failing_close_after_a_failed_run_is_a_warning_the_run_error_is_reported(write, capsys):
    write("bad.py", MISBEHAVING + '''
class FailsTwice(Module):
    y = Output(shape=(1,))
    def tick(self):
        raise ValueError("tick broke")
    def close(self):
        raise OSError("close broke too")
''')
    g = write("g.yaml", "plugins: [bad.py]\nmodules:\n  m: {class: FailsTwice}\n  n: {class: RaisesInClose}\n")
    assert main(["run", str(g), "--ticks", "5", "-q"]) == 1
    err = capsys.readouterr().err
    assert "error: module 'm' (FailsTwice) raised at tick 0: ValueError: tick broke" in err
    assert "warning: module 'm' (FailsTwice) raised in close(): OSError: close broke too" in err
    assert "warning: module 'n' (RaisesInClose) raised in close()" in err       # every module still closed


@pytest.mark.parametrize("where", ["file", "module"])
def test_sys_exit_while_a_plugin_imports_is_bad_input_not_an_exit_code(write, capsys, monkeypatch, tmp_path, where):
    write("exits_plugin_mod.py", "import sys\nsys.exit(7)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    spec = "exits_plugin_mod.py" if where == "file" else "exits_plugin_mod"
    g = write("g.yaml", f"plugins: [{spec}]\nmodules:\n  c: {{class: Counter}}\n")
    assert main(["validate", str(g)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{g}:1: plugin ") and "sys.exit(7) was called" in err, err


def test_a_huge_tick_count_is_bad_input_not_a_progress_bar_traceback(write, capsys):
    g = write("g.yaml", "modules:\n  c: {class: Counter}\n")
    assert main(["run", str(g), "--ticks", "9" * 400]) == 2
    err = capsys.readouterr().err
    assert err.startswith("--ticks: ticks must be a positive integer, got 9999") and "Traceback" not in err
    g2 = write("g2.yaml", f"ticks: {'9' * 30}\nmodules:\n  c: {{class: Counter}}\n")
    assert main(["validate", str(g2)]) == 2
    assert capsys.readouterr().err.startswith(f"{g2}:1: 'ticks' must be a positive integer")


# -- family 4: the module contract in the tick loop --------------------------------------------------
LATE = '''
import sys
from ikaros_py import Module, Output, Parameter

class RebindsLate(Module):
    """Writes the tick in place, then from tick `at` on replaces its array."""
    at = Parameter(default=300)
    y = Output(shape=(1,))
    def tick(self):
        if self.tick_index >= self.at:
            self.y = self.y + 1
        else:
            self.y[0] = self.tick_index

class ExitsInTick(Module):
    y = Output(shape=(1,))
    def tick(self):
        if self.tick_index == 3:
            sys.exit(3)
'''


@pytest.mark.parametrize("at,ticks", [(300, 1000), (5, 10)])
def test_rebinding_after_the_first_tick_is_caught_and_the_recording_is_not_complete(write, tmp_path, at, ticks):
    write("late.py", LATE)
    g = write("g.yaml", f"plugins: [late.py]\nmodules:\n  r: {{class: RebindsLate, params: {{at: {at}}}}}\n"
                        "record: [r.y]\n")
    rt = Runtime(load_graph(g))
    with pytest.raises(RunError, match=r"module 'r' \(RebindsLate\) replaced its output array 'y' between ticks "
                                       r"\d+ and \d+ instead of writing into it") as e:
        rt.run(ticks, record=tmp_path / "rec")
    assert e.value.instance == "r" and e.value.tick < ticks
    rec = load_recording(tmp_path / "rec")
    assert rec.meta["status"] == "incomplete" and "replaced its output array" in rec.meta["reason"]


def test_rebinding_is_caught_when_stepping_too(write):
    write("late.py", LATE)
    g = write("g.yaml", "plugins: [late.py]\nmodules:\n  r: {class: RebindsLate, params: {at: 3}}\n")
    rt = Runtime(load_graph(g))
    with pytest.raises(RunError, match="replaced its output array"):
        for _ in range(300):
            rt.step()
    assert rt.tick_index <= 257


def test_sys_exit_in_tick_is_a_module_error_not_our_exit_code(write, capsys):
    write("late.py", LATE)
    g = write("g.yaml", "plugins: [late.py]\nmodules:\n  e: {class: ExitsInTick}\n")
    assert main(["run", str(g), "--ticks", "10", "-q"]) == 1
    err = capsys.readouterr().err
    assert "module 'e' (ExitsInTick) raised at tick 3: sys.exit(3) was called (end a run with " \
           "self.request_stop(reason))" in err


def test_a_failed_runtime_refuses_to_go_on_instead_of_rerunning_the_failed_tick(write, tmp_path, plugin_file):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          c: {{class: Counter}}
          f: {{class: FailAt, params: {{at: 4}}}}
        connections: []
        record: [c.y]
    """)
    rt = Runtime(load_graph(g))
    with pytest.raises(RunError, match=r"'f' \(FailAt\) raised at tick 4"):
        for _ in range(10):
            rt.step()
    upstream = float(rt["c.y"])                 # the counter ran its part of tick 4
    for attempt in (rt.step, lambda: rt.run(3), lambda: rt.run(3, record=tmp_path / "rec")):
        with pytest.raises(RunError, match=r"this run cannot go on: tick 4 was cut short .*'f' \(FailAt\) raised "
                                           r"at tick 4.*Build a new Runtime") as e:
            attempt()
        assert e.value.tick == 4 and e.value.instance == "f"
    assert float(rt["c.y"]) == upstream and rt.tick_index == 4     # nothing ran twice
    assert not (tmp_path / "rec").exists()                         # and nothing was recorded over
    fresh = Runtime(load_graph(g))
    fresh.run(3)
    assert fresh.tick_index == 3


def test_an_interrupted_tick_fails_the_runtime_a_completed_one_does_not(write):
    write("slow.py", """
        from ikaros_py import Module, Output
        class Interrupts(Module):
            y = Output(shape=(1,))
            def tick(self):
                if self.tick_index == 2:
                    raise KeyboardInterrupt
                self.y[0] = self.tick_index
    """)
    g = write("g.yaml", "plugins: [slow.py]\nmodules:\n  i: {class: Interrupts}\n  c: {class: Counter}\n")
    rt = Runtime(load_graph(g))
    rt.step()
    rt.step()
    with pytest.raises(KeyboardInterrupt):
        rt.step()
    with pytest.raises(RunError, match="this run cannot go on: tick 2 was cut short"):
        rt.step()


def test_nested_counts_are_budgeted_like_aliases(write, monkeypatch):
    from ikaros_py.graph import loader
    monkeypatch.setattr(loader, "MAX_VALUES", 10_000)          # the real budget is 2,000,000; same rule
    def graph(outer, inner):
        return write("g.yaml", f"modules:\n  c: {{class: Constant, params: {{value: "
                               f"[{{count: {outer}, item: [{{count: {inner}, item: 1.0}}]}}]}}}}\n")
    assert load_graph(graph(50, 50)).instances["c"].params["value"].shape == (50, 50)
    with pytest.raises(GraphError, match=r"g.yaml:2: 'count' of a list item .* the counts of this graph make more "
                                         r"than 10000 modules and items in all"):
        load_graph(graph(200, 200))
