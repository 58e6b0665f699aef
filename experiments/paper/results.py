"""Rows of a sweep's results table (``OUT/results.csv``), made from one run's recording.

Registered in the entry-point group ``ikaros_py.results`` (see pyproject.toml); the sweep
calls each in a worker with the run's recording and adds ``run, variant, seed`` and the
overridden ``NAME.PARAM`` columns in front.  A function returns None when the recording
does not hold what it needs, so the sweep can pick the one that fits.

``multi_agent`` (graphs/multi_agent.yaml and its sweeps): one row per observer × target ×
lap: ``observer`` (scout1..scout4, or fusion for the pooled prediction), ``target`` (the
guard's row in the simulator), ``lap`` (1-based; complete laps of that guard only),
``mean_error`` (metres, over the lap's ticks at which the observer has seen the target at
least once; empty if it never has), ``mean_certainty`` (the observer's certainty in its
prediction of that target over the lap, 0-1), ``seen_fraction`` (share of the lap's ticks
at which the target was visible to the observer; for fusion, to any scout).

``car`` (graphs/car_*.yaml): one row per tracker × tunnel passage (the ground truth's
hidden episodes that start and end inside the run): ``observer`` (the tracker instance),
``passage`` (1-based), ``lap`` (1-based lap the passage starts in), ``hidden_ticks``,
``mean_error`` (pixels, mean distance of the prediction from the true car while hidden),
``hindsight_error`` (pixels, the same for straight-line interpolation known in hindsight:
the floor no causal tracker beats), and for the AttentiveTracker ``certainty_min``,
``certainty_end`` (0-1, over the passage), ``prediction_travel`` (pixels the prediction
moved while the tracker considered the car hidden), ``detection_delay`` (ticks) and
``attention_latency`` (ticks until attention is at the exit; empty if never).
"""
from __future__ import annotations

import re

import numpy as np

from . import fig3, occlusion
from .laps import lap_means
from .tracker_comparison import trackers_in


def natural_sorted(names) -> list[str]:
    """scout2 before scout10."""
    return sorted(names, key=lambda s: [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", s)])


def scouts_in(rec) -> list[str]:
    """The scout groups of a recording: the instances with a recorded ``*.error.error``."""
    return natural_sorted(k[: -len(".error.error")] for k in rec if re.fullmatch(r".+\.error\.error", k))


def _targets_of(rec, instance: str, n: int) -> list[int]:
    targets = rec.meta.get("params", {}).get(instance, {}).get("targets") or []
    return list(targets) if len(targets) == n else list(range(n))


def _rows_for(observer, errors, certainty, seen, laps, targets) -> list[dict]:
    """Rows of one observer: errors/certainty/seen are (ticks, n) with column i for guard targets[i]."""
    rows = []
    for col, target in enumerate(targets):
        ever = np.maximum.accumulate(seen[:, col] > 0.5)
        err = np.where(ever, errors[:, col], np.nan)
        lap = laps[:, target]
        for k, (e, c, s) in enumerate(zip(lap_means(err, lap), lap_means(certainty[:, col], lap),
                                          lap_means(seen[:, col], lap))):
            rows.append({"observer": observer, "target": int(target), "lap": k + 1,
                         "mean_error": None if np.isnan(e) else float(e),
                         "mean_certainty": float(c), "seen_fraction": float(s)})
    return rows


def multi_agent(rec):
    """Per observer × target × lap: mean_error (m), mean_certainty, seen_fraction."""
    scouts = [s for s in scouts_in(rec) if f"{s}.visual_filter.certainties" in rec
              and f"{s}.attentive_tracker.certainty" in rec]
    if "sim.laps" not in rec or not scouts:
        return None
    laps = np.asarray(rec["sim.laps"]).astype(int)
    rows, seen_any = [], None
    for s in scouts:
        err = np.asarray(rec[f"{s}.error.error"])
        targets = _targets_of(rec, f"{s}.error", err.shape[1])
        seen = np.asarray(rec[f"{s}.visual_filter.certainties"])
        seen_any = seen if seen_any is None else np.maximum(seen_any, seen)
        rows += _rows_for(s, err, np.asarray(rec[f"{s}.attentive_tracker.certainty"]), seen, laps, targets)
    if "fusion_error.error" in rec and "fusion.certainty" in rec:
        err = np.asarray(rec["fusion_error.error"])
        rows += _rows_for("fusion", err, np.asarray(rec["fusion.certainty"]), seen_any, laps,
                          _targets_of(rec, "fusion_error", err.shape[1]))
    return rows


def car(rec):
    """Per tracker × tunnel passage: hidden ticks, mean error (px), hindsight error (px), ..."""
    needed = ("scene.true_position", "scene.occluded", "scene.lap")
    if any(k not in rec for k in needed) or not trackers_in(rec):
        return None
    truth = np.asarray(rec["scene.true_position"])
    eps = occlusion.episodes(rec["scene.occluded"], truth, rec["scene.lap"])
    attentive = fig3.numbers(rec)["episodes"] if "attentive_tracker.attention" in rec else []
    rows = []
    for name in trackers_in(rec):
        pred = np.asarray(rec[f"{name}.prediction"]).reshape(len(truth), -1)[:, :2]
        for i, ep in enumerate(eps):
            row = {"observer": name, "passage": i + 1, "lap": ep.lap + 1, "hidden_ticks": ep.end - ep.start,
                   "mean_error": occlusion.hidden_error(pred, truth, ep),
                   "hindsight_error": float(np.linalg.norm(occlusion.hindsight_interpolation(ep) - truth[ep.ticks],
                                                           axis=1).mean())}
            if name == "attentive_tracker" and i < len(attentive):
                a = attentive[i]
                row.update(certainty_min=a["certainty_min"], certainty_end=a["certainty_end"],
                           prediction_travel=a["prediction_travel_px"], detection_delay=a["detection_delay_ticks"],
                           attention_latency=a["attention_latency_ticks"])
            rows.append(row)
    return rows
