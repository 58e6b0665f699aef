"""`rules: paper` (issue 22, item 3): every rule parameter of the shipped graphs takes its paper setting."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import Runtime, load_graph
from ikaros_py.modules.rules import rule_rows

ROOT = Path(__file__).parents[2]


def _rules_of(graph):
    """{(instance, parameter): (value, paper setting)} for every rule parameter in the graph."""
    out = {}
    for name, spec in graph.instances.items():
        for r in rule_rows([spec.cls]):
            out[(name, r["parameter"])] = (spec.params[r["parameter"]], r["paper"])
    return out


@pytest.mark.parametrize("graph", ["multi_agent.yaml", "car_color.yaml"])
def test_rules_paper_sets_every_rule_to_the_papers_setting(graph):
    paper = _rules_of(load_graph(ROOT / "graphs" / graph, overrides={"rules": "paper"}))
    assert paper and all(v == p for v, p in paper.values())
    project = _rules_of(load_graph(ROOT / "graphs" / graph))
    assert all(v != p for v, p in project.values())          # every rule differs from the paper by default


def test_a_rule_set_on_top_of_the_paper_wins():
    g = load_graph(ROOT / "graphs" / "multi_agent.yaml", overrides={"rules": "paper", "lean": "true"})
    assert g.instances["scout1.epistemic_action"].params["lean"] is True
    assert g.instances["scout1.epistemic_action"].params["search"] is False


def test_the_paper_mode_runs_and_differs_from_the_project_mode():
    def errors(over):
        rt = Runtime(load_graph(ROOT / "graphs" / "multi_agent.yaml", overrides=over), seed=1)
        try:
            out = []
            for _ in range(700):
                rt.step()
                out.append(np.array(rt["scout1.attentive_tracker.certainty"]))
            return np.array(out)
        finally:
            rt.close()
    paper, project = errors({"rules": "paper"}), errors({})
    assert np.all(np.isfinite(paper)) and paper.max() <= 1.0
    assert not np.array_equal(paper, project)


def test_the_readme_rules_table_is_what_the_modules_declare():
    r = subprocess.run([sys.executable, str(ROOT / "docs" / "rules.py"), "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
