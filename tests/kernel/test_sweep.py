"""Sweeps: variants and grids of overrides, run in parallel, each into its own recording."""
import csv
import json
from pathlib import Path

import pytest

from ikaros_py import GraphError
from ikaros_py.cli import main
from ikaros_py.sweep import load_results, load_spec, load_sweep, run_sweep


@pytest.fixture
def graph(write, plugin_file):
    return write("g.yaml", f"""
        plugins: [{plugin_file}]
        ticks: 20
        modules:
          c:   {{class: Constant, params: {{value: 1.0}}}}
          s:   {{class: Scale}}
          f:   {{class: FailAt, params: {{at: 1000}}}}
        connections: [{{from: c.y, to: s.x}}]
        record: [s.y, f.y]
    """)


def test_variants_and_grid_run_into_their_own_recordings(write, graph, tmp_path):
    spec = write("sweep.yaml", """
        graph: g.yaml
        ticks: 10
        set: {s.offset: 0.5}
        variants:
          double: {s.factor: 2}
        grid:
          s.factor: [3, -1]
          c.value: [1, 10]
    """)
    loaded = load_spec(spec)
    assert list(loaded["variants"]) == ["double", "factor=3__value=1", "factor=3__value=10",
                                        "factor=-1__value=1", "factor=-1__value=10"]
    summary = run_sweep(loaded, tmp_path / "out", workers=2)
    assert all(r["status"] == "complete" for r in summary["runs"].values())
    sweep = load_sweep(tmp_path / "out")
    assert list(sweep) == list(loaded["variants"])
    assert sweep["double"].ticks == 10
    assert float(sweep["double"]["s.y"][-1]) == 2.5
    assert float(sweep["factor=-1__value=10"]["s.y"][-1]) == -9.5
    index = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert index["runs"]["double/seed0"]["ticks"] == 10
    assert (tmp_path / "out" / "double" / "seed0" / "meta.json").is_file()


def test_a_failing_variant_is_reported_and_the_others_still_run(write, graph, tmp_path, capsys):
    spec = write("sweep.yaml", """
        graph: g.yaml
        variants:
          fine: {}
          breaks: {f.at: 5}
    """)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "-q"]) == 1
    err = capsys.readouterr().err
    assert "run 'breaks/seed0'" in err and "raised at tick 5" in err
    sweep = load_sweep(tmp_path / "out")
    assert list(sweep) == ["fine"] and sweep["fine"].ticks == 20


def test_a_bad_override_fails_before_anything_runs(write, graph, tmp_path, capsys):
    spec = write("sweep.yaml", """
        graph: g.yaml
        variants:
          typo: {s.factr: 2}
    """)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "-q"]) == 2
    err = capsys.readouterr().err
    assert "variant 'typo'" in err and "did you mean 'factor'" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text,words", [
    ("variants: {a: {}}\n", "needs 'graph:'"),
    ("graph: g.yaml\n", "needs 'variants:' or 'grid:'"),
    ("graph: g.yaml\nvariants: {a: {}}\ntiks: 3\n", "did you mean 'ticks'"),
    ("graph: nowhere.yaml\nvariants: {a: {}}\n", "graph file not found"),
    ("graph: g.yaml\ngrid: {s.factor: 3}\n", "non-empty lists"),
    ("graph: g.yaml\nvariants: [a, b]\n", "'variants' must map variant names to overrides"),
    ("graph: g.yaml\nvariants: {a: {}}\nfigure: [fig6, fig7]\n", "'figure' must be one name"),
    ("graph: g.yaml\nvariants: {a: {}}\nseeds: -1\n", "must be positive"),
    ("graph: g.yaml\nvariants: {a: {}}\nseeds: [1, x]\n", "'seeds' must be a count"),
    ("graph: g.yaml\nvariants: {a: {}}\nseeds: 3\nseed: 1\n", "not both"),
    ("graph: g.yaml\nvariants: {a: {}}\nresults: nonesuch\n", "unknown results function"),
])
def test_bad_specs(write, graph, text, words):
    spec = write("sweep.yaml", text)
    with pytest.raises(GraphError, match=words):
        load_spec(spec)


def test_every_shipped_experiment_loads_and_names_a_known_figure():
    from pathlib import Path

    from ikaros_py.figures import figure_catalog
    from ikaros_py.sweep import check_variants
    specs = sorted((Path(__file__).parents[2] / "experiments").glob("*.yaml"))
    assert {p.stem for p in specs} >= {"fig3", "fig6", "fig7", "fig8", "fig9", "uturn"}
    # claims specs (claims.yaml, beyond.yaml: several graphs, read by ikaros_paper.claims) load there
    from ikaros_paper.claims import CLAIMS_SPECS, load_spec as load_claims_spec
    for path in [p for p in specs if p.name in CLAIMS_SPECS]:
        load_claims_spec(path)
    from ikaros_paper.relearn import SPECS as RELEARN_SPECS, load_spec as load_relearn_spec
    for path in [p for p in specs if p.name in RELEARN_SPECS]:      # the relearn experiment's spec
        load_relearn_spec(path)
    specs = [p for p in specs if p.name not in set(CLAIMS_SPECS) | RELEARN_SPECS]
    for path in specs:
        spec = load_spec(path)
        assert spec["figure"] in figure_catalog(), path
        check_variants(spec)                 # every override names a real parameter


@pytest.mark.parametrize("name", ["..", "../evil", "a/b", "/abs", "a\\\\b", "C:x", "results.csv", "-rf"])
def test_a_variant_name_that_is_not_a_plain_directory_name_is_refused_at_its_line(write, graph, name):
    spec = write("sweep.yaml", f"""
        graph: g.yaml
        variants:
          fine: {{}}
          "{name}": {{s.factor: 2}}
    """)
    with pytest.raises(GraphError, match="cannot be a directory name") as info:
        load_spec(spec)
    assert info.value.line == 4


def test_a_sweep_index_without_variants_is_a_clear_error(tmp_path):
    (tmp_path / "sweep.json").write_text('{"runs": {}}')
    with pytest.raises(GraphError, match="no 'variants' mapping"):
        load_sweep(tmp_path)
    assert main(["plot", "fig7", str(tmp_path), "-o", str(tmp_path / "x.png")]) == 2


def test_seeds_as_a_count_or_a_list(write, graph):
    assert load_spec(write("s1.yaml", "graph: g.yaml\nvariants: {a: {}}\nseeds: 3\n"))["seeds"] == [0, 1, 2]
    assert load_spec(write("s2.yaml", "graph: g.yaml\nvariants: {a: {}}\nseeds: [4, 7]\n"))["seeds"] == [4, 7]
    assert load_spec(write("s3.yaml", "graph: g.yaml\nvariants: {a: {}}\nseed: 5\n"))["seeds"] == [5]


def test_a_path_in_the_spec_is_confined_to_the_run_directory(tmp_path, write):
    car = Path(__file__).parents[2] / "graphs" / "car_color.yaml"
    outside = tmp_path / "outside.mp4"
    spec = write("sweep.yaml", f"""
        graph: {car}
        ticks: 3
        variants:
          inside: {{writer.path: video.mp4}}
          escape: {{writer.path: {outside}}}
          up: {{writer.path: ../../up.mp4}}
    """)
    index = run_sweep(load_spec(spec), tmp_path / "out", workers=2)
    assert index["runs"]["inside/seed0"]["status"] == "complete"
    assert (tmp_path / "out" / "inside" / "seed0" / "video.mp4").is_file()
    for run, line in (("escape/seed0", 5), ("up/seed0", 6)):
        assert index["runs"][run]["status"] == "failed"
        assert f"sweep.yaml:{line}:" in index["runs"][run]["error"]
        assert "inside the record directory" in index["runs"][run]["error"]
    assert not outside.exists() and not (tmp_path / "up.mp4").exists()


# -- results.csv, executors, resume --------------------------------------------------------------
CAR_SPEC = """
    graph: {graph}
    ticks: 260
    seeds: 2
    set: {{scene.distractors: 2, scene.width: 320, scene.height: 240}}   # small frames: cheap runs
    variants:
      low_noise: {{scene.noise: 5}}
      high_noise: {{scene.noise: 15}}
"""


@pytest.fixture
def car_spec(write):
    return write("car.yaml", CAR_SPEC.format(graph=Path(__file__).parents[2] / "graphs" / "car_color.yaml"))


def _rows(out):
    with open(out / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_results_table_is_the_same_for_1_and_2_workers_and_dask_and_seeds_matter(car_spec, tmp_path):
    spec = load_spec(car_spec)
    run_sweep(spec, tmp_path / "one", workers=1)
    run_sweep(spec, tmp_path / "two", workers=2, record=False)
    run_sweep(spec, tmp_path / "dask", workers=2, executor="dask", record=False)
    text = (tmp_path / "one" / "results.csv").read_text()
    assert text == (tmp_path / "two" / "results.csv").read_text()
    assert text == (tmp_path / "dask" / "results.csv").read_text()
    assert not (tmp_path / "two" / "low_noise").exists()            # --no-recordings
    rows = _rows(tmp_path / "one")
    assert list(rows[0])[:4] == ["run", "variant", "seed", "scene.distractors"]
    assert {"observer", "passage", "lap", "hidden_ticks", "mean_error"} <= set(rows[0])
    by_run = {}
    for r in rows:
        by_run.setdefault(r["run"], []).append((r["passage"], r["mean_error"]))
    assert list(by_run) == ["low_noise/seed0", "low_noise/seed1", "high_noise/seed0", "high_noise/seed1"]
    assert all(len(v) == 2 for v in by_run.values())                  # two tunnel passages in 260 ticks
    assert by_run["low_noise/seed0"] != by_run["low_noise/seed1"]     # the seed changes the run ...
    assert [r["scene.noise"] for r in rows] == ["5"] * 4 + ["15"] * 4
    table = load_results(tmp_path / "one")                            # ... pandas, from the 'results' extra
    assert table.shape[0] == 8 and table["mean_error"].dtype.kind == "f"
    assert sorted(table["seed"].unique()) == [0, 1]


def test_load_results_without_pandas_gives_dicts_of_numbers(car_spec, tmp_path, monkeypatch):
    import sys
    (tmp_path / "results.csv").write_text("run,variant,seed,lap,mean_error,attention_latency\n"
                                          "a/seed0,a,0,1,0.25,\n")
    monkeypatch.setitem(sys.modules, "pandas", None)
    assert load_results(tmp_path) == [{"run": "a/seed0", "variant": "a", "seed": 0, "lap": 1, "mean_error": 0.25,
                                       "attention_latency": None}]


def test_resume_runs_nothing_the_second_time_and_only_what_is_missing_after_that(car_spec, tmp_path, capsys):
    out = tmp_path / "out"
    spec = load_spec(car_spec)
    first = run_sweep(spec, out, workers=2)
    table = (out / "results.csv").read_text()
    again = run_sweep(spec, out, workers=2, resume=True)
    assert again["runs"] == first["runs"]                             # the same seconds: nothing ran
    assert (out / "results.csv").read_text() == table
    # a run that did not finish (its status lost, its recording gone) is the only one redone
    index = json.loads((out / "sweep.json").read_text())
    index["runs"]["high_noise/seed1"] = {"status": "stopped"}
    (out / "sweep.json").write_text(json.dumps(index))
    third = run_sweep(spec, out, workers=2, resume=True)
    changed = [r for r in third["runs"] if third["runs"][r] != first["runs"][r]]
    assert changed == ["high_noise/seed1"]
    assert (out / "results.csv").read_text() == table
    # a changed spec is refused
    assert main(["sweep", str(car_spec), "--out", str(out), "--resume", "--ticks", "300", "-q"]) == 2
    assert "holds a sweep of a different spec (changed: ticks)" in capsys.readouterr().err


# -- stopping and killing ------------------------------------------------------------------------
@pytest.fixture
def slow_sweep(write):
    """Three runs of ~4 s each, two at a time."""
    plugin = Path(__file__).parent / "plugins" / "slow_modules.py"
    write("slow.yaml", f"""
        plugins: [{plugin}]
        ticks: 200
        modules:
          s: {{class: Sleep, params: {{seconds: 0.02}}}}
        record: [s.y]
    """)
    return write("sweep.yaml", """
        graph: slow.yaml
        variants: {first: {}, second: {}, third: {}}
    """)


def _sigint_as_default():
    """preexec_fn of a child this test sends SIGINT to: a suite started in the background of a
    shell without job control ignores SIGINT, the child would inherit that, and a CLI respects an
    ignored SIGINT (as it should), so it would never see the signal."""
    import signal as _signal
    _signal.signal(_signal.SIGINT, _signal.SIG_DFL)


def _start(spec, out, new_session=False):
    import subprocess
    import sys
    import time
    proc = subprocess.Popen([sys.executable, "-m", "ikaros_py.cli", "sweep", str(spec), "--out", str(out), "-q"],
                            stderr=subprocess.PIPE, text=True, start_new_session=new_session, preexec_fn=_sigint_as_default)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            runs = json.loads((out / "sweep.json").read_text())["runs"]
        except (OSError, ValueError):
            runs = {}
        pids = [r["pid"] for r in runs.values() if r.get("status") == "running"]
        if len(pids) == 2 and all((out / run / "meta.json").is_file() for run in runs
                                  if runs[run].get("status") == "running"):
            return proc, pids
        time.sleep(0.05)
    proc.kill()
    raise AssertionError("the sweep did not start two runs")


def _gone(pid, within=15.0) -> bool:
    import time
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


@pytest.mark.parametrize("signame,code,group", [("SIGINT", 130, False), ("SIGTERM", 143, False),
                                                ("SIGINT", 130, True)])
def test_a_signal_stops_the_running_runs_at_once_and_starts_no_pending_one(slow_sweep, tmp_path, signame, code,
                                                                          group):
    import os
    import signal
    out = tmp_path / "out"
    proc, pids = _start(slow_sweep, out, new_session=group)
    if group:                                       # Ctrl-C in a terminal: the sweep and its workers
        os.killpg(proc.pid, getattr(signal, signame))
    else:                                           # the sweep process alone, as `kill` would
        os.kill(proc.pid, getattr(signal, signame))
    assert proc.wait(timeout=30) == code
    assert f"stopped by {signame}" in proc.stderr.read()
    assert all(_gone(pid) for pid in pids)            # no worker left behind
    runs = json.loads((out / "sweep.json").read_text())["runs"]
    assert runs["first/seed0"]["status"] == runs["second/seed0"]["status"] == "stopped"
    assert runs["third/seed0"]["status"] == "pending" and not (out / "third").exists()
    from ikaros_py import load_recording
    for run in ("first", "second"):                   # stopped at once, mid-run: flushed, readable
        rec = load_recording(out / run / "seed0")
        assert rec.meta["status"] == "incomplete" and rec.ticks < 200


def test_a_killed_worker_fails_its_run_and_the_others_go_on(slow_sweep, tmp_path):
    import os
    import signal
    out = tmp_path / "out"
    proc, pids = _start(slow_sweep, out)
    os.kill(pids[0], signal.SIGKILL)
    assert proc.wait(timeout=60) == 1
    err = proc.stderr.read()
    runs = json.loads((out / "sweep.json").read_text())["runs"]
    killed = next(r for r, v in runs.items() if v.get("pid") == pids[0] or v["status"] == "failed")
    assert runs[killed]["status"] == "failed" and "killed by signal 9" in runs[killed]["error"]
    assert f"run '{killed}'" in err
    assert sorted(v["status"] for v in runs.values()) == ["complete", "complete", "failed"]
    sweep = load_sweep(out)                           # the partial sweep is usable
    assert len(sweep) == 2 and killed.split("/")[0] not in sweep


def test_dask_missing_or_an_address_without_dask_is_a_clear_error(car_spec, tmp_path, monkeypatch, capsys):
    import sys
    monkeypatch.setitem(sys.modules, "distributed", None)
    args = ["sweep", str(car_spec), "--out", str(tmp_path / "out"), "-q"]
    assert main(args + ["--executor", "dask"]) == 2
    assert "--executor dask needs Dask: pip install 'ikaros-py[dask]'" in capsys.readouterr().err
    assert main(args + ["--address", "tcp://127.0.0.1:1"]) == 2
    assert "--address is for --executor dask" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()                            # refused before anything
