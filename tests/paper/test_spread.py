"""The figures of sweeps over seeds: mean over seeds with a ± 1 sd band, from results.csv.

The sweep directories here are written by hand (an index and a results table, no
recordings), so the numbers each figure must show are known exactly.
"""
import csv
import json

import numpy as np
import pytest

from ikaros_py.cli import main
from ikaros_paper import multi_agent_figures as figs


def fake_sweep(path, variants: dict, errors):
    """errors(variant, seed, observer, target, lap) -> metres; seeds 0, 1, 2; laps 1..3."""
    path.mkdir()
    seeds = [0, 1, 2]
    (path / "sweep.json").write_text(json.dumps({"variants": variants, "seeds": seeds, "runs": {
        f"{v}/seed{s}": {"status": "complete"} for v in variants for s in seeds}}))
    with open(path / "results.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "variant", "seed", "observer", "target", "lap", "mean_error", "mean_certainty",
                    "seen_fraction"])
        for v in variants:
            for s in seeds:
                for obs in ("scout1", "scout2", "scout3", "scout4", "fusion"):
                    for target in (0, 1):
                        for lap in (1, 2, 3):
                            w.writerow([f"{v}/seed{s}", v, s, obs, target, lap, errors(v, s, obs, target, lap),
                                        0.5, 0.2])
    return path


def test_fig6_draws_the_mean_over_seeds_and_its_spread(tmp_path, capsys):
    def err(v, s, obs, target, lap):
        return round(0.1 * int(obs[-1]) / lap + 0.01 * s + 0.001 * target, 6) if obs != "fusion" else 0.05
    sweep = fake_sweep(tmp_path / "fig6", {"default": {}}, err)
    assert main(["plot", "fig6", str(sweep), "-o", str(tmp_path / "fig6.png")]) == 0
    numbers = json.loads((tmp_path / "fig6.json").read_text())
    expected = [np.mean([0.1 / lap + 0.01 * s + 0.0005 for s in (0, 1, 2)]) for lap in (1, 2, 3)]
    assert numbers["per_lap_error_m"]["scout1"] == pytest.approx(expected, abs=1e-4)
    assert numbers["per_lap_error_sd_m"]["scout1"] == pytest.approx([0.01] * 3, abs=1e-4)   # sd over seeds
    assert numbers["seeds"] == 3 and numbers["band"] == "mean over 3 seeds, band ± 1 sd"
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].split()[:3] == ["scout", "lap", "1"] and "±" in printed[2]
    assert not printed[0].startswith("{")                               # a table, not JSON


def test_an_observer_that_never_saw_the_target_is_left_out_of_the_mean(tmp_path):
    def err(v, s, obs, target, lap):
        return "" if (obs == "scout2" and lap == 1) else 0.2
    sweep = fake_sweep(tmp_path / "fig6", {"default": {}}, err)
    from ikaros_py.sweep import load_sweep
    assert figs.fig6_numbers(load_sweep(sweep))["scout2"] == [None, 0.2, 0.2]     # a gap in the curve


def test_fig7_labels_the_field_widths_in_degrees_and_fig8_the_openings_in_metres(tmp_path):
    fovs = {f"fov={f}": {"scout1.visual_filter.fov": f} for f in (360, 30, 120)}
    sweep = fake_sweep(tmp_path / "fig7", fovs, lambda v, s, o, t, lap: 1.0 / int(v[4:]) + 0.001 * s)
    assert main(["plot", "fig7", str(sweep), "-o", str(tmp_path / "fig7.png")]) == 0
    numbers = json.loads((tmp_path / "fig7.json").read_text())
    assert list(numbers["per_lap_error_m"]) == ["30°", "120°", "360°"]       # by width, not spec order
    assert numbers["per_lap_error_m"]["30°"][0] == pytest.approx(1 / 30 + 0.001, abs=1e-4)
    wall = [[-1.0, 0.40, -0.6, 0.50], [-0.4, 0.40, -0.1, 0.50], [0.1, 0.40, 0.4, 0.50], [0.6, 0.40, 1.0, 0.50],
            [-0.45, -0.12, -0.30, 0.0]]
    sweep = fake_sweep(tmp_path / "fig8", {"medium": {"obstacles": wall}}, lambda *a: 0.3)
    assert main(["plot", "fig8", str(sweep), "-o", str(tmp_path / "fig8.png")]) == 0
    assert list(json.loads((tmp_path / "fig8.json").read_text())["per_lap_error_m"]) == \
        ["openings 0.20 m wide"]


def test_fig9_compares_the_pooled_predictions_with_every_scout_per_lap(tmp_path):
    def err(v, s, obs, target, lap):
        if obs == "fusion":
            return 0.05 if v == "most_certain" else 0.1
        return 0.1 * int(obs[-1]) + 0.01 * s
    sweep = fake_sweep(tmp_path / "fig9", {"weighted": {"fusion.method": "certainty"},
                                           "most_certain": {"fusion.method": "best"}}, err)
    assert main(["plot", "fig9", str(sweep), "-o", str(tmp_path / "fig9.png")]) == 0   # no recordings: lap panel
    numbers = json.loads((tmp_path / "fig9.json").read_text())
    assert set(numbers["per_lap_error_m"]) == {"scout1", "scout2", "scout3", "scout4", "fusion weighted",
                                               "fusion most_certain"}
    assert numbers["mean_error_from_lap_2_m"]["fusion most_certain"] == 0.05
    assert numbers["mean_error_from_lap_2_m"]["scout2"] == pytest.approx(0.21)


def test_plot_help_lists_the_figures(capsys):
    with pytest.raises(SystemExit):
        main(["plot", "--help"])
    out = capsys.readouterr().out
    for name in ("fig2", "fig3", "fig5", "fig6", "fig7", "fig8", "fig9", "trackers"):
        assert f"\n  {name} " in out
    assert "Per-lap prediction error of each scout" in out
