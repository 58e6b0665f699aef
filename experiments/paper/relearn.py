"""Learn, then change the world: what a trained scout carries into a new run.

Scouts of graphs/multi_agent.yaml learn for ``train_ticks`` (ten laps of the guards); their
trackers' state (``--load-only '*.attentive_tracker'``: the event memory and the working
memory, nothing of the world) is then carried into a new run with another seed:

(a) the same arena: the first-lap error of the trained scouts against a fresh start;
(b) one opening of the wall moved (``moved_obstacles``): how many laps until the error is
    back at its plateau (the fresh run's mean of laps 5-10 in the changed arena, within
    ``plateau_margin``), trained against fresh; and what became of the associations whose
    outcome the move took away (their counts only grow: p = successes / trials falls only as
    fast as failed trials pile up on top of the successes of ten laps).

    python -m ikaros_paper.relearn experiments/relearn.yaml -o runs/relearn.md
    python -m ikaros_paper.relearn experiments/relearn.yaml --forget 0.9 --out runs/relearn_f09

``--forget F`` gives every scout's tracker the forgetting rule (AttentiveTracker ``forget``).
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

from .laps import seed_curves
from .results import multi_agent

SCOUTS = ("scout1", "scout2", "scout3", "scout4")
# what the per-lap error needs (ikaros_paper.results.multi_agent)
RECORDED = ["sim.laps", "*.error.error", "*.visual_filter.certainties", "*.attentive_tracker.certainty"]
SPECS = {"relearn.yaml"}      # the specs in experiments/ this module reads (not sweep specs)
KEYS = {"graph": str, "seeds": int, "seed_offset": int, "train_ticks": int, "first_lap_ticks": int,
        "moved_ticks": int, "plateau_margin": float, "moved_obstacles": list}


def load_spec(path) -> dict:
    """The experiment's spec, checked (every key, its type; the graph relative to the spec)."""
    from ikaros_py import GraphError
    from ikaros_py.builtins import resolve
    path = resolve(str(path), "experiments")          # a path, or a built-in name: relearn
    try:
        spec = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise GraphError(f"cannot read the spec: {exc}", str(path)) from None
    if not isinstance(spec, dict) or set(spec) != set(KEYS):
        raise GraphError(f"the spec needs exactly the keys {sorted(KEYS)}", str(path))
    for key, kind in KEYS.items():
        ok = isinstance(spec[key], kind) and not isinstance(spec[key], bool) or \
            (kind is float and isinstance(spec[key], int) and not isinstance(spec[key], bool))
        if not ok or (kind is int and spec[key] < 1 and key != "seed_offset"):
            raise GraphError(f"'{key}' must be a {'positive ' if kind is int else ''}{kind.__name__}, got "
                             f"{spec[key]!r}", str(path))
    spec["graph"] = str((Path(path).parent / spec["graph"]).resolve())     # as a sweep spec's
    return spec


def _graph(spec, moved: bool):
    from ikaros_py import load_graph
    overrides = {"obstacles": json.dumps(spec["moved_obstacles"])} if moved else {}
    if spec.get("forget", 1.0) != 1.0:        # --forget: every scout's tracker, in training and test
        overrides.update({f"{s}.attentive_tracker.forget": str(spec["forget"]) for s in SCOUTS})
    return load_graph(spec["graph"], overrides=overrides)


def _scout_curve(rt, rec_dir) -> list[float]:
    """The per-lap error (laps.py, README "The per-lap error") pooled over the four scouts and
    both guards, as Fig. 8 pools it."""
    from ikaros_py import load_recording
    return seed_curves(multi_agent(load_recording(rec_dir)), SCOUTS)[0]


def _memories(rt) -> list[dict]:
    """Copies of each scout's association table (what ``_stale`` compares)."""
    out = []
    for s in SCOUTS:
        mem = rt.built.modules[f"{s}.attentive_tracker"].memory
        out.append({k: getattr(mem, k).copy() for k in ("used", "created", "trials", "successes", "count", "p")})
        out[-1]["forget"] = mem.forget
    return out


def _stale(before: list[dict], after: list[dict]) -> dict:
    """The learned associations that only failed in the new run (no success, p lower):
    the outcomes the world no longer has.  Their number (summed over the scouts), the failed
    trials they took, and their mean p when loaded and at the end."""
    n = failed = 0
    p0, p1 = [], []
    for b, a in zip(before, after):
        same = b["used"] & a["used"] & (b["created"] == a["created"])     # the same entry, not a reused slot
        # count grows with successes only; with no success, each failure lowers p
        gone = same & (a["count"] == b["count"]) & (a["p"] < b["p"])
        n += int(gone.sum())
        if a["forget"] == 1.0:
            failed += int((a["trials"] - b["trials"])[gone].sum())
        else:                                  # each failure multiplied successes by forget
            failed += int(np.round(np.log(a["successes"][gone] / b["successes"][gone]) / np.log(a["forget"])).sum())
        p0 += b["p"][gone].tolist()
        p1 += a["p"][gone].tolist()
    nan = float("nan")
    return {"n": n, "failed": failed, "p_before": float(np.mean(p0)) if p0 else nan,
            "p_after": float(np.mean(p1)) if p1 else nan}


def train(job) -> str:
    from ikaros_py import Runtime
    spec, seed, out = job
    rt = Runtime(_graph(spec, False), seed=seed)
    rt.run(spec["train_ticks"])
    path = Path(out) / f"trained_seed{seed}.npz"
    rt.save_state(path)
    rt.close()
    return str(path)


def test(job) -> dict:
    from ikaros_py import Runtime
    spec, seed, out, moved, state, ticks = job
    rt = Runtime(_graph(spec, moved), seed=seed + spec["seed_offset"])
    before = None
    if state:
        rt.load_state(state, only=["*.attentive_tracker"])
        before = _memories(rt)
    rec = Path(out) / f"{'moved' if moved else 'same'}_{'trained' if state else 'fresh'}_seed{seed}"
    rt.run(ticks, record=rec, signals=RECORDED)
    result = {"seed": seed, "moved": moved, "trained": bool(state), "per_lap": _scout_curve(rt, rec),
              "stale": None if before is None else _stale(before, _memories(rt))}
    rt.close()
    return result


def run(spec: dict, out: Path, workers: int = 2) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(spec["seeds"]))
    with ProcessPoolExecutor(workers) as pool:
        states = dict(zip(seeds, pool.map(train, [(spec, s, str(out)) for s in seeds])))
        jobs = [(spec, s, str(out), False, states[s], spec["first_lap_ticks"]) for s in seeds]
        jobs += [(spec, s, str(out), False, None, spec["first_lap_ticks"]) for s in seeds]
        jobs += [(spec, s, str(out), True, states[s], spec["moved_ticks"]) for s in seeds]
        jobs += [(spec, s, str(out), True, None, spec["moved_ticks"]) for s in seeds]
        return list(pool.map(test, jobs))


def _ms(v) -> str:
    v = np.asarray(v, float)
    return f"{np.nanmean(v):.3f} ± {np.nanstd(v):.3f}"


def _reached(laps) -> str:
    return f"{int(np.sum(~np.isnan(np.asarray(laps, float))))}/{len(laps)} seeds"


def _laps_to_plateau(curve, plateau, margin) -> int | None:
    for k, e in enumerate(curve):
        if e <= plateau * (1.0 + margin):
            return k + 1
    return None


def report(spec: dict, results: list[dict]) -> str:
    def pick(moved, trained):
        return sorted((r for r in results if r["moved"] == moved and r["trained"] == trained), key=lambda r: r["seed"])
    same_t, same_f, moved_t, moved_f = pick(False, True), pick(False, False), pick(True, True), pick(True, False)
    first_t = [r["per_lap"][0] for r in same_t]
    first_f = [r["per_lap"][0] for r in same_f]
    margin = spec["plateau_margin"]
    rows, laps_t, laps_f = [], [], []
    for t, f in zip(moved_t, moved_f):
        plateau = float(np.mean(f["per_lap"][4:10]))
        lt, lf = _laps_to_plateau(t["per_lap"], plateau, margin), _laps_to_plateau(f["per_lap"], plateau, margin)
        laps_t.append(np.nan if lt is None else lt)
        laps_f.append(np.nan if lf is None else lf)
        rows.append((t["seed"], plateau, lt, lf))
    n = min(len(r["per_lap"]) for r in moved_t + moved_f)
    curve_t = np.mean([r["per_lap"][:n] for r in moved_t], axis=0)
    curve_f = np.mean([r["per_lap"][:n] for r in moved_f], axis=0)
    st_moved = [r["stale"] for r in moved_t]
    st_same = [r["stale"] for r in same_t]
    better = sum(a < b for a, b in zip(first_t, first_f))
    worse_late = sum(np.mean(t["per_lap"][4:10]) > np.mean(f["per_lap"][4:10]) for t, f in zip(moved_t, moved_f))
    lines = [
        "## Learn, then change the world", "",
        f"Made by `python -m ikaros_paper.relearn experiments/relearn.yaml`: {spec['seeds']} seeds; scouts trained "
        f"for {spec['train_ticks']} ticks (ten laps), their trackers' state carried into a new run with the seed "
        f"+ {spec['seed_offset']} (`--load-only '*.attentive_tracker'`); AttentiveTracker forget = "
        f"{spec.get('forget', 1.0)} (training and test); error = the per-lap error (README, \"The per-lap "
        "error\"), mean over the four scouts and both guards (m). Mean ± sd over seeds.", "",
        "| measure | trained | fresh |", "|---|---|---|",
        f"| (a) same arena, first-lap error | {_ms(first_t)} m | {_ms(first_f)} m |",
        f"| (b) moved opening, first-lap error | {_ms([r['per_lap'][0] for r in moved_t])} m | "
        f"{_ms([r['per_lap'][0] for r in moved_f])} m |",
        f"| (b) laps until within {margin:.0%} of the plateau (fresh laps 5-10 in the moved arena), of the seeds "
        f"that get there | {_ms(laps_t)} ({_reached(laps_t)}) | {_ms(laps_f)} ({_reached(laps_f)}) |",
        f"| (b) laps 5-10 | {_ms([np.mean(r['per_lap'][4:10]) for r in moved_t])} m | "
        f"{_ms([np.mean(r['per_lap'][4:10]) for r in moved_f])} m |", "",
        f"(a) trained scouts start with a lower first-lap error in {better}/{len(first_t)} seeds. (b) in the moved "
        f"arena their laps 5-10 error is higher than a fresh start's in {worse_late}/{len(moved_t)} seeds: what "
        "was learned at the old opening keeps being predicted.", "",
        "Per-lap error in the moved arena (m, mean over seeds):", "",
        "| | " + " | ".join(f"lap {k + 1}" for k in range(n)) + " |",
        "|---|" + "---|" * n,
        "| trained | " + " | ".join(f"{v:.3f}" for v in curve_t) + " |",
        "| fresh | " + " | ".join(f"{v:.3f}" for v in curve_f) + " |", "",
        "What the only-growing counts do: an association learned in the first arena whose outcome the moved "
        "opening took away (it gains failed trials in the new run and no success), summed over the four "
        f"scouts: {_ms([x['n'] for x in st_moved])} such associations per seed in the moved arena "
        f"({_ms([x['n'] for x in st_same])} in the same arena), taking {_ms([x['failed'] for x in st_moved])} "
        f"failed trials in {spec['moved_ticks']} ticks; their p fell from {_ms([x['p_before'] for x in st_moved])} "
        f"to {_ms([x['p_after'] for x in st_moved])}. " + (
            "p = successes / trials counts every trial since the training began, so a lost outcome's p falls "
            "as s / (t + f) with f failures: the longer it was trained, the slower; while it is at least "
            "probable_fraction (0.5) of the best pending p it is still among the outcomes predicted."
            if spec.get("forget", 1.0) == 1.0 else
            f"With forget = {spec['forget']} each resolved trial first multiplies the counts by it, so after f "
            f"failures p = s·{spec['forget']}^f / t_f: a lost outcome fades whatever its training."), "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec")
    ap.add_argument("--out", default="runs/relearn", help="work directory (states, recordings)")
    ap.add_argument("-o", "--output", help="markdown file (default: stdout)")
    ap.add_argument("--workers", type=int, default=2, help="processes running the seeds")
    ap.add_argument("--forget", type=float, default=1.0,
                    help="every scout's AttentiveTracker forget (per resolved trial; 1: none, the default)")
    ap.add_argument("--report-only", action="store_true", help="only remake the report from OUT/results.json")
    args = ap.parse_args(argv)
    spec = load_spec(args.spec)
    if not 0.0 < args.forget <= 1.0:
        sys.stderr.write(f"--forget: must be in (0, 1], got {args.forget}\n")
        return 2
    spec["forget"] = args.forget
    if args.report_only:
        results = json.loads((Path(args.out) / "results.json").read_text())
    else:
        results = run(spec, Path(args.out), args.workers)
        (Path(args.out) / "results.json").write_text(json.dumps(results, indent=1))
    text = report(spec, results)
    if args.output:
        Path(args.output).write_text(text + "\n")
    else:
        sys.stdout.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
