"""Full disks and lost directories.

A write that fails mid-run leaves whole ticks on disk and a meta.json that says
``incomplete`` with their number; a disk full at the start is one line and leaves no lock;
a lock that names no process is stale.  Real limits come from ``ulimit -f`` (RLIMIT_FSIZE
in a subprocess, SIGXFSZ ignored so the write fails with EFBIG); ENOSPC is injected.
"""
import errno
import json
import os
import resource
import signal
import subprocess
import sys

import pytest

from ikaros_py import RunError, Runtime, load_graph, load_recording
from ikaros_py import recording as recording_module
from ikaros_py.cli import main
from ikaros_py.recording import LOCK, RecordingWriter

ROW = 1024 * 8          # bytes per tick of the recorded Noise output (1024 float64)
GRAPH = "modules:\n  n: {class: Noise, params: {size: 1024}}\nrecord: [n.y]\n"


def meta_of(path):
    return json.loads((path / "meta.json").read_text())


def full_disk():
    return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_ulimit_f_mid_run_leaves_an_incomplete_recording_of_whole_ticks(write, tmp_path):
    g = write("g.yaml", GRAPH)
    rec = tmp_path / "R"

    def limit():                              # in the child only: the test process keeps its limits
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (25 * ROW, 25 * ROW))

    code = ("import sys, ikaros_py.recording as r; r.CHUNK_BYTES = 9 * 8192\n"   # a flush every 9 ticks
            "from ikaros_py.cli import main; sys.exit(main(sys.argv[1:]))")
    p = subprocess.run([sys.executable, "-c", code, "run", str(g), "--ticks", "100", "--record", str(rec), "-q"],
                       preexec_fn=limit, capture_output=True, text=True, timeout=120)
    assert p.returncode == 1, p.stderr
    assert "Traceback" not in p.stderr
    assert p.stderr.splitlines()[0] == "error: recording failed at tick 27: File too large"
    meta = meta_of(rec)
    assert meta["status"] == "incomplete" and meta["ticks_recorded"] == 18      # flushes at 9 and 18 fit
    assert "File too large" in meta["reason"]
    assert (rec / "0000_n.y.bin").stat().st_size == 18 * ROW                   # cut back to whole ticks
    assert load_recording(rec).ticks == 18
    assert not (rec / LOCK).exists()


def flaky_writes(monkeypatch, fail_at: int, partial: bool = True):
    """_write_all that works ``fail_at`` times, then writes half (a disk filling up) and raises."""
    real = recording_module._write_all
    calls = []

    def write_all(fh, data):
        calls.append(len(data))
        if len(calls) > fail_at:
            if partial:
                real(fh, data[: len(data) // 2])
            raise full_disk()
        real(fh, data)

    monkeypatch.setattr(recording_module, "_write_all", write_all)
    return calls


def test_disk_full_mid_run_marks_the_recording_incomplete_with_the_ticks_on_disk(write, tmp_path, monkeypatch):
    monkeypatch.setattr(recording_module, "CHUNK_BYTES", 10 * ROW)
    rt = Runtime(load_graph(write("g.yaml", GRAPH)))
    rec = tmp_path / "R"
    flaky_writes(monkeypatch, fail_at=3)                # the lock, then two chunks of 10 ticks
    with pytest.raises(RunError, match="recording failed at tick 30: No space left on device") as info:
        rt.run(100, record=rec)
    assert info.value.instance is None and info.value.tick == 30
    meta = meta_of(rec)
    assert (meta["status"], meta["ticks_recorded"]) == ("incomplete", 20)
    assert "No space left on device" in meta["reason"]
    assert (rec / "0000_n.y.bin").stat().st_size == 20 * ROW     # the half-written chunk is gone
    assert load_recording(rec).ticks == 20
    assert not (rec / LOCK).exists()


def test_disk_full_at_the_last_flush_fails_the_run_and_says_incomplete(write, tmp_path, monkeypatch):
    rt = Runtime(load_graph(write("g.yaml", GRAPH)))
    rec = tmp_path / "R"
    flaky_writes(monkeypatch, fail_at=1)                # the lock only: the one chunk at close fails
    with pytest.raises(RunError, match="recording failed at the end of the run .*No space left"):
        rt.run(5, record=rec)
    meta = meta_of(rec)
    assert (meta["status"], meta["ticks_recorded"], meta["ticks_run"]) == ("incomplete", 0, 5)
    assert (rec / "0000_n.y.bin").stat().st_size == 0
    assert load_recording(rec).ticks == 0


def test_a_meta_that_cannot_be_replaced_is_rewritten_in_place(write, tmp_path, monkeypatch):
    rt = Runtime(load_graph(write("g.yaml", GRAPH)))
    rec = tmp_path / "R"
    writer_init = RecordingWriter.__init__

    def then_full(self, *a, **k):                # after the start, no new file can be made
        writer_init(self, *a, **k)
        monkeypatch.setattr(recording_module, "_write_json", lambda path, data: (_ for _ in ()).throw(full_disk()))

    monkeypatch.setattr(RecordingWriter, "__init__", then_full)
    with pytest.raises(RunError, match="No space left"):
        rt.run(5, record=rec)
    meta = meta_of(rec)
    assert meta["status"] == "incomplete" and meta["ticks_recorded"] == 5   # the data went out, meta did not
    assert load_recording(rec).ticks == 5


def test_disk_full_at_the_start_is_one_line_and_leaves_no_lock(write, tmp_path, monkeypatch, capsys):
    g = write("g.yaml", GRAPH)
    rec = tmp_path / "R"
    monkeypatch.setattr(recording_module, "_write_all", lambda fh, data: (_ for _ in ()).throw(full_disk()))
    assert main(["run", str(g), "--ticks", "5", "--record", str(rec), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"{rec}: cannot write into record directory {rec}: No space left on device"
    assert os.listdir(rec) == []                    # no lock, no half-made lock beside it
    monkeypatch.undo()
    assert main(["run", str(g), "--ticks", "5", "--record", str(rec), "-q"]) == 0
    assert meta_of(rec)["status"] == "complete"


@pytest.mark.parametrize("content", ["", "\n", "garbage", "None host", "-5 host", "123", "99999999999 h"])
def test_a_lock_that_names_no_process_is_stale_and_replaced(write, tmp_path, content):
    rec = tmp_path / "R"
    rec.mkdir()
    (rec / LOCK).write_text(content)
    rt = Runtime(load_graph(write("g.yaml", GRAPH)))
    with pytest.warns(RuntimeWarning, match="removed a lock that names no process"):
        rt.run(3, record=rec)
    assert meta_of(rec)["status"] == "complete" and not (rec / LOCK).exists()


def test_a_live_lock_is_still_refused(write, tmp_path):
    from ikaros_py import GraphError
    rec = tmp_path / "R"
    rec.mkdir()
    import socket
    (rec / LOCK).write_text(f"{os.getppid()} {socket.gethostname()}\n")       # a live process
    rt = Runtime(load_graph(write("g.yaml", GRAPH)))
    with pytest.raises(GraphError, match=f"being written by process {os.getppid()}"):
        rt.run(3, record=rec)
    assert (rec / LOCK).exists() and not (rec / "meta.json").exists()


def test_the_lock_is_never_seen_empty(tmp_path, monkeypatch):
    # the lock file appears by a hard link of a file already written: at the moment its name
    # exists it holds the pid (checked at the link, the one step that makes the name)
    seen = []
    real_link = os.link

    def link(src, dst, *a, **k):
        seen.append(open(src).read())
        return real_link(src, dst, *a, **k)

    monkeypatch.setattr(recording_module.os, "link", link)
    lock = recording_module.acquire_lock(tmp_path)
    assert seen and seen[0].split()[0] == str(os.getpid())
    assert lock.read_text() == seen[0] and os.listdir(tmp_path) == [LOCK]
    recording_module.release_lock(lock)
    assert os.listdir(tmp_path) == []
