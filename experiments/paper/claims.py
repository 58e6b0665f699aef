"""The paper's claims across seeds: run the conditions, measure, write claims.md.

    python -m ikaros_paper.claims experiments/claims.yaml            # -> claims.md
    python -m ikaros_paper.claims experiments/claims.yaml --seeds 3 --out runs/claims -o claims.md

A claims spec (``experiments/claims.yaml``) names how many seeds, how long each run is and
which conditions to run.  Each (condition, seed) is one run of a paper graph in a worker
process; its measures (below) are written to ``OUT/<condition>/seed<k>.json`` as soon as it
ends, so ``--resume`` reuses them and an interrupted report loses nothing already measured.
The claims are then evaluated on the measures over seeds and written as a Markdown table:
each claim with its measured effect (mean ± sd over seeds) and whether it holds.

Conditions (the seed moves what an experiment does not control: the guards' start phase and
wheel noise in ``graphs/multi_agent.yaml``; the car's start and sensor noise here):

- ``default``: ``graphs/multi_agent.yaml`` with two more poolings beside its ``fusion``
  (``fusion_certainty``: the paper's certainty-weighted mean, ``fusion_best``: the most
  certain scout) — Figs 6, 8 (medium openings) and 9;
- ``fov<N>``: scout 1's visual field, the values of ``experiments/fig7.yaml`` — Fig. 7;
- ``openings_<variant>``: the other variants of ``experiments/fig8.yaml`` — Fig. 8;
- ``reversed_shared``, ``reversed_per_target``, ``same_per_target``: beyond the paper, guard 1
  driving an inner lane of the loop the other way round, with associations shared by the guards
  or learned per guard (``generalize``), and per guard on the one shared path; ``same_shared_360`` and
  ``same_per_target_360``: the one shared path with every scout's field all around;
- ``car_color``, ``car_motion``, ``car_two_tunnels`` (a second tunnel on the top straight),
  ``car_uturn`` (a tunnel hiding a U-turn): the car graphs — Fig. 3 and its hidden-track
  variants.

Measures: per-lap mean prediction error (metres, both guards) of every scout and pooling;
per tunnel passage of the car its mean error while hidden, the length of the hidden path
(pixels of arc), whether certainty rises before the reappearance, the attention latency and,
on the first passage, whether certainty only falls and the prediction stays at the entry.
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from . import occlusion
from .fig3 import numbers as fig3_numbers
from .laps import lap_means

ROOT = Path(__file__).resolve().parent.parent.parent          # the repository (editable install)
EXPERIMENTS = Path(__file__).resolve().parent.parent
CLAIMS_SPECS = ("claims.yaml", "beyond.yaml")     # the claims specs shipped in experiments/ (not sweeps)
SPEC_KEYS = {"description", "seeds", "ticks", "car_ticks", "branch_ticks", "workers", "conditions", "visibility"}
VISIBILITY = ("bodies", "points")
SCOUTS = ("scout1", "scout2", "scout3", "scout4")
POOLINGS = {"fusion": None, "fusion_certainty": "certainty", "fusion_best": "best"}
CAR_GRAPHS = {"car_color": ("car_color.yaml", {}), "car_motion": ("car_motion.yaml", {}),
              "car_two_tunnels": ("car_color.yaml", {"scene.tunnels": [[0.07, 0.19], [0.57, 0.69]]}),
              "car_uturn": ("car_uturn.yaml", {})}
CURVED = {"car_uturn"}         # the hidden path is a U: a straight-line interpolation cannot follow it


class SpecError(ValueError):
    """A claims spec that cannot be used: ``file:line: what is wrong``-style message."""


# -- the spec and the conditions -------------------------------------------------------------

def load_spec(path) -> dict:
    """Read and check a claims spec (YAML, loaded safely)."""
    path = Path(path)
    try:
        spec = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as e:
        raise SpecError(f"{path}: cannot read the claims spec: {e}") from None
    if not isinstance(spec, dict):
        raise SpecError(f"{path}:1: a claims spec is a mapping (seeds:, ticks:, ...)")
    unknown = set(spec) - SPEC_KEYS
    if unknown:
        raise SpecError(f"{path}:1: unknown key(s) {', '.join(sorted(unknown))}; known: {', '.join(sorted(SPEC_KEYS))}")
    out = {"seeds": spec.get("seeds", 10), "ticks": spec.get("ticks", 4700),
           "visibility": spec.get("visibility", "bodies"), "car_ticks": spec.get("car_ticks", 1040),
           "branch_ticks": spec.get("branch_ticks", 10000), "workers": spec.get("workers", 2),
           "conditions": spec.get("conditions"), "path": path,
           "description": str(spec.get("description", "the paper's claims across seeds"))}
    for key in ("seeds", "ticks", "car_ticks", "branch_ticks", "workers"):
        v = out[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise SpecError(f"{path}: '{key}' must be a positive integer, got {v!r}")
    if out["visibility"] not in VISIBILITY:
        raise SpecError(f"{path}: 'visibility' must be one of {', '.join(VISIBILITY)} (bodies: robots block sight, "
                        f"as in the graphs; points: the paper's rule), got {out['visibility']!r}")
    known = list(conditions())
    if out["conditions"] is None:
        out["conditions"] = known
    elif not (isinstance(out["conditions"], list) and all(c in known for c in out["conditions"])):
        raise SpecError(f"{path}: 'conditions' must be a list of {', '.join(known)}; got {out['conditions']!r}")
    return out


def _spec_overrides(name: str) -> dict:
    """The variants of experiments/<name>: {variant: overrides} (a grid of one key expanded)."""
    spec = yaml.safe_load((EXPERIMENTS / name).read_text())
    if "grid" in spec:
        (key, values), = spec["grid"].items()
        return {f"{v}": {key: v} for v in values}
    return dict(spec["variants"])


def _default_values() -> dict:
    """The values of graphs/multi_agent.yaml that the figure specs vary: a variant with these
    values is the default condition and is not run twice."""
    graph = yaml.safe_load((ROOT / "graphs" / "multi_agent.yaml").read_text())
    scout = yaml.safe_load((ROOT / "graphs" / "scout.yaml").read_text())
    return {"obstacles": graph["params"]["obstacles"],
            "scout1.visual_filter.fov": scout["modules"]["visual_filter"]["params"]["fov"]}


# Guard 1 the other way round on a lane 0.1 m inside guard 0's: on the same line the two would
# meet head-on and, as bodies that never overlap, wait for each other for ever (EpuckSim).
# 0.1 m apart they pass (bodies need 0.074 m), and their disappearance places are within the
# matching radius (0.15 m) of each other's, with different outcomes.
REVERSED_PATHS = [[[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]],       # guard 0 as before
                  [[-0.7, 0.2], [-0.7, 0.7], [0.7, 0.7], [0.7, 0.2]],       # guard 1: inner lane, reversed
                  [], [], [], []]
PER_TARGET = {f"{s}.attentive_tracker.generalize": "per_target" for s in SCOUTS}
ALL_AROUND = {f"{s}.visual_filter.fov": 360 for s in SCOUTS}
# The claims are measured on the graphs as shipped: robots' bodies block sight (VisualFilter's
# robots_occlude).  The paper's visibility rule (robots are points) is the spec key
# `visibility: points`, which adds these overrides to every multi-agent condition.
PAPER_VISIBILITY = {f"{s}.visual_filter.robots_occlude": False for s in SCOUTS}


def conditions(visibility: str = "bodies") -> dict:
    """condition name -> (graph file, overrides); ``visibility`` "points" turns robots_occlude off
    in the multi-agent conditions (the paper's rule), "bodies" (default) keeps the graphs' own."""
    out = {"default": ("multi_agent.yaml", {})}
    for v, ov in _spec_overrides("fig7.yaml").items():
        out[f"fov{v}"] = ("multi_agent.yaml", ov)
    for v, ov in _spec_overrides("fig8.yaml").items():
        out[f"openings_{v}"] = ("multi_agent.yaml", ov)
    # beyond the paper: guards on different paths, learning shared or per target
    out["reversed_shared"] = ("multi_agent.yaml", {"sim.paths": REVERSED_PATHS})
    out["reversed_per_target"] = ("multi_agent.yaml", {"sim.paths": REVERSED_PATHS, **PER_TARGET})
    out["same_per_target"] = ("multi_agent.yaml", dict(PER_TARGET))
    # the same with fields all around: every outcome of each guard can be seen
    out["same_shared_360"] = ("multi_agent.yaml", dict(ALL_AROUND))
    out["same_per_target_360"] = ("multi_agent.yaml", {**PER_TARGET, **ALL_AROUND})
    out["branching"] = ("branching.yaml", {})
    if visibility == "points":
        for name, (graph, ov) in list(out.items()):
            if graph == "multi_agent.yaml":
                out[name] = (graph, {**PAPER_VISIBILITY, **ov})
    out.update(CAR_GRAPHS)
    return out


def served_by(condition: str) -> str:
    """The condition whose runs give this one's results: 'default' when its overrides are the
    default values (fig7's 60 degrees, fig8's medium openings), else itself."""
    graph, ov = conditions()[condition]
    defaults = _default_values()
    ov = {k: v for k, v in ov.items() if k not in PAPER_VISIBILITY}
    if graph == "multi_agent.yaml" and ov and all(k in defaults and defaults[k] == v for k, v in ov.items()):
        return "default"
    return condition


def _fig8_variants() -> dict:
    """fig8 variant -> the condition that runs it."""
    return {v: served_by(f"openings_{v}") for v in _spec_overrides("fig8.yaml")}


def _multi_agent_with_poolings(work: Path) -> Path:
    """graphs/multi_agent.yaml plus fusion_certainty and fusion_best (and their errors), as a
    graph file in ``work`` whose group paths point back at graphs/."""
    g = yaml.safe_load((ROOT / "graphs" / "multi_agent.yaml").read_text())
    for m in g["modules"].values():
        if "graph" in m:
            m["graph"] = str(ROOT / "graphs" / m["graph"])
    ports = {"prediction": "predictions", "certainty": "certainties", "visible": "visible"}
    for name, method in POOLINGS.items():
        if method is None:
            continue
        g["modules"][name] = {"class": "CooperativeFusion", "params": {"method": method}}
        g["modules"][f"{name}_error"] = {"class": "PredictionError", "params": {"targets": [0, 1]}}
        for port, inp in ports.items():
            for s in SCOUTS:
                g["connections"].append({"from": f"{s}.attentive_tracker.{port}", "to": f"{name}.{inp}"})
        g["connections"].append({"from": f"{name}.prediction", "to": f"{name}_error.prediction"})
        g["connections"].append({"from": "sim.positions", "to": f"{name}_error.truth"})
    g["record"] = ["sim.laps", "scout*.error.error", "fusion*_error.error"]
    path = work / "multi_agent_poolings.yaml"
    path.write_text(yaml.safe_dump(g, sort_keys=False))
    return path


# -- one run and its measures ------------------------------------------------------------------

@dataclass
class Job:
    condition: str
    seed: int
    ticks: int
    out: str                       # where its measures go (JSON)
    visibility: str = "bodies"     # "points": robots do not block sight (the paper's rule)


def _car_overrides(seed: int) -> dict:
    """What the seed changes in a car run: where on the track it starts and the sensor noise."""
    return {"scene.start": round((0.137 * seed) % 1.0, 4), "scene.noise": 4.0}


def run_job(job: Job) -> dict:
    """Run one condition with one seed; return (and write) its measures."""
    from ikaros_py import Runtime, load_graph, load_recording
    graph, overrides = conditions(job.visibility)[job.condition]
    work = Path(tempfile.mkdtemp(prefix=f"claims_{job.condition}_{job.seed}_"))
    try:
        signals = None                                        # the graph's record: list
        if job.condition == "branching":
            measures = branching_measures(ROOT / "graphs" / graph, job.seed, job.ticks, work)
            overrides = {}
        elif job.condition in CAR_GRAPHS:
            path, overrides = ROOT / "graphs" / graph, {**overrides, **_car_overrides(job.seed)}
            loc = "motion_tracker" if job.condition == "car_motion" else "color_tracker"
            signals = ["scene.true_position", "scene.occluded", "scene.lap", f"{loc}.certainty", "attentive_tracker.*"]
        else:
            path = _multi_agent_with_poolings(work)
        if job.condition != "branching":
            rt = Runtime(load_graph(path, overrides=overrides), seed=job.seed)
            try:
                rt.run(job.ticks, record=work / "rec", signals=signals)
            finally:
                rt.close()
            rec = load_recording(work / "rec")
            measures = car_measures(rec) if job.condition in CAR_GRAPHS else multi_agent_measures(rec)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    measures.update(condition=job.condition, seed=job.seed, ticks=job.ticks, overrides=overrides,
                    visibility=job.visibility)
    Path(job.out).parent.mkdir(parents=True, exist_ok=True)
    Path(job.out).write_text(json.dumps(measures, indent=1, default=_jsonable))
    return measures


def _jsonable(o):
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"not JSON: {type(o).__name__}")


def per_lap_error(error, laps) -> list[float]:
    """Mean error per complete lap (the paper's measure: every tick of the lap), averaged over
    the guards: column g of ``error`` (ticks, n) is guard g, its laps from ``laps[:, g]``."""
    error, laps = np.asarray(error), np.asarray(laps)
    per_guard = [lap_means(error[:, g], laps[:, g]) for g in range(error.shape[1])]
    n = min(len(p) for p in per_guard)
    return np.mean([p[:n] for p in per_guard], axis=0).tolist() if n else []


def multi_agent_measures(rec) -> dict:
    """Per-lap mean error (m, both guards) of every scout and pooling in a multi-agent run."""
    laps = rec["sim.laps"]
    out = {s: per_lap_error(rec[f"{s}.error.error"], laps) for s in SCOUTS}
    for name in POOLINGS:
        key = f"{name}_error.error"
        if key in rec:
            out[name] = per_lap_error(rec[key], laps)
    return {"per_lap_error_m": out}


BRANCH_VANISH = (-0.14, 0.8)      # where the guard leaves the middle opening's view (graphs/branching.yaml)


def branching_measures(graph, seed: int, ticks: int, work: Path) -> dict:
    """graphs/branching.yaml: the learned outcomes of the disappearance at the fork and how
    often the guard really took each route; whether the prediction heads for the likelier one."""
    from ikaros_py import Runtime, load_graph, load_recording
    rt = Runtime(load_graph(graph), seed=seed)
    try:
        rt.run(ticks, record=work / "rec")
        modules = rt.built.modules
        tracker, sim = modules["attentive_tracker"], modules["sim"]
        assoc = tracker.associations()
        routes = list(sim.route_log[0])
        p_branch = float(sim.branch_probability[0])
        radius = float(tracker.matching_radius)
    finally:
        rt.close()
    rec = load_recording(work / "rec")
    fork = [a for a in assoc if np.hypot(a["x"] - BRANCH_VANISH[0], a["y"] - BRANCH_VANISH[1]) <= radius
            and a["successes"] >= 2]
    # the route's outcome: the branch reappears lower (y 0.62) than the path (y 0.8)
    path_p = sum(a["p"] for a in fork if a["y2"] > 0.71)
    branch_p = sum(a["p"] for a in fork if a["y2"] <= 0.71)
    path_place = next((a for a in sorted(fork, key=lambda a: -a["p"]) if a["y2"] > 0.71), None)
    # ticks hidden after leaving the view at the fork, from lap 3 on: is the expected
    # reappearance the path's (the likelier route's) place?
    vis = np.asarray(rec["attentive_tracker.visible"])[:, 0] > 0.5
    pos = np.asarray(rec["sim.positions"])[:, 0]
    exp = np.asarray(rec["attentive_tracker.expected_appearance"])[:, 0]
    laps = np.asarray(rec["sim.laps"])[:, 0]
    toward, hidden = 0, 0
    t = 1
    while t < len(vis):
        if vis[t - 1] and not vis[t] and np.hypot(*(pos[t - 1] - BRANCH_VANISH)) <= radius and laps[t] >= 2:
            end = t
            while end < len(vis) and not vis[end]:
                end += 1
            if path_place is not None:
                d = np.hypot(exp[t:end, 0] - path_place["x2"], exp[t:end, 1] - path_place["y2"])
                toward += int((d <= radius).sum())
            hidden += end - t
            t = end
        t += 1
    return {"passages": len(routes), "branch_fraction": float(np.mean(routes)) if routes else float("nan"),
            "branch_probability": p_branch, "learned_path_p": path_p, "learned_branch_p": branch_p,
            "outcomes_at_fork": len(fork), "prediction_toward_likelier": toward / hidden if hidden else float("nan")}


def car_measures(rec) -> dict:
    """Per tunnel passage: fig3's numbers plus the hidden path's length and the shape of the
    certainty and prediction while hidden."""
    eps = fig3_numbers(rec)["episodes"]
    truth = np.asarray(rec["scene.true_position"])
    occluded = np.asarray(rec["scene.occluded"])
    cert = np.asarray(rec["attentive_tracker.certainty"]).reshape(len(truth), -1)[:, 0]
    vis = np.asarray(rec["attentive_tracker.visible"]).reshape(len(truth), -1)[:, 0] > 0.5
    for row, ep in zip(eps, occlusion.episodes(occluded, truth, rec["scene.lap"])):
        row["entry"] = list(ep.entry)
        path = truth[ep.start - 1: ep.end + 1]
        row["hidden_path_px"] = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        c = cert[ep.ticks]
        k = int(np.argmin(c))
        row["certainty_rises"] = bool(k < len(c) - 1 and c[-1] > c[k] + 0.05)
        # while the tracker itself holds the car hidden (it still sees part of it for the
        # first ticks of the true occlusion, with a noisy localisation certainty)
        t0 = ep.start + row["detection_delay_ticks"]
        own = cert[t0:ep.end][~vis[t0:ep.end]]
        row["certainty_only_falls"] = bool(np.all(np.diff(own) <= 1e-12))
    return {"episodes": eps}


# -- running the lot ------------------------------------------------------------------------------

def plan(spec: dict, out: Path, resume: bool = False) -> tuple[list, dict, list]:
    """The runs of a spec: (conditions run, {condition: {seed: measures}} already measured in
    ``out`` (with ``resume``: same ticks and visibility), the jobs still to run)."""
    seeds = list(range(spec["seeds"]))
    jobs = []
    runs = list(dict.fromkeys(served_by(c) for c in spec["conditions"]))
    for cond in runs:
        ticks = spec["car_ticks"] if cond in CAR_GRAPHS else (spec["branch_ticks"] if cond == "branching"
                                                               else spec["ticks"])
        jobs += [Job(cond, s, ticks, str(out / cond / f"seed{s}.json"), spec.get("visibility", "bodies"))
                 for s in seeds]
    results = {c: {} for c in runs}
    todo = []
    for job in jobs:
        p = Path(job.out)
        if resume and p.exists():
            m = json.loads(p.read_text())
            # measures without the key were made before it existed, with robots as points
            if m.get("ticks") == job.ticks and m.get("visibility", "points") == job.visibility:
                results[job.condition][job.seed] = m
                continue
        todo.append(job)
    return runs, results, todo


def run_all(spec: dict, out: Path, resume: bool = False, progress=sys.stderr) -> tuple[dict, list[str]]:
    """Every (condition, seed) of the spec, in ``spec['workers']`` processes.

    Returns ({condition: [measures by seed]}, [one line per failed run]); a failed run does not
    stop the others."""
    runs, results, todo = plan(spec, out, resume)
    t0 = time.monotonic()
    done = 0
    failed = []
    if todo:
        with ProcessPoolExecutor(min(spec["workers"], len(todo))) as pool:
            futures = {pool.submit(run_job, j): j for j in todo}
            for f in as_completed(futures):
                j = futures[f]
                done += 1
                try:
                    results[j.condition][j.seed] = f.result()
                except Exception as e:                       # the others go on; reported, exit 1
                    failed.append(f"{j.condition} seed {j.seed}: {type(e).__name__}: {e}")
                    if progress:
                        print(f"claims: {j.condition} seed {j.seed} failed: {e}", file=progress, flush=True)
                    continue
                if progress:
                    el = time.monotonic() - t0
                    print(f"claims: {done}/{len(todo)} runs ({j.condition} seed {j.seed}), {el:.0f} s, "
                          f"~{el / done * (len(todo) - done):.0f} s left", file=progress, flush=True)
    by_run = {c: [r[s] for s in sorted(r)] for c, r in results.items()}
    return {c: by_run[served_by(c)] for c in dict.fromkeys([*spec["conditions"], *runs])}, failed


# -- the claims -----------------------------------------------------------------------------------

@dataclass
class Claim:
    figure: str
    statement: str
    measured: str
    holds: bool | None            # None: reported, not asserted


def _ms(values, digits=3) -> str:
    v = np.asarray(values, float)
    sd = v.std(ddof=1) if len(v) > 1 else 0.0
    return f"{v.mean():.{digits}f} ± {sd:.{digits}f}"


def _curves(runs, name) -> np.ndarray:
    """(seeds, laps) per-lap errors of one scout/pooling, cut to the shortest run."""
    rows = [r["per_lap_error_m"][name] for r in runs]
    n = min(len(x) for x in rows)
    return np.array([x[:n] for x in rows])


def _from_lap2(c) -> np.ndarray:
    """Mean of laps 2.. per seed."""
    return c[:, 1:].mean(axis=1)


def _late(curves) -> np.ndarray:
    """Mean of laps 5-10 (or of the laps from 5 on, in a shorter run; the last lap if fewer)."""
    return curves[:, 4:10].mean(axis=1) if curves.shape[1] > 4 else curves[:, -1]


def evaluate(results: dict) -> list[Claim]:
    claims = []
    if "default" in results:
        claims += _fig6(results["default"])
        claims += _fig9(results["default"])
    fovs = sorted((int(c[3:]), c) for c in results if c.startswith("fov") and c[3:].isdigit())
    if len(fovs) >= 2:
        claims += _fig7({f: results[c] for f, c in fovs})
    openings = {v: results[c] for v, c in _fig8_variants().items() if c in results}
    if len(openings) >= 2:
        claims += _fig8(openings)
    for cond in CAR_GRAPHS:
        if cond in results:
            claims += _fig3(cond, results[cond])
    if {"reversed_shared", "reversed_per_target"} <= set(results):
        claims += _generalize(results)
    claims += _shared_path(results)
    if "branching" in results:
        claims += _branching(results["branching"])
    return claims


def _branching(runs) -> list[Claim]:
    p = runs[0]["branch_probability"]
    path_p = np.array([r["learned_path_p"] for r in runs])
    branch_p = np.array([r["learned_branch_p"] for r in runs])
    drawn = np.array([r["branch_fraction"] for r in runs])
    toward = np.array([r["prediction_toward_likelier"] for r in runs])
    err = np.maximum(np.abs(path_p - (1 - drawn)), np.abs(branch_p - drawn))   # against what happened
    nominal = np.abs(branch_p - p)
    return [
        Claim("beyond", f"a route forking behind the wall (p = {1 - p:.1f} / {p:.1f}): after "
                        f"{min(r['passages'] for r in runs)} passages the learned probabilities are within 0.1 of "
                        "how often the guard took each route",
              f"learned path {_ms(path_p, 2)}, branch {_ms(branch_p, 2)}; taken: branch {_ms(drawn, 2)}; worst "
              f"error {err.max():.2f}", bool(err.max() <= 0.1)),
        Claim("beyond", f"the learned branch probability against the nominal {p:.1f} (reported: 20 passages of "
                        "a 0.3 coin vary by ± 0.1 themselves)",
              f"distance from {p:.1f}: {_ms(nominal, 2)}; mean learned {branch_p.mean():.2f}", None),
        Claim("beyond", "the prediction heads for the likelier route while the guard is hidden behind the fork "
                        "(fraction of hidden ticks, lap 3 on)",
              f"{_ms(toward, 2)}", bool(toward.mean() >= 0.9)),
    ]


def _mean_scouts_from_lap2(runs) -> np.ndarray:
    """Per seed: the mean over the scouts of their error from lap 2 on (m)."""
    return np.mean([_from_lap2(_curves(runs, s)) for s in SCOUTS], axis=0)


def _mean_scouts_late(runs) -> np.ndarray:
    """Per seed: the mean over the scouts of their error in laps 5-10 (m)."""
    return np.mean([_late(_curves(runs, s)) for s in SCOUTS], axis=0)


def _generalize(results) -> list[Claim]:
    shared, own = (_mean_scouts_from_lap2(results[c]) for c in ("reversed_shared", "reversed_per_target"))
    late = (_mean_scouts_late(results["reversed_per_target"]).mean()
            / _mean_scouts_late(results["reversed_shared"]).mean())
    return [Claim("beyond", "guards on different paths (guard 1 the other way round, inner lane): per-target "
                            "learning beats shared learning (mean over scouts, laps 2+, mean over seeds)",
                  f"per_target {_ms(own)} m, shared {_ms(shared)} m, ratio {own.mean() / shared.mean():.2f} "
                  f"(better in {int((own < shared).sum())}/{len(own)} seeds; laps 5-10: ratio {late:.2f})",
                  bool(own.mean() < shared.mean()))]


def _shared_path(results) -> list[Claim]:
    """One shared path: learning per guard needs each guard to see each outcome itself.  With
    fields all around every outcome is seen and the two tie; with the 60-degree heads a scout
    misses some outcomes of one guard (it is following the other then), and shared learning
    fills them in from the other guard's sightings at the same place."""
    out = []
    if {"same_shared_360", "same_per_target_360"} <= set(results):
        a, b = _mean_scouts_late(results["same_shared_360"]), _mean_scouts_late(results["same_per_target_360"])
        out.append(Claim("beyond", "one shared path, fields of 360° (every outcome seen): per-target and shared "
                                   "learning tie once learned (laps 5-10, means within 15%)",
                         f"per_target {_ms(b)} m, shared {_ms(a)} m, ratio {b.mean() / a.mean():.2f}",
                         bool(abs(b.mean() / a.mean() - 1.0) <= 0.15)))
    if {"default", "same_per_target"} <= set(results):
        a, b = _mean_scouts_late(results["default"]), _mean_scouts_late(results["same_per_target"])
        early = (_mean_scouts_from_lap2(results["same_per_target"]).mean()
                 / _mean_scouts_from_lap2(results["default"]).mean())
        out.append(Claim("beyond", "one shared path, 60° heads (reported): per-target against shared learning, "
                                   "laps 5-10 (shared learning fills in a guard's outcomes the scout missed "
                                   "from the other guard's sightings)",
                         f"per_target {_ms(b)} m, shared {_ms(a)} m, ratio {b.mean() / a.mean():.2f} (laps 2+: "
                         f"{early:.2f}; better for shared in {int((a < b).sum())}/{len(a)} seeds)", None))
    return out


def _fig6(runs) -> list[Claim]:
    out = []
    for s in SCOUTS:
        c = _curves(runs, s)
        lap1, late = c[:, 0], _late(c)
        out.append(Claim("6", f"{s}: mean error in laps 5-10 ≤ 0.7 × lap 1 (mean over seeds)",
                         f"lap 1 {_ms(lap1)} m, laps 5-10 {_ms(late)} m, ratio {late.mean() / lap1.mean():.2f}",
                         bool(late.mean() <= 0.7 * lap1.mean())))
        if c.shape[1] >= 3:
            drop = (lap1.mean() - c[:, 2].mean()) / max(lap1.mean() - late.mean(), 1e-12)
            out.append(Claim("6", f"{s}: ≥ 80% of the drop by lap 3", f"{100 * drop:.0f}% (lap 3 {_ms(c[:, 2])} m)",
                             bool(drop >= 0.8)))
        med, worst = float(np.median(late)), float(late.max())
        out.append(Claim("6", f"{s}: worst seed's late error ≤ 1.6 × the median seed's or within 0.03 m",
                         f"median {med:.3f} m, worst {worst:.3f} m ({worst / med:.2f} ×)",
                         bool(worst <= 1.6 * med or worst - med <= 0.03)))
    lates = {s: _late(_curves(runs, s)).mean() for s in SCOUTS}
    ranking = " < ".join(f"{s} {v:.3f}" for s, v in sorted(lates.items(), key=lambda kv: kv[1]))
    out.append(Claim("6", "ranking of the scouts by late error (reported, not asserted)", ranking, None))
    return out


def _fig9(runs) -> list[Claim]:
    scouts = np.array([_from_lap2(_curves(runs, s)) for s in SCOUTS])        # (scouts, seeds)
    best, average = scouts.min(axis=0), scouts.mean(axis=0)
    pooled = _from_lap2(_curves(runs, "fusion"))
    out = [Claim("9", "default pooling (reliability) ≤ 0.95 × the best single scout (mean over seeds, laps 2+)",
                 f"pooled {_ms(pooled)} m, best scout {_ms(best)} m, ratio {pooled.mean() / best.mean():.2f}",
                 bool(pooled.mean() <= 0.95 * best.mean())),
           Claim("9", "default pooling beats the best single scout in ≥ 80% of the seeds",
                 f"{int((pooled < best).sum())}/{len(best)} seeds", bool((pooled < best).mean() >= 0.8))]
    if all("fusion_certainty" in r["per_lap_error_m"] for r in runs):
        cert = _from_lap2(_curves(runs, "fusion_certainty"))
        out.append(Claim("9", "the certainty-weighted mean (the paper's rule) beats the average scout",
                         f"{_ms(cert)} m against {_ms(average)} m ({int((cert < average).sum())}/{len(cert)} seeds)",
                         bool(cert.mean() < average.mean())))
        out.append(Claim("9", "the certainty-weighted mean against the best scout (reported)",
                         f"ratio {cert.mean() / best.mean():.2f}", None))
    if all("fusion_best" in r["per_lap_error_m"] for r in runs):
        b = _from_lap2(_curves(runs, "fusion_best"))
        out.append(Claim("9", "the most certain scout's prediction (method best, reported)",
                         f"{_ms(b)} m, ratio to the best scout {b.mean() / best.mean():.2f}", None))
    return out


def _fig7(by_fov: dict) -> list[Claim]:
    curves = {f: _curves(r, "scout1") for f, r in by_fov.items()}
    lap1 = {f: c[:, 0].mean() for f, c in curves.items()}
    fovs = sorted(lap1)
    falls = all(lap1[a] >= lap1[b] - 0.01 for a, b in zip(fovs, fovs[1:])) and lap1[fovs[0]] > lap1[fovs[-1]]
    out = [Claim("7", "scout 1's lap-1 error falls as the field widens (mean over seeds; steps up ≤ 0.01 m allowed)",
                 ", ".join(f"{f}°: {lap1[f]:.3f}" for f in fovs), bool(falls))]
    wide = curves[fovs[-1]]
    if wide.shape[1] >= 2:
        plateau = _late(wide).mean()
        out.append(Claim("7", f"with {fovs[-1]}° lap 2 is within 1.3 × the plateau (laps 5-10)",
                         f"lap 2 {_ms(wide[:, 1])} m, plateau {plateau:.3f} m, ratio {wide[:, 1].mean() / plateau:.2f}",
                         bool(wide[:, 1].mean() <= 1.3 * plateau)))
    if wide.shape[1] >= 5:
        narrow = curves[fovs[0]]
        ratio = narrow[:, 4].mean() / wide[:, 4].mean()
        med = np.median(narrow[:, 4]) / np.median(wide[:, 4])
        out.append(Claim("7", f"narrow fields approach the wide ones by lap 5: {fovs[0]}° / {fovs[-1]}° at lap 5 "
                              "(the issue: state the ratio found)",
                         f"lap 5: {fovs[0]}° {_ms(narrow[:, 4])} m, {fovs[-1]}° {_ms(wide[:, 4])} m; ratio of the "
                         f"means {ratio:.2f}, of the medians {med:.2f}", None))
    return out


def _fig8(by_variant: dict) -> list[Claim]:
    order = sorted(by_variant, key=lambda v: float(v.rsplit("_", 1)[-1].rstrip("m")))   # narrow .. wide
    means = {}
    for v in order:
        per_seed = np.mean([_curves(by_variant[v], s).mean(axis=1) for s in SCOUTS], axis=0)
        means[v] = per_seed
    ordered = all(means[a].mean() > means[b].mean() for a, b in zip(order, order[1:]))
    return [Claim("8", "error (mean over scouts and laps 1-10) ordered narrow > medium > wide, mean over seeds",
                  ", ".join(f"{v} {_ms(means[v])} m" for v in order), bool(ordered))]


def _passages(run_episodes) -> tuple[list, list]:
    """(first passages, later passages) of one run: per tunnel (episodes grouped by where the
    car went in, within 30 px), its first passage and the ones after."""
    first, later, seen = [], [], []
    for e in run_episodes:
        if any(np.hypot(e["entry"][0] - x, e["entry"][1] - y) < 30.0 for x, y in seen):
            later.append(e)
        else:
            seen.append(e["entry"])
            first.append(e)
    return first, later


def _fig3(cond: str, runs) -> list[Claim]:
    first, later = [], []
    for r in runs:
        f, lt = _passages(r["episodes"])
        first += f
        later += lt
    if not later or not first:
        return [Claim("3", f"{cond}: at least two passages of a tunnel per run", "fewer", False)]
    rel = np.array([e["error_mean_px"] / e["hidden_path_px"] for e in later])
    lat = [e["attention_latency_ticks"] for e in later]
    lat_ok = [x is not None and x <= 2 for x in lat]
    sd = 100 * rel.std(ddof=1) if len(rel) > 1 else 0.0
    err = (f"{100 * rel.mean():.1f}% ± {sd:.1f}% of the hidden path (worst {100 * rel.max():.1f}%, "
           f"{len(rel)} passages)")
    if cond in CURVED:
        hind = np.array([e["error_mean_px"] / max(e["hindsight_error_px"], 1e-9) for e in later])
        accuracy = Claim("3", f"{cond}: from pass 2 the mean error while hidden ≤ 1.25 × hindsight straight-line "
                              "interpolation's (a U cannot be interpolated to 10% of its path)",
                         f"{hind.mean():.2f} × ± {hind.std(ddof=1) if len(hind) > 1 else 0:.2f} (worst {hind.max():.2f} ×); "
                         + err, bool(hind.max() <= 1.25))
    else:
        accuracy = Claim("3", f"{cond}: from pass 2 the mean error while hidden ≤ 10% of the hidden path", err,
                         bool(rel.max() <= 0.10))
    return [
        accuracy,
        Claim("3", f"{cond}: from pass 2 certainty rises before the reappearance",
              f"{sum(e['certainty_rises'] for e in later)}/{len(later)} passages",
              all(e["certainty_rises"] for e in later)),
        Claim("3", f"{cond}: from pass 2 attention is at the exit within 2 ticks of the disappearance",
              f"{sum(lat_ok)}/{len(lat)} passages (latencies {sorted(set(x for x in lat if x is not None))})",
              all(lat_ok)),
        Claim("3", f"{cond}: on a tunnel's first pass certainty only falls and the prediction stays at the entry",
              f"falls in {sum(e['certainty_only_falls'] for e in first)}/{len(first)}; the prediction moves at most "
              f"{max(e['prediction_travel_px'] for e in first):.1f} px while the tracker holds the car hidden",
              all(e["certainty_only_falls"] and e["prediction_travel_px"] < 1.0 for e in first)),
    ]


# -- the report -----------------------------------------------------------------------------------

def markdown(claims: list[Claim], spec: dict, results: dict) -> str:
    n = {c: len(r) for c, r in results.items()}
    asserted = [c for c in claims if c.holds is not None]
    lines = [f"# {spec.get('description', 'Claims across seeds')[:1].upper()}{spec.get('description', '')[1:]}", "",
             f"Made by `python -m ikaros_paper.claims {spec['path']}`: {spec['seeds']} seeds per condition, "
             f"{spec['ticks']} ticks per multi-agent run, {spec['car_ticks']} per car run "
             f"({sum(n.values())} runs). Mean ± sd over seeds. "
             + ("Robots' bodies block sight (the graphs as shipped)." if spec.get("visibility", "bodies") == "bodies"
                else "Robots are points to each other's sight (the paper's rule, `visibility: points`)."), "",
             f"**{sum(c.holds for c in asserted)} of {len(asserted)} claims hold.**", "",
             "| Fig. | claim | measured | holds |", "|---|---|---|---|"]
    for c in claims:
        mark = "—" if c.holds is None else ("yes" if c.holds else "**no**")
        lines.append(f"| {c.figure} | {c.statement} | {c.measured} | {mark} |")
    if "default" in results and results["default"]:
        names = [x for x in (*SCOUTS, *POOLINGS) if all(x in r["per_lap_error_m"] for r in results["default"])]
        curves = {x: _curves(results["default"], x).mean(axis=0)[:10] for x in names}
        laps = min((len(c) for c in curves.values()), default=0)      # complete laps in every run
        lines += ["", f"Per-lap error (m, mean over seeds) of the default condition ({laps} complete laps):", "",
                  "| | " + " | ".join(f"lap {k}" for k in range(1, laps + 1)) + " |", "|---|" + "---|" * laps]
        for x in names:
            lines.append(f"| {x} | " + " | ".join(f"{v:.3f}" for v in curves[x][:laps]) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ikaros_paper.claims",
                                 description="Run the paper's conditions over seeds and write claims.md "
                                             "(each claim: mean ± sd over seeds, holds or not).")
    ap.add_argument("spec", help="a claims spec, e.g. experiments/claims.yaml")
    ap.add_argument("--out", default="runs/claims", help="directory for the per-run measures (JSON)")
    ap.add_argument("-o", "--output", default="claims.md", help="the report (Markdown)")
    ap.add_argument("--seeds", type=int, help="override the spec's number of seeds")
    ap.add_argument("--workers", type=int, help="override the spec's number of worker processes")
    ap.add_argument("--resume", action="store_true", help="reuse the measures already in --out")
    args = ap.parse_args(argv)
    try:
        spec = load_spec(args.spec)
    except SpecError as e:
        print(e, file=sys.stderr)
        return 2
    for key in ("seeds", "workers"):
        v = getattr(args, key)
        if v is not None:
            if v < 1:
                print(f"--{key}: must be at least 1, got {v}", file=sys.stderr)
                return 2
            spec[key] = v
    results, failed = run_all(spec, Path(args.out), resume=args.resume)
    if failed:
        print(f"{len(failed)} run(s) failed (the others are kept in {args.out}; --resume reuses them):\n  "
              + "\n  ".join(failed), file=sys.stderr)
        return 1
    claims = evaluate(results)
    Path(args.output).write_text(markdown(claims, spec, results))
    asserted = [c for c in claims if c.holds is not None]
    print(f"{sum(c.holds for c in asserted)}/{len(asserted)} claims hold; wrote {args.output}")
    return 0 if all(c.holds for c in asserted) else 1


if __name__ == "__main__":
    sys.exit(main())
