"""The claims report (ikaros_paper.claims) on short runs: its machinery, and the claims that
already hold after three laps on two seeds.  The full report (experiments/claims.yaml, ten
seeds of ten laps) is made by `python -m ikaros_paper.claims experiments/claims.yaml`."""
import json

import numpy as np
import pytest

from ikaros_paper import claims

SHORT = {"seeds": 2, "ticks": 1400, "car_ticks": 700, "workers": 2, "conditions": ["default", "car_color"]}


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    out = tmp_path_factory.mktemp("claims")
    spec_path = out / "short.yaml"
    spec_path.write_text(json.dumps(SHORT))                  # JSON is YAML
    spec = claims.load_spec(spec_path)
    results, failed = claims.run_all(spec, out / "runs", progress=None)
    return spec, out, results, failed


def test_every_run_is_measured_and_kept_as_json(short):
    spec, out, results, failed = short
    assert failed == []
    assert set(results) == {"default", "car_color"} and all(len(r) == 2 for r in results.values())
    for cond in results:
        for seed in (0, 1):
            kept = json.loads((out / "runs" / cond / f"seed{seed}.json").read_text())
            assert kept["seed"] == seed and kept["ticks"] == (700 if cond == "car_color" else 1400)
    lap_errors = results["default"][0]["per_lap_error_m"]
    assert set(lap_errors) == {*claims.SCOUTS, "fusion", "fusion_certainty", "fusion_best"}
    assert all(len(v) >= 2 for v in lap_errors.values())   # 1400 ticks: at least two complete laps
    # the seed changes the run (the guards' phase and wheel noise)
    assert results["default"][0]["per_lap_error_m"] != results["default"][1]["per_lap_error_m"]


def test_resume_reuses_the_measures_and_runs_nothing(short, monkeypatch):
    spec, out, results, _ = short
    monkeypatch.setattr(claims, "run_job", lambda job: pytest.fail(f"ran {job}"))
    again, failed = claims.run_all(spec, out / "runs", resume=True, progress=None)
    assert failed == [] and again == results


def test_report_has_a_row_per_claim_with_mean_and_sd(short, tmp_path):
    spec, _, results, _ = short
    found = claims.evaluate(results)
    figures = {c.figure for c in found}
    assert figures == {"3", "6", "9"}                         # the conditions run: no 7, 8
    text = claims.markdown(found, spec, results)
    rows = [line for line in text.splitlines() if line.startswith("| 3 ") or line.startswith("| 6 ")
            or line.startswith("| 9 ")]
    assert len(rows) == len(found)
    lap_rows = [row for row in rows if "laps 5-10 ≤ 0.7" in row or "default pooling (reliability)" in row]
    assert len(lap_rows) == 5 and all(row.count(" ± ") >= 2 for row in lap_rows)      # mean ± sd
    assert f"of {sum(c.holds is not None for c in found)} claims hold" in text


def test_robust_claims_hold_on_short_runs(short):
    """After two laps on two seeds: every scout has learned, pooling beats the best scout
    and the paper's pooling the average scout, and the car's tunnel claims hold."""
    _, _, results, _ = short
    by = {c.statement: c for c in claims.evaluate(results)}
    for s in claims.SCOUTS:
        c = claims._curves(results["default"], s)
        assert c[:, 1].mean() < 0.8 * c[:, 0].mean(), (s, c)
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


def test_bad_specs_are_refused(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("seeds: 10\nticks: many\n")
    with pytest.raises(claims.SpecError, match="'ticks' must be a positive integer"):
        claims.load_spec(bad)
    bad.write_text("seeds: 10\nconditions: [default, fig99]\n")
    with pytest.raises(claims.SpecError, match="conditions"):
        claims.load_spec(bad)
    bad.write_text("seed: 10\n")
    assert claims.main([str(bad)]) == 2
    assert "unknown key(s) seed" in capsys.readouterr().err


def test_visibility_points_is_the_papers_rule_and_bodies_the_graphs_own(tmp_path):
    bodies, points = claims.conditions(), claims.conditions("points")
    assert not any("robots_occlude" in k for k in bodies["default"][1])
    assert all(points["default"][1][f"{s}.visual_filter.robots_occlude"] is False for s in claims.SCOUTS)
    assert points["fov30"][1]["scout1.visual_filter.fov"] == 30
    assert points["car_color"] == bodies["car_color"]              # the car graphs have no robots
    spec = tmp_path / "s.yaml"
    spec.write_text("seeds: 1\nvisibility: glass\n")
    with pytest.raises(claims.SpecError, match="'visibility' must be one of bodies, points"):
        claims.load_spec(spec)


def test_resume_does_not_reuse_measures_made_with_the_other_visibility(short):
    spec, out, _, _ = short
    _, kept, todo = claims.plan(spec, out / "runs", resume=True)
    assert todo == [] and all(len(r) == 2 for r in kept.values())
    _, kept, todo = claims.plan({**spec, "visibility": "points"}, out / "runs", resume=True)
    assert all(r == {} for r in kept.values())
    assert {(j.condition, j.seed, j.visibility) for j in todo} == {
        (c, s, "points") for c in ("default", "car_color") for s in (0, 1)}


def test_per_lap_table_has_a_column_per_complete_lap(short):
    spec, _, results, _ = short
    text = claims.markdown(claims.evaluate(results), spec, results)
    header = next(line for line in text.splitlines() if line.startswith("| | lap 1"))
    n = header.count("lap ")
    rows = [line for line in text.splitlines() if line.startswith("| scout1 |")]
    assert n == min(len(r["per_lap_error_m"]["scout1"]) for r in results["default"])
    assert rows and all(row.count("|") == n + 2 for row in rows)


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
