"""EpuckSim: kinematics of several e-puck robots, some following closed paths (paper section 3.2).

Frame: the world frame, metres, x right, y up; headings in radians, counter-clockwise
from +x, wrapped to (-pi, pi].  Wheel speeds in rad/s.  Time: ``self.dt`` seconds per
tick.
"""
from __future__ import annotations

import math

import numpy as np

from ikaros_py import Input, Module, Output, Parameter, State, Transient
from ikaros_py.errors import GraphError
from ikaros_py.flat import flat_view

from ..geometry import ClosedPolyline, wrap_angle, wrap_angle_scalar
# the motion model and the route follower, in files of their own; re-exported here (the
# tick looks them up in this module's namespace, so a test may patch them here)
from .kinematics import (AXLE, MAX_WHEEL_SPEED, WHEEL_RADIUS, diff_drive_step, diff_drive_step_scalar,
                         saturate_wheels, twist_to_wheels, wheels_to_twist)
from .track import Track as _Track

__all__ = ["EpuckSim", "diff_drive_step", "diff_drive_step_scalar", "wheels_to_twist", "twist_to_wheels", "saturate_wheels"]

HALF_PI = 0.5 * math.pi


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
    at ``speed``; a robot without one stays where it is (wheel speeds 0).

    Bodies: every robot is a disc of radius ``body_radius``; ``obstacles`` are closed
    axis-aligned rectangles.  Robots never overlap each other or an obstacle (touching
    is allowed): a robot whose step would make its disc overlap another robot's or an
    obstacle *waits* -- it does not move that tick (pose unchanged, ``wheel_speeds`` 0)
    and tries again the next one, so a guard behind a stopped robot queues until the
    way is free, and two robots driving head-on into each other wait for ever (no
    sliding, no path planning).  Path followers move in row order, each checked against
    the others' poses as they are at that moment, so no two final poses overlap.
    Starting poses that overlap are a parameter error.  The paper's obstacles are
    visual occluders the guards drive behind (and through): graphs/multi_agent.yaml
    gives the simulator no obstacles (``obstacles: []``).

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

    Driving to a goal (input ``goals``, optional): a robot without a path whose row of
    ``goals`` is finite drives there, one tick at a time: while the goal's bearing in the
    robot frame is more than ``goal_heading_tolerance`` off it turns on the spot (wheels
    +-speed/wheel_radius, at most the turn that faces the goal), then drives at ``speed``
    (at most the rest of the distance per tick) steering onto the bearing; within
    ``goal_tolerance`` of the goal it stops (wheel speeds 0).  The same wheel model
    (saturation) and collision rule as the path followers: a step that would overlap
    another body waits.  Goal drivers move after the path followers, in row order, and
    get no wheel noise (the followers' noise draws stay exactly those of a run without
    goals).  A NaN row (or a path follower's row) is no goal: the robot stays where it
    is.  Goals are read from tick 1 on: in a loop through the robot's own sensors the
    connection has delay: 1, and a delayed input reads 0 at tick 0 (the kernel's value
    before the start), which is no goal.  Unconnected, every robot without a path stays
    where it is, as before.

    After init: ``path_length`` (list, m; 0 for stationary robots), ``followers``
    (indices of path followers), ``progress(i)`` (arc length driven along the path by
    robot i, m), ``arc_position(i)`` (where it is along its path, m), ``start_fraction(i)``
    (where it started, lap fraction) and ``path_points(i)`` ((n, 2) vertices, or an empty
    (0, 2) array).
    """

    robots = Parameter(default=[[0.0, 0.0, 0.0]], type="list", items="float", shape=(None, 3), unit="m, m, rad",
                       doc="initial poses, one [x, y, theta] per robot (world frame: metres, metres, radians)")
    paths = Parameter(default=[], type="list", items="float", shape=(None, None, 2), unit="m",
                      doc="one entry per robot: a closed polyline [[x, y], ...] (metres, world frame, >= 2 "
                          "points, last joined to first) the robot follows forever, or [] for a robot that "
                          "stays where it is; a shorter list leaves the remaining robots stationary")
    speed = Parameter(default=0.1, unit="m/s", doc="cruise speed of the path followers, m/s (at most wheel_radius x "
                                       "max_wheel_speed, 0.1287 m/s for an e-puck)")
    wheel_radius = Parameter(default=WHEEL_RADIUS, unit="m", doc="wheel radius, m (e-puck: 0.0205)")
    axle = Parameter(default=AXLE, unit="m", doc="wheel separation, m (e-puck: 0.052)")
    max_wheel_speed = Parameter(default=MAX_WHEEL_SPEED, unit="rad/s", doc="wheel speed limit, rad/s (e-puck: 6.28)")
    lookahead = Parameter(default=0.06, unit="m", doc="pure-pursuit lookahead, m of arc length along the path")
    start = Parameter(default=[], type="list", items="float?", shape=(None,), min=0.0, max=1.0, unit="laps",
                      doc="lap fraction 0..1 (by arc length from the first vertex) where each path follower "
                          "starts, one entry per robot; the robot is placed on its path there, heading along "
                          "it; null keeps the pose from robots; missing entries are 0; exact unless "
                          "start_shift or start_jitter is set")
    start_shift = Parameter(default=0.0, unit="laps",
                            doc="width of a random shift of the start, lap fraction 0..1, drawn once from "
                                "rng, the same for every path follower: U[0, start_shift) (1 = anywhere on "
                                "the lap; 0 = none)")
    start_jitter = Parameter(default=0.0, unit="laps",
                             doc="width of each path follower's own random start offset, lap fraction 0..1, "
                                 "drawn from rng: U[-start_jitter/2, start_jitter/2) (changes the followers' "
                                 "relative phase; 0 = none)")
    obstacles = Parameter(default=[], type="list", items="float", shape=(None, 4), unit="m",
                          doc="axis-aligned rectangles [xmin, ymin, xmax, ymax], metres, world frame, that no "
                              "robot's body may overlap (a robot about to waits); [] = an open floor")
    body_radius = Parameter(default=0.037, min=0.0, unit="m", doc="radius of every robot's body, metres (e-puck: 0.037); robots "
                                               "keep their centres >= 2 body_radius apart, >= body_radius "
                                               "from obstacles (0: points, nothing collides)")
    wheel_noise = Parameter(default=0.0, unit="rad/s",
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

    goal_tolerance = Parameter(default=0.01, min=0.0, unit="m",
                               doc="a robot driving to a goal (input goals) stops within this distance of it, m")
    goal_heading_tolerance = Parameter(default=0.1, min=0.0, max=math.pi, unit="rad",
                                       doc="a robot driving to a goal turns on the spot while the goal's "
                                           "bearing is further than this off its heading, rad; within it, it "
                                           "drives")

    goals = Input(shape=(None, 2), optional=True,
                  doc="(n, 2) [x, y] a robot without a path drives to (world frame, metres; one row per robot; "
                      "a NaN row, or a path follower's row, is no goal), e.g. VantagePoint.goal into the "
                      "robot's row (sim.goals[i], delay: 1); unconnected: robots without a path stay still")

    poses = Output(shape=_n_robots, doc="(n, 3) [x, y, theta] of every robot: metres, radians, world frame")
    positions = Output(shape=_n_robots_2, doc="(n, 2) [x, y] of every robot, metres, world frame")
    laps = Output(shape=_n_robots_1, doc="(n,) completed laps of each path follower since its start, from "
                                         "the arc length driven along its path (0 for stationary robots)")
    wheel_speeds = Output(shape=_n_robots_2, doc="(n, 2) [left, right] wheel speeds commanded this tick, "
                                                 "rad/s, within +-max_wheel_speed")

    _tracks = State(doc="each path follower's route (path or branch), arc length s and s0, and pose",
                    save="_save_tracks", load="_load_tracks")
    _lap_count = State(doc="completed laps of each forking follower")
    route_log = State(doc="the routes drawn by each forking follower (0 path, 1 branch)")
    _cx = State(doc="x of every robot's centre, m (plain floats)")
    _cy = State(doc="y of every robot's centre, m")
    _ctheta = State(doc="heading of every robot without a path, rad (changes only when it drives to a goal)")
    _noise = Transient(doc="scratch: this tick's wheel noise")

    def _save_tracks(self):
        return [[t.robot, int(t.line is not self._paths[t.robot]), t.s, t.s0, t.x, t.y, t.theta]
                for t in self._tracks]

    def _load_tracks(self, data):
        tracks = []
        for robot, branch, s, s0, x, y, theta in data:
            t = _Track(robot, self._branch_lines[robot] if branch else self._paths[robot])
            t.s, t.s0, t.x, t.y, t.theta = s, s0, x, y, theta
            t.back = min(self.lookahead, 0.25 * t.L)           # the search window, as in init and _fork
            t.ahead = min(2.0 * self.lookahead + 2.0 * self.max_linear_speed * self.dt, 0.5 * t.L - t.back)
            tracks.append(t)
        self._tracks[:] = tracks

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
        self._rects = self._check_bodies()
        pose[:, 2] = wrap_angle(pose[:, 2])

        self.followers = [i for i, p in enumerate(paths) if p is not None]
        self._paths = paths
        self.path_length = [0.0] * n
        self._tracks = [_Track(i, paths[i]) for i in self.followers]
        for track in self._tracks:
            self.path_length[track.robot] = track.L

        # Arc-length state: s (unwrapped, monotonic) and s0 (at the start).
        starts = self._random_starts(starts)
        for track in self._tracks:
            i, frac = track.robot, starts[track.robot]
            if frac is None:
                track.s = track.nearest_arc(pose[i, :2])
            else:
                track.s = frac * track.L
                (pose[i, 0], pose[i, 1]), pose[i, 2] = track.point_at(track.s)
            track.s0 = track.s
            # search window of the projection, relative to s (see the class docstring)
            track.back = min(self.lookahead, 0.25 * track.L)
            track.ahead = min(2.0 * self.lookahead + 2.0 * self.max_linear_speed * self.dt,
                              0.5 * track.L - track.back)

        # routes that fork (branches): the robots, their completed laps, the routes drawn
        self._forking = {i for i in self.followers if self._branch_lines[i] is not None}
        self._lap_count = [0] * n
        self.route_log = {i: [] for i in self._forking}
        for track in self._tracks:
            track.x, track.y, track.theta = (float(v) for v in pose[track.robot])
        self.poses[...] = pose
        self.positions[...] = pose[:, :2]
        self.laps[...] = 0.0
        self.wheel_speeds[...] = 0.0
        # Per-tick access from plain Python (for speed: a few robots are ~10x cheaper in
        # float arithmetic than in numpy calls); stationary robots' rows never change.
        self._noise = np.zeros((len(self._tracks), 2))
        self._f_noise = flat_view(self._noise)
        # bodies: centres of every robot as plain floats (followers' kept current), obstacles
        self._cx, self._cy = [float(v) for v in pose[:, 0]], [float(v) for v in pose[:, 1]]
        self._reach2 = (2.0 * self.body_radius) ** 2
        self._check_start_overlaps(pose)
        self._ctheta = [float(v) for v in pose[:, 2]]
        self._bind_goals(n)

    def _bind_goals(self, n):
        """The rows that may drive to a goal (robots without a path), if goals is connected."""
        self._in_goals, self._drivers = None, []
        if self.goals is None:
            return
        if self.goals.shape != (n, 2):
            raise GraphError(f"input 'goals' must be ({n}, 2), one [x, y] row per robot, got "
                             f"{self.goals.shape}")
        for name in ("goal_tolerance", "goal_heading_tolerance"):
            if not math.isfinite(getattr(self, name)):
                raise self.parameter_error(name, f"must be a finite number, got {getattr(self, name)!r}")
        self._in_goals = self.flat.goals        # set: this sim drives robots to goals
        following = set(self.followers)
        self._drivers = [i for i in range(n) if i not in following]

    def _polylines(self, name, n):
        """Parameter ``name``'s entries as closed polylines, one per robot (None where empty), checked."""
        value = getattr(self, name)
        if len(value) > n:
            raise self.parameter_error(name, f"has {len(value)} entries but there are {n} robots")
        out = []
        for i in range(n):
            p = value[i] if i < len(value) else None
            if not p:
                out.append(None)
                continue
            try:
                out.append(ClosedPolyline(p, min_points=2))
            except ValueError as exc:
                raise self.parameter_error(name, f"entry {i} {exc}, got {p!r}") from None
        return out

    def _check_paths(self, n):
        return self._polylines("paths", n)

    def _check_branches(self, n, paths):
        """The branch polyline of each robot (None where there is none), checked."""
        out = self._polylines("branches", n)
        probs = self.branch_probability
        if len(probs) > n:
            raise self.parameter_error("branch_probability", f"has {len(probs)} entries but there are {n} robots")
        for i, line in enumerate(out):
            if line is None:
                continue
            if paths[i] is None:
                raise self.parameter_error("branches", f"entry {i}: robot {i} has no path to branch from")
            if not np.allclose(line.points[0], paths[i].points[0]):
                raise self.parameter_error("branches", f"entry {i} starts at {line.points[0].tolist()}, not at "
                                           f"its path's first vertex {paths[i].points[0].tolist()}")
        self._branch_p = [float(probs[i]) if i < len(probs) and probs[i] is not None else 0.0 for i in range(n)]
        return out

    def _fork(self, k: int, track: "_Track") -> "_Track":
        """Follower k has passed its first vertex: draw the route of its next lap (its
        branch with probability branch_probability, from rng) and follow it from here."""
        i = track.robot
        take = self.rng.random() < self._branch_p[i]
        new = _Track(i, self._branch_lines[i] if take else self._paths[i])
        new.s, new.s0 = track.s - track.L, 0.0                  # arc length from the first vertex
        new.back = min(self.lookahead, 0.25 * new.L)
        new.ahead = min(2.0 * self.lookahead + 2.0 * self.max_linear_speed * self.dt, 0.5 * new.L - new.back)
        new.x, new.y, new.theta = track.x, track.y, track.theta
        self._tracks[k] = new
        self._lap_count[i] += 1
        self.route_log[i].append(int(take))
        return new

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

    def _check_bodies(self):
        """Obstacles as (xmin, ymin, xmax, ymax) float tuples (their shape and numbers are
        checked by the parameter's declaration)."""
        for k, rect in enumerate(self.obstacles):
            if rect[0] > rect[2] or rect[1] > rect[3]:
                raise self.parameter_error("obstacles", f"entry {k} {list(rect)!r} has xmin > xmax or ymin > ymax")
        return [tuple(float(v) for v in rect) for rect in self.obstacles]

    def _check_start_overlaps(self, pose):
        """Robots may touch at the start, not overlap (each other or an obstacle)."""
        for i in range(self.n):
            x, y = float(pose[i, 0]), float(pose[i, 1])
            for j in range(i):
                d = math.hypot(x - pose[j, 0], y - pose[j, 1])
                if d * d < self._reach2:
                    raise self.parameter_error("robots", f"robots {j} and {i} overlap at the start: centres "
                                               f"{d:.3g} m apart, bodies need {2 * self.body_radius:g} m "
                                               "(2 x body_radius)")
            if self._in_obstacle(x, y):
                raise self.parameter_error("obstacles", f"robot {i} at ({x:.3g}, {y:.3g}) overlaps an "
                                           f"obstacle at the start (body_radius {self.body_radius:g} m)")

    def _check_start(self, n):
        start = self.start
        if len(start) > n:
            raise self.parameter_error("start", f"has {len(start)} entries but there are {n} robots")
        return [start[i] if i < len(start) else 0.0 for i in range(n)]

    def path_points(self, i) -> np.ndarray:
        """(n, 2) vertices of robot i's path (world metres), or an empty (0, 2) array."""
        p = self._paths[i]
        return np.zeros((0, 2)) if p is None else p.points.copy()

    def progress(self, i) -> float:
        """Arc length (m) robot i has driven along its path since the start (0 if stationary)."""
        if i not in self.followers:
            return 0.0
        track = self._tracks[self.followers.index(i)]
        return float(track.s - track.s0)

    def arc_position(self, i) -> float:
        """Where robot i is along its path now: arc length from the first vertex, m, in [0, L)
        (0 if stationary)."""
        if i not in self.followers:
            return 0.0
        track = self._tracks[self.followers.index(i)]
        return track.s % track.L

    def start_fraction(self, i) -> float:
        """The lap fraction (0..1, by arc length) where robot i started, after any random
        shift and jitter (0 if stationary)."""
        if i not in self.followers:
            return 0.0
        track = self._tracks[self.followers.index(i)]
        return track.s0 / track.L

    # -- the tick -------------------------------------------------------------------------------
    def tick(self):
        """Per follower: project onto the path, show the state, pure pursuit, move.

        Plain-Python floats: two followers on 4-segment paths are a few hundred flops,
        which numpy would spend ~1 us per call on (measured: 318 us per tick vectorised
        over the followers, see bench/bench_multi_agent.py)."""
        poses, positions, laps, wheels = self.flat.poses, self.flat.positions, self.flat.laps, self.flat.wheel_speeds
        cx, cy = self._cx, self._cy
        noisy = self.wheel_noise > 0.0
        if noisy and self._tracks:
            self.rng.standard_normal(out=self._noise)       # one draw per tick: (followers, 2), row-major
            noise = self._f_noise
        v_cruise, lookahead, r, axle = self.speed, self.lookahead, self.wheel_radius, self.axle
        wmax, wn, dt = self.max_wheel_speed, self.wheel_noise, self.dt
        gain = 2.0 * v_cruise / lookahead
        for k, track in enumerate(self._tracks):
            i = track.robot
            x, y, theta = track.x, track.y, track.theta
            track.project(x, y)
            if i in self._forking and track.s >= track.L:   # past the first vertex: a fork
                track = self._fork(k, track)
            poses[3 * i], poses[3 * i + 1], poses[3 * i + 2] = x, y, theta
            positions[2 * i], positions[2 * i + 1] = x, y
            laps[i] = (self._lap_count[i] if i in self._forking
                       else math.floor((track.s - track.s0) / track.L))
            # pure pursuit toward the path point lookahead metres of arc beyond s
            gx, gy = track.point_at_arc(track.s + lookahead)
            alpha = wrap_angle_scalar(math.atan2(gy - y, gx - x) - theta)
            # kappa = 2 sin(alpha) / lookahead, omega = v kappa.  A goal behind (|alpha| >
            # pi/2) turns at the largest curvature, 2 / lookahead, toward it (sin alone would
            # fall to 0 at alpha = pi: a reversing path).
            omega = (1.0 if alpha >= 0.0 else -1.0) if abs(alpha) > HALF_PI else math.sin(alpha)
            omega *= gain
            left, right = twist_to_wheels(v_cruise, omega, r, axle)
            left, right = saturate_wheels(left, right, wmax)        # slower, same curvature
            v, omega = wheels_to_twist(left, right, r, axle)
            if noisy:       # the wheels do the command plus noise (wheel_speeds shows the command)
                # each clipped to [-wmax, wmax]: min(max(w, -wmax), wmax) as conditional expressions in
                # the builtins' order (the same values; two builtin calls cost ~200 ns more)
                nl, nr = noise[2 * k] * wn + left, noise[2 * k + 1] * wn + right
                nl = -wmax if -wmax > nl else nl
                nr = -wmax if -wmax > nr else nr
                v, omega = wheels_to_twist(wmax if wmax < nl else nl, wmax if wmax < nr else nr, r, axle)
            nx, ny, ntheta = diff_drive_step_scalar(x, y, theta, v, omega, dt)
            if self._overlaps(i, nx, ny):
                left = right = 0.0                          # waits (see the class docstring)
            else:
                track.x, track.y, track.theta = nx, ny, ntheta
                cx[i], cy[i] = nx, ny
            wheels[2 * i], wheels[2 * i + 1] = left, right
        if self._in_goals is not None and self.tick_index > 0:     # tick 0: see the class docstring
            self._drive_to_goals()

    def _drive_to_goals(self):
        """Robots without a path: show the state, then turn toward / drive to the goal (see the
        class docstring)."""
        poses, positions, wheels, goals = self.flat.poses, self.flat.positions, self.flat.wheel_speeds, self._in_goals
        cx, cy, ct = self._cx, self._cy, self._ctheta
        v_cruise, r, axle, wmax, dt = self.speed, self.wheel_radius, self.axle, self.max_wheel_speed, self.dt
        spin = 2.0 * v_cruise / axle                    # wheels at +-speed / r: the turn rate on the spot
        tol, turn_tol = self.goal_tolerance, self.goal_heading_tolerance
        for i in self._drivers:
            x, y, theta = cx[i], cy[i], ct[i]
            poses[3 * i], poses[3 * i + 1], poses[3 * i + 2] = x, y, theta
            positions[2 * i], positions[2 * i + 1] = x, y
            gx, gy = goals[2 * i], goals[2 * i + 1]
            dist = math.hypot(gx - x, gy - y)
            if not dist > tol:                           # there, or no goal (NaN)
                wheels[2 * i] = wheels[2 * i + 1] = 0.0
                continue
            alpha = wrap_angle_scalar(math.atan2(gy - y, gx - x) - theta)
            # turn on the spot, or drive steering onto the bearing; neither overshoots in one tick
            v = 0.0 if abs(alpha) > turn_tol else min(v_cruise, dist / dt)
            omega = min(max(alpha / dt, -spin), spin)
            left, right = saturate_wheels(*twist_to_wheels(v, omega, r, axle), wmax)
            v, omega = wheels_to_twist(left, right, r, axle)
            nx, ny, ntheta = diff_drive_step_scalar(x, y, theta, v, omega, dt)
            if self._overlaps(i, nx, ny):
                left = right = 0.0                      # waits, as a path follower does
            else:
                cx[i], cy[i], ct[i] = nx, ny, ntheta
            wheels[2 * i], wheels[2 * i + 1] = left, right

    def _overlaps(self, i: int, x: float, y: float) -> bool:
        """Whether robot i's body at (x, y) would overlap another robot's body (at its
        current position) or an obstacle.  Touching is not overlapping."""
        reach2 = self._reach2
        if reach2 > 0.0:
            j = 0
            for cx, cy in zip(self._cx, self._cy):
                dx, dy = cx - x, cy - y
                if dx * dx + dy * dy < reach2 and j != i:
                    return True
                j += 1
        return bool(self._rects) and self._in_obstacle(x, y)

    def _in_obstacle(self, x: float, y: float) -> bool:
        """Whether a body at (x, y) overlaps an obstacle (its distance to the closed
        rectangle is below body_radius)."""
        r2 = self.body_radius * self.body_radius
        for xmin, ymin, xmax, ymax in self._rects:
            dx = xmin - x if x < xmin else x - xmax if x > xmax else 0.0
            dy = ymin - y if y < ymin else y - ymax if y > ymax else 0.0
            if dx * dx + dy * dy < r2:
                return True
        return False
