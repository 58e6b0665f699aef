"""The ports and input handling shared by every target tracker.

AttentiveTracker, KalmanTracker and LastSeenTracker all derive from
:class:`TargetTracker`, so an experiment can swap the class and keep the wiring.
The base class reads the detections, applies the visibility hysteresis, detects
disappearance and appearance events, counts hidden ticks and chooses the overt
focus among visible targets; a subclass fills in the prediction (``track``) and
the focus when nothing is visible (``attend_hidden``).

Positions are in whatever frame the inputs use (image pixels for a camera, world
units for a simulation): every output position is in that same frame.  Time is
counted in ticks.
"""
from __future__ import annotations


import numpy as np

from ikaros_py import Input, Module, Output, Parameter
from ikaros_py.errors import GraphError

__all__ = ["TargetTracker", "n_targets"]


def n_targets(module) -> int:
    """Number of tracked targets: rows of ``positions`` when connected, else 1."""
    if module.is_connected("positions"):
        return module.input_shape("positions")[0]   # raises Unresolved while unknown
    return 1


def _points(module):
    """(n, 2), n = rows of positions or 1"""
    return (n_targets(module), 2)


def _values(module):
    """(n,), n = rows of positions or 1"""
    return (n_targets(module),)


class TargetTracker(Module):
    """Base class of the target trackers: shared ports, visibility events, overt focus.

    Connect either positions + certainties (n targets) or position +
    certainty (one target). A NaN (or infinite) position or certainty
    counts as not visible. A visible target becomes hidden when its certainty
    falls below disappear_threshold; a hidden one becomes visible when it rises
    above appear_threshold.
    """

    positions = Input(shape=(None, 2), optional=True,
                      doc="(n, 2) detected target positions (pixels, or the frame of the detector)")
    certainties = Input(shape=(None,), optional=True,
                        doc="(n,) detection certainty per target: 1 present, 0 not visible")
    position = Input(shape=(2,), optional=True,
                     doc="(2,) detected position of a single target (instead of positions)")
    # An input and an output are both called 'certainty' (the public names);
    # the input lives in the attribute certainty_in.
    certainty_in = Input(name="certainty", optional=True,
                         doc="(1,) detection certainty of the single target (goes with position)")

    prediction = Output(shape=_points, doc="expected target positions, same frame as the input positions")
    certainty = Output(shape=_values, doc="certainty of each prediction, in [0, 1]")
    attention = Output(shape=(2,), doc="the overt attention focus, same frame as the input positions")
    expected_appearance = Output(shape=_points,
                                 doc="where each target is expected to (re)appear; last seen place if no expectation")
    time_to_appearance = Output(shape=_values,
                                doc="ticks until the expected reappearance (>= 0); -1 when visible or no expectation")
    visible = Output(shape=_values, doc="1 while the target counts as visible (after hysteresis), else 0")

    center = Parameter(default=[320.0, 240.0], type="list", items="float", shape=(2,),
                       doc="[x, y] fallback focus and prediction for never-seen targets (image centre of 640x480)")
    disappear_threshold = Parameter(default=0.2, min=0.0, max=1.0,
                                    doc="a visible target is hidden when its certainty falls below this")
    appear_threshold = Parameter(default=0.5, min=0.0, max=1.0,
                                 doc="a hidden target is visible when its certainty rises above this")
    alpha = Parameter(default=0.97, min=0.0, max=1.0, live=True,
                      doc="certainty decay base per tick while a target is hidden")

    # -- set-up ----------------------------------------------------------------------
    def init(self):
        self._bind_inputs()
        if self.appear_threshold < self.disappear_threshold:
            raise self.parameter_error("appear_threshold", f"({self.appear_threshold}) must not be below "
                                       f"disappear_threshold ({self.disappear_threshold})")
        self._center = np.array(self.center, dtype=np.float64)

        n = self.n = self.prediction.shape[0]
        self._pos = np.zeros((n, 2))             # this tick's detections
        self._cert = np.zeros(n)
        self._vis = np.zeros(n, bool)            # visible after hysteresis
        self._was_vis = np.zeros(n, bool)
        self._hidden = np.ones(n, bool)
        self._appeared = np.zeros(n, bool)       # events of this tick
        self._disappeared = np.zeros(n, bool)
        self._ever_seen = np.zeros(n, bool)
        self._last_seen = np.tile(self._center, (n, 1))   # position at the last visible tick
        self._T = np.zeros(n, np.int64)          # ticks since the last visible tick
        self._gap = np.zeros(n, np.int64)        # at an appearance: ticks since the last sighting
        # scratch
        self._finite2 = np.zeros((n, 2), bool)
        self._bad = np.zeros(n, bool)
        self._stay = np.zeros(n, bool)
        self._b = np.zeros(n, bool)
        self._d = np.zeros(n)
        self._diff = np.zeros((n, 2))
        self._vis_col = self._vis[:, None]       # a view: follows _vis
        self.appearances = 0                     # event totals, for tests and analysis
        self.disappearances = 0

        self.prediction[...] = self._center
        self.expected_appearance[...] = self._center
        self.time_to_appearance[...] = -1.0
        self.attention[...] = self._center       # the first focus
        self.init_tracker()

    def _bind_inputs(self):
        many = [k for k in ("positions", "certainties") if self.is_connected(k)]
        one = [k for k in ("position", "certainty") if self.is_connected(k)]
        if many and one:
            raise GraphError(f"connect either positions + certainties (n targets) or position + "
                             f"certainty (one target), not both (connected: {', '.join(many + one)})")
        if not many and not one:
            raise GraphError("no input connected: connect positions + certainties (n targets) or "
                             "position + certainty (one target)")
        if many:
            if len(many) == 1:
                other = "certainties" if many[0] == "positions" else "positions"
                raise GraphError(f"input '{many[0]}' is connected but '{other}' is not: connect both")
            n = self.positions.shape[0]
            if n < 1:
                raise GraphError("positions has no rows: at least one target is needed")
            if self.certainties.shape != (n,):
                raise GraphError(f"certainties has shape {self.certainties.shape} but positions has {n} "
                                 f"rows: expected ({n},)")
            self._src_pos, self._src_cert = self.positions, self.certainties
        else:
            if len(one) == 1:
                other = "certainty" if one[0] == "position" else "position"
                raise GraphError(f"input '{one[0]}' is connected but '{other}' is not: connect both")
            if self.certainty_in.size != 1:
                raise GraphError(f"input 'certainty' must hold one value, got shape "
                                 f"{self.certainty_in.shape}")
            # views made once: the kernel never rebinds inputs
            self._src_pos = self.position.reshape(1, 2)
            self._src_cert = self.certainty_in.reshape(1)

    def init_tracker(self) -> None:
        """Subclass set-up, after the shared work arrays exist."""

    # -- the tick ----------------------------------------------------------------------
    def tick(self):
        self.read_inputs()
        self.track()
        np.copyto(self.visible, self._vis)
        self.attend()

    def read_inputs(self) -> None:
        """Copy the detections, apply hysteresis, find this tick's events, count hidden ticks."""
        pos, cert = self._pos, self._cert
        np.copyto(pos, self._src_pos)
        np.copyto(cert, self._src_cert)
        np.isfinite(pos, out=self._finite2)
        np.logical_and(self._finite2[:, 0], self._finite2[:, 1], out=self._bad)
        np.isfinite(cert, out=self._b)
        np.logical_and(self._bad, self._b, out=self._bad)
        np.logical_not(self._bad, out=self._bad)              # now: unusable detection
        np.copyto(cert, 0.0, where=self._bad)
        np.clip(cert, 0.0, 1.0, out=cert)

        # hysteresis: visible ones stay while >= disappear_threshold, hidden ones
        # need > appear_threshold, so noise between the two makes no events
        np.copyto(self._was_vis, self._vis)
        np.greater_equal(cert, self.disappear_threshold, out=self._stay)
        np.greater(cert, self.appear_threshold, out=self._vis)
        np.copyto(self._vis, self._stay, where=self._was_vis)
        np.greater(self._vis, self._was_vis, out=self._appeared)
        np.greater(self._was_vis, self._vis, out=self._disappeared)
        np.logical_not(self._vis, out=self._hidden)
        self.appearances += int(np.count_nonzero(self._appeared))
        self.disappearances += int(np.count_nonzero(self._disappeared))

        # T counts from the last visible tick: 1 at the first hidden tick, and at a
        # reappearance the hidden interval Δt = t_appear - t_last_seen
        self._T += 1
        np.copyto(self._gap, self._T, where=self._appeared)
        np.copyto(self._T, 0, where=self._vis)
        np.copyto(self._last_seen, pos, where=self._vis_col)
        np.logical_or(self._ever_seen, self._vis, out=self._ever_seen)

    def track(self) -> None:
        """Write prediction, certainty, expected_appearance, time_to_appearance (subclass)."""
        raise NotImplementedError

    def attend(self) -> None:
        """Focus on the visible target closest to the current focus; else ``attend_hidden``."""
        if self._vis.any():
            np.subtract(self._pos, self.attention, out=self._diff)
            np.multiply(self._diff, self._diff, out=self._diff)
            np.add(self._diff[:, 0], self._diff[:, 1], out=self._d)
            np.copyto(self._d, np.inf, where=self._hidden)
            self.attention[...] = self._pos[int(np.argmin(self._d))]
        else:
            self.attend_hidden()

    def attend_hidden(self) -> None:
        """Where to look when no target is visible (subclass); default: the centre."""
        self.attention[...] = self._center

    def most_recently_hidden(self) -> int:
        """Index of the seen-before hidden target that disappeared last, or -1."""
        np.copyto(self._d, self._T)
        np.logical_not(self._ever_seen, out=self._b)
        np.copyto(self._d, np.inf, where=self._b)
        k = int(np.argmin(self._d))
        return k if self._ever_seen[k] else -1

    def hidden_decay(self) -> None:
        """certainty = input certainty while visible, alpha**T while hidden, 0 if never seen."""
        np.power(self.alpha, self._T, out=self.certainty)
        np.copyto(self.certainty, self._cert, where=self._vis)
        np.logical_not(self._ever_seen, out=self._b)
        np.copyto(self.certainty, 0.0, where=self._b)
