"""Ikaros's standard modules (modules/ikaros/): formulas, Ikaros's Print text, defaults, file formats.

Each expectation is what Ikaros's source (Source/Modules/...) computes for the same input."""
import math

import numpy as np
import pytest

from ikaros_py import load_graph
from ikaros_py.errors import GraphError
from ikaros_py.modules.ikaros import ikaros_class
from ikaros_py.modules.ikaros.base import format_float, format_matrix
from ikaros_py.modules.ikaros.combine import Add, Divide, Multiply, Subtract
from ikaros_py.modules.ikaros.function_generator import FunctionGenerator
from ikaros_py.modules.ikaros.integrator import Integrator
from ikaros_py.modules.ikaros.random_source import Noise, Randomizer
from ikaros_py.modules.ikaros.reduce import Average, Max, Min, Sum
from ikaros_py.modules.ikaros.scale import Scale
from ikaros_py.modules.ikaros.threshold import Threshold
from ikaros_py.modules.ikaros.time_series import TimeSeries
from ikaros_py.runtime import Runtime
from ikaros_py.testing import ModuleHarness


def run_yaml(text, ticks):
    rt = Runtime(load_graph(text))
    for _ in range(ticks):
        rt.step()
    return rt


# -- Print: Ikaros's matrix::print text ---------------------------------------------------------

def test_numbers_print_as_cpp_prints_a_float32():
    assert [format_float(v) for v in (1, 2.5, 0.1 + 0.2, 1 / 3, 1e6, 1e-5, -0.0, math.inf, 123456789)] == \
        ["1", "2.5", "0.3", "0.333333", "1e+06", "1e-05", "-0", "inf", "1.23457e+08"]
    assert format_float(math.nan) == "nan"


def test_print_layout_of_vectors_and_matrices():
    assert format_matrix(np.array([1.0, 2, 3]), "INPUT") == "INPUT = {1, 2, 3}\n"
    assert format_matrix(np.array([[1.0, 2], [3, 4]]), "INPUT") == "INPUT = \n{\n   {1, 2}, \n   {3, 4}\n}\n"
    assert format_matrix(np.zeros((2, 1, 2)), "X") == \
        "X = \n{\n   {\n      {0, 0}\n   }, \n   {\n      {0, 0}\n   }\n}\n"
    assert format_matrix(None, "INPUT") == "INPUT = {}\n"


def test_print_prints_every_tick_what_ikaros_prints(capsys):
    run_yaml("""
modules:
  c: {class: ikaros.Constant, params: {data: [[1, 2], [3, 4.5]]}}
  p: {class: ikaros.Print}
  q: {class: ikaros.Print}
  r: {class: ikaros.Print}
connections:
  - {from: c.OUTPUT, to: p.INPUT}
  - {from: c.OUTPUT, to: r.INPUT, label: scaled}
""", 2)
    out = capsys.readouterr().out
    # unconnected: INPUT = {}; one labelled connection: its label names the value
    assert out == ("INPUT = \n{\n   {1, 2}, \n   {3, 4.5}\n}\nINPUT = {}\n"
                   "scaled = \n{\n   {1, 2}, \n   {3, 4.5}\n}\n") * 2


# -- arithmetic ----------------------------------------------------------------------------------

A, B = np.array([[1.0, -2.0], [3.5, 8.0]]), np.array([[2.0, 4.0], [-1.0, 0.5]])


@pytest.mark.parametrize("cls, expected", [(Add, A + B), (Subtract, A - B), (Multiply, A * B), (Divide, A / B)])
def test_combine_functions_element_by_element(cls, expected):
    h = ModuleHarness(cls, inputs={"INPUT1": A, "INPUT2": B})
    h.step()
    np.testing.assert_array_equal(h["OUTPUT"], expected)
    h.step(INPUT1=2 * A)
    np.testing.assert_allclose(h["OUTPUT"], {Add: 2 * A + B, Subtract: 2 * A - B, Multiply: 2 * A * B,
                                             Divide: 2 * A / B}[cls])


def test_divide_by_zero_is_infinite_as_float_division():
    h = ModuleHarness(Divide, inputs={"INPUT1": np.array([1.0, -1.0]), "INPUT2": np.zeros(2)})
    h.step()
    assert list(h["OUTPUT"]) == [math.inf, -math.inf]


def test_combine_refuses_inputs_of_different_sizes():
    with pytest.raises(GraphError, match="same size"):
        ModuleHarness(Subtract, inputs={"INPUT1": np.zeros(3), "INPUT2": np.zeros(2)})


def test_add_without_input2_passes_input1():
    h = ModuleHarness(Add, inputs={"INPUT1": A})
    h.step()
    np.testing.assert_array_equal(h["OUTPUT"], A)


def test_scale_by_factor_and_scale_input():
    h = ModuleHarness(Scale, params={"factor": 2.5}, inputs={"INPUT": A})
    h.step()
    np.testing.assert_array_equal(h["OUTPUT"], 2.5 * A)
    one = ModuleHarness(Scale, params={"factor": -3}, inputs={"INPUT": np.array([1.5]), "SCALE": np.array([2.0])})
    one.step()
    assert one["OUTPUT"].tolist() == [-9.0]
    one.step(INPUT=np.array([0.5]), SCALE=np.array([4.0]))
    assert one["OUTPUT"].tolist() == [-6.0]


@pytest.mark.parametrize("cls, expected", [(Sum, A.sum()), (Average, A.mean()), (Max, 8.0), (Min, -2.0)])
def test_reduce_functions_give_one_element(cls, expected):
    h = ModuleHarness(cls, inputs={"INPUT": A})
    h.step()
    assert h["OUTPUT"].shape == (1,) and h["OUTPUT"][0] == expected


# -- state over time -----------------------------------------------------------------------------

def test_integrator_follows_its_recurrence_and_clips():
    x = np.array([1.0, -4.0, 10.0])
    h = ModuleHarness(Integrator, params={"alpha": 0.5, "beta": 2.0, "min": -3.0, "max": 12.0}, inputs={"INPUT": x})
    y = np.zeros(3)
    for _ in range(5):
        h.step()
        y = np.clip(0.5 * y + 2.0 * x, -3.0, 12.0)
        np.testing.assert_allclose(h["OUTPUT"], y)
    assert h["OUTPUT"].tolist() == [pytest.approx(3.875), -3.0, 12.0]


def test_integrator_defaults_are_ikaros_s():
    assert (Integrator.parameters["alpha"].default, Integrator.parameters["beta"].default) == (0.9, 0.1)
    h = ModuleHarness(Integrator, inputs={"INPUT": np.array([1.0])})
    h.step()
    h.step()
    assert h["OUTPUT"][0] == pytest.approx(0.9 * 0.1 + 0.1)


def test_time_series_emits_rows_then_holds_the_last():
    h = ModuleHarness(TimeSeries, params={"data": [[1, 2], [3, 4], [5, 6]]})
    rows, trig = [], []
    for _ in range(5):
        h.step()
        rows.append(h["OUTPUT"].tolist())
        trig.append(h["TRIG"][0])
    assert rows == [[1, 2], [3, 4], [5, 6], [5, 6], [5, 6]]
    assert trig == [1, 1, 0, 0, 0]


def test_time_series_loops_and_reads_durations_from_the_first_column():
    h = ModuleHarness(TimeSeries, params={"data": [[2, 10], [1, 20]], "first_column_duration": True, "loop": True})
    seen = []
    for _ in range(6):
        h.step()
        seen.append(h["OUTPUT"].tolist())
    assert seen == [[10], [10], [20], [10], [10], [20]]


@pytest.mark.parametrize("kind, f", [
    ("sine", lambda p: math.sin(p)),
    ("ramp", lambda p: p / (2 * math.pi) % 1.0),
    ("1", lambda p: (2 * (p / (2 * math.pi) % 1.0)) if 2 * (p / (2 * math.pi) % 1.0) < 1
     else 2 - 2 * (p / (2 * math.pi) % 1.0)),
    ("square", lambda p: 1.0 if p / (2 * math.pi) % 1.0 < 0.3 else 0.0),
])
def test_function_generator_uses_ikaros_time_from_tick_one(kind, f):
    dt, freq = 0.1, 2.0
    h = ModuleHarness(FunctionGenerator, params={"type": kind, "frequency": freq, "amplitude": 3.0, "offset": 1.0,
                                                 "shift": 0.05, "duty": 0.3}, tick_duration=dt)
    for tick in range(1, 40):
        h.step()
        assert h["OUTPUT"][0] == pytest.approx(1.0 + 3.0 * f(freq * (tick * dt + 0.05)), abs=1e-9)


def test_function_generator_ticksquare():
    h = ModuleHarness(FunctionGenerator, params={"type": "ticksquare", "basetime": 4, "tickduty": 1})
    out = []
    for _ in range(8):
        h.step()
        out.append(h["OUTPUT"][0])
    assert out == [0, 0, 0, 1, 0, 0, 0, 1]          # t = 1..8 s: 1 where t % 4 < 1


def test_threshold_binary_linear_bypass():
    x = np.array([-1.0, 0.5, 2.0])
    for params, expected in [({}, [0, 1, 1]), ({"threshold": 1.0}, [0, 0, 1]),
                             ({"type": "linear", "threshold": 0.25}, [0, 0.25, 1.75]),
                             ({"bypass": True, "threshold": 9}, x.tolist())]:
        h = ModuleHarness(Threshold, params=params, inputs={"INPUT": x})
        h.step()
        assert h["OUTPUT"].tolist() == expected, params


# -- random --------------------------------------------------------------------------------------

def test_seeded_randomizer_draws_what_std_mt19937_gives():
    """C++ requires the 10000th draw of std::mt19937 (seed 5489) to be 4123659995; libstdc++'s
    uniform_real_distribution<float> makes float(x) / 2**32 of it."""
    h = ModuleHarness(Randomizer, params={"size": [10000], "seed": 5489})
    h.step()
    assert h["OUTPUT"][9999] == np.float32(4123659995) / np.float32(2**32)
    assert h["OUTPUT"][0] == np.float32(3499211612) / np.float32(2**32)   # its first draw
    assert 0 <= h["OUTPUT"].min() and h["OUTPUT"].max() < 1


def test_randomizer_bounds_shape_and_run_seed():
    h = ModuleHarness(Randomizer, params={"size": [2, 3], "min": 5, "max": 2}, seed=3)
    h.step()
    first = h["OUTPUT"].copy()
    assert first.shape == (2, 3) and (first >= 2).all() and (first < 5).all()
    again = ModuleHarness(Randomizer, params={"size": [2, 3], "min": 5, "max": 2}, seed=3)
    again.step()
    np.testing.assert_array_equal(again["OUTPUT"], first)          # seed -1: the run's seed decides
    other = ModuleHarness(Randomizer, params={"size": [2, 3], "min": 5, "max": 2}, seed=4)
    other.step()
    assert not np.array_equal(other["OUTPUT"], first)


def test_noise_adds_uniform_or_gaussian_noise():
    x = np.full(2000, 10.0)
    h = ModuleHarness(Noise, params={"seed": 1}, inputs={"INPUT": x})
    h.step()
    d = h["OUTPUT"] - 10.0
    assert -0.1 <= d.min() < -0.09 and 0.09 < d.max() < 0.1
    g = ModuleHarness(Noise, params={"type": "gaussian", "mean": 1.0, "stddev": 0.5}, inputs={"INPUT": x})
    g.step()
    d = g["OUTPUT"] - 10.0
    assert d.mean() == pytest.approx(1.0, abs=0.05) and d.std() == pytest.approx(0.5, abs=0.05)


# -- names ---------------------------------------------------------------------------------------

def test_registry_names_and_yaml_classes_do_not_clash():
    assert ikaros_class("Sum") == "ikaros.Sum" and ikaros_class("Nope") is None
    g = load_graph("""
modules:
  a: {class: ikaros.Sum}
  b: {class: Sum}
  c: {class: ikaros.Constant}
connections:
  - {from: c.OUTPUT, to: a.INPUT}
""")
    assert g.instances["a"].class_name == "ikaros.Sum" and g.instances["b"].class_name == "Sum"
    assert g.instances["c"].params["data"].tolist() == [1, 2, 3, 4, 5, 6]   # Ikaros's default


# -- files ---------------------------------------------------------------------------------------

def test_output_file_writes_ikaros_csv_and_input_file_reads_it_back(tmp_path):
    rt = Runtime(load_graph(f"""
tick_duration: 0.5
modules:
  c: {{class: ikaros.Constant, params: {{data: [1.25, -2]}}}}
  f: {{class: ikaros.FunctionGenerator, params: {{type: ramp, frequency: 1}}}}
  o: {{class: ikaros.OutputFile, params: {{filename: "{tmp_path / 'out.csv'}"}}}}
  t: {{class: ikaros.OutputFile, params: {{filename: "{tmp_path / 'out.tsv'}", format: tsv, timestamp: tick,
                                           number_format: full}}}}
connections:
  - {{from: c.OUTPUT, to: o.INPUT}}
  - {{from: f.OUTPUT, to: t.INPUT, label: ramp}}
"""))
    rt.run(3)
    rt.close()
    lines = (tmp_path / "out.csv").read_text().splitlines()
    assert lines[0].startswith("time/1,")
    assert lines[1:] == ["0.5,1.2500,-2.0000", "1,1.2500,-2.0000", "1.5,1.2500,-2.0000"]
    ramp = [(k * 0.5) / (2 * math.pi) % 1 for k in (1, 2, 3)]
    tsv = (tmp_path / "out.tsv").read_text().splitlines()
    assert tsv[0] == "tick/1\tramp"                              # a labelled one-element connection
    rows = [line.split("\t") for line in tsv[1:]]
    assert [r[0] for r in rows] == ["1", "2", "3"]
    assert [np.float32(r[1]) for r in rows] == [np.float32(v) for v in ramp]   # the shortest text of each float32

    back = Runtime(load_graph(f"""
modules:
  i: {{class: ikaros.InputFile, params: {{filename: "{tmp_path / 'out.csv'}", send_end_of_file: false}}}}
"""))
    assert lines[0] == "time/1,c.OUTPUT:0,c.OUTPUT:1"           # unlabelled: the source, as Ikaros names it
    assert sorted(back.built.outputs) == ["i.c_OUTPUT", "i.time"]  # c.OUTPUT:0, :1 read back as one vector
    back.step()
    assert back["i.time"].tolist() == [0.5] and back["i.c_OUTPUT"].tolist() == [1.25, -2.0]
    back.close()


def test_input_file_text_format_header_sizes_and_end_of_file(tmp_path):
    data = tmp_path / "tst.dat"
    data.write_text("# a comment\nX/2 Y\n1 2 3   # trailing\n4, 5; 6\n")
    rt = Runtime(load_graph(f"""
modules:
  i: {{class: ikaros.InputFile, params: {{filename: "{data}"}}}}
"""))
    assert sorted(rt.built.outputs) == ["i.X", "i.Y"]
    ran = rt.run()                                              # until the module ends the run
    assert ran == 3 and rt["i.X"].tolist() == [0, 0]           # two records, then zeros and the end
    rt.close()
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,x\n")
    with pytest.raises(GraphError, match="not numeric"):
        load_graph(f"modules:\n  i: {{class: ikaros.InputFile, params: {{filename: \"{bad}\"}}}}\n")


# What libstdc++ (g++ 12, Debian 12: the compiler Ikaros is built with) prints for this program:
#   std::cout << x for x in {1.f, 1e6f, 0.1f + 0.2f, 123456789.f, 0.f / 0.f}
#   std::mt19937 g(7); std::uniform_real_distribution<float>{-0.1f, 0.1f}(g) four times
#   std::mt19937 g(7); std::normal_distribution<float>{0.5f, 2.0f}(g) six times (printf %.9g)
LIBSTDCXX_PRINTS = "1|1e+06|0.3|1.23457e+08|-nan"
LIBSTDCXX_UNIFORM_7 = [-0.084738344, -0.0545321852, 0.0559837595, -0.0362055525]
LIBSTDCXX_NORMAL_7 = [-0.88305676, 2.63858676, 1.25591803, 0.402644634, -0.191310883, 3.97818589]


def test_numbers_and_random_draws_match_libstdcxx():
    f32 = np.float32
    nan = -float("nan")                                # x86 makes 0.f / 0.f with the sign bit set
    assert "|".join(format_float(v) for v in (1, 1e6, f32(0.1) + f32(0.2), 123456789, nan)) \
        == LIBSTDCXX_PRINTS
    noise = ModuleHarness(Noise, params={"seed": 7}, inputs={"INPUT": np.zeros(4)})
    noise.step()
    assert noise["OUTPUT"].astype(f32).tolist() == [float(f32(v)) for v in LIBSTDCXX_UNIFORM_7]
    gauss = ModuleHarness(Noise, params={"type": "gaussian", "seed": 7, "mean": 0.5, "stddev": 2.0},
                          inputs={"INPUT": np.zeros(3)})
    gauss.step()
    gauss.step()                                       # the polar method's saved value carries across ticks
    assert gauss["OUTPUT"].astype(f32).tolist() == [float(f32(v)) for v in LIBSTDCXX_NORMAL_7[3:]]


def test_output_file_names_number_a_sequence_as_ikaros():
    from ikaros_py.modules.ikaros.output_file import sequence_name
    assert sequence_name("data_##.csv", 0) == "data_00.csv" and sequence_name("a#.csv", 12) == "a12.csv"
    assert sequence_name(r"x\#y_###.csv", 3) == "x#y_003.csv" and sequence_name("plain.csv", 5) == "plain.csv"


def test_output_file_json_lines_and_arrays_by_label(tmp_path):
    import json
    model = tmp_path / "json.ikg"                     # an .ikg: two connections into one flattened input
    model.write_text("""<group name="J">
  <module class="Constant" name="A" data="1, 2" /><module class="Constant" name="B" data="0.5" />
  <module class="OutputFile" name="J" filename="o.jsonl" format="jsonl" timestamp="tick" />
  <module class="OutputFile" name="K" filename="o.json" format="json" />
  <connection source="A.OUTPUT" target="J.INPUT" label="pair" delay="0" />
  <connection source="B.OUTPUT" target="J.INPUT" label="half" delay="0" />
  <connection source="B.OUTPUT" target="K.INPUT" label="half" delay="0" />
</group>""")
    rt = Runtime(load_graph(model))
    rt.run(2, record=tmp_path, signals=[], overwrite=True)    # a graph file's files go in the record directory
    rt.close()
    lines = (tmp_path / "o.jsonl").read_text().splitlines()
    # as the Ikaros binary writes them: numbers in the data format (fixed, 4 decimals)
    assert lines == ['{"tick":1,"pair":[1.0000,2.0000],"half":[0.5000]}',
                     '{"tick":2,"pair":[1.0000,2.0000],"half":[0.5000]}']
    assert json.loads((tmp_path / "o.json").read_text()) == [{"time": 1, "half": [0.5]}, {"time": 2, "half": [0.5]}]
    with pytest.raises(GraphError, match='OutputFile JSONL connection label "tick" is reserved'):
        Runtime(load_graph(f"""
modules:
  b: {{class: ikaros.Constant}}
  j: {{class: ikaros.OutputFile, params: {{filename: "{tmp_path / 'x.jsonl'}", format: jsonl}}}}
connections:
  - {{from: b.OUTPUT, to: j.INPUT, label: tick}}
"""))


@pytest.mark.parametrize("cls_name", ["ikaros.Integrator", "ikaros.TimeSeries", "ikaros.Randomizer", "ikaros.Noise",
                                      "ikaros.FunctionGenerator"])
def test_the_ikaros_modules_with_memory_declare_it(cls_name):
    """`ikaros-py check`'s state check: no undeclared memory, save -> load -> tick as uninterrupted."""
    from ikaros_py.checker import check_class
    from ikaros_py.plugins import Registry
    report = check_class(Registry().get(cls_name))
    assert report.problems == [] and report.state_checked, report


@pytest.mark.parametrize("kind", ["uniform", "gaussian"])
def test_a_seeded_ikaros_noise_continues_bit_for_bit_after_save_and_load(kind, tmp_path):
    """Ikaros's own Mersenne Twister (seed >= 0) and the polar method's kept value are state."""
    text = f"""
ticks: 20
modules:
  c: {{class: Constant, params: {{value: [0.0, 0.0, 0.0]}}}}
  n: {{class: ikaros.Noise, params: {{seed: 7, type: {kind}}}}}
connections:
  - {{from: c.y, to: n.INPUT}}
"""
    graph = load_graph(text)
    a = Runtime(graph)
    a.run(7)                       # odd counts of gaussian draws: a kept polar value crosses the save
    a.save_state(tmp_path / "s.npz")
    b = Runtime(graph)
    b.load_state(tmp_path / "s.npz")
    a.run(9)
    b.run(9)
    assert a.outputs["n.OUTPUT"].tobytes() == b.outputs["n.OUTPUT"].tobytes()
    assert np.any(a.outputs["n.OUTPUT"] != 0)


def test_check_leaves_the_working_directory_as_it_was_and_can_run_again(tmp_path, monkeypatch, capsys):
    """`ikaros-py check` builds each instance in a scratch folder of its own: OutputFile's default
    output.csv lands there, not in the user's directory, and the state check's two instances at
    once do not meet (before, the second found the first's file and the check stopped)."""
    from ikaros_py.cli import main
    monkeypatch.chdir(tmp_path)
    for _ in range(2):
        assert main(["check", "ikaros_py.modules.ikaros.output_file"]) == 0
        out = capsys.readouterr().out
        assert "ticked 3 times" in out and "save -> load -> tick as uninterrupted" in out, out
    assert list(tmp_path.iterdir()) == []
