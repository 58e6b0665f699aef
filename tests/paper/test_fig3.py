"""Paper Fig. 3 reproduced: the observations of section 2.3, asserted on real runs of the car graphs.

Tolerances (ours, not the paper's):
- "falls to ~0": minimum tracker certainty in the lap-1 tunnel below 0.05;
- "stays where the car disappeared": the lap-1 prediction moves less than 5 px while hidden;
- "stays above zero": minimum certainty from lap 2 on above 0.05, and it ends the tunnel at
  least 0.4 above its minimum ("rises before the reappearance");
- "moves smoothly": from lap 2 the prediction travels at least 90% of the tunnel, mean error
  below 10% of the tunnel length and no jump larger than 3x the car's speed;
- "attention jumps to the tunnel exit within a tick or two": within 2 ticks of the tracker's
  disappearance event (which comes a few ticks after the ground-truth one: the localiser
  still sees part of the car);
- U-turn: AttentiveTracker's mean hidden error below 0.65x the better baseline.
"""
import json
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import Runtime, load_graph, load_recording
from ikaros_py.cli import main
from ikaros_paper import fig3, tracker_comparison

GRAPHS = Path(__file__).parents[2] / "graphs"


def record(graph, tmp_path_factory, ticks, **overrides):
    out = tmp_path_factory.mktemp(Path(graph).stem) / "run"
    rt = Runtime(load_graph(GRAPHS / graph, overrides=overrides))
    rt.run(ticks, record=out)
    rt.close()
    return load_recording(out), out


@pytest.fixture(scope="module")
def color_run(tmp_path_factory):
    return record("car_color.yaml", tmp_path_factory, 1040)       # three laps of 342 ticks


@pytest.fixture(scope="module")
def motion_run(tmp_path_factory):
    return record("car_motion.yaml", tmp_path_factory, 1040)


def check_paper_observations(rec):
    result = fig3.numbers(rec)
    eps = result["episodes"]
    assert [e["lap"] for e in eps][:3] == [1, 2, 3]                 # laps are 1-based in the numbers
    first, later = eps[0], eps[1:]
    assert first["certainty_min"] < 0.05
    assert first["prediction_travel_px"] < 5
    assert first["attention_latency_ticks"] is None       # lap 1: no idea where it comes back
    for e in later:
        tunnel = e["tunnel_length_px"]
        assert e["certainty_min"] > 0.05
        assert e["certainty_end"] > e["certainty_min"] + 0.4
        assert e["prediction_travel_px"] > 0.9 * tunnel
        assert e["error_mean_px"] < 0.1 * tunnel
        assert e["attention_latency_ticks"] is not None and e["attention_latency_ticks"] <= 2
        assert 0 <= e["detection_delay_ticks"] <= 6
    return result


def test_color_graph_learns_the_tunnel_as_in_fig3(color_run):
    rec, _ = color_run
    check_paper_observations(rec)
    # the prediction moves smoothly through the tunnel from lap 2: no jumps
    eps = [e for e in fig3.occlusion.episodes(rec["scene.occluded"], rec["scene.true_position"], rec["scene.lap"])]
    pred = np.asarray(rec["attentive_tracker.prediction"])[:, 0, :]
    steps = np.linalg.norm(np.diff(pred[eps[1].ticks], axis=0), axis=1)
    assert steps.max() < 3 * 4.0
    # lap 1, the fallback: attention goes to the image centre while the car is hidden
    att = np.asarray(rec["attentive_tracker.attention"])[eps[0].ticks]
    assert np.mean(np.all(np.isclose(att, [320, 240]), axis=1)) > 0.9


def test_motion_graph_shows_the_same_learning(motion_run):
    rec, _ = motion_run
    check_paper_observations(rec)


def test_fig3_command_draws_the_four_panels_and_writes_the_numbers(color_run, tmp_path, capsys):
    _, run_dir = color_run
    out = tmp_path / "fig3.png"
    assert main(["plot", "fig3", str(run_dir), "-o", str(out)]) == 0
    assert out.stat().st_size > 20000
    numbers = json.loads((tmp_path / "fig3.json").read_text())
    assert numbers["localiser"] == "color_tracker" and len(numbers["episodes"]) >= 3
    # the command prints a short table, one row per passage; the full numbers are in the JSON
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].split()[:2] == ["passage", "lap"] and len(printed) == 2 + len(numbers["episodes"])
    assert printed[2].split()[:2] == ["1", str(numbers["episodes"][0]["lap"])]


def test_plot_errors_are_clear(tmp_path, capsys, color_run):
    assert main(["plot", "fig33", str(color_run[1])]) == 2
    assert "did you mean 'fig3'" in capsys.readouterr().err
    assert main(["plot", "fig3", str(tmp_path)]) == 2
    assert "not a recording" in capsys.readouterr().err


def test_uturn_attentive_tracker_beats_the_baselines(tmp_path_factory):
    rec, run_dir = record("car_uturn.yaml", tmp_path_factory, 800)   # three laps of 259 ticks
    result = tracker_comparison.numbers(rec, from_lap=1)
    err = result["mean_hidden_error_px"]
    print("U-turn mean hidden error (px):", {k: round(v, 1) for k, v in err.items()})
    assert result["episodes"] >= 2
    assert err["attentive_tracker"] < 0.65 * min(err["kalman_tracker"], err["last_seen_tracker"])
    assert err["hindsight_interpolation"] <= err["attentive_tracker"] + 1e-9
    assert err["attentive_tracker"] < 1.5 * err["hindsight_interpolation"]


def test_writer_writes_the_fig2_video_when_asked(tmp_path):
    import cv2
    out = tmp_path / "car.mp4"
    assert main(["run", str(GRAPHS / "car_color.yaml"), "--ticks", "60", "-q", "--set", f"writer.path={out}"]) == 0
    cap = cv2.VideoCapture(str(out))
    n = 0
    while cap.read()[0]:
        n += 1
    assert n == 60


def test_same_seed_same_recording_with_noise_and_distractors(tmp_path):
    overrides = {"scene.noise": 6, "scene.distractors": 2, "scene.lighting": 0.2}
    recs = []
    for name, seed in (("a", 5), ("b", 5), ("c", 6)):
        rt = Runtime(load_graph(GRAPHS / "car_color.yaml", overrides=overrides), seed=seed)
        rt.run(50, record=tmp_path / name, signals=["*"])
        recs.append(load_recording(tmp_path / name))
    a, b, c = recs
    assert "scene.image" in a and set(a) == set(b)
    assert all(a[k].tobytes() == b[k].tobytes() for k in a)
    assert a["scene.image"].tobytes() != c["scene.image"].tobytes()


def test_fig2_renders_the_annotated_frame_while_the_car_is_in_the_tunnel(color_run, tmp_path):
    import cv2
    _, run_dir = color_run
    out = tmp_path / "fig2.png"
    assert main(["plot", "fig2", str(run_dir), "-o", str(out)]) == 0
    numbers = json.loads((tmp_path / "fig2.json").read_text())
    assert numbers["lap"] == 2
    assert cv2.imread(str(out)).shape[0] > 480                       # the frame with axes and a legend
    img = cv2.imread(numbers["frame"])                                # the bare annotated frame
    assert img.shape == (480, 640, 3)
    # the prediction (white cross) is near the hidden car, attention (white circle) at the exit
    x, y = map(int, numbers["prediction_px"])
    assert img[y - 3:y + 4, x - 3:x + 4].min(axis=2).max() > 200
    assert np.hypot(*np.subtract(numbers["prediction_px"], numbers["true_position_px"])) < 10
    assert np.hypot(*np.subtract(numbers["attention_px"], numbers["tunnel_exit_px"])) < 15
    # the car itself is not visible: no car-red pixel anywhere
    b, g, r = (img[..., i].astype(int) for i in range(3))
    assert not ((r > 150) & (g < 80) & (b < 80)).any()
