"""Recordings, hostile input family 3: what is stored can be read back, damage is a clear error,
one writer per directory, and re-recording deletes only what the recorder made."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from ikaros_py import GraphError, Runtime, load_graph, load_recording
from ikaros_py.cli import main
from ikaros_py.recording import LOCK, RecordingWriter


@pytest.fixture
def recorded(write, tmp_path):
    """A complete 20-tick recording of a ramp and a 3-vector; returns its directory."""
    g = write("g.yaml", """
        modules:
          c: {class: Counter}
          v: {class: Constant, params: {value: [1, 2, 3]}}
        record: ["*"]
    """)
    Runtime(load_graph(g)).run(20, record=tmp_path / "rec")
    return tmp_path / "rec"


def edit_signals(rec, name, **changes):
    index = json.loads((rec / "signals.json").read_text())
    index[name].update(changes)
    (rec / "signals.json").write_text(json.dumps(index))


def test_zero_size_outputs_record_and_do_not_cut_the_other_signals(write, tmp_path):
    write("empty.py", """
        from ikaros_py import Module, Output
        class Empty(Module):
            y = Output(shape=(0, 4))
            def tick(self):
                pass
    """)
    g = write("g.yaml", "plugins: [empty.py]\nmodules:\n  e: {class: Empty}\n  c: {class: Counter}\nrecord: ['*']\n")
    Runtime(load_graph(g)).run(30, record=tmp_path / "rec")
    rec = load_recording(tmp_path / "rec")
    assert rec["e.y"].shape == (30, 0, 4) and rec["c.y"].shape == (30,)
    np.testing.assert_array_equal(rec["c.y"], np.arange(30))


def test_outputs_that_cannot_be_stored_are_refused_before_anything_is_written(write, tmp_path, capsys):
    write("objects.py", """
        import numpy as np
        from ikaros_py import Module, Output
        class Objects(Module):
            y = Output(shape=(2,), dtype=object)
            def tick(self):
                self.y[0] = {"a": 1}
        class Pairs(Module):
            y = Output(shape=(2,), dtype=[("a", "f8"), ("b", "i4")])
            def tick(self):
                pass
    """)
    for cls in ("Objects", "Pairs"):
        g = write(f"{cls}.yaml", f"plugins: [objects.py]\nmodules:\n  o: {{class: {cls}}}\nrecord: [o.y]\n")
        out = tmp_path / f"rec_{cls}"
        assert main(["run", str(g), "--ticks", "2", "-q", "--record", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"{g}:3: cannot record output 'o.y': dtype") and "cannot be recorded" in err
        assert not out.exists()
        assert main(["run", str(g), "--ticks", "2", "-q"]) == 0          # not recorded: fine


@pytest.mark.parametrize("change,message", [
    ({"dtype": "|O"}, "cannot be recorded"),
    ({"dtype": "V8"}, "cannot be recorded"),
    ({"dtype": "f8,i4"}, "cannot be recorded"),
    ({"dtype": "(2,)f8"}, "cannot be recorded"),
    ({"dtype": "nonsense"}, "unknown dtype"),
    ({"dtype": 8}, "unknown dtype"),
    ({"shape": [-1]}, "shape must be a list of non-negative integers"),
    ({"shape": ["3"]}, "shape must be a list of non-negative integers"),
    ({"shape": [2**40, 2**40]}, "too large"),
    ({"shape": 3}, "shape must be a list"),
    ({"file": "../outside.bin"}, "must be a file name inside the recording"),
    ({"file": "/etc/passwd"}, "must be a file name inside the recording"),
    ({"file": "gone.bin"}, "is missing"),
    ({"file": "."}, "must be a file name inside the recording"),
])
def test_a_damaged_signals_json_is_a_clear_error(recorded, change, message):
    edit_signals(recorded, "v.y", **change)
    with pytest.raises(GraphError, match=message) as e:
        load_recording(recorded)
    assert str(e.value).startswith(f"{recorded}: signals.json: signal 'v.y': ")


def test_a_data_file_linked_from_outside_is_refused(recorded, tmp_path):
    secret = tmp_path / "secret.bin"
    secret.write_bytes(b"\0" * 8 * 40)
    os.symlink(secret, recorded / "link.bin")
    edit_signals(recorded, "c.y", file="link.bin")
    with pytest.raises(GraphError, match="is not a plain file inside the recording"):
        load_recording(recorded)


@pytest.mark.parametrize("name,content,message", [
    ("meta.json", b"\x89PNG\r\n\x1a\n\0\0\xff", "meta.json is not valid JSON"),
    ("meta.json", b"[1, 2]", "meta.json must hold a JSON object"),
    ("signals.json", b"{\"v.y\": ", "signals.json is not valid JSON"),
    ("signals.json", b"{\"v.y\": [1]}", "must be an object with 'dtype', 'shape' and 'file'"),
])
def test_damaged_json_files_are_clear_errors(recorded, name, content, message):
    (recorded / name).write_bytes(content)
    with pytest.raises(GraphError, match=message):
        load_recording(recorded)


def test_a_complete_recording_with_data_missing_is_damaged_an_incomplete_one_loads_what_it_has(recorded):
    f = recorded / json.loads((recorded / "signals.json").read_text())["v.y"]["file"]
    f.write_bytes(f.read_bytes()[:8 * 3 * 12 + 5])        # 12 whole ticks and a torn one
    with pytest.raises(GraphError, match=r"damaged recording: the data of 'v.y' .* holds 12 ticks but meta.json "
                                         r"says 20"):
        load_recording(recorded)
    meta = json.loads((recorded / "meta.json").read_text())
    (recorded / "meta.json").write_text(json.dumps(dict(meta, status="incomplete")))
    rec = load_recording(recorded)
    assert rec.ticks == 12 and rec["c.y"].shape == (12,)


def test_a_second_writer_is_refused_while_the_first_writes(tmp_path):
    src = np.zeros(3)
    first = RecordingWriter(tmp_path / "r", {"a": src}, {})
    assert (tmp_path / "r" / LOCK).read_text().split()[0] == str(os.getpid())
    with pytest.raises(GraphError, match=rf"is being written by process {os.getpid()} .*\(lock file {LOCK}\)"):
        RecordingWriter(tmp_path / "r", {"a": src}, {})
    first.capture()
    first.close()
    assert not (tmp_path / "r" / LOCK).exists()
    assert load_recording(tmp_path / "r").ticks == 1        # the refused writer destroyed nothing
    RecordingWriter(tmp_path / "r", {"a": src}, {}).close()   # free again


def test_a_stale_lock_from_a_dead_process_is_taken_over(tmp_path, recwarn):
    import socket
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / LOCK).write_text(f"{dead} {socket.gethostname()}\n")
    w = RecordingWriter(tmp_path / "r", {"a": np.zeros(2)}, {})
    w.close()
    assert any(f"stale lock left by process {dead}" in str(w.message) for w in recwarn)
    assert load_recording(tmp_path / "r").meta["status"] == "complete"


def test_rerecording_deletes_only_the_recorders_files(write, tmp_path):
    rec = tmp_path / "rec"
    g1 = write("g1.yaml", "modules:\n  a: {class: Counter}\n  b: {class: Counter}\nrecord: ['*']\n")
    Runtime(load_graph(g1)).run(5, record=rec)
    (rec / "notes.json").write_text('{"mine": true}')
    (rec / "analysis.bin").write_bytes(b"mine")
    (rec / "plot.tmp").write_text("mine")
    old_files = set(json.loads((rec / "meta.json").read_text())["files"])
    g2 = write("g2.yaml", "modules:\n  z: {class: Counter}\nrecord: ['*']\n")
    Runtime(load_graph(g2)).run(5, record=rec)
    names = {p.name for p in rec.iterdir()}
    assert {"notes.json", "analysis.bin", "plot.tmp"} <= names                 # the user's files stay
    assert not (old_files - {"meta.json", "signals.json"}) & names             # the old recording's data went
    assert set(load_recording(rec)) == {"z.y"}


def test_overwrite_records_beside_the_users_files_and_deletes_none(write, tmp_path, capsys):
    rec = tmp_path / "occupied"
    rec.mkdir()
    for name in ("notes.txt", "data.json", "0000_c.y.bak"):
        (rec / name).write_text("mine")
    g = write("g.yaml", "modules:\n  c: {class: Counter}\nrecord: [c.y]\n")
    assert main(["run", str(g), "--ticks", "3", "-q", "--record", str(rec)]) == 2
    assert "deletes nothing of yours" in capsys.readouterr().err
    assert main(["run", str(g), "--ticks", "3", "-q", "--record", str(rec), "--overwrite"]) == 0
    assert all((rec / n).read_text() == "mine" for n in ("notes.txt", "data.json", "0000_c.y.bak"))
    assert load_recording(rec).ticks == 3


def test_a_users_meta_json_does_not_make_a_directory_a_recording(write, tmp_path, capsys):
    rec = tmp_path / "mine"
    rec.mkdir()
    (rec / "meta.json").write_text('{"experiment": "mine"}')
    g = write("g.yaml", "modules:\n  c: {class: Counter}\nrecord: [c.y]\n")
    assert main(["run", str(g), "--ticks", "3", "-q", "--record", str(rec)]) == 2
    assert "exists and is not a recording" in capsys.readouterr().err
    assert (rec / "meta.json").read_text() == '{"experiment": "mine"}'


def test_a_link_planted_in_a_reused_record_directory_is_not_written_through(write, tmp_path):
    rec, victim = tmp_path / "rec", tmp_path / "victim.txt"
    g = write("g.yaml", "modules:\n  c: {class: Counter}\nrecord: [c.y]\n")
    Runtime(load_graph(g)).run(3, record=rec)
    victim.write_text("precious")
    os.unlink(rec / "signals.json")          # not the recorder's any more: a link to the victim in its place
    os.symlink(victim, rec / "meta.tmp")
    os.symlink(victim, rec / "signals.json")
    try:
        Runtime(load_graph(g)).run(3, record=rec, overwrite=True)
    except GraphError as exc:
        assert "symbolic link" in str(exc)
    assert victim.read_text() == "precious"


def test_a_link_in_a_reused_record_directory_cannot_let_a_graph_path_escape(write, tmp_path, plugin_file):
    outside = tmp_path / "outside"
    outside.mkdir()
    rec = tmp_path / "rec"
    rec.mkdir()
    os.symlink(outside, rec / "sub")
    os.symlink(outside / "x.txt", rec / "direct.txt")
    for path in ("sub/x.txt", "direct.txt"):
        g = write("g.yaml", f"plugins: [{plugin_file}]\nmodules:\n  w: {{class: FileWriter, params: {{path: {path}}}}}\n")
        with pytest.raises(GraphError, match="through a symbolic link"):
            Runtime(load_graph(g)).run(1, record=rec, overwrite=True)
    assert not list(outside.iterdir())
