"""ColorTracker speed: the same pipeline bare and inside the runtime, on the same frames.

    python bench/bench_color_tracker.py [--threads 1] [--ticks 500] [--repeats 9]

Rows (frames/s, best and median of the repetitions; 640x480 RGB frames: a red disc
moving over a textured background, numpy with a fixed seed):

* textbook   - the three steps written plainly in numpy (float64 rgI) + OpenCV's default
               connectedComponentsWithStats: for scale only;
* bare (a)   - the very OpenCV calls ColorTracker makes, in a plain Python loop outside
               the runtime, reading the frames directly;
* runtime (b)- a graph of a frame source (copies frame k % n into its output, as a camera
               module would) and ColorTracker, run with Runtime.run;
* motion     - the same graph with MotionTracker, for its ms/frame.

(a) and (b) run twice: on the plain frames, where only the disc is target colour and the
labelling is confined to its bounding box, and with 300 red specks scattered over every
frame ("specks"), the worst case, where the whole image is labelled.

(b)/(a) is the cost of the runtime and the module structure (target >= 0.90); (b)
should be >= 400 frames/s on one core.  OpenCV runs on --threads threads (default 1:
the target is for one core).  Nothing is asserted; the numbers are printed.
"""
from __future__ import annotations

import argparse
import math
import statistics
import time

import cv2
import numpy as np

from ikaros_py import Module, Output, Runtime, load_graph
from ikaros_py.modules.vision.clustering import CCL_ALGORITHM
from ikaros_py.modules.vision.color_tracker import STRIPE_BYTES, ColorTracker
from ikaros_py.modules.vision.motion_tracker import MotionTracker

H, W = 480, 640
TARGET = (220, 30, 30)
TOL, MIN_I, MIN_AREA = 0.06, 60, 20


def make_frames(n: int = 8, seed: int = 0, specks: int = 0) -> list[np.ndarray]:
    """n RGB frames: a red disc (r = 30 px) moving 6 px/frame over a textured background,
    optionally with `specks` red 2x2 dots scattered over the whole image (so that the
    labelling cannot be confined to the neighbourhood of the target)."""
    rng = np.random.default_rng(seed)
    coarse = rng.integers(40, 216, (H // 16, W // 16, 3), dtype=np.uint8)
    background = cv2.resize(coarse, (W, H), interpolation=cv2.INTER_LINEAR).astype(np.int16)
    background += rng.integers(-20, 21, (H, W, 1), dtype=np.int16)    # fine grey texture
    background = np.clip(background, 0, 255).astype(np.uint8)
    frames = []
    for k in range(n):
        frame = background.copy()
        cv2.circle(frame, (200 + 6 * k, 240), 30, TARGET, -1)
        for x, y in zip(rng.integers(0, W - 2, specks), rng.integers(0, H - 2, specks)):
            frame[y:y + 2, x:x + 2] = TARGET
        frames.append(frame)
    return frames


def source_class(frames: list[np.ndarray]) -> type:
    """A source module class that outputs frames[k % n] at tick k."""

    class FrameSource(Module):
        """Copies the next pre-rendered frame into its output, as a camera module would."""

        image = Output(shape=frames[0].shape, dtype="uint8", doc="RGB frame")

        def tick(self):
            np.copyto(self.image, frames[self.tick_index % len(frames)])

    return FrameSource


def make_runtime(cls, params: dict, frames) -> Runtime:
    """A graph 'source -> tracker', through load_graph like any other."""
    source = source_class(frames)
    graph = load_graph({"plugins": [source, cls],
                        "modules": {"source": {"class": source.__name__},
                                    "tracker": {"class": cls.__name__, "params": dict(params)}},
                        "connections": [{"from": "source.image", "to": "tracker.image"}]})
    return Runtime(graph, seed=0)


def bare_pipeline(frames):
    """ColorTracker's calls without the runtime: returns step(k) -> (x, y, certainty)."""
    s0 = sum(TARGET)
    r0, g0 = TARGET[0] / s0, TARGET[1] / s0
    m = np.array([[1 - r0, -r0, -r0], [-g0, 1 - g0, -g0], [TOL, TOL, TOL]], np.float32)
    d_row, c_row = np.array([[1, 1, -1]], np.float32), np.array([[0, 0, 1]], np.float32)
    c2_min = (TOL * (max(math.ceil(MIN_I), 1) - 0.5)) ** 2
    rows = int(np.clip(STRIPE_BYTES // (30 * W), 8, H))   # the module's cache-sized stripes
    rgb = np.empty((rows, W, 3), np.float32)
    abc = np.empty((rows, W, 3), np.float32)
    plane = np.empty((rows, W), np.float32)
    bright = np.empty((rows, W), np.uint8)
    mask = np.empty((H, W), np.uint8)
    labels = np.empty(H * W, np.int32)
    state = {"pos": (W / 2, H / 2), "largest": 0}

    def step(k):
        frame = frames[k % len(frames)]
        for top in range(0, H, rows):
            n = min(rows, H - top)
            np.copyto(rgb[:n], frame[top:top + n])
            cv2.transform(rgb[:n], m, dst=abc[:n])
            cv2.multiply(abc[:n], abc[:n], dst=abc[:n])
            cv2.transform(abc[:n], d_row, dst=plane[:n])
            cv2.compare(plane[:n], 0.0, cv2.CMP_LE, dst=mask[top:top + n])
            cv2.transform(abc[:n], c_row, dst=plane[:n])
            cv2.compare(plane[:n], c2_min, cv2.CMP_GE, dst=bright[:n])
            cv2.bitwise_and(mask[top:top + n], bright[:n], dst=mask[top:top + n])
        if not cv2.countNonZero(mask):
            return state["pos"] + (0.0,)
        x, y, w, h = cv2.boundingRect(mask)
        if w % 2:   # BBDT is much faster on even sides (as in clustering.find_clusters)
            x, w = (x, w + 1) if x + w < W else (x - 1, w + 1)
        if h % 2:
            y, h = (y, h + 1) if y + h < H else (y - 1, h + 1)
        n, _, stats, cents = cv2.connectedComponentsWithStatsWithAlgorithm(
            mask[y:y + h, x:x + w], 8, cv2.CV_32S, CCL_ALGORITHM, labels=labels[:w * h].reshape(h, w))
        if n < 2:
            return state["pos"] + (0.0,)
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        area = int(stats[best, cv2.CC_STAT_AREA])
        if area < MIN_AREA:
            return state["pos"] + (0.0,)
        state["largest"] = max(state["largest"], area)
        state["pos"] = (cents[best, 0] + x, cents[best, 1] + y)
        return state["pos"] + (min(area / state["largest"], 1.0),)

    return step


def textbook_pipeline(frames):
    """The three steps as one would first write them: float64 numpy + default labelling."""
    s0 = sum(TARGET)
    r0, g0 = TARGET[0] / s0, TARGET[1] / s0

    def step(k):
        img = frames[k % len(frames)].astype(np.float64)
        i = img.sum(axis=2)
        safe = np.where(i > 0, i, 1.0)
        r, g = img[..., 0] / safe, img[..., 1] / safe
        mask = (((r - r0) ** 2 + (g - g0) ** 2 <= TOL ** 2) & (i >= max(MIN_I, 1))).astype(np.uint8) * 255
        n, _, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n < 2:
            return None
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        return cents[best]

    return step


def loop_runner(step):
    """run(n): n calls step(k), k counting on from call to call."""
    state = {"k": 0}

    def run(n):
        k0 = state["k"]
        for k in range(k0, k0 + n):
            step(k)
        state["k"] = k0 + n

    return run


def time_interleaved(runners: list[tuple[str, object, int]], repeats: int) -> dict[str, list[float]]:
    """frames/s per repetition of each (name, run(n), n); the runners take turns in every
    repetition, so a change in machine load hits all of them alike."""
    for _, run, _ in runners:
        run(20)                                             # warm up: caches, first-tick paths
    rates = {name: [] for name, _, _ in runners}
    for _ in range(repeats):
        for name, run, n in runners:
            t0 = time.perf_counter()
            run(n)
            rates[name].append(n / (time.perf_counter() - t0))
    return rates


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=1, help="OpenCV threads (default 1)")
    ap.add_argument("--ticks", type=int, default=500, help="frames per repetition")
    ap.add_argument("--repeats", type=int, default=9, help="repetitions (best and median reported)")
    args = ap.parse_args(argv)
    cv2.setNumThreads(args.threads)
    n = args.ticks

    # area_window 0: certainty from the largest area seen, the rule the bare pipeline makes
    params = {"target_rgb": list(TARGET), "tolerance": TOL, "min_intensity": MIN_I, "min_area": MIN_AREA,
              "area_window": 0}
    plain, specks = make_frames(), make_frames(specks=300)
    runners = [("textbook numpy float64 + default CCL", loop_runner(textbook_pipeline(plain)), max(n // 10, 20))]
    for label, frames in (("", plain), (", specks", specks)):
        rt = make_runtime(ColorTracker, params, frames)
        bare = bare_pipeline(frames)
        # The bare pipeline and the module must agree, or the comparison means nothing.
        for k in range(len(frames)):
            x, y, c = bare(k)
            rt.step()
            got, cert = rt["tracker.position"], rt["tracker.certainty"][0]
            assert abs(got[0] - x) < 1e-9 and abs(got[1] - y) < 1e-9 and abs(cert - c) < 1e-9, \
                "the bare pipeline and ColorTracker disagree"
        runners.append((f"(a) bare OpenCV, same calls{label}", loop_runner(bare_pipeline(frames)), n))
        runners.append((f"(b) ColorTracker in runtime{label}", make_runtime(ColorTracker, params, frames).run, n))
    runners.append(("    MotionTracker in runtime", make_runtime(MotionTracker, {}, plain).run, n))
    buf = np.empty_like(plain[0])
    runners.append(("    frame copy alone (in (b))", loop_runner(lambda k: np.copyto(buf, plain[k % 8])), n))
    rates = time_interleaved(runners, args.repeats)

    print(f"{W}x{H} RGB, OpenCV {cv2.__version__}, {cv2.getNumThreads()} thread(s), "
          f"{args.repeats} x {n} frames")
    print(f"{'pipeline':40s} {'best f/s':>9s} {'median f/s':>11s} {'ms/frame':>9s}")
    for name, rs in rates.items():
        best, med = max(rs), statistics.median(rs)
        print(f"{name:40s} {best:9.0f} {med:11.0f} {1e3 / med:9.3f}")
    for label in ("", ", specks"):
        a = statistics.median(rates[f"(a) bare OpenCV, same calls{label}"])
        b = statistics.median(rates[f"(b) ColorTracker in runtime{label}"])
        print(f"{label.strip(', ') or 'plain frames':13s}: ratio (b)/(a) of medians {b / a:.3f} (target >= 0.90); "
              f"(b) {b:.0f} frames/s = {1e3 / b:.2f} ms/frame (target >= 400)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
