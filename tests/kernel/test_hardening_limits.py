"""Graph features at their limits: every limit is a located GraphError
(exit 2, one line `file:line: message`), found before the work or memory it bounds is spent."""
import os
import stat

import pytest

from ikaros_py import GraphError, load_graph
from ikaros_py.cli import main
from ikaros_py.graph import loader as loader_module
from ikaros_py.graph import yaml_lines
from ikaros_py.graph.arithmetic import ExpressionError, evaluate


def one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err.strip()


# -- instance budget -----------------------------------------------------------------------------
def test_a_counted_group_over_the_budget_is_refused_after_its_first_copy(write, monkeypatch, capsys):
    # 1000 copies of a 1,900-module group (1.9 M modules): the first copy shows the cost
    write("inner.yaml", "modules:\n  m:\n    count: 1900\n    class: Constant\n")
    g = write("outer.yaml", "modules:\n  g:\n    count: 1000\n    graph: inner.yaml\n")
    made = []
    real = loader_module._Loader._add_instance
    monkeypatch.setattr(loader_module._Loader, "_add_instance",
                        lambda self, full, *a: (made.append(full), real(self, full, *a))[1])
    assert main(["validate", str(g)]) == 2
    line = one_line(capsys)
    assert line.startswith(f"{g}:3: ") and "'count' of group 'g' (1000 copies of 1900 modules, estimated" in line
    assert f"more than {loader_module.MAX_INSTANCES} module instances" in line
    assert len(made) == 1900                  # refused after the first copy, not after 100,000 modules


def test_a_counted_module_over_the_budget_is_refused_before_any_is_made(write, monkeypatch):
    monkeypatch.setattr(loader_module, "MAX_INSTANCES", 50)
    g = write("g.yaml", "modules:\n  a: {class: Constant}\n  m:\n    count: 50\n    class: Constant\n")
    with pytest.raises(GraphError, match=r"g.yaml:4: 'count' of module 'm' \(50\): .* more than 50 module"):
        load_graph(g)
    ok = write("ok.yaml", "modules:\n  m:\n    count: 50\n    class: Constant\n")
    assert len(load_graph(ok).instances) == 50          # the budget itself is allowed


def test_many_small_groups_hit_the_budget_at_the_module_that_crosses_it(write, monkeypatch):
    monkeypatch.setattr(loader_module, "MAX_INSTANCES", 10)
    write("pair.yaml", "modules:\n  a: {class: Constant}\n  b: {class: Constant}\n")
    g = write("g.yaml", "modules:\n" + "".join(f"  g{i}: {{graph: pair.yaml}}\n" for i in range(6)))
    with pytest.raises(GraphError, match=r"pair.yaml:2: module 'g5.a': .* more than 10 module instances"):
        load_graph(g)


# -- numbers -------------------------------------------------------------------------------------
def test_arithmetic_on_a_300_digit_integer_is_a_located_error(write):
    g = write("g.yaml", f"params: {{y: {'9' * 300}}}\nmodules:\n"
                        "  c: {class: Constant, params: {value: ['${y * y}']}}\n")
    with pytest.raises(GraphError, match=r"g.yaml:3: '\$\{y \* y\}': parameter 'y' is an integer of .* bits"):
        load_graph(g)


def test_arithmetic_results_up_to_the_64_bit_bound_are_kept():
    assert evaluate("y * 2 + 1", lambda n: 2**62 - 1) == 2**63 - 1
    assert evaluate("-y - 1", lambda n: 2**63 - 2) == -(2**63) + 1


def test_arithmetic_refuses_integers_beyond_64_bits_in_and_out():
    with pytest.raises(ExpressionError, match="the result is an integer of 64 bits"):
        evaluate("y * 2", lambda n: 2**62 + 1)
    with pytest.raises(ExpressionError, match="parameter 'y' is an integer"):
        evaluate("y + 0", lambda n: 10**5000)                 # beyond str()'s 4300 digits too
    with pytest.raises(ExpressionError, match="not a finite number"):
        evaluate("y * 10", lambda n: 1e308)


def test_a_5001_digit_integer_is_refused_by_its_length_with_its_line(write, capsys):
    g = write("g.yaml", "modules:\n  c:\n    class: Constant\n    params: {value: [" + "1" * 5001 + "]}\n")
    assert main(["validate", str(g)]) == 2
    line = one_line(capsys)
    assert line.startswith(f"{g}:4: integer with 5001 digits")


def test_integers_longer_than_64_bits_still_reach_the_parameter_check(write):
    # 400 digits: within the literal limit, so the parameter says what is wrong with it
    g = write("g.yaml", "modules:\n  n: {class: Noise, params: {std: " + "9" * 400 + "}}\n")
    with pytest.raises(GraphError, match="g.yaml:2: .*'std' is too large for a float"):
        load_graph(g)


# -- characters and sizes of files ----------------------------------------------------------------
@pytest.mark.parametrize("char", ["\0", "\x07", "\ufffe"])
def test_a_character_yaml_refuses_is_one_located_line(write, capsys, char):
    g = write("g.yaml", "modules:\n  c: {class: Constant}\n  d: \"x" + char + "y\"\n")
    assert main(["validate", str(g)]) == 2
    line = one_line(capsys)
    assert line.startswith(f"{g}:3: invalid YAML: character #x{ord(char):04x} is not allowed")
    assert "column 8" in line          # the character after `  d: "x`


def test_a_yaml_file_is_read_up_to_a_bound_never_to_its_end(write, monkeypatch):
    monkeypatch.setattr(yaml_lines, "MAX_FILE_BYTES", 1000)
    big = write("big.yaml", "modules:\n  c: {class: Constant}\n" + "#" * 2000 + "\n")
    reads = []
    real_open = open

    class Counting:
        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *a):
            self.fh.close()

        def fileno(self):
            return self.fh.fileno()

        def read(self, n=-1):
            reads.append(n)
            return self.fh.read(n)

    monkeypatch.setattr(yaml_lines, "open", lambda p, mode="r", **k: Counting(real_open(p, mode, **k)),
                        raising=False)
    with pytest.raises(GraphError, match="big.yaml: file larger than"):
        load_graph(big)
    assert reads == []                               # refused by stat, before reading


def test_validate_dev_zero_stops_at_the_bound(capsys, monkeypatch):
    if not os.path.exists("/dev/zero") or not stat.S_ISCHR(os.stat("/dev/zero").st_mode):
        pytest.skip("no /dev/zero")
    monkeypatch.setattr(yaml_lines, "MAX_FILE_BYTES", 1 << 16)
    assert main(["validate", "/dev/zero"]) == 2
    assert one_line(capsys).startswith("/dev/zero: file larger than")


def test_a_fifo_is_read_with_the_bound(tmp_path, monkeypatch):
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    monkeypatch.setattr(yaml_lines, "MAX_FILE_BYTES", 100)
    pid = os.fork()
    if pid == 0:                                       # a writer that never stops on its own
        try:
            with open(fifo, "w") as fh:
                while True:
                    fh.write("# " + "x" * 60 + "\n")
        finally:
            os._exit(0)
    try:
        with pytest.raises(GraphError, match="file larger than"):
            load_graph(fifo)
    finally:
        os.kill(pid, 9)
        os.waitpid(pid, 0)


def test_crlf_files_read_as_text_mode_did(write, tmp_path):
    g = tmp_path / "crlf.yaml"
    g.write_bytes(b"modules:\r\n  c: {class: Constant}\r\n")
    assert list(load_graph(g).instances) == ["c"]
    assert yaml_lines.read_text_bounded(g) == "modules:\n  c: {class: Constant}\n"
