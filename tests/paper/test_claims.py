"""The claims report (ikaros_paper.claims) on short runs: the conditions run as sweeps
(ikaros_py.sweep.run_sweep), the one per-lap error behind results.csv, the figures and the
claims, the report, and the claims that already hold after two laps on two seeds.  The full
report (experiments/claims.yaml, ten seeds of ten laps) is made by
`python -m ikaros_paper.claims experiments/claims.yaml`."""
import json
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import load_recording
from ikaros_py.sweep import read_results
from ikaros_paper import claims
from ikaros_paper import multi_agent_figures as figs
from ikaros_paper.laps import lap_errors, lap_means, seed_curves

ROOT = Path(__file__).parents[2]

# fov60 is the default graph (served by the default condition), fov30 runs in the fig7 sweep
SHORT = {"seeds": 2, "ticks": 1400, "car_ticks": 700, "branch_ticks": 1000, "workers": 2,
         "conditions": ["default", "fov30", "fov60", "car_color", "branching"]}


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    out = tmp_path_factory.mktemp("claims")
    spec_path = out / "short.yaml"
    spec_path.write_text(json.dumps(SHORT))                  # JSON is YAML
    spec = claims.load_spec(spec_path)
    results, failed = claims.run_all(spec, out / "runs", progress=False)
    return spec, out, results, failed


def test_the_conditions_run_as_sweeps_with_results_tables(short):
    spec, out, results, failed = short
    assert failed == []
    runs = out / "runs"
    # one sweep per family; fov60 is the default graph and is not run twice
    assert {p.name for p in runs.iterdir()} == {"specs", "multi_agent", "fig7", "branching", "car_color"}
    index = json.loads((runs / "fig7" / "sweep.json").read_text())
    assert list(index["variants"]) == ["fov=30"] and index["ticks"] == 1400 and index["seeds"] == [0, 1]
    assert all(s["status"] == "complete" for s in index["runs"].values())
    assert spec["runs"] == 2 * 4                                         # multi_agent, fig7, branching, car_color
    rows = read_results(runs / "multi_agent")
    assert {r["observer"] for r in rows} == {*claims.SCOUTS, *claims.POOLINGS}
    car = read_results(runs / "car_color")
    assert {r["variant"] for r in car} == {"start0", "start1"}
    assert all(r["hidden_path"] > 0 and r["certainty_rises"] in ("True", "False") for r in car
               if r["observer"] == "attentive_tracker")
    assert set(results) == set(SHORT["conditions"]) and all(len(r) == 2 for r in results.values())
    assert results["fov60"] == results["default"]
    # the seed changes the run (the guards' phase and wheel noise); the car's start changes with k
    assert results["default"][0]["per_lap_error_m"] != results["default"][1]["per_lap_error_m"]
    assert [r["passages"] for r in results["branching"]] == [2, 2]


def test_resume_keeps_every_run_and_runs_nothing(short):
    spec, out, results, _ = short
    runs = out / "runs"
    metas = {p: p.read_bytes() for p in runs.glob("*/*/seed*/meta.json")}
    assert len(metas) == 8
    again, failed = claims.run_all(dict(spec), runs, resume=True, progress=False)
    assert failed == [] and again == results
    assert {p: p.read_bytes() for p in runs.glob("*/*/seed*/meta.json")} == metas     # no run was made again


def test_one_per_lap_error_in_results_figures_and_claims(short):
    """The per-lap error of scout 1, seed 0, computed three ways is one number per lap: from the
    recording's signals (laps.lap_errors), from results.csv (the rows the figures draw) and in
    the claims' measures — and it is not the every-tick mean of the lap."""
    _, out, results, _ = short
    rec = load_recording(out / "runs" / "multi_agent" / "default" / "seed0")
    err, seen = np.asarray(rec["scout1.error.error"]), np.asarray(rec["scout1.visual_filter.certainties"])
    laps = np.asarray(rec["sim.laps"])
    per_guard = [lap_errors(err[:, g], seen[:, g], laps[:, g]) for g in (0, 1)]
    n = min(map(len, per_guard))
    direct = np.mean([p[:n] for p in per_guard], axis=0)
    rows = read_results(out / "runs" / "multi_agent")
    mine = [r for r in rows if r["seed"] == 0 and r["observer"] == "scout1" and r["variant"] == "default"]
    assert [r["mean_error"] for r in mine if r["target"] == 0][:n] == pytest.approx(per_guard[0][:n], abs=1e-12)
    claimed = results["default"][0]["per_lap_error_m"]["scout1"]
    assert claimed == pytest.approx(direct, abs=1e-12)
    assert seed_curves(rows, ["scout1"], variant="default")[0] == pytest.approx(direct, abs=1e-12)
    curve = figs.lap_curve(rows, "default", ["scout1"])                # fig6's line: the mean over seeds
    both = np.mean([r["per_lap_error_m"]["scout1"][:len(curve["mean"])] for r in results["default"]], axis=0)
    assert curve["mean"] == pytest.approx(both, abs=1e-4)
    every_tick = np.mean([lap_means(err[:, g], laps[:, g])[0] for g in (0, 1)])
    assert abs(every_tick - direct[0]) > 0.01                          # the ticks before the first sighting are out


def test_seed_curves_pool_pairs_with_a_value_over_laps_every_pair_completed():
    rows = [{"seed": 0, "observer": "a", "target": 0, "lap": 1, "mean_error": None},
            {"seed": 0, "observer": "a", "target": 0, "lap": 2, "mean_error": 0.2},
            {"seed": 0, "observer": "a", "target": 0, "lap": 3, "mean_error": 0.1},
            {"seed": 0, "observer": "a", "target": 1, "lap": 1, "mean_error": 0.5},
            {"seed": 0, "observer": "a", "target": 1, "lap": 2, "mean_error": 0.4}]
    assert seed_curves(rows) == {0: pytest.approx([0.5, 0.3])}          # lap 3: guard 1 has not completed it
    assert seed_curves(rows, targets=[0]) == {0: [pytest.approx(np.nan, nan_ok=True), 0.2, 0.1]}
    assert lap_errors([1.0, 2.0, 3.0, 4.0, 5.0], [0, 0, 1, 0, 0], [0, 0, 0, 1, 2]) == [3.0, 4.0]


def test_report_has_a_row_per_claim_with_mean_and_sd(short):
    spec, _, results, _ = short
    found = claims.evaluate(results)
    assert {c.figure for c in found} == {"3", "6", "7", "9", "beyond"}
    text = claims.markdown(found, spec, results)
    rows = [line for line in text.splitlines() if line.split(" | ")[0] in ("| 3", "| 6", "| 7", "| 9", "| beyond")]
    assert len(rows) == len(found)
    lap_rows = [row for row in rows if "laps 5-10 ≤ 0.7" in row or "default pooling (reliability)" in row]
    assert len(lap_rows) == 5 and all(row.count(" ± ") >= 2 for row in lap_rows)      # mean ± sd
    assert f"of {sum(c.holds is not None for c in found)} claims hold" in text
    assert "(8 runs, through `ikaros_py.sweep`)" in text and "The per-lap error" in text


def test_main_writes_the_report_and_its_exit_says_whether_every_claim_holds(short, tmp_path, capsys):
    spec, out, results, _ = short
    report = tmp_path / "r.md"
    code = claims.main([str(out / "short.yaml"), "--out", str(out / "runs"), "--resume", "-o", str(report)])
    asserted = [c for c in claims.evaluate(results) if c.holds is not None]
    assert code == (0 if all(c.holds for c in asserted) else 1)
    assert report.read_text() == claims.markdown(claims.evaluate(results), {**spec, "runs": 8}, results)
    assert f"{sum(c.holds for c in asserted)}/{len(asserted)} claims hold" in capsys.readouterr().out


def test_robust_claims_hold_on_short_runs(short):
    """After two laps on two seeds: every scout has learned, pooling beats the best scout
    and the paper's pooling the average scout, and the car's tunnel claims hold."""
    _, _, results, _ = short
    by = {c.statement: c for c in claims.evaluate(results)}
    for s in claims.SCOUTS:
        c = claims._curves(results["default"], s)
        assert c[:, 1].mean() < 0.9 * c[:, 0].mean(), (s, c)
    for key, c in by.items():
        if key.startswith("default pooling") or "beats the average scout" in key or key.startswith("car_color"):
            assert c.holds, (key, c.measured)


def test_fig3_claims_fail_when_the_rule_is_broken():
    """The claim checks see a broken tracker: prediction left at the entry on later passes."""
    ep = {"entry": [0.0, 0.0], "error_mean_px": 40.0, "hidden_path_px": 160.0, "hindsight_error_px": 1.0,
          "certainty_rises": False, "attention_latency_ticks": 9, "certainty_only_falls": True,
          "prediction_travel_px": 0.0}
    got = claims._fig3("car_color", [{"episodes": [ep, dict(ep)]}])
    assert [c.holds for c in got] == [False, False, False, True]


def test_fig6_robustness_claim_uses_the_worst_seed():
    base = [0.5, 0.2, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
    bad = [0.5, 0.4, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
    runs = [{"per_lap_error_m": {s: base for s in claims.SCOUTS}} for _ in range(4)]
    runs.append({"per_lap_error_m": {s: bad for s in claims.SCOUTS}})
    got = [c for c in claims._fig6(runs) if "worst seed" in c.statement]
    assert got and not any(c.holds for c in got)
    assert all("3.00 ×" in c.measured for c in got)
    assert np.isclose(claims._late(claims._curves(runs, "scout1"))[-1], 0.3)


@pytest.mark.parametrize("text, line, words", [
    ("seeds: 10\nticks: many\n", 2, "'ticks' must be a positive integer"),
    ("seeds: 10\nconditions:\n  - default\n  - fig99\n", 4, "unknown condition 'fig99'"),
    ("seeds: 10\nseed: 10\n", 2, "unknown key 'seed'; did you mean 'seeds'?"),
    ("seeds: 1\nvisibility: glass\n", 2, "'visibility' must be one of bodies, points"),
    ("- default\n", 1, "a claims spec is a mapping"),
    ("seeds: [1\n", 2, "invalid YAML"),
])
def test_a_bad_spec_is_exit_2_and_one_located_line(tmp_path, capsys, text, line, words):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(claims.SpecError, match=words):
        claims.load_spec(bad)
    assert claims.main([str(bad), "--out", str(tmp_path / "out"), "-o", str(tmp_path / "r.md")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"{bad}:{line}: ") and "Traceback" not in err
    assert not (tmp_path / "out").exists() and not (tmp_path / "r.md").exists()


def test_visibility_points_is_the_papers_rule_and_bodies_the_graphs_own(tmp_path):
    spec = {**SHORT, "conditions": ["default", "fov30", "car_color"], "description": "v", "path": "v.yaml"}
    bodies = claims.plan({**spec, "visibility": "bodies"}, tmp_path / "b")
    points = claims.plan({**spec, "visibility": "points"}, tmp_path / "p")
    occlude = [f"{s}.visual_filter.robots_occlude" for s in claims.SCOUTS]
    assert not any(k in o for k in occlude for o in bodies.sweeps["multi_agent"][0]["variants"].values())
    for name in ("multi_agent", "fig7"):
        for overrides in points.sweeps[name][0]["variants"].values():
            assert all(overrides[k] is False for k in occlude)
    assert points.sweeps["fig7"][0]["variants"]["fov=30"]["scout1.visual_filter.fov"] == 30
    assert points.sweeps["car_color"][0]["variants"] == bodies.sweeps["car_color"][0]["variants"]  # no robots


def test_shared_path_claims_compare_per_target_and_shared_learning():
    def runs(late):
        return [{"per_lap_error_m": {s: [0.4] + [late] * 9 for s in claims.SCOUTS}} for _ in range(3)]
    got = claims._shared_path({"same_shared_360": runs(0.10), "same_per_target_360": runs(0.105),
                               "default": runs(0.10), "same_per_target": runs(0.12)})
    tie, reported = got
    assert tie.holds is True and "ratio 1.05" in tie.measured
    assert reported.holds is None and "ratio 1.20" in reported.measured and "3/3 seeds" in reported.measured
    got = claims._shared_path({"same_shared_360": runs(0.10), "same_per_target_360": runs(0.13)})
    assert [c.holds for c in got] == [False]


def test_the_car_rows_of_a_recording_without_the_trackers_visible(tmp_path):
    """experiments/uturn.yaml runs car_uturn.yaml with its own record list (no
    attentive_tracker.visible): the car rows are made, without the AttentiveTracker's own columns."""
    from ikaros_py.sweep import load_spec, run_sweep
    spec = load_spec(ROOT / "experiments" / "uturn.yaml")
    index = run_sweep(spec, tmp_path / "ut", workers=1, ticks=400)
    assert index["runs"]["default/seed0"]["status"] == "complete"
    rows = read_results(tmp_path / "ut")
    assert {r["observer"] for r in rows} >= {"attentive_tracker", "kalman_tracker"}
    assert all(r["hidden_path"] > 0 and r.get("certainty_rises") is None for r in rows)


def test_a_figure_variant_with_the_default_graph_runs_as_the_default_condition(tmp_path):
    """fig7's 60° is graphs/multi_agent.yaml unchanged (the same graph digest): run once, in the
    multi_agent sweep, and no default condition is reported unless the spec asks for it."""
    spec = {**SHORT, "conditions": ["fov60", "fov30"], "description": "d", "path": "d.yaml"}
    got = claims.plan(spec, tmp_path)
    assert got.served == {"fov60": ("multi_agent", "default"), "fov30": ("fig7", "fov=30")}
    assert {k: list(v[0]["variants"]) for k, v in got.sweeps.items()} == {"multi_agent": ["default"],
                                                                          "fig7": ["fov=30"]}
    assert (tmp_path / "specs" / "multi_agent.yaml").is_file() and not (tmp_path / "specs" / "fig7.yaml").exists()
