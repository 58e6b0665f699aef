"""VisualFilter: what one scout sees of the other robots (paper section 3.1, "Visual Filtering").

Frame: the world frame, metres, x right, y up; angles in radians, counter-clockwise
from +x (``fov`` is given in degrees).
"""
from __future__ import annotations

import math

import numpy as np

from ikaros_py import Input, Module, Output, Parameter, State
from ikaros_py.batched import min_instances

from ..geometry import in_visual_field_scalar, sight_blocked, sight_blocked_by_bodies
from ..rules import paper, rules_parameter
from .visual_filter_batch import batch_loaded, plan_batches

__all__ = ["VisualFilter"]


def _n_targets(module):
    """(m, 2), m = len(targets), or rows of poses - 1"""
    return (_count(module), 2)


def _n_targets_1(module):
    """(m,), m = len(targets), or rows of poses - 1"""
    return (_count(module),)


def _n_places(module):
    """(p,), p = rows of places (0 when unconnected)"""
    return (module.input_shape("places")[0] if module.is_connected("places") else 0,)


def _count(module) -> int:
    targets = module.targets
    if not isinstance(targets, list):
        raise module.parameter_error("targets", f"must be a list of row indices of poses, got {targets!r}")
    if targets:
        return len(targets)
    return max(module.input_shape("poses")[0] - 1, 0)     # raises Unresolved until poses is known


class VisualFilter(Module):
    """One scout's view of the other robots: the visual field "curtains" the world
    (paper section 3.1, Fig. 5), and obstacles and other robots block the line of sight.

    Frames and units: world frame, metres, x right, y up; angles in radians,
    counter-clockwise from +x; ``fov`` in degrees.

    The scout is row ``self_index`` of ``poses``; it looks along ``heading`` (its
    virtual head, e.g. from RobotHead) or, with heading unconnected, along its body
    heading poses[self_index, 2].  Its visual field is the closed circular sector of
    radius ``range`` and full angle ``fov`` centred on that direction (the paper's
    "triangle in front of the agent", with a round far edge).  A target is visible
    when all of these hold:

    * its centre is within ``range`` of the scout's centre,
    * the bearing of its centre is within +-fov/2 of the heading (inclusive; fov 360
      is all around),
    * the sight line, the segment from the scout's centre to the target's centre,
      meets no obstacle (closed axis-aligned rectangles; a sight line that only
      touches an obstacle's edge counts as blocked, as does one lying wholly inside),
    * and, with ``robots_occlude`` (the default), passes no other robot's body: the
      disc of radius ``body_radius`` around the centre of every row of ``poses``
      except the scout and the target (touching counts as blocked, as for obstacles).

    Targets are seen at their centres: a partly visible robot whose centre is hidden
    counts as hidden.  ``robots_occlude: false`` gives the paper's rule, where only
    obstacles hide (robots are points).  A NaN heading sees nothing (unless fov is 360).

    ``positions``/``certainties`` connect to AttentiveTracker's inputs of the same
    names: the exact world position and 1.0 while visible, the last seen position
    and 0.0 while not (the scout's own position before the first sighting).
    """

    poses = Input(shape=(None, 3), doc="(n, 3) world poses [x, y, theta] of all robots (metres, radians), "
                                       "e.g. EpuckSim.poses")
    heading = Input(shape=(1,), optional=True,
                    doc="(1,) direction the scout looks, world frame, rad (its virtual head, e.g. "
                        "RobotHead.direction); unconnected: the scout's body heading")
    places = Input(shape=(None, 2), optional=True,
                   doc="(p, 2) world places (m) to judge, e.g. AttentiveTracker.watch with delay: 1: is each "
                       "observable now? (output observable); NaN rows are not")

    self_index = Parameter(default=0, min=0, doc="the scout's row in poses")
    targets = Parameter(default=[], type="list", items="int", shape=(None,), min=0,
                        doc="rows of poses to watch, in output order; [] = every robot except the scout")
    fov = Parameter(default=60.0, live=True,
                    doc="full width of the visual field, degrees, in (0, 360] (360: all around)", unit="deg")
    range = Parameter(default=3.0, doc="how far the visual field reaches, metres (radius of the sector)", unit="m")
    obstacles = Parameter(default=[], type="list", items="float", shape=(None, 4), unit="m",
                          doc="axis-aligned rectangles [xmin, ymin, xmax, ymax], metres, world frame, that "
                              "block the line of sight (xmin <= xmax, ymin <= ymax; equal makes a thin wall)")
    body_radius = Parameter(default=0.037,
                            doc="robot body radius, metres (e-puck: 0.037): the disc by which another robot "
                                "blocks a sight line (with robots_occlude)", unit="m")
    rules = rules_parameter()
    robots_occlude = Parameter(default=True, default_when=paper(False),
                               doc="other robots' bodies block the line of sight like obstacles (false: only "
                                   "obstacles do, robots are points, as in the paper)")

    positions = Output(shape=_n_targets, doc="(m, 2) target positions as the scout sees them, world metres: "
                                             "exact while visible, last seen while not (initially the "
                                             "scout's own position)")
    certainties = Output(shape=_n_targets_1, doc="(m,) 1.0 while the target is visible, 0.0 while not")
    line_of_sight = Output(shape=_n_targets_1,
                           doc="(m,) 1.0 where no obstacle (and, with robots_occlude, no other robot's body) "
                               "blocks the segment scout -> target, whatever the visual field (diagnostics)")
    field = Output(shape=(3, 2), doc="the visual field as a triangle [apex, left corner, right corner], world "
                                     "metres: the scout's position and the points at distance range at "
                                     "heading + fov/2 (left) and heading - fov/2 (right); for plots only; for "
                                     "fov >= 180 it is a poor approximation of the sector (at 360 both "
                                     "corners coincide behind the scout)")

    observable = Output(shape=_n_places,
                        doc="(p,) 1.0 where the place of that row of places is in the visual field and in line of "
                            "sight (no obstacle and, with robots_occlude, no robot's body other than one standing "
                            "on the place blocks the segment scout -> place), else 0.0: where a target there "
                            "would be seen")

    _seen = State(doc="per target: seen at least once (an unseen one shows the scout's position)")

    # -- set-up ------------------------------------------------------------------------------
    def init(self):
        n = self.poses.shape[0]
        if not self.self_index < n:
            raise self.parameter_error("self_index", f"must be a row of poses, 0..{n - 1}, got {self.self_index!r}")
        targets = self.targets
        if targets:
            for t in targets:
                if not t < n:
                    raise self.parameter_error("targets", f"entries must be rows of poses, 0..{n - 1}, got {t!r}")
                if t == self.self_index:
                    raise self.parameter_error("targets", f"must not contain the scout itself (row {t})")
            if len(set(targets)) != len(targets):
                raise self.parameter_error("targets", f"has repeated rows: {targets!r}")
            rows = list(targets)
        else:
            rows = [i for i in range(n) if i != self.self_index]
            if not rows:
                raise self.parameter_error("targets", "is empty and poses has no robot besides the scout: "
                                           "nothing to watch")
        self._set_fov()
        if not (math.isfinite(self.range) and self.range > 0):
            raise self.parameter_error("range", f"must be a positive number of metres, got {self.range!r}")
        if not (math.isfinite(self.body_radius) and self.body_radius >= 0):
            raise self.parameter_error("body_radius", f"must be a non-negative number of metres, "
                                       f"got {self.body_radius!r}")
        rects = self._check_obstacles()

        self._rows = list(rows)
        self._rects = [tuple(float(v) for v in r) for r in rects]     # cached edges, plain floats
        self._seen = [False] * len(rows)
        # per target: the rows whose bodies may block its sight line (all but scout and target)
        self._blockers = [[j for j in range(n) if j not in (self.self_index, row)] if self.robots_occlude else []
                          for row in rows]
        # Plain-Python tick on the ports' flat views, self.flat (for speed: two targets and six
        # rectangles are ~5x cheaper in float arithmetic than in ~100 numpy calls on 2-12 elements)
        self.line_of_sight[...] = 1.0
        self._others = [j for j in range(n) if j != self.self_index] if self.robots_occlude else []
        self.positions[...] = self.poses[self.self_index, :2]   # a source's init may have written poses
        self.field[...] = self.poses[self.self_index, :2]

    def _check_obstacles(self) -> np.ndarray:
        obstacles = self.obstacles
        for i, r in enumerate(obstacles):
            if r[0] > r[2] or r[1] > r[3]:
                raise self.parameter_error("obstacles", f"entry {i} {list(r)!r} has xmin > xmax or ymin > ymax")
        return np.array(obstacles, dtype=np.float64).reshape(-1, 4)

    def _set_fov(self):
        """Check fov and derive the angles the tick uses (in init, and when fov changes live)."""
        if not (math.isfinite(self.fov) and 0.0 < self.fov <= 360.0):
            raise self.parameter_error("fov", f"must be in (0, 360] degrees, got {self.fov!r}")
        self._fov = math.radians(self.fov)
        self._half = 0.5 * self._fov

    def parameters_changed(self, names):
        self._set_fov()

    # -- the tick -------------------------------------------------------------------------------
    def tick(self):
        poses, me = self.flat.poses, 3 * self.self_index
        ox, oy = poses[me], poses[me + 1]
        heading = poses[me + 2] if self.flat.heading is None else self.flat.heading[0]
        rects, half, reach = self._rects, self._half, self.range
        radius, blockers = self.body_radius, self._blockers
        found = []                                       # per target: (clear, visible, x, y)
        for k, row in enumerate(self._rows):
            x, y = poses[3 * row], poses[3 * row + 1]
            clear = not (sight_blocked(ox, oy, x, y, rects) or
                         (blockers[k] and sight_blocked_by_bodies(ox, oy, x, y, poses, blockers[k], radius)))
            found.append((clear, clear and in_visual_field_scalar(ox, oy, heading, x, y, half, reach), x, y))
        self._write_outputs(ox, oy, heading, found)

    def _write_outputs(self, ox, oy, heading, found):
        """Every write of a tick, given what it found: the scout at (ox, oy) looking along
        ``heading`` (rad), and per target, in order, (whether its sight line is clear,
        whether it is visible, its x, its y) (metres).  The batched path
        (visual_filter_batch.py) compiles a statement-for-statement copy of it (and of tick and
        judge_places); ``ikaros-py check`` and the lockstep tests hold the two to the same bits."""
        positions, certainties, line_of_sight = self.flat.positions, self.flat.certainties, self.flat.line_of_sight
        seen = self._seen
        for k, (clear, visible, x, y) in enumerate(found):
            line_of_sight[k] = 1.0 if clear else 0.0
            if visible:
                certainties[k] = 1.0
                positions[2 * k], positions[2 * k + 1] = x, y
                seen[k] = True
            else:
                certainties[k] = 0.0
                if not seen[k]:
                    positions[2 * k], positions[2 * k + 1] = ox, oy
        half, reach = self._half, self.range
        f = self.flat.field
        f[0], f[1] = ox, oy
        a = heading + half
        f[2], f[3] = ox + reach * math.cos(a), oy + reach * math.sin(a)
        a = heading - half
        f[4], f[5] = ox + reach * math.cos(a), oy + reach * math.sin(a)
        if self.flat.places is not None:
            self.judge_places(ox, oy, heading)

    def judge_places(self, ox: float, oy: float, heading: float) -> None:
        """Output ``observable``: each row of ``places`` in the visual field at (ox, oy) looking
        along ``heading`` (world m, rad) and in line of sight."""
        places, out, poses = self.flat.places, self.flat.observable, self.flat.poses
        rects, half, reach, radius = self._rects, self._half, self.range, self.body_radius
        finite = math.isfinite
        for q in range(len(out)):
            x, y = places[2 * q], places[2 * q + 1]
            ok = (finite(x) and finite(y) and in_visual_field_scalar(ox, oy, heading, x, y, half, reach)
                  and not sight_blocked(ox, oy, x, y, rects))
            if ok and self._others:               # a robot on the place is what would be seen there
                rows = [j for j in self._others
                        if (poses[3 * j] - x) ** 2 + (poses[3 * j + 1] - y) ** 2 > radius * radius]
                ok = not sight_blocked_by_bodies(ox, oy, x, y, poses, rows, radius)
            out[q] = 1.0 if ok else 0.0

    # -- the batched fast path (Module.batch_tick; the batch class is in visual_filter_batch.py) ----
    # The compiled batch is faster from 2 instances (bench/bench_batches.py --class VisualFilter:
    # 2 scouts 25-26 against 18-19 us a tick, 4 52-56 against 27-31, 16 228-239 against 56-86,
    # 40 613-699 against 99-101); as AttentiveTracker's, from 16 on it also repays the ~0.9 s a
    # process takes to import Numba and load the compiled code in a run of a few thousand ticks.
    batch_min_instances = 16

    @classmethod
    def batch_tick(cls, instances):
        """Instances sharing poses, places' shape, obstacles, robots_occlude and body_radius tick
        as one compiled VisualFilterBatch when at least ``batch_min_instances`` of them do."""
        return plan_batches(instances, min_instances(cls))

    batch_break_even = 2           # per tick, once Numba's code is loaded (the measurements above)

    @classmethod
    def batch_ready(cls) -> bool:
        """Whether the compiled batch is loaded in this process (Module.batch_ready)."""
        return batch_loaded()

    # what `ikaros-py check` compares the batched path with tick on: six robots on a grid of
    # 0.25 m, bodies of radius 0.25 (sight lines along obstacle edges, touching bodies, of zero length), headings
    # in steps of 45 degrees (fov bounds met exactly), half the scouts on their body heading
    _CHECK_ROBOTS = 6
    _CHECK_OBSTACLES = [[-0.5, -0.25, 0.0, 0.25], [0.25, -0.75, 0.5, 0.0], [0.5, 0.25, 0.5, 1.0]]

    @classmethod
    def check_params(cls, rng, index):
        """Instance ``index`` of the check: its own row, fov and range; the first 24 share
        the obstacles (one batch), the others have none (too few to batch: ticked plainly)."""
        return {"self_index": index % cls._CHECK_ROBOTS,
                "fov": float(rng.choice([45.0, 90.0, 180.0, 270.0, 360.0])),
                "range": float(rng.choice([0.5, 1.0, 3.0])),
                "obstacles": cls._CHECK_OBSTACLES if index < 24 else [],
                "body_radius": 0.25}

    @classmethod
    def check_inputs(cls, rng, index):
        """One tick: the robots' poses (shared), and a heading for every even-numbered scout."""
        if index is None:
            n = cls._CHECK_ROBOTS
            return {"poses": np.column_stack([rng.integers(-4, 5, (n, 2)) / 4.0,
                                              rng.integers(-4, 5, n) * (math.pi / 4)])}
        return {"heading": rng.integers(-4, 5, 1) * (math.pi / 4)} if index % 2 == 0 else {}
