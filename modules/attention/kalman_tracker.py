"""KalmanTracker: the constant-velocity Kalman baseline (as SORT, ByteTrack, OC-SORT use)."""
from __future__ import annotations

import cv2
import numpy as np

from ikaros_py import Parameter, State, Transient

from .tracker_ports import TargetTracker


class KalmanTracker(TargetTracker):
    """Baseline tracker: one constant-velocity Kalman filter per target.

    State [x, y, vx, vy] (same frame as the input positions; velocities per tick,
    dt = 1 tick), measurement [x, y]. While visible: predict() then correct() with
    the detection, prediction = the corrected position. While hidden: predict()
    without correct() carries the state forward, so the target is extrapolated
    along its last velocity. The first sighting, and a reappearance after more
    than reset_gap hidden ticks, restart the filter at the detection with velocity 0.
    certainty: the input certainty while visible, alpha**T while hidden. attention:
    the visible target closest to the current focus, else the predicted position
    of the most recently hidden target. expected_appearance = prediction;
    time_to_appearance = -1 (a Kalman filter has no notion of reappearance).
    cv2 returns a new small array from predict()/correct(): a few bytes per target and tick.
    """

    process_noise = Parameter(default=1.0, min=0.0,
                              doc="variance of the random acceleration per tick (positions in px for images, m for a world)",
                              unit="(px/tick^2)^2 or (m/tick^2)^2")
    measurement_noise = Parameter(default=4.0, min=0.0,
                                  doc="variance of a detected position",
                                  unit="px^2 or m^2")
    velocity_variance = Parameter(default=25.0, min=0.0,
                                  doc="prior variance of the velocity at a (re)start",
                                  unit="(px/tick)^2 or (m/tick)^2")
    reset_gap = Parameter(default=30, min=0,
                          doc="a reappearance after more than this many hidden ticks restarts the filter", unit="ticks")

    _filters = State(doc="each target's filter: state and covariance, predicted and corrected",
                     save="_save_filters", load="_load_filters")
    _started = State(doc="(n,) whether each filter has started")
    _meas, _state0 = Transient(doc="scratch"), Transient(doc="scratch")

    _FILTER_STATE = ("statePre", "statePost", "errorCovPre", "errorCovPost")   # what predict/correct read

    def _save_filters(self):
        return [[getattr(kf, name).copy() for name in self._FILTER_STATE] for kf in self._filters]

    def _load_filters(self, data):
        for kf, arrays in zip(self._filters, data):
            for name, arr in zip(self._FILTER_STATE, arrays):
                setattr(kf, name, arr.copy())    # cv2 wraps the buffer: each filter its own copy

    def init_tracker(self):
        F = np.array([[1, 0, 1, 0], [0, 1, 0, 1], [0, 0, 1, 0], [0, 0, 0, 1]], np.float32)
        H = np.array([[1, 0, 0, 0], [0, 1, 0, 0]], np.float32)
        # discrete white-noise acceleration model (dt = 1): position and velocity
        # noise are correlated through the same random acceleration
        G = np.array([[0.5, 0], [0, 0.5], [1, 0], [0, 1]], np.float32)
        Q = (self.process_noise * G @ G.T).astype(np.float32)
        R = np.eye(2, dtype=np.float32) * np.float32(self.measurement_noise)
        self._filters = []
        for _ in range(self.n):
            # cv2's setters wrap the numpy buffer without copying: every filter
            # needs arrays of its own, or the filters share their state
            kf = cv2.KalmanFilter(4, 2, 0, cv2.CV_32F)
            kf.transitionMatrix = F.copy()
            kf.measurementMatrix = H.copy()
            kf.processNoiseCov = Q.copy()
            kf.measurementNoiseCov = R.copy()
            self._filters.append(kf)
        self._started = np.zeros(self.n, bool)
        self._meas = np.zeros((2, 1), np.float32)
        self._state0 = np.zeros((4, 1), np.float32)
        m, v = self.measurement_noise, self.velocity_variance
        self._cov0 = np.diag([m, m, v, v]).astype(np.float32)

    def _restart(self, i):
        kf = self._filters[i]
        self._state0[0, 0], self._state0[1, 0] = self.targets.pos[i]
        kf.statePost = self._state0.copy()       # copies: see init_tracker
        kf.statePre = self._state0.copy()
        kf.errorCovPost = self._cov0.copy()
        self._started[i] = True

    def track(self, targets):
        pred = self.prediction
        for i in range(self.n):
            kf = self._filters[i]
            if targets.vis[i]:
                if not self._started[i] or (targets.appeared[i] and targets.gap[i] - 1 > self.reset_gap):
                    self._restart(i)
                    pred[i] = targets.pos[i]
                else:
                    kf.predict()
                    self._meas[0, 0], self._meas[1, 0] = targets.pos[i]
                    state = kf.correct(self._meas)
                    pred[i, 0], pred[i, 1] = state[0, 0], state[1, 0]
            elif self._started[i]:
                state = kf.predict()             # no correct(): the state coasts on its velocity
                pred[i, 0], pred[i, 1] = state[0, 0], state[1, 0]
            else:
                pred[i] = targets.center         # never seen
        self.hidden_decay()
        np.copyto(self.expected_appearance, pred)

    def attend_hidden(self, targets):
        k = self.most_recently_hidden()
        self.attention[...] = targets.center if k < 0 else self.prediction[k]
