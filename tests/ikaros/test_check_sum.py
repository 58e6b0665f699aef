"""Ikaros's check sum (a root's ``check_sum``), computed as Ikaros 3 computes it.

The numbers are what the Ikaros binary (660266b) reported for the project's own .ikg files:
each file with ``check_sum="0"`` added to its root, ``ikaros -b -s0 FILE`` printed
``Incorrect Check Sum: N != 0``. They cover delays and delay ranges, selectors, groups and
their ports, several connections into one input, pruned connections, matrix and string
parameters, OutputFile and InputFile.
"""
from pathlib import Path

import pytest
from ikg_helpers import load

from ikaros_py import ikaros_cli
from ikaros_py.graph import load_graph
from ikaros_py.graph.ikg import parse_xml
from ikaros_py.ikaros_checksum import check_sum, primes
from ikaros_py.runtime import Runtime

HERE = Path(__file__).parent
IKAROS_SUMS = {
    "conformance/delay_ranges.ikg": 913, "conformance/delays.ikg": 264, "conformance/groups.ikg": 3066,
    "conformance/parameters.ikg": 11399, "conformance/port_delays.ikg": 740, "conformance/pruned.ikg": 167,
    "conformance/selectors.ikg": 1062, "conformance/several_inputs.ikg": 492,
    "conformance/simple_connection.ikg": 7723, "conformance/steps.ikg": 520,
    "files/append.ikg": 1170004, "files/files.ikg": 1497286,
}


def test_primes_are_ikaros_s():
    p = primes()
    assert [next(p) for _ in range(8)] == [2, 3, 5, 7, 11, 13, 17, 19]


@pytest.mark.parametrize("name", sorted(IKAROS_SUMS))
def test_check_sum_is_the_one_ikaros_computes(name, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)                  # nothing is written: no tick runs
    path = HERE / name
    rt = Runtime(load_graph(path))
    assert check_sum(rt, parse_xml(path.read_text(), str(path)).attrs["name"]) == IKAROS_SUMS[name]
    rt.close()


def _with_sum(tmp_path, value):
    text = (HERE / "conformance" / "groups.ikg").read_text().replace("<group ", f'<group check_sum="{value}" ', 1)
    path = tmp_path / "groups.ikg"
    path.write_text(text)
    return path


def test_the_ikaros_command_line_checks_the_root_s_check_sum(tmp_path, capsys):
    assert ikaros_cli.main(["-b", "-s0", str(_with_sum(tmp_path, 3066))]) == 0
    assert "Correct Check Sum: 3066" in capsys.readouterr().out
    assert ikaros_cli.main(["-b", "-s0", str(_with_sum(tmp_path, 3067))]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{tmp_path / 'groups.ikg'}:1:") and err.endswith("Incorrect Check Sum: 3066 != 3067")


def test_a_module_of_another_family_leaves_the_sum_unknown(tmp_path):
    path = tmp_path / "m.ikg"
    path.write_text('<group name="T"><module class="Src" name="A" /><module class="Constant" name="K" /></group>')
    rt = Runtime(load(path))
    assert check_sum(rt, "T") is None
