"""Figures 5-9 of the paper, from recordings of graphs/multi_agent.yaml and sweeps of it.

The measure throughout is the per-lap error, defined once in ``ikaros_paper.laps`` (README,
"The per-lap error"): the results table's ``mean_error`` (``ikaros_paper.results.multi_agent``,
one row per run × observer × target × lap), pooled per seed by ``laps.seed_curves``.  A figure of a sweep reads the sweep's
``results.csv``; a figure of one recording makes the same rows from it.  Curves are the mean
over seeds of the per-seed value (itself the mean over the observers and guards the figure
pools); the band is ± 1 standard deviation over seeds.  Laps are 1-based.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from . import results
from .laps import seed_curves
from .signals import single

SCOUT_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink")
scouts_in = results.scouts_in


# -- rows and curves ------------------------------------------------------------------------------
def _is_sweep(rec) -> bool:
    return isinstance(getattr(rec, "meta", None), dict) and "variants" in rec.meta


def rows_of(rec) -> list[dict]:
    """The results rows of a sweep (its results.csv) or of one recording (made from it)."""
    if _is_sweep(rec):
        path = Path(getattr(rec, "path", "")) / "results.csv"
        if path.is_file():
            from ikaros_py.sweep import read_results
            rows = read_results(path)
            if rows and "observer" in rows[0] and "target" in rows[0]:
                return rows
        rows = []                           # an older sweep: make the rows from its recordings
        for variant, seeds in getattr(rec, "runs", {}).items():
            for seed, run in seeds.items():
                rows += [{"variant": variant, "seed": seed, **r} for r in results.multi_agent(run) or []]
        return rows
    rows = results.multi_agent(rec)
    if rows is None:
        raise KeyError("the recording needs sim.laps and scout*.error.error, *.visual_filter.certainties, "
                       "*.attentive_tracker.certainty (see graphs/multi_agent.yaml's record:)")
    return [{"variant": "", "seed": rec.meta.get("seed", 0), **r} for r in rows]


def lap_curve(rows, variant=None, observers=None, targets=None) -> dict:
    """Per-lap mean error over seeds: {"mean": [...], "sd": [...], "seeds": n} (metres).

    Per seed, the curve of ``laps.seed_curves`` (the per-lap error pooled over the chosen
    observers and guards, README "The per-lap error"); only the laps every seed completed
    are kept."""
    per_seed = seed_curves(rows, observers, targets, variant)
    if not per_seed:
        return {"mean": [], "sd": [], "seeds": 0}
    laps = min(len(c) for c in per_seed.values())
    values = np.array([c[:laps] for c in per_seed.values()], dtype=float).reshape(len(per_seed), laps)
    with warnings.catch_warnings():           # a lap no seed saw the target in is NaN: shown as a gap
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(values, axis=0)
        sd = np.nanstd(values, axis=0, ddof=1) if len(values) > 1 else np.zeros(laps)

    def plain(a):
        return [None if np.isnan(x) else round(float(x), 4) for x in a]
    return {"mean": plain(mean), "sd": [0.0 if x is None else x for x in plain(sd)], "seeds": len(values)}


def _observers(rows) -> list[str]:
    return results.natural_sorted({r["observer"] for r in rows if r["observer"] != "fusion"})


def _band_caption(n: int, fewest: int | None = None) -> str:
    """How many seeds a figure's curves average (a partial sweep may have fewer for some)."""
    fewest = n if fewest is None else fewest
    if n <= 1:
        return "one seed"
    return f"mean over {fewest}-{n} seeds, band ± 1 sd" if fewest != n else f"mean over {n} seeds, band ± 1 sd"


def _seed_caption(curves: dict) -> str:
    counts = [c["seeds"] for c in curves.values() if c["seeds"]] or [0]
    return _band_caption(max(counts), min(counts))


def _figure(**kw):
    """A figure of matplotlib's object API: drawing it switches no backend and leaves pyplot's
    state alone (a notebook's inline plots go on working); ``savefig`` renders with Agg."""
    from matplotlib.figure import Figure
    return Figure(**kw)


def _draw_curve(ax, curve, label, **style):
    mean, sd = np.asarray(curve["mean"], dtype=float), np.asarray(curve["sd"], dtype=float)
    laps = np.arange(1, len(mean) + 1)
    line, = ax.plot(laps, mean, marker="o", ms=3, label=label, **style)
    if curve["seeds"] > 1:
        ax.fill_between(laps, mean - sd, mean + sd, color=line.get_color(), alpha=0.15, lw=0)


def _lap_axes(ax, title):
    ax.set_xlabel("lap of the guard (1 = first)")
    ax.set_ylabel("mean prediction error (m)")
    ax.set_title(title, fontsize=9)
    ax.set_ylim(bottom=0)
    ax.xaxis.get_major_locator().set_params(integer=True)


def _lap_figure(curves: dict, styles: dict, out, title: str, legend_title: str | None = None) -> None:
    fig = _figure(figsize=(6.4, 4.2))
    ax = fig.subplots()
    for label, curve in curves.items():
        _draw_curve(ax, curve, label, **styles.get(label, {}))
    _lap_axes(ax, f"{title}\n({_seed_caption(curves)})")
    ax.legend(fontsize=8, title=legend_title, title_fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def _table(curves: dict, key: str) -> dict:
    """A short summary: per curve, lap 1, lap 2 and the last lap as mean ± sd (m)."""
    def cell(c, i):
        if not -len(c["mean"]) <= i < len(c["mean"]):
            return ""
        if c["mean"][i] is None:
            return "-"
        return f"{c['mean'][i]:.3f} ± {c['sd'][i]:.3f}" if c["seeds"] > 1 else f"{c['mean'][i]:.3f}"
    laps = max((len(c["mean"]) for c in curves.values()), default=0)
    return {"columns": [key, "lap 1 (m)", "lap 2 (m)", f"lap {laps} (m)", "seeds"],
            "rows": [[k, cell(c, 0), cell(c, 1), cell(c, -1), c["seeds"]] for k, c in curves.items()]}


def _numbers(curves: dict, key: str) -> dict:
    n = max((c["seeds"] for c in curves.values()), default=0)
    return {"per_lap_error_m": {k: c["mean"] for k, c in curves.items()},
            "per_lap_error_sd_m": {k: c["sd"] for k, c in curves.items()},
            "seeds": n, "band": _seed_caption(curves), "table": _table(curves, key)}


def _require_sweep(rec):
    if not _is_sweep(rec):
        raise ValueError("this figure is drawn from a sweep directory (ikaros-py sweep experiments/...)")


# -- Fig. 6 ---------------------------------------------------------------------------------------
def fig6_numbers(rec) -> dict:
    """Per-lap error of each scout (mean over both guards; over seeds for a sweep): {scout: [m, ...]}."""
    rows = rows_of(rec)
    variant = rows[0]["variant"] if rows else None
    return {s: lap_curve(rows, variant, [s])["mean"] for s in _observers(rows)}


def fig6(rec, out) -> dict:
    """Per-lap prediction error of each scout (paper Fig. 6)."""
    if _is_sweep(rec) and len(rec.meta["variants"]) != 1:
        raise ValueError("fig6 is drawn from one run or a one-variant sweep (experiments/fig6.yaml)")
    rows = rows_of(rec)
    if not rows:
        raise KeyError("no complete lap in the recording: run more ticks")
    variant = rows[0]["variant"]
    curves = {s: lap_curve(rows, variant, [s]) for s in _observers(rows)}
    styles = {s: {"color": SCOUT_COLOURS[i % len(SCOUT_COLOURS)]} for i, s in enumerate(curves)}
    _lap_figure(curves, styles, out, "Fig. 6: prediction of the guards by each scout (both guards)")
    return _numbers(curves, "scout")


# -- Figs 7 and 8 --------------------------------------------------------------------------------
def variant_curves(rec, observers) -> dict:
    rows = rows_of(rec)
    chosen = observers or _observers(rows)
    return {v: lap_curve(rows, v, chosen) for v in rec.meta["variants"] if any(r["variant"] == v for r in rows)}


def _distinct(n: int) -> list:
    import matplotlib
    cmap = matplotlib.colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.9, max(n, 1))]


def fig7(sweep, out) -> dict:
    """Per-lap error of scout1 for each width of its visual field (paper Fig. 7)."""
    _require_sweep(sweep)
    curves = variant_curves(sweep, ["scout1"])
    fovs = {v: sweep.meta["variants"][v].get("scout1.visual_filter.fov") for v in curves}
    labels = {v: (f"{float(f):g}°" if f is not None else v) for v, f in fovs.items()}
    order = sorted(curves, key=lambda v: (fovs[v] is None, float(fovs[v] or 0)))
    colours = _distinct(len(order))
    named = {labels[v]: curves[v] for v in order}
    styles = {labels[v]: {"color": colours[i]} for i, v in enumerate(order)}
    _lap_figure(named, styles, out, "Fig. 7: width of scout 1's visual field", legend_title="field of view")
    return _numbers(named, "field of view")


def opening_widths(obstacles) -> list[float]:
    """Widths (m) of the openings in the wall: the gaps between the rectangles that share the
    wall's y extent (the widest band of rectangles at one y)."""
    rows: dict = {}
    for x0, y0, x1, y1 in obstacles:
        rows.setdefault((round(y0, 6), round(y1, 6)), []).append((x0, x1))
    wall = sorted(max(rows.values(), key=len))
    return [round(b[0] - a[1], 3) for a, b in zip(wall, wall[1:])]


def fig8(sweep, out) -> dict:
    """Per-lap error, mean over the scouts, for each size of the openings (paper Fig. 8)."""
    _require_sweep(sweep)
    curves = variant_curves(sweep, None)
    labels = {}
    for v in curves:
        obstacles = sweep.meta["variants"][v].get("obstacles")
        widths = sorted(set(opening_widths(obstacles))) if obstacles else []
        labels[v] = f"openings {', '.join(f'{w:.2f}' for w in widths)} m wide" if widths else v
    colours = _distinct(len(curves))
    named = {labels[v]: c for v, c in curves.items()}
    styles = {labels[v]: {"color": colours[i]} for i, v in enumerate(curves)}
    _lap_figure(named, styles, out, "Fig. 8: size of the openings in the wall (mean over the 4 scouts)")
    return _numbers(named, "openings")


def variants(sweep, out) -> dict:
    """Per-lap error for each variant of a multi-agent sweep: the mean over the scouts (solid)
    and the pooled prediction (dashed), titled with the spec's description (experiments/moving.yaml,
    capacity.yaml: any sweep of graphs/multi_agent.yaml's kind)."""
    _require_sweep(sweep)
    scouts = variant_curves(sweep, None)
    rows = rows_of(sweep)
    colours = _distinct(len(scouts))
    named, styles = {}, {}
    for i, (v, c) in enumerate(scouts.items()):
        named[f"{v}: scouts"], styles[f"{v}: scouts"] = c, {"color": colours[i]}
        if any(r["observer"] == "fusion" and r["variant"] == v for r in rows):
            named[f"{v}: pooled"] = lap_curve(rows, v, ["fusion"], None)
            styles[f"{v}: pooled"] = {"color": colours[i], "ls": "--"}
    _lap_figure(named, styles, out, str(sweep.meta.get("description") or "per-lap error by variant"))
    return _numbers(named, "variants")


# -- Fig. 9 ---------------------------------------------------------------------------------------
def fig9(rec, out, guard: int = 0) -> dict:
    """The scouts' and the pooled predictions of one guard (paper Fig. 9).

    Left: x(t) of guard ``guard`` predicted by each scout and pooled (one run: the first seed),
    with the true x.  Right: the per-lap error of each scout and of each pooled prediction, the
    mean over seeds with a band of ± 1 sd — the paper's point, cooperating scouts beat each one
    alone, read at a glance.  From one run, or from a sweep whose variants differ in how they pool
    (experiments/fig9.yaml: certainty-weighted mean and most-certain scout).
    """
    sweep = _is_sweep(rec)
    rows = rows_of(rec)
    variants = list(rec.meta["variants"]) if sweep else [""]
    variants = [v for v in variants if any(r["variant"] == v for r in rows)]
    if not variants or not any(r["observer"] == "fusion" for r in rows):
        raise KeyError("the recording needs scout*.attentive_tracker.prediction and fusion.prediction")
    first = variants[0]
    curves = {s: lap_curve(rows, first, [s], [guard]) for s in _observers(rows)}
    for v in variants:
        curves[f"fusion {v}".strip()] = lap_curve(rows, v, ["fusion"], [guard])
    scouts = [k for k in curves if not k.startswith("fusion")]
    styles = {s: {"color": SCOUT_COLOURS[i % len(SCOUT_COLOURS)], "lw": 1} for i, s in enumerate(scouts)}
    dashes = ["-", "--", ":", "-."]
    for i, k in enumerate(k for k in curves if k.startswith("fusion")):
        styles[k] = {"color": "k", "lw": 2.2, "ls": dashes[i % len(dashes)]}

    runs = {v: r for v, r in rec.items()} if sweep else {"": rec}
    traces = [(v, runs[v]) for v in variants if v in runs]
    panels = (len(scouts) + len(traces)) if traces else 0
    fig = _figure(figsize=(13, max(4.5, 1.35 * panels)))
    grid = fig.add_gridspec(max(panels, 1), 2, width_ratios=(1.6, 1))
    if traces:
        one = traces[0][1]
        truth = np.asarray(one["sim.positions"])[:, guard]
        t = np.arange(len(truth)) * float(one.meta.get("tick_duration", 1.0))
        series = [(s, np.asarray(one[f"{s}.attentive_tracker.prediction"])[:, guard], styles[s]["color"])
                  for s in scouts]
        series += [(f"fusion {v}".strip(), np.asarray(r["fusion.prediction"])[:, guard], "k") for v, r in traces]
        ax = None
        for i, (name, pred, colour) in enumerate(series):
            ax = fig.add_subplot(grid[i, 0], sharex=ax)
            ax.plot(t, truth[:, 0], color="0.6", lw=1, ls="--")
            ax.plot(t, pred[:, 0], color=colour, lw=1)
            ax.set_ylabel(f"{name}\nx (m)", fontsize=7)
            ax.tick_params(labelsize=7, labelbottom=i == len(series) - 1)
        ax.set_xlabel(f"time (s); dashed: true x of guard {guard}; seed {one.meta.get('seed', 0)}", fontsize=8)
    ax = fig.add_subplot(grid[:, 1] if traces else grid[0, :])
    for k, c in curves.items():
        _draw_curve(ax, c, k, **styles[k])
    _lap_axes(ax, f"per-lap error of guard {guard} ({_seed_caption(curves)})")
    ax.legend(fontsize=8)
    fig.suptitle(f"Fig. 9: predictions of guard {guard} by each scout and pooled", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    numbers = _numbers(curves, "observer")
    later = {k: float(np.mean([x for x in c["mean"][1:] if x is not None] or [np.nan])) for k, c in curves.items()}
    numbers["mean_error_from_lap_2_m"] = {k: round(v, 4) for k, v in later.items()}
    numbers["table"]["columns"].append("laps 2+ (m)")
    for row in numbers["table"]["rows"]:
        row.append(f"{later[row[0]]:.3f}")
    return numbers


# -- Fig. 5 ---------------------------------------------------------------------------------------
def fig5(rec, out, tick: int | None = None) -> dict:
    """The arena (paper Fig. 5) at one tick: guards, scouts, visual fields, head directions.

    ``tick`` (``plot fig5 RUN --tick N``) picks the moment, default the last.  Obstacles, the
    guards and their paths, each scout in its own colour with its visual field and head
    direction; world frame, metres."""
    rec = single(rec)
    from matplotlib.patches import Polygon, Rectangle
    positions = np.asarray(rec["sim.positions"])
    last = len(positions) - 1
    tick = last if tick is None else int(tick)
    if not 0 <= tick <= last:
        raise ValueError(f"--tick {tick} is outside the recording (ticks 0..{last})")
    params = rec.meta.get("params", {})
    obstacles = next((p["obstacles"] for name, p in params.items()
                      if name.endswith("visual_filter") and "obstacles" in p), [])
    scouts = scouts_in(rec)
    moving = [r for r in range(positions.shape[1]) if np.ptp(positions[:, r, 0]) + np.ptp(positions[:, r, 1]) > 1e-6]
    still = [r for r in range(positions.shape[1]) if r not in moving]
    fig = _figure(figsize=(6.4, 6.4))
    ax = fig.subplots()
    for x0, y0, x1, y1 in obstacles:
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.35", zorder=3))
    for i, r in enumerate(moving):
        ax.plot(positions[:, r, 0], positions[:, r, 1], color="0.55", lw=0.6, alpha=0.6,
                label="guards' path" if i == 0 else None)
        ax.plot(*positions[tick, r], "o", color="k", ms=9, label="guard" if i == 0 else None)
        ax.annotate(f"guard {r}", positions[tick, r], fontsize=7, xytext=(6, 4), textcoords="offset points")
    for i, r in enumerate(still):
        name = scouts[i] if i < len(scouts) else f"robot {r}"
        colour = SCOUT_COLOURS[i % len(SCOUT_COLOURS)]
        field = f"{name}.visual_filter.field"
        if field in rec:
            ax.add_patch(Polygon(np.asarray(rec[field])[tick], closed=True, alpha=0.18, color=colour))
        x, y = positions[tick, r]
        ax.plot(x, y, "s", color=colour, ms=8, label=name)
        head = f"{name}.head.direction"
        if head in rec:
            angle = float(np.asarray(rec[head])[tick].reshape(-1)[0])
            ax.annotate("", xy=(x + 0.22 * np.cos(angle), y + 0.22 * np.sin(angle)), xytext=(x, y),
                        arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.6})
    ax.set_xlim(-1.05, 1.05)
    ax.set_ylim(-1.05, 1.05)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize=7, loc="lower left")
    seconds = tick * float(rec.meta.get("tick_duration", 1.0))
    ax.set_title(f"Fig. 5: the arena at tick {tick} (t = {seconds:.1f} s)\ngrey: obstacles; shaded: each "
                 "scout's visual field; arrow: its head direction", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    return {"tick": int(tick), "obstacles": obstacles, "guards": moving, "scouts": still}
