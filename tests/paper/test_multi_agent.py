"""Paper section 3 reproduced: scouts learn the guards within a few laps (Figs 6-9).

Short runs of graphs/multi_agent.yaml (three laps of the guards = 1400 ticks) and of the
sweep specs in experiments/, with our own tolerances:
- Fig. 6: every scout's error in lap 2 is below 0.8x its lap-1 error; scout 1 (mid-scene,
  nothing in the way) predicts best;
- Fig. 7: a 360-degree field starts better than a 30-degree one (lap 1 error at most 0.6x)
  and in lap 3 the two are within 15% of each other ("after 3 laps ... very close");
- Fig. 8: wide openings give a lower error than narrow ones from lap 2 on;
- Fig. 9: the certainty-weighted combination beats the average scout from lap 2 on.
"""
import json
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import Runtime, load_graph, load_recording
from ikaros_py.cli import main
from ikaros_paper import multi_agent_figures as figs
from ikaros_py.sweep import load_spec, load_sweep, run_sweep

ROOT = Path(__file__).parents[2]
TICKS = 1400
# The paper's one fixed starting condition (guards at lap fractions 0 and 0.5, no wheel
# noise): these tests check single runs against the paper's figures; how the claims hold
# over the seeds' random phases and noise is a question for sweeps over seeds.
FIXED = {"sim.start_shift": 0.0, "sim.start_jitter": 0.0, "sim.wheel_noise": 0.0}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("multi") / "run"
    rt = Runtime(load_graph(ROOT / "graphs" / "multi_agent.yaml", overrides=FIXED))
    rt.run(TICKS, record=out)
    return out


def test_fig6_every_scout_learns_and_scout1_predicts_best(run_dir, tmp_path):
    rec = load_recording(run_dir)
    errors = figs.fig6_numbers(rec)
    assert list(errors) == ["scout1", "scout2", "scout3", "scout4"]
    for name, per_lap in errors.items():
        assert len(per_lap) == 3, name
        assert per_lap[1] < 0.8 * per_lap[0], (name, per_lap)
    assert min(errors, key=lambda s: errors[s][1]) == "scout1"
    assert main(["plot", "fig6", str(run_dir), "-o", str(tmp_path / "fig6.png")]) == 0
    assert json.loads((tmp_path / "fig6.json").read_text())["per_lap_error_m"] == errors


def test_fig9_combined_prediction_beats_the_average_scout(run_dir, tmp_path):
    assert main(["plot", "fig9", str(run_dir), "-o", str(tmp_path / "fig9.png")]) == 0
    numbers = json.loads((tmp_path / "fig9.json").read_text())["mean_error_from_lap_2_m"]
    scouts = [v for k, v in numbers.items() if k != "fusion"]
    assert np.isfinite(numbers["fusion"]) and numbers["fusion"] < np.mean(scouts)


def test_the_scouts_heads_move_and_every_mode_is_used(run_dir):
    rec = load_recording(run_dir)
    for k in range(1, 5):
        heads = np.asarray(rec[f"scout{k}.head.direction"])[:, 0]
        assert np.ptp(heads) > 0.5                      # the head turns to follow and to look ahead
    modes = np.concatenate([np.asarray(rec[f"scout{k}.epistemic_action.mode"])[:, 0] for k in range(1, 5)])
    assert set(np.unique(modes)) >= {0, 1}              # tracking and anticipating


def sweep(tmp_path, spec_name, variants=None, extra=None):
    spec = load_spec(ROOT / "experiments" / spec_name)
    if variants:
        spec["variants"] = {k: v for k, v in spec["variants"].items() if k in variants}
    spec["variants"] = {k: {**FIXED, **(extra or {}), **v} for k, v in spec["variants"].items()}
    spec["seeds"] = [0]          # the paper's fixed condition: one seed is the whole distribution
    run_sweep(spec, tmp_path / spec_name, workers=2, ticks=TICKS)
    return load_sweep(tmp_path / spec_name)


# The paper's visibility rule for Fig. 7: only the obstacles block sight.  With the other
# robots' bodies blocking too (VisualFilter.robots_occlude, the default since the simulator
# gave robots bodies), the fixed condition's 30-degree scout 1 has a lap-1 error of 0.26 m
# instead of 0.45 m (360 degrees: 0.17 m either way; measured with 1400 ticks, seed 0), so the
# wide field's head start shrinks from 0.38x to 0.66x.  How the claim holds with bodies and
# over seeds is checked by the claims report, not by this single-condition test.
PAPER_VISIBILITY = {f"scout{k}.visual_filter.robots_occlude": False for k in range(1, 5)}


def test_fig7_wider_field_learns_faster_then_they_meet(tmp_path):
    s = sweep(tmp_path, "fig7.yaml", {"fov=30", "fov=360"}, extra=PAPER_VISIBILITY)
    curves = {v: c["mean"] for v, c in figs.variant_curves(s, ["scout1"]).items()}
    narrow, wide = curves["fov=30"], curves["fov=360"]
    assert wide[0] < 0.6 * narrow[0]
    assert abs(wide[2] - narrow[2]) < 0.15 * narrow[2]
    assert main(["plot", "fig7", str(tmp_path / "fig7.yaml"), "-o", str(tmp_path / "fig7.png")]) == 0


def test_fig8_wider_openings_predict_better(tmp_path):
    s = sweep(tmp_path, "fig8.yaml", {"narrow_0.10m", "wide_0.35m"})
    curves = {v: c["mean"] for v, c in figs.variant_curves(s, None).items()}
    assert curves["wide_0.35m"][1] < curves["narrow_0.10m"][1]


def test_sweep_figures_refuse_a_single_recording(run_dir, capsys):
    assert main(["plot", "fig7", str(run_dir), "-o", "/dev/null"]) == 2
    assert "sweep directory" in capsys.readouterr().err


def test_fig5_draws_the_arena_from_the_recording(run_dir, tmp_path):
    assert main(["plot", "fig5", str(run_dir), "-o", str(tmp_path / "fig5.png")]) == 0
    numbers = json.loads((tmp_path / "fig5.json").read_text())
    assert numbers["guards"] == [0, 1] and numbers["scouts"] == [2, 3, 4, 5]
    assert len(numbers["obstacles"]) == 6


def test_fig5_tick_picks_the_moment_and_other_figures_refuse_it(run_dir, tmp_path, capsys):
    assert main(["plot", "fig5", str(run_dir), "--tick", "100", "-o", str(tmp_path / "fig5.png")]) == 0
    assert json.loads((tmp_path / "fig5.json").read_text())["tick"] == 100
    assert main(["plot", "fig5", str(run_dir), "--tick", str(TICKS), "-o", str(tmp_path / "x.png")]) == 2
    assert f"outside the recording (ticks 0..{TICKS - 1})" in capsys.readouterr().err
    assert main(["plot", "fig6", str(run_dir), "--tick", "100", "-o", str(tmp_path / "x.png")]) == 2
    assert "draws no single moment" in capsys.readouterr().err


def test_same_seed_same_recording_other_seed_other_run(tmp_path):
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        Runtime(load_graph(ROOT / "graphs" / "multi_agent.yaml"), seed=seed).run(300, record=tmp_path / name)
    a, b, c = (load_recording(tmp_path / k) for k in "abc")
    assert set(a) == set(b) and all(a[k].tobytes() == b[k].tobytes() for k in a)
    # the seed moves the guards (start phases, wheel noise), and so what the scouts see and predict
    for k in ("sim.positions", "scout1.visual_filter.certainties", "scout1.attentive_tracker.prediction"):
        assert not np.array_equal(a[k], c[k]), k


def test_fig9_pooling_by_the_most_certain_scout_beats_every_scout(tmp_path):
    s = sweep(tmp_path, "fig9.yaml")
    assert list(s) == ["reliability", "weighted", "most_certain"]
    assert main(["plot", "fig9", str(tmp_path / "fig9.yaml"), "-o", str(tmp_path / "fig9.png")]) == 0
    numbers = json.loads((tmp_path / "fig9.json").read_text())["mean_error_from_lap_2_m"]
    scouts = [v for k, v in numbers.items() if k.startswith("scout")]
    assert numbers["fusion most_certain"] < min(scouts)
    assert numbers["fusion reliability"] < min(scouts)      # the default rule (measured: 0.055 against 0.094 m)
    assert numbers["fusion weighted"] < np.mean(scouts)


def _scout1_late_error(tmp_path, seed, ticks, **overrides):
    from ikaros_paper.laps import seed_curves
    from ikaros_paper.results import multi_agent
    rt = Runtime(load_graph(ROOT / "graphs" / "multi_agent.yaml", overrides=overrides), seed=seed)
    out = tmp_path / f"run{len(list(tmp_path.iterdir()))}"
    try:
        rt.run(ticks, record=out, signals=["sim.laps", "scout1.error.error", "scout1.visual_filter.certainties",
                                           "scout1.attentive_tracker.certainty"])
    finally:
        rt.close()
    laps = seed_curves(multi_agent(load_recording(out)), ["scout1"])[0]       # the per-lap error (laps.py)
    return float(np.mean(laps[3:5]))


def test_glancing_at_a_due_reappearance_frees_scout1_from_the_phase_trap(tmp_path):
    """Seed 1: scout 1 follows guard 1 along the bottom when guard 0 comes out of the left opening
    55-65 degrees away.  Without `leave` it never sees that reappearance and learns a straight
    line through the wall (laps 4-5: 0.147 m when measured); glancing at it and returning to
    guard 1 takes it to 0.115 m, near the other seeds' 0.086 m.  Measured with every unmatched
    trial counted as failed (count_unobserved), as when `leave` was made: censored trials (the
    default) free part of this trap on their own (without `leave`: 0.127 m, with it 0.114 m)."""
    counted = {"count_unobserved": True}
    off = _scout1_late_error(tmp_path, 1, 2400, **counted,
                             **{f"scout{k}.epistemic_action.leave": False for k in range(1, 5)})
    on = _scout1_late_error(tmp_path, 1, 2400, **counted)
    assert on < 0.85 * off, (on, off)
