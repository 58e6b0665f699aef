"""Hot paths allocate nothing large per tick in steady state (tracemalloc sees numpy's buffers).

A full 640x480 frame is 0.9 MB as uint8 and 7 MB as float64; the limit below (256 KB of
peak traced memory over 50 ticks, recording included) catches any per-tick frame-sized
temporary while leaving room for the small arrays cv2.KalmanFilter returns.
"""
from pathlib import Path

import pytest

from ikaros_py import Runtime, load_graph

GRAPHS = Path(__file__).parents[2] / "graphs"


@pytest.mark.parametrize("graph", ["car_color.yaml", "car_motion.yaml", "car_uturn.yaml", "demo.yaml",
                                   "multi_agent.yaml"])
def test_steady_state_ticks_allocate_no_frames(graph, tmp_path, peak_allocation):
    rt = Runtime(load_graph(GRAPHS / graph))
    rt.run(60, record=tmp_path / "warm")          # warm up: caches, first sightings, first events
    peak = peak_allocation(rt.step, 50)
    rt.close()
    assert peak < 256 * 1024, f"{graph}: {peak / 1024:.0f} KB allocated at peak during 50 ticks"
