"""The project's conformance .ikg files against what Ikaros printed for them, and the
conformance tool (tools/ikaros_conformance.py) judging kernel-test files as kernel_test.py.

``conformance/NAME.ikg`` with ``NAME.expected``: the text Ikaros 3's Print wrote, recorded
with ``ikaros -b NAME.ikg`` (stdout, Ikaros's own start/stop and log lines left out) from a
build of Ikaros at commit 660266b (see README, "Coming from Ikaros").  Compared tick by
tick: each tick's printed blocks as a set, since Ikaros ticks independent modules in
another order than ours (reverse file order).  Files without one declare ``expected_exit``
/ ``expected_output_contains`` as Ikaros's kernel tests do.
"""
import contextlib
import importlib.util
import io
import re
from pathlib import Path

import pytest

HERE = Path(__file__).parent
FILES = sorted((HERE / "conformance").glob("*.ikg"))
TOOL = HERE.parents[1] / "tools" / "ikaros_conformance.py"


def _tool():
    spec = importlib.util.spec_from_file_location("ikaros_conformance", TOOL)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _run(tool, path):
    from ikaros_py.graph.ikg import parse_xml
    root = parse_xml(path.read_text(), str(path))
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = tool.run_one(tool.ikaros_argv(path, root))
    return root, code, out.getvalue(), err.getvalue()


def _ticks(text, prints):
    """Printed text -> per tick, the sorted blocks (``NAME = ...`` up to the next one)."""
    blocks, cur = [], []
    for line in text.split("\n"):
        if re.match(r"\S.* =( |$)", line):
            if cur:
                blocks.append("\n".join(cur).strip())
            cur = [line]
        elif cur:
            cur.append(line)
    if cur:
        blocks.append("\n".join(cur).strip())
    assert len(blocks) % prints == 0, f"{len(blocks)} printed blocks for {prints} Print modules"
    return [sorted(blocks[i:i + prints]) for i in range(0, len(blocks), prints)]


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_conformance_file_matches_ikaros(path):
    tool = _tool()
    root, code, out, err = _run(tool, path)
    expected = path.with_suffix(".expected")
    if expected.exists():
        assert code == 0, err
        prints = len(re.findall(r'<module[^>]*class="Print"', path.read_text()))
        want = _ticks(expected.read_text(), prints)
        got = _ticks(out, prints)
        assert len(want) == int(root.attrs["stop"]) and got == want
    else:
        assert "expected_exit" in root.attrs, f"{path.name} has neither a .expected file nor expected_exit"
        ok, why = tool.judge(root, code, out + err)
        assert ok, why
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith(f"{path}:")      # one located line


def test_tool_reports_pass_fail_unsupported(tmp_path, capsys):
    (tmp_path / "test_a_ok.ikg").write_text(
        '<group name="A" stop="2" expected_output_contains="{3, 4}">\n'
        '<module class="Constant" name="C" data="3, 4" /><module class="Print" name="P" />\n'
        '<connection source="C.OUTPUT" target="P.INPUT" /></group>')
    (tmp_path / "test_b_wrong.ikg").write_text(
        '<group name="B" stop="1" expected_output_contains="{9, 9}">\n'
        '<module class="Constant" name="C" data="3, 4" /><module class="Print" name="P" />\n'
        '<connection source="C.OUTPUT" target="P.INPUT" /></group>')
    (tmp_path / "test_c_bad_input.ikg").write_text(
        '<group name="C" expected_exit="1" expected_output_contains="outside its output bounds">\n'
        '<module class="Constant" name="C" data="3, 4" /><module class="Print" name="P" />\n'
        '<connection source="C.OUTPUT[5]" target="P.INPUT" /></group>')
    (tmp_path / "test_d_http.ikg").write_text('<group name="D" http_requests="step" />')
    (tmp_path / "test_e_class.ikg").write_text('<group name="E"><module class="KernelOnlyThing" name="X" />'
                                               '</group>')
    (tmp_path / "helper.ikg").write_text('<group name="H" />')           # not test*: not run
    code = _tool().main([str(tmp_path), "--json", str(tmp_path / "r.json")])
    out = capsys.readouterr().out
    assert code == 1                                                     # one file fails
    assert "PASS  test_a_ok.ikg" in out and "PASS  test_c_bad_input.ikg" in out
    assert "FAIL  test_b_wrong.ikg  (missing output: {9, 9})" in out
    assert "UNSUPPORTED  test_d_http.ikg  (needs the Ikaros web UI (http_requests))" in out
    assert "UNSUPPORTED  test_e_class.ikg  (module classes ikaros-py lacks: KernelOnlyThing)" in out
    assert "5 files: 2 pass, 1 fail, 2 unsupported" in out


def test_judge_follows_kernel_test():
    tool = _tool()

    class Root:
        def __init__(self, **attrs):
            self.attrs = attrs
    assert tool.judge(Root(), 0, "")[0]
    assert not tool.judge(Root(), 1, "")[0]
    assert tool.judge(Root(expected_exit="1"), 2, "")[0]                 # our 2 for bad input is Ikaros's 1
    assert not tool.judge(Root(expected_exit="1"), 0, "")[0]
    assert tool.judge(Root(expected_output_contains="a||b"), 0, "b a")[0]
    assert not tool.judge(Root(expected_output_not_contains="x"), 0, "x")[0]
    assert tool.judge(Root(expected_output_once="x"), 0, "x y")[0]
    assert not tool.judge(Root(expected_output_twice="x"), 0, "x")[0]


def test_tool_runs_files_through_the_ikaros_command_line(tmp_path, capsys):
    """The tool runs what kernel_test.py runs (``[cli_args] -b FILE``, ``-s0`` without a
    ``stop``) through ikaros_cli: the root's ``info="true"`` listing is in the output."""
    tool = _tool()
    (tmp_path / "test_a_info.ikg").write_text(
        '<group name="Top" info="true" stop="0" expected_output_contains="Top.K.data: [[4, 5], [6, 0]]">'
        '<module class="Constant" name="K" data="4, 5; 6" /></group>')
    (tmp_path / "test_b_no_info.ikg").write_text(
        '<group name="Top" stop="0" expected_output_contains="Top.K.data:">'
        '<module class="Constant" name="K" data="4, 5; 6" /></group>')
    code = tool.main([str(tmp_path)])
    out = capsys.readouterr().out
    assert "PASS  test_a_info.ikg" in out
    assert "FAIL  test_b_no_info.ikg  (missing output: Top.K.data:)" in out
    assert code == 1

    from ikaros_py.graph.ikg import parse_xml
    path = tmp_path / "x.ikg"
    assert tool.ikaros_argv(path, parse_xml('<group name="R" />', "x")) == ["-s0", "-b", str(path)]
    root = parse_xml('<group name="R" stop="3" cli_args="-d 0.5 -u${TEST_DIR}/out" />', "x")
    assert tool.ikaros_argv(path, root) == ["-d", "0.5", f"-u{tmp_path}/out", "-b", str(path)]
    # with an Ikaros root, its UserData unless cli_args give -u; ${IKAROS_ROOT}, ${USER_DATA} expand
    root = parse_xml('<group name="R" stop="3" cli_args="-d ${IKAROS_ROOT}" />', "x")
    assert tool.ikaros_argv(path, root, tmp_path / "root") == [
        f"-u{tmp_path}/root/UserData", "-d", f"{tmp_path}/root", "-b", str(path)]
    assert tool.expand("${USER_DATA}/a", tmp_path, path.parent) == f"{tmp_path}/UserData/a"


def test_cli_args_run_unless_they_need_what_ikaros_py_lacks(tmp_path, capsys):
    (tmp_path / "test_a_d.ikg").write_text('<group name="A" cli_args="-d nan" expected_exit="1" '
                                           'expected_output_contains="Invalid tick duration" />')
    (tmp_path / "test_b_state.ikg").write_text('<group name="B" cli_args="-W/tmp/s.json" />')
    # -u: Ikaros's user-data folder, where OutputFile writes and InputFile reads (a fixture beside the test)
    (tmp_path / "rows.csv").write_text("v/1\n7\n8\n")
    (tmp_path / "test_c_user.ikg").write_text(
        '<group name="C" stop="2" cli_args="-u${TEST_DIR}" expected_output_contains="{7}||{8}" '
        'expected_file_exists="${TEST_DIR}/copy.csv" expected_file_contains="tick/1,v&#10;1,7.00&#10;2,8.00">'
        '<module class="InputFile" name="I" filename="rows.csv" /><module class="Print" name="P" />'
        '<module class="OutputFile" name="O" filename="copy.csv" timestamp="tick" decimals="2" />'
        '<connection source="I.v" target="P.INPUT" delay="0" />'
        '<connection source="I.v" target="O.INPUT" delay="0" label="v" /></group>')
    (tmp_path / "test_d_sum.ikg").write_text('<group name="D" check_sum="5" expected_output_contains="Correct Check Sum: 5" />')
    (tmp_path / "test_e_wrong_sum.ikg").write_text('<group name="E" check_sum="6" />')
    _tool().main([str(tmp_path)])
    out = capsys.readouterr().out
    assert "PASS  test_a_d.ikg" in out
    assert "UNSUPPORTED  test_b_state.ikg  (needs Ikaros's persistent state files (-W in cli_args))" in out
    assert "PASS  test_c_user.ikg" in out
    assert "PASS  test_d_sum.ikg" in out              # an empty model's sum is 5, as Ikaros's (its tests 284, 285)
    assert "FAIL  test_e_wrong_sum.ikg  (exit=2, expected=0: " in out and "Incorrect Check Sum: 5 != 6" in out
    assert not (tmp_path / "copy.csv").exists()         # the runs write into the tool's copy of DIR, not DIR


def test_files_the_run_writes_are_judged_as_kernel_test_judges_them(tmp_path, capsys):
    """Paths relative to the Ikaros root (``UserData/...``, where OutputFile writes without
    ``-u``), ``initial_file`` written first, then exists / not exists / identical / contains."""
    def body(existing):
        return ('<module class="Constant" name="K" data="1.5, 2" />'
                f'<module class="OutputFile" name="A" filename="a.csv" decimals="1" timestamp="line" '
                f'existing_file="{existing}" />'
                '<module class="OutputFile" name="B" filename="b.csv" decimals="1" timestamp="line" '
                'existing_file="overwrite" />'
                '<connection source="K.OUTPUT" target="A.INPUT" label="k" delay="0" />'
                '<connection source="K.OUTPUT" target="B.INPUT" label="k" delay="0" /></group>')
    files = {
        "test_a_ok": 'expected_file_exists="UserData/a.csv||UserData/b.csv" '
                     'expected_files_identical="UserData/a.csv||${USER_DATA}/b.csv" '
                     'expected_file_contains="line/1,k:0,k:1&#10;0,1.5,2.0" expected_file_not_exists="UserData/c.csv"',
        "test_b_missing": 'expected_file_exists="UserData/c.csv"',
        "test_c_content": 'expected_file_exists="UserData/a.csv" expected_file_contains="0,1.5,2.5"',
        "test_d_unwanted": 'expected_file_exists="UserData/a.csv" expected_file_not_contains="1.5"',
        "test_e_present": 'expected_file_not_exists="UserData/a.csv"',
        # written before the run: appending to it is refused (its header is not A's)
        "test_f_initial": 'initial_file="UserData/a.csv" initial_file_contents="tick/1,x&#10;" expected_exit="1" '
                          'expected_output_contains="header does not match"',
    }
    for name, attrs in files.items():
        existing = "append" if name == "test_f_initial" else "overwrite"
        (tmp_path / f"{name}.ikg").write_text(f'<group name="T" stop="1" {attrs}>' + body(existing))
    code = _tool().main([str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 1
    assert "PASS  test_a_ok.ikg" in out and "PASS  test_f_initial.ikg" in out
    assert "FAIL  test_b_missing.ikg  (missing file: UserData/c.csv)" in out
    assert "FAIL  test_c_content.ikg  (missing file content: 0,1.5,2.5)" in out
    assert "FAIL  test_d_unwanted.ikg  (unexpected file content: 1.5)" in out
    assert "FAIL  test_e_present.ikg  (unexpected file: UserData/a.csv)" in out
    assert "6 files: 2 pass, 4 fail, 0 unsupported" in out
