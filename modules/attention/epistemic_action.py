"""EpistemicAction: where a scout's virtual head should look (paper section 3.1).

"When the attentive tracker determines with high certainty that a target will
appear, the epistemic action module tries to direct the agent's attention to this
region ... In the case of low certainty, the epistemic action module starts to
explore its environment although it will shift back the attention as soon as its
time for the agent to appear."

Three rules go past the paper (each can be switched off to get the paper's behaviour):

- ``lean`` — while a target is tracked, the head leans toward a hidden target's due
  reappearance (or, if none is due, its predicted place) as far as it can while the
  tracked target stays in the visual field.  The paper's "a visible target wins"
  otherwise never lets a scout that is following one guard see where the other one
  comes back, and the outcome it misses is never learned.
- ``leave`` — while a target is tracked and another's reappearance is due within ``lead``
  ticks but does not fit in the field beside it, the head glances at the reappearance;
  once that target is seen (its reappearance is learned), it returns to where the target it
  left would be at its last velocity (``return_ticks``).  The paper's "a visible target
  wins" plus ``lean`` alone still miss it when the two are further apart than the field:
  with a 60° field, which guard a scout follows when the other comes out of an opening is
  set by the guards' relative phase, and a scout that misses one reappearance every lap
  learns a straight line through the wall for that stretch (0.6 m off for ~150 ticks).
- ``search`` — when nothing is visible or due, the head searches back and forth around
  the direction of the hidden target's predicted place (the tracker's interpolation
  between where it vanished and where it is expected) instead of a blind sweep; the
  sweep comes when no hidden target has an expectation left.  The paper's future work:
  "remember certain places where targets usually are seen ... prioritize the search".
  A sweep that is blind and periodic can miss the same opening on every lap (it
  starts from the same head direction each lap, and the guards repeat).

Both need the width of the visual field; it is read from VisualFilter's ``field``
output (the angle between its corners), so it is always the filter's own ``fov``.

Frames and units: the WORLD frame, metres, x right, y up; directions in radians,
counter-clockwise from +x, wrapped to (-pi, pi]; times in ticks.  Every angle PARAMETER
is in degrees, as visual fields are (VisualFilter's ``fov``): ``scan_width``,
``lean_margin`` and ``home``; init converts them to radians once.  The one rate,
``scan_speed``, stays in rad/s (as RobotHead's ``max_speed``, which it must not exceed
to be followed; converted with ``self.dt``): recordings hold their graphs' resolved
parameters (``scan_speed: 0.8``), and a new unit would change what they replay.
"""
from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from ikaros_py import Input, Module, Output, Parameter, State
from ikaros_py.batched import min_instances, share_arrays
from ikaros_py.errors import GraphError
from ikaros_py.flat import flat_view

from ..geometry import field_angle, triangle_sweep
from ..geometry import wrap_angle_scalar as wrap_angle
from ..rules import paper, rules_parameter
from .epistemic_action_batch import batch_loaded, plan_batches

__all__ = ["EpistemicAction", "Mode", "LeftTarget", "field_width", "TRACK", "ANTICIPATE", "LINGER",
           "EXPLORE", "SEARCH", "RETURN"]


class Mode(IntEnum):
    """What the head does this tick: the values of the ``mode`` output."""
    TRACK = 0         # look at a visible target (leaning with `lean`)
    ANTICIPATE = 1    # look where a hidden target is due to reappear
    LINGER = 2        # look where the last visible target vanished
    EXPLORE = 3       # sweep (all around, or back and forth around home)
    SEARCH = 4        # sweep around a hidden target's predicted direction
    RETURN = 5        # look for a target left for another's due reappearance


# the module-level names of the modes (kept: graphs' readers and tests use them)
TRACK, ANTICIPATE, LINGER, EXPLORE, SEARCH, RETURN = (Mode.TRACK, Mode.ANTICIPATE, Mode.LINGER, Mode.EXPLORE,
                                                      Mode.SEARCH, Mode.RETURN)


class LeftTarget:
    """Rule ``leave``: the tracked target the head left for another target's due
    reappearance, and where to look for it again -- its place then plus its velocity
    then times the ticks since (world m; velocity m/tick)."""

    target = State(doc="the target left (-1: none)")
    due = State(doc="the target whose reappearance it was left for (-1: none)")
    ticks = State(doc="ticks since it was left")
    x, y = State(doc="where it was then, world m"), State(doc="")
    vx, vy = State(doc="its velocity then, m/tick"), State(doc="")

    def __init__(self):
        self.target = self.due = -1
        self.ticks = 0
        self.x = self.y = self.vx = self.vy = 0.0

    def leave(self, target: int, due: int, x: float, y: float, vx: float, vy: float) -> None:
        self.target, self.due, self.ticks = target, due, 0
        self.x, self.y, self.vx, self.vy = x, y, vx, vy

    def age(self) -> None:
        """One tick more since it was left (call once per tick)."""
        if self.target >= 0:
            self.ticks += 1

    def place(self, visible, return_ticks: int):
        """(x, y) where the left target would be now (world m), or None: nothing was left,
        or it is visible again, or more than ``return_ticks`` ticks have passed (then it is
        forgotten)."""
        j = self.target
        if j < 0:
            return None
        if visible[j] or self.ticks > return_ticks:
            self.target = self.due = -1
            return None
        return self.x + self.vx * self.ticks, self.y + self.vy * self.ticks


def field_width(field) -> float:
    """Full width (rad, in (0, 2 pi]) of a visual field given as VisualFilter.field.

    field = [apex, left corner, right corner] with the corners at heading + fov/2 and
    heading - fov/2, so the angle from the right corner to the left one,
    counter-clockwise, is fov; at fov = 360 both corners coincide (angle 0 -> 2 pi).
    NaN when the corners are not finite or coincide with the apex.  ``field`` is a (3, 2)
    array or its flat view (``self.flat.field``: items apex x, y, left x, y, right x, y).
    """
    f = field if isinstance(field, memoryview) else np.asarray(field, dtype=float).reshape(6).tolist()
    return field_angle(f[0], f[1], f[2], f[3], f[4], f[5])


class EpistemicAction(Module):
    """Chooses the scout's head direction from its AttentiveTracker (paper section 3.1).

    Each tick, in this order of priority (the `mode` output):
    0 track: some target is visible: look at `attention` (the tracker's focus,
      the visible target closest to its previous focus). With `lean` (and `field`
      connected): turn from the attention direction, by at most fov/2 - lean_margin
      (so the tracked target stays in the field), toward: the expected_appearance
      of a hidden target due within `lead` ticks; else (`prediction` connected)
      another visible target (so that both stay in view and neither flickers at
      the edge of the field); else the prediction of the hidden target with an
      expectation due soonest. With `leave`, a due reappearance further than
      fov - 2 lean_margin from the attention direction: look lean_margin inside the
      field's far edge from it (mode 1), remembering the tracked target's place and
      velocity.
    5 return (ahead of 0 track): after `leave`, the reappearance has been seen, the
      left target is still hidden and at most `return_ticks` ticks have passed: look
      where it would be, its place plus its last velocity times the ticks since it
      was left (also when nothing is visible, after anticipate).
    1 anticipate: among hidden targets with an expectation (time_to_appearance
      >= 0) one is due within `lead` ticks or has certainty >= certainty_threshold:
      look at expected_appearance of the soonest such target (ties: the more
      certain; this is the tracker's attention whenever the soonest target
      qualifies). A target due within `lead` always wins, also over lingering
      and exploring.
    2 linger: no target visible for 1..`linger` ticks: look where the focus was at
      the last tick a target was visible (where it vanished); with
      linger_unassociated only when the target that vanished last has no
      expectation (time_to_appearance < 0).
    4 search: with `search` (and `field`, `prediction` connected), when a hidden
      target has an expectation (time_to_appearance >= 0): sweep back and forth
      over +-fov/2 around the direction of its `prediction`, at scan_speed; the
      centre follows the prediction; one full sweep for each such target in turn,
      the soonest due first.
    3 explore: otherwise sweep at scan_speed from where the head is when
      exploring starts (input `head` if connected and finite, else the previous
      target_direction; at the first tick, where a delayed head still reads 0,
      `home`). With scan_width >= 360 a continuous turn: direction = start +
      scan_speed * dt * k at the k-th exploring tick (k = 1, 2, ...). With
      scan_width < 360 a back-and-forth sweep over home +- scan_width/2 at the
      same speed, starting from the start direction clipped into that arc.
      `home` defaults to the scout's body heading poses[self_index, 2].
    direction = atan2(dy, dx) from the scout (poses[self_index]) to the point;
    when the point is within min_distance of the scout, or not finite, the
    previous target_direction is held. World frame, metres; directions radians in
    (-pi, pi]; times in ticks; the angle parameters (scan_width, home, lean_margin)
    in degrees, the rate scan_speed in rad/s.
    """

    poses = Input(shape=(None, None), doc="(N, 3) world poses [x, y, heading] of all robots (m, m, rad): "
                                          "x, y of the scout's row, and its heading as the default home; "
                                          "(N, 2) positions work too")
    attention = Input(shape=(2,), doc="(2,) the AttentiveTracker's attention point (world m)")
    visible = Input(shape=(None,), doc="(n,) AttentiveTracker.visible: 1 while a target counts as visible")
    certainty_in = Input(name="certainty", shape=(None,),
                         doc="(n,) AttentiveTracker.certainty of each target's prediction, in [0, 1]")
    expected_appearance = Input(shape=(None, 2),
                                doc="(n, 2) AttentiveTracker.expected_appearance: where each target is "
                                    "expected to reappear (world m)")
    time_to_appearance = Input(shape=(None,),
                               doc="(n,) AttentiveTracker.time_to_appearance: ticks until the expected "
                                   "reappearance; -1 when visible or no expectation")
    prediction = Input(shape=(None, 2), optional=True,
                       doc="(n, 2) AttentiveTracker.prediction: where each target is believed to be (world m); "
                           "lean and search use it for hidden targets")
    field = Input(shape=(3, 2), optional=True,
                  doc="(3, 2) VisualFilter.field [apex, left, right corner] (world m): the width of the visual "
                      "field, for lean and search (unconnected: neither rule acts)")
    head = Input(shape=(1,), optional=True,
                 doc="(1,) current head direction (world rad), from RobotHead.direction with delay: 1; "
                     "exploring starts from it (else from the previous target_direction)")

    self_index = Parameter(type="int", doc="row of poses holding this scout's own position")
    rules = rules_parameter()
    certainty_threshold = Parameter(default=1.0, min=0.0, max=1.0, default_when=paper(0.5),
                                    doc="anticipate a hidden target whose certainty is at least this; 1 (default): "
                                        "only `lead` starts anticipation (certainty is high just after a "
                                        "disappearance too, and waiting at the reappearance place from then on "
                                        "hides the other targets); the paper's 'high certainty': e.g. 0.5")
    lead = Parameter(default="1 s", min=0, unit="ticks", default_when=paper(0),
                     doc="ticks before an expected reappearance at which the head turns to its place "
                         "whatever the certainty (default 1 s: 10 ticks at 0.1 s a tick); paper: 0, 'as "
                         "soon as it is time for the agent to appear'")
    linger = Parameter(default="2 s", min=0, unit="ticks",
                       doc="ticks to keep looking where the last visible target vanished before exploring "
                           "(default 2 s: 20 ticks at 0.1 s a tick; 0: explore at once)")
    scan_speed = Parameter(default=0.8, unit="rad/s",
                           doc="exploring sweep speed (rad/s, as RobotHead's max_speed; negative turns "
                               "clockwise)")
    scan_width = Parameter(default=360.0, min=0.0, max=360.0, unit="deg",
                           doc="exploring arc (degrees): 360 turns all around; less sweeps back and forth "
                               "over home +- scan_width/2")
    home = Parameter(default=None, type="float", unit="deg",
                     doc="centre of the back-and-forth exploring arc and the initial target_direction "
                         "(world frame, degrees counter-clockwise from +x); default: the scout's body heading poses[self_index, 2] at the "
                         "first tick (0 if poses has only x, y)")
    linger_unassociated = Parameter(default=True,
                                    doc="linger only after a disappearance without an expectation: the "
                                        "paper's rule ('if an unassociated event is triggered the system will "
                                        "focus the attention where the target disappeared for a while', and "
                                        "anticipates where an associated one reappears); false: after every "
                                        "disappearance")
    lean = Parameter(default=True, default_when=paper(False),
                     doc="while tracking, lean toward a hidden target's due reappearance or predicted place as "
                         "far as the tracked target stays in the field (false: the paper, a visible target wins)")
    lean_margin = Parameter(default=5.0, min=0.0, unit="deg",
                            doc="degrees kept between the tracked target and the edge of the field when leaning")
    leave = Parameter(default=True, default_when=paper(False),
                      doc="with lean, while tracking: when a hidden target's reappearance is due within `lead` "
                          "ticks and does not fit in the field beside the tracked target, look at the "
                          "reappearance (a missed reappearance is never learned; the tracked target's course "
                          "is known); false: the tracked target wins")
    return_ticks = Parameter(default="3 s", min=0, unit="ticks",
                             doc="after leaving a tracked target for a due reappearance, look for it where it "
                                 "would be at its last velocity (mode 5; leaned toward while another target is "
                                 "tracked) for at most this many ticks, until it is seen again (default 3 s: "
                                 "30 ticks at 0.1 s a tick)")
    search = Parameter(default=True, default_when=paper(False),
                       doc="when nothing is visible or due, search around a hidden target's predicted direction "
                           "before sweeping (false: the paper's sweep)")
    min_distance = Parameter(default=1e-3, min=0.0, unit="m",
                             doc="a point closer than this to the scout (m) gives no direction: the previous "
                                 "target_direction is held")

    target_direction = Output(shape=(1,), doc="(1,) where the head should look (world rad, in (-pi, pi]); "
                                              "to RobotHead.target_direction")
    mode = Output(shape=(1,), doc="(1,) 0 track a visible target, 1 anticipate a reappearance, "
                                  "2 linger where a target vanished, 3 explore (sweep), 4 search around a "
                                  "hidden target's predicted direction, 5 return to a target left for a "
                                  "due reappearance")

    _vis = State(doc="(n,) visible at the last tick")
    _was_vis = State(doc="(n,) visible the tick before")
    _hidden = State(doc="(n,) hidden at the last tick")
    _lost_place = State(doc="the focus at the last visible tick")
    _since_visible = State(doc="ticks since a target was last visible")
    _explore_start = State(doc="exploring: where the sweep began (direction or phase, rad)")
    _explore_k = State(doc="exploring ticks so far")
    _exploring = State(doc="mode explore is running")
    _search_u = State(doc="phase of the search sweep, rad of head travel")
    _search_k = State(doc="search sweeps done")
    _searching = State(doc="mode search is running")
    _vanished = State(doc="the target that was visible last")
    _prev = State(doc="(n, 2) the predictions of the previous tick")
    _left = State(doc="the target left for a due reappearance (a LeftTarget)")
    _home = State(doc="the middle of the exploring sweep, rad")

    def init(self):
        N, cols = self.poses.shape
        if cols < 2:
            raise GraphError(f"input 'poses' has shape {self.poses.shape}: it needs at least the columns x, y")
        if not 0 <= self.self_index < N:
            raise self.parameter_error("self_index", f"is {self.self_index} but poses has {N} rows: "
                                       f"use 0..{N - 1}")
        n = self.visible.shape[0]
        for name, arr, want in (("certainty", self.certainty_in, (n,)),
                                ("expected_appearance", self.expected_appearance, (n, 2)),
                                ("time_to_appearance", self.time_to_appearance, (n,))):
            if arr.shape != want:
                raise GraphError(f"input '{name}' has shape {arr.shape} but visible has {n} targets: "
                                 f"expected {want} (connect all four from the same AttentiveTracker)")
        if self.prediction is not None and self.prediction.shape != (n, 2):
            raise GraphError(f"input 'prediction' has shape {self.prediction.shape} but visible has {n} "
                             f"targets: expected ({n}, 2) (from the same AttentiveTracker)")
        self._me = self.poses.shape[1] * self.self_index   # the scout's x in flat.poses (y, theta follow)
        self._vis = np.zeros(n, bool)
        self._hidden = np.zeros(n, bool)
        self._lost_place = np.full(2, np.nan)        # the focus at the last visible tick
        self._since_visible = math.inf               # ticks since a target was last visible
        self._explore_start = 0.0                    # direction when exploring began
        self._explore_k = 0                          # exploring ticks so far
        self._exploring = False
        self._search_u = 0.0                          # phase of the search sweep, rad of head travel
        self._search_k = 0                            # sweeps done (which hidden target is searched)
        self._searching = False
        self._was_vis = np.zeros(n, bool)
        self._vanished = -1                           # the target that was visible last
        self._lean_margin = math.radians(self.lean_margin)
        self._prev = np.full((n, 2), np.nan)          # prediction at the previous tick (velocities)
        self._left = LeftTarget()                     # the target left for a due reappearance
        self._n = n
        self._make_views()
        # the angle parameters in radians (the unit of every direction the module computes)
        self._full_turn = self.scan_width >= 360.0
        self._half = math.radians(self.scan_width) / 2.0
        self._home = 0.0 if self.home is None else wrap_angle(math.radians(self.home))
        self.target_direction[0] = self._home
        self.mode[0] = EXPLORE

    def _make_views(self) -> None:
        # flat views for the per-tick work (ikaros_py/flat.py); the arrays stay the state
        self._f_vis, self._f_was_vis = flat_view(self._vis), flat_view(self._was_vis)
        self._f_hidden = flat_view(self._hidden)
        self._f_lost_place, self._f_prev = flat_view(self._lost_place), flat_view(self._prev)

    def share(self, arrays: dict) -> None:
        """Hold ``_vis``, ``_was_vis``, ``_hidden``, ``_lost_place`` and ``_prev`` in
        ``arrays[name]`` (values copied in; the flat views follow): the batched path
        (epistemic_action_batch.py) keeps many instances' arrays in one block."""
        share_arrays(self, ("_vis", "_was_vis", "_hidden", "_lost_place", "_prev"), arrays)
        self._make_views()

    # -- the batched fast path (Module.batch_tick; the batch class is in epistemic_action_batch.py) --
    # Faster from 4 (bench/bench_batches.py --class EpistemicAction: 2 scouts 37-53 against 32-54 us
    # a tick, 4 82-98 against 45-73, 16 221-330 against 91-136, 40 636-789 against 176-193); from 16
    # on it also repays Numba's start-up (~0.9 s a process) in a run of a few thousand ticks.
    batch_min_instances = 16

    @classmethod
    def batch_tick(cls, instances):
        """Instances reading the same poses with the same optional inputs connected tick as one
        compiled EpistemicActionBatch when at least ``batch_min_instances`` of them do."""
        return plan_batches(instances, min_instances(cls))

    batch_break_even = 4           # per tick, once Numba's code is loaded (the measurements above)

    @classmethod
    def batch_ready(cls) -> bool:
        """Whether the compiled batch is loaded in this process (Module.batch_ready)."""
        return batch_loaded()

    # what `ikaros-py check` compares the batched path with tick on: six robots, two targets, every
    # mode's conditions at random (visible or not, due soon or not, left targets coming back), half
    # the instances with a 90-degree back-and-forth sweep and the paper's rules
    @classmethod
    def check_params(cls, rng, index):
        """Instance ``index``: its own row of the six poses; rules and sweeps varied."""
        params = {"self_index": index % 6, "lead": int(rng.integers(0, 6)), "linger": int(rng.integers(0, 4)),
                  "return_ticks": int(rng.integers(0, 6)), "scan_speed": float(rng.choice([0.8, -1.5]))}
        if index % 2:
            params.update(scan_width=90.0, home=float(rng.choice([0.0, 45.0])), lean=False, leave=False,
                          search=False, linger_unassociated=False, certainty_threshold=0.5)
        return params

    @classmethod
    def check_inputs(cls, rng, index):
        """One tick: the poses (shared); per instance its tracker's outputs, its field and head."""
        if index is None:
            return {"poses": np.column_stack([rng.uniform(-1, 1, (6, 2)), rng.uniform(-3, 3, 6)])}
        seen = rng.random(2) < 0.5
        tta = np.where(seen, -1.0, rng.choice([-1.0, 0.0, 2.0, 5.0, 12.0], 2))
        x, y, h = rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3)
        half = float(rng.choice([0.5, 1.0, math.pi]))
        field = [[x, y], [x + math.cos(h + half), y + math.sin(h + half)],
                 [x + math.cos(h - half), y + math.sin(h - half)]]
        return {"attention": rng.uniform(-1, 1, 2), "visible": seen.astype(np.float64), "certainty": rng.random(2),
                "expected_appearance": rng.uniform(-1, 1, (2, 2)), "time_to_appearance": tta,
                "prediction": rng.uniform(-1, 1, (2, 2)), "field": np.array(field), "head": rng.uniform(-3, 3, 1)}


    # -- helpers -------------------------------------------------------------------------
    def _direction(self, x: float, y: float) -> float:
        """Direction (rad) from the scout to (x, y); NaN when too close or not finite."""
        poses, me = self.flat.poses, self._me
        dx, dy = x - poses[me], y - poses[me + 1]
        d = math.hypot(dx, dy)
        if d >= self.min_distance and d > 0.0 and math.isfinite(d):
            return math.atan2(dy, dx)
        return math.nan

    def _look_at(self, x: float, y: float) -> float:
        """Turn toward (x, y); returns its direction (rad, NaN: too close or not finite)."""
        a = self._direction(x, y)
        if math.isfinite(a):
            self.flat.target_direction[0] = wrap_angle(a)
        # else: hold the previous command
        return a

    def _half_field(self) -> float:
        """Half the visual field's width (rad) from the field input; NaN if unknown."""
        return 0.5 * field_width(self.flat.field) if self.field is not None else math.nan

    def _expected_hidden(self) -> tuple[int, list[int]]:
        """(k, candidates): the hidden targets with an expectation (time_to_appearance >= 0),
        in index order, and k the one due soonest (-1 if there is none)."""
        tta, hidden = self.flat.time_to_appearance, self._f_hidden
        best, best_t, cands = 0, math.inf, []             # as numpy's argmin: the first smallest
        for i in range(self._n):
            if tta[i] >= 0.0 and hidden[i]:
                cands.append(i)
                if tta[i] < best_t:
                    best, best_t = i, tta[i]
        return (best if cands else -1), cands

    def _lean_point(self):
        """What to lean toward while tracking, and the target whose reappearance it is (-1 for
        anything else): a hidden target's reappearance due within `lead`, else another visible
        target (keep both in view), else a hidden target's predicted place."""
        k, _ = self._expected_hidden()
        if k >= 0 and self.flat.time_to_appearance[k] <= self.lead:
            exp = self.flat.expected_appearance
            return (exp[2 * k], exp[2 * k + 1]), k
        pred = self.flat.prediction
        if pred is None:
            return None, -1
        back = self._left.place(self._f_vis, self.return_ticks)
        if back is not None:
            return back, -1
        # the tracked target is the visible one at the attention point; another visible one?
        if sum(self._f_vis) > 1:                   # the visible one farthest from the focus
            j = _farthest(pred, self.flat.attention, self._f_hidden)
            return (pred[2 * j], pred[2 * j + 1]), -1
        return ((pred[2 * k], pred[2 * k + 1]) if k >= 0 else None), -1

    def _lean(self, track: float) -> None:
        """Turn from the tracked target (in direction ``track``, rad: what ``_set`` returned)
        toward another place, keeping the tracked one in the field; with `leave`, a due
        reappearance that does not fit beside it wins (mode anticipate)."""
        half = self._half_field()
        if not math.isfinite(half):
            return
        point, due = self._lean_point()
        if point is None:
            return
        want = self._direction(point[0], point[1])
        if not (math.isfinite(track) and math.isfinite(want)):
            return
        room = half - self._lean_margin           # (conditional expressions, not max/min: see geometry.py)
        if 0.0 > room:
            room = 0.0
        d = wrap_angle(want - track)
        if due >= 0 and self.leave and abs(d) > 2.0 * room:
            # both do not fit: the reappearance lean_margin inside the field's far edge, the
            # field reaching back toward the tracked target as far as it can
            self.flat.target_direction[0] = wrap_angle(want - math.copysign(room, d))
            self.flat.mode[0] = ANTICIPATE
            self._leave_tracked(due)
            return
        d = -room if -room > d else d             # clipped to [-room, room]
        self.flat.target_direction[0] = wrap_angle(track + (room if room < d else d))

    def _leave_tracked(self, due: int) -> None:
        """Remember the tracked target (the visible one at the attention point) and its velocity,
        to come back to it once target ``due`` has been seen (`return_ticks`)."""
        if self.prediction is None or self.return_ticks <= 0 or self._left.target >= 0:
            return
        att, pred, prev = self.flat.attention, self.flat.prediction, self._f_prev
        ax, ay = att[0], att[1]
        j, best = -1, math.inf
        for i in range(self._n):
            if self._f_vis[i]:
                d = (pred[2 * i] - ax) ** 2 + (pred[2 * i + 1] - ay) ** 2
                if d < best:
                    j, best = i, d
        if j < 0:
            return
        x, y = pred[2 * j], pred[2 * j + 1]
        vx, vy = x - prev[2 * j], y - prev[2 * j + 1]
        if not (self._f_was_vis[j] and math.isfinite(vx + vy)):
            vx = vy = 0.0
        self._left.leave(j, due, x, y, vx, vy)

    def _search(self) -> bool:
        """Sweep +-fov/2 around the predicted direction of a hidden target with an expectation,
        one full sweep for each such target in turn (the one due soonest first); False if none."""
        if self.prediction is None:
            return False
        half = self._half_field()
        k, ks = self._expected_hidden()
        if k < 0 or not math.isfinite(half) or half >= math.pi:
            return False                             # a field all around sees it anyway: nothing to search
        if self._searching and self._search_u - half >= 4.0 * half:   # one sweep done: the next target
            self._search_u = half
            self._search_k += 1
        if self._searching and len(ks) > 1:
            k = ks[self._search_k % len(ks)]
        pred = self.flat.prediction
        centre = self._direction(pred[2 * k], pred[2 * k + 1])
        if not math.isfinite(centre):
            return False
        if not self._searching:                      # start at the centre, moving with scan_speed's sign
            self._searching = True
            self._search_u = half
            self._search_k = 0
        self._search_u += abs(self.scan_speed) * self.dt
        offset = triangle_sweep(self._search_u, half)
        if self.scan_speed < 0:
            offset = -offset
        self.flat.target_direction[0] = wrap_angle(centre + offset)
        self._exploring = False
        self.flat.mode[0] = SEARCH
        return True

    def _expects(self, k: int) -> bool:
        """Whether target k has an expectation (time_to_appearance >= 0); then lingering where it
        vanished is pointless (paper: an *unassociated* event holds the focus for a while)."""
        return self.linger_unassociated and k >= 0 and self.flat.time_to_appearance[k] >= 0.0

    def _anticipated(self) -> int:
        """Index of the hidden target to anticipate, or -1: among the hidden targets with an
        expectation that is due within `lead` or certain enough, the soonest; ties: the most
        certain (NaN certainty as -1), then the first."""
        tta, cert, hidden = self.flat.time_to_appearance, self.flat.certainty_in, self._f_hidden
        lead, threshold = self.lead, self.certainty_threshold
        best, soonest, best_c = -1, math.inf, -math.inf   # one pass: the first of the soonest, most certain
        for i in range(self._n):
            t = tta[i]
            # NaN compares False: no expectation, or not certain
            if t >= 0.0 and hidden[i] and (t <= lead or cert[i] >= threshold):
                c = cert[i]
                c = -1.0 if c != c else c
                if t < soonest or best < 0:
                    best, soonest, best_c = i, t, c
                elif t == soonest and c > best_c:
                    best, best_c = i, c
        return best

    def _start_direction(self) -> float:
        if self.head is not None and self.tick_index > 0:
            h = self.flat.head[0]
            if math.isfinite(h):
                return h
        return self.flat.target_direction[0]

    def _explore(self) -> None:
        if not self._exploring:                     # exploring starts now, from where the head is
            self._exploring = True
            self._explore_start = self._start_direction()
            self._explore_k = 0
            if not self._full_turn:                 # as a phase u in [0, 4*half) of a triangle wave
                a = wrap_angle(self._explore_start - self._home)
                a = min(max(a, -self._half), self._half)
                self._explore_start = a + self._half
        self._explore_k += 1
        step = self.scan_speed * self.dt * self._explore_k   # exact at every tick, no drift
        out = self.flat.target_direction
        if self._full_turn:
            out[0] = wrap_angle(self._explore_start + step)
        elif self._half <= 0.0:
            out[0] = self._home
        else:
            offset = triangle_sweep(self._explore_start + step, self._half)
            out[0] = wrap_angle(self._home + offset)

    # -- the tick --------------------------------------------------------------------------
    def tick(self):
        if self.tick_index == 0 and self.home is None and self.poses.shape[1] >= 3:
            h = float(self.poses[self.self_index, 2])   # the body heading, now that the poses are known
            if math.isfinite(h):
                self._home = wrap_angle(h)
                self.target_direction[0] = self._home
        visible, vis, was_vis, hidden = self.flat.visible, self._f_vis, self._f_was_vis, self._f_hidden
        vanished, any_visible = -1, False
        for i in range(self._n):
            was = was_vis[i] = vis[i]
            v = vis[i] = visible[i] > 0.5
            hidden[i] = not v
            any_visible = any_visible or v
            if vanished < 0 and was and not v:
                vanished = i                        # the first target that vanished this tick
        if vanished >= 0:
            self._vanished = vanished
        self._left.age()
        if any_visible:
            self._since_visible = 0
            att = self.flat.attention
            lost = self._f_lost_place
            x, y = lost[0], lost[1] = att[0], att[1]
            due = self._left.due
            back = self._left.place(vis, self.return_ticks) if due >= 0 and vis[due] else None
            if back is not None:
                self._set(RETURN, back)            # the reappearance was seen: back to the one left
            else:
                track = self._set(TRACK, (x, y))
                if self.lean:
                    self._lean(track)
            self._keep_prediction()
            return
        self._since_visible += 1
        k = self._anticipated()
        back = None if k >= 0 else self._left.place(vis, self.return_ticks)
        if k >= 0:
            exp = self.flat.expected_appearance
            self._set(ANTICIPATE, (exp[2 * k], exp[2 * k + 1]))
        elif back is not None:
            self._set(RETURN, back)
        elif self._since_visible <= self.linger and not self._expects(self._vanished):
            lost = self._f_lost_place
            self._set(LINGER, (lost[0], lost[1]))
        elif not (self.search and self._search()):
            self._searching = False
            self._explore()
            self.flat.mode[0] = EXPLORE
        self._keep_prediction()

    def _keep_prediction(self) -> None:
        """The predictions of this tick, for the velocity of a target left next tick (`leave`)."""
        if self.leave and self.prediction is not None:
            self._f_prev[:] = self.flat.prediction

    def _set(self, mode: Mode, point) -> float:
        """Look at ``point``, (x, y) world m (floats), in ``mode``; returns its direction (rad)."""
        self._exploring = False
        self._searching = False
        self.flat.mode[0] = mode
        return self._look_at(point[0], point[1])


def _farthest(prediction, attention, hidden) -> int:
    """The row of ``prediction`` (flat (n, 2)) farthest from ``attention`` (flat (2,)), hidden
    rows counted at -1 (as numpy's argmax: the first largest; a NaN distance wins)."""
    ax, ay = attention[0], attention[1]
    best, best_d = 0, -math.inf
    for i in range(len(hidden)):
        if hidden[i]:
            d = -1.0
        else:
            dx, dy = prediction[2 * i] - ax, prediction[2 * i + 1] - ay
            d = dx * dx + dy * dy
            if d != d:
                return i
        if d > best_d:
            best, best_d = i, d
    return best
