"""Figure 2 of the paper: the track with the car in the tunnel, annotated, from a recording.

The frame is not stored in the recording: it is rendered again by TrackScene from the
recorded parameters and seed (the scene is deterministic), then annotated by VideoWriter's
own drawing code from the recorded predictions and attention — the previously predicted
path (black line), the current prediction (white cross), the attended location (white
circle).  The moment shown is three quarters of the way through the second tunnel passage:
"the system is waiting for the car to reappear at the end of the tunnel".
"""
from __future__ import annotations

import cv2
import numpy as np

from . import occlusion
from .signals import find, single


def _annotated(rgb, out, tick, lap, dt) -> None:
    """The annotated frame with pixel axes and a legend of VideoWriter's marks."""
    from matplotlib.figure import Figure          # the object API: no pyplot, no backend switched
    from matplotlib.lines import Line2D
    h, w = rgb.shape[:2]
    fig = Figure(figsize=(w / 80 + 0.6, h / 80 + 1.1))
    ax = fig.subplots()
    ax.imshow(rgb, extent=(0, w, h, 0))
    ax.set_xlabel("x (px, image frame)")
    ax.set_ylabel("y (px, down)")
    marks = [Line2D([], [], color="k", lw=2, label="predicted path (the last 200 predictions)"),
             Line2D([], [], color="w", marker="+", ls="", ms=10, mew=2, markeredgecolor="w",
                    label="prediction (car hidden in the tunnel)"),
             Line2D([], [], color="w", marker="o", ls="", ms=12, mfc="none", mew=2, label="attended place")]
    legend = ax.legend(handles=marks, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=8,
                       facecolor="0.55", framealpha=1.0)
    for text in legend.get_texts():
        text.set_color("w")
    ax.set_title(f"Fig. 2: tick {tick} (t = {tick * dt:.1f} s), lap {lap}: the car is in the tunnel and "
                 "attention waits at its exit", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=100)


def plot(rec, out, tracker: str = "attentive_tracker") -> dict:
    """The annotated frame of Fig. 2: the car in the tunnel, prediction, path and attention."""
    from ikaros_py.modules.vision.track_scene import TrackScene
    from ikaros_py.modules.vision.video_writer import VideoWriter
    from ikaros_py.testing import ModuleHarness

    rec = single(rec)
    params = rec.meta.get("params", {}).get("scene")
    if params is None:
        raise KeyError("the recording has no 'scene' (TrackScene) parameters: record a car graph")
    truth = find(rec, "scene.true_position")
    eps = occlusion.episodes(find(rec, "scene.occluded"), truth, find(rec, "scene.lap"))
    if len(eps) < 2:
        raise ValueError("fig2 needs two tunnel passages in the recording: run more ticks")
    ep = eps[1]
    tick = ep.start + (3 * (ep.end - ep.start)) // 4
    pred = find(rec, f"{tracker}.prediction")
    att = find(rec, f"{tracker}.attention")

    scene = ModuleHarness(TrackScene, params=params, seed=rec.meta.get("seed", 0), name="scene")
    for _ in range(tick + 1):
        scene.step()
    image = np.ascontiguousarray(scene["image"])
    writer = ModuleHarness(VideoWriter, params={"path": "", "trail": 200},
                           inputs={"image": image, "prediction": pred[0], "attention": att[0]})
    mod = writer.module
    for t in range(max(0, tick - 199), tick + 1):          # the trail: the last 200 predictions
        writer.feed(prediction=pred[t])
        mod.remember_prediction()
    writer.feed(attention=att[tick])
    bgr = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    mod.draw(bgr)
    frame = str(out).rsplit(".", 1)[0] + "_frame.png"      # the bare annotated camera frame, pixel for pixel
    if not cv2.imwrite(frame, bgr):
        raise ValueError(f"cannot write the image {frame}")
    _annotated(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), out, tick, ep.lap + 1, float(rec.meta.get("tick_duration", 1.0)))
    scene.close()
    writer.close()
    p = np.asarray(pred[tick]).reshape(-1, 2)[0]
    return {"tick": int(tick), "lap": ep.lap + 1, "frame": frame, "true_position_px": truth[tick].tolist(),
            "prediction_px": p.tolist(), "attention_px": np.asarray(att[tick]).tolist(),
            "tunnel_exit_px": list(ep.exit)}
