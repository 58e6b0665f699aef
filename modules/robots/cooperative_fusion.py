"""CooperativeFusion: the scouts' predictions pooled (paper section 3.2, Fig. 9).

"the robots different prediction is weighed together depending on their certainty
of the target position" (method ``certainty``, the paper's rule).  The paper adds: "no
feedback on how well the prediction worked was used.  This feedback is necessarily
for an optimal merging".  Method ``reliability`` (the default) is that feedback: each
scout's weight for a target is its certainty divided by how wrong its predictions of
that target recently were, judged against sightings of the target by any scout (no
ground truth).  A certainty says how sure a scout's own model is; it cannot say that
the model is wrong (a scout that learned a wrong association is certain of it).

Positions are in the frame of the inputs (the WORLD frame, metres, for the scouts);
certainties are in [0, 1]; times in ticks.
"""
from __future__ import annotations

import numpy as np

from ikaros_py import Input, Module, Output, Parameter, State, Transient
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
    """Pools k scouts' predictions of n targets by certainty and track record (paper Fig. 9).

    Connect each scout's AttentiveTracker.prediction to `predictions` and its
    certainty to `certainties`, in the same scout order (both stack in the order
    the graph lists the connections). A scout's row counts for a target only
    where its prediction and certainty are finite; its certainty is clipped to
    [0, 1] and is the weight c_i (non-finite: weight 0).
    method reliability (default; needs `visible`):
      weight w_i = c_i**certainty_power / (error_scale**2 + m_i),
      m_i the scout's mean squared prediction error for the target (m^2), 0 while the
      scout itself sees it. m_i learns at ticks when some scout sees the target and
      scout i does not: the sighting z (the mean prediction of the scouts that see it,
      i.e. where they see it) is compared with scout i's prediction,
      m_i += rate * (|p_i - z|**2 - m_i), rate = max(1/count, 1/reliability_time) (a
      plain mean over the first comparisons, then an exponential memory). Before any
      comparison m_i = 0 (the certainty rule). prediction = sum w_i p_i / sum w_i;
      certainty = 1 - prod(1 - c_i) as for certainty. Outputs `error` (k, n): sqrt(m_i).
    method certainty (the paper): prediction = sum c_i p_i / sum c_i; certainty = 1 - prod(1 - c_i),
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
    visible = Input(shape=(None, None), multiple=True, optional=True,
                    doc="(k, n) stacked: one connection per scout, its AttentiveTracker.visible (n,) (1 while "
                        "the scout sees the target), same scout order; needed by method reliability")

    method = Parameter(default="reliability", choices=["reliability", "certainty", "best", "mean"], live=True,
                       doc="reliability: certainty over recent prediction error against sightings (needs "
                           "visible); certainty: certainty-weighted mean (the paper); best: the most certain "
                           "scout; mean: plain mean (changeable while running; the track record is kept "
                           "whenever visible is connected)")
    error_scale = Parameter(default=0.03, min=1e-9,
                            doc="method reliability: m; a scout's squared error counts against it beyond "
                                "error_scale**2 (about the error of a good hidden prediction)")
    certainty_power = Parameter(default=16.0, min=0.0,
                                doc="method reliability: weights are c**certainty_power / (error_scale**2 + m); "
                                    "a high power lets the freshest sighting win (measured: 16 beats 1 and 8)")
    reliability_time = Parameter(default=500.0, min=1.0,
                                 doc="method reliability: ticks over which past prediction errors are "
                                     "remembered (exponential memory; about a lap of the guards)")
    min_certainty = Parameter(default=1e-6, min=0.0,
                              doc="where every scout's certainty is below this, use the plain mean with "
                                  "certainty 0")

    prediction = Output(shape=_points, doc="(n, 2) the pooled prediction of each target (world m); NaN "
                                           "where no scout has a finite prediction")
    certainty = Output(shape=_values, doc="(n,) the pooled certainty in [0, 1] (see method)")
    weights = Output(shape=_weights, doc="(k, n) the normalised weight given to each scout's prediction "
                                         "of each target (columns sum to 1, or 0 with no usable scout)")
    error = Output(shape=_weights, doc="(k, n) method reliability: each scout's recent RMS prediction error "
                                       "for each target against sightings (m); 0 before any comparison")

    _m = State(doc="(k, n) each scout's running mean squared error against sightings, m^2")
    _count = State(doc="(k, n) comparisons so far")
    _usable, _f3, _fb, _c, _w, _p, _wp, _maxc, _sum, _fallback, _none, _b, _best = \
        (Transient(doc="scratch") for _ in range(13))
    _sees, _learn, _seen, _nsee, _z, _d, _e2, _rate = (Transient(doc="scratch") for _ in range(8))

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
        if self.method == "reliability" and self.visible is None:
            raise GraphError("method reliability needs the input 'visible': connect each scout's "
                             "AttentiveTracker.visible, in the same scout order as predictions")
        if self.visible is not None:
            if self.visible.shape != (k, n):
                raise GraphError(f"visible stacks {self.visible.shape[0]} connections of shape "
                                 f"{self.visible.shape[1:]} but predictions stack {k} of shape ({n}, 2)")
        self._m = np.zeros((k, n))            # mean squared error against sightings (m^2)
        self._count = np.zeros((k, n))        # comparisons so far
        self._sees = np.zeros((k, n), bool)
        self._learn = np.zeros((k, n), bool)
        self._seen = np.zeros(n, bool)
        self._nsee = np.zeros(n)
        self._z = np.zeros((n, 2))            # the sighting: mean position where scouts see it
        self._d = np.zeros((k, n, 2))
        self._e2 = np.zeros((k, n))
        self._rate = np.zeros((k, n))
        self._floor = 1.0 / self.reliability_time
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
        if self.visible is not None:           # the track record, whatever the method (it may change live)
            self._update_reliability(usable)
        if self.method == "reliability" and self.visible is not None:
            np.add(self._m, self.error_scale ** 2, out=w)
            np.copyto(w, self.error_scale ** 2, where=self._sees)   # a sighting is not a guess
            np.power(c, self.certainty_power, out=self._wp[..., 1])
            np.divide(self._wp[..., 1], w, out=w)
            np.subtract(1.0, c, out=self._wp[..., 0])
            np.prod(self._wp[..., 0], axis=0, out=self.certainty)
            np.subtract(1.0, self.certainty, out=self.certainty)
        elif self.method in ("certainty", "reliability"):   # reliability switched on live without visible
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

    def _update_reliability(self, usable) -> None:
        """Compare each scout that does not see a target with where the others see it now."""
        sees, learn = self._sees, self._learn
        np.greater(self.visible, 0.5, out=sees)
        np.logical_and(sees, usable, out=sees)
        np.any(sees, axis=0, out=self._seen)
        np.sqrt(self._m, out=self.error)
        if not self._seen.any():
            return
        np.sum(sees, axis=0, out=self._nsee)
        np.multiply(self._p, sees[..., None], out=self._d)
        np.sum(self._d, axis=0, out=self._z)
        np.maximum(self._nsee, 1.0, out=self._nsee)
        np.divide(self._z, self._nsee[:, None], out=self._z)
        np.logical_not(sees, out=learn)                  # scouts guessing ...
        np.logical_and(learn, usable, out=learn)
        np.logical_and(learn, self._seen[None, :], out=learn)   # ... where another sees the target
        np.subtract(self._p, self._z[None, :, :], out=self._d)
        np.multiply(self._d, self._d, out=self._d)
        np.add(self._d[..., 0], self._d[..., 1], out=self._e2)
        np.add(self._count, learn, out=self._count)
        np.maximum(self._count, 1.0, out=self._rate)
        np.divide(1.0, self._rate, out=self._rate)
        np.maximum(self._rate, self._floor, out=self._rate)
        np.subtract(self._e2, self._m, out=self._e2)
        np.multiply(self._e2, self._rate, out=self._e2)
        np.add(self._m, self._e2, out=self._m, where=learn)
        np.sqrt(self._m, out=self.error)
