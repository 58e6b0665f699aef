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

from array import array
from math import isfinite, nan, sqrt

import numpy as np

from ikaros_py import Input, Module, Output, Parameter, State
from ikaros_py.errors import GraphError
from ikaros_py.flat import flat_view

from ..rules import paper, rules_parameter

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

    rules = rules_parameter()
    method = Parameter(default="reliability", choices=["reliability", "certainty", "best", "mean"], live=True,
                       default_when=paper("certainty"),
                       doc="reliability: certainty over recent prediction error against sightings (needs "
                           "visible); certainty: certainty-weighted mean (the paper); best: the most certain "
                           "scout; mean: plain mean (changeable while running; the track record is kept "
                           "whenever visible is connected)")
    error_scale = Parameter(default=0.03, min=1e-9,
                            doc="method reliability: m; a scout's squared error counts against it beyond "
                                "error_scale**2 (about the error of a good hidden prediction)", unit="m")
    certainty_power = Parameter(default=16.0, min=0.0,
                                doc="method reliability: weights are c**certainty_power / (error_scale**2 + m); "
                                    "a high power lets the freshest sighting win (measured: 16 beats 1 and 8)")
    reliability_time = Parameter(default=500.0, min=1.0,
                                 doc="method reliability: ticks over which past prediction errors are "
                                     "remembered (exponential memory; about a lap of the guards)", unit="ticks")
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

    def init(self):
        k, n = self.predictions.shape[:2]
        if self.certainties.shape != (k, n):
            raise GraphError(f"certainties stack {self.certainties.shape[0]} connections of shape "
                             f"{self.certainties.shape[1:]} but predictions stack {k} of shape ({n}, 2): "
                             f"connect one certainty ({n},) per prediction, in the same scout order")
        if self.method == "reliability" and self.visible is None:
            raise GraphError("method reliability needs the input 'visible': connect each scout's "
                             "AttentiveTracker.visible, in the same scout order as predictions")
        if self.visible is not None:
            if self.visible.shape != (k, n):
                raise GraphError(f"visible stacks {self.visible.shape[0]} connections of shape "
                                 f"{self.visible.shape[1:]} but predictions stack {k} of shape ({n}, 2)")
        self._k, self._n = k, n
        self._m = np.zeros((k, n))            # mean squared error against sightings (m^2)
        self._count = np.zeros((k, n))        # comparisons so far
        self._floor = 1.0 / self.reliability_time
        self.prediction[...] = np.nan
        # 2-12 elements: plain floats through flat views (ikaros_py/flat.py) cost a fraction of
        # numpy calls.  Scout i's entry for target j is item i*n + j (prediction x, y: 2*(i*n + j) + 0, 1).
        self._f_m, self._f_count = flat_view(self._m), flat_view(self._count)

    def tick(self):
        k, n = self._k, self._n
        pred, given = self.flat.predictions.tolist(), self.flat.certainties.tolist()      # one read of each input
        vis = None if self.flat.visible is None else self.flat.visible.tolist()
        method = self.method
        if method == "reliability" and vis is None:   # reliability switched on live without visible
            method = "certainty"
        es2, power, min_c = self.error_scale ** 2, self.certainty_power, self.min_certainty
        m = self._f_m.tolist()                    # the track record (item i*n + j), written back where it changes
        # the outputs are written item by item: weights item i*n + j, prediction x, y of target j
        # at 2j, 2j + 1.  Sums start at 0 and products at 1.0 and run over the scouts in order, as
        # numpy's axis-0 reductions do: the results are bit-identical to the numpy version this
        # replaced (down to the sign of a zero)
        weights, prediction, certainty = self.flat.weights, self.flat.prediction, self.flat.certainty
        t = sum(pred) + sum(given)                # finite only if every entry is (a test, not a result)
        finite = t - t == 0.0                     # every entry usable (the usual case)
        clipped = finite and min(given) >= 0.0 and max(given) <= 1.0
        for j in range(n):
            # scout i's entry for target j is item i*n + j: x, y at 2*(i*n + j) + 0, 1
            xs, ys, cs = pred[2 * j::2 * n], pred[2 * j + 1::2 * n], given[j::n]
            us = None                             # None: every scout's entry for j usable
            if not clipped:
                if finite:
                    cs = [0.0 if v < 0.0 else 1.0 if v > 1.0 else v for v in cs]   # as np.clip: -0.0 stays
                else:                             # usable: finite prediction and certainty; 0 where not
                    us, cs, xs, ys = _usable(xs, ys, cs)
            if vis is not None:                   # the track record, whatever the method (it may change live)
                sees = self._update_reliability(j, vis[j::n], m, us, xs, ys)
            # the weights w, their sum and the pooled certainty, per method
            maxc = max(cs)
            total = 0.0
            if maxc < min_c or maxc <= 0.0:       # nobody certain enough: plain mean of the usable ones
                w = [1.0] * k if us is None else [1.0 if u else 0.0 for u in us]
                cert = 0.0
            elif method == "reliability":         # a sighting is not a guess: no error term
                q, w = 1.0, []                    # prod(1 - c_i); a loop beats a comprehension here
                for c, s, mi in zip(cs, sees, m[j::n]):
                    q *= 1.0 - c
                    wi = c ** power / (es2 if s else mi + es2)
                    w.append(wi)
                    total += wi
                cert = 1.0 - q
            elif method == "certainty":
                q = 1.0
                for c in cs:
                    q *= 1.0 - c
                cert, w = 1.0 - q, cs
            elif method == "best":
                cert = maxc                       # the first of equals, as argmax
                w = [0.0] * k
                w[cs.index(cert)] = 1.0
            else:                                 # mean
                w = [1.0] * k if us is None else [1.0 if u else 0.0 for u in us]
                cert = 0.0
                for c in cs:
                    cert += c
                cert /= k
            # normalise and pool
            if not total:                         # (reliability summed them above), in order from 0.0 as
                for wi in w:                      # numpy's reduction (not sum(): compensated for floats
                    total += wi                   # from Python 3.12 on)
            if total <= 0.0:                      # no usable scout for this target: weights 0 (w / 1)
                weights[j::n] = array("d", w)
                prediction[2 * j] = prediction[2 * j + 1] = nan
                certainty[j] = 0.0
                continue
            x = y = 0.0
            r = j                                 # scout i's weight: item i*n + j
            for xi, yi, wi in zip(xs, ys, w):
                wt = weights[r] = wi / total
                x += xi * wt
                y += yi * wt
                r += n
            prediction[2 * j], prediction[2 * j + 1], certainty[j] = x, y, cert

    def _update_reliability(self, j, seen, m, us, xs, ys) -> list:
        """For target ``j`` (``seen``: each scout's visible entry for it): compare each scout
        that does not see it with where the others see it now (``us`` None: every scout's
        entry is usable); updates the state, ``m`` (the tick's copy of it) and ``error``;
        returns which scouts see it."""
        if us is None:                            # (a loop: faster than a comprehension on 4 items in 3.11)
            sees = []
            for v in seen:
                sees.append(v > 0.5)
        else:
            sees = [u and v > 0.5 for u, v in zip(us, seen)]
        nsee = sees.count(True)
        if nsee and nsee < len(sees):             # someone sees it and someone guesses
            n, fm, count, floor, err = self._n, self._f_m, self._f_count, self._floor, self.flat.error
            zx = zy = 0.0                         # the sighting: mean position where scouts see it
            for s, x, y in zip(sees, xs, ys):
                if s:
                    zx += x
                    zy += y
            zx, zy = zx / nsee, zy / nsee
            for i, s in enumerate(sees):
                if not s and (us is None or us[i]):   # a scout guessing where another sees the target
                    r = i * n + j
                    c = count[r] = count[r] + 1.0
                    rate = 1.0 / c
                    if rate < floor:
                        rate = floor
                    dx, dy = xs[i] - zx, ys[i] - zy
                    mr = m[r]
                    mr = fm[r] = m[r] = mr + (dx * dx + dy * dy - mr) * rate
                    err[r] = sqrt(mr)             # error = sqrt(m), written where m changes
        return sees


def _usable(xs, ys, cs):
    """Some entries of a target not finite: (usable flags, certainties clipped to [0, 1], xs,
    ys), 0.0 in each list where an entry is unusable (a non-finite prediction or certainty)."""
    us, cc, xx, yy = [], [], [], []
    for x, y, v in zip(xs, ys, cs):
        if isfinite(x) and isfinite(y) and isfinite(v):
            us.append(True)
            cc.append(0.0 if v < 0.0 else 1.0 if v > 1.0 else v)   # as np.clip: -0.0 stays
            xx.append(x)
            yy.append(y)
        else:
            us.append(False)
            cc.append(0.0)
            xx.append(0.0)
            yy.append(0.0)
    return us, cc, xx, yy
