"""Planar geometry shared by the modules: angle wrapping, closed polylines by arc
length, segment-versus-rectangle intersection (line of sight past obstacles) and
visual-field tests.

Frames: any planar frame; the robot modules use the world frame (metres, x right,
y up; angles in radians, counter-clockwise from +x, wrapped to (-pi, pi]), the vision
modules the image frame (pixels, x right, y down).  Obstacles are closed axis-aligned
rectangles ``[xmin, ymin, xmax, ymax]`` (a zero width or height makes a thin wall).

``sight_blocked``, ``sight_blocked_by_bodies`` and ``in_visual_field_scalar`` test one
segment or point in plain floats: for a few sight lines they are several times faster
than numpy calls (which cost ~1 us each however small the array).  The tests hold
vectorised reference versions (``tests/modules/geometry_reference.py``) and check that
these agree with them.
"""
from __future__ import annotations

import bisect
import math

import numpy as np

__all__ = ["TWO_PI", "wrap_angle", "wrap_angle_scalar", "triangle_sweep", "field_angle", "ClosedPolyline",
           "sight_blocked", "sight_blocked_by_bodies", "in_visual_field_scalar"]

TWO_PI = 2.0 * math.pi


# -- angles ----------------------------------------------------------------------------
def wrap_angle(a, out=None) -> np.ndarray:
    """Angles ``a`` (rad) wrapped to (-pi, pi]; elementwise, into ``out`` if given (may be ``a``).

    Angles already in (-pi, pi] are returned unchanged, bit for bit.
    """
    a = np.asarray(a, dtype=np.float64)
    if out is None:
        out = a.copy()
    elif out is not a:
        np.copyto(out, a)
    outside = (a <= -math.pi) | (a > math.pi)
    if outside.any():
        np.subtract(math.pi, out, out=out, where=outside)
        np.mod(out, TWO_PI, out=out, where=outside)        # [0, 2 pi], 2 pi only by rounding
        np.subtract(math.pi, out, out=out, where=outside)  # (-pi, pi], or -pi by that rounding
        np.add(out, TWO_PI, out=out, where=out <= -math.pi)
    return out


_PI, _MINUS_PI = math.pi, -math.pi      # one global read each, not math.pi's two lookups (and a negation)


def wrap_angle_scalar(a: float) -> float:
    """One angle (rad) wrapped to (-pi, pi] (plain float arithmetic, for per-tick scalars);
    unchanged if already in that range."""
    if _MINUS_PI < a <= _PI:
        return a
    w = _PI - (_PI - a) % TWO_PI
    return w + TWO_PI if w <= _MINUS_PI else w


def triangle_sweep(phase: float, half: float) -> float:
    """The offset (rad, in [-half, half]) of a back-and-forth sweep over [-half, half]
    after ``phase`` rad of travel from -half: rising for 2 half, then falling for 2 half
    (a triangle wave of period 4 half).  ``half`` > 0 (rad); plain floats."""
    w = 2.0 * half
    u = phase % (2.0 * w)
    return (u if u <= w else 2.0 * w - u) - half


# -- visual field ------------------------------------------------------------------------
def field_angle(ax: float, ay: float, lx: float, ly: float, rx: float, ry: float) -> float:
    """The width (rad, in (0, 2 pi]) of a visual field drawn as a triangle with apex (ax, ay) and
    corners (lx, ly) (left, at heading + fov/2) and (rx, ry) (right, at heading - fov/2), any
    planar frame: the angle from the right corner to the left one, counter-clockwise; 2 pi when
    the corners coincide (fov 360); NaN when a corner is not finite or is the apex.  Plain floats."""
    lx, ly = lx - ax, ly - ay
    rx, ry = rx - ax, ry - ay
    if not (math.isfinite(lx + ly + rx + ry) and (lx != 0.0 or ly != 0.0) and (rx != 0.0 or ry != 0.0)):
        return math.nan
    w = (math.atan2(ly, lx) - math.atan2(ry, rx)) % TWO_PI
    return TWO_PI if w < 1e-9 or w > TWO_PI - 1e-9 else w


def sight_blocked(x0: float, y0: float, x1: float, y1: float, rects) -> bool:
    """Whether the segment (x0, y0) -> (x1, y1) meets any of ``rects``, a sequence of
    (xmin, ymin, xmax, ymax) float tuples: the Liang-Barsky slab test for one
    segment in plain floats (a segment lying wholly inside a rectangle meets it), after a bounding-box check (a segment cannot meet a
    rectangle its bounding box misses)."""
    dx, dy = x1 - x0, y1 - y0
    lox, hix = (x0, x1) if x0 <= x1 else (x1, x0)
    loy, hiy = (y0, y1) if y0 <= y1 else (y1, y0)
    for xmin, ymin, xmax, ymax in rects:
        if xmin > hix or xmax < lox or ymin > hiy or ymax < loy:
            continue
        # the t-intervals inside the x slab and the y slab, and their overlap with [0, 1]
        if dx != 0.0:
            ax, bx = (xmin - x0) / dx, (xmax - x0) / dx
            if ax > bx:
                ax, bx = bx, ax
        else:                            # parallel to y: inside the x slab for every t (bbox passed)
            ax, bx = -math.inf, math.inf
        if dy != 0.0:
            ay, by = (ymin - y0) / dy, (ymax - y0) / dy
            if ay > by:
                ay, by = by, ay
        else:
            ay, by = -math.inf, math.inf
        # max(ax, ay, 0.0) <= min(bx, by, 1.0), as comparisons in the builtins' order (the same
        # result, NaNs included, at a sixth of the cost: 55 against 350 ns)
        lo = ay if ay > ax else ax
        if 0.0 > lo:
            lo = 0.0
        hi = by if by < bx else bx
        if 1.0 < hi:
            hi = 1.0
        if lo <= hi:
            return True
    return False


def sight_blocked_by_bodies(x0: float, y0: float, x1: float, y1: float, poses, rows, radius: float) -> bool:
    """Whether the segment (x0, y0) -> (x1, y1) comes within ``radius`` (closed) of the
    centre of any robot in ``rows`` of ``poses`` (a flat sequence of [x, y, theta] triples,
    e.g. a :func:`ikaros_py.flat.flat_view` of an (n, 3) array): robot bodies as discs."""
    dx, dy = x1 - x0, y1 - y0
    lox, hix = (x0, x1) if x0 <= x1 else (x1, x0)
    loy, hiy = (y0, y1) if y0 <= y1 else (y1, y0)
    lox, hix, loy, hiy = lox - radius, hix + radius, loy - radius, hiy + radius
    length2 = dx * dx + dy * dy
    r2 = radius * radius
    for j in rows:
        cx, cy = poses[3 * j], poses[3 * j + 1]
        if cx < lox or cx > hix or cy < loy or cy > hiy:
            continue
        t = ((cx - x0) * dx + (cy - y0) * dy) / length2 if length2 > 0.0 else 0.0
        t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
        ex, ey = x0 + t * dx - cx, y0 + t * dy - cy
        if ex * ex + ey * ey <= r2:
            return True
    return False


def in_visual_field_scalar(ox: float, oy: float, heading: float, x: float, y: float, half_fov: float,
                           reach: float) -> bool:
    """Whether the point (x, y) lies in the visual field at (ox, oy) looking along ``heading``
    (rad, world frame): the closed circular sector of radius ``reach`` and half angle
    ``half_fov`` (rad; >= pi: all around), bounds inclusive; a point at the origin counts
    as inside."""
    dx, dy = x - ox, y - oy
    dist = math.hypot(dx, dy)
    if not dist <= reach:
        return False
    if half_fov >= math.pi or dist == 0.0:
        return True
    return abs(wrap_angle_scalar(math.atan2(dy, dx) - heading)) <= half_fov


# -- polylines --------------------------------------------------------------------------
class ClosedPolyline:
    """A closed polyline (the last vertex joins the first), parametrised by arc length.

    ``points`` (n, 2) vertices in any planar frame; repeated consecutive vertices and an
    explicit closing vertex (last == first) are dropped (``ClosedPolyline.distinct``), so
    every segment has a positive length.  Arc length ``s`` is measured from the first
    vertex in the direction of the vertex order, in the frame's unit, and taken modulo
    ``length``.  Attributes: ``points`` (n, 2), ``segments`` (n, 2) vertex i to i+1,
    ``lengths`` (n,), ``starts`` (n,) arc length at each segment's start, ``length``.
    Lookups along the line use plain floats (one bisection), for per-tick scalars.
    """

    def __init__(self, points, min_points: int = 2):
        pts = self.distinct(points)
        if len(pts) < min_points:
            raise ValueError(f"needs at least {min_points} distinct points, got {len(pts)}")
        self.points = pts
        self.segments = np.roll(pts, -1, axis=0) - pts
        self.lengths = np.hypot(self.segments[:, 0], self.segments[:, 1])
        ends = np.cumsum(self.lengths)
        self.starts = np.concatenate([[0.0], ends[:-1]])
        self.length = float(ends[-1])
        self._starts = self.starts.tolist()
        self._n = len(pts)

    @staticmethod
    def distinct(points) -> np.ndarray:
        """(n, 2) float vertices without repeated consecutive points or a closing repeat."""
        arr = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        keep = np.ones(len(arr), dtype=bool)
        if len(arr):
            keep[1:] = np.any(arr[1:] != arr[:-1], axis=1)
        arr = arr[keep]
        if len(arr) > 1 and np.all(arr[-1] == arr[0]):
            arr = arr[:-1]
        return arr

    def locate(self, s: float) -> tuple[int, float]:
        """(segment index, fraction 0..1 along it) of arc length ``s`` (modulo ``length``)."""
        s %= self.length
        i = min(bisect.bisect_right(self._starts, s) - 1, self._n - 1)
        return i, (s - self._starts[i]) / self.lengths[i]

    def point_at(self, s: float) -> tuple[float, float]:
        """The point (x, y) at arc length ``s``."""
        i, t = self.locate(s)
        p, d = self.points[i], self.segments[i]
        return (float(p[0] + t * d[0]), float(p[1] + t * d[1]))

    def direction_at(self, s: float) -> tuple[float, float]:
        """Unit direction of travel (dx, dy) of the segment holding arc length ``s``."""
        i, _ = self.locate(s)
        d = self.segments[i] / self.lengths[i]
        return (float(d[0]), float(d[1]))

    def heading_at(self, s: float) -> float:
        """Direction of travel at arc length ``s`` as an angle (rad, atan2(dy, dx) of the frame)."""
        i, _ = self.locate(s)
        return math.atan2(self.segments[i, 1], self.segments[i, 0])

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(arc, distance), each (m,): the arc length of the nearest point of the line to
        each of ``points`` ((m, 2) or (2,)), and the distance to it.  Allocates; a global
        search over all segments (for set-up, analysis and tests)."""
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        rel = p[:, None, :] - self.points[None, :, :]                          # (m, n, 2)
        t = np.einsum("mnk,nk->mn", rel, self.segments) / self.lengths ** 2
        np.clip(t, 0.0, 1.0, out=t)
        gap = rel - t[..., None] * self.segments[None]
        dist = np.hypot(gap[..., 0], gap[..., 1])
        j = np.argmin(dist, axis=1)
        rows = np.arange(len(p))
        return self.starts[j] + t[rows, j] * self.lengths[j], dist[rows, j]

    def between(self, sa: float, sb: float) -> list[np.ndarray]:
        """The line from arc length ``sa`` forward to ``sb`` (wrapping past the start when
        sb <= sa) as a list of points: its two ends and the vertices between."""
        L = self.length
        if sb <= sa:
            sb += L
        path = [np.array(self.point_at(sa))]
        for lap in (0.0, L):
            for i, s in enumerate(self._starts):
                if sa < s + lap < sb:
                    path.append(self.points[i].copy())
        path.append(np.array(self.point_at(sb)))
        return path
