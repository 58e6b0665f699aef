"""VisualFilter's compiled batch (modules/robots/visual_filter_batch.py): it calls the plain
geometry functions, compiled from the same source, and keeps Numba's disk cache only while
their source is the one it was made from."""
from pathlib import Path

from ikaros_py import load_graph
from ikaros_py.modules.robots import visual_filter_batch as batch
from ikaros_py.modules.robots.visual_filter import VisualFilter

GRAPHS = Path(__file__).parents[2] / "graphs"


def test_the_geometry_digest_is_the_geometry_s_source():
    """A change to the geometry the batch compiles in must update GEOMETRY_DIGEST (in the batch's
    file, which is what makes Numba drop its cached copy): the value to write is this one."""
    assert batch.geometry_digest() == batch.GEOMETRY_DIGEST, batch.geometry_digest()


def test_a_changed_geometry_is_compiled_without_the_cache(monkeypatch):
    seen = {}
    import numba

    def njit(**options):
        seen.update(options)
        return lambda fn: fn
    monkeypatch.setattr(numba, "njit", njit)
    monkeypatch.setattr(batch, "_COMPILED", [])
    monkeypatch.setattr(batch, "GEOMETRY_DIGEST", "0" * 16)
    assert batch.compiled_visual_filters() is batch.visual_filters and seen["cache"] is False
    monkeypatch.setattr(batch, "_COMPILED", [])
    monkeypatch.setattr(batch, "GEOMETRY_DIGEST", batch.geometry_digest())
    batch.compiled_visual_filters()
    assert seen["cache"] is True


def test_filters_with_places_and_without_batch_apart_and_match_the_plain_ones(monkeypatch, lockstep):
    """multi_agent's filters judge places (the trackers' watch): one batch; with robots_occlude off
    for two of them, two batches; headings from the robot heads; 700 ticks bit for bit."""
    monkeypatch.setattr(VisualFilter, "batch_min_instances", 2)
    made = []
    real = batch.VisualFilterBatch.__init__

    def recording(self, instances, kernel=None):
        made.append([m.name for m in instances])
        real(self, instances, kernel)
    monkeypatch.setattr(batch.VisualFilterBatch, "__init__", recording)
    overrides = {"scout3.visual_filter.robots_occlude": "false", "scout4.visual_filter.robots_occlude": "false"}
    _, batched = lockstep(load_graph(GRAPHS / "multi_agent.yaml", overrides=overrides), 700)
    assert made == [["scout1.visual_filter", "scout2.visual_filter"], ["scout3.visual_filter", "scout4.visual_filter"]]
    assert all(batched.built.modules[f"scout{i}.visual_filter"].places is not None for i in range(1, 5))


def test_without_numba_the_filters_tick_one_by_one(monkeypatch, lockstep):
    monkeypatch.setattr(VisualFilter, "batch_min_instances", 2)
    monkeypatch.setattr(batch, "_COMPILED", [None])
    _, batched = lockstep(load_graph(GRAPHS / "multi_agent.yaml"), 100)
    assert all(cls != "VisualFilter" for cls, _ in batched.executor.batches)
