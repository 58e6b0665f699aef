"""VisualFilter: what one scout sees of the other robots (paper section 3.1, "Visual Filtering").

Frame: the world frame, metres, x right, y up; angles in radians, counter-clockwise
from +x (``fov`` is given in degrees).
"""
from __future__ import annotations

import math

import numpy as np

from ikaros_py import Input, Module, Output, Parameter

from ..geometry import SegmentRectTest, in_visual_field

__all__ = ["VisualFilter"]


def _n_targets(module):
    """(m, 2), m = len(targets), or rows of poses - 1"""
    return (_count(module), 2)


def _n_targets_1(module):
    """(m,), m = len(targets), or rows of poses - 1"""
    return (_count(module),)


def _count(module) -> int:
    targets = module.targets
    if not isinstance(targets, list):
        raise module.parameter_error("targets", f"must be a list of row indices of poses, got {targets!r}")
    if targets:
        return len(targets)
    return max(module.input_shape("poses")[0] - 1, 0)     # raises Unresolved until poses is known


class VisualFilter(Module):
    """One scout's view of the other robots: the visual field "curtains" the world
    (paper section 3.1, Fig. 5), and obstacles block the line of sight.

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
      touches an obstacle's edge counts as blocked, as does one lying wholly inside).

    Targets are points at their centres: ``body_radius`` does not enter the test
    (a partly visible robot whose centre is hidden counts as hidden); it is
    checked and kept as the documented size of the robots.  Other robots do not
    occlude.  A NaN heading sees nothing (unless fov is 360).

    ``positions``/``certainties`` connect to AttentiveTracker's inputs of the same
    names: the exact world position and 1.0 while visible, the last seen position
    and 0.0 while not (the scout's own position before the first sighting).
    """

    poses = Input(shape=(None, 3), doc="(n, 3) world poses [x, y, theta] of all robots (metres, radians), "
                                       "e.g. EpuckSim.poses")
    heading = Input(shape=(1,), optional=True,
                    doc="(1,) direction the scout looks, world frame, rad (its virtual head, e.g. "
                        "RobotHead.direction); unconnected: the scout's body heading")

    self_index = Parameter(default=0, min=0, doc="the scout's row in poses")
    targets = Parameter(default=[], type="list", items="int", shape=(None,), min=0,
                        doc="rows of poses to watch, in output order; [] = every robot except the scout")
    fov = Parameter(default=60.0, doc="full width of the visual field, degrees, in (0, 360] (360: all around)")
    range = Parameter(default=3.0, doc="how far the visual field reaches, metres (radius of the sector)")
    obstacles = Parameter(default=[], type="list", items="float", shape=(None, 4), unit="m",
                          doc="axis-aligned rectangles [xmin, ymin, xmax, ymax], metres, world frame, that "
                              "block the line of sight (xmin <= xmax, ymin <= ymax; equal makes a thin wall)")
    body_radius = Parameter(default=0.037,
                            doc="robot body radius, metres (e-puck: 0.037); visibility uses the centres, so "
                                "this does not change what is seen (see the class docstring)")

    positions = Output(shape=_n_targets, doc="(m, 2) target positions as the scout sees them, world metres: "
                                             "exact while visible, last seen while not (initially the "
                                             "scout's own position)")
    certainties = Output(shape=_n_targets_1, doc="(m,) 1.0 while the target is visible, 0.0 while not")
    line_of_sight = Output(shape=_n_targets_1,
                           doc="(m,) 1.0 where no obstacle blocks the segment scout -> target, whatever the "
                               "visual field (diagnostics)")
    field = Output(shape=(3, 2), doc="the visual field as a triangle [apex, left corner, right corner], world "
                                     "metres: the scout's position and the points at distance range at "
                                     "heading + fov/2 (left) and heading - fov/2 (right); for plots only; for "
                                     "fov >= 180 it is a poor approximation of the sector (at 360 both "
                                     "corners coincide behind the scout)")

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
        if not (math.isfinite(self.fov) and 0.0 < self.fov <= 360.0):
            raise self.parameter_error("fov", f"must be in (0, 360] degrees, got {self.fov!r}")
        if not (math.isfinite(self.range) and self.range > 0):
            raise self.parameter_error("range", f"must be a positive number of metres, got {self.range!r}")
        if not (math.isfinite(self.body_radius) and self.body_radius >= 0):
            raise self.parameter_error("body_radius", f"must be a non-negative number of metres, "
                                       f"got {self.body_radius!r}")
        rects = self._check_obstacles()

        m = len(rows)
        self._rows = np.array(rows, dtype=np.intp)
        self._fov = math.radians(self.fov)
        self._half = 0.5 * self._fov
        self._sight = SegmentRectTest(rects, m)
        self._tpose = np.zeros((m, 3))
        self._tpos = self._tpose[:, :2]            # a view: follows _tpose
        self._blocked = np.zeros(m, bool)
        self._infield = np.zeros(m, bool)
        self._vis = np.zeros(m, bool)
        self._vis_col = self._vis[:, None]         # a view: follows _vis
        self._seen = np.zeros(m, bool)
        self._unseen_col = np.zeros((m, 1), bool)
        self._work = (np.zeros((m, 2)), np.zeros(m), np.zeros(m), np.zeros(m, bool))
        self.line_of_sight[...] = 1.0
        self.positions[...] = self.poses[self.self_index, :2]   # a source's init may have written poses
        self.field[...] = self.poses[self.self_index, :2]

    def _check_obstacles(self) -> np.ndarray:
        obstacles = self.obstacles
        for i, r in enumerate(obstacles):
            if r[0] > r[2] or r[1] > r[3]:
                raise self.parameter_error("obstacles", f"entry {i} {list(r)!r} has xmin > xmax or ymin > ymax")
        return np.array(obstacles, dtype=np.float64).reshape(-1, 4)

    # -- the tick -------------------------------------------------------------------------------
    def tick(self):
        me = self.poses[self.self_index]
        own = me[:2]
        heading = float(me[2]) if self.heading is None else float(self.heading[0])
        np.take(self.poses, self._rows, axis=0, out=self._tpose)
        tpos = self._tpos

        self._sight.blocked(own, tpos, out=self._blocked)
        np.logical_not(self._blocked, out=self._vis)
        np.copyto(self.line_of_sight, self._vis)
        in_visual_field(own, heading, tpos, self._fov, self.range, out=self._infield, work=self._work)
        np.logical_and(self._vis, self._infield, out=self._vis)

        np.copyto(self.certainties, self._vis)
        np.copyto(self.positions, tpos, where=self._vis_col)
        np.logical_or(self._seen, self._vis, out=self._seen)
        np.logical_not(self._seen[:, None], out=self._unseen_col)
        np.copyto(self.positions, own, where=self._unseen_col)

        f = self.field
        f[0] = own
        reach = self.range
        a = heading + self._half
        f[1, 0] = own[0] + reach * math.cos(a)
        f[1, 1] = own[1] + reach * math.sin(a)
        a = heading - self._half
        f[2, 0] = own[0] + reach * math.cos(a)
        f[2, 1] = own[1] + reach * math.sin(a)
