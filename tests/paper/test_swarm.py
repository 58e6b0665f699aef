"""graphs/swarm.yaml: N scouts on a grid, M guards at even phases, built by count: and
pattern connections."""
from pathlib import Path

import numpy as np

from ikaros_py import Runtime, load_graph, load_recording
from ikaros_py.cli import main

ROOT = Path(__file__).parents[2]
SWARM = ROOT / "graphs" / "swarm.yaml"


def test_forty_scouts_and_two_guards_by_default():
    g = load_graph(SWARM)
    vfs = [n for n in g.instances if n.endswith(".visual_filter")]
    assert vfs == [f"scout{k}.visual_filter" for k in range(1, 41)]
    assert [g.instances[n].params["self_index"] for n in vfs] == list(range(2, 42))
    assert all(g.instances[n].params["targets"] == [0, 1] for n in vfs)
    sim = g.instances["sim"].params
    assert len(sim["robots"]) == 42 and sim["start"] == [0.0, 0.5]
    fusion_inputs = [c for c in g.connections if c.target == "fusion"]
    assert len(fusion_inputs) == 120                     # prediction, certainty and visible of every scout


def test_set_scouts_and_guards_runs_and_records_every_scout(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(SWARM), "--set", "scouts=8", "--set", "guards=4", "--ticks", "60",
                 "--record", str(out)]) == 0
    rec = load_recording(out)
    assert {f"scout{k}.error.error" for k in range(1, 9)} | {"fusion_error.error"} <= set(rec)
    assert np.asarray(rec["scout8.error.error"]).shape == (60, 4)
    assert np.asarray(rec["fusion_error.error"]).shape == (60, 4)
    p = np.asarray(rec["sim.positions"])[0]
    assert p.shape == (12, 2)
    # guards at even phases of the 4.6 m loop: 1.15 m of arc apart, on its corners here
    np.testing.assert_allclose(p[:4], [[-0.8, 0.1], [0.35, 0.1], [0.8, 0.8], [-0.35, 0.8]], atol=1e-12)
    # scouts on the grid below the wall, none overlapping
    assert np.all(p[4:, 1] < 0.0)
    gaps = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1)) + np.eye(12)
    assert gaps.min() >= 2 * 0.037


def test_the_pooled_prediction_is_finite_over_a_lap_with_many_guards():
    rt = Runtime(load_graph(SWARM, overrides={"scouts": "6", "guards": "3"}))
    rt.run(500)
    assert np.all(np.isfinite(rt["fusion_error.error"]))
    assert rt["fusion.prediction"].shape == (3, 2)
