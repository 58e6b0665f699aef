"""Learn, then change the world: what a trained scout carries into a new run.

Scouts of graphs/multi_agent.yaml learn for ``train_ticks`` (ten laps of the guards); their
trackers' state (``load_state`` with ``only: ['*.attentive_tracker']``: the event memory and
the working memory, nothing of the world) is then carried into a new run with another seed:

(a) the same arena: the first-lap error of the trained scouts against a fresh start;
(b) one opening of the wall moved (``moved_obstacles``): how many laps until the error is
    back at its plateau (the fresh run's mean of laps 5-10 in the changed arena, within
    ``plateau_margin``), trained against fresh; and what became of the associations whose
    outcome the move took away (their counts only grow: p = successes / trials falls only as
    fast as failed trials pile up on top of the successes of ten laps).

Five sweeps (``ikaros_py.sweep.run_sweep``, results function ``multi_agent``) into OUT:
``train`` (seeds 0..n-1, ``train_ticks``, each run keeping its final state: ``save_state``),
``same_trained`` and ``same_fresh`` (``first_lap_ticks``), ``moved_trained`` and ``moved_fresh``
(``moved_ticks``, the moved obstacles), the test sweeps at seed + ``seed_offset``, the trained
ones starting from ``OUT/train/relearn/seed{index}``; the test runs keep their final states too
(what ``_stale`` compares).  The report is made from the sweeps' results.csv and state files.

    python -m ikaros_paper.relearn experiments/relearn.yaml -o runs/relearn.md
    python -m ikaros_paper.relearn experiments/relearn.yaml --forget 0.9 --out runs/relearn_f09

``--forget F`` gives every scout's tracker the forgetting rule (AttentiveTracker ``forget``).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import yaml

from .laps import seed_curves

SCOUTS = ("scout1", "scout2", "scout3", "scout4")
TRACKERS = [f"{s}.attentive_tracker" for s in SCOUTS]      # what _stale reads from a state file
# what the per-lap error needs (ikaros_paper.results.multi_agent)
RECORDED = ["sim.laps", "*.error.error", "*.visual_filter.certainties", "*.attentive_tracker.certainty"]
SPECS = {"relearn.yaml"}      # the specs in experiments/ this module reads (not sweep specs)
KEYS = {"graph": str, "seeds": int, "seed_offset": int, "train_ticks": int, "first_lap_ticks": int,
        "moved_ticks": int, "plateau_margin": float, "moved_obstacles": list}
VARIANT = "relearn"           # every sweep's one variant: OUT/<sweep>/relearn/seed<k>/
# (sweep, moved arena, trained): the four test sweeps
TESTS = (("same_trained", False, True), ("same_fresh", False, False),
         ("moved_trained", True, True), ("moved_fresh", True, False))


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
        if not ok or (kind is int and spec[key] < (0 if key == "seed_offset" else 1)):
            what = "non-negative " if key == "seed_offset" else "positive " if kind is int else ""
            raise GraphError(f"'{key}' must be a {what}{kind.__name__}, got {spec[key]!r}", str(path))
    spec["graph"] = str((Path(path).parent / spec["graph"]).resolve())     # as a sweep spec's
    spec["path"] = str(Path(path).resolve())
    return spec


def _overrides(spec, moved: bool) -> dict:
    """The graph's overrides (YAML text, as ``--set`` takes them) in the trained or the moved arena."""
    overrides = {"obstacles": json.dumps(spec["moved_obstacles"])} if moved else {}
    if spec.get("forget", 1.0) != 1.0:        # --forget: every scout's tracker, in training and test
        overrides.update({f"{s}.attentive_tracker.forget": str(spec["forget"]) for s in SCOUTS})
    return overrides


def sweeps(spec: dict, out: Path) -> dict:
    """The five sweep specs (dicts built here, checked by run_sweep), by name, in running order."""
    seeds = list(range(spec["seeds"]))

    def one(description, moved, ticks, seeds, load=None):
        return {"spec": spec["path"], "description": f"relearn: {description}", "graph": spec["graph"],
                "ticks": ticks, "seeds": seeds, "signals": RECORDED, "figure": None, "results": "multi_agent",
                "variants": {VARIANT: _overrides(spec, moved)}, "lines": {VARIANT: {}}, "save_state": True,
                "load_state": load}

    where = str((out / "train").resolve()).replace("{", "{{").replace("}", "}}")     # braces in OUT: literal
    trained = {"file": where + "/{variant}/seed{index}", "only": ["*.attentive_tracker"]}
    test_seeds = [s + spec["seed_offset"] for s in seeds]
    out_sweeps = {"train": one("the scouts learn", False, spec["train_ticks"], seeds)}
    for name, moved, is_trained in TESTS:
        ticks = spec["moved_ticks"] if moved else spec["first_lap_ticks"]
        what = f"{'trained' if is_trained else 'fresh'} scouts in the {'moved' if moved else 'same'} arena"
        out_sweeps[name] = one(what, moved, ticks, test_seeds, trained if is_trained else None)
    return out_sweeps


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


def _tables(graph, seed, path) -> list[dict]:
    """The scouts' association tables in the state file ``path``, read through the kernel: a
    Runtime of the test graph loading only the scouts' trackers from it."""
    from ikaros_py import Runtime
    rt = Runtime(graph, seed=seed)
    try:
        rt.load_state(path, only=TRACKERS)
        return _memories(rt)
    finally:
        rt.close()


def collect(spec: dict, out: Path) -> list[dict]:
    """The measures of every test run complete in the four test sweeps under ``out`` (their
    results.csv rows and state files): per test sweep and training seed, its per-lap error
    (laps.seed_curves over the four scouts and both guards, as Fig. 8 pools them) and, for the
    trained runs, ``_stale`` between the trained state and the run's final state."""
    from ikaros_py import GraphError, load_graph
    from ikaros_py.sweep import is_sweep, load_sweep, newest_state, read_results
    results = []
    for name, moved, trained in TESTS:
        folder = out / name
        if not (is_sweep(folder) and (folder / "results.csv").is_file()):
            raise GraphError(f"no relearn sweep '{name}' here (run without --report-only first)", str(folder))
        index = load_sweep(folder).meta
        if index.get("variants", {}).get(VARIANT) != _overrides(spec, moved):      # e.g. another --forget
            raise GraphError(f"the sweep '{name}' here ran with the overrides {index.get('variants')}, not "
                             f"{ {VARIANT: _overrides(spec, moved)} } (another --forget?)", str(folder / "sweep.json"))
        curves = seed_curves(read_results(folder), SCOUTS, variant=VARIANT)
        graph = load_graph(spec["graph"], overrides=_overrides(spec, moved)) if trained else None
        for seed in sorted(curves):
            result = {"seed": seed - spec["seed_offset"], "moved": moved, "trained": trained,
                      "per_lap": curves[seed], "stale": None}
            if trained:
                run_id = f"{VARIANT}/seed{seed}"
                start = index.get("state_files", {}).get(run_id, {}).get("path")
                end = newest_state(folder / run_id)
                if start is None or end is None:
                    raise GraphError(f"run '{run_id}' has no trained state or no final state", str(folder))
                result["stale"] = _stale(_tables(graph, seed, start), _tables(graph, seed, end))
            results.append(result)
    return results


def run(spec: dict, out: Path, workers: int = 2, resume: bool = False, progress: bool = True) -> list[str]:
    """The five sweeps, one after the other; returns one line per run that did not complete (a
    failed training run stops there: the trained sweeps need every state)."""
    from ikaros_py.sweep import run_sweep, runs_of
    out.mkdir(parents=True, exist_ok=True)
    failed = []
    for name, sweep in sweeps(spec, out).items():
        if progress:
            print(f"relearn: sweep {name}: {len(runs_of(sweep))} runs into {out / name}", file=sys.stderr, flush=True)
        index = run_sweep(sweep, out / name, workers=workers, resume=resume, progress=progress)
        failed += [f"{name}/{run_id}: {status.get('status')}: {status.get('error', '')}"
                   for run_id, status in index["runs"].items() if status.get("status") != "complete"]
        if failed and name == "train":
            break
    return failed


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
    from ikaros_py import GraphError, RunError, Stopped
    ap = argparse.ArgumentParser(prog="python -m ikaros_paper.relearn", description=__doc__.splitlines()[0])
    ap.add_argument("spec", help="the experiment's spec, e.g. experiments/relearn.yaml (or its built-in name: relearn)")
    ap.add_argument("--out", default="runs/relearn",
                    help="directory of the five sweeps (OUT/<sweep>/: recordings with their states, sweep.json, "
                         "results.csv)")
    ap.add_argument("-o", "--output", help="markdown file (default: stdout)")
    ap.add_argument("--workers", type=int, default=2, help="processes running the seeds")
    ap.add_argument("--forget", type=float, default=1.0,
                    help="every scout's AttentiveTracker forget (per resolved trial; 1: none, the default)")
    ap.add_argument("--report-only", action="store_true",
                    help="only remake the report from the sweeps in OUT (their results.csv and states)")
    ap.add_argument("--resume", action="store_true",
                    help="keep the runs the sweeps in OUT completed (the same spec); run only the rest")
    args = ap.parse_args(argv)
    if not 0.0 < args.forget <= 1.0:
        sys.stderr.write(f"--forget: must be in (0, 1], got {args.forget}\n")
        return 2
    if args.workers < 1:
        sys.stderr.write(f"--workers: must be at least 1, got {args.workers}\n")
        return 2
    out = Path(args.out)
    try:
        spec = load_spec(args.spec)
        spec["forget"] = args.forget
        if not args.report_only:
            failed = run(spec, out, args.workers, resume=args.resume)
            if failed:
                print(f"{len(failed)} run(s) did not complete (the others are kept in {out}; --resume reuses "
                      "them):\n  " + "\n  ".join(failed), file=sys.stderr)
                return 1
        text = report(spec, collect(spec, out))
    except GraphError as exc:
        print(exc, file=sys.stderr)
        return 2
    except RunError as exc:
        print(f"relearn: {exc}", file=sys.stderr)
        return 1
    except Stopped as exc:
        print(f"relearn: {exc} (what finished is in {out}; --resume goes on)", file=sys.stderr)
        return exc.exit_code
    if args.output:
        Path(args.output).write_text(text + "\n")
    else:
        sys.stdout.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
