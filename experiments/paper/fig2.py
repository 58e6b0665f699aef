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


def plot(rec, out, tracker: str = "attentive_tracker") -> dict:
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
    if not cv2.imwrite(str(out), bgr):
        raise ValueError(f"cannot write the image {out}")
    scene.close()
    writer.close()
    p = np.asarray(pred[tick]).reshape(-1, 2)[0]
    return {"tick": int(tick), "lap": ep.lap, "true_position_px": truth[tick].tolist(),
            "prediction_px": p.tolist(), "attention_px": np.asarray(att[tick]).tolist(),
            "tunnel_exit_px": list(ep.exit)}
