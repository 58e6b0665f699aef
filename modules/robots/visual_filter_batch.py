"""VisualFilterBatch: VisualFilter's fast path for many scouts, a class beside the plain one.

``VisualFilter.batch_tick`` (declared in the class body; the contract is
``Module.batch_tick``, ikaros_py/module.py, and the executor ikaros_py/batched.py) hands
its instances to :func:`plan_batches` here.  The sight-line and visual-field tests of all
instances of a batch run as numpy calls on (sight lines,) and (sight lines, obstacles)
arrays; the outputs and State are then written by each instance's own
``VisualFilter._write_outputs``, the method its plain ``tick`` ends with, so the two paths
share every write.  ``ikaros-py check`` compares this path with the plain tick on generated
inputs (``VisualFilter.check_params``/``check_inputs``).

Frame: the world frame, metres, x right, y up; angles in radians, counter-clockwise from +x.
"""
from __future__ import annotations

import math

import numpy as np

from ikaros_py.batched import one_call

from ..geometry import wrap_angle

__all__ = ["VisualFilterBatch", "plan_batches"]


def plan_batches(instances, min_instances: int):
    """VisualFilter.batch_tick: instances that watch the same poses array with the same
    number of targets, obstacles, robots_occlude and body_radius form one batch (fov,
    range, rows and heading may differ) if they are at least ``min_instances``; the others
    tick on their own.  Returns one function ticking them all in tick order's stead."""
    groups: dict = {}
    for m in instances:
        key = (m.poses.__array_interface__["data"][0], m.poses.shape, len(m._rows), tuple(m._rects),
               bool(m.robots_occlude), float(m.body_radius))
        groups.setdefault(key, []).append(m)
    calls = []
    for group in groups.values():
        if len(group) >= min_instances:
            calls.append(VisualFilterBatch(group).tick)
        else:
            calls.extend(m.tick for m in group)
    return one_call(calls)


class VisualFilterBatch:
    """The arrays of one batch: K instances x m targets = S sight lines, k obstacles, n
    robots.  Structure of arrays ((S,), (S, k), (S, n), x and y apart): numpy is slow on
    a last axis of length 2.  What may change between ticks (headings, and fov, which is
    live) is read from the instances every tick."""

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
        self.reach = np.repeat([float(i.range) for i in instances], m)
        rects = np.array(first._rects, dtype=np.float64).reshape(-1, 4)
        self.k = len(rects)
        self.xmin, self.ymin, self.xmax, self.ymax = (rects[:, j].copy() for j in range(4))
        self.radius2 = float(first.body_radius) ** 2
        self.occlude = bool(first.robots_occlude)
        if self.occlude:                 # robot j may block sight line s unless it is its scout or target
            self.may_block = np.ones((S, n), bool)
            self.may_block[np.arange(S), self_rep] = False
            self.may_block[np.arange(S), targets] = False
        self.headings, self.halves = np.zeros(K), np.zeros(K)
        vec = lambda: np.zeros(S)      # noqa: E731
        self.ox, self.oy, self.tx, self.ty, self.dx, self.dy = (vec() for _ in range(6))
        self.dist, self.ang, self.heading_rep, self.half = vec(), vec(), vec(), vec()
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
        # the visual field (in_visual_field_scalar for every sight line); heading and fov per tick
        headings, halves = self.headings, self.halves
        for k, inst in enumerate(self.instances):
            h = inst.flat.heading
            headings[k] = flat[inst.self_index * 3 + 2] if h is None else h[0]
            halves[k] = inst._half
        np.copyto(self.heading_rep.reshape(-1, m), headings[:, None])
        np.copyto(self.half.reshape(-1, m), halves[:, None])
        dist, ang, ok, ok2 = self.dist, self.ang, self.ok, self.ok2
        np.hypot(dx, dy, out=dist)
        np.arctan2(dy, dx, out=ang)
        np.subtract(ang, self.heading_rep, out=ang)
        wrap_angle(ang, out=ang)
        np.abs(ang, out=ang)
        np.less_equal(ang, self.half, out=ok)
        np.greater_equal(self.half, math.pi, out=ok2)        # all around
        np.logical_or(ok, ok2, out=ok)
        np.equal(dist, 0.0, out=ok2)
        np.logical_or(ok, ok2, out=ok)
        np.less_equal(dist, self.reach, out=ok2)
        np.logical_and(ok, ok2, out=ok)
        np.logical_not(blocked, out=ok2)
        clear = ok2.tolist()
        np.logical_and(ok, ok2, out=ok)
        # outputs and State: each instance's own writer, the one its plain tick calls
        found = list(zip(clear, ok.tolist(), tx.tolist(), ty.tolist()))     # per sight line
        headings = headings.tolist()
        s = 0
        for k, inst in enumerate(self.instances):
            poses, me = inst.flat.poses, 3 * inst.self_index
            inst._write_outputs(poses[me], poses[me + 1], headings[k], found[s:s + m])
            s += m
