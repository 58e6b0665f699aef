"""graphs/moving_scouts.yaml: multi_agent.yaml's system with a VantagePoint per scout.  It loads and
runs; with move: false it is multi_agent.yaml bit for bit; with move on, the scouts that chose a
point drive there while the guards keep going (short runs: the decision moved to tick 200)."""
from pathlib import Path

import numpy as np

from ikaros_py import Runtime, load_graph

GRAPHS = Path(__file__).parents[2] / "graphs"
EARLY = {f"vantage{k}.settle_ticks": 200 for k in range(1, 5)}


def _run(name, ticks, overrides, signals):
    rt = Runtime(load_graph(GRAPHS / name, overrides=overrides), seed=0)
    out = {s: [] for s in signals}
    for _ in range(ticks):
        rt.executor.step(1)
        for s in signals:
            out[s].append(rt[s].copy())
    modules = rt.built.modules
    rt.close()
    return {s: np.array(v) for s, v in out.items()}, modules


def test_still_scouts_are_the_paper_system_bit_for_bit():
    signals = ["sim.poses", "scout1.error.error", "scout3.attentive_tracker.prediction", "fusion.prediction"]
    still, modules = _run("moving_scouts.yaml", 300, {"move": False, **EARLY}, signals)
    paper, _ = _run("multi_agent.yaml", 300, {}, signals)
    for s in signals:
        assert still[s].tobytes() == paper[s].tobytes(), s
    # they did decide (and would have gone somewhere), they just stay
    assert any(np.isfinite(modules[f"vantage{k}"].best).all() for k in range(1, 5))


def test_moving_scouts_drive_to_their_points_and_the_guards_keep_going():
    moving, modules = _run("moving_scouts.yaml", 320, EARLY, ["sim.poses", "sim.laps"])
    poses = moving["sim.poses"]
    goals = {k: modules[f"vantage{k}"].goal for k in range(1, 5)}
    movers = [k for k, g in goals.items() if np.isfinite(g).all()]
    assert movers                                         # at least one scout chose to move
    for k, goal in goals.items():
        row = k + 1
        assert np.array_equal(poses[:201, row], np.broadcast_to(poses[0, row], (201, 3)))  # still until then
        if k in movers:
            assert np.linalg.norm(poses[-1, row, :2] - goal) <= 0.01 + 1e-9
        else:
            assert np.array_equal(poses[-1, row], poses[0, row])
    guards = np.linalg.norm(np.diff(poses[:, :2, :2], axis=0), axis=2)
    assert guards[200:].mean() > 0.008                    # ~0.01 m per tick: nobody blocks them
