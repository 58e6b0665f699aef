"""RobotHead: the virtual head of a robot, turning at a limited rate (paper section 3.1, "Robot Head").

Frame: the world frame; angles in radians, counter-clockwise from +x, wrapped to (-pi, pi].
"""
from __future__ import annotations

import math

from ikaros_py import Input, Module, Output, Parameter, State

from ..geometry import wrap_angle_scalar

__all__ = ["RobotHead"]


class RobotHead(Module):
    """The virtual head of a robot: a look direction that turns toward a target
    direction at a limited rate (paper section 3.1; the e-puck has no head, so the
    overhead-camera set-up gives each agent a virtual one).

    Frame and units: world frame, radians, counter-clockwise from +x, wrapped to
    (-pi, pi]; ``max_speed`` in rad/s, time ``self.dt`` s per tick.

    Each tick the head turns toward ``target_direction`` the shortest way round
    (correct across +-pi; a target exactly opposite is approached counter-clockwise)
    by at most max_speed x dt, and lands exactly on the target when it is within
    that step.  Unconnected, NaN or infinite target: the head holds its direction.
    Tick 0 already moves: ``direction`` after tick k is the direction at time (k+1) dt.
    """

    target_direction = Input(shape=(1,), optional=True,
                             doc="(1,) where the head should point, world frame, rad (e.g. from "
                                 "EpistemicAction); NaN or unconnected: hold")
    initial_direction = Parameter(default=0.0, doc="head direction at the start, world frame, rad", unit="rad")
    max_speed = Parameter(default=3.0, doc="turn rate limit, rad/s (>= 0; 0 freezes the head)", unit="rad/s")

    direction = Output(shape=(1,), doc="(1,) head direction, world frame, rad, wrapped to (-pi, pi]")
    _dir = State(doc="the head direction, rad (a plain float: what direction shows)")

    def init(self):
        if not math.isfinite(self.initial_direction):
            raise self.parameter_error("initial_direction", f"must be a finite angle in radians, "
                                       f"got {self.initial_direction!r}")
        if not (math.isfinite(self.max_speed) and self.max_speed >= 0):
            raise self.parameter_error("max_speed", f"must be a non-negative turn rate in rad/s, "
                                       f"got {self.max_speed!r}")
        self._dir = wrap_angle_scalar(float(self.initial_direction))
        self._step = self.max_speed * self.dt
        self.direction[0] = self._dir

    def tick(self):
        if self.target_direction is None:
            return
        target = self.flat.target_direction[0]          # flat views: no numpy scalar per tick
        if not math.isfinite(target):
            return
        target = wrap_angle_scalar(target)
        delta = wrap_angle_scalar(target - self._dir)       # shortest way round, (-pi, pi]
        step = self._step
        if abs(delta) <= step:
            self._dir = target
        else:
            self._dir = wrap_angle_scalar(self._dir + (step if delta > 0 else -step))
        self.flat.direction[0] = self._dir
