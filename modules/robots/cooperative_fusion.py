"""CooperativeFusion: the scouts' predictions pooled by certainty (paper section 3.2, Fig. 9).

"the robots different prediction is weighed together depending on their certainty
of the target position."  Positions are in the frame of the inputs (the WORLD
frame, metres, for the scouts); certainties are in [0, 1].
"""
from __future__ import annotations

import numpy as np

from ikaros_py import Input, Module, Output, Parameter
from ikaros_py.errors import GraphError

__all__ = ["CooperativeFusion"]


def _points(module):
    """(n, 2), n = targets per scout (predictions is (k, n, 2))"""
    return (module.input_shape("predictions")[1], 2)


def _values(module):
    """(n,), n = targets per scout"""
    return (module.input_shape("predictions")[1],)


def _weights(module):
    """(k, n): one row per scout"""
    return tuple(module.input_shape("predictions")[:2])


class CooperativeFusion(Module):
    """Pools k scouts' predictions of n targets, weighted by certainty (paper Fig. 9).

    Connect each scout's AttentiveTracker.prediction to `predictions` and its
    certainty to `certainties`, in the same scout order (both stack in the order
    the graph lists the connections). A scout's row counts for a target only
    where its prediction and certainty are finite; its certainty is clipped to
    [0, 1] and is the weight c_i (non-finite: weight 0).
    method certainty: prediction = sum c_i p_i / sum c_i; certainty = 1 - prod(1 - c_i),
      the probability that at least one scout is right if their evidence is independent.
    method best: the prediction of the most certain scout (ties: the first listed);
      certainty = max c_i.
    method mean: the plain mean of the usable predictions; certainty = mean c_i over all k.
    Where every c_i < min_certainty (or all are 0), any method falls back to the plain
    mean of the usable predictions, with certainty 0. Where no scout has a usable
    prediction: prediction NaN, certainty 0, weights 0.
    weights: the normalised weight of each scout's prediction (columns sum to 1).
    Positions in the inputs' frame (world m); certainties in [0, 1].
    """

    predictions = Input(shape=(None, None, 2), multiple=True,
                        doc="(k, n, 2) stacked: one connection per scout, its AttentiveTracker.prediction "
                            "(n, 2) (world m)")
    certainties = Input(shape=(None, None), multiple=True,
                        doc="(k, n) stacked: one connection per scout, its AttentiveTracker.certainty (n,), "
                            "in the same scout order as predictions")

    method = Parameter(default="certainty", choices=["certainty", "best", "mean"],
                       doc="certainty: certainty-weighted mean; best: the most certain scout; mean: plain mean")
    min_certainty = Parameter(default=1e-6, min=0.0,
                              doc="where every scout's certainty is below this, use the plain mean with "
                                  "certainty 0")

    prediction = Output(shape=_points, doc="(n, 2) the pooled prediction of each target (world m); NaN "
                                           "where no scout has a finite prediction")
    certainty = Output(shape=_values, doc="(n,) the pooled certainty in [0, 1] (see method)")
    weights = Output(shape=_weights, doc="(k, n) the normalised weight given to each scout's prediction "
                                         "of each target (columns sum to 1, or 0 with no usable scout)")

    def init(self):
        k, n = self.predictions.shape[:2]
        if self.certainties.shape != (k, n):
            raise GraphError(f"certainties stack {self.certainties.shape[0]} connections of shape "
                             f"{self.certainties.shape[1:]} but predictions stack {k} of shape ({n}, 2): "
                             f"connect one certainty ({n},) per prediction, in the same scout order")
        self._usable = np.zeros((k, n), bool)
        self._f3 = np.zeros((k, n, 2), bool)
        self._fb = np.zeros((k, n), bool)
        self._c = np.zeros((k, n))            # clipped certainty, 0 where unusable
        self._w = np.zeros((k, n))            # unnormalised weights
        self._p = np.zeros((k, n, 2))         # predictions, 0 where unusable
        self._wp = np.zeros((k, n, 2))
        self._maxc = np.zeros(n)
        self._sum = np.zeros(n)
        self._fallback = np.zeros(n, bool)
        self._none = np.zeros(n, bool)
        self._b = np.zeros(n, bool)
        self._best = np.zeros(n, np.intp)
        self._cols = np.arange(n)
        self.prediction[...] = np.nan

    def tick(self):
        pred, usable, c, w = self.predictions, self._usable, self._c, self._w
        # usable: finite prediction and certainty
        np.isfinite(pred, out=self._f3)
        np.logical_and(self._f3[..., 0], self._f3[..., 1], out=usable)
        np.isfinite(self.certainties, out=self._fb)
        np.logical_and(usable, self._fb, out=usable)
        np.logical_not(usable, out=self._fb)
        np.clip(self.certainties, 0.0, 1.0, out=c)
        np.copyto(c, 0.0, where=self._fb)
        np.copyto(self._p, pred)
        np.copyto(self._p, 0.0, where=self._fb[..., None])

        # per-method weights and certainty
        if self.method == "certainty":
            np.copyto(w, c)
            np.subtract(1.0, c, out=self._wp[..., 0])
            np.prod(self._wp[..., 0], axis=0, out=self.certainty)
            np.subtract(1.0, self.certainty, out=self.certainty)
        elif self.method == "best":
            np.argmax(c, axis=0, out=self._best)
            w.fill(0.0)
            w[self._best, self._cols] = 1.0
            np.max(c, axis=0, out=self.certainty)
        else:
            np.copyto(w, usable)
            np.mean(c, axis=0, out=self.certainty)

        # fallback: nobody certain enough -> plain mean of the usable ones, certainty 0
        np.max(c, axis=0, out=self._maxc)
        np.less(self._maxc, self.min_certainty, out=self._fallback)
        np.less_equal(self._maxc, 0.0, out=self._b)
        np.logical_or(self._fallback, self._b, out=self._fallback)
        if self._fallback.any():
            np.copyto(w, usable, where=self._fallback)
            np.copyto(self.certainty, 0.0, where=self._fallback)

        # normalise and pool
        np.sum(w, axis=0, out=self._sum)
        np.less_equal(self._sum, 0.0, out=self._none)      # no usable scout for this target
        np.copyto(self._sum, 1.0, where=self._none)
        np.divide(w, self._sum, out=self.weights)
        np.multiply(self._p, self.weights[..., None], out=self._wp)
        np.sum(self._wp, axis=0, out=self.prediction)
        if self._none.any():
            np.copyto(self.prediction, np.nan, where=self._none[:, None])
            np.copyto(self.certainty, 0.0, where=self._none)
