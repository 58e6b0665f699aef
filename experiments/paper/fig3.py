"""Figure 3 of the paper, from a recording of the car graphs (two or more laps).

Panels: (a) certainty of the car's localisation, (b) certainty of the attentive
tracker, (c) predicted horizontal position with the true one, (d) attended horizontal
position.  The numbers printed with it are per hidden episode (ground-truth occlusion):
the tracker's minimum and mean certainty while hidden, its mean prediction error while
hidden (pixels), how far the prediction moved while the tracker itself considered the car
hidden, the detection delay (ticks from the ground-truth disappearance to the tracker's
disappearance event) and the attention latency (ticks from that event until attention is
within ``radius`` px of where the car comes back; None if it never gets there).
"""
from __future__ import annotations

import numpy as np

from . import occlusion
from .signals import find, single

LOCALISERS = ("color_tracker", "motion_tracker")


def localiser(rec) -> str:
    for name in LOCALISERS:
        if f"{name}.certainty" in rec:
            return name
    raise KeyError("the recording has neither color_tracker.certainty nor motion_tracker.certainty")


def numbers(rec, radius: float = 30.0, tracker: str = "attentive_tracker") -> dict:
    rec = single(rec)
    truth = find(rec, "scene.true_position")
    occluded = find(rec, "scene.occluded")
    lap = find(rec, "scene.lap")
    pred = find(rec, f"{tracker}.prediction").reshape(len(truth), -1)[:, :2]
    cert = find(rec, f"{tracker}.certainty").reshape(len(truth), -1)[:, 0]
    att = find(rec, f"{tracker}.attention")
    vis = find(rec, f"{tracker}.visible").reshape(len(truth), -1)[:, 0] > 0.5
    rows = []
    for ep in occlusion.episodes(occluded, truth, lap):
        c = cert[ep.ticks]
        # the tracker's own hidden stretch: it starts near the ground-truth one
        lo = max(1, ep.start - 10)
        gone = [t for t in range(lo, ep.end) if vis[t - 1] and not vis[t]]
        t0 = gone[0] if gone else ep.start
        back = np.flatnonzero(vis[t0:])
        t1 = t0 + int(back[0]) if len(back) else len(vis)
        p = pred[t0:t1] if t1 > t0 else pred[ep.ticks]
        near = np.flatnonzero(np.linalg.norm(att[t0:t1, :2] - np.asarray(ep.exit), axis=1) <= radius)
        rows.append({
            "lap": ep.lap + 1, "start": ep.start, "hidden_ticks": ep.end - ep.start,
            "tunnel_length_px": float(np.linalg.norm(np.subtract(ep.exit, ep.entry))),
            "certainty_min": float(c.min()), "certainty_mean": float(c.mean()),
            "certainty_end": float(c[-1]),
            "error_mean_px": occlusion.hidden_error(pred, truth, ep),
            "hindsight_error_px": float(np.linalg.norm(occlusion.hindsight_interpolation(ep) - truth[ep.ticks],
                                                       axis=1).mean()),
            "prediction_travel_px": float(np.linalg.norm(p[-1] - p[0])),
            "detection_delay_ticks": int(t0 - ep.start),
            "attention_latency_ticks": int(near[0]) if len(near) else None,
        })
    return {"localiser": localiser(rec), "episodes": rows}


def plot(rec, out, radius: float = 30.0) -> dict:
    """The four panels of Fig. 3 (certainties, predicted and attended x) and per-passage numbers."""
    from matplotlib.figure import Figure          # the object API: no pyplot, no backend switched

    rec = single(rec)
    loc = localiser(rec)
    dt = float(rec.meta.get("tick_duration", 1.0)) if hasattr(rec, "meta") else 1.0
    n = len(find(rec, "scene.true_position"))
    t = np.arange(n) * dt
    truth = find(rec, "scene.true_position")
    occluded = find(rec, "scene.occluded").reshape(n, -1)[:, 0]
    panels = [
        ("(a) localisation certainty", find(rec, f"{loc}.certainty").reshape(n, -1)[:, 0], None, (-0.05, 1.05)),
        ("(b) tracker certainty", find(rec, "attentive_tracker.certainty").reshape(n, -1)[:, 0], None, (-0.05, 1.05)),
        ("(c) predicted x (px)", find(rec, "attentive_tracker.prediction").reshape(n, -1)[:, 0], truth[:, 0], None),
        ("(d) attended x (px)", find(rec, "attentive_tracker.attention")[:, 0], None, None),
    ]
    fig = Figure(figsize=(9, 8))
    axes = fig.subplots(4, 1, sharex=True)
    for ax, (title, y, ref, ylim) in zip(axes, panels):
        ax.fill_between(t, 0, 1, where=occluded > 0.5, transform=ax.get_xaxis_transform(),
                        color="0.85", label="car in tunnel")
        if ref is not None:
            ax.plot(t, ref, color="0.5", lw=1, ls="--", label="true x")
        ax.plot(t, y, color="k", lw=1.2)
        ax.set_ylabel(title, fontsize=8)
        if ylim:
            ax.set_ylim(*ylim)
    axes[0].legend(loc="lower right", fontsize=7)
    axes[2].legend(loc="lower right", fontsize=7)
    axes[-1].set_xlabel("time (s)" if dt != 1.0 else "tick")
    fig.suptitle(f"Fig. 3 reproduced ({loc.replace('_', ' ')})", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    result = numbers(rec, radius)
    result["table"] = {"columns": ["passage", "lap", "hidden ticks", "certainty min", "error while hidden (px)",
                                   "prediction travel (px)", "attention latency (ticks)"],
                       "rows": [[i + 1, e["lap"], e["hidden_ticks"], f"{e['certainty_min']:.2f}",
                                 f"{e['error_mean_px']:.1f}", f"{e['prediction_travel_px']:.0f}",
                                 "-" if e["attention_latency_ticks"] is None else e["attention_latency_ticks"]]
                                for i, e in enumerate(result["episodes"])]}
    return result
