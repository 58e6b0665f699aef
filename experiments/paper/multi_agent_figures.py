"""Figures 6-9 of the paper, from recordings of graphs/multi_agent.yaml (and sweeps of it).

The measure throughout is the paper's: the mean distance (metres, world frame) between a
scout's predicted and the true guard position over each lap of the guards, averaged over
both guards.  A lap of guard g is the stretch of ticks during which ``sim.laps[:, g]`` holds
one value; only complete laps count.
"""
from __future__ import annotations

import re

import numpy as np

from .signals import single


def per_lap_error(error: np.ndarray, laps: np.ndarray, targets=None) -> np.ndarray:
    """Mean error per complete lap, averaged over targets: shape (complete laps,).

    ``error`` (ticks, n) is the per-target error; ``laps`` (ticks, N) the simulator's lap
    counters; ``targets`` the rows of ``laps`` that the error columns belong to.
    """
    error = np.asarray(error).reshape(len(error), -1)
    laps = np.asarray(laps).reshape(len(laps), -1)
    targets = list(range(error.shape[1])) if targets is None else list(targets)
    per_target = []
    for col, row in enumerate(targets):
        lap = laps[:, row].astype(int)
        complete = int(lap.max())           # the last lap is still running
        per_target.append([error[lap == k, col].mean() for k in range(complete)])
    n = min(len(p) for p in per_target)
    return np.mean([p[:n] for p in per_target], axis=0) if n else np.zeros(0)


def scouts_in(rec) -> list[str]:
    names = [k[: -len(".error.error")] for k in rec if re.fullmatch(r".+\.error\.error", k)]
    return sorted(names, key=lambda s: [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", s)])


def _setup():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _lap_axes(ax, title):
    ax.set_xlabel("lap")
    ax.set_ylabel("mean prediction error (m)")
    ax.set_title(title, fontsize=9)
    ax.set_ylim(bottom=0)


def fig6_numbers(rec) -> dict:
    laps = rec["sim.laps"]
    return {s: per_lap_error(rec[f"{s}.error.error"], laps).round(4).tolist() for s in scouts_in(rec)}


def fig6(rec, out) -> dict:
    """Per-lap prediction error of each scout (paper Fig. 6)."""
    result = fig6_numbers(single(rec))
    if not result:
        raise KeyError("no scout*.error.error in the recording (record it: see graphs/multi_agent.yaml)")
    _lap_curves(result, out, "Fig. 6: prediction of the guards, per scout", monochrome=False)
    return {"per_lap_error_m": result}


def _lap_curves(curves: dict, out, title: str, monochrome: bool) -> None:
    """One line per entry over laps 1, 2, ...; black with line styles (as the paper's Figs 7-8)
    or in colour (Fig. 6)."""
    plt = _setup()
    fig, ax = plt.subplots(figsize=(6, 4))
    styles = ["-", "--", ":", "-.", (0, (1, 3)), (0, (5, 1))]
    for i, (label, values) in enumerate(curves.items()):
        style = {"ls": styles[i % len(styles)], "color": "k", "ms": 3} if monochrome else {}
        ax.plot(np.arange(1, len(values) + 1), values, marker="o", label=label, **style)
    _lap_axes(ax, title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _sweep_curves(sweep, scouts) -> dict:
    curves = {}
    for variant, rec in sweep.items():
        names = scouts_in(rec) if scouts is None else scouts
        per = [per_lap_error(rec[f"{s}.error.error"], rec["sim.laps"]) for s in names]
        n = min(len(p) for p in per)
        curves[variant] = np.mean([p[:n] for p in per], axis=0).round(4).tolist()
    return curves


def _sweep_figure(sweep, out, scouts, title) -> dict:
    if not hasattr(sweep, "meta") or "variants" not in sweep.meta:
        raise ValueError("this figure is drawn from a sweep directory (ikaros-py sweep experiments/...)")
    curves = _sweep_curves(sweep, scouts)
    _lap_curves(curves, out, title, monochrome=True)
    return {"per_lap_error_m": curves}


def fig7(sweep, out) -> dict:
    """Per-lap error of scout1 for each width of its visual field (paper Fig. 7)."""
    return _sweep_figure(sweep, out, ["scout1"], "Fig. 7: width of the visual field (scout 1)")


def fig8(sweep, out) -> dict:
    """Per-lap error, mean over the scouts, for each size of the openings (paper Fig. 8)."""
    return _sweep_figure(sweep, out, None, "Fig. 8: size of the openings (mean over scouts)")


def fig9(rec, out, guard: int = 0) -> dict:
    """The scouts' predictions of one guard and their pooled prediction (paper Fig. 9).

    From one run, or from a sweep whose variants differ in how they pool
    (experiments/fig9.yaml: certainty-weighted mean and most-certain scout): the scouts'
    panels come from the first variant, then one pooled panel per variant.
    """
    runs = dict(rec) if isinstance(getattr(rec, "meta", None), dict) and "variants" in rec.meta else {"": rec}
    first = next(iter(runs.values()))
    scouts = scouts_in(first)
    if not scouts or any("fusion.prediction" not in r for r in runs.values()):
        raise KeyError("the recording needs scout*.attentive_tracker.prediction and fusion.prediction")
    truth = np.asarray(first["sim.positions"])[:, guard]
    laps = first["sim.laps"]
    t = np.arange(len(truth)) * float(first.meta.get("tick_duration", 1.0))
    panels = [(name, np.asarray(first[f"{name}.attentive_tracker.prediction"])[:, guard]) for name in scouts]
    panels += [(f"fusion {variant}".strip(), np.asarray(r["fusion.prediction"])[:, guard]) for variant, r in runs.items()]
    plt = _setup()
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 1.6 * len(panels)), sharex=True)
    numbers = {}
    for ax, (name, pred) in zip(axes, panels):
        err = np.linalg.norm(pred - truth, axis=1)
        numbers[name] = per_lap_error(err[:, None], laps, [guard]).round(4).tolist()
        ax.plot(t, truth[:, 0], color="0.6", lw=1, ls="--")
        ax.plot(t, pred[:, 0], color="k", lw=1)
        ax.set_ylabel(f"{name}\nx (m)", fontsize=7)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"Fig. 9: predictions of guard {guard} (dashed: true x)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    later = {n: float(np.mean(v[1:])) if len(v) > 1 else float("nan") for n, v in numbers.items()}
    return {"per_lap_error_m": numbers, "mean_error_from_lap_2_m": later}


def fig5(rec, out, tick: int | None = None) -> dict:
    """The arena (paper Fig. 5): obstacles, the guards' paths, the scouts and their visual
    fields at one tick (default: the last), world frame in metres."""
    rec = single(rec)
    plt = _setup()
    from matplotlib.patches import Polygon, Rectangle
    positions = np.asarray(rec["sim.positions"])
    tick = len(positions) - 1 if tick is None else tick
    params = rec.meta.get("params", {})
    obstacles = next((p["obstacles"] for name, p in params.items()
                      if name.endswith("visual_filter") and "obstacles" in p), [])
    scouts = scouts_in(rec)
    fig, ax = plt.subplots(figsize=(6, 6))
    for x0, y0, x1, y1 in obstacles:
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.35"))
    for name in scouts:
        key = f"{name}.visual_filter.field"
        if key in rec:
            ax.add_patch(Polygon(np.asarray(rec[key])[tick], closed=True, alpha=0.15, color="tab:blue"))
    moving = [r for r in range(positions.shape[1]) if np.ptp(positions[:, r, 0]) + np.ptp(positions[:, r, 1]) > 1e-6]
    still = [r for r in range(positions.shape[1]) if r not in moving]
    for r in moving:
        ax.plot(positions[:, r, 0], positions[:, r, 1], color="tab:red", lw=0.6, alpha=0.5)
        ax.plot(*positions[tick, r], "o", color="tab:red", ms=8)
    for i, r in enumerate(still):
        ax.plot(*positions[tick, r], "s", color="tab:blue", ms=8)
        ax.annotate(scouts[i] if i < len(scouts) else f"robot {r}", positions[tick, r], fontsize=8,
                    xytext=(5, -12), textcoords="offset points")
    ax.set_xlim(-1.05, 1.05)
    ax.set_ylim(-1.05, 1.05)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"Fig. 5: the arena at t = {tick * float(rec.meta.get('tick_duration', 1.0)):.1f} s "
                 "(red: guards, blue: scouts and their visual fields)", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return {"tick": int(tick), "obstacles": obstacles, "guards": moving, "scouts": still}
