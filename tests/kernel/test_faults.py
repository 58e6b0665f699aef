"""Faults during a run: nothing recorded before the fault is lost, messages say what to do."""
import errno

import numpy as np
import pytest

from ikaros_py import GraphError, Runtime, load_graph, load_recording
from ikaros_py.cli import main


def test_check_finite_reports_the_first_output_and_tick(write, tmp_path, capsys):
    write("nan.py", """
        import numpy as np
        from ikaros_py import Module, Output
        class GoesNaN(Module):
            y = Output(shape=(2,))
            def tick(self):
                self.y[0] = np.nan if self.tick_index >= 37 else 1.0
    """)
    g = write("g.yaml", """
        plugins: [nan.py]
        modules:
          src: {class: GoesNaN}
          s:   {class: Scale}
        connections: [{from: src.y, to: s.x}]
        record: [src.y]
    """)
    assert main(["run", str(g), "--ticks", "100", "-q"]) == 0          # off by default
    capsys.readouterr()
    rc = main(["run", str(g), "--ticks", "100", "-q", "--check-finite", "--record", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert rc == 1
    assert "output 'src.y' of module 'src' (GoesNaN) holds a non-finite value (NaN or Inf) after tick 37" in err
    rec = load_recording(tmp_path / "r")
    assert rec.ticks == 38 and np.isnan(rec["src.y"][37, 0]) and not np.isnan(rec["src.y"][:37]).any()


def test_record_directory_vanishing_mid_run_is_a_clear_error(write, tmp_path, capsys):
    write("vanish.py", """
        import shutil
        from ikaros_py import Module, Output, Parameter
        class Vandal(Module):
            target = Parameter(default="")
            y = Output(shape=(1,))
            def tick(self):
                self.y[0] = self.tick_index
                if self.tick_index == 3000:
                    shutil.rmtree(self.target)
    """)
    out = tmp_path / "rec"
    g = write("g.yaml", f"""
        plugins: [vanish.py]
        modules:
          v: {{class: Vandal, params: {{target: "{out}"}}}}
        record: [v.y]
    """)
    rc = main(["run", str(g), "--ticks", "200000", "-q", "--record", str(out)])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert "recording failed" in err and "Traceback" not in err


def test_disk_full_while_flushing_is_exit_1_and_earlier_chunks_stay_readable(write, tmp_path, capsys,
                                                                            monkeypatch):
    from ikaros_py import recording
    g = write("g.yaml", "modules:\n  c: {class: Counter}\nrecord: [c.y]\n")
    monkeypatch.setattr(recording, "CHUNK_BYTES", 8 * 100)       # flush every 100 ticks
    real_flush = recording.RecordingWriter.flush
    calls = {"n": 0}

    def flaky_flush(self):
        calls["n"] += 1
        if calls["n"] == 4:
            raise OSError(errno.ENOSPC, "No space left on device")
        real_flush(self)

    monkeypatch.setattr(recording.RecordingWriter, "flush", flaky_flush)
    rc = main(["run", str(g), "--ticks", "1000", "-q", "--record", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert rc == 1 and "No space left on device" in err and "recording failed" in err
    rec = load_recording(tmp_path / "r")
    assert rec.ticks >= 300
    np.testing.assert_array_equal(rec["c.y"], np.arange(rec.ticks))


def test_graph_cannot_write_outside_the_record_directory(write, tmp_path):
    write("writer.py", """
        from ikaros_py import Module, Output, Parameter
        class FileWriter(Module):
            path = Parameter(default="", doc="where to write")
            y = Output(shape=(1,))
            def tick(self):
                if self.tick_index == 0:
                    p = self.output_path("path")
                    p.parent.mkdir(parents=True, exist_ok=True)
                    p.write_text("data")
    """)
    def graph(path):
        return write("g.yaml", f"""
            plugins: [writer.py]
            modules:
              w: {{class: FileWriter, params: {{path: "{path}"}}}}
        """)

    outside = tmp_path / "outside.txt"
    for bad in (str(outside), "../escape.txt"):
        rt = Runtime(load_graph(graph(bad)))
        with pytest.raises(GraphError, match="may only name files inside the record directory"):
            rt.run(2, record=tmp_path / "rec")
    assert not outside.exists() and not (tmp_path / "escape.txt").exists()
    rt = Runtime(load_graph(graph("sub/ok.txt")))
    with pytest.raises(GraphError, match="run with --record DIR"):
        rt.run(1)
    Runtime(load_graph(graph("sub/ok.txt"))).run(1, record=tmp_path / "rec2")
    assert (tmp_path / "rec2" / "sub" / "ok.txt").read_text() == "data"
    # the user may name any path, on the command line
    assert main(["run", str(graph("x")), "--ticks", "1", "-q", "--set", f"w.path={outside}"]) == 0
    assert outside.read_text() == "data"


def test_a_default_file_name_of_a_module_in_a_graph_file_lands_in_the_record_directory(write, tmp_path,
                                                                                      monkeypatch):
    """A parameter left at its default counts as written where the module is declared: in a
    graph file, inside the record directory (never the working directory); in code, as given."""
    write("writer.py", """
        from ikaros_py import Module, Output, Parameter
        class DefaultWriter(Module):
            path = Parameter(default="default.txt", doc="where to write")
            y = Output(shape=(1,))
            def tick(self):
                if self.tick_index == 0:
                    self.output_path("path").write_text("data")
    """)
    g = write("g.yaml", "plugins: [writer.py]\nmodules:\n  w: {class: DefaultWriter}\n")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    with pytest.raises(GraphError, match=r"'default.txt' \(the default of 'path'\).*run with --record DIR") as exc:
        Runtime(load_graph(g)).run(1)
    assert exc.value.file == str(g) and exc.value.line == 3      # where the module is declared
    Runtime(load_graph(g)).run(1, record=tmp_path / "rec")
    assert (tmp_path / "rec" / "default.txt").read_text() == "data"
    assert list(work.iterdir()) == []
    # the same class in a graph given in code: the user's own choice, relative to the working directory
    cls = load_graph(g).instances["w"].cls
    Runtime(load_graph({"plugins": [cls], "modules": {"w": {"class": "DefaultWriter"}}})).run(1)
    assert (work / "default.txt").read_text() == "data"


def test_a_graph_error_found_at_the_first_tick_marks_the_recording_incomplete(write, tmp_path):
    write("writer.py", """
        from ikaros_py import Module, Output, Parameter
        class FileWriter(Module):
            path = Parameter(default="/abs", doc="where to write")
            y = Output(shape=(1,))
            def tick(self):
                self.output_path("path")
    """)
    g = write("g.yaml", "plugins: [writer.py]\nmodules:\n  w: {class: FileWriter, params: {path: /abs}}\n"
                        "record: [w.y]\n")
    with pytest.raises(GraphError):
        Runtime(load_graph(g)).run(3, record=tmp_path / "r")
    assert load_recording(tmp_path / "r").meta["status"] == "incomplete"
