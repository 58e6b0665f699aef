"""Rows of a sweep's results table (``OUT/results.csv``), made from one run's recording.

Registered in the entry-point group ``ikaros_py.results`` (see pyproject.toml); the sweep
calls each in a worker with the run's recording and adds ``run, variant, seed`` and the
overridden ``NAME.PARAM`` columns in front.  A function returns None when the recording
does not hold what it needs, so the sweep can pick the one that fits.

``multi_agent`` (graphs/multi_agent.yaml and its sweeps): one row per observer × target ×
lap: ``observer`` (scout1..scout4; fusion for the pooled prediction, and fusion_NAME for any
other pooling a graph adds, as claims.py does), ``target`` (the guard's row in the simulator),
``lap`` (1-based; complete laps of that guard only), ``mean_error`` (metres: *the* per-lap
error, ``laps.lap_errors``, over the lap's ticks at which the observer has seen the target at
least once; empty if it never has), ``mean_certainty`` (the observer's certainty in its
prediction of that target over the lap, 0-1), ``seen_fraction`` (share of the lap's ticks
at which the target was visible to the observer; for a pooling, to any scout).

``car`` (graphs/car_*.yaml): one row per tracker × tunnel passage (the ground truth's
hidden episodes that start and end inside the run): ``observer`` (the tracker instance),
``passage`` (1-based), ``lap`` (1-based lap the passage starts in), ``hidden_ticks``,
``entry_x``, ``entry_y`` (pixels, where the car went in: which tunnel), ``hidden_path``
(pixels of arc the car drove while hidden), ``mean_error`` (pixels, mean distance of the
prediction from the true car while hidden), ``hindsight_error`` (pixels, the same for
straight-line interpolation known in hindsight: the floor no causal tracker beats), and for
the AttentiveTracker ``certainty_min``, ``certainty_end`` (0-1, over the passage),
``certainty_rises`` (it rises by more than 0.05 from its minimum before the reappearance),
``certainty_only_falls`` (it never rises while the tracker itself holds the car hidden),
``prediction_travel`` (pixels the prediction moved while the tracker considered the car
hidden), ``detection_delay`` (ticks) and ``attention_latency`` (ticks until attention is at
the exit; empty if never).

``branching`` (graphs/branching.yaml): one row per run: ``passages`` (routes drawn at the
fork), ``branch_fraction`` (share of them that took the branch), ``branch_probability``
(EpuckSim's), ``learned_path_p``, ``learned_branch_p`` (summed p of the tracker's learned
outcomes of the disappearance at the fork that reappear on the path / on the branch),
``outcomes_at_fork`` and ``prediction_toward_likelier`` (share of the hidden ticks after that
disappearance, lap 3 on, at which the expected reappearance is the path's).  The learned
associations and the routes drawn are the modules' state, not outputs: they are read from the
run's last checkpoint (the claims run it with ``checkpoint_every`` = its ticks).
"""
from __future__ import annotations

import re

import numpy as np

from . import fig3, occlusion
from .laps import lap_errors, lap_means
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
        lap = laps[:, target]
        for k, (e, c, s) in enumerate(zip(lap_errors(errors[:, col], seen[:, col], lap),
                                          lap_means(certainty[:, col], lap), lap_means(seen[:, col], lap))):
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
    for pooling in poolings_in(rec):
        err = np.asarray(rec[f"{pooling}_error.error"])
        rows += _rows_for(pooling, err, np.asarray(rec[f"{pooling}.certainty"]), seen_any, laps,
                          _targets_of(rec, f"{pooling}_error", err.shape[1]))
    return rows


def poolings_in(rec) -> list[str]:
    """The poolings of the scouts in a recording: ``fusion`` and any ``fusion_NAME`` with a
    recorded ``NAME_error.error`` and ``NAME.certainty`` (claims.py adds two beside fusion)."""
    return natural_sorted(k[: -len("_error.error")] for k in rec if re.fullmatch(r"fusion(_\w+)?_error\.error", k)
                          and f"{k[: -len('_error.error')]}.certainty" in rec)


def car(rec):
    """Per tracker × tunnel passage: hidden ticks, mean error (px), hindsight error (px), ..."""
    needed = ("scene.true_position", "scene.occluded", "scene.lap")
    if any(k not in rec for k in needed) or not trackers_in(rec):
        return None
    truth = np.asarray(rec["scene.true_position"])
    eps = occlusion.episodes(rec["scene.occluded"], truth, rec["scene.lap"])
    # the AttentiveTracker's own columns need its attention and visible (car_uturn.yaml records no visible)
    attentive = fig3.numbers(rec)["episodes"] if {"attentive_tracker.attention", "attentive_tracker.visible"} <= \
        set(rec) else []
    rows = []
    for name in trackers_in(rec):
        pred = np.asarray(rec[f"{name}.prediction"]).reshape(len(truth), -1)[:, :2]
        for i, ep in enumerate(eps):
            path = truth[ep.start - 1: ep.end + 1]
            row = {"observer": name, "passage": i + 1, "lap": ep.lap + 1, "hidden_ticks": ep.end - ep.start,
                   "entry_x": float(ep.entry[0]), "entry_y": float(ep.entry[1]),
                   "hidden_path": float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()),
                   "mean_error": occlusion.hidden_error(pred, truth, ep),
                   "hindsight_error": float(np.linalg.norm(occlusion.hindsight_interpolation(ep) - truth[ep.ticks],
                                                           axis=1).mean())}
            if name == "attentive_tracker" and i < len(attentive):
                a = attentive[i]
                row.update(certainty_min=a["certainty_min"], certainty_end=a["certainty_end"],
                           **_certainty_shape(rec, truth, ep, a["detection_delay_ticks"]),
                           prediction_travel=a["prediction_travel_px"], detection_delay=a["detection_delay_ticks"],
                           attention_latency=a["attention_latency_ticks"])
            rows.append(row)
    return rows


def _certainty_shape(rec, truth, ep, delay) -> dict:
    """Whether the AttentiveTracker's certainty rises before the reappearance, and whether it
    only falls while the tracker itself holds the car hidden (it still sees part of the car for
    the first ticks of the true occlusion, with a noisy localisation certainty)."""
    cert = np.asarray(rec["attentive_tracker.certainty"]).reshape(len(truth), -1)[:, 0]
    vis = np.asarray(rec["attentive_tracker.visible"]).reshape(len(truth), -1)[:, 0] > 0.5
    c = cert[ep.ticks]
    k = int(np.argmin(c))
    t0 = ep.start + delay
    own = cert[t0:ep.end][~vis[t0:ep.end]]
    return {"certainty_rises": bool(k < len(c) - 1 and c[-1] > c[k] + 0.05),
            "certainty_only_falls": bool(np.all(np.diff(own) <= 1e-12))}


BRANCH_VANISH = (-0.14, 0.8)      # where the guard leaves the middle opening's view (graphs/branching.yaml)
BRANCH_Y = 0.71                   # the branch reappears lower (y 0.62) than the path (y 0.8)


def _final_state(rec) -> dict | None:
    """The instances' declared state at the run's last checkpoint (state.json and its arrays,
    read as data: JSON and ``.npy`` members without pickle), or None if the run wrote none."""
    import io
    import json
    import zipfile

    from ikaros_py.runtime import checkpoints
    found = checkpoints(rec.path) if getattr(rec, "path", None) else []
    if not found:
        return None
    with zipfile.ZipFile(found[-1][1]) as z:
        index = json.loads(z.read("state.json"))

        def value(node):
            if isinstance(node, dict) and "array" in node:
                return np.load(io.BytesIO(z.read(f"{node['array']}.npy")), allow_pickle=False)
            if isinstance(node, dict) and "dict" in node:
                return {k: value(v) for k, v in node["dict"]}
            if isinstance(node, dict) and "object" in node:
                return {k: value(v) for k, v in node["state"].items()}
            return node
        return {name: value({"object": "", "state": inst.get("state", {})}) for name, inst in index["instances"].items()}


def branching(rec):
    """One row per run of graphs/branching.yaml: the learned outcomes at the fork (see the doc)."""
    needed = ("sim.positions", "sim.laps", "attentive_tracker.visible", "attentive_tracker.expected_appearance")
    sim = rec.meta.get("params", {}).get("sim", {})
    if any(k not in rec for k in needed) or not (sim.get("branches") or [[]])[0] or not sim.get("branch_probability"):
        return None
    state = _final_state(rec)
    if state is None:
        return None
    params = rec.meta["params"]
    mem = state["attentive_tracker"]["memory"]
    routes = [int(r) for r in state["sim"]["route_log"].get(0, [])]
    p_branch = float(params["sim"]["branch_probability"][0])
    radius = float(params["attentive_tracker"]["matching_radius"])
    used = np.flatnonzero(mem["used"])
    fork = [k for k in used if np.hypot(mem["x"][k] - BRANCH_VANISH[0], mem["y"][k] - BRANCH_VANISH[1]) <= radius
            and mem["successes"][k] >= 2]
    path_p = float(sum(mem["p"][k] for k in fork if mem["y2"][k] > BRANCH_Y))
    branch_p = float(sum(mem["p"][k] for k in fork if mem["y2"][k] <= BRANCH_Y))
    on_path = sorted((k for k in fork if mem["y2"][k] > BRANCH_Y), key=lambda k: (-mem["p"][k], mem["created"][k]))
    # hidden ticks after leaving the view at the fork, lap 3 on: is the expected reappearance the
    # path's (the likelier route's) place?
    vis = np.asarray(rec["attentive_tracker.visible"])[:, 0] > 0.5
    pos = np.asarray(rec["sim.positions"])[:, 0]
    exp = np.asarray(rec["attentive_tracker.expected_appearance"])[:, 0]
    laps = np.asarray(rec["sim.laps"])[:, 0]
    toward = hidden = 0
    t = 1
    while t < len(vis):
        if vis[t - 1] and not vis[t] and np.hypot(*(pos[t - 1] - BRANCH_VANISH)) <= radius and laps[t] >= 2:
            end = t
            while end < len(vis) and not vis[end]:
                end += 1
            if on_path:
                k = on_path[0]
                d = np.hypot(exp[t:end, 0] - mem["x2"][k], exp[t:end, 1] - mem["y2"][k])
                toward += int((d <= radius).sum())
            hidden += end - t
            t = end
        t += 1
    return [{"passages": len(routes), "branch_fraction": float(np.mean(routes)) if routes else None,
             "branch_probability": p_branch, "learned_path_p": path_p, "learned_branch_p": branch_p,
             "outcomes_at_fork": len(fork), "prediction_toward_likelier": toward / hidden if hidden else None}]
