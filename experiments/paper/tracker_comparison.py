"""Side-by-side comparison of trackers fed by the same localiser (e.g. graphs/car_uturn.yaml).

For every tracker instance in the recording (``attentive_tracker``, ``kalman_tracker``,
``last_seen_tracker``, or any instance with a ``.prediction``), the mean prediction
error while the target is hidden, in pixels, over the episodes from lap ``from_lap``
on (lap 0 is the first, before anything could be learned), against hindsight linear
interpolation between the true exit and re-entry.
"""
from __future__ import annotations

import numpy as np

from . import occlusion
from .signals import find, single

TRACKERS = ("attentive_tracker", "kalman_tracker", "last_seen_tracker")


def trackers_in(rec) -> list[str]:
    names = [t for t in TRACKERS if f"{t}.prediction" in rec]
    names += sorted({k.rsplit(".", 1)[0] for k in rec if k.endswith(".prediction")} - set(names))
    return names


def numbers(rec, from_lap: int = 1) -> dict:
    rec = single(rec)
    truth = find(rec, "scene.true_position")
    eps = [e for e in occlusion.episodes(find(rec, "scene.occluded"), truth, find(rec, "scene.lap"))
           if e.lap >= from_lap]
    if not eps:
        raise ValueError(f"no complete hidden episode from lap {from_lap} on: run more ticks")
    out = {"from_lap": from_lap + 1, "episodes": len(eps), "mean_hidden_error_px": {}}
    for name in trackers_in(rec):
        pred = find(rec, f"{name}.prediction").reshape(len(truth), -1)[:, :2]
        out["mean_hidden_error_px"][name] = float(np.mean([occlusion.hidden_error(pred, truth, e) for e in eps]))
    out["mean_hidden_error_px"]["hindsight_interpolation"] = float(np.mean(
        [np.linalg.norm(occlusion.hindsight_interpolation(e) - truth[e.ticks], axis=1).mean() for e in eps]))
    return out


def plot(rec, out, from_lap: int = 1) -> dict:
    """Trackers compared while the target is hidden: their paths and mean errors (px)."""
    from matplotlib.figure import Figure          # the object API: no pyplot, no backend switched

    rec = single(rec)
    result = numbers(rec, from_lap)
    truth = find(rec, "scene.true_position")
    eps = [e for e in occlusion.episodes(find(rec, "scene.occluded"), truth, find(rec, "scene.lap"))
           if e.lap >= from_lap]
    ep = eps[0]
    lo, hi = max(0, ep.start - 15), min(len(truth), ep.end + 15)
    fig = Figure(figsize=(11, 4.2))
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(truth[lo:hi, 0], truth[lo:hi, 1], color="0.6", lw=3, label="true path")
    ax1.plot(*np.asarray(truth[ep.ticks]).T, color="0.3", lw=3, ls=":", label="true, hidden")
    for name in trackers_in(rec):
        pred = find(rec, f"{name}.prediction").reshape(len(truth), -1)[:, :2]
        ax1.plot(pred[ep.ticks, 0], pred[ep.ticks, 1], lw=1.5, marker=".", ms=3, label=name)
    ax1.invert_yaxis()
    ax1.set_aspect("equal", adjustable="datalim")
    ax1.set_title(f"predictions while hidden (lap {ep.lap + 1}), one dot per tick", fontsize=9)
    ax1.set_xlabel("x (px, image frame)")
    ax1.set_ylabel("y (px, down)")
    ax1.legend(fontsize=7)
    names = list(result["mean_hidden_error_px"])
    vals = [result["mean_hidden_error_px"][n] for n in names]
    ax2.bar(range(len(names)), vals, color=["k" if n == "attentive_tracker" else "0.6" for n in names])
    ax2.set_xticks(range(len(names)), [n.replace("_", "\n") for n in names], fontsize=8)
    ax2.set_ylabel("mean error while hidden (px)")
    ax2.set_title(f"mean over the hidden ticks of laps {from_lap + 1}+ ({result['episodes']} passages); "
                  "black: AttentiveTracker", fontsize=8)
    fig.suptitle("Trackers through the tunnel: grey, the true path; dotted, where the car is hidden; "
                 "each tracker's predictions while hidden", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    result["table"] = {"columns": ["tracker", f"mean error while hidden, laps {from_lap + 1}+ (px)"],
                       "rows": [[k, f"{v:.1f}"] for k, v in result["mean_hidden_error_px"].items()]}
    return result
