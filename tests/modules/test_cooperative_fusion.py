"""CooperativeFusion (paper Fig. 9) through YAML graphs: k scouts' Constant predictions
and certainties stacked on the two multiple inputs.  World frame, metres."""
import math

import numpy as np
import pytest

from ikaros_py import GraphError, Runtime, check_module_class, load_graph
from ikaros_py.modules.robots.cooperative_fusion import CooperativeFusion

PLUGIN = '''
from ikaros_py.modules.robots.cooperative_fusion import CooperativeFusion as _F


class CooperativeFusion(_F):
    """Fusion (the built-in class, registered here until the catalog lists it)."""
'''


NAN, INF = float("nan"), float("inf")


def yaml_value(v):
    """A (nested) list of numbers as YAML flow text; NaN and inf as .nan and .inf."""
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(yaml_value(x) for x in v) + "]"
    if math.isnan(v):
        return ".nan"
    if math.isinf(v):
        return ".inf" if v > 0 else "-.inf"
    return repr(float(v))


def fusion_graph(write, predictions, certainties, **params):
    """A graph with one Constant per scout feeding fusion.predictions / fusion.certainties
    (method certainty, the paper's rule, unless given: the default needs sightings)."""
    params.setdefault("method", "certainty")
    write("plug.py", PLUGIN)
    lines = ["plugins: [plug.py]", "modules:"]
    conns = ["connections:"]
    for i, (p, c) in enumerate(zip(predictions, certainties)):
        lines.append(f"  p{i}: {{class: Constant, params: {{value: {yaml_value(p)}}}}}")
        lines.append(f"  c{i}: {{class: Constant, params: {{value: {yaml_value(c)}}}}}")
        conns.append(f"  - {{from: p{i}.y, to: fusion.predictions}}")
        conns.append(f"  - {{from: c{i}.y, to: fusion.certainties}}")
    opts = ", ".join(f"{k}: {v}" for k, v in params.items())
    lines.append(f"  fusion: {{class: CooperativeFusion, params: {{{opts}}}}}")
    return write("g.yaml", "\n".join(lines + conns) + "\n")


def run(write, predictions, certainties, **params):
    rt = Runtime(load_graph(fusion_graph(write, predictions, certainties, **params)))
    rt.step()
    return {k: rt[f"fusion.{k}"].copy() for k in ("prediction", "certainty", "weights")}


def test_class_passes_the_checker_and_documents_everything():
    assert check_module_class(CooperativeFusion) == []
    assert CooperativeFusion.__doc__.strip()
    for decl in [*CooperativeFusion.parameters.values(), *CooperativeFusion.inputs.values(),
                 *CooperativeFusion.outputs.values()]:
        assert decl.doc


def test_certainty_weighted_mean_is_exact(write):
    out = run(write, [[[1.0, 2.0]], [[3.0, 4.0]]], [[0.9], [0.1]])
    np.testing.assert_allclose(out["prediction"], [[0.9 * 1 + 0.1 * 3, 0.9 * 2 + 0.1 * 4]], rtol=1e-15)
    np.testing.assert_allclose(out["weights"], [[0.9], [0.1]], rtol=1e-15)
    assert out["certainty"][0] == pytest.approx(1 - (1 - 0.9) * (1 - 0.1), rel=1e-15)   # 0.91


def test_weights_are_normalised(write):
    out = run(write, [[[0.0, 0.0]], [[4.0, 8.0]]], [[0.2], [0.6]])
    np.testing.assert_allclose(out["weights"], [[0.25], [0.75]])
    np.testing.assert_allclose(out["prediction"], [[3.0, 6.0]])
    assert out["certainty"][0] == pytest.approx(1 - 0.8 * 0.4)


def test_best_picks_the_most_certain_scout(write):
    out = run(write, [[[1.0, 2.0]], [[3.0, 4.0]], [[5.0, 6.0]]], [[0.3], [0.8], [0.5]], method="best")
    np.testing.assert_array_equal(out["prediction"], [[3.0, 4.0]])
    np.testing.assert_array_equal(out["weights"], [[0.0], [1.0], [0.0]])
    assert out["certainty"][0] == 0.8


def test_mean_ignores_certainty(write):
    out = run(write, [[[1.0, 2.0]], [[3.0, 6.0]]], [[0.9], [0.1]], method="mean")
    np.testing.assert_allclose(out["prediction"], [[2.0, 4.0]])
    np.testing.assert_allclose(out["weights"], [[0.5], [0.5]])
    assert out["certainty"][0] == pytest.approx(0.5)


@pytest.mark.parametrize("method", ["certainty", "best", "mean"])
def test_all_zero_certainty_falls_back_to_the_mean_with_certainty_zero(write, method):
    out = run(write, [[[1.0, 2.0]], [[3.0, 6.0]]], [[0.0], [0.0]], method=method)
    np.testing.assert_allclose(out["prediction"], [[2.0, 4.0]])
    np.testing.assert_allclose(out["weights"], [[0.5], [0.5]])
    assert out["certainty"][0] == 0.0


def test_certainty_below_min_certainty_falls_back(write):
    out = run(write, [[[1.0, 2.0]], [[3.0, 6.0]]], [[0.001], [0.002]], min_certainty=0.01)
    np.testing.assert_allclose(out["prediction"], [[2.0, 4.0]])
    assert out["certainty"][0] == 0.0


def test_four_scouts_two_targets(write):
    preds = [[[float(i), 0.0], [0.0, float(10 * i)]] for i in range(4)]
    certs = [[0.1, 0.4], [0.2, 0.3], [0.3, 0.2], [0.4, 0.1]]
    out = run(write, preds, certs)
    assert out["prediction"].shape == (2, 2)          # n = 2 targets
    assert out["certainty"].shape == (2,)
    assert out["weights"].shape == (4, 2)
    np.testing.assert_allclose(out["weights"].sum(axis=0), [1.0, 1.0])
    c = np.array(certs)
    w = c / c.sum(axis=0)
    p = np.array(preds)
    np.testing.assert_allclose(out["prediction"], np.einsum("kn,knd->nd", w, p))
    np.testing.assert_allclose(out["certainty"], 1 - np.prod(1 - c, axis=0))
    # per target, independently: target 0 follows scout 3, target 1 scout 0
    best = run(write, preds, certs, method="best")
    np.testing.assert_array_equal(best["prediction"], [[3.0, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(best["certainty"], [0.4, 0.4])


def test_mismatched_prediction_stacks_are_refused_at_load(write):
    g = fusion_graph(write, [[[1.0, 2.0]], [[1.0, 2.0], [3.0, 4.0]]], [[0.5], [0.5, 0.5]])
    with pytest.raises(GraphError) as e:
        Runtime(load_graph(g))
    msg = str(e.value)
    assert "stacks its connections" in msg and "p0.y" in msg and "p1.y" in msg
    assert "(1, 2)" in msg and "(2, 2)" in msg
    assert str(g) in msg


def test_certainties_must_match_predictions(write):
    # two scouts' predictions but three certainties
    write("plug.py", PLUGIN)
    g = write("g2.yaml", """
        plugins: [plug.py]
        modules:
          p: {class: Constant, params: {value: [[1.0, 2.0]]}}
          c: {class: Constant, params: {value: [0.5]}}
          fusion: {class: CooperativeFusion}
        connections:
          - {from: p.y, to: fusion.predictions}
          - {from: p.y, to: fusion.predictions}
          - {from: c.y, to: fusion.certainties}
          - {from: c.y, to: fusion.certainties}
          - {from: c.y, to: fusion.certainties}
    """)
    with pytest.raises(GraphError, match=r"certainties stack 3 .* predictions stack 2"):
        Runtime(load_graph(g))


def test_certainties_of_the_wrong_length_are_refused(write):
    with pytest.raises(GraphError, match=r"certainties"):
        Runtime(load_graph(fusion_graph(write, [[[1.0, 2.0], [3.0, 4.0]]], [[0.5, 0.5, 0.5]])))


@pytest.mark.parametrize("method", ["certainty", "best", "mean"])
def test_nan_prediction_with_zero_certainty_does_not_poison(write, method):
    out = run(write, [[[NAN, NAN]], [[3.0, 4.0]], [[5.0, 6.0]]], [[0.0], [0.5], [0.5]], method=method)
    assert np.all(np.isfinite(out["prediction"]))
    np.testing.assert_allclose(out["prediction"], [[4.0, 5.0]] if method != "best" else [[3.0, 4.0]])
    assert out["weights"][0, 0] == 0.0
    assert np.isfinite(out["certainty"][0])


def test_nan_prediction_with_high_certainty_counts_as_weight_zero(write):
    out = run(write, [[[1.0, NAN]], [[3.0, 4.0]]], [[0.9], [0.2]])
    np.testing.assert_allclose(out["prediction"], [[3.0, 4.0]])
    np.testing.assert_allclose(out["weights"], [[0.0], [1.0]])
    assert out["certainty"][0] == pytest.approx(0.2)


def test_no_usable_scout_gives_nan_and_certainty_zero(write):
    out = run(write, [[[NAN, 1.0]], [[INF, 4.0]]], [[0.9], [0.2]])
    assert np.all(np.isnan(out["prediction"]))
    assert out["certainty"][0] == 0.0
    np.testing.assert_array_equal(out["weights"], [[0.0], [0.0]])


def test_certainties_are_clipped_to_unit_interval(write):
    out = run(write, [[[1.0, 2.0]], [[3.0, 4.0]]], [[1.5], [-0.5]])
    np.testing.assert_allclose(out["prediction"], [[1.0, 2.0]])
    assert out["certainty"][0] == 1.0
    assert math.isfinite(out["certainty"][0])


# -- method reliability: weights from how well past predictions matched sightings -------------

SEQUENCE = PLUGIN + '''

import numpy as _np
from ikaros_py import Module, Output, Parameter


class Sequence(Module):
    """Writes values[t] at tick t (the last one after the end)."""
    values = Parameter(default=[[0.0]], type="list", doc="one array per tick")
    y = Output(shape=lambda m: _np.asarray(m.values[0], float).shape, doc="values[t]")

    def init(self):
        self._v = _np.asarray(self.values, float)

    def tick(self):
        self.y[...] = self._v[min(self.tick_index, len(self._v) - 1)]
'''


def sequence_graph(write, preds, certs, seen, **params):
    """k scouts' per-tick predictions (ticks, k, n, 2), certainties and visibility (ticks, k, n)."""
    write("plug.py", SEQUENCE)
    preds, certs, seen = (np.asarray(a, float) for a in (preds, certs, seen))
    lines = ["plugins: [plug.py]", "modules:"]
    conns = ["connections:"]
    for i in range(preds.shape[1]):
        for name, arr, port in (("p", preds, "predictions"), ("c", certs, "certainties"), ("v", seen, "visible")):
            lines.append(f"  {name}{i}: {{class: Sequence, params: {{values: {yaml_value(arr[:, i].tolist())}}}}}")
            conns.append(f"  - {{from: {name}{i}.y, to: fusion.{port}}}")
    opts = ", ".join(f"{k}: {v}" for k, v in params.items())
    lines.append(f"  fusion: {{class: CooperativeFusion, params: {{{opts}}}}}")
    g = write("g.yaml", "\n".join(lines + conns) + "\n")
    rt = Runtime(load_graph(g))
    out = []
    for _ in range(len(preds)):
        rt.step()
        out.append({k: rt[f"fusion.{k}"].copy() for k in ("prediction", "certainty", "weights", "error")})
    rt.close()
    return out


def _history(n_learn=20, miss=0.5):
    """Scout 0 sees the target at (t, 0) for n_learn ticks; scout 1, not seeing it, predicts it
    `miss` m off; scout 2 predicts it exactly. Then nobody sees it: all three equally certain,
    scout 0 and 2 predict (10, 0), scout 1 (10, 1)."""
    preds, certs, seen = [], [], []
    for t in range(n_learn):
        preds.append([[[t, 0.0]], [[t, miss]], [[t, 0.0]]])
        certs.append([[1.0], [0.6], [0.6]])
        seen.append([[1.0], [0.0], [0.0]])
    preds.append([[[10.0, 0.0]], [[10.0, 1.0]], [[10.0, 0.0]]])
    certs.append([[0.6], [0.6], [0.6]])
    seen.append([[0.0], [0.0], [0.0]])
    return preds, certs, seen


def test_reliability_learns_each_scouts_error_against_sightings_by_others(write):
    out = sequence_graph(write, *_history(miss=0.5))
    # scout 1 was 0.5 m off at every sighting by scout 0, scout 2 exact; scout 0 saw it itself
    np.testing.assert_allclose(out[-1]["error"][:, 0], [0.0, 0.5, 0.0], atol=1e-12)
    # a sighting wins while it lasts: the seeing scout's prediction, whatever the others say
    np.testing.assert_allclose(out[5]["prediction"][0], [5.0, 0.0], atol=1e-6)


def test_reliability_down_weights_a_scout_that_was_wrong_where_certainty_cannot(write):
    preds, certs, seen = _history(miss=0.5)
    rel = sequence_graph(write, preds, certs, seen)[-1]
    cert = sequence_graph(write, preds, certs, seen, method="certainty")[-1]
    assert cert["prediction"][0, 1] == pytest.approx(1 / 3)            # equal certainty: the mean
    w = rel["weights"][:, 0]
    e2 = 0.03 ** 2
    np.testing.assert_allclose(w, np.array([1 / e2, 1 / (e2 + 0.25), 1 / e2]) / (2 / e2 + 1 / (e2 + 0.25)))
    assert rel["prediction"][0, 1] < 0.01                              # follows scouts 0 and 2


def test_reliability_uses_certainty_to_the_power(write):
    preds = [[[[0.0, 0.0]], [[1.0, 0.0]]]]
    out = sequence_graph(write, preds, [[[0.9], [0.45]]], [[[0.0], [0.0]]], certainty_power=2)[-1]
    np.testing.assert_allclose(out["weights"][:, 0], [0.8, 0.2])       # 0.81 : 0.2025, no history yet
    assert out["certainty"][0] == pytest.approx(1 - 0.1 * 0.55)


def test_reliability_is_the_default_and_needs_visible(write):
    assert CooperativeFusion.parameters["method"].default == "reliability"
    g = fusion_graph(write, [[[1.0, 2.0]], [[3.0, 4.0]]], [[0.9], [0.1]], method="reliability")
    with pytest.raises(GraphError, match="visible"):
        Runtime(load_graph(g))
