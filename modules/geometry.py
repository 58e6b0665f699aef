"""Planar geometry shared by the modules: angle wrapping, closed polylines by arc
length, segment-versus-rectangle intersection (line of sight past obstacles) and
visual-field tests.

Frames: any planar frame; the robot modules use the world frame (metres, x right,
y up; angles in radians, counter-clockwise from +x, wrapped to (-pi, pi]), the vision
modules the image frame (pixels, x right, y down).  Obstacles are closed axis-aligned
rectangles ``[xmin, ymin, xmax, ymax]`` (a zero width or height makes a thin wall).

The array functions are vectorised with numpy; their per-tick entry points take
``out=`` and, where they need scratch space, a preallocated work object, so a module
that calls them every tick allocates nothing of its size.  ``sight_blocked``,
``sight_blocked_by_bodies`` and ``in_visual_field_scalar`` are the same tests for one
segment or point in plain floats: for a few sight lines they are several times faster
than numpy calls (which cost ~1 us each however small the array); tests check that they
agree with the array versions.
"""
from __future__ import annotations

import bisect
import math

import numpy as np

__all__ = ["TWO_PI", "wrap_angle", "wrap_angle_scalar", "ClosedPolyline", "SegmentRectTest", "segments_hit_rects",
           "segment_rect_intervals", "sight_blocked", "sight_blocked_by_bodies", "in_visual_field",
           "in_visual_field_scalar", "distance_to_polyline"]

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


def wrap_angle_scalar(a: float) -> float:
    """One angle (rad) wrapped to (-pi, pi] (plain float arithmetic, for per-tick scalars);
    unchanged if already in that range."""
    if -math.pi < a <= math.pi:
        return a
    w = math.pi - (math.pi - a) % TWO_PI
    return w + TWO_PI if w <= -math.pi else w


# -- segments against axis-aligned rectangles --------------------------------------------
class SegmentRectTest:
    """Intersection of ``m`` segments with ``k`` fixed closed axis-aligned rectangles.

    A Liang-Barsky slab test on every (segment, rectangle) pair: segment
    ``p0 + t (p1 - p0)``, t in [0, 1], meets the rectangle iff the parameter intervals
    in which it lies within the x slab and within the y slab overlap each other and
    [0, 1].  That is an area test, not an edge-crossing test, so a segment lying wholly
    inside a rectangle counts as intersecting, as does one that only touches its
    boundary (closed rectangles); a degenerate segment (p0 == p1) intersects iff the
    point is inside or on the rectangle.

    The work arrays are allocated once here; ``hits`` and ``blocked`` then allocate
    nothing of size m x k (except on the rare path of segments exactly parallel to an
    axis).  After a call, ``enter`` and ``exit`` hold each pair's overlap interval in
    t (empty where enter > exit).
    """

    def __init__(self, rects, m: int):
        rects = np.asarray(rects, dtype=np.float64).reshape(-1, 4)
        self.k = rects.shape[0]
        self.m = int(m)
        self.lo = rects[:, 0:2].copy()       # (k, 2) xmin, ymin
        self.hi = rects[:, 2:4].copy()       # (k, 2) xmax, ymax
        both = (self.m, self.k, 2)           # last axis: x slab, y slab
        self._t1 = np.zeros(both)
        self._t2 = np.zeros(both)
        self._tmin = np.zeros(both)
        self._tmax = np.zeros(both)
        self.enter = np.zeros((self.m, self.k))
        self.exit = np.zeros((self.m, self.k))
        self._hit = np.zeros((self.m, self.k), bool)
        self._d = np.zeros((self.m, 1, 2))
        self._dz = np.zeros((self.m, 1, 2), bool)
        self._nz = np.zeros((self.m, 1, 2), bool)

    def hits(self, p0, p1, out=None) -> np.ndarray:
        """(m, k) bool: segment i meets rectangle j.  p0, p1: (m, 2) or (2,) metres."""
        shape = (self.m, 1, 2)
        p0 = np.broadcast_to(p0, (self.m, 2)).reshape(shape)
        p1 = np.broadcast_to(p1, (self.m, 2)).reshape(shape)
        out = self._hit if out is None else out
        t1, t2, tmin, tmax, d, dz, nz = self._t1, self._t2, self._tmin, self._tmax, self._d, self._dz, self._nz
        # interval of t inside each slab: (lo - p0) / d .. (hi - p0) / d, both axes at once
        np.subtract(self.lo, p0, out=t1)                    # numerators
        np.subtract(self.hi, p0, out=t2)
        np.subtract(p1, p0, out=d)
        np.equal(d, 0.0, out=dz)
        np.logical_not(dz, out=nz)
        np.divide(t1, d, out=t1, where=nz)
        np.divide(t2, d, out=t2, where=nz)
        np.minimum(t1, t2, out=tmin)
        np.maximum(t1, t2, out=tmax)
        if dz.any():      # parallel to an axis: inside that slab for every t, or never
            rows, _, axes = np.nonzero(dz)
            inside = (t1[rows, :, axes] <= 0.0) & (t2[rows, :, axes] >= 0.0)   # numerators: lo <= p0 <= hi
            tmin[rows, :, axes] = np.where(inside, -np.inf, np.inf)
            tmax[rows, :, axes] = np.where(inside, np.inf, -np.inf)
        enter, exit_ = self.enter, self.exit
        np.maximum(tmin[..., 0], tmin[..., 1], out=enter)
        np.maximum(enter, 0.0, out=enter)
        np.minimum(tmax[..., 0], tmax[..., 1], out=exit_)
        np.minimum(exit_, 1.0, out=exit_)
        np.less_equal(enter, exit_, out=out)
        return out

    def blocked(self, p0, p1, out) -> np.ndarray:
        """(m,) bool into ``out``: segment i meets at least one rectangle."""
        if self.k == 0:
            out[...] = False
            return out
        np.any(self.hits(p0, p1), axis=1, out=out)
        return out


def segments_hit_rects(p0, p1, rects) -> np.ndarray:
    """(m, k) bool: segment p0[i]->p1[i] meets closed rectangle rects[j] = [xmin, ymin, xmax, ymax].

    Correct for segments lying wholly inside a rectangle.  Allocates; for per-tick use
    keep a :class:`SegmentRectTest`.
    """
    p0 = np.atleast_2d(np.asarray(p0, dtype=np.float64))
    p1 = np.atleast_2d(np.asarray(p1, dtype=np.float64))
    m = max(p0.shape[0], p1.shape[0])
    return SegmentRectTest(rects, m).hits(p0, p1).copy()


def segment_rect_intervals(p0, p1, rects) -> tuple[np.ndarray, np.ndarray]:
    """(enter, exit), each (m, k): the t-interval of segment i inside rectangle j
    (empty where enter > exit)."""
    p0 = np.atleast_2d(np.asarray(p0, dtype=np.float64))
    p1 = np.atleast_2d(np.asarray(p1, dtype=np.float64))
    test = SegmentRectTest(rects, max(p0.shape[0], p1.shape[0]))
    test.hits(p0, p1)
    return test.enter.copy(), test.exit.copy()


# -- visual field ------------------------------------------------------------------------
def in_visual_field(origin, heading: float, points, fov: float, reach: float, out=None,
                    work=None) -> np.ndarray:
    """(m,) bool: which points lie in the visual field at ``origin`` looking along ``heading``.

    The field is the closed circular sector of radius ``reach`` (m) and full angle
    ``fov`` (rad) centred on ``heading`` (rad, world frame): a point is inside iff its
    distance is <= reach and its bearing is within +-fov/2 of the heading (inclusive);
    fov >= 2 pi is all around.  A point at the origin itself counts as inside.  A NaN
    heading sees nothing (unless fov >= 2 pi).  ``work``: optional tuple of
    preallocated arrays ((m, 2) float, (m,) float, (m,) float, (m,) bool).
    """
    points = np.asarray(points, dtype=np.float64)
    m = points.shape[0]
    if work is None:
        work = (np.empty((m, 2)), np.empty(m), np.empty(m), np.empty(m, bool))
    diff, dist, ang, tmp = work
    if out is None:
        out = np.empty(m, bool)
    np.subtract(points, origin, out=diff)
    np.hypot(diff[:, 0], diff[:, 1], out=dist)
    np.less_equal(dist, reach, out=out)
    if fov >= TWO_PI:
        return out
    np.arctan2(diff[:, 1], diff[:, 0], out=ang)
    np.subtract(ang, heading, out=ang)
    wrap_angle(ang, out=ang)
    np.abs(ang, out=ang)
    np.less_equal(ang, 0.5 * fov, out=tmp)
    np.logical_or(tmp, dist == 0.0, out=tmp)
    np.logical_and(out, tmp, out=out)
    return out


def sight_blocked(x0: float, y0: float, x1: float, y1: float, rects) -> bool:
    """Whether the segment (x0, y0) -> (x1, y1) meets any of ``rects``, a sequence of
    (xmin, ymin, xmax, ymax) float tuples: :class:`SegmentRectTest`'s slab test for one
    segment in plain floats, after a bounding-box check (a segment cannot meet a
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
        if max(ax, ay, 0.0) <= min(bx, by, 1.0):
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
    """:func:`in_visual_field` for one point (x, y) in plain floats; ``half_fov`` is half
    the full angle, rad (>= pi: all around)."""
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


def distance_to_polyline(points, poly, closed: bool = True) -> np.ndarray:
    """(m,) shortest distance from each point to the polyline ``poly`` ((n, 2) vertices;
    closed: the last vertex joins the first; open: ``poly`` as a closed line would add
    the closing segment, so it is projected onto as segments only).  Allocates."""
    if closed:
        return ClosedPolyline(poly).project(points)[1]
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    poly = np.asarray(poly, dtype=np.float64)
    return np.min([ClosedPolyline(poly[i:i + 2]).project(pts)[1] for i in range(len(poly) - 1)], axis=0)
