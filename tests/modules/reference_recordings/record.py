"""Record per-module reference recordings: what chosen modules saw and wrote, tick by tick.

    python tests/modules/reference_recordings/record.py            # rewrite every reference listed below

For each graph below, the graph runs ``ticks`` ticks with ``seed``; for every instance of
the listed classes, its inputs are copied just before its tick and its outputs just
after.  ``tests/modules/test_reference_recordings.py`` replays the recorded inputs through
``ModuleHarness`` (same class, parameters, seed and instance name, so the same ``rng``
draws) and compares the outputs with the recorded ones (within 1e-9; integer-valued
outputs identical).  If every module's inputs -> outputs is unchanged, so is the whole
graph's recording, while modules outside the list may change
their behaviour without touching these files.

The references are data made by a known version of the code: ``commit`` in each file's
index says which (run this script there, e.g. in a ``git worktree`` of that commit, to
remake them).  Arrays equal byte for byte (e.g. ``sim.poses`` and the inputs it feeds)
are stored once; ``np.savez_compressed`` keeps the files small.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
ROOT = HERE.parent.parent.parent

# graph file -> (ticks, seed, classes recorded); the classes are the ones whose speed is
# being made faster, so a faster version must give the same results.  CooperativeFusion
# is not among them: its multiple input (predictions from every scout) cannot be fed through
# ModuleHarness, which sees one stacked array of the wrong shape.
REFERENCES = {
    "multi_agent": ("graphs/multi_agent.yaml", 1400, 7, ["EpuckSim", "VisualFilter", "PredictionError",
                                                        "RobotHead", "AttentiveTracker", "EpistemicAction"]),
}


def _commit() -> str:
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True, check=True).stdout.strip()
        return sha + ("+changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot store parameter value {value!r}")


def record(graph_file: str, ticks: int, seed: int, classes: list[str]) -> tuple[dict, dict]:
    """Run the graph; returns (index, arrays) as stored in the .npz file."""
    from ikaros_py import Runtime, load_graph

    graph = load_graph(ROOT / graph_file)
    chosen = {name: spec for name, spec in graph.instances.items() if spec.class_name in classes}
    seen: dict[str, dict[str, list]] = {name: {} for name in chosen}
    patched = {}

    def wrap(cls):
        original = cls.tick

        def tick(self):
            log = seen.get(self.name)
            if log is None:
                return original(self)
            for port, decl in type(self).inputs.items():
                value = self.__dict__.get(decl.attr)
                if value is not None:
                    log.setdefault("in:" + port, []).append(np.array(value))
            original(self)
            for port, decl in type(self).outputs.items():
                log.setdefault("out:" + port, []).append(np.array(self.__dict__[decl.attr]))
        return original, tick

    for spec in chosen.values():
        if spec.cls not in patched:
            patched[spec.cls] = wrap(spec.cls)
    try:
        for cls, (_, tick) in patched.items():
            cls.tick = tick
        rt = Runtime(graph, seed=seed)
        rt.run(ticks)
        rt.close()
    finally:
        for cls, (original, _) in patched.items():
            cls.tick = original

    arrays: dict[str, np.ndarray] = {}
    by_bytes: dict[tuple, str] = {}
    instances = {}
    for name, spec in chosen.items():
        entry = {"class": spec.class_name, "params": spec.params, "inputs": {}, "outputs": {}}
        for key, values in seen[name].items():
            arr = np.stack(values)
            ident = (arr.dtype.str, arr.shape, arr.tobytes())
            if ident not in by_bytes:
                by_bytes[ident] = f"a{len(arrays)}"
                arrays[by_bytes[ident]] = arr
            kind, port = key.split(":", 1)
            entry["inputs" if kind == "in" else "outputs"][port] = by_bytes[ident]
        instances[name] = entry
    index = {"graph": graph_file, "ticks": ticks, "seed": seed, "tick_duration": graph.tick_duration,
             "commit": _commit(), "instances": instances}
    return index, arrays


def main(names=None) -> None:
    for name in names or REFERENCES:
        graph_file, ticks, seed, classes = REFERENCES[name]
        index, arrays = record(graph_file, ticks, seed, classes)
        path = HERE / f"{name}.npz"
        np.savez_compressed(path, index=np.array(json.dumps(index, default=_plain)), **arrays)
        print(f"{path.relative_to(ROOT)}: {len(index['instances'])} instances, {len(arrays)} arrays, "
              f"{path.stat().st_size / 1024:.0f} KiB, commit {index['commit']}")


if __name__ == "__main__":
    main(sys.argv[1:])
