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

import math

import numpy as np

from ikaros_py import Input, Module, Output, Parameter, State, Transient
from ikaros_py.batched import share_arrays
from ikaros_py.errors import GraphError
from ikaros_py.flat import flat_view

__all__ = ["TargetTracker", "Targets", "n_targets", "target_points", "target_values"]


def n_targets(module) -> int:
    """Number of tracked targets: rows of ``positions`` when connected, else 1."""
    if module.is_connected("positions"):
        return module.input_shape("positions")[0]   # raises Unresolved while unknown
    return 1


def target_points(module):
    """(n, 2), n = rows of positions or 1"""
    return (n_targets(module), 2)


def target_values(module):
    """(n,), n = rows of positions or 1"""
    return (n_targets(module),)


class Targets:
    """What a tracker knows of its n targets, shared by the base and every subclass: made by
    ``TargetTracker.init``, brought up to date each tick by ``read_inputs``, and passed to the
    subclass's ``track(targets)`` and ``attend_hidden(targets)``.  Positions in the frame of the
    inputs; times in ticks.

    The arrays (the state, saved with the module):

    - ``vis``, ``was_vis``, ``hidden`` (n,) bool: visible after the hysteresis, this tick and the one
      before, and not visible;
    - ``ever_seen`` (n,) bool; ``last_seen`` (n, 2): the position at the last visible tick (the
      centre before the first);
    - ``T`` (n,) int: ticks since the last visible tick (0 while visible, 1 at the first hidden
      tick); ``gap`` (n,) int: at an appearance, the hidden interval Δt it ended;

    this tick's, rewritten each tick: ``pos`` (n, 2) the detections, ``cert`` (n,) the certainties
    clipped to [0, 1] (0 for a NaN detection), ``appeared`` / ``disappeared`` (n,) bool: the events.
    ``center`` is the (x, y) fallback focus as two floats.

    ``flat`` holds a flat view of each array under the same name (ikaros_py/flat.py: a handful of
    targets is cheaper in plain Python floats than in numpy calls): ``flat.vis[i]``,
    ``flat.pos[2 * i]`` and ``flat.pos[2 * i + 1]`` for x and y.  Views of the same memory, so
    either way of writing changes both.
    """

    vis, was_vis = State(doc="(n,) visible after hysteresis, this tick"), State(doc="(n,) the tick before")
    hidden, ever_seen = State(doc="(n,) not visible"), State(doc="(n,) seen at least once")
    last_seen = State(doc="(n, 2) position at the last visible tick")
    T = State(doc="(n,) ticks since the last visible tick")
    gap = State(doc="(n,) at the last appearance: ticks since the sighting before")
    pos, cert = Transient(doc="this tick's detections"), Transient(doc="this tick's clipped certainties")
    appeared, disappeared = Transient(doc="this tick's appearances"), Transient(doc="this tick's disappearances")
    flat = Transient(doc="flat views of the arrays, by the same names")
    center = Transient(doc="(x, y) fallback focus, floats")

    def __init__(self, n: int, center):
        self.center = (float(center[0]), float(center[1]))
        self.pos, self.cert = np.zeros((n, 2)), np.zeros(n)
        self.vis, self.was_vis, self.hidden = np.zeros(n, bool), np.zeros(n, bool), np.ones(n, bool)
        self.appeared, self.disappeared = np.zeros(n, bool), np.zeros(n, bool)
        self.ever_seen = np.zeros(n, bool)
        self.last_seen = np.tile(np.asarray(self.center, dtype=np.float64), (n, 1))
        self.T, self.gap = np.zeros(n, np.int64), np.zeros(n, np.int64)
        self.flat = _FlatViews(**{k: flat_view(getattr(self, k)) for k in self.ARRAYS})

    ARRAYS = ("pos", "cert", "vis", "was_vis", "hidden", "appeared", "disappeared", "ever_seen", "last_seen",
              "T", "gap")
    """The names of the arrays above (each also in ``flat``)."""

    def share(self, arrays: dict) -> None:
        """Hold each array of :attr:`ARRAYS` in ``arrays[name]`` (same shape and dtype) instead of
        its own: the values are copied in, ``flat`` follows.  For a batched path that keeps the
        arrays of many trackers in one block (attentive_tracker_batch.py); the arrays stay this
        tracker's state (a state file loads into them in place)."""
        share_arrays(self, self.ARRAYS, arrays)
        self.flat = _FlatViews(**{k: flat_view(getattr(self, k)) for k in self.ARRAYS})


class _FlatViews:
    """Targets.flat: one flat view per array of Targets, by the same name."""

    def __init__(self, **views):
        self.__dict__.update(views)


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
    # An input and an output are both called 'certainty' (the public names the paper's systems use);
    # the input lives in the attribute certainty_in.
    certainty_in = Input(name="certainty", optional=True,
                         doc="(1,) detection certainty of the single target (goes with position)")

    prediction = Output(shape=target_points, doc="expected target positions, same frame as the input positions")
    certainty = Output(shape=target_values, doc="certainty of each prediction, in [0, 1]")
    attention = Output(shape=(2,), doc="the overt attention focus, same frame as the input positions")
    expected_appearance = Output(shape=target_points,
                                 doc="where each target is expected to (re)appear; last seen place if no expectation")
    time_to_appearance = Output(shape=target_values,
                                doc="ticks until the expected reappearance (>= 0); -1 when visible or no expectation")
    visible = Output(shape=target_values, doc="1 while the target counts as visible (after hysteresis), else 0")
    observable = Input(shape=(None,), optional=True,
                       doc="(n,) 1.0 where the place the tracker asked about at the last tick (output watch, through "
                           "VisualFilter.places with delay: 1) is observable now: in the visual field and in "
                           "line of sight; unconnected: every place is")
    watch = Output(shape=target_points,
                   doc="(n, 2) per target, a place whose observability the tracker wants to know at the next "
                       "tick (AttentiveTracker: the expected place of a hidden target's outcome that is due); "
                       "NaN when none (same frame as the positions). To VisualFilter.places, "
                       "delay: 1")

    center = Parameter(default=[320.0, 240.0], type="list", items="float", shape=(2,),
                       doc="[x, y] fallback focus and prediction for never-seen targets (image centre of 640x480)",
                       unit="px or m")
    disappear_threshold = Parameter(default=0.2, min=0.0, max=1.0,
                                    doc="a visible target is hidden when its certainty falls below this")
    appear_threshold = Parameter(default=0.5, min=0.0, max=1.0,
                                 doc="a hidden target is visible when its certainty rises above this")
    alpha = Parameter(default=0.97, min=0.0, max=1.0, live=True,
                      doc="certainty decay base per tick while a target is hidden")

    targets = State(doc="what the tracker knows of each target (Targets): visibility, events, hidden ticks")
    appearances = State(doc="appearance events so far")
    disappearances = State(doc="disappearance events so far")
    _b = Transient(doc="scratch")

    # -- set-up ----------------------------------------------------------------------
    def init(self):
        self._bind_inputs()
        if self.appear_threshold < self.disappear_threshold:
            raise self.parameter_error("appear_threshold", f"({self.appear_threshold}) must not be below "
                                       f"disappear_threshold ({self.disappear_threshold})")
        self._center = np.array(self.center, dtype=np.float64)

        n = self.n = self.prediction.shape[0]
        self.targets = Targets(n, self._center)
        self._b = np.zeros(n, bool)              # scratch (hidden_decay)
        self.appearances = 0                     # event totals, for tests and analysis
        self.disappearances = 0

        self.prediction[...] = self._center
        self.expected_appearance[...] = self._center
        self.time_to_appearance[...] = -1.0
        self.attention[...] = self._center       # the first focus
        self.watch[...] = np.nan                 # no question (trackers that learn nothing ask none)
        # the per-tick work reads the ports' flat views (self.flat; the targets' own: Targets.flat),
        # positions + certainties or position + certainty, whichever pair is connected
        self._in_pos, self._in_cert = (getattr(self.flat, p) for p in self._src_ports)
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
            self._src_ports = ("positions", "certainties")
        else:
            if len(one) == 1:
                other = "certainty" if one[0] == "position" else "position"
                raise GraphError(f"input '{one[0]}' is connected but '{other}' is not: connect both")
            if self.certainty_in.size != 1:
                raise GraphError(f"input 'certainty' must hold one value, got shape "
                                 f"{self.certainty_in.shape}")
            self._src_ports = ("position", "certainty_in")

    def init_tracker(self) -> None:
        """Subclass set-up, after ``self.targets`` exists."""

    # -- the tick ----------------------------------------------------------------------
    def tick(self):
        self.read_inputs()
        self.respond()

    def respond(self) -> None:
        """The tick after ``read_inputs``: ``track``, the output ``visible``, ``attend`` (a
        batched path that reads the inputs of many trackers at once calls it for the ones
        it does not compute itself)."""
        self.track(self.targets)
        visible, vis = self.flat.visible, self.targets.flat.vis
        for i in range(self.n):
            visible[i] = 1.0 if vis[i] else 0.0
        self.attend()

    def read_inputs(self) -> None:
        """Copy the detections, apply hysteresis, find this tick's events, count hidden ticks."""
        src_pos, src_cert, f = self._in_pos, self._in_cert, self.targets.flat
        pos, cert, vis, was_vis, hidden = f.pos, f.cert, f.vis, f.was_vis, f.hidden
        appeared, disappeared, ever_seen = f.appeared, f.disappeared, f.ever_seen
        last_seen, T, gap = f.last_seen, f.T, f.gap
        off, on = self.disappear_threshold, self.appear_threshold
        finite = math.isfinite
        n_app = n_dis = 0
        for i in range(self.n):
            x, y, c = src_pos[2 * i], src_pos[2 * i + 1], src_cert[i]
            pos[2 * i], pos[2 * i + 1] = x, y
            if not (finite(x) and finite(y) and finite(c)):
                c = 0.0                                   # an unusable detection: not visible
            elif c < 0.0:
                c = 0.0
            elif c > 1.0:
                c = 1.0
            cert[i] = c
            # hysteresis: visible ones stay while >= disappear_threshold, hidden ones
            # need > appear_threshold, so noise between the two makes no events
            was = was_vis[i] = vis[i]
            v = vis[i] = c >= off if was else c > on
            hidden[i] = not v
            a = appeared[i] = v and not was
            d = disappeared[i] = was and not v
            n_app += a
            n_dis += d
            # T counts from the last visible tick: 1 at the first hidden tick, and at a
            # reappearance the hidden interval Δt = t_appear - t_last_seen
            t = T[i] + 1
            if a:
                gap[i] = t
            if v:
                t = 0
                last_seen[2 * i], last_seen[2 * i + 1] = x, y
                ever_seen[i] = True
            T[i] = t
        self.appearances += n_app
        self.disappearances += n_dis

    def track(self, targets: Targets) -> None:
        """Write prediction, certainty, expected_appearance, time_to_appearance (subclass)."""
        raise NotImplementedError

    def attend(self) -> None:
        """Focus on the visible target closest to the current focus; else ``attend_hidden``."""
        vis, pos, att = self.targets.flat.vis, self.targets.flat.pos, self.flat.attention
        ax, ay = att[0], att[1]
        best, best_d, any_visible = 0, math.inf, False   # as numpy's argmin: the first smallest, a NaN first
        for i in range(self.n):
            if not vis[i]:
                continue
            any_visible = True
            dx, dy = pos[2 * i] - ax, pos[2 * i + 1] - ay
            d = dx * dx + dy * dy
            if d != d:
                best = i
                break
            if d < best_d:
                best, best_d = i, d
        if any_visible:
            att[0], att[1] = pos[2 * best], pos[2 * best + 1]
        else:
            self.attend_hidden(self.targets)

    def attend_hidden(self, targets: Targets) -> None:
        """Where to look when no target is visible (subclass); default: the centre."""
        self.attention[...] = self._center

    def most_recently_hidden(self) -> int:
        """Index of the seen-before hidden target that disappeared last, or -1."""
        ever_seen, T = self.targets.flat.ever_seen, self.targets.flat.T
        best, best_t = -1, math.inf
        for i in range(self.n):
            if ever_seen[i] and T[i] < best_t:
                best, best_t = i, T[i]
        return best

    def hidden_decay(self) -> None:
        """certainty = input certainty while visible, alpha**T while hidden, 0 if never seen."""
        t = self.targets
        np.power(self.alpha, t.T, out=self.certainty)
        np.copyto(self.certainty, t.cert, where=t.vis)
        np.logical_not(t.ever_seen, out=self._b)
        np.copyto(self.certainty, 0.0, where=self._b)
