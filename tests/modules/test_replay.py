"""Replay: a recorded instance played back into a graph (--replay, RecordingSource)."""
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import load_graph, load_recording, Runtime
from ikaros_py.cli import main
from ikaros_py.recording import RecordingWriter

ROOT = Path(__file__).parents[2]
CAR = ROOT / "graphs" / "car_color.yaml"
TICKS = 40


@pytest.fixture(scope="module")
def car_run(tmp_path_factory):
    """car_color.yaml for a few dozen ticks, the trackers' outputs recorded."""
    out = tmp_path_factory.mktemp("car") / "car"
    assert main(["run", str(CAR), "--ticks", str(TICKS), "--seed", "3", "-q", "--record", str(out),
                 "--signals", "attentive_tracker.*,color_tracker.*"]) == 0
    return out


def same_bits(a, b):
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def test_replayed_detections_give_bit_identical_tracker_outputs(car_run, tmp_path, capsys):
    out = tmp_path / "replayed"
    # no --ticks: the graph asks for 1500, the recording holds 40; said at load, the run ends with it
    assert main(["run", str(CAR), "--replay", f"color_tracker={car_run}", "--seed", "3",
                 "--record", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"module 'color_tracker' (RecordingSource) has data for {TICKS} ticks, fewer than the 1500" in err
    assert f"ran {TICKS} ticks (end of recording {car_run})" in err
    original, replayed = load_recording(car_run), load_recording(out)
    assert replayed.ticks == TICKS
    assert replayed.meta["params"]["color_tracker"]["path"] == str(car_run)      # it did replay
    tracker = [n for n in original if n.startswith("attentive_tracker.")]
    assert len(tracker) >= 5
    for name in tracker + ["color_tracker.position", "color_tracker.certainty"]:
        assert same_bits(original[name], replayed[name]), name
    # the tracker's prediction moves with the car: equality of constant signals would prove little
    assert np.ptp(replayed["attentive_tracker.prediction"][:, 0, 0]) > 10


def test_replay_with_fewer_ticks_ends_early_without_a_warning(car_run, tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", str(CAR), "--replay", f"color_tracker={car_run}", "--ticks", "10", "--seed", "3",
                 "--record", str(out)]) == 0
    err = capsys.readouterr().err
    assert "has data for" not in err and "ran 10 ticks" in err
    assert same_bits(load_recording(out)["attentive_tracker.prediction"],
                     load_recording(car_run)["attentive_tracker.prediction"][:10])


def test_replay_of_a_different_seed_still_plays_the_recording(car_run, tmp_path):
    # the replayed source is data, not a module that draws numbers: the seed does not change it
    out = tmp_path / "r"
    assert main(["run", str(CAR), "--replay", f"color_tracker={car_run}", "--ticks", "5", "--seed", "9",
                 "-q", "--record", str(out)]) == 0
    assert same_bits(load_recording(out)["color_tracker.position"], load_recording(car_run)["color_tracker.position"][:5])


def write_recording(path, signals, ticks=5):
    writer = RecordingWriter(path, signals, {})
    for _ in range(ticks):
        writer.capture()
    writer.close()
    return path


@pytest.mark.parametrize("replay,message", [
    ("color_trackr={run}", "--replay color_trackr={run}: 'color_trackr' names no module of the graph; "
                           "did you mean 'color_tracker'?"),
    ("color_tracker", "--replay color_tracker: expected INSTANCE=RUN_DIR"),
    ("writer={run}", "--replay writer={run}: nothing in the graph reads an output of 'writer'"),
    ("scene={run}", "--replay scene={run}: the recording lacks 'scene.image' (read by color_tracker.image, "
                    "writer.image); record the run with --signals 'scene.*'"),
])
def test_bad_replays_are_one_line_exit_2(car_run, capsys, replay, message):
    assert main(["run", str(CAR), "--ticks", "3", "-q", "--replay", replay.format(run=car_run)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message.format(run=car_run)) and err.count("\n") == 1, err


def test_validate_checks_a_replay_and_shows_the_source(car_run, capsys):
    assert main(["validate", str(CAR), "--replay", f"color_tracker={car_run}"]) == 0
    out = capsys.readouterr().out
    assert "color_tracker (RecordingSource) -> position(2,), certainty(1,)" in out


def test_a_recording_lacking_a_connected_output_says_what_to_record(tmp_path, capsys):
    run = write_recording(tmp_path / "partial", {"color_tracker.position": np.zeros(2)})
    assert main(["run", str(CAR), "--ticks", "3", "-q", "--replay", f"color_tracker={run}"]) == 2
    err = capsys.readouterr().err
    assert "lacks 'color_tracker.certainty' (read by attentive_tracker.certainty)" in err
    assert "--signals 'color_tracker.*'" in err and "position" not in err.split("lacks")[1]


@pytest.mark.parametrize("position,what", [
    (np.zeros(3), "recorded 'color_tracker.position' is (3,) float64 but output 'position' of ColorTracker "
                  "is (2,) float64"),
    (np.zeros(2, np.float32), "recorded 'color_tracker.position' is (2,) float32 but output 'position' of "
                              "ColorTracker is (2,) float64"),
])
def test_a_recording_of_another_shape_or_dtype_is_refused(tmp_path, capsys, position, what):
    run = write_recording(tmp_path / "odd", {"color_tracker.position": position,
                                             "color_tracker.certainty": np.zeros(1)})
    assert main(["run", str(CAR), "--ticks", "3", "-q", "--replay", f"color_tracker={run}"]) == 2
    assert capsys.readouterr().err == f"--replay color_tracker={run}: {what}\n"


def test_recording_over_the_replayed_recording_is_refused(car_run, capsys):
    assert main(["run", str(CAR), "--ticks", "3", "-q", "--replay", f"color_tracker={car_run}",
                 "--record", str(car_run)]) == 2
    assert "is the recording --replay" in capsys.readouterr().err
    assert load_recording(car_run).ticks == TICKS           # untouched


def test_not_a_recording_is_refused(tmp_path, capsys):
    assert main(["run", str(CAR), "--ticks", "3", "-q", "--replay", f"color_tracker={tmp_path}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"--replay color_tracker={tmp_path}: not a recording") and err.count("\n") == 1


def test_a_graph_written_around_a_recording(car_run, write, tmp_path):
    g = write("around.yaml", f"""
        tick_duration: 0.04
        modules:
          detections: {{class: RecordingSource, params: {{path: "{car_run}", signals: ["color_tracker.*"]}}}}
          attentive_tracker: {{class: AttentiveTracker, params: {{alpha: 0.9}}}}
        connections:
          - {{from: detections.position, to: attentive_tracker.position}}
          - {{from: detections.certainty, to: attentive_tracker.certainty}}
    """)
    graph = load_graph(g)
    cls = graph.instances["detections"].cls
    assert cls.__name__ == "RecordingSource" and set(cls.outputs) >= {"position", "certainty", "positions"}
    rt = Runtime(graph, seed=3)
    try:
        assert rt.built.outputs["detections.mask"].shape == load_recording(car_run)["color_tracker.mask"].shape[1:]
        assert rt.run() == TICKS            # no ticks given: the recording's end ends the run
    finally:
        rt.close()
    assert rt.clock.stop_reason == f"end of recording {car_run}"
    # the tracker saw the recorded detections: its final prediction is the original run's
    assert same_bits(rt["attentive_tracker.prediction"], load_recording(car_run)["attentive_tracker.prediction"][-1])


@pytest.mark.parametrize("params,message", [
    ('{path: nowhere}', "parameter 'path' 'nowhere': not a recording"),
    ('{path: "RUN", signals: [1]}', "parameter 'signals' entry [0] must be a string"),
    ('{path: "RUN", signals: [scene.image]}', "parameter 'signals' names 'scene.image', which the recording "
                                              "does not hold"),
    ('{path: "RUN", signals: [color_tracker.position, attentive_tracker.certainty, color_tracker.certainty]}',
     "parameter 'signals' plays 'attentive_tracker.certainty' and 'color_tracker.certainty', which would "
     "both be output 'certainty'"),
])
def test_recording_source_errors_point_at_the_graph_file(car_run, write, capsys, params, message):
    g = write("bad.yaml", f"""
        modules:
          src: {{class: RecordingSource, params: {params.replace("RUN", str(car_run))}}}
    """)
    assert main(["validate", str(g)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{g}:2: module 'src' (RecordingSource): {message}") and err.count("\n") == 1, err


def test_playing_allocates_nothing_per_tick(car_run, peak_allocation):

    from ikaros_py.graph.instance_replay import replay
    rt = Runtime(replay(load_graph(CAR), "color_tracker", car_run), seed=3)
    for _ in range(5):
        rt.step()                                  # warm up
    try:
        peak = peak_allocation(rt.step, 30)
    finally:
        rt.close()
    assert peak < 64 * 1024, f"{peak / 1024:.0f} KB at peak during 30 replayed ticks"
    assert same_bits(rt["color_tracker.position"], load_recording(car_run)["color_tracker.position"][34])
