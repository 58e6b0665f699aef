"""The claims report's rules modes and robustness conditions (issue 22, items 3 and 4)."""
import json

import pytest

from ikaros_paper import claims


def _spec(tmp_path, **keys):
    path = tmp_path / "spec.yaml"
    path.write_text(json.dumps({"seeds": 2, "ticks": 500, "car_ticks": 300, **keys}))
    return claims.load_spec(path)


def test_rules_takes_one_mode_or_both_and_refuses_others(tmp_path):
    assert _spec(tmp_path, conditions=["default"])["rules"] == ["project"]
    assert _spec(tmp_path, conditions=["default"], rules=["project", "paper"])["rules"] == ["project", "paper"]
    with pytest.raises(claims.SpecError, match="'rules' must be project or paper"):
        _spec(tmp_path, conditions=["default"], rules="papers")
    assert claims.main([str(tmp_path / "spec.yaml")]) == 2           # the bad spec above: exit 2


def test_the_paper_mode_sets_rules_paper_in_every_sweep(tmp_path):
    spec = _spec(tmp_path, conditions=["default", "fov30", "car_color", "robust_three_guards"])
    for mode, expected in (("paper", "paper"), ("project", None)):
        plan = claims.plan({**spec, "mode": mode}, tmp_path / mode)
        assert set(plan.sweeps) == {"multi_agent", "fig7", "car_color"}
        for sweep, _ in plan.sweeps.values():
            assert all(v.get("rules") == expected for v in sweep["variants"].values()), sweep["variants"]


def _runs(late_by_seed, lap1=0.4, lap3=None):
    """Measures of runs whose every observer has the given late error (laps 5-10) per seed."""
    runs = []
    for k, late in enumerate(late_by_seed):
        curve = [lap1, (lap1 + late) / 2, late if lap3 is None else lap3] + [late] * 7
        runs.append({"seed": k, "per_lap_error_m": {o: list(curve) for o in (*claims.SCOUTS, "fusion")}})
    return runs


def test_robust_claims_judge_the_spread_the_drop_and_the_pooling():
    good = claims._robust("robust_x", _runs([0.1, 0.1, 0.11]))
    by = {c.statement: c.holds for c in good}
    assert by["robust_x: scout1 worst seed ≤ 1.4 × median seed"] is True
    assert by["robust_x: scout1 ≥ 80% of the drop by lap 3"] is True
    assert by["robust_x: pooling ≤ 0.95 × best scout"] is False       # the pooling is no better here
    bad = {c.statement: c.holds for c in claims._robust("robust_x", _runs([0.1, 0.1, 0.2], lap3=0.3))}
    assert bad["robust_x: scout2 worst seed ≤ 1.4 × median seed"] is False
    assert bad["robust_x: scout2 ≥ 80% of the drop by lap 3"] is False
    table = "\n".join(claims.robust_table(claims._robust("robust_x", _runs([0.1, 0.1, 0.2], lap3=0.3))))
    assert "| x | **no**: scout1, scout2, scout3, scout4 | **no**: scout1, scout2, scout3, scout4 | **no**" in table


def test_the_report_puts_the_papers_rules_beside_the_projects(tmp_path):
    spec = {**_spec(tmp_path, conditions=["default"]), "runs": 3}
    runs = _runs([0.1, 0.1, 0.11])
    project = claims.evaluate({"robust_x": runs, "default": runs}) + claims._robust("robust_x", runs)
    paper = [claims.Claim(c.figure, c.statement, "paper " + c.measured, c.holds, c.robust) for c in project]
    text = claims.markdown(project, spec, {"default": runs}, paper)
    assert "measured (project's rules) | holds | measured (paper's rules) | holds" in text
    assert "| paper median" in text and "with the paper's rules" in text
