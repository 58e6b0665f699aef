"""Sweeps that carry a learned state: ``save_state`` keeps each run's final state in its
recording, ``load_state`` starts each run from one (ikaros_py/sweep/states.py)."""
import json

import numpy as np
import pytest

from ikaros_py import GraphError, Runtime, load_graph, load_recording
from ikaros_py.cli import main
from ikaros_py.sweep import load_spec, run_sweep


@pytest.fixture
def graph(write, plugin_file):
    # a seeded random walk (rng state) into an accumulator with a delayed self-loop (buffer state)
    return write("g.yaml", f"""
        plugins: [{plugin_file}]
        ticks: 20
        modules:
          walk: {{class: RandomWalk}}
          acc:  {{class: Accumulate}}
          mix:  {{class: Accumulate}}
        connections:
          - {{from: walk.y, to: acc.x}}
          - {{from: acc.y, to: mix.x, delay: 2}}
        record: [walk.y, acc.y, mix.y]
    """)


def _values(rec):
    return {k: np.asarray(v) for k, v in rec.items()}


def test_a_second_sweep_from_the_saved_states_continues_bit_for_bit(write, graph, tmp_path):
    n = 7
    first = write("first.yaml", f"graph: g.yaml\nticks: {n}\nseeds: [3, 4]\nvariants: {{a: {{}}}}\nsave_state: true\n")
    run_sweep(load_spec(first), tmp_path / "one", workers=1)
    for seed in (3, 4):
        rec = tmp_path / "one" / "a" / f"seed{seed}"
        state = rec / f"state-{n:09d}.npz"
        assert state.is_file() and state.name in json.loads((rec / "meta.json").read_text())["files"]
        rt = Runtime(load_graph(graph), seed=seed)          # Runtime.load_state accepts it
        assert rt.load_state(state)["tick"] == n and rt.clock.tick == n
    second = write("second.yaml", f"graph: g.yaml\nticks: {n}\nseeds: [3, 4]\nvariants: {{a: {{}}}}\n"
                                  "load_state: {file: 'one/a/seed{seed}'}\n")
    index = run_sweep(load_spec(second), tmp_path / "two", workers=1)
    assert all(r["status"] == "complete" for r in index["runs"].values())
    for seed in (3, 4):
        whole = Runtime(load_graph(graph), seed=seed)      # one uninterrupted run of 2n ticks
        whole.run(2 * n, record=tmp_path / f"whole{seed}")
        a, b = _values(load_recording(tmp_path / f"whole{seed}")), _values(load_recording(tmp_path / "two" / "a" /
                                                                                            f"seed{seed}"))
        assert load_recording(tmp_path / "two" / "a" / f"seed{seed}").ticks == n
        for sig in a:
            assert a[sig][n:].tobytes() == b[sig].tobytes(), (seed, sig)
    fresh = run_sweep(load_spec(first), tmp_path / "fresh", workers=1)          # without the state: another run
    assert fresh["runs"]["a/seed3"]["status"] == "complete"
    assert _values(load_recording(tmp_path / "fresh" / "a" / "seed3"))["mix.y"].tobytes() != \
        _values(load_recording(tmp_path / "two" / "a" / "seed3"))["mix.y"].tobytes()


def test_a_rerun_removes_the_state_file_with_the_recording(write, graph, tmp_path):
    spec = write("s.yaml", "graph: g.yaml\nticks: 5\nvariants: {a: {}}\nsave_state: true\n")
    run_sweep(load_spec(spec), tmp_path / "out", workers=1)
    assert (tmp_path / "out" / "a" / "seed0" / "state-000000005.npz").is_file()
    run_sweep(load_spec(spec), tmp_path / "out", workers=1, ticks=3)
    assert sorted(p.name for p in (tmp_path / "out" / "a" / "seed0").glob("state-*")) == ["state-000000003.npz"]


def test_only_loads_the_named_instances_and_index_maps_seeds(write, graph, tmp_path):
    train = write("train.yaml", "graph: g.yaml\nticks: 6\nseeds: [0, 1]\nvariants: {t: {}}\nsave_state: true\n")
    run_sweep(load_spec(train), tmp_path / "train", workers=1)
    test = write("test.yaml", """
        graph: g.yaml
        ticks: 4
        seeds: [100, 101]
        variants: {t: {}}
        load_state: {file: 'train/{variant}/seed{index}/state-000000006.npz', only: [acc]}
    """)
    spec = load_spec(test)
    index = run_sweep(spec, tmp_path / "test", workers=1)
    assert index["state_files"]["t/seed101"]["path"].endswith("train/t/seed1/state-000000006.npz")
    for k, seed in enumerate((100, 101)):
        rec = load_recording(tmp_path / "test" / "t" / f"seed{seed}")
        assert rec.meta["start_tick"] == 0 and rec.meta["loaded_state"]["only"] == ["acc"]
        trained = _values(load_recording(tmp_path / "train" / "t" / f"seed{k}"))
        fresh = Runtime(load_graph(graph), seed=seed)       # what seed 100+k does without the state
        fresh.run(1)
        walk, acc = _values(rec)["walk.y"], _values(rec)["acc.y"]
        assert walk[0].tobytes() == fresh["walk.y"].tobytes()           # walk: not loaded, its own seed
        assert np.array_equal(acc[0], trained["acc.y"][-1] + walk[0])    # acc: went on from seed k's state
        assert not _values(rec)["mix.y"][0].any()                       # mix: not loaded, starts at 0


def test_a_state_that_fails_to_load_fails_that_run_only(write, graph, tmp_path):
    run_sweep(load_spec(write("t.yaml", "graph: g.yaml\nticks: 4\nseeds: [0, 1]\nvariants: {a: {}}\n"
                                         "save_state: true\n")), tmp_path / "train", workers=1)
    (tmp_path / "train" / "a" / "seed1" / "state-000000004.npz").write_bytes(b"not a state")
    spec = write("s.yaml", "graph: g.yaml\nticks: 3\nseeds: [0, 1]\nvariants: {a: {}}\n"
                           "load_state: {file: 'train/a/seed{seed}'}\n")
    index = run_sweep(load_spec(spec), tmp_path / "out", workers=1)
    assert index["runs"]["a/seed0"]["status"] == "complete"
    assert index["runs"]["a/seed1"]["status"] == "failed"
    assert "state-000000004.npz" in index["runs"]["a/seed1"]["error"]


def test_a_missing_state_file_is_exit_2_at_the_load_state_line_before_any_run(write, graph, tmp_path, capsys):
    run_sweep(load_spec(write("t.yaml", "graph: g.yaml\nticks: 4\nseeds: [0]\nvariants: {a: {}}\n"
                                         "save_state: true\n")), tmp_path / "train", workers=1)
    spec = write("s.yaml", """
        graph: g.yaml
        seeds: [0, 1]
        variants: {a: {}}
        load_state:
          file: train/a/seed{seed}
    """)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"{spec}:5:" in err
    assert "run 'a/seed1'" in err and str(tmp_path / "train" / "a" / "seed1") in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text,line,words", [
    ("load_state: {file: 's{seed}-{run}.npz'}\n", 4, "placeholder {run}"),
    ("load_state: {file: 's{seed:03d}.npz'}\n", 4, "placeholder {seed:03d}"),
    ("load_state: {file: 's{seed.npz'}\n", 4, "literal braces"),
    ("load_state:\n  file: 1\n", 5, "'file' must be a path"),
    ("load_state: s.npz\n", 4, "must be a mapping"),
    ("load_state: {file: s.npz, onyl: [x]}\n", 4, "did you mean 'only'"),
    ("load_state:\n  file: s.npz\n  only: acc\n", 6, "'only' must be a non-empty list"),
    ("save_state: yes please\n", 4, "'save_state' must be true or false"),
])
def test_bad_state_keys_are_located(write, graph, text, line, words):
    spec = write("s.yaml", "graph: g.yaml\nseeds: [0]\nvariants: {a: {}}\n" + text)
    with pytest.raises(GraphError, match=words.replace("{", r"\{").replace("(", r"\(")) as err:
        load_spec(spec)
    assert err.value.file == str(spec) and err.value.line == line


def test_save_state_without_recordings_is_refused(write, graph, tmp_path, capsys):
    spec = write("s.yaml", "graph: g.yaml\nvariants: {a: {}}\nsave_state: true\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "-q", "--no-recordings"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"{spec}:3:" in err and "--no-recordings" in err
    plain = write("p.yaml", "graph: g.yaml\nvariants: {a: {}}\n")       # the key given by --set: named so
    assert main(["sweep", str(plain), "--out", str(tmp_path / "out"), "-q", "--no-recordings",
                 "--set", "save_state=true"]) == 2
    assert capsys.readouterr().err.startswith("--set save_state: save_state: ")
    assert main(["sweep", str(plain), "--out", str(tmp_path / "out"), "-q", "--set", "load_state={file: x.npz}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("--set load_state: ") and str(tmp_path / "x.npz") in err


def test_a_spec_dict_built_in_code_is_checked_too(graph, tmp_path):
    spec = {"spec": str(tmp_path / "made-in-code"), "description": "", "graph": str(graph), "ticks": 3,
            "seeds": [0], "signals": None, "figure": None, "results": None, "variants": {"a": {}},
            "lines": {"a": {}}, "load_state": {"file": "nowhere/{variant}.npz"}}
    with pytest.raises(GraphError, match="nowhere/a.npz does not exist"):
        run_sweep(spec, tmp_path / "out")
    spec["load_state"] = {"file": "x.npz", "only": "acc"}
    with pytest.raises(GraphError, match="'only' must be a non-empty list"):
        run_sweep(spec, tmp_path / "out")


def test_resuming_with_a_changed_state_file_is_refused_as_another_spec(write, graph, tmp_path):
    run_sweep(load_spec(write("t.yaml", "graph: g.yaml\nticks: 4\nseeds: [0, 1]\nvariants: {a: {}}\n"
                                         "save_state: true\n")), tmp_path / "train", workers=1)
    spec = load_spec(write("s.yaml", "graph: g.yaml\nticks: 3\nseeds: [0, 1]\nvariants: {a: {}}\n"
                                     "load_state: {file: 'train/a/seed{seed}'}\n"))
    run_sweep(spec, tmp_path / "out", workers=1)
    again = run_sweep(spec, tmp_path / "out", workers=1, resume=True)        # the same states: nothing to do
    assert all(r["status"] == "complete" for r in again["runs"].values())
    other = Runtime(load_graph(graph), seed=7)                               # another state, same file name
    other.run(4)
    other.save_state(tmp_path / "train" / "a" / "seed1" / "state-000000004.npz")
    with pytest.raises(GraphError, match="different spec .*the state files it starts from changed"):
        run_sweep(spec, tmp_path / "out", workers=1, resume=True)
    changed = dict(spec, load_state={"file": "train/a/seed{seed}", "only": ["acc"]})
    with pytest.raises(GraphError, match="different spec .*changed: load_state"):
        run_sweep(changed, tmp_path / "out", workers=1, resume=True)


def test_resume_of_a_run_that_started_from_a_state_continues_from_its_checkpoint(write, graph, tmp_path):
    run_sweep(load_spec(write("t.yaml", "graph: g.yaml\nticks: 7\nvariants: {a: {}}\nsave_state: true\n")),
              tmp_path / "train", workers=1)
    spec = load_spec(write("s.yaml", "graph: g.yaml\nticks: 20\nvariants: {a: {}}\nsave_state: true\n"
                                     "load_state: {file: train/a/seed0}\n"))
    out, run = tmp_path / "out", tmp_path / "out" / "a" / "seed0"
    run_sweep(spec, out, workers=1, checkpoint_every=5)        # ticks 8..27: checkpoints at 25 and 20 kept
    whole = _values(load_recording(run))
    assert load_recording(run).meta["start_tick"] == 7 and (run / "state-000000027.npz").is_file()
    index = json.loads((out / "sweep.json").read_text())       # interrupted after the checkpoint at 25
    index["runs"]["a/seed0"] = {"status": "stopped"}
    (out / "sweep.json").write_text(json.dumps(index))
    meta = json.loads((run / "meta.json").read_text())
    meta.update(status="running", ticks_recorded=19)
    (run / "meta.json").write_text(json.dumps(meta))
    (run / "state-000000027.npz").unlink()
    again = run_sweep(spec, out, workers=1, resume=True, checkpoint_every=5)
    assert again["runs"]["a/seed0"]["status"] == "complete", again["runs"]
    rec = load_recording(run)
    assert rec.meta["resumed"][0]["tick"] == 25 and rec.ticks == 20 and (run / "state-000000027.npz").is_file()
    assert {k: v.tobytes() for k, v in _values(rec).items()} == {k: v.tobytes() for k, v in whole.items()}
