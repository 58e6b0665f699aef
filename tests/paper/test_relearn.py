"""The measures of the 'learn, then change the world' experiment (experiments/paper/relearn.py)."""
import numpy as np
import pytest

from ikaros_paper.relearn import _laps_to_plateau, _stale


def _mem(used, created, trials, successes, count=None, forget=1.0):
    trials, successes = np.array(trials), np.array(successes)
    return {"used": np.array(used), "created": np.array(created), "trials": trials, "successes": successes,
            "count": np.array(successes if count is None else count), "forget": forget,
            "p": np.where(trials > 0, successes / np.maximum(trials, 1), 0.0)}


def test_stale_counts_the_associations_that_only_failed():
    before = [_mem([True, True, True, False], [0, 1, 2, 0], [10, 10, 4, 0], [10, 5, 4, 0])]
    after = [_mem([True, True, True, True], [0, 1, 9, 3], [14, 12, 1, 1], [10, 7, 1, 1])]
    # entry 0 only failed (4 trials); entry 1 also succeeded; entry 2 was evicted and reused; 3 is new
    out = _stale(before, after)
    assert out["n"] == 1 and out["failed"] == 4
    assert out["p_before"] == 1.0 and np.isclose(out["p_after"], 10 / 14)


def test_laps_to_plateau_is_the_first_lap_within_the_margin():
    assert _laps_to_plateau([0.5, 0.3, 0.105, 0.09], 0.1, 0.1) == 3
    assert _laps_to_plateau([0.5, 0.3], 0.1, 0.1) is None


def test_stale_with_forgetting_counts_failures_from_the_faded_successes():
    f = 0.9
    before = [_mem([True, True], [0, 1], [10.0, 10.0], [10.0, 5.0], count=[30, 8], forget=f)]
    t = 10.0
    for _ in range(3):
        t = f * t + 1
    # entry 0: three failures (successes x f^3, count unchanged); entry 1: a success (count + 1)
    after = [_mem([True, True], [0, 1], [t, 10.0], [10.0 * f ** 3, 5.5], count=[30, 9], forget=f)]
    out = _stale(before, after)
    assert out["n"] == 1 and out["failed"] == 3
    assert np.isclose(out["p_after"], 10.0 * f ** 3 / t)


def test_the_spec_is_found_by_its_built_in_name():
    from ikaros_py.builtins import names
    from ikaros_paper.relearn import load_spec
    spec = load_spec("relearn")
    assert spec["graph"] == str((names("graphs")["multi_agent"]).resolve()) and spec["seeds"] == 10


def _tiny_spec(tmp_path):
    """relearn.yaml cut to one seed and a few laps (5 laps in the moved arena: a plateau lap)."""
    import yaml
    from ikaros_py.builtins import names
    shipped = yaml.safe_load((names("experiments")["relearn"]).read_text())
    shipped.update(graph=str(names("graphs")["multi_agent"].resolve()), seeds=1, train_ticks=500,
                   first_lap_ticks=500, moved_ticks=2400)
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(shipped))
    return path


@pytest.mark.filterwarnings("ignore:Mean of empty slice:RuntimeWarning",
                            "ignore:Degrees of freedom:RuntimeWarning")   # one seed: no sd, no plateau reached
def test_relearn_runs_on_sweeps_and_a_trained_run_is_the_run_made_by_hand(tmp_path, capsys):
    """The five sweeps into OUT; the trained test run continues from the training sweep's final
    state (its curve and stale counts are those of the same run made by hand); --report-only
    remakes the same report from the sweeps."""
    import json

    from ikaros_py import Runtime, load_graph, load_recording
    from ikaros_paper.laps import seed_curves
    from ikaros_paper.relearn import RECORDED, SCOUTS, TRACKERS, _memories, _overrides, collect, main
    from ikaros_paper.relearn import load_spec as load_relearn_spec
    from ikaros_paper.results import multi_agent
    spec_file, out = _tiny_spec(tmp_path), tmp_path / "out"
    assert main([str(spec_file), "--out", str(out), "-o", str(tmp_path / "r.md"), "--workers", "1"]) == 0
    for name in ("train", "same_trained", "same_fresh", "moved_trained", "moved_fresh"):
        index = json.loads((out / name / "sweep.json").read_text())
        assert [r["status"] for r in index["runs"].values()] == ["complete"], name
    trained_state = out / "train" / "relearn" / "seed0" / "state-000000500.npz"
    index = json.loads((out / "moved_trained" / "sweep.json").read_text())
    assert index["state_files"] == {"relearn/seed100": {"path": str(trained_state.resolve()),
                                                        "sha256": index["state_files"]["relearn/seed100"]["sha256"]}}
    spec = load_relearn_spec(spec_file)
    spec["forget"] = 1.0
    graph = load_graph(spec["graph"], overrides=_overrides(spec, True))
    rt = Runtime(graph, seed=100)                       # the moved, trained run by hand
    rt.load_state(trained_state, only=TRACKERS)
    before = _memories(rt)
    rt.run(2400, record=tmp_path / "by_hand", signals=RECORDED)
    after = _memories(rt)
    rt.close()
    curve = seed_curves(multi_agent(load_recording(tmp_path / "by_hand")), SCOUTS)[0]
    got = [r for r in collect(spec, out) if r["moved"] and r["trained"]]
    assert len(got) == 1 and got[0]["seed"] == 0 and len(curve) == 5
    assert got[0]["per_lap"] == curve and got[0]["stale"] == _stale(before, after)
    fresh = [r for r in collect(spec, out) if r["moved"] and not r["trained"]][0]
    assert fresh["per_lap"] != curve and fresh["stale"] is None        # the state made a difference
    capsys.readouterr()
    assert main([str(spec_file), "--out", str(out), "--report-only"]) == 0
    assert capsys.readouterr().out == (tmp_path / "r.md").read_text()
    assert main([str(spec_file), "--out", str(out), "--report-only", "--forget", "0.9"]) == 2   # not what ran
    assert "another --forget" in capsys.readouterr().err


def test_report_only_without_the_sweeps_is_one_line_exit_2(tmp_path, capsys):
    from ikaros_paper.relearn import main
    assert main(["relearn", "--out", str(tmp_path / "none"), "--report-only"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no relearn sweep" in err
