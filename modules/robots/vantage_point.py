"""VantagePoint: where a scout would see more of what it had to predict (issue 22, 5b; the paper's
future work: "instruct the agent to move to a better position").

Frame: the world frame, metres, x right, y up; angles in radians.  Time in ticks.
"""
from __future__ import annotations

import math

import numpy as np

from ikaros_py import GraphError, Input, Module, Output, Parameter, State

from ..geometry import sight_blocked

__all__ = ["VantagePoint"]


def _n_candidates(module):
    """(k, 2), k = (2 floor(max_travel / spacing) + 1)^2: the square grid around the start"""
    return (_side(module) ** 2, 2)


def _n_candidates_1(module):
    """(k,), k = (2 floor(max_travel / spacing) + 1)^2"""
    return (_side(module) ** 2,)


def _side(module) -> int:
    travel, step = module.max_travel, module.spacing
    if not (math.isfinite(travel) and travel >= 0):
        raise module.parameter_error("max_travel", f"must be a non-negative number of metres, got {travel!r}")
    if not (math.isfinite(step) and step > 0):
        raise module.parameter_error("spacing", f"must be a positive number of metres, got {step!r}")
    half = int(math.floor(travel / step + 1e-9))
    if half > 50:
        raise module.parameter_error("spacing", f"gives {2 * half + 1} x {2 * half + 1} candidates (max_travel "
                                     f"{travel:g} m / spacing {step:g} m); at most 101 x 101")
    return 2 * half + 1


class VantagePoint(Module):
    """Learns, from what the scout itself knows, a point from which it would see more, and
    sends the scout there (EpuckSim.goals).

    Frames and units: world frame, metres, x right, y up; ticks.

    What it learns (nothing from ground truth): every ``sample_every`` ticks, for each target
    the tracker has seen at least once, the place where the scout knows it to be -- its
    tracker's ``prediction``: the seen position while ``visible``, the predicted one while
    hidden (AttentiveTracker: interpolated from where it vanished to where it is expected
    back).  Sampling stops at the decision.

    The decision, once, at tick ``settle_ticks``: candidate points on a square grid of
    step ``spacing`` around the scout's position at tick 0 (its start), within
    ``max_travel`` of it, are scored by the share of the remembered places that are in
    line of sight from there (within ``range``, and the segment meets no rectangle of
    ``obstacles`` grown by ``sight_margin`` on every side, :func:`modules.geometry.sight_blocked`)
    -- the places it saw are kept in view, those it had to predict behind an occluder are
    what a better point adds.  The margin is there because what the scout knows is shaped by
    where it stands: a target vanishes where its sight line from the start grazes an
    occluder's edge, so the places it was last seen lie on the edge of the start's view (in
    view from the start, by a hair, and from almost nowhere else) and an exact test rates the
    start best whatever lies behind the edge.  With the margin a place counts as in view
    only where the view of it is not at its edge.  A
    candidate is excluded (score NaN) when its body (``body_radius``) would leave
    ``arena`` or touch an obstacle, when the straight route to it would cross an obstacle,
    when it or its route comes within ``clearance`` of a remembered place of a target (a
    scout parked on a guard's route would block it: the simulator makes the guard wait),
    or when it is within ``clearance`` of another robot of ``poses`` (one not in
    ``targets``) at the decision.  The best candidate (ties: the nearer to the start; the
    start itself is the nearest) is output as ``best``; if ``move`` is on and it sees
    ``min_gain`` more of the places than the start does (a share, 0..1), it is also
    ``goal``, held from then on; otherwise ``goal`` stays NaN and the scout stays where it
    is.  ``move: false`` (the default) keeps the scout still (the paper's scouts) while
    still reporting where it would go.

    The scout's other modules read its pose from the simulator's ``poses``, so its visual
    field and attention follow it while it drives; what its tracker learned before is in
    world coordinates and stays (the disappearance places it learned from the start are
    the ones it relearns from the new point).
    """

    poses = Input(shape=(None, 3), doc="(n, 3) world poses [x, y, theta] of all robots (metres, radians), "
                                       "e.g. EpuckSim.poses: the scout's own row, and other robots to keep "
                                       "clear of")
    prediction = Input(shape=(None, 2), doc="(m, 2) where the scout's tracker puts each target, world metres "
                                            "(AttentiveTracker.prediction)")
    visible = Input(shape=(None,), doc="(m,) 1 while the tracker sees the target (AttentiveTracker.visible), "
                                       "else 0")

    self_index = Parameter(default=0, min=0, doc="the scout's row in poses")
    targets = Parameter(default=[], type="list", items="int", shape=(None,), min=0,
                        doc="rows of poses that are the tracked targets (not avoided as robots: their "
                            "remembered places are); [] = none")
    move = Parameter(default=False,
                     doc="drive to the chosen point (goal); false: stay still, goal stays NaN (best still "
                         "shows the choice)")
    settle_ticks = Parameter(default=920, min=1, unit="ticks",
                             doc="the tick of the decision: places are remembered until then (920: two laps of "
                                 "the paper's guards, 4.6 m at 0.1 m/s and 0.1 s per tick)")
    sample_every = Parameter(default=5, min=1, unit="ticks", doc="remember each target's place every this many ticks")
    max_travel = Parameter(default=0.4, min=0.0, unit="m",
                           doc="candidates lie within this distance of the scout's start, m")
    spacing = Parameter(default=0.1, unit="m", doc="step of the square grid of candidates, m")
    range = Parameter(default=3.0, unit="m",
                      doc="how far the scout sees, m (a remembered place further than this is not in view)")
    obstacles = Parameter(default=[], type="list", items="float", shape=(None, 4), unit="m",
                          doc="axis-aligned rectangles [xmin, ymin, xmax, ymax], metres, world frame, that block "
                              "the line of sight and that the scout's body and route avoid (the graph's "
                              "obstacles)")
    arena = Parameter(default=[-1.0, -1.0, 1.0, 1.0], type="list", items="float", shape=(4,), unit="m",
                      doc="[xmin, ymin, xmax, ymax] the scout's body stays inside, metres, world frame")
    body_radius = Parameter(default=0.037, min=0.0, unit="m",
                            doc="the scout's body radius, m: its distance kept from obstacles and the arena's edge")
    sight_margin = Parameter(default=0.02, min=0.0, unit="m",
                             doc="a remembered place counts as in view from a candidate when the sight line "
                                 "clears every obstacle by this much, m (0: the exact line of sight; see the "
                                 "class docstring)")
    clearance = Parameter(default=0.12, min=0.0, unit="m",
                          doc="distance, m, that a candidate and its route keep from every remembered place of a "
                              "target, and a candidate from other robots")
    min_gain = Parameter(default=0.05, min=0.0, max=1.0,
                         doc="move only if the best candidate has this much more of the remembered places in "
                             "line of sight than the start (a share, 0..1)")

    goal = Output(shape=(2,), doc="(2,) [x, y] to drive to, world metres: NaN until the decision, and after it "
                                  "if the scout stays; to EpuckSim.goals[self_index] with delay: 1")
    best = Output(shape=(2,), doc="(2,) the best candidate, world metres (NaN until the decision), even when "
                                  "the scout stays")
    gain = Output(shape=(1,), doc="(1,) the best candidate's share of remembered places in line of sight minus "
                                  "the start's (0..1; NaN until the decision)")
    candidates = Output(shape=_n_candidates, doc="(k, 2) the grid of candidate points, world metres (NaN until "
                                                 "tick 0 has shown the start)")
    scores = Output(shape=_n_candidates_1, doc="(k,) each candidate's share of remembered places in line of sight "
                                               "(0..1), NaN for an excluded candidate or before the decision")
    samples = Output(shape=(1,), doc="(1,) how many places are remembered")

    _start = State(doc="[x, y] of the scout at tick 0, m (None before)")
    _seen = State(doc="per target: seen at least once")
    _places = State(doc="the remembered places: flat [x, y, hidden (1.0/0.0), ...], world metres")
    _decided = State(doc="whether the decision has been taken")

    def init(self):
        n = self.poses.shape[0]
        if not self.self_index < n:
            raise self.parameter_error("self_index", f"must be a row of poses, 0..{n - 1}, got {self.self_index!r}")
        for t in self.targets:
            if not t < n or t == self.self_index:
                raise self.parameter_error("targets", f"entries must be rows of poses other than the scout's, got "
                                           f"{t!r}")
        m = self.prediction.shape[0]
        if self.visible.shape != (m,):
            raise GraphError(f"input 'visible' must be ({m},), one entry per row of prediction, got "
                             f"{self.visible.shape}")
        for name in ("range", "body_radius", "clearance", "sight_margin"):
            if not math.isfinite(getattr(self, name)):
                raise self.parameter_error(name, f"must be a finite number, got {getattr(self, name)!r}")
        for k, r in enumerate(self.obstacles):
            if r[0] > r[2] or r[1] > r[3]:
                raise self.parameter_error("obstacles", f"entry {k} {list(r)!r} has xmin > xmax or ymin > ymax")
        a = self.arena
        if not (a[0] < a[2] and a[1] < a[3]):
            raise self.parameter_error("arena", f"must be [xmin, ymin, xmax, ymax] with xmin < xmax, ymin < ymax, "
                                       f"got {list(a)!r}")
        self._rects = [tuple(float(v) for v in r) for r in self.obstacles]
        r = self.body_radius
        self._grown = [(x0 - r, y0 - r, x1 + r, y1 + r) for x0, y0, x1, y1 in self._rects]
        g = self.sight_margin
        self._sight = [(x0 - g, y0 - g, x1 + g, y1 + g) for x0, y0, x1, y1 in self._rects]
        self._others = [j for j in range(n) if j != self.self_index and j not in self.targets]
        self._m = m
        self._start = None
        self._seen = [False] * m
        self._places = []
        self._decided = False
        for out in (self.goal, self.best, self.gain, self.candidates, self.scores):
            out[...] = np.nan
        self.samples[...] = 0.0

    def tick(self):
        if self._start is None:
            me = 3 * self.self_index
            self._start = [self.flat.poses[me], self.flat.poses[me + 1]]
            self.candidates[...] = self._grid()
        if self._decided:
            return
        t = self.tick_index
        if t % self.sample_every == 0:
            self._remember()
        if t >= self.settle_ticks:
            self._decide()

    # -- learning -------------------------------------------------------------------------
    def _remember(self):
        pred, vis, seen, places = self.flat.prediction, self.flat.visible, self._seen, self._places
        for i in range(self._m):
            x, y = pred[2 * i], pred[2 * i + 1]
            visible = vis[i] > 0.5
            if visible:
                seen[i] = True
            if seen[i] and math.isfinite(x) and math.isfinite(y):
                places.extend((x, y, 0.0 if visible else 1.0))
        self.samples[0] = len(places) // 3

    # -- the decision ---------------------------------------------------------------------
    def _grid(self) -> np.ndarray:
        """(k, 2) the candidate grid centred on the start, row-major from the lower left."""
        side = int(round(math.sqrt(self.candidates.shape[0])))
        half = side // 2
        offsets = (np.arange(side) - half) * self.spacing
        gx, gy = np.meshgrid(self._start[0] + offsets, self._start[1] + offsets)
        return np.stack([gx.ravel(), gy.ravel()], axis=1)

    def _allowed(self, x: float, y: float) -> bool:
        sx, sy = self._start
        if math.hypot(x - sx, y - sy) > self.max_travel + 1e-9:
            return False
        r, a = self.body_radius, self.arena
        if not (a[0] + r <= x <= a[2] - r and a[1] + r <= y <= a[3] - r):
            return False
        if (x, y) != (sx, sy) and sight_blocked(sx, sy, x, y, self._grown):   # body or route meets an obstacle
            return False
        if any(x0 < x < x1 and y0 < y < y1 for x0, y0, x1, y1 in self._grown):
            return False
        c2, places = self.clearance ** 2, self._places
        for k in range(0, len(places), 3):
            if _segment_distance2(sx, sy, x, y, places[k], places[k + 1]) < c2:
                return False
        poses = self.flat.poses
        return all((poses[3 * j] - x) ** 2 + (poses[3 * j + 1] - y) ** 2 >= c2 for j in self._others)

    def score(self, x: float, y: float) -> float:
        """Share (0..1) of the remembered places within range of (x, y) and in line of sight from it,
        clearing every obstacle by sight_margin."""
        places, rects, reach2 = self._places, self._sight, self.range ** 2
        n = len(places) // 3
        if n == 0:
            return 0.0
        seen = 0
        for k in range(0, 3 * n, 3):
            px, py = places[k], places[k + 1]
            if (px - x) ** 2 + (py - y) ** 2 <= reach2 and not sight_blocked(x, y, px, py, rects):
                seen += 1
        return seen / n

    def _decide(self):
        self._decided = True
        sx, sy = self._start
        cand = self.candidates
        order = sorted(range(len(cand)), key=lambda k: (math.hypot(cand[k, 0] - sx, cand[k, 1] - sy), k))
        here = self.score(sx, sy)
        best, best_score = None, -math.inf
        for k in order:
            x, y = float(cand[k, 0]), float(cand[k, 1])
            if not self._allowed(x, y):
                continue
            s = self.scores[k] = self.score(x, y)
            if s > best_score + 1e-12:
                best, best_score = k, s
        if best is None:                   # nothing allowed (not even the start): stay
            self.gain[0] = 0.0
            return
        self.best[...] = cand[best]
        self.gain[0] = best_score - here
        if self.move and best_score - here >= self.min_gain and best_score > here:
            self.goal[...] = cand[best]


def _segment_distance2(x0: float, y0: float, x1: float, y1: float, px: float, py: float) -> float:
    """Squared distance from (px, py) to the segment (x0, y0) -> (x1, y1)."""
    dx, dy = x1 - x0, y1 - y0
    length2 = dx * dx + dy * dy
    t = ((px - x0) * dx + (py - y0) * dy) / length2 if length2 > 0.0 else 0.0
    t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
    ex, ey = x0 + t * dx - px, y0 + t * dy - py
    return ex * ex + ey * ey
