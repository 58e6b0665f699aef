"""Differential-drive kinematics of an e-puck: wheel speeds <-> twist, saturation, the exact
step over one tick (EpuckSim's motion model, paper section 3.2).

Frame: the world frame, metres, x right, y up; headings in radians, counter-clockwise
from +x, wrapped to (-pi, pi].  Wheel speeds in rad/s, v in m/s, omega in rad/s, dt in s.
"""
from __future__ import annotations

import math

import numpy as np

from ..geometry import wrap_angle, wrap_angle_scalar

__all__ = ["WHEEL_RADIUS", "AXLE", "MAX_WHEEL_SPEED", "diff_drive_step", "diff_drive_step_scalar",
           "wheels_to_twist", "twist_to_wheels", "saturate_wheels"]

# e-puck constants (shared/notes/anchors.md, "e-puck (for EpuckSim)")
WHEEL_RADIUS = 0.0205      # m
AXLE = 0.052               # m, wheel separation
MAX_WHEEL_SPEED = 6.28     # rad/s (1000 steps/s)


# -- differential drive: pure functions ----------------------------------------------------
# Each takes arrays (elementwise) or two Python floats; floats take a plain-float path
# (EpuckSim's per-tick use: a numpy call costs ~1 us whatever its size).
def wheels_to_twist(left, right, wheel_radius=WHEEL_RADIUS, axle=AXLE):
    """Wheel speeds (rad/s) -> (v m/s, omega rad/s): v = r (wR + wL) / 2, omega = r (wR - wL) / L."""
    if type(left) is float and type(right) is float:
        return wheel_radius * (right + left) / 2.0, wheel_radius * (right - left) / axle
    left, right = np.asarray(left, dtype=np.float64), np.asarray(right, dtype=np.float64)
    return wheel_radius * (right + left) / 2.0, wheel_radius * (right - left) / axle


def twist_to_wheels(v, omega, wheel_radius=WHEEL_RADIUS, axle=AXLE):
    """(v m/s, omega rad/s) -> (left, right) wheel speeds, rad/s (the inverse of wheels_to_twist)."""
    if not (type(v) is float and type(omega) is float):
        v, omega = np.asarray(v, dtype=np.float64), np.asarray(omega, dtype=np.float64)
    half = 0.5 * omega * axle
    return (v - half) / wheel_radius, (v + half) / wheel_radius


def saturate_wheels(left, right, max_wheel_speed=MAX_WHEEL_SPEED):
    """Scale each (left, right) pair by one factor <= 1 so that neither exceeds
    ``max_wheel_speed`` in magnitude: the speed drops, the curvature (their ratio) is kept."""
    if type(left) is float and type(right) is float:
        a, b = abs(left), abs(right)
        peak = b if b > a else a                     # max(a, b), without the builtin's call
        scale = max_wheel_speed / peak if peak > max_wheel_speed else 1.0
        return left * scale, right * scale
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


def diff_drive_step_scalar(x: float, y: float, theta: float, v: float, omega: float, dt: float):
    """:func:`diff_drive_step` for one robot in plain floats: the new (x, y, theta)."""
    half = omega * (0.5 * dt)
    chord = (math.sin(half) / half if half != 0.0 else 1.0) * v * dt
    mid = theta + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), wrap_angle_scalar(mid + half)
