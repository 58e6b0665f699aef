"""PredictionError (paper Figs 6-9): distance between predicted and true positions, world m."""
import math

import numpy as np
import pytest

from ikaros_py import GraphError, Runtime, check_module_class, load_graph
from ikaros_py.modules.measure.prediction_error import PredictionError
from ikaros_py.testing import ModuleHarness

TRUTH = np.array([[0.0, 0.0], [1.0, 1.0], [-2.0, 3.0], [0.5, -0.5]])    # 4 robots


def harness(prediction, truth=TRUTH, **params):
    return ModuleHarness(PredictionError, params=params,
                         inputs={"prediction": np.asarray(prediction, float), "truth": np.asarray(truth, float)})


def test_class_passes_the_checker_and_documents_everything():
    assert check_module_class(PredictionError) == []
    assert PredictionError.__doc__.strip()
    for decl in [*PredictionError.parameters.values(), *PredictionError.inputs.values(),
                 *PredictionError.outputs.values()]:
        assert decl.doc


def test_exact_distances_rows_in_order():
    h = harness([[3.0, 4.0], [1.0, 1.0]]).step()
    np.testing.assert_array_equal(h["error"], [5.0, 0.0])
    assert h["mean_error"][0] == 2.5


def test_targets_map_prediction_rows_to_truth_rows():
    h = harness([[-2.0, 0.0], [0.5, 0.5], [0.0, 0.0]], targets=[2, 3, 2]).step()
    np.testing.assert_allclose(h["error"], [3.0, 1.0, math.hypot(2.0, 3.0)], rtol=1e-15)
    assert h["mean_error"][0] == pytest.approx((4.0 + math.hypot(2.0, 3.0)) / 3)


def test_follows_changing_inputs_and_reads_x_y_of_poses():
    poses = np.array([[0.0, 0.0, 1.0], [1.0, 1.0, -2.0]])
    h = harness([[1.0, 1.0]], truth=poses, targets=[1]).step()
    assert h["error"][0] == 0.0
    h.step(truth=[[0.0, 0.0, 0.0], [4.0, 5.0, 3.0]])
    assert h["error"][0] == 5.0 and h["mean_error"][0] == 5.0


def test_nan_prediction_gives_nan():
    h = harness([[np.nan, 0.0], [1.0, 1.0]]).step()
    assert math.isnan(h["error"][0]) and h["error"][1] == 0.0
    assert math.isnan(h["mean_error"][0])


@pytest.mark.parametrize("targets, match", [
    ([0], r"targets.*lists 1 rows but prediction has 2"),
    ([0, 1, 2], r"targets.*lists 3 rows but prediction has 2"),
    ([0, 4], r"targets.*4.*0\.\.3"),
    ([-1, 0], r"targets.*entry \[0\] must be >= 0, got -1"),
    ([0, 1.5], r"targets.*1\.5"),
    ([True, 0], r"targets.*True"),
])
def test_bad_targets_are_graph_errors(targets, match):
    with pytest.raises(GraphError, match=match):
        harness([[0.0, 0.0], [1.0, 1.0]], targets=targets)


def test_more_predictions_than_robots_without_targets():
    with pytest.raises(GraphError, match=r"truth has only 4 rows"):
        harness(np.zeros((5, 2)))


def test_in_a_graph_with_its_place(write):
    write("plug.py", '''
from ikaros_py.modules.measure.prediction_error import PredictionError as _E


class PredictionError(_E):
    """PredictionError (the built-in class, registered here until the catalog lists it)."""
''')
    g = write("g.yaml", """
        plugins: [plug.py]
        modules:
          pred:  {class: Constant, params: {value: [[3.0, 4.0]]}}
          truth: {class: Constant, params: {value: [[9.0, 9.0], [0.0, 0.0]]}}
          err:   {class: PredictionError, params: {targets: [1]}}
        connections:
          - {from: pred.y, to: err.prediction}
          - {from: truth.y, to: err.truth}
    """)
    rt = Runtime(load_graph(g))
    rt.step()
    assert rt["err.error"][0] == 5.0 and rt["err.mean_error"][0] == 5.0
    bad = write("bad.yaml", g.read_text().replace("targets: [1]", "targets: [2]"))
    with pytest.raises(GraphError) as e:
        Runtime(load_graph(bad))
    assert f"{bad}:5" in str(e.value) and "targets" in str(e.value)
