"""Ikaros's command line (``ikaros-py -b -sN FILE.ikg``...): what a script starting the Ikaros binary sees."""
import subprocess
import sys

import pytest

from ikaros_py.errors import GraphError
from ikaros_py.ikaros_cli import looks_like_ikaros, parse

MODEL = """<group name="Test" stop="3">
    <module class="Constant" name="C" data="1, 2; 3, 4" />
    <module class="Scale" name="S" factor="@gain" />
    <module class="Print" name="P" />
    <connection source="C.OUTPUT" target="S.INPUT" />
    <connection source="S.OUTPUT[1]" target="P.INPUT" />
</group>
"""


def ikaros_py(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ikaros_py.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=60)


@pytest.fixture
def model(tmp_path):
    path = tmp_path / "model.ikg"
    path.write_text(MODEL.replace('factor="@gain"', 'factor="2"'))
    return path


def test_ikaros_command_lines_are_told_apart_from_ours():
    assert looks_like_ikaros(["-b", "-s10", "m.ikg"]) and looks_like_ikaros(["m.ikg"])
    assert looks_like_ikaros(["-w8001", "m.ikg"]) and looks_like_ikaros(["x=1", "m.ikg"])
    assert not looks_like_ikaros(["run", "m.ikg"]) and not looks_like_ikaros(["validate", "m.ikg", "--ticks", "3"])
    assert not looks_like_ikaros(["-b", "m.yaml"]) and not looks_like_ikaros([])


def test_options_attached_or_separate_and_assignments():
    a = parse(["-b", "-s", "12", "-w8001", "gain=3", "m.ikg"])
    assert a.options == {"b": True, "s": "12", "w": "8001"} and a.assignments == {"gain": "3"} and a.file == "m.ikg"
    with pytest.raises(GraphError, match="unknown option '-q'"):
        parse(["-q", "m.ikg"])
    with pytest.raises(GraphError, match="two model files"):
        parse(["a.ikg", "b.ikg"])


def test_batch_runs_the_root_stop_ticks_and_prints_as_ikaros(model):
    proc = ikaros_py("-b", str(model))
    assert proc.returncode == 0, proc.stderr
    # delay 1 (Ikaros's default) on both connections: two ticks of zeros, then 2 * row 1
    assert proc.stdout == "INPUT = {0, 0}\n" * 2 + "INPUT = {6, 8}\n"


def test_s_sets_the_number_of_ticks_and_s0_runs_none(model):
    assert ikaros_py("-b", "-s5", str(model)).stdout.count("INPUT = {6, 8}") == 3
    assert ikaros_py("-b", "-s", "1", str(model)).stdout == "INPUT = {0, 0}\n"
    zero = ikaros_py("-s0", "-b", str(model))
    assert zero.returncode == 0 and zero.stdout == ""


def test_an_assignment_sets_a_root_attribute(tmp_path):
    path = tmp_path / "model.ikg"
    path.write_text(MODEL.replace('stop="3"', 'stop="3" gain="1"'))
    proc = ikaros_py("-b", "gain=0.5", str(path))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "INPUT = {1.5, 2}"


def test_bad_command_lines_are_exit_2_with_one_line(model, tmp_path):
    for args in (["-b", "-z", str(model)], ["-b", "-sx", str(model)], ["-b", str(tmp_path / "missing.ikg")],
                 ["-b", "-L", str(model)]):
        proc = ikaros_py(*args)
        assert proc.returncode == 2, (args, proc.stderr)
        assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr, proc.stderr
    # a connection into a port that does not exist is pruned, as Ikaros prunes it (checked against
    # the binary: "Pruning Top.C.OUTPUT=>Top.S.NOPE"); the required input it leaves empty is the error
    bad = tmp_path / "bad.ikg"
    bad.write_text(model.read_text().replace('target="S.INPUT"', 'target="S.NOPE"'))
    proc = ikaros_py("-b", str(bad))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines[0] == f"warning: {bad}:5: Pruning C.OUTPUT=>S.NOPE (no input 'NOPE' of 'S')", proc.stderr
    assert len(lines) == 2 and lines[1].startswith(f"{bad}:") and "'INPUT' of module 'S'" in lines[1]
    assert "is not connected" in lines[1]


def test_input_file_ends_a_batch_run_as_ikaros_s_end_of_file(tmp_path):
    data = tmp_path / "d.txt"
    data.write_text("A\n1\n2\n")
    path = tmp_path / "eof.ikg"
    path.write_text(f'<group name="F" stop="10"><module class="InputFile" name="I" filename="{data}"/>'
                    '<module class="Print" name="P"/><connection source="I.A" target="P.INPUT" delay="0"/></group>')
    proc = ikaros_py("-b", str(path))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "INPUT = {1}\nINPUT = {2}\nINPUT = {0}\n"        # two records, zeros, the end


def test_help_lists_ikaros_options(model):
    proc = ikaros_py("-h", str(model))
    assert proc.returncode == 0 and "-w" in proc.stdout and "batch_mode" in proc.stdout


def test_info_lists_parameters_as_ikaros_and_stop_0_sets_up_only(tmp_path):
    """-i / info="true": what the Ikaros binary's info printed for this model (checked against it):
    each module's base parameters too (an inherited log level as the level, a level's index as its
    name), each group's, the root's WebUI settings; ragged rows padded with 0."""
    path = tmp_path / "info.ikg"
    path.write_text('<group name="Top" stop="0" info="true"><module class="Constant" name="C" data="1, 2; 3" '
                    'log_level="8" /><module class="Scale" name="S" factor="0.5" /><group name="G" log_level="print">'
                    '<module class="Print" name="P" /></group><connection source="C.OUTPUT" target="S.INPUT" />'
                    '<connection source="S.OUTPUT" target="G.P.INPUT" /></group>')
    proc = ikaros_py("-b", str(path))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "\n" + "\n".join(IKAROS_INFO) + "\n"           # no tick runs: no Print output


IKAROS_INFO = [
    'Parameters:',
    '\tTop.C.async: false',
    '\tTop.C.color: black',
    '\tTop.C.data: [[1, 2], [3, 0]]',
    '\tTop.C.log_level: debug',
    '\tTop.C.module_start: at_tick',
    '\tTop.C.start_tick: 0',
    '\tTop.G.P.async: false',
    '\tTop.G.P.color: black',
    '\tTop.G.P.log_level: print',
    '\tTop.G.P.module_start: at_tick',
    '\tTop.G.P.start_tick: 0',
    '\tTop.G.log_level: print',
    '\tTop.G.module_start: at_tick',
    '\tTop.G.start_tick: 0',
    '\tTop.S.async: false',
    '\tTop.S.color: black',
    '\tTop.S.factor: 0.5',
    '\tTop.S.log_level: warning',
    '\tTop.S.module_start: at_tick',
    '\tTop.S.start_tick: 0',
    '\tTop.color: black',
    '\tTop.gray_quality: 70',
    '\tTop.log_level: warning',
    '\tTop.module_start: at_tick',
    '\tTop.rgb_quality: 75',
    '\tTop.snapshot_interval: 0.1',
    '\tTop.start_tick: 0',
    '\tTop.webui_log_buffer_limit: 500',
    '\tTop.webui_req_int: 0.1',
]


def test_base_parameters_ikaros_py_cannot_follow_are_refused(tmp_path):
    for attr in ('start_tick="5"', 'module_start="first_data"'):
        path = tmp_path / "late.ikg"
        path.write_text(f'<group name="T" stop="1"><module class="Constant" name="C" data="1" {attr} /></group>')
        proc = ikaros_py("-b", str(path))
        assert proc.returncode == 2 and proc.stderr.startswith(f"{path}:1:"), proc.stderr
        assert attr.split("=")[0] in proc.stderr


def test_bare_module_class_is_a_no_op_module_as_in_ikaros(tmp_path):
    """``class="Module"`` (directly or through ``@attr``) sets up and ticks doing nothing, as the
    Ikaros binary does; a connection into it is pruned (it has no ports), as the binary prunes it."""
    path = tmp_path / "empty.ikg"
    path.write_text('<group name="Top" stop="2" kind="Module">'
                    '<module class="Module" name="E" data="1" />'
                    '<module class="@kind" name="F" />'
                    '<module class="Constant" name="C" data="7" /><module class="Print" name="P" />'
                    '<connection source="C.OUTPUT" target="P.INPUT" /></group>')
    proc = ikaros_py("-b", str(path))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("INPUT = ") == 2 and "INPUT = {7}" in proc.stdout      # two ticks ran
    bad = tmp_path / "bad.ikg"
    bad.write_text('<group name="Top" stop="1"><module class="Module" name="E" />'
                   '<module class="Constant" name="C" data="7" />'
                   '<connection source="C.OUTPUT" target="E.INPUT" /></group>')
    proc = ikaros_py("-b", str(bad))                 # Ikaros prunes a connection into it, and runs
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.strip() == f"warning: {bad}:1: Pruning C.OUTPUT=>E.INPUT (no input 'INPUT' of 'E')"


def test_bad_tick_duration_and_empty_option_give_ikaros_s_messages(model):
    for d in ("nan", "0", "-1", "x"):
        proc = ikaros_py(f"-d{d}", "-b", str(model))
        assert proc.returncode == 2
        assert proc.stderr.strip() == (f'command line: Invalid tick duration "{d}". '
                                       "Expected a finite positive number of seconds.")
    proc = ikaros_py("user_data=", "-b", str(model))
    assert proc.returncode == 2
    assert 'Command-line option "user_data" requires a non-empty value' in proc.stderr
    assert ikaros_py("-d0.5", "-s1", "-b", str(model)).returncode == 0


def test_an_option_value_may_start_with_a_dash_unless_it_is_an_option():
    """Ikaros's options.h: the next argument is a value unless it is one of the options
    (``-b``, or ``-sVALUE`` of an option that takes one); checked with the binary's test 285."""
    assert parse(["-a", "-banana", "m.ikg"]).options["a"] == "-banana"
    assert parse(["-s", "-1", "m.ikg"]).options["s"] == "-1"
    for argv in (["-a", "-b", "m.ikg"], ["-a", "-s5", "m.ikg"], ["-a", "--", "m.ikg"]):
        with pytest.raises(GraphError, match="needs a value"):
            parse(argv)
