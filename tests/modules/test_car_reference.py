"""The car graphs' trackers give what they gave before they were made faster.

`reference_recordings/graphs/car_trackers.npz` (whole-graph outputs; the folder above it holds
the per-module references) holds every output of `attentive_tracker`, `kalman_tracker` and
`last_seen_tracker` over 600 ticks (seed 3) of car_color, car_motion and car_uturn, made by
`tracker_outputs` below at commit bbfa2ee, the last one before the trackers' shared code moved
to plain floats on flat views.  To re-make it (only for a deliberate change of behaviour):
`python tests/modules/test_car_reference.py`.
"""
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import Runtime, load_graph

ROOT = Path(__file__).parents[2]
REFERENCE = Path(__file__).parent / "reference_recordings" / "graphs" / "car_trackers.npz"
GRAPHS = ("car_color", "car_motion", "car_uturn")
TRACKERS = ("attentive_tracker", "kalman_tracker", "last_seen_tracker")
TICKS, SEED = 600, 3


def tracker_outputs(graph: str) -> dict[str, np.ndarray]:
    """{"graph/instance.output": (ticks, ...) array} of every tracker output in ``graph``."""
    rt = Runtime(load_graph(ROOT / "graphs" / f"{graph}.yaml"), seed=SEED)
    names = [n for n in rt.outputs if n.split(".")[0] in TRACKERS]
    trace = {n: [] for n in names}
    try:
        for _ in range(TICKS):
            rt.step()
            for n in names:
                trace[n].append(np.array(rt[n]))
    finally:
        rt.close()
    return {f"{graph}/{n}": np.array(v) for n, v in trace.items()}


@pytest.mark.parametrize("graph", GRAPHS)
def test_car_trackers_match_the_reference(graph):
    ref = np.load(REFERENCE)
    got = tracker_outputs(graph)
    expected = sorted(k for k in ref.files if k.startswith(graph + "/"))
    # every output the reference holds is still there (an output added since, as the trackers'
    # `watch`, is not in it)
    assert expected and set(expected) <= set(got)
    for name in expected:
        a, b = ref[name], got[name]
        assert a.shape == b.shape, name
        if a.dtype.kind in "iub" or np.array_equal(a, np.round(a), equal_nan=True):
            assert np.array_equal(a, b, equal_nan=True), name      # discrete outputs: identical
        else:
            np.testing.assert_allclose(b, a, rtol=0, atol=1e-9, equal_nan=True, err_msg=name)


if __name__ == "__main__":
    out = {}
    for g in GRAPHS:
        out.update(tracker_outputs(g))
    np.savez_compressed(REFERENCE, **out)
    print(f"wrote {REFERENCE} ({len(out)} signals)")
