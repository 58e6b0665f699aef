"""OutputFile writes the files Ikaros 3 writes, byte for byte.

``files/*.ikg`` are the project's models; ``files/expected/`` holds what the Ikaros binary
(built from 660266b) wrote for them with ``ikaros -b -uDIR files.ikg``, then, in the same
folder after ``a.csv``/``h.csv`` were seeded as below, ``ikaros -b -uDIR append.ikg`` twice.
They cover NEWFILE rollover of a ``#`` sequence (JSON arrays closed at each file, the line
count restarting), JSON fields in the shape of their source selection (``OUTPUT[][0]`` keeps
``[[1],[3]]``, a delay range adds the delays as the outer dimension) and appending to an
existing JSON array, JSON Lines file and csv with and without a header.
"""
import warnings
from pathlib import Path

import pytest

from ikaros_py import ikaros_cli
from ikaros_py.errors import GraphError
from ikaros_py.graph import load_graph
from ikaros_py.runtime import Runtime

HERE = Path(__file__).with_name("files")
EXPECTED = HERE / "expected"


def _seed(folder: Path):
    (folder / "a.csv").write_text("line/1,r:0,r:1\n0,9.0,9.0")        # no final line break: Ikaros adds one
    (folder / "h.csv").write_text("0,9.0,9.0\n")


def test_files_and_appends_are_what_ikaros_writes(tmp_path):
    assert ikaros_cli.main(["-b", f"-u{tmp_path}", str(HERE / "files.ikg")]) == 0
    _seed(tmp_path)
    for _ in range(2):
        assert ikaros_cli.main(["-b", f"-u{tmp_path}", str(HERE / "append.ikg")]) == 0
    names = sorted(p.name for p in EXPECTED.iterdir())
    assert len(names) == 11
    for name in names:
        assert (tmp_path / name).read_bytes() == (EXPECTED / name).read_bytes(), name


def test_a_relative_user_data_folder_is_where_files_are_read_and_written(tmp_path, monkeypatch):
    """-u DIR (relative to where ikaros-py starts): InputFile reads there, OutputFile writes there."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "m.ikg").write_text(
        '<group name="U" stop="2"><module class="InputFile" name="I" filename="in.csv" />'
        '<module class="OutputFile" name="O" filename="out.csv" timestamp="tick" decimals="1" />'
        '<connection source="I.x" target="O.INPUT" delay="0" label="y" /></group>')
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "in.csv").write_text("x/2\n1,2\n3,4\n")
    assert ikaros_cli.main(["-b", "-udata", "m.ikg"]) == 0
    assert (tmp_path / "data" / "out.csv").read_text() == "tick/1,y:0,y:1\n1,1.0,2.0\n2,3.0,4.0\n"
    assert Path.cwd() == tmp_path                                   # the working directory is given back
    assert ikaros_cli.main(["-b", "m.ikg"]) == 2                     # without -u: in.csv is not beside us


def _model(tmp_path, outputs: str, connections: str, ticks=3) -> Runtime:
    path = tmp_path / "m.ikg"
    path.write_text(f'<group name="T" stop="{ticks}"><module class="Constant" name="K" data="1.5" />'
                    '<module class="Constant" name="One" data="1" />' + outputs + connections + "</group>")
    return Runtime(load_graph(path))


def test_existing_files_are_refused_or_checked_before_appending(tmp_path):
    rec = tmp_path / "rec"
    rec.mkdir()
    (rec / "x.csv").write_text("old\n")
    rt = _model(tmp_path, '<module class="OutputFile" name="O" filename="x.csv" />',
                '<connection source="K.OUTPUT" target="O.INPUT" label="k" />')
    with pytest.raises(GraphError, match='OutputFile already exists: ".*x.csv"'):
        rt.run(1, record=rec, signals=[], overwrite=True)
    rt.close(on_error="warn")
    assert (rec / "x.csv").read_text() == "old\n"                   # untouched
    rt = _model(tmp_path, '<module class="OutputFile" name="O" filename="x.csv" existing_file="append" />',
                '<connection source="K.OUTPUT" target="O.INPUT" label="k" />')
    with pytest.raises(GraphError, match="Existing OutputFile header does not match the configured columns"):
        rt.run(1, record=rec, signals=[], overwrite=True)
    rt.close(on_error="warn")
    (rec / "x.jsonl").write_text('{"k":[1]}\n{"k":[1,2]}\n')
    rt = _model(tmp_path, '<module class="OutputFile" name="O" filename="x.jsonl" format="jsonl" timestamp="none" '
                'existing_file="append" />', '<connection source="K.OUTPUT" target="O.INPUT" label="k" />')
    with pytest.raises(GraphError, match='invalid JSONL record at line 2: field "k" does not match its configured'):
        rt.run(1, record=rec, signals=[], overwrite=True)
    rt.close(on_error="warn")


def test_newfile_that_cannot_open_warns_and_the_file_goes_on(tmp_path):
    rec = tmp_path / "rec"
    rec.mkdir()
    (rec / "s_1.csv").write_text("taken\n")
    rt = _model(tmp_path, '<module class="OutputFile" name="O" filename="s_#.csv" timestamp="tick" decimals="1" />',
                '<connection source="K.OUTPUT" target="O.INPUT" label="k" delay="0" />'
                '<connection source="One.OUTPUT" target="O.NEWFILE" />')
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rt.run(3, record=rec, signals=[], overwrite=True)
    rt.close()
    assert any("Could not open the next OutputFile; continuing with" in str(w.message) for w in caught)
    assert (rec / "s_0.csv").read_text() == "tick/1,k\n1,1.5\n2,1.5\n3,1.5\n"
    assert (rec / "s_1.csv").read_text() == "taken\n"


def test_real_time_is_one_reading_a_tick_for_every_output_file(tmp_path):
    rt = _model(tmp_path, '<module class="OutputFile" name="A" filename="a.csv" timestamp="real_time" />'
                '<module class="OutputFile" name="B" filename="b.csv" timestamp="real_time" />',
                '<connection source="K.OUTPUT" target="A.INPUT" label="k" delay="0" />'
                '<connection source="K.OUTPUT" target="B.INPUT" label="k" delay="0" />', ticks=5)
    rt.run(5, record=tmp_path, signals=[], overwrite=True)
    rt.close()
    a = (tmp_path / "a.csv").read_text()
    assert a == (tmp_path / "b.csv").read_text()
    times = [float(row.split(",")[0]) for row in a.splitlines()[1:]]
    assert times[0] == 0 and times == sorted(times) and len(times) == 5


def test_an_empty_json_array_is_closed_as_ikaros_closes_it(tmp_path):
    rt = _model(tmp_path, '<module class="Constant" name="Off" data="0" />'
                '<module class="OutputFile" name="E" filename="e.json" format="json" />',
                '<connection source="K.OUTPUT" target="E.INPUT" label="k" />'
                '<connection source="Off.OUTPUT" target="E.WRITE" />')
    rt.run(2, record=tmp_path, signals=[], overwrite=True)
    rt.close()
    assert (tmp_path / "e.json").read_text() == "[]\n"
