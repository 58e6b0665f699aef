"""The paper's claims across seeds: run the conditions as sweeps, read their results, write claims.md.

    python -m ikaros_paper.claims experiments/claims.yaml            # -> claims.md
    python -m ikaros_paper.claims experiments/claims.yaml --seeds 3 --out runs/claims -o claims.md

A claims spec (``experiments/claims.yaml``, ``experiments/beyond.yaml``; a built-in name such as
``claims`` works too) names how many seeds, how long each run is and which conditions to run.
The conditions run through the kernel's sweep machinery (``ikaros_py.sweep.run_sweep``), one
sweep per family of conditions into ``OUT/<sweep>/`` (its recordings, ``sweep.json`` and
``results.csv``, whose rows the results functions of ``ikaros_paper.results`` make in the
workers), so ``--resume`` is the sweeps' own: complete runs are kept, interrupted ones go on.
The claims are evaluated on the rows of those tables — the per-lap error is the one of
``ikaros_paper.laps`` (README, "The per-lap error"), as in every figure — and written as a
Markdown table: each claim with its measured effect (mean ± sd over seeds) and whether it holds.

The sweeps (their specs, written into ``OUT/specs/`` when generated, can be re-run alone with
``ikaros-py sweep``):

- ``multi_agent``: ``graphs/multi_agent.yaml`` with two more poolings beside its ``fusion``
  (``fusion_certainty``: the paper's certainty-weighted mean, ``fusion_best``: the most certain
  scout); its variants are the conditions ``default`` (Figs 6, 8 medium openings, 9) and, beyond
  the paper, ``reversed_shared``, ``reversed_per_target`` (guard 1 driving an inner lane of the
  loop the other way round, associations shared by the guards or learned per guard,
  ``generalize``), ``same_per_target`` (per guard on the one shared path), ``same_shared_360`` and
  ``same_per_target_360`` (the one shared path with every scout's field all around);
- ``fig7``, ``fig8``: the shipped sweep specs ``experiments/fig7.yaml`` / ``fig8.yaml`` themselves,
  loaded by the sweep loader with this spec's seeds and ticks as ``--set``-style overrides; the
  conditions ``fov<N>`` (scout 1's field) and ``openings_<variant>``.  A variant whose graph is
  the default one (fig7's 60°, fig8's medium openings: the same graph digest) is not run twice:
  the ``default`` condition serves it;
- ``branching``: ``graphs/branching.yaml`` (a route forking behind the wall), with a checkpoint at
  its last tick, from which the results function reads the learned associations;
- ``car_color``, ``car_motion``, ``car_two_tunnels`` (a second tunnel on the top straight),
  ``car_uturn`` (a tunnel hiding a U-turn): the car graphs — Fig. 3 and its hidden-track
  variants; one sweep each, whose variants ``start<k>`` (k = 0 .. seeds - 1) start the car at lap
  fraction 0.137 k (mod 1), with sensor noise 4 grey levels (one noise seed, 0).

In the multi-agent conditions the seed moves the guards' start phase and wheel noise; in the
car conditions the start (above) is what varies.
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ikaros_py import GraphError
from ikaros_py.errors import RunError, Stopped, did_you_mean

from .laps import seed_curves

CLAIMS_SPECS = ("claims.yaml", "beyond.yaml")     # the claims specs shipped in experiments/ (not sweeps)
SPEC_KEYS = ("description", "seeds", "ticks", "car_ticks", "branch_ticks", "workers", "conditions", "visibility",
             "rules")
VISIBILITY = ("bodies", "points")
RULES = ("project", "paper")      # the graph parameter `rules` (ikaros_py.modules.rules): a spec runs one or both
SCOUTS = ("scout1", "scout2", "scout3", "scout4")
POOLINGS = {"fusion": None, "fusion_certainty": "certainty", "fusion_best": "best"}
CAR_GRAPHS = {"car_color": ("car_color", {}), "car_motion": ("car_motion", {}),
              "car_two_tunnels": ("car_color", {"scene.tunnels": [[0.07, 0.19], [0.57, 0.69]]}),
              "car_uturn": ("car_uturn", {})}
CURVED = {"car_uturn"}         # the hidden path is a U: a straight-line interpolation cannot follow it
FIGURE_SWEEPS = {"fig7": "fov", "fig8": "openings_"}     # shipped sweep spec -> its conditions' prefix
FOV_KEY = "scout1.visual_filter.fov"                     # what fig7's variants set: condition fov<value>
# what the results function multi_agent reads (the recordings stay small)
MULTI_SIGNALS = ["sim.laps", "scout*.error.error", "scout*.visual_filter.certainties",
                 "scout*.attentive_tracker.certainty", "fusion*.certainty", "fusion*_error.error"]

# what the results function car reads: every tracker's prediction, the localiser's certainty and
# all of the AttentiveTracker (car_uturn.yaml's own record list leaves out its `visible`)
CAR_SIGNALS = ["scene.true_position", "scene.occluded", "scene.lap", "*_tracker.prediction", "*_tracker.certainty",
               "attentive_tracker.*"]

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
MULTI_AGENT = {"default": {},                 # the variants of the multi_agent sweep (conditions)
               "reversed_shared": {"sim.paths": REVERSED_PATHS},
               "reversed_per_target": {"sim.paths": REVERSED_PATHS, **PER_TARGET},
               "same_per_target": dict(PER_TARGET),
               "same_shared_360": dict(ALL_AROUND),
               "same_per_target_360": {**PER_TARGET, **ALL_AROUND}}

# Robustness (issue 22, item 4): conditions no other project file uses, of each kind -- the guards'
# speed, the tick duration, the openings' places, the scouts' places, the guards' phase, three
# guards.  Each gets the claims of `_robust`: every scout's worst seed within 1.4x the median
# seed (late error), 80% of the drop by lap 3, the default pooling below 0.95x the best scout.
LOOP = [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]]
SCOUT_POSES = [[0.0, -0.3, 1.5708], [0.3, -0.5, 1.5708], [0.55, -0.7, 1.5708], [0.8, -0.9, 1.5708]]
THREE_GUARDS = {"sim.robots": [[0, 0, 0]] * 3 + SCOUT_POSES, "sim.paths": [LOOP] * 3 + [[]] * 4,
                "sim.start": [0.0, 0.333, 0.667],
                **{f"{s}.targets": [0, 1, 2] for s in SCOUTS}, **{f"scout{k}.index": 2 + k for k in range(1, 5)},
                **{f"{p}_error.targets": [0, 1, 2] for p in POOLINGS}}
ROBUST = {"robust_speed_0.12": {"sim.speed": 0.12},
          "robust_tick_0.05": {"tick_duration": 0.05},
          "robust_openings_shifted": {"obstacles": [[-1.0, 0.40, -0.7, 0.50], [-0.5, 0.40, 0.0, 0.50],
                                                    [0.2, 0.40, 0.5, 0.50], [0.7, 0.40, 1.0, 0.50],
                                                    [-0.45, -0.12, -0.30, 0.0], [0.30, -0.12, 0.45, 0.0]]},
          # openings 0.28 m wide (Fig. 8 has 0.10, 0.20, 0.35), at Fig. 8's places
          "robust_openings_0.28m": {"obstacles": [[-1.0, 0.40, -0.64, 0.50], [-0.36, 0.40, -0.14, 0.50],
                                                  [0.14, 0.40, 0.36, 0.50], [0.64, 0.40, 1.0, 0.50],
                                                  [-0.45, -0.12, -0.30, 0.0], [0.30, -0.12, 0.45, 0.0]]},
          "robust_scouts_moved": {"sim.robots": [[0, 0, 0], [0, 0, 0], [-0.6, -0.5, 1.5708], [-0.2, -0.8, 1.5708],
                                                 [0.3, -0.3, 1.5708], [0.7, -0.6, 1.5708]]},
          "robust_phase_0.3": {"sim.start": [0.0, 0.3], "sim.start_jitter": 0.02},
          "robust_three_guards": THREE_GUARDS}
MULTI_AGENT.update(ROBUST)
GRAPH_TICK = 0.1        # s, multi_agent.yaml's tick_duration: a condition with another tick runs as many laps


class SpecError(GraphError):
    """A claims spec that cannot be used (``file:line: what is wrong``; exit 2)."""


# -- the shipped files, found through the package ------------------------------------------------

def _builtin(kind: str, name: str) -> Path:
    """A shipped graph or sweep spec (ikaros_py.builtins: the wheel's data or the checkout's folders)."""
    from ikaros_py.builtins import names
    found = names(kind).get(name)
    if found is None:
        raise GraphError(f"the built-in {kind[:-1]} '{name}' is not installed (ikaros-py graphs lists them)")
    return found


def _figure_spec(name: str, overrides: dict | None = None) -> dict:
    from ikaros_py.sweep import load_spec as load_sweep_spec
    return load_sweep_spec(_builtin("experiments", name), overrides=overrides)


def _figure_conditions(sweep: dict, name: str) -> dict:
    """condition -> variant of a figure sweep spec (fig7: fov<value>, fig8: openings_<variant>)."""
    if name == "fig7":
        return {f"fov{ov[FOV_KEY]}": v for v, ov in sweep["variants"].items()}
    return {f"{FIGURE_SWEEPS[name]}{v}": v for v in sweep["variants"]}


def known_conditions() -> list[str]:
    figures = [c for name in FIGURE_SWEEPS for c in _figure_conditions(_figure_spec(name), name)]
    return [*MULTI_AGENT, *figures, "branching", *CAR_GRAPHS]


# -- the claims spec -----------------------------------------------------------------------------

def load_spec(path) -> dict:
    """Read and check a claims spec (YAML, loaded safely; every error names its file and line)."""
    from ikaros_py.builtins import resolve
    from ikaros_py.graph.yaml_lines import MarkedDict, line_of, load_yaml_file
    path = Path(resolve(str(path), "experiments"))
    file = str(path)
    try:
        doc, _ = load_yaml_file(path)
    except OSError as e:
        raise SpecError(f"cannot read the claims spec: {e.strerror or e}", file) from None
    except GraphError as e:
        raise SpecError(e.message, e.file, e.line) from None
    if not isinstance(doc, MarkedDict):
        raise SpecError("a claims spec is a mapping (seeds:, ticks:, conditions: ...)", file, 1)
    for key in doc:
        if key not in SPEC_KEYS:
            raise SpecError(f"unknown key '{key}'{did_you_mean(str(key), SPEC_KEYS)} (keys: {', '.join(SPEC_KEYS)})",
                            file, line_of(doc, key, 1))
    out = {"seeds": doc.get("seeds", 10), "ticks": doc.get("ticks", 4700),
           "visibility": doc.get("visibility", "bodies"), "car_ticks": doc.get("car_ticks", 1040),
           "branch_ticks": doc.get("branch_ticks", 10000), "workers": doc.get("workers", 2),
           "conditions": doc.get("conditions"), "path": path, "rules": doc.get("rules", "project"),
           "description": str(doc.get("description", "the paper's claims across seeds"))}
    for key in ("seeds", "ticks", "car_ticks", "branch_ticks", "workers"):
        v = out[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise SpecError(f"'{key}' must be a positive integer, got {v!r}", file, line_of(doc, key, 1))
    if out["visibility"] not in VISIBILITY:
        raise SpecError(f"'visibility' must be one of {', '.join(VISIBILITY)} (bodies: robots block sight, "
                        f"as in the graphs; points: the paper's rule), got {out['visibility']!r}",
                        file, line_of(doc, "visibility", 1))
    rules = out["rules"]
    modes = rules if isinstance(rules, list) else [rules]
    if not modes or any(m not in RULES for m in modes) or len(set(modes)) != len(modes):
        raise SpecError(f"'rules' must be project or paper, or a list of both (each condition runs in each: "
                        f"the report puts them side by side), got {rules!r}", file, line_of(doc, "rules", 1))
    out["rules"] = list(modes)
    known = known_conditions()
    given = out["conditions"]
    if given is None:
        out["conditions"] = known
    elif not isinstance(given, list) or not given:
        raise SpecError(f"'conditions' must be a non-empty list of {', '.join(known)}", file,
                        line_of(doc, "conditions", 1))
    else:
        for i, c in enumerate(given):
            if c not in known:
                raise SpecError(f"unknown condition {c!r}{did_you_mean(str(c), known)} (conditions: "
                                f"{', '.join(known)})", file, line_of(given, i, line_of(doc, "conditions", 1)))
        out["conditions"] = list(dict.fromkeys(given))
    return out


# -- the sweeps of a claims spec -----------------------------------------------------------------

@dataclass
class Plan:
    """The sweeps a claims spec runs and where each condition's runs are."""
    sweeps: dict = field(default_factory=dict)      # sweep name -> (sweep spec, checkpoint_every or None)
    served: dict = field(default_factory=dict)      # condition -> (sweep name, variant; None: one per variant)


def _poolings_graph(folder: Path) -> Path:
    """graphs/multi_agent.yaml plus fusion_certainty and fusion_best (and their errors), as a
    graph file in ``folder`` whose group files are the shipped ones."""
    source = _builtin("graphs", "multi_agent")
    g = yaml.safe_load(source.read_text(encoding="utf-8"))
    for m in g["modules"].values():
        if "graph" in m:
            m["graph"] = str((source.parent / m["graph"]).resolve())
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
    g.pop("views", None)
    path = folder / "multi_agent_poolings.yaml"
    path.write_text("# Written by ikaros_paper.claims: graphs/multi_agent.yaml with two more poolings.\n"
                    + yaml.safe_dump(g, sort_keys=False), encoding="utf-8")
    return path


def _write_spec(folder: Path, name: str, doc: dict) -> dict:
    """A generated sweep spec, written into OUT/specs/ and loaded (checked) by the sweep loader."""
    from ikaros_py.sweep import load_spec as load_sweep_spec
    path = folder / f"{name}.yaml"
    path.write_text("# Written by ikaros_paper.claims (ikaros-py sweep runs it alone).\n"
                    + yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return load_sweep_spec(path)


def car_start(k: int) -> float:
    """Where on the track the car starts in the claims' k-th car run (lap fraction)."""
    return round((0.137 * k) % 1.0, 4)


def plan(spec: dict, out: Path) -> Plan:
    """The sweeps of ``spec`` (generated specs written into ``out/specs``) and the conditions' places."""
    from ikaros_py import load_graph
    from ikaros_py.state import graph_digest
    folder = out / "specs"
    folder.mkdir(parents=True, exist_ok=True)
    wanted, n, points = spec["conditions"], spec["seeds"], spec.get("visibility", "bodies") == "points"
    result = Plan()
    common = {"seeds": n, "ticks": spec["ticks"], "signals": MULTI_SIGNALS, "results": "multi_agent"}
    paper = spec.get("mode", "project") == "paper"
    if points or paper:
        common["set"] = {**(PAPER_VISIBILITY if points else {}), **({"rules": "paper"} if paper else {})}
    multi = [c for c in MULTI_AGENT if c in wanted]
    figures = {}
    for name in FIGURE_SWEEPS:
        sweep = _figure_spec(name)
        chosen = {c: v for c, v in _figure_conditions(sweep, name).items() if c in wanted}
        if not chosen:
            continue
        default = graph_digest(load_graph(sweep["graph"]))
        for c, v in list(chosen.items()):
            if graph_digest(load_graph(sweep["graph"], overrides=sweep["variants"][v])) == default:
                result.served[c] = ("multi_agent", "default")       # the default condition's runs
                del chosen[c]
                if "default" not in multi:
                    multi.insert(0, "default")
        if chosen:
            figures[name] = chosen
    # a condition with another tick runs as many laps as the others (a sweep's ticks are one number)
    other_tick = [c for c in multi if "tick_duration" in MULTI_AGENT[c]]
    multi = [c for c in multi if c not in other_tick]
    if multi:
        doc = {"description": f"claims: {spec['description']} (multi-agent conditions)",
               "graph": _poolings_graph(folder).name, **common,
               "variants": {c: MULTI_AGENT[c] for c in multi}}
        result.sweeps["multi_agent"] = (_write_spec(folder, "multi_agent", doc), None)
        result.served.update({c: ("multi_agent", c) for c in multi if c in wanted})   # default may serve fov60 only
    for c in other_tick:
        ticks = round(spec["ticks"] * GRAPH_TICK / MULTI_AGENT[c]["tick_duration"])
        doc = {"description": f"claims: {spec['description']} ({c}: {ticks} ticks, the same laps)",
               "graph": _poolings_graph(folder).name, **common, "ticks": ticks, "variants": {c: MULTI_AGENT[c]}}
        result.sweeps[c] = (_write_spec(folder, c, doc), None)
        result.served[c] = (c, c)
    for name, chosen in figures.items():
        overrides = {k: json.dumps(v) for k, v in common.items()}     # --set KEY=VALUE: YAML text
        sweep = _figure_spec(name, overrides)
        for v in [v for v in sweep["variants"] if v not in chosen.values()]:
            del sweep["variants"][v], sweep["lines"][v]
        result.sweeps[name] = (sweep, None)
        result.served.update({c: (name, v) for c, v in chosen.items()})
    if "branching" in wanted:
        doc = {"description": "claims: a route forking behind the wall", "graph": str(_builtin("graphs", "branching")),
               "seeds": n, "ticks": spec["branch_ticks"], "results": "branching", "variants": {"branching": {}}}
        if paper:
            doc["set"] = {"rules": "paper"}
        result.sweeps["branching"] = (_write_spec(folder, "branching", doc), spec["branch_ticks"])
        result.served["branching"] = ("branching", "branching")
    for cond, (graph, overrides) in CAR_GRAPHS.items():
        if cond not in wanted:
            continue
        doc = {"description": f"claims: {cond}, the car started at {n} places", "graph": str(_builtin("graphs", graph)),
               "seed": 0, "ticks": spec["car_ticks"], "signals": CAR_SIGNALS, "results": "car",
               "set": {**overrides, "scene.noise": 4.0, **({"rules": "paper"} if paper else {})},
               "variants": {f"start{k}": {"scene.start": car_start(k)} for k in range(n)}}
        result.sweeps[cond] = (_write_spec(folder, cond, doc), None)
        result.served[cond] = (cond, None)
    return result


# -- running the sweeps and reading their rows back ----------------------------------------------

def run_all(spec: dict, out: Path, resume: bool = False, progress: bool = True) -> tuple[dict, list[str]]:
    """Every sweep of the spec, one after the other, each in ``spec['workers']`` processes.

    Returns ({condition: [measures of each run]}, [one line per run that did not complete]); a
    failed run does not stop the others.  Sets ``spec['runs']`` (the runs the report covers)."""
    from ikaros_py.sweep import run_sweep, runs_of
    out = Path(out)
    the_plan = plan(spec, out)
    failed = []
    for name, (sweep, checkpoint) in the_plan.sweeps.items():
        if progress:
            print(f"claims: sweep {name}: {len(runs_of(sweep))} runs into {out / name}", file=sys.stderr, flush=True)
        index = run_sweep(sweep, out / name, workers=spec["workers"], resume=resume, progress=progress,
                          checkpoint_every=checkpoint)
        failed += [f"{name}/{run_id}: {status.get('status')}: {status.get('error', '')}"
                   for run_id, status in index["runs"].items() if status.get("status") != "complete"]
    spec["runs"] = sum(len(runs_of(s)) for s, _ in the_plan.sweeps.values())
    return collect(the_plan, out), failed


def _flag(v) -> bool:
    """A boolean cell of results.csv (read back as the text True / False)."""
    return v is True or v == "True"


def _multi_agent_runs(rows, variant) -> list[dict]:
    """One measures dict per seed: {"seed", "per_lap_error_m": {observer: [m per lap]}} — the per-lap
    error of laps.seed_curves, each observer over both guards."""
    observers = list(dict.fromkeys(r["observer"] for r in rows if r["variant"] == variant))
    curves = {o: seed_curves(rows, [o], variant=variant) for o in observers}
    seeds = sorted({s for c in curves.values() for s in c})
    return [{"seed": s, "per_lap_error_m": {o: c[s] for o, c in curves.items() if s in c}} for s in seeds]


def _car_runs(rows) -> list[dict]:
    """One measures dict per car run (variant): its passages as the Fig. 3 claims read them."""
    runs = {}
    for r in rows:
        if r["observer"] != "attentive_tracker":
            continue
        runs.setdefault(r["variant"], []).append({
            "entry": [r["entry_x"], r["entry_y"]], "error_mean_px": r["mean_error"],
            "hidden_path_px": r["hidden_path"], "hindsight_error_px": r["hindsight_error"],
            "certainty_rises": _flag(r["certainty_rises"]), "certainty_only_falls": _flag(r["certainty_only_falls"]),
            "attention_latency_ticks": r["attention_latency"], "prediction_travel_px": r["prediction_travel"],
            "passage": r["passage"]})
    return [{"variant": v, "episodes": sorted(e, key=lambda x: x["passage"])} for v, e in runs.items()]


def collect(the_plan: Plan, out: Path) -> dict:
    """{condition: [measures of each complete run]} from the sweeps' results.csv."""
    from ikaros_py.sweep import is_sweep, read_results
    rows = {name: read_results(out / name) if is_sweep(out / name) and (out / name / "results.csv").is_file() else []
            for name in the_plan.sweeps}
    results = {}
    for cond, (name, variant) in the_plan.served.items():
        if cond in CAR_GRAPHS:
            results[cond] = _car_runs(rows[name])
        elif cond == "branching":
            results[cond] = [r for r in rows[name] if r["variant"] == variant]
        else:
            results[cond] = _multi_agent_runs(rows[name], variant)
    return results


# -- the claims -----------------------------------------------------------------------------------

@dataclass
class Claim:
    figure: str
    statement: str
    measured: str
    holds: bool | None            # None: reported, not asserted
    robust: tuple | None = None   # a robustness claim's (condition, kind, scout or "fusion")


def _ms(values, digits=3) -> str:
    v = np.asarray(values, float)
    sd = v.std(ddof=1) if len(v) > 1 else 0.0
    return f"{v.mean():.{digits}f} ± {sd:.{digits}f}"


def _curves(runs, name) -> np.ndarray:
    """(seeds, laps) per-lap errors (laps.seed_curves) of one scout/pooling, cut to the shortest run."""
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
    openings = {c[len("openings_"):]: r for c, r in results.items() if c.startswith("openings_")}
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
    for cond in ROBUST:
        if results.get(cond):
            claims += _robust(cond, results[cond])
    return claims


ROBUST_CLAIMS = ("worst seed ≤ 1.4 × median seed", "≥ 80% of the drop by lap 3", "pooling ≤ 0.95 × best scout")


def _robust(cond: str, runs) -> list[Claim]:
    """Issue 22's thresholds in one condition: per scout the worst seed's late error within 1.4x
    the median seed's and 80% of the drop from lap 1 done by lap 3; the default pooling below
    0.95x the best scout (laps 2+)."""
    out, seeds = [], [r["seed"] for r in runs]
    for s in SCOUTS:
        c = _curves(runs, s)
        late = _late(c)
        med, worst = float(np.median(late)), float(late.max())
        out.append(Claim("R", f"{cond}: {s} {ROBUST_CLAIMS[0]}",
                         f"median {med:.3f} m, worst {worst:.3f} m (seed {seeds[int(late.argmax())]}, "
                         f"{worst / med:.2f} ×)", bool(worst <= 1.4 * med), (cond, ROBUST_CLAIMS[0], s)))
        if c.shape[1] >= 3:
            lap1 = c[:, 0].mean()
            drop = (lap1 - c[:, 2].mean()) / max(lap1 - late.mean(), 1e-12)
            out.append(Claim("R", f"{cond}: {s} {ROBUST_CLAIMS[1]}",
                             f"{100 * drop:.0f}% (lap 1 {lap1:.3f}, lap 3 {c[:, 2].mean():.3f}, late {late.mean():.3f} m)",
                             bool(drop >= 0.8), (cond, ROBUST_CLAIMS[1], s)))
    scouts = np.array([_from_lap2(_curves(runs, s)) for s in SCOUTS])
    best, pooled = scouts.min(axis=0), _from_lap2(_curves(runs, "fusion"))
    out.append(Claim("R", f"{cond}: {ROBUST_CLAIMS[2]}",
                     f"pooled {_ms(pooled)} m, best scout {_ms(best)} m, ratio {pooled.mean() / best.mean():.2f}",
                     bool(pooled.mean() <= 0.95 * best.mean()), (cond, ROBUST_CLAIMS[2], "fusion")))
    return out


def robust_table(claims: list[Claim]) -> list[str]:
    """Conditions x claims (issue 22, item 4): per robustness condition, each kind of claim with the
    scouts that miss it."""
    rows = {}
    for c in claims:
        if c.robust is not None:
            cond, kind, who = c.robust
            rows.setdefault(cond, {}).setdefault(kind, []).append((who, c.holds))
    if not rows:
        return []
    lines = ["", "Conditions no other project file uses × the robustness claims (misses name the scout):", "",
             "| condition | " + " | ".join(ROBUST_CLAIMS) + " |", "|---|" + "---|" * len(ROBUST_CLAIMS)]
    for cond, kinds in rows.items():
        cells = []
        for k in ROBUST_CLAIMS:
            got = kinds.get(k, [])
            missed = [w for w, ok in got if not ok]
            cells.append("—" if not got else "yes" if not missed else "**no**: " + ", ".join(missed))
        lines.append(f"| {cond[len('robust_'):]} | " + " | ".join(cells) + " |")
    return lines


def _branching(runs) -> list[Claim]:
    p = runs[0]["branch_probability"]
    path_p = np.array([r["learned_path_p"] for r in runs], float)
    branch_p = np.array([r["learned_branch_p"] for r in runs], float)
    drawn = np.array([r["branch_fraction"] for r in runs], float)
    toward = np.array([r["prediction_toward_likelier"] for r in runs], float)     # an empty cell (None): NaN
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

def _mark(holds) -> str:
    return "—" if holds is None else ("yes" if holds else "**no**")


def markdown(claims: list[Claim], spec: dict, results: dict, paper: list[Claim] | None = None) -> str:
    """The report; with ``paper`` (the same claims measured with ``rules: paper``) a column pair
    for the paper's rules beside the project's."""
    runs = spec.get("runs", sum(len(r) for r in results.values()))
    asserted = [c for c in claims if c.holds is not None]
    lines = [f"# {spec.get('description', 'Claims across seeds')[:1].upper()}{spec.get('description', '')[1:]}", "",
             f"Made by `python -m ikaros_paper.claims {spec['path']}`: {spec['seeds']} seeds per condition, "
             f"{spec['ticks']} ticks per multi-agent run (a condition with another tick_duration runs as many "
             f"laps: ticks × {GRAPH_TICK} s / its tick), {spec['car_ticks']} per car run "
             f"({runs} runs, through `ikaros_py.sweep`). Mean ± sd over seeds. "
             + ("Robots' bodies block sight (the graphs as shipped)." if spec.get("visibility", "bodies") == "bodies"
                else "Robots are points to each other's sight (the paper's rule, `visibility: points`).")
             + " Per-lap error: the mean distance of an observer's prediction from a guard over the ticks of "
               "that guard's complete lap at which the observer had seen it at least once (README, \"The "
               "per-lap error\"; `results.csv`'s `mean_error`, the figures' measure), averaged over both guards.", "",
             f"**{sum(c.holds for c in asserted)} of {len(asserted)} claims hold** with this project's rules "
             f"(the defaults)" + ("." if paper is None else
                                  f"; with the paper's rules (`--set rules=paper`, every rule of README's table at its "
                                  f"paper setting; the default pooling is then the paper's certainty-weighted mean) "
                                  f"**{sum(bool(c.holds) for c in paper if c.holds is not None)} of "
                                  f"{sum(c.holds is not None for c in paper)}**."), ""]
    if paper is None:
        lines += ["| Fig. | claim | measured | holds |", "|---|---|---|---|"]
        for c in claims:
            lines.append(f"| {c.figure} | {c.statement} | {c.measured} | {_mark(c.holds)} |")
    else:
        by = {c.statement: c for c in paper}
        lines += ["| Fig. | claim | measured (project's rules) | holds | measured (paper's rules) | holds |",
                  "|---|---|---|---|---|---|"]
        for c in claims:
            p = by.get(c.statement)
            lines.append(f"| {c.figure} | {c.statement} | {c.measured} | {_mark(c.holds)} | "
                         f"{p.measured if p else '—'} | {_mark(p.holds) if p else '—'} |")
    lines += robust_table(claims)
    paper_table = robust_table(paper) if paper is not None else []
    if paper_table:
        lines += ["", "The same with the paper's rules:"] + paper_table[1:]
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
                                 description="Run the paper's conditions over seeds (as sweeps) and write claims.md "
                                             "(each claim: mean ± sd over seeds, holds or not); exit 1 if one fails.")
    ap.add_argument("spec", help="a claims spec, e.g. experiments/claims.yaml (or a built-in name: claims, beyond)")
    ap.add_argument("--out", default="runs/claims",
                    help="directory of the sweeps (OUT/<sweep>/: recordings, sweep.json, results.csv; OUT/specs/)")
    ap.add_argument("-o", "--output", default="claims.md", help="the report (Markdown)")
    ap.add_argument("--seeds", type=int, help="override the spec's number of seeds")
    ap.add_argument("--workers", type=int, help="override the spec's number of worker processes")
    ap.add_argument("--resume", action="store_true",
                    help="keep the runs the sweeps in --out completed (the same spec); run only the rest")
    args = ap.parse_args(argv)
    try:
        spec = load_spec(args.spec)
        for key in ("seeds", "workers"):
            v = getattr(args, key)
            if v is not None:
                if v < 1:
                    raise GraphError(f"--{key}: must be at least 1, got {v}")
                spec[key] = v
        measured = {}
        failed = []
        for mode in spec["rules"]:             # the project's rules in OUT, the paper's in OUT/paper
            out = Path(args.out) if mode == "project" else Path(args.out) / "paper"
            one = {**spec, "mode": mode}
            results, bad = run_all(one, out, resume=args.resume)
            measured[mode] = results
            failed += bad
            spec["runs"] = spec.get("runs", 0) + one["runs"]
    except GraphError as e:
        print(e, file=sys.stderr)
        return 2
    except RunError as e:                   # a results table could not be written (disk full)
        print(f"claims: {e}", file=sys.stderr)
        return 1
    except Stopped as e:
        print(f"claims: {e} (what finished is in {args.out}; --resume goes on)", file=sys.stderr)
        return e.exit_code
    if failed:
        print(f"{len(failed)} run(s) did not complete (the others are kept in {args.out}; --resume reuses them):\n  "
              + "\n  ".join(failed), file=sys.stderr)
        return 1
    first = spec["rules"][0]
    claims = evaluate(measured[first])
    paper = evaluate(measured["paper"]) if first != "paper" and "paper" in measured else None
    Path(args.output).write_text(markdown(claims, spec, measured[first], paper), encoding="utf-8")
    asserted = [c for c in claims if c.holds is not None]
    print(f"{sum(c.holds for c in asserted)}/{len(asserted)} claims hold ({first}'s rules); wrote {args.output}")
    # exit 1 when a claim of the first mode fails (the paper's rules are reported, not required)
    return 0 if all(c.holds for c in asserted) else 1


if __name__ == "__main__":
    sys.exit(main())
