"""VisualFilter: what one scout sees of the other robots (paper section 3.1, "Visual Filtering").

Frame: the world frame, metres, x right, y up; angles in radians, counter-clockwise
from +x (``fov`` is given in degrees).
"""
from __future__ import annotations

import math

import numpy as np

from ikaros_py import Input, Module, Output, Parameter, State
from ikaros_py.flat import flat_view

from ..geometry import in_visual_field_scalar, sight_blocked, sight_blocked_by_bodies, wrap_angle
from ..rules import paper, rules_parameter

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
        # Plain-Python tick on flat views (for speed: two targets and six rectangles are
        # ~5x cheaper in float arithmetic than in ~100 numpy calls on 2-12 elements)
        self._in_poses = flat_view(self.poses)
        self._in_heading = None if self.heading is None else flat_view(self.heading)
        self._out_positions, self._out_certainties = flat_view(self.positions), flat_view(self.certainties)
        self._out_line_of_sight, self._out_field = flat_view(self.line_of_sight), flat_view(self.field)
        self.line_of_sight[...] = 1.0
        self._in_places = flat_view(self.places) if self.is_connected("places") else None
        self._out_observable = flat_view(self.observable)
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
        poses, me = self._in_poses, 3 * self.self_index
        ox, oy = poses[me], poses[me + 1]
        heading = poses[me + 2] if self._in_heading is None else self._in_heading[0]
        positions, certainties, line_of_sight = self._out_positions, self._out_certainties, self._out_line_of_sight
        rects, seen, half, reach = self._rects, self._seen, self._half, self.range
        radius, blockers = self.body_radius, self._blockers
        for k, row in enumerate(self._rows):
            x, y = poses[3 * row], poses[3 * row + 1]
            clear = not (sight_blocked(ox, oy, x, y, rects) or
                         (blockers[k] and sight_blocked_by_bodies(ox, oy, x, y, poses, blockers[k], radius)))
            line_of_sight[k] = 1.0 if clear else 0.0
            if clear and in_visual_field_scalar(ox, oy, heading, x, y, half, reach):
                certainties[k] = 1.0
                positions[2 * k], positions[2 * k + 1] = x, y
                seen[k] = True
            else:
                certainties[k] = 0.0
                if not seen[k]:
                    positions[2 * k], positions[2 * k + 1] = ox, oy
        f = self._out_field
        f[0], f[1] = ox, oy
        a = heading + half
        f[2], f[3] = ox + reach * math.cos(a), oy + reach * math.sin(a)
        a = heading - half
        f[4], f[5] = ox + reach * math.cos(a), oy + reach * math.sin(a)
        if self._in_places is not None:
            self.judge_places(ox, oy, heading)

    def judge_places(self, ox: float, oy: float, heading: float) -> None:
        """Output ``observable``: each row of ``places`` in the visual field at (ox, oy) looking
        along ``heading`` (world m, rad) and in line of sight."""
        places, out, poses = self._in_places, self._out_observable, self._in_poses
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


def _batch_tick(cls, instances):
    """VisualFilter.batch_tick (see ikaros_py.batched): the sight-line and field tests of
    all instances vectorised with numpy, the outputs written per instance as the serial
    tick does.  Instances that watch the same poses array with the same number of targets,
    obstacles, robots_occlude and body_radius form one batch (fov, range, rows and heading
    may differ) if they are at least ``batch_min_instances``; others tick on their own."""
    groups: dict = {}
    for m in instances:
        key = (m.poses.__array_interface__["data"][0], m.poses.shape, len(m._rows), tuple(m._rects),
               bool(m.robots_occlude), float(m.body_radius))
        groups.setdefault(key, []).append(m)
    calls = []
    for group in groups.values():
        if len(group) >= cls.batch_min_instances:
            calls.append(_VisualFilterBatch(group).tick)
        else:
            calls.extend(m.tick for m in group)
    if len(calls) == 1:
        return calls[0]

    def tick_all():
        for call in calls:
            call()
    return tick_all


VisualFilter.batch_tick = classmethod(_batch_tick)
# Below this many instances the plain-Python tick is faster (measured with bench_swarm.py's
# graph: the batch costs 0.8x the serial ticks at 16 scouts, 1.9x less at 40).
VisualFilter.batch_min_instances = 24


class _VisualFilterBatch:
    """The arrays of one batch: K instances x m targets = S sight lines, k obstacles, n
    robots.  Structure of arrays ((S,), (S, k), (S, n), x and y apart): numpy is slow on
    a last axis of length 2."""

    def __init__(self, instances):
        self.instances = instances
        first = instances[0]
        self.poses = first.poses
        self.flat = first.poses.reshape(-1)                 # a view: [x0, y0, th0, x1, ...]
        n, m, K = first.poses.shape[0], len(first._rows), len(instances)
        S = K * m
        self.m = m
        self_rep = np.repeat([i.self_index for i in instances], m).astype(np.intp)
        targets = np.array([r for i in instances for r in i._rows], dtype=np.intp)
        self.i_ox, self.i_oy, self.i_tx, self.i_ty = 3 * self_rep, 3 * self_rep + 1, 3 * targets, 3 * targets + 1
        self.i_cx, self.i_cy = 3 * np.arange(n), 3 * np.arange(n) + 1
        self.half = np.repeat([i._half for i in instances], m)
        self.reach = np.repeat([float(i.range) for i in instances], m)
        self.around = np.repeat([i._half >= math.pi for i in instances], m)
        rects = np.array(first._rects, dtype=np.float64).reshape(-1, 4)
        self.k = len(rects)
        self.xmin, self.ymin, self.xmax, self.ymax = (rects[:, j].copy() for j in range(4))
        self.radius2 = float(first.body_radius) ** 2
        self.occlude = bool(first.robots_occlude)
        if self.occlude:                 # robot j may block sight line s unless it is its scout or target
            self.may_block = np.ones((S, n), bool)
            self.may_block[np.arange(S), self_rep] = False
            self.may_block[np.arange(S), targets] = False
        self.headings = np.zeros(K)
        vec = lambda: np.zeros(S)      # noqa: E731
        self.ox, self.oy, self.tx, self.ty, self.dx, self.dy = (vec() for _ in range(6))
        self.dist, self.ang, self.heading_rep = vec(), vec(), vec()
        self.blocked, self.ok, self.ok2 = np.zeros(S, bool), np.zeros(S, bool), np.zeros(S, bool)
        self.cx, self.cy = np.zeros(n), np.zeros(n)
        self.sk = [np.zeros((S, self.k)) for _ in range(7)]
        self.skb = np.zeros((S, self.k), bool)
        self.sn = [np.zeros((S, n)) for _ in range(4)]
        self.snb = np.zeros((S, n), bool)
        self.len2 = vec()

    def _slab(self, o, d, lo, hi, tmin, tmax):
        """t-interval (tmin, tmax), each (S, k), of every sight line inside every
        obstacle's slab along one axis (SegmentRectTest's rule, parallel lines included)."""
        np.subtract(lo[None, :], o[:, None], out=tmin)
        np.subtract(hi[None, :], o[:, None], out=tmax)
        parallel = not d.all()
        if parallel:                     # inside the slab for every t, or never (from the numerators)
            zero = (d == 0.0)[:, None]
            inside = (tmin <= 0.0) & (tmax >= 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            np.divide(tmin, d[:, None], out=tmin)
            np.divide(tmax, d[:, None], out=tmax)
        swap = self.sk[6]
        np.minimum(tmin, tmax, out=swap)
        np.maximum(tmin, tmax, out=tmax)
        np.copyto(tmin, swap)
        if parallel:
            np.copyto(tmin, np.where(inside, -np.inf, np.inf), where=zero)
            np.copyto(tmax, np.where(inside, np.inf, -np.inf), where=zero)

    def tick(self):
        flat, m = self.flat, self.m
        ox, oy, tx, ty, dx, dy = self.ox, self.oy, self.tx, self.ty, self.dx, self.dy
        np.take(flat, self.i_ox, out=ox)
        np.take(flat, self.i_oy, out=oy)
        np.take(flat, self.i_tx, out=tx)
        np.take(flat, self.i_ty, out=ty)
        np.subtract(tx, ox, out=dx)
        np.subtract(ty, oy, out=dy)
        blocked = self.blocked
        if self.k:
            ax, bx, ay, by, enter, leave, _ = self.sk
            self._slab(ox, dx, self.xmin, self.xmax, ax, bx)
            self._slab(oy, dy, self.ymin, self.ymax, ay, by)
            np.maximum(ax, ay, out=enter)
            np.maximum(enter, 0.0, out=enter)
            np.minimum(bx, by, out=leave)
            np.minimum(leave, 1.0, out=leave)
            np.less_equal(enter, leave, out=self.skb)
            np.any(self.skb, axis=1, out=blocked)
        else:
            blocked[...] = False
        if self.occlude:                 # robot bodies: the closest point of each sight line to each robot
            relx, rely, t, g = self.sn
            np.take(flat, self.i_cx, out=self.cx)
            np.take(flat, self.i_cy, out=self.cy)
            np.subtract(self.cx[None, :], ox[:, None], out=relx)
            np.subtract(self.cy[None, :], oy[:, None], out=rely)
            np.multiply(relx, dx[:, None], out=t)
            np.multiply(rely, dy[:, None], out=g)
            np.add(t, g, out=t)
            np.multiply(dx, dx, out=self.len2)
            np.add(self.len2, dy * dy, out=self.len2)
            np.divide(t, self.len2[:, None], out=t, where=self.len2[:, None] > 0)
            np.clip(t, 0.0, 1.0, out=t)
            np.multiply(t, dx[:, None], out=g)
            np.subtract(g, relx, out=relx)                      # x of p0 + t d - c
            np.multiply(t, dy[:, None], out=g)
            np.subtract(g, rely, out=rely)
            np.multiply(relx, relx, out=relx)
            np.multiply(rely, rely, out=rely)
            np.add(relx, rely, out=relx)
            np.less_equal(relx, self.radius2, out=self.snb)
            np.logical_and(self.snb, self.may_block, out=self.snb)
            np.any(self.snb, axis=1, out=self.ok)
            np.logical_or(blocked, self.ok, out=blocked)
        # the visual field (in_visual_field_scalar for every sight line)
        for k, inst in enumerate(self.instances):
            h = inst._in_heading
            self.headings[k] = flat[inst.self_index * 3 + 2] if h is None else h[0]
        np.copyto(self.heading_rep.reshape(-1, m), self.headings[:, None])
        dist, ang, ok, ok2 = self.dist, self.ang, self.ok, self.ok2
        np.hypot(dx, dy, out=dist)
        np.arctan2(dy, dx, out=ang)
        np.subtract(ang, self.heading_rep, out=ang)
        wrap_angle(ang, out=ang)
        np.abs(ang, out=ang)
        np.less_equal(ang, self.half, out=ok)
        np.logical_or(ok, self.around, out=ok)
        np.equal(dist, 0.0, out=ok2)
        np.logical_or(ok, ok2, out=ok)
        np.less_equal(dist, self.reach, out=ok2)
        np.logical_and(ok, ok2, out=ok)
        np.logical_not(blocked, out=ok2)
        clear = ok2.tolist()
        np.logical_and(ok, ok2, out=ok)
        visible = ok.tolist()
        txs, tys = tx.tolist(), ty.tolist()
        # outputs and state per instance, as the serial tick writes them
        s = 0
        for inst in self.instances:
            poses, me = inst._in_poses, 3 * inst.self_index
            ox_, oy_ = poses[me], poses[me + 1]
            positions, certainties, line_of_sight = inst._out_positions, inst._out_certainties, \
                inst._out_line_of_sight
            seen = inst._seen
            for k in range(m):
                line_of_sight[k] = 1.0 if clear[s] else 0.0
                if visible[s]:
                    certainties[k] = 1.0
                    positions[2 * k], positions[2 * k + 1] = txs[s], tys[s]
                    seen[k] = True
                else:
                    certainties[k] = 0.0
                    if not seen[k]:
                        positions[2 * k], positions[2 * k + 1] = ox_, oy_
                s += 1
            heading = poses[me + 2] if inst._in_heading is None else inst._in_heading[0]
            f, half, reach = inst._out_field, inst._half, inst.range
            f[0], f[1] = ox_, oy_
            a = heading + half
            f[2], f[3] = ox_ + reach * math.cos(a), oy_ + reach * math.sin(a)
            a = heading - half
            f[4], f[5] = ox_ + reach * math.cos(a), oy_ + reach * math.sin(a)
            if inst._in_places is not None:
                inst.judge_places(ox_, oy_, heading)
