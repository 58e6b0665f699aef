"""Tracking capacity (issue 22, 5a): the spec's variants load, the table reads results rows."""
from pathlib import Path

import pytest

from ikaros_paper import capacity
from ikaros_py import load_graph
from ikaros_py.sweep import load_spec

ROOT = Path(__file__).parents[2]


def test_every_variant_of_the_capacity_spec_is_a_graph_with_that_many_guards():
    spec = load_spec(ROOT / "experiments" / "capacity.yaml")
    assert list(spec["variants"]) == ["guards_2", "guards_3", "guards_4", "guards_6", "guards_8"]
    for name, overrides in spec["variants"].items():
        n = int(name.rsplit("_", 1)[1])
        g = load_graph(spec["graph"], overrides=overrides)
        assert g.instances["scout1.error"].params["targets"] == list(range(n))
        assert g.instances["scout4.visual_filter"].params["self_index"] == n + 3


def _rows(n, seed, scout_error, fusion_error):
    rows = []
    for lap in range(1, 11):
        for obs, e in [(f"scout{k}", scout_error * k) for k in range(1, 5)] + [("fusion", fusion_error)]:
            for t in range(n):
                rows.append({"variant": f"guards_{n}", "seed": seed, "observer": obs, "target": t, "lap": lap,
                             "mean_error": 1.0 if lap == 1 else e, "seen_fraction": 0.25})
    return rows


def test_the_table_gives_late_error_per_number_of_guards():
    rows = _rows(2, 0, 0.1, 0.05) + _rows(2, 1, 0.1, 0.05) + _rows(4, 0, 0.2, 0.05) + _rows(4, 1, 0.3, 0.05)
    t = {m["guards"]: m for m in capacity.table(rows)}
    assert t[2]["late"] == pytest.approx(0.25) and t[2]["late_sd"] == pytest.approx(0.0)
    assert t[4]["late"] == pytest.approx(0.625) and t[4]["best"] == pytest.approx(0.25)
    assert t[4]["worst"] == pytest.approx(1.0) and t[2]["fusion"] == pytest.approx(0.05)
    assert t[2]["lap1"] == 1.0 and t[2]["seen"] == pytest.approx(0.25)
    assert "| 4 | 0.625 ± 0.177 |" in capacity.markdown(capacity.table(rows))
