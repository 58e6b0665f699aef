"""A path follower's closed route and its arc-length position along it (EpuckSim's
pure-pursuit tracks).

Frame: the world frame, metres, x right, y up; headings in radians, counter-clockwise
from +x; arc lengths in metres from the path's first vertex.
"""
from __future__ import annotations

import bisect
import math

from ..geometry import ClosedPolyline

__all__ = ["Track"]


class Track:
    """One path follower's closed path (a :class:`ClosedPolyline`, its segments also cached
    as plain-float tuples for the per-tick search) and its arc-length state s (unwrapped,
    monotonic) and pose (x, y, theta)."""

    __slots__ = ("robot", "line", "segs", "cum", "L", "s", "s0", "back", "ahead", "x", "y", "theta", "rels")

    def __init__(self, robot: int, line: ClosedPolyline):
        self.robot, self.line = robot, line
        # (ax, ay, dx, dy, length, length^2, arc length at the start); every length > 0
        self.segs = [(float(a[0]), float(a[1]), float(d[0]), float(d[1]), float(ln), float(ln * ln), float(c))
                     for a, d, ln, c in zip(line.points, line.segments, line.lengths, line.starts)]
        self.cum = [sg[6] for sg in self.segs]
        self.L = line.length
        self.rels = [0.0] * len(self.segs)        # scratch of project()

    def point_at(self, s: float):
        """((x, y), heading rad) of the path at arc length s (m)."""
        return self.line.point_at(s), self.line.heading_at(s)

    def point_at_arc(self, s: float):
        """(x, y) of the path at arc length s (m), wrapped onto the loop."""
        u = s % self.L
        ax, ay, dx, dy, ln, _, c = self.segs[self._segment(u)]
        frac = (u - c) / ln
        return ax + frac * dx, ay + frac * dy

    def _segment(self, u: float) -> int:
        return max(bisect.bisect_right(self.cum, u) - 1, 0)

    def nearest_arc(self, p) -> float:
        """Arc length of the path point nearest to p (a global search, used once at set-up)."""
        return float(self.line.project(p)[0][0])

    def project(self, px: float, py: float) -> None:
        """Advance s to the nearest path point to (px, py) within the window [s - back,
        s + ahead] of arc length (never backwards).

        Each segment is considered at its arc length relative to s, in [-back, L - back),
        and once more one lap earlier (covering the wrap); on each, the part inside the
        window; the closest point of that part is the projection clipped to it.  Ties go to
        the first candidate (segments in path order, then the copies a lap earlier).
        """
        s, L, back, ahead = self.s, self.L, self.back, self.ahead
        best, delta = math.inf, 0.0
        rels = self.rels
        for k, (ax, ay, dx, dy, ln, ln2, c) in enumerate(self.segs):
            rel = rels[k] = (c - s + back) % L - back
            hi = rel + ln
            if hi > ahead:
                hi = ahead
            if rel > hi:                                  # (lo = rel: rel >= -back here)
                continue
            t = ((px - ax) * dx + (py - ay) * dy) / ln2
            tlo, thi = 0.0 if rel > -back else (-back - rel) / ln, (hi - rel) / ln
            t = tlo if t < tlo else thi if t > thi else t
            d = math.hypot(t * dx + ax - px, t * dy + ay - py)
            if d < best:
                best, delta = d, rel + t * ln
        for k, (ax, ay, dx, dy, ln, ln2, _c) in enumerate(self.segs):   # the copies a lap earlier
            rel = rels[k] - L                             # < -back, so lo = -back
            hi = rel + ln
            if hi > ahead:
                hi = ahead
            if -back > hi:
                continue
            t = ((px - ax) * dx + (py - ay) * dy) / ln2
            tlo, thi = (-back - rel) / ln, (hi - rel) / ln
            t = tlo if t < tlo else thi if t > thi else t
            d = math.hypot(t * dx + ax - px, t * dy + ay - py)
            if d < best:
                best, delta = d, rel + t * ln
        if delta > 0.0:
            self.s = s + delta
