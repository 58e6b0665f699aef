"""Sweeps that share or lose their folder, and a full disk under a sweep
(family 4): what a re-run deletes, two sweeps into one OUT, --resume without results.csv,
workers of a killed sweep, scratch recordings, long names, checks before the first run."""
import errno
import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ikaros_py import load_recording
from ikaros_py import sweep as sweep_module
from ikaros_py.sweep import pools as sweep_pools
from ikaros_py.sweep import results as sweep_results
from ikaros_py.sweep import spec as sweep_spec
from ikaros_py.cli import main
from ikaros_py.recording import LOCK
from ikaros_py.sweep import SCRATCH_DIR, load_spec, run_sweep

PLUGINS = Path(__file__).parent / "plugins"


def last_rows(rec):
    """The results function of these tests: one row with the last value of s.y."""
    if "s.y" not in rec:
        return None
    return [{"last": float(rec["s.y"][-1][0]), "ticks": rec.ticks}]


def use_last_rows(monkeypatch):
    """The catalog the spec checks (spec.py) and the worker uses (results.py): only last_rows."""
    for module in (sweep_spec, sweep_results):
        monkeypatch.setattr(module, "results_catalog", lambda: {"last": f"{__name__}:last_rows"})


@pytest.fixture(autouse=True)
def results_function(monkeypatch):
    use_last_rows(monkeypatch)


@pytest.fixture
def spec(write):
    write("g.yaml", f"""
        plugins: [{PLUGINS / 'kernel_modules.py'}]
        ticks: 5
        modules:
          c: {{class: Constant, params: {{value: [1.0]}}}}
          s: {{class: Scale}}
        connections: [{{from: c.y, to: s.x}}]
        record: [s.y]
    """)
    return write("sweep.yaml", """
        graph: g.yaml
        seeds: 2
        results: last
        variants:
          a: {s.factor: 2}
          b: {s.factor: 3}
    """)


def one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err.strip()


# -- what a re-run deletes -------------------------------------------------------------------------
def test_a_rerun_deletes_only_the_recorders_files(spec, write, tmp_path):
    out = tmp_path / "out"
    run_sweep(load_spec(spec), out)
    (out / "a" / "seed0" / "notes.txt").write_text("mine")
    (out / "b" / "seed1" / "video.mp4").write_text("mine too")
    write("sweep.yaml", "graph: g.yaml\nseeds: 2\nresults: last\nvariants:\n  a: {s.factor: 4}\n")
    index = run_sweep(load_spec(spec), out)                      # b is no longer in the spec
    assert index["runs"]["a/seed0"]["status"] == "complete"
    assert (out / "a" / "seed0" / "notes.txt").read_text() == "mine"
    assert float(load_recording(out / "a" / "seed0")["s.y"][-1][0]) == 4.0
    assert sorted(os.listdir(out / "b")) == ["seed1"]            # seed0 had only recorder files: gone
    assert os.listdir(out / "b" / "seed1") == ["video.mp4"]      # the recording went, the user's file stayed


def test_a_recording_a_live_process_holds_is_never_removed(spec, tmp_path, monkeypatch):
    out = tmp_path / "out"
    run_sweep(load_spec(spec), out)
    live = out / "a" / "seed1"
    before = sorted(os.listdir(live))
    (live / LOCK).write_text(f"{os.getppid()} {socket.gethostname()}\n")     # someone is writing there
    monkeypatch.setattr(sweep_pools, "_STOP_WAIT", 0.2)        # how long it waits for that writer to end
    index = run_sweep(load_spec(spec), out)
    assert index["runs"]["a/seed1"]["status"] == "failed"
    assert f"being written by process {os.getppid()}" in index["runs"]["a/seed1"]["error"]
    assert sorted(os.listdir(live)) == sorted(before + [LOCK])     # not a file of it removed
    assert index["runs"]["a/seed0"]["status"] == index["runs"]["b/seed1"]["status"] == "complete"


# -- two sweeps into one OUT -----------------------------------------------------------------------
def test_a_second_sweep_into_a_locked_out_is_refused_with_one_line(spec, tmp_path, capsys):
    out = tmp_path / "out"
    run_sweep(load_spec(spec), out)
    first = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    (out / LOCK).write_text(f"{os.getppid()} {socket.gethostname()}\n")      # a sweep still running
    assert main(["sweep", str(spec), "--out", str(out), "-q"]) == 2
    line = one_line(capsys)
    assert line.startswith(f"{out}: sweep directory {out} is being written by process {os.getppid()}")
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file() and p.name != LOCK} == first


def test_a_stale_sweep_lock_is_taken_over(spec, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / LOCK).write_text("")                       # left by a sweep on a full disk
    with pytest.warns(RuntimeWarning, match="removed a lock that names no process"):
        index = run_sweep(load_spec(spec), out)
    assert all(r["status"] == "complete" for r in index["runs"].values())
    assert not (out / LOCK).exists()                  # released at the end


# -- --resume after results.csv was lost ---------------------------------------------------------
@pytest.mark.parametrize("damage,record", [("delete", True), ("cut mid-line", True), ("cut at a line", True),
                                           ("garbage", True), ("delete", False), ("cut mid-line", False)])
def test_resume_rebuilds_rows_lost_from_results_csv(spec, tmp_path, damage, record):
    out = tmp_path / "out"
    run_sweep(load_spec(spec), out, record=record)
    # mark every run as of the first sweep: one that runs again gets its own seconds (the only
    # field that differs between two runs of one graph, and it can be equal to the millisecond)
    index = json.loads((out / "sweep.json").read_text())
    for entry in index["runs"].values():
        entry["seconds"] = -1.0
    (out / "sweep.json").write_text(json.dumps(index))
    first = index
    table = (out / "results.csv").read_text()
    assert len(table.splitlines()) == 5                                   # header + 4 runs
    if damage == "delete":
        (out / "results.csv").unlink()
    elif damage == "cut mid-line":
        (out / "results.csv").write_text(table[: len(table) - 4])
    elif damage == "cut at a line":
        (out / "results.csv").write_text("".join(table.splitlines(keepends=True)[:3]))
    else:
        (out / "results.csv").write_bytes(b"\xff\xfe\0garbage")
    again = run_sweep(load_spec(spec), out, resume=True, record=record)
    assert (out / "results.csv").read_text() == table
    redone = [r for r in again["runs"] if again["runs"][r] != first["runs"][r]]
    if record:
        assert redone == []                                # rows from the recordings: nothing ran again
    else:
        assert redone                                      # no recordings: the lost runs ran again


# -- a killed sweep ----------------------------------------------------------------------------------
@pytest.fixture
def slow_spec(write):
    write("slow.yaml", f"""
        plugins: [{PLUGINS / 'slow_modules.py'}]
        ticks: 400
        modules:
          s: {{class: Sleep, params: {{seconds: 0.02}}}}
        record: [s.y]
    """)
    return write("slow_sweep.yaml", "graph: slow.yaml\nvariants: {first: {}, second: {}}\n")


def _start(spec, out, *extra, env=None):
    proc = subprocess.Popen([sys.executable, "-m", "ikaros_py.cli", "sweep", str(spec), "--out", str(out), "-q",
                             *extra], stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            runs = json.loads((out / "sweep.json").read_text())["runs"]
        except (OSError, ValueError):
            runs = {}
        pids = [r["pid"] for r in runs.values() if r.get("status") == "running"]
        if len(pids) == 2 and all(_has_lock(out, pid) for pid in pids):
            return proc, pids
        time.sleep(0.05)
    proc.kill()
    raise AssertionError("the sweep did not start two runs")


def _has_lock(out, pid) -> bool:
    """The worker's recording (or scratch recording) is open: a lock in OUT names the worker."""
    for lock in list(out.rglob(LOCK)):
        try:
            if lock.read_text().split()[:1] == [str(pid)]:
                return True
        except OSError:
            pass
    return False


def _gone(pid, within=30.0) -> bool:
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().split(") ")[-1][0]
        except OSError:
            return True
        if state == "Z":
            return True
        time.sleep(0.05)
    return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("record", [True, False])
def test_workers_die_with_a_killed_sweep_and_the_next_sweep_takes_over(slow_spec, tmp_path, record):
    out, temp = tmp_path / "out", tmp_path / "temp"
    temp.mkdir()
    proc, pids = _start(slow_spec, out, *([] if record else ["--no-recordings"]), env={**os.environ, "TMPDIR": str(temp)})
    proc.kill()                                         # SIGKILL: the sweep cannot stop its workers itself
    proc.wait(timeout=30)
    proc.stderr.close()
    assert all(_gone(pid) for pid in pids)              # they died with it: nobody writes on
    if record:
        for run in ("first", "second"):                 # stopped by SIGTERM: flushed and marked
            meta = json.loads((out / run / "seed0" / "meta.json").read_text())
            assert meta["status"] == "incomplete" and meta["reason"] == "stopped by SIGTERM"
    else:                                               # what they recorded is under OUT, nowhere else
        assert not (out / "first").exists() and (out / SCRATCH_DIR).is_dir()
    assert os.listdir(temp) == []                       # nothing in the system's temp folder
    assert (out / LOCK).is_file()                       # the killed sweep's lock, its process gone
    with pytest.warns(RuntimeWarning, match="stale lock"):
        index = run_sweep(load_spec(slow_spec), out, record=record, ticks=3)
    assert [r["status"] for r in index["runs"].values()] == ["complete", "complete"]
    assert not (out / SCRATCH_DIR).exists()
    assert not list(out.rglob(LOCK))


def test_stale_scratch_recordings_are_removed_but_live_ones_stay(spec, tmp_path, monkeypatch):
    out = tmp_path / "out"
    run_sweep(load_spec(spec), out, record=False)
    assert not (out / SCRATCH_DIR).exists() and not (out / "a").exists()
    stale, live = out / SCRATCH_DIR / "run-dead", out / SCRATCH_DIR / "run-live"
    for folder, pid in ((stale, 2**22 + 12345), (live, os.getppid())):
        folder.mkdir(parents=True)
        (folder / "meta.json").write_text("{}")
        (folder / LOCK).write_text(f"{pid} {socket.gethostname()}\n")
    temp = tmp_path / "temp"
    temp.mkdir()
    monkeypatch.setattr("tempfile.tempdir", str(temp))
    run_sweep(load_spec(spec), out, record=False)
    assert not stale.exists() and live.is_dir()
    assert os.listdir(temp) == []                       # nothing went to the system's temp folder


# -- long names --------------------------------------------------------------------------------------
def test_grids_over_long_values_make_short_distinct_folder_names(spec, write, tmp_path):
    long_a, long_b = [1.0 + i / 1000 for i in range(120)], [2.0 + i / 1000 for i in range(120)]
    write("sweep.yaml", f"graph: g.yaml\nresults: last\ngrid:\n  c.value: [{long_a}, {long_b}]\n  s.factor: [1, 2]\n")
    loaded = load_spec(spec)
    names = list(loaded["variants"])
    assert len(set(names)) == 4 and all(len(n.encode()) <= sweep_module.MAX_VARIANT_NAME for n in names)
    assert all(n.startswith("value=1.0_1.001_1.002") or n.startswith("value=2.0_2.001") for n in names)
    index = run_sweep(loaded, tmp_path / "out")
    assert all(r["status"] == "complete" for r in index["runs"].values())
    assert len(list((tmp_path / "out").iterdir())) == 4 + 2                # + sweep.json, results.csv


def test_a_long_explicit_variant_name_is_refused_at_its_line(write, spec):
    write("sweep.yaml", "graph: g.yaml\nvariants:\n  " + "v" * 300 + ": {}\n")
    with pytest.raises(sweep_module.GraphError, match=r"sweep.yaml:3: variant name .* longer than 100 bytes"):
        load_spec(spec)


def test_a_300_letter_instance_name_records(write, tmp_path):
    name = "n" * 300
    g = write("g.yaml", f"modules:\n  {name}: {{class: Noise, params: {{size: 2}}}}\nrecord: ['{name}.y']\n")
    assert main(["run", str(g), "--ticks", "3", "--record", str(tmp_path / "R"), "-q"]) == 0
    rec = load_recording(tmp_path / "R")
    assert rec[f"{name}.y"].shape == (3, 2)
    assert all(len(f) <= 120 for f in os.listdir(tmp_path / "R"))


# -- checks before the first run --------------------------------------------------------------------
def test_a_bad_value_in_the_last_variant_is_exit_2_before_the_first_run(write, tmp_path, capsys):
    write("pairs.yaml", f"plugins: [{PLUGINS / 'kernel_modules.py'}]\nticks: 2\nmodules:\n  p: {{class: Pairs}}\n")
    sizes = list(range(1, 57)) + [10**12]                 # run 57 would need 16 TB
    spec = write("sweep.yaml", f"graph: pairs.yaml\ngrid:\n  p.n: {sizes}\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "-q"]) == 2
    line = one_line(capsys)
    assert line.startswith(f"{spec}:3: variant 'n=1000000000000': ") and "memory" in line
    assert not (tmp_path / "out").exists()


# -- a full disk under a sweep (family 4) -------------------------------------------------------------
def test_disk_full_writing_results_csv_is_one_message_and_no_run_left_running(spec, tmp_path, monkeypatch,
                                                                             capsys):
    calls = []
    real = sweep_module.ResultsTable.write

    def write(self):
        calls.append(1)
        if len(calls) > 1:                   # the first (empty) table at the start goes through
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(self)

    monkeypatch.setattr(sweep_module.ResultsTable, "write", write)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "-q", "--workers", "1"]) == 1
    line = one_line(capsys)
    assert line.startswith(f"error: {out}: cannot write results.csv: No space left on device; the sweep stopped")
    statuses = [r["status"] for r in json.loads((out / "sweep.json").read_text())["runs"].values()]
    assert "running" not in statuses and statuses.count("complete") == 1
    assert not list(out.rglob(LOCK)) and not list(out.rglob("*.tmp"))
    monkeypatch.undo()
    use_last_rows(monkeypatch)
    index = run_sweep(load_spec(spec), out, resume=True)            # and the table is made whole again
    assert all(r["status"] == "complete" for r in index["runs"].values())
    assert len((out / "results.csv").read_text().splitlines()) == 5
