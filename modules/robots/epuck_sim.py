"""EpuckSim: kinematics of several e-puck robots, some following closed paths (paper section 3.2).

Frame: the world frame, metres, x right, y up; headings in radians, counter-clockwise
from +x, wrapped to (-pi, pi].  Wheel speeds in rad/s.  Time: ``self.dt`` seconds per
tick.
"""
from __future__ import annotations

import math

import numpy as np

from ikaros_py import Module, Output, Parameter

from ..geometry import ClosedPolyline, wrap_angle

__all__ = ["EpuckSim", "diff_drive_step", "wheels_to_twist", "twist_to_wheels", "saturate_wheels"]

# e-puck constants (shared/notes/anchors.md, "e-puck (for EpuckSim)")
WHEEL_RADIUS = 0.0205      # m
AXLE = 0.052               # m, wheel separation
MAX_WHEEL_SPEED = 6.28     # rad/s (1000 steps/s)


# -- differential drive: pure functions ----------------------------------------------------
def wheels_to_twist(left, right, wheel_radius=WHEEL_RADIUS, axle=AXLE):
    """Wheel speeds (rad/s) -> (v m/s, omega rad/s): v = r (wR + wL) / 2, omega = r (wR - wL) / L."""
    left, right = np.asarray(left, dtype=np.float64), np.asarray(right, dtype=np.float64)
    return wheel_radius * (right + left) / 2.0, wheel_radius * (right - left) / axle


def twist_to_wheels(v, omega, wheel_radius=WHEEL_RADIUS, axle=AXLE):
    """(v m/s, omega rad/s) -> (left, right) wheel speeds, rad/s (the inverse of wheels_to_twist)."""
    v, omega = np.asarray(v, dtype=np.float64), np.asarray(omega, dtype=np.float64)
    half = 0.5 * omega * axle
    return (v - half) / wheel_radius, (v + half) / wheel_radius


def saturate_wheels(left, right, max_wheel_speed=MAX_WHEEL_SPEED):
    """Scale each (left, right) pair by one factor <= 1 so that neither exceeds
    ``max_wheel_speed`` in magnitude: the speed drops, the curvature (their ratio) is kept."""
    left, right = np.asarray(left, dtype=np.float64), np.asarray(right, dtype=np.float64)
    peak = np.maximum(np.abs(left), np.abs(right))
    scale = np.where(peak > max_wheel_speed, max_wheel_speed / np.where(peak > 0, peak, 1.0), 1.0)
    return left * scale, right * scale


def diff_drive_step(pose, v, omega, dt, out=None):
    """Exact differential-drive motion over ``dt`` s at constant v (m/s) and omega (rad/s).

    pose: (..., 3) [x, y, theta]; v, omega broadcast against pose[..., 0].  For
    omega != 0 the robot moves on a circular arc of radius v/omega::

        x += (v/omega) [sin(theta + omega dt) - sin theta]
        y -= (v/omega) [cos(theta + omega dt) - cos theta]
        theta += omega dt

    evaluated in the algebraically identical, cancellation-free form
    x += v dt cos(theta + omega dt/2) sinc(omega dt/2) (y likewise with sin), which is
    the straight line x += v dt cos(theta) for omega = 0 and accurate for tiny omega.
    theta is wrapped to (-pi, pi].  Returns ``out`` (a new array if None; may be ``pose``).
    """
    pose = np.asarray(pose, dtype=np.float64)
    half = np.multiply(omega, 0.5 * dt)
    chord = np.sinc(half / math.pi)                   # np.sinc(x) = sin(pi x) / (pi x), 1 at 0
    chord *= v
    chord *= dt
    mid = pose[..., 2] + half
    if out is None:
        out = np.empty(np.broadcast_shapes(pose.shape, np.shape(v) + (3,), np.shape(omega) + (3,)))
    if out is not pose:
        out[...] = pose
    out[..., 0] += chord * np.cos(mid)
    out[..., 1] += chord * np.sin(mid)
    mid += half                                       # theta + omega dt
    wrap_angle(mid, out=out[..., 2])
    return out


def _robot_poses(module) -> np.ndarray:
    if not module.robots:
        raise module.parameter_error("robots", "must list at least one [x, y, theta] pose")
    return np.array(module.robots, dtype=np.float64)


def _n_robots(module):
    """(n, 3), n = number of robots"""
    return (len(_robot_poses(module)), 3)


def _n_robots_2(module):
    """(n, 2), n = number of robots"""
    return (len(_robot_poses(module)), 2)


def _n_robots_1(module):
    """(n,), n = number of robots"""
    return (len(_robot_poses(module)),)


class EpuckSim(Module):
    """Kinematic simulation of several e-puck robots (paper section 3: the guards and scouts).

    Each robot is a differential-drive e-puck (wheel radius ``wheel_radius``, wheel
    separation ``axle``, wheel speeds limited to +-``max_wheel_speed``).  A robot with
    a path (a closed polyline in the world frame) follows it forever by pure pursuit
    at ``speed``; a robot without one stays where it is (wheel speeds 0).  Kinematics
    only: no collisions.

    Randomness (what a real experiment would not control), drawn from ``self.rng``
    (seeded from the run seed and the instance name: same seed, same run, bit for
    bit; with all three parameters 0 nothing is drawn and the run is the old
    deterministic one):

    * ``start_shift``: one lap fraction u ~ U[0, start_shift) added to every path
      follower's start (all guards shifted together: where they are when the scouts
      start watching);
    * ``start_jitter``: each path follower's own lap fraction ~ U[-start_jitter/2,
      start_jitter/2) added to its start (the guards' relative phase); the sum is
      wrapped to [0, 1); a ``start`` entry of null is not moved;
    * ``wheel_noise``: each tick, every path follower's two wheel speeds get
      independent Gaussian noise of this standard deviation (rad/s) after the
      saturation, clipped again to +-max_wheel_speed; the robot moves with the noisy
      speeds, ``wheel_speeds`` shows the commanded ones, and pure pursuit corrects the
      drift from the next tick on.

    Frames and units: world frame, metres, x right, y up; headings in radians,
    counter-clockwise from +x, wrapped to (-pi, pi]; wheel speeds rad/s; time
    ``self.dt`` s per tick.

    Each tick shows the current state, then the robots move (tick 0 shows the
    initial poses; the pose at tick k is the state at time k dt):

    1. each path follower's arc-length position s along its path is updated by
       projecting the robot onto the path within a window [s - lookahead,
       s + 2 lookahead + 2 v_max dt] (never backwards: s is monotonic; no global
       search);
    2. ``poses``, ``positions`` and ``laps`` (floor of the arc length driven since the
       start divided by the path length) are written;
    3. pure pursuit: the goal is the path point ``lookahead`` metres of arc beyond s;
       alpha = its bearing in the robot frame, curvature kappa = 2 sin(alpha) /
       lookahead (2 sign(alpha) / lookahead for a goal behind, |alpha| > pi/2, so
       that a path doubling back is followed), v = speed, omega = v kappa;
       converted to wheel speeds, which are saturated at max_wheel_speed by scaling
       both wheels by one factor (the robot slows down in tight turns but keeps the
       curvature), written to ``wheel_speeds``, converted back to (v, omega);
    4. every robot moves by the exact differential-drive step over dt
       (:func:`diff_drive_step`).

    A path follower starts ON its path at lap fraction ``start[i]`` (measured by arc
    length from the path's first vertex; plus the random shift and jitter above, if
    any), heading along the path; its [x, y, theta]
    from ``robots`` is then ignored.  A ``start`` entry of null keeps the robot's
    pose from ``robots`` and starts s at the nearest point of the path.  Pure pursuit
    cuts polyline corners: by about lookahead/5 at a right angle (1.2 cm at the
    default 0.06 m, 0.8 cm at 0.04 m), and a lap takes P / speed within about 1%
    (the corner cut and the slowing down in turns about cancel).

    A route that forks: a follower with a ``branches`` entry (a second closed polyline
    from the same first vertex) draws, each time it passes that vertex, whether its next
    lap follows the branch (probability ``branch_probability``, from ``self.rng``) or its
    path; the first lap from the start follows the path.  Its ``laps`` counts passes of
    the first vertex, and ``route_log[i]`` lists the routes drawn (0 path, 1 branch).

    After init: ``path_length`` (list, m; 0 for stationary robots), ``followers``
    (indices of path followers), ``progress(i)`` (arc length driven along the path by
    robot i, m) and ``path_points(i)`` ((n, 2) vertices, or an empty (0, 2) array).
    """

    robots = Parameter(default=[[0.0, 0.0, 0.0]], type="list", items="float", shape=(None, 3),
                       doc="initial poses, one [x, y, theta] per robot (world frame: metres, metres, radians)")
    paths = Parameter(default=[], type="list", items="float", shape=(None, None, 2), unit="m",
                      doc="one entry per robot: a closed polyline [[x, y], ...] (metres, world frame, >= 2 "
                          "points, last joined to first) the robot follows forever, or [] for a robot that "
                          "stays where it is; a shorter list leaves the remaining robots stationary")
    speed = Parameter(default=0.1, doc="cruise speed of the path followers, m/s (at most wheel_radius x "
                                       "max_wheel_speed, 0.1287 m/s for an e-puck)")
    wheel_radius = Parameter(default=WHEEL_RADIUS, doc="wheel radius, m (e-puck: 0.0205)")
    axle = Parameter(default=AXLE, doc="wheel separation, m (e-puck: 0.052)")
    max_wheel_speed = Parameter(default=MAX_WHEEL_SPEED, doc="wheel speed limit, rad/s (e-puck: 6.28)")
    lookahead = Parameter(default=0.06, doc="pure-pursuit lookahead, m of arc length along the path")
    start = Parameter(default=[], type="list", items="float?", shape=(None,), min=0.0, max=1.0,
                      doc="lap fraction 0..1 (by arc length from the first vertex) where each path follower "
                          "starts, one entry per robot; the robot is placed on its path there, heading along "
                          "it; null keeps the pose from robots; missing entries are 0; exact unless "
                          "start_shift or start_jitter is set")
    start_shift = Parameter(default=0.0,
                            doc="width of a random shift of the start, lap fraction 0..1, drawn once from "
                                "rng, the same for every path follower: U[0, start_shift) (1 = anywhere on "
                                "the lap; 0 = none)")
    start_jitter = Parameter(default=0.0,
                             doc="width of each path follower's own random start offset, lap fraction 0..1, "
                                 "drawn from rng: U[-start_jitter/2, start_jitter/2) (changes the followers' "
                                 "relative phase; 0 = none)")
    wheel_noise = Parameter(default=0.0,
                            doc="standard deviation of per-tick Gaussian noise on each wheel speed of a path "
                                "follower, rad/s, drawn from rng (0 = none; the e-puck cruises at ~4.9 rad/s)")

    branches = Parameter(default=[], type="list", items="float", shape=(None, None, 2), unit="m",
                         doc="one entry per robot: [] or a second closed polyline (metres, world frame) starting "
                             "at the same first vertex as its path; on each lap the robot takes it instead of "
                             "its path with probability branch_probability (a route that forks, e.g. behind an "
                             "occluder)")
    branch_probability = Parameter(default=[], type="list", items="float", shape=(None,), min=0.0, max=1.0,
                                   doc="one entry per robot: the probability (0..1) of taking its branch on a lap, "
                                       "drawn from rng as the robot passes its first vertex; missing entries are 0")

    poses = Output(shape=_n_robots, doc="(n, 3) [x, y, theta] of every robot: metres, radians, world frame")
    positions = Output(shape=_n_robots_2, doc="(n, 2) [x, y] of every robot, metres, world frame")
    laps = Output(shape=_n_robots_1, doc="(n,) completed laps of each path follower since its start, from "
                                         "the arc length driven along its path (0 for stationary robots)")
    wheel_speeds = Output(shape=_n_robots_2, doc="(n, 2) [left, right] wheel speeds commanded this tick, "
                                                 "rad/s, within +-max_wheel_speed")

    # -- set-up ----------------------------------------------------------------------------
    def init(self):
        pose = _robot_poses(self)
        n = self.n = len(pose)
        for name in ("wheel_radius", "axle", "max_wheel_speed", "lookahead"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise self.parameter_error(name, f"must be a positive number, got {value!r}")
        self.max_linear_speed = self.wheel_radius * self.max_wheel_speed
        if not (math.isfinite(self.speed) and 0 < self.speed <= self.max_linear_speed * (1 + 1e-12)):
            raise self.parameter_error("speed", f"must be in (0, {self.max_linear_speed:.4g}] m/s (wheel_radius x "
                                       f"max_wheel_speed, the robot's top speed), got {self.speed!r}")
        for name, top in (("start_shift", 1.0), ("start_jitter", 1.0), ("wheel_noise", math.inf)):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= top):
                raise self.parameter_error(name, f"must be a number in [0, {top:g}], got {value!r}" if top < math.inf
                                           else f"must be a non-negative number, got {value!r}")
        paths = self._check_paths(n)
        self._branch_lines = self._check_branches(n, paths)
        starts = self._check_start(n)
        pose[:, 2] = wrap_angle(pose[:, 2])

        self.followers = [i for i, p in enumerate(paths) if p is not None]
        self._paths = paths
        self.path_length = [0.0] * n
        f = len(self.followers)
        self._fidx = np.array(self.followers, dtype=np.intp)
        smax = max([len(paths[i].points) for i in self.followers] +
                   [len(b.points) for b in self._branch_lines if b is not None], default=1)
        # Padded per-follower segment tables (f, smax): start point, direction, length,
        # arc length at the segment start; padding has length 0 and is never used.
        self._A = np.zeros((f, smax, 2))
        self._D = np.zeros((f, smax, 2))
        self._len = np.zeros((f, smax))
        self._cum = np.zeros((f, smax))
        self._cum_lookup = np.full((f, smax), np.inf)
        self._nseg = np.zeros(f, dtype=np.intp)
        self._L = np.zeros(f)
        self._lines = [paths[i] for i in self.followers]
        for row, line in enumerate(self._lines):
            s = len(line.points)
            self._A[row, :s], self._D[row, :s], self._len[row, :s] = line.points, line.segments, line.lengths
            self._cum[row, :s] = line.starts
            self._cum_lookup[row, :s] = line.starts
            self._nseg[row] = s
            self._L[row] = line.length
            self.path_length[self.followers[row]] = line.length
        self._len2 = np.where(self._len > 0, self._len ** 2, 1.0)
        self._valid = self._len > 0

        # Arc-length state: s (unwrapped, monotonic) and s0 (at the start).
        self._s = np.zeros(f)
        starts = self._random_starts(starts)
        for row, i in enumerate(self.followers):
            frac = starts[i]
            if frac is None:
                self._s[row] = self._nearest_arc(row, pose[i, :2])
            else:
                s = frac * self._L[row]
                xy, heading = self._point_at(row, s)
                self._s[row] = s
                pose[i, :2] = xy
                pose[i, 2] = heading
        self._s0 = self._s.copy()

        # Search window of the projection, relative to s (see the class docstring).
        self._back = np.minimum(self.lookahead, 0.25 * self._L)
        self._ahead = np.minimum(2.0 * self.lookahead + 2.0 * self.max_linear_speed * self.dt,
                                 0.5 * self._L - self._back)

        self._pose = pose                       # the state (the outputs show it each tick)
        self._v = np.zeros(n)
        self._omega = np.zeros(n)
        self._wheels = np.zeros((n, 2))
        self._rows = np.arange(f)
        # two copies of each segment's relative start (rel and rel - L) cover the wrap
        self._A2 = np.concatenate([self._A, self._A], axis=1)
        self._D2 = np.concatenate([self._D, self._D], axis=1)
        self._len_2 = np.concatenate([self._len, self._len], axis=1)
        self._len2_2 = np.concatenate([self._len2, self._len2], axis=1)
        self._lensafe_2 = np.sqrt(self._len2_2)
        self._valid2 = np.concatenate([self._valid, self._valid], axis=1)
        self._cum2 = np.concatenate([self._cum, self._cum], axis=1)
        self._shift2 = np.concatenate([np.zeros((f, smax)), np.ones((f, smax))], axis=1) * self._L[:, None]
        w = (f, 2 * smax)
        self._rel, self._lo, self._hi, self._t = (np.zeros(w) for _ in range(4))
        self._tlo, self._thi, self._dist = (np.zeros(w) for _ in range(3))
        self._ok = np.zeros(w, bool)
        self._nok = np.zeros(w, bool)
        self._q = np.zeros(w + (2,))
        self._noise = np.zeros((f, 2))
        # branching routes: rows that fork, the lap they are on, the route they take (0 path, 1 branch)
        self._forking = [row for row, i in enumerate(self.followers) if self._branch_lines[i] is not None]
        self._route = np.zeros(f, dtype=np.intp)
        self._lap_count = np.zeros(f)
        self.route_log = {i: [] for i in self.followers if self._branch_lines[i] is not None}
        self._write_outputs()

    def _check_paths(self, n):
        paths = self.paths
        if len(paths) > n:
            raise self.parameter_error("paths", f"has {len(paths)} entries but there are {n} robots")
        out = []
        for i in range(n):
            p = paths[i] if i < len(paths) else None
            if not p:
                out.append(None)
                continue
            try:
                arr = ClosedPolyline(p, min_points=2)
            except ValueError as exc:
                raise self.parameter_error("paths", f"entry {i} {exc}, got {p!r}") from None
            out.append(arr)
        return out

    def _check_branches(self, n, paths):
        """The branch polyline of each robot (None where there is none), checked."""
        branches, probs = self.branches, self.branch_probability
        for name, value in (("branches", branches), ("branch_probability", probs)):
            if len(value) > n:
                raise self.parameter_error(name, f"has {len(value)} entries but there are {n} robots")
        out = []
        for i in range(n):
            b = branches[i] if i < len(branches) else None
            if not b:
                out.append(None)
                continue
            if paths[i] is None:
                raise self.parameter_error("branches", f"entry {i}: robot {i} has no path to branch from")
            try:
                line = ClosedPolyline(b, min_points=2)
            except ValueError as exc:
                raise self.parameter_error("branches", f"entry {i} {exc}, got {b!r}") from None
            if not np.allclose(line.points[0], paths[i].points[0]):
                raise self.parameter_error("branches", f"entry {i} starts at {line.points[0].tolist()}, not at "
                                           f"its path's first vertex {paths[i].points[0].tolist()}")
            out.append(line)
        self._branch_p = [float(probs[i]) if i < len(probs) and probs[i] is not None else 0.0 for i in range(n)]
        return out

    def _set_route(self, row, line) -> None:
        """Make follower ``row`` follow ``line`` from its first vertex: its segment tables."""
        smax = self._A.shape[1]
        k = len(line.points)
        for arr in (self._A, self._D):
            arr[row] = 0.0
        self._len[row] = 0.0
        self._cum[row] = 0.0
        self._cum_lookup[row] = np.inf
        self._A[row, :k], self._D[row, :k], self._len[row, :k] = line.points, line.segments, line.lengths
        self._cum[row, :k] = line.starts
        self._cum_lookup[row, :k] = line.starts
        self._nseg[row] = k
        self._L[row] = line.length
        self._len2[row] = np.where(self._len[row] > 0, self._len[row] ** 2, 1.0)
        self._valid[row] = self._len[row] > 0
        for two, one in ((self._A2, self._A), (self._D2, self._D), (self._len_2, self._len),
                         (self._len2_2, self._len2), (self._valid2, self._valid), (self._cum2, self._cum)):
            two[row, :smax] = one[row]
            two[row, smax:] = one[row]
        self._lensafe_2[row] = np.sqrt(self._len2_2[row])
        self._shift2[row, :smax] = 0.0
        self._shift2[row, smax:] = line.length
        self._back[row] = min(self.lookahead, 0.25 * line.length)
        self._ahead[row] = min(2.0 * self.lookahead + 2.0 * self.max_linear_speed * self.dt,
                               0.5 * line.length - self._back[row])

    def _fork(self) -> None:
        """At the first vertex, a forking follower draws the route of its next lap."""
        for row in self._forking:
            if self._s[row] < self._L[row]:
                continue
            i = self.followers[row]
            self._s[row] -= self._L[row]                  # arc length from the first vertex again
            self._lap_count[row] += 1
            self._route[row] = int(self.rng.random() < self._branch_p[i])
            self._set_route(row, self._branch_lines[i] if self._route[row] else self._lines[row])
            self.route_log[i].append(int(self._route[row]))

    def _random_starts(self, starts):
        """``starts`` with the random shift and jitter added (lap fractions wrapped to [0, 1));
        draws nothing when both are 0, so that the phases are exactly ``start``."""
        if not self.followers or (self.start_shift == 0.0 and self.start_jitter == 0.0):
            return starts
        shift = self.rng.uniform(0.0, self.start_shift) if self.start_shift > 0 else 0.0
        jitter = (self.rng.uniform(-0.5 * self.start_jitter, 0.5 * self.start_jitter, len(self.followers))
                  if self.start_jitter > 0 else np.zeros(len(self.followers)))
        out = list(starts)
        for row, i in enumerate(self.followers):
            if out[i] is not None:
                out[i] = float((out[i] + shift + jitter[row]) % 1.0)
        return out

    def _check_start(self, n):
        start = self.start
        if len(start) > n:
            raise self.parameter_error("start", f"has {len(start)} entries but there are {n} robots")
        return [start[i] if i < len(start) else 0.0 for i in range(n)]

    # -- path geometry ------------------------------------------------------------------------
    def _point_at(self, row, s):
        """Point (x, y) and heading (rad) of follower ``row``'s path at arc length s."""
        line = self._lines[row]
        return np.array(line.point_at(s)), line.heading_at(s)

    def _nearest_arc(self, row, p):
        """Arc length of the nearest path point to p (a global search, used once at set-up)."""
        return float(self._lines[row].project(p)[0][0])

    def path_points(self, i) -> np.ndarray:
        """(n, 2) vertices of robot i's path (world metres), or an empty (0, 2) array."""
        p = self._paths[i]
        return np.zeros((0, 2)) if p is None else p.points.copy()

    def progress(self, i) -> float:
        """Arc length (m) robot i has driven along its path since the start (0 if stationary)."""
        if i not in self.followers:
            return 0.0
        row = self.followers.index(i)
        return float(self._s[row] - self._s0[row])

    # -- the tick -------------------------------------------------------------------------------
    def tick(self):
        if self.followers:
            self._project()
            if self._forking:
                self._fork()
        self._write_outputs()
        if self.followers:
            self._pursue()
        self.wheel_speeds[...] = self._wheels
        diff_drive_step(self._pose, self._v, self._omega, self.dt, out=self._pose)

    def _write_outputs(self):
        self.poses[...] = self._pose
        self.positions[...] = self._pose[:, :2]
        if self.followers:
            self.laps[self._fidx] = np.floor((self._s - self._s0) / self._L)
            for row in self._forking:                     # laps: passes of the first vertex
                self.laps[self.followers[row]] = self._lap_count[row]

    def _project(self):
        """Advance s by projecting each follower onto its path within the window around s."""
        p = self._pose[self._fidx, :2]                         # (f, 2)
        s, L = self._s, self._L[:, None]
        rel, lo, hi, t, ok = self._rel, self._lo, self._hi, self._t, self._ok
        back, ahead = self._back[:, None], self._ahead[:, None]
        # relative arc length of each segment start, in [-back, L - back), and a copy - L
        np.subtract(self._cum2, s[:, None], out=rel)
        np.add(rel, back, out=rel)
        np.mod(rel, L, out=rel)
        np.subtract(rel, back, out=rel)
        np.subtract(rel, self._shift2, out=rel)
        # the part of each segment inside the window [-back, ahead]
        np.maximum(rel, -back, out=lo)
        np.add(rel, self._len_2, out=hi)
        np.minimum(hi, ahead, out=hi)
        np.less_equal(lo, hi, out=ok)
        np.logical_and(ok, self._valid2, out=ok)
        # closest point of that part: the projection parameter clipped to it
        np.subtract(lo, rel, out=self._tlo)
        np.divide(self._tlo, self._lensafe_2, out=self._tlo)
        np.subtract(hi, rel, out=self._thi)
        np.divide(self._thi, self._lensafe_2, out=self._thi)
        np.subtract(p[:, None, :], self._A2, out=self._q)
        np.einsum("fsk,fsk->fs", self._q, self._D2, out=t)
        np.divide(t, self._len2_2, out=t)
        np.clip(t, self._tlo, self._thi, out=t)
        np.multiply(t[..., None], self._D2, out=self._q)
        np.add(self._q, self._A2, out=self._q)
        np.subtract(self._q, p[:, None, :], out=self._q)
        np.hypot(self._q[..., 0], self._q[..., 1], out=self._dist)
        np.logical_not(ok, out=self._nok)
        np.copyto(self._dist, np.inf, where=self._nok)
        j = np.argmin(self._dist, axis=1)
        rows = self._rows
        delta = rel[rows, j] + t[rows, j] * self._len_2[rows, j]
        np.add(s, np.maximum(delta, 0.0), out=s)

    def _pursue(self):
        """Pure-pursuit command of every follower -> saturated wheel speeds and (v, omega)."""
        rows, fidx = self._rows, self._fidx
        # the goal: the path point lookahead metres of arc beyond s
        u = np.mod(self._s + self.lookahead, self._L)
        j = np.sum(self._cum_lookup <= u[:, None], axis=1) - 1       # segment holding u
        frac = (u - self._cum[rows, j]) / self._len[rows, j]
        goal = self._A[rows, j] + frac[:, None] * self._D[rows, j]
        pose = self._pose[fidx]
        alpha = np.arctan2(goal[:, 1] - pose[:, 1], goal[:, 0] - pose[:, 0]) - pose[:, 2]
        wrap_angle(alpha, out=alpha)
        # kappa = 2 sin(alpha) / lookahead, omega = v kappa.  A goal behind
        # (|alpha| > pi/2) turns at the largest curvature, 2 / lookahead, toward it
        # (sin alone would fall to 0 at alpha = pi: a reversing path).
        omega = np.sin(alpha)
        np.copyto(omega, np.where(alpha >= 0.0, 1.0, -1.0), where=np.abs(alpha) > 0.5 * math.pi)
        omega *= 2.0 * self.speed / self.lookahead
        left, right = twist_to_wheels(self.speed, omega, self.wheel_radius, self.axle)
        left, right = saturate_wheels(left, right, self.max_wheel_speed)   # slower, same curvature
        v, omega = wheels_to_twist(left, right, self.wheel_radius, self.axle)
        self._wheels[fidx, 0] = left
        self._wheels[fidx, 1] = right
        self._v[fidx] = v
        self._omega[fidx] = omega
        if self.wheel_noise > 0.0:
            self._add_wheel_noise(left, right)

    def _add_wheel_noise(self, left, right):
        """(v, omega) of the followers from their commanded wheel speeds plus Gaussian noise
        (wheel_noise rad/s), clipped to +-max_wheel_speed; ``_wheels`` keeps the command."""
        noise = self._noise
        self.rng.standard_normal(out=noise)
        noise *= self.wheel_noise
        noise[:, 0] += left
        noise[:, 1] += right
        np.clip(noise, -self.max_wheel_speed, self.max_wheel_speed, out=noise)
        v, omega = wheels_to_twist(noise[:, 0], noise[:, 1], self.wheel_radius, self.axle)
        self._v[self._fidx] = v
        self._omega[self._fidx] = omega
