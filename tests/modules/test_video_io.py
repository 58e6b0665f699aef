"""VideoSource and VideoWriter: frame counts, clean end of file, looping, RGB order,
resizing, errors that name the path (also through the CLI), annotated output."""
import cv2
import numpy as np
import pytest

from ikaros_py import GraphError, Runtime, load_graph
from ikaros_py.cli import main
from ikaros_py.modules.vision.video_source import VideoSource
from ikaros_py.modules.vision.video_writer import VideoWriter
from ikaros_py.testing import ModuleHarness

W, H, N = 160, 120, 20


def make_video(path, n=N, bgr=None):
    """n frames of a square moving right (or a uniform BGR colour), MJPG."""
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (W, H))
    assert out.isOpened()
    for k in range(n):
        frame = np.full((H, W, 3), 40, np.uint8)
        if bgr is None:
            frame[40:70, 10 + 5 * k:40 + 5 * k] = (255, 128, 0)     # BGR: a blue-ish square
        else:
            frame[...] = bgr
        out.write(frame)
    out.release()
    return path


def read_all(path):
    cap = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        frames.append(frame)
    cap.release()
    return frames


@pytest.fixture
def video(tmp_path):
    return make_video(tmp_path / "clip.avi")


def write_graph(tmp_path, text):
    graph = tmp_path / "graph.yaml"
    graph.write_text(text)
    return graph


def test_a_file_of_n_frames_gives_exactly_n_ticks(tmp_path, video):
    graph = write_graph(tmp_path, f"ticks: 50\nmodules:\n  video: {{class: VideoSource, params: {{path: {video}}}}}\n")
    rt = Runtime(load_graph(graph))
    try:
        assert rt["video.image"].shape == (H, W, 3) and rt["video.image"].dtype == np.uint8
        assert rt.run(50) == N
        assert rt["video.frame"][0] == N - 1
        assert rt.clock.stop_reason == f"end of video {video}"
    finally:
        rt.close()


def test_frames_in_order_and_rgb(tmp_path, video):
    h = ModuleHarness(VideoSource, params={"path": str(video)})
    originals = read_all(video)
    for k in range(N):
        h.step()
        assert h["frame"][0] == k
        np.testing.assert_array_equal(h["image"], cv2.cvtColor(originals[k], cv2.COLOR_BGR2RGB))
    h.close()


def test_pure_red_reads_back_with_r_high(tmp_path):
    path = make_video(tmp_path / "red.avi", n=3, bgr=(0, 0, 255))     # OpenCV writes BGR
    h = ModuleHarness(VideoSource, params={"path": str(path)})
    h.step()
    r, g, b = h["image"].reshape(-1, 3).mean(axis=0)
    assert r > 200 and g < 50 and b < 50
    h.close()


def test_loop_restarts_and_keeps_running(tmp_path, video):
    h = ModuleHarness(VideoSource, params={"path": str(video), "loop": True})
    seen = []
    for _ in range(2 * N + 5):
        h.step()
        seen.append(int(h["frame"][0]))
    assert seen == list(range(N)) * 2 + list(range(5))
    assert h.runtime.clock.stop_reason is None
    h.close()


def test_resize(tmp_path, video):
    h = ModuleHarness(VideoSource, params={"path": str(video), "width": 80, "height": 50})
    assert h["image"].shape == (50, 80, 3)
    h.step()
    assert h["image"].max() > 100                 # real content, not an empty buffer
    h.close()
    h = ModuleHarness(VideoSource, params={"path": str(video), "width": 80})
    assert h["image"].shape == (60, 80, 3)        # aspect ratio kept
    h.close()


def test_relative_path_is_relative_to_cwd(tmp_path, video, monkeypatch):
    monkeypatch.chdir(tmp_path)
    h = ModuleHarness(VideoSource, params={"path": "clip.avi"})
    h.step()
    h.close()


@pytest.mark.parametrize("kind", ["missing", "corrupt"])
def test_missing_or_corrupt_file_is_a_graph_error_naming_the_path(tmp_path, kind, capsys):
    path = tmp_path / "x.avi"
    if kind == "corrupt":
        path.write_bytes(b"this is not a video \x00\x01\x02" * 200)
    graph = write_graph(tmp_path, f"ticks: 5\nmodules:\n  video:\n    class: VideoSource\n"
                                  f"    params:\n      path: {path}\n")
    with pytest.raises(GraphError) as info:
        Runtime(load_graph(graph))
    assert str(path) in info.value.message and info.value.line == 6
    capsys.readouterr()
    assert main(["run", str(graph), "-q"]) == 2
    err = capsys.readouterr().err
    assert "graph.yaml:6:" in err and str(path) in err


def test_no_path_and_no_camera_is_an_error():
    with pytest.raises(GraphError, match="path"):
        ModuleHarness(VideoSource)


# -- VideoWriter ---------------------------------------------------------------------------
@pytest.mark.parametrize("ext", ["avi", "mp4"])
def test_writer_writes_every_frame(tmp_path, video, ext):
    out = tmp_path / f"out.{ext}"
    graph = write_graph(tmp_path, f"ticks: 50\nmodules:\n"
                                  f"  video: {{class: VideoSource, params: {{path: {video}}}}}\n"
                                  f"  writer: {{class: VideoWriter}}\n"
                                  f"connections:\n  - {{from: video.image, to: writer.image}}\n")
    assert main(["run", str(graph), "-q", "--set", f"writer.path={out}"]) == 0
    frames = read_all(out)
    assert len(frames) == N and frames[0].shape == (H, W, 3)
    # Content survives (the square moved right between first and last frame).
    col = lambda f: np.nonzero(f[55, :, 0] > 180)[0].mean()
    assert col(frames[-1]) - col(frames[0]) > 50


def test_writer_without_path_writes_nothing(tmp_path, video, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    graph = write_graph(tmp_path, f"modules:\n  video: {{class: VideoSource, params: {{path: {video}}}}}\n"
                                  f"  writer: {{class: VideoWriter}}\n"
                                  f"connections:\n  - {{from: video.image, to: writer.image}}\n")
    rt = Runtime(load_graph(graph))
    rt.run(30)
    rt.close()
    assert rt.built.modules["writer"].frames_written == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(before + ["graph.yaml"])


@pytest.mark.parametrize("name, words", [("out.mkv", "extension"), ("nowhere/out.avi", "folder")])
def test_writer_bad_path_is_a_graph_error(tmp_path, name, words):
    with pytest.raises(GraphError) as info:
        h = ModuleHarness(VideoWriter, params={"path": str(tmp_path / name)},
                          inputs={"image": np.zeros((H, W, 3), np.uint8)})
        h.step()                                    # the file is opened at the first tick
    assert words in str(info.value) and "path" in str(info.value)


def test_writer_draws_cross_circle_and_path(tmp_path):
    out = tmp_path / "annotated.avi"
    white = np.full((H, W, 3), 255, np.uint8)
    h = ModuleHarness(VideoWriter, params={"path": str(out), "trail": 50},
                      inputs={"image": np.zeros((H, W, 3), np.uint8),
                              "prediction": np.zeros(2), "attention": np.zeros(2)})
    m = h.module
    h.step(prediction=[40.0, 50.0], attention=[110.0, 60.0])
    work = m._work                                   # the BGR frame just written
    for x, y in [(40, 50), (46, 50), (34, 50), (40, 44), (40, 56)]:
        assert work[y, x].min() > 200, (x, y)       # the white cross
    assert work[50, 44:37:-1].min() > 200 and work[60, 60].max() == 0
    assert work[60, 110].max() == 0                  # circle is hollow ...
    for x, y in [(128, 60), (92, 60), (110, 42), (110, 78)]:
        assert work[y, x].min() > 150, (x, y)       # ... radius 18 around the attention point
    # Predicted path: a black line through past predictions (drawn on a white image).
    for k in range(10):
        h.step(image=white, prediction=[20.0 + 10 * k, 100.0], attention=[np.nan, np.nan])
    assert work[100, 30:100].max() < 60              # the line, away from the current cross
    assert work[90, 30:100].min() == 255 and work[60, 110].min() == 255   # nothing else drawn
    h.close()
    frames = read_all(out)
    assert len(frames) == 11
    assert frames[0][50, 40].min() > 180 and frames[-1][100, 60].max() < 90


def test_writer_marks_every_target_and_trails_target_zero():
    h = ModuleHarness(VideoWriter, params={"path": ""},
                      inputs={"image": np.zeros((H, W, 3), np.uint8), "prediction": np.zeros((3, 2))})
    m = h.module
    bgr = np.zeros((H, W, 3), np.uint8)
    m.draw(bgr)                                     # drawing works without a file too
    assert bgr[0, 0].min() == 255                   # all three crosses at (0, 0) — clipped but drawn
    targets = np.array([[30.0, 30.0], [80.0, 60.0], [130.0, 90.0]])
    h.step(prediction=targets)                      # path "" : tick does nothing
    assert m.frames_written == 0
    bgr[...] = 0
    m.draw(bgr)
    for x, y in targets.astype(int):
        assert bgr[y, x].min() > 200


def test_writer_path_in_a_graph_file_lands_in_the_record_directory(tmp_path, video):
    graph = write_graph(tmp_path, f"ticks: 5\nmodules:\n"
                                  f"  video: {{class: VideoSource, params: {{path: {video}}}}}\n"
                                  f"  writer: {{class: VideoWriter, params: {{path: annotated.avi}}}}\n"
                                  f"connections:\n  - {{from: video.image, to: writer.image}}\n")
    assert main(["run", str(graph), "-q"]) == 2                      # no record directory: refused
    assert main(["run", str(graph), "-q", "--record", str(tmp_path / "rec")]) == 0
    assert len(read_all(tmp_path / "rec" / "annotated.avi")) == 5
