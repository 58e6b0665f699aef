"""PredictionError: how far a prediction is from the truth (paper Figs 6-9).

Positions in the WORLD frame, metres; the error is a Euclidean distance in metres.
"""
from __future__ import annotations

import math


from ikaros_py import Input, Module, Output, Parameter
from ikaros_py.errors import GraphError

__all__ = ["PredictionError"]


def _per_target(module):
    """(n,), n = rows of prediction"""
    return (module.input_shape("prediction")[0],)


class PredictionError(Module):
    """Euclidean distance between each predicted target position and its true position.

    Row i of `prediction` is compared with row targets[i] of `truth` (default:
    row i). error[i] = |prediction[i] - truth[targets[i], :2]| in metres;
    mean_error = the mean over the n targets. A non-finite prediction gives a
    NaN error (and a NaN mean). World frame, metres.
    """

    prediction = Input(shape=(None, 2), doc="(n, 2) predicted target positions (world m), e.g. "
                                            "AttentiveTracker.prediction or CooperativeFusion.prediction")
    truth = Input(shape=(None, None), doc="(N, 2) true positions of all robots (world m), e.g. "
                                          "EpuckSim.positions; only the first two columns are read, so "
                                          "(N, 3) poses work too")

    targets = Parameter(default=[], type="list", items="int", shape=(None,), min=0,
                        doc="the row of truth each prediction row is compared with (n indices); "
                            "[] = rows 0..n-1")

    error = Output(shape=_per_target, doc="(n,) distance between prediction and truth per target (m)")
    mean_error = Output(shape=(1,), doc="(1,) mean of error over the targets (m)")

    def init(self):
        n = self.prediction.shape[0]
        N, cols = self.truth.shape
        if n < 1:
            raise GraphError("input 'prediction' has no rows: at least one target is needed")
        if cols < 2:
            raise GraphError(f"input 'truth' has shape {self.truth.shape}: it needs at least the columns x, y")
        idx = list(self.targets) if self.targets else list(range(n))
        if not self.targets and n > N:
            raise self.parameter_error("targets", f"is not given, so prediction rows 0..{n - 1} are compared "
                                       f"with truth rows 0..{n - 1}, but truth has only {N} rows")
        if len(idx) != n:
            raise self.parameter_error("targets", f"lists {len(idx)} rows but prediction has {n}: give one "
                                       "truth row per prediction row")
        for i in idx:
            if not i < N:
                raise self.parameter_error("targets", f"has {i!r}: each entry must be a row of truth, an "
                                           f"integer in 0..{N - 1}")
        # plain Python on the ports' flat views (self.flat): two distances are ~10x cheaper than five numpy calls
        self._pairs = [(2 * k, cols * i) for k, i in enumerate(idx)]

    def tick(self):
        f = self.flat
        pred, truth, error, hypot = f.prediction, f.truth, f.error, math.hypot
        total = 0.0
        for k, (p, t) in enumerate(self._pairs):
            e = error[k] = hypot(pred[p] - truth[t], pred[p + 1] - truth[t + 1])
            total += e
        f.mean_error[0] = total / len(self._pairs)
