"""Vectorised reference geometry that only the tests use: the array forms of the plain-float
tests in ``ikaros_py.modules.geometry`` (line of sight and visual field), against which those
and VisualFilter's batched path are checked."""
from __future__ import annotations

import numpy as np

from ikaros_py.modules.geometry import TWO_PI, ClosedPolyline, wrap_angle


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



def distance_to_polyline(points, poly, closed: bool = True) -> np.ndarray:
    """(m,) shortest distance from each point to the polyline ``poly`` ((n, 2) vertices;
    closed: the last vertex joins the first; open: ``poly`` as a closed line would add
    the closing segment, so it is projected onto as segments only).  Allocates."""
    if closed:
        return ClosedPolyline(poly).project(points)[1]
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    poly = np.asarray(poly, dtype=np.float64)
    return np.min([ClosedPolyline(poly[i:i + 2]).project(pts)[1] for i in range(len(poly) - 1)], axis=0)
