"""Results do not change: modules replayed on recorded inputs give the recorded outputs.

The references in tests/modules/reference_recordings/ (made by its record.py with the code of the
commit named in each file) hold, tick by tick, the inputs and outputs of every instance
of the classes being made faster.  Each instance is rebuilt here with its parameters,
seed and full name (so its rng draws the same numbers), fed the recorded inputs one tick
at a time, and must write the recorded outputs: within 1e-9, and integer-valued outputs
(laps, visibility, modes) exactly.
"""
import json
from pathlib import Path

import numpy as np
import pytest

from ikaros_py.plugins import Registry
from ikaros_py.testing import ModuleHarness

HERE = Path(__file__).parent / "reference_recordings"
FILES = sorted(HERE.glob("*.npz"))


def _load(path):
    data = np.load(path)
    return json.loads(str(data["index"])), data


def _cases():
    for path in FILES:
        index, _ = _load(path)
        for name in index["instances"]:
            yield pytest.param(path, name, id=f"{path.stem}:{name}")


def test_there_are_references():
    assert FILES and all(_load(p)[0]["instances"] for p in FILES)


@pytest.mark.parametrize("path, name", list(_cases()))
def test_module_replays_its_reference(path, name):
    index, data = _load(path)
    entry = index["instances"][name]
    cls = Registry().get(entry["class"])
    inputs = {port: data[key] for port, key in entry["inputs"].items()}
    outputs = {port: data[key] for port, key in entry["outputs"].items()}
    h = ModuleHarness(cls, params=entry["params"], inputs={p: v[0] for p, v in inputs.items()},
                      seed=index["seed"], tick_duration=index["tick_duration"], name=name)
    # integer-valued over the whole run: laps, visibility, modes
    discrete = {port for port, v in outputs.items() if np.array_equal(v, np.round(v), equal_nan=True)}
    for t in range(index["ticks"]):
        h.step(**{p: v[t] for p, v in inputs.items()})
        for port, want in outputs.items():
            got = h[port]
            if port in discrete:
                assert np.array_equal(got, want[t], equal_nan=True), (name, port, t, got, want[t])
            else:
                np.testing.assert_allclose(got, want[t], rtol=0, atol=1e-9, err_msg=f"{name}.{port} tick {t}")
