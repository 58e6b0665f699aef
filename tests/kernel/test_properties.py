"""Property-based tests of the loader: any document either builds or is our own error with a place."""
import tempfile
from pathlib import Path

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ikaros_py import GraphError, Runtime, load_graph, load_recording

SOURCES = {"Constant": {"value": st.one_of(st.floats(-5, 5), st.lists(st.floats(-5, 5), min_size=1, max_size=3))},
           "Counter": {"start": st.floats(-5, 5), "step": st.floats(-2, 2)},
           "Noise": {"size": st.integers(1, 3), "std": st.floats(0, 2)}}
FILTERS = {"Scale": ("x", {"factor": st.floats(-2, 2), "offset": st.floats(-1, 1)}),
           "Delay": ("x", {"ticks": st.integers(1, 4)})}


@st.composite
def feed_forward_graph(draw):
    """A valid graph: sources, then filters/sums each fed by an earlier module (delays allowed)."""
    modules, connections = {}, []
    n_src = draw(st.integers(1, 3))
    for i in range(n_src):
        cls = draw(st.sampled_from(sorted(SOURCES)))
        params = {k: draw(v) for k, v in SOURCES[cls].items() if draw(st.booleans())}
        modules[f"src{i}"] = {"class": cls, "params": params}
    for i in range(draw(st.integers(0, 5))):
        earlier = list(modules)
        if draw(st.booleans()):
            cls = draw(st.sampled_from(sorted(FILTERS)))
            port, pspec = FILTERS[cls]
            modules[f"f{i}"] = {"class": cls, "params": {k: draw(v) for k, v in pspec.items()}}
            connections.append({"from": f"{draw(st.sampled_from(earlier))}.y", "to": f"f{i}.{port}",
                                "delay": draw(st.integers(0, 3))})
        else:
            src = draw(st.sampled_from(earlier))
            modules[f"f{i}"] = {"class": "Sum"}
            connections.append({"from": f"{src}.y", "to": f"f{i}.a"})
    return {"ticks": draw(st.integers(1, 30)), "modules": modules, "connections": connections, "record": ["*"]}


def mutate(draw, doc):
    """Damage a document the way hand editing does: typos, deletions, wrong types, junk."""
    doc = yaml.safe_load(yaml.safe_dump(doc))
    junk = st.one_of(st.none(), st.integers(-3, 3), st.floats(allow_nan=True), st.text(max_size=6),
                     st.lists(st.integers(), max_size=2), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))
    kind = draw(st.sampled_from(["top", "module", "param", "conn", "delete", "junk_doc"]))
    if kind == "top":
        doc[draw(st.sampled_from(["ticks", "modules", "connections", "record", "tick_duration", "modles"]))] = draw(junk)
    elif kind == "module" and doc["modules"]:
        name = draw(st.sampled_from(sorted(doc["modules"])))
        doc["modules"][name][draw(st.sampled_from(["class", "params", "graph", "klass"]))] = draw(junk)
    elif kind == "param" and doc["modules"]:
        name = draw(st.sampled_from(sorted(doc["modules"])))
        params = doc["modules"][name].setdefault("params", {})
        params[draw(st.sampled_from(["value", "factor", "ticks", "size", "std", "nope"]))] = draw(junk)
    elif kind == "conn" and doc["connections"]:
        conn = draw(st.sampled_from(doc["connections"]))
        conn[draw(st.sampled_from(["from", "to", "delay", "dealy"]))] = draw(junk)
    elif kind == "delete" and doc["modules"]:
        del doc["modules"][draw(st.sampled_from(sorted(doc["modules"])))]
    elif kind == "junk_doc":
        doc = draw(junk)
    return doc


def _write(doc) -> Path:
    d = Path(tempfile.mkdtemp(prefix="ikprop"))
    path = d / "g.yaml"
    path.write_text(yaml.safe_dump(doc) if not isinstance(doc, str) else doc)
    return path


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_loader_builds_or_raises_a_located_graph_error(data):
    doc = mutate(data.draw, data.draw(feed_forward_graph()))
    path = _write(doc)
    try:
        rt = Runtime(load_graph(path))
        rt.run(3)
    except GraphError as exc:
        assert exc.file, f"no location: {exc}"
        assert str(exc).startswith(str(path)) or str(exc).startswith("--"), str(exc)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(feed_forward_graph(), st.integers(0, 2**31))
def test_random_feed_forward_graphs_run_and_record(doc, seed):
    path = _write(doc)
    out = path.parent / "rec"
    Runtime(load_graph(path), seed=seed).run(record=out)
    rec = load_recording(out)
    assert rec.ticks == doc["ticks"]
    assert set(rec) == {f"{name}.y" for name in doc["modules"]}
    again = path.parent / "rec2"
    Runtime(load_graph(path), seed=seed).run(record=again)
    rec2 = load_recording(again)
    for key in rec:
        assert np.array_equal(rec[key], rec2[key], equal_nan=True)
