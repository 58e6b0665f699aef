"""VisualFilterBatch: VisualFilter's fast path for many scouts, a class beside the plain one.

``VisualFilter.batch_tick`` (declared in the class body; the contract is
``Module.batch_tick``, ikaros_py/module.py, and the executor ikaros_py/batched.py) hands
its instances to :func:`plan_batches` here.  One call of a compiled function,
:func:`visual_filters`, does every instance's tick: ``VisualFilter.tick``,
``_write_outputs`` and ``judge_places`` statement for statement, calling the very geometry
functions the plain tick calls (``sight_blocked``, ``sight_blocked_by_bodies``,
``in_visual_field_scalar``, modules/geometry.py), which Numba compiles from the same source
(``register_jitable``).  The batch gathers what the instances read (their headings, places,
the last written positions, the live field angle and the ``_seen`` lists) into blocks of
(instances, ...) rows and copies the outputs back to each instance's ports.

Numba comes with the optional extra ``fast`` (``pip install 'ikaros-py[fast]'``; ``dev``
includes it); without it there is no batch and the filters tick one by one.  The compiled
arithmetic is Python's (no fast-math; libm's ``cos``, ``sin``, ``atan2``), with one
difference the tests cannot show: ``math.hypot`` in compiled code is libm's, which may
differ from CPython's own by an ulp, and is only compared with ``range`` (a sight line
within an ulp of the field's far edge).  ``ikaros-py check`` compares the two paths on
generated inputs (``VisualFilter.check_params``/``check_inputs``).

Frame: the world frame, metres, x right, y up; angles in radians, counter-clockwise from +x.
"""
from __future__ import annotations

import hashlib
import inspect
import math

import numpy as np

from ikaros_py.batched import batch_groups
from ikaros_py.executor import byte_copies

from .. import geometry
from ..geometry import in_visual_field_scalar, sight_blocked, sight_blocked_by_bodies

__all__ = ["batch_loaded", "VisualFilterBatch", "plan_batches", "visual_filters", "compiled_visual_filters"]

_COMPILED = []


def batch_loaded() -> bool:
    """Whether the compiled function is loaded in this process (compiled for, or loaded from the
    cache for, at least one signature): then batching costs nothing more to start."""
    return bool(_COMPILED) and _COMPILED[0] is not None and bool(getattr(_COMPILED[0], "signatures", ()))

# The geometry the compiled code calls, from modules/geometry.py.  Numba's disk cache is keyed to
# this file alone, so the digest of their source is kept here: a change there must change this
# line (tests/modules/test_visual_filter_batch.py says so), which makes Numba recompile; a copy
# where they differ compiles without the cache, never from a stale one.
_GEOMETRY = (geometry.wrap_angle_scalar, sight_blocked, sight_blocked_by_bodies, in_visual_field_scalar)
GEOMETRY_DIGEST = "6b36b603946e91be"


def geometry_digest() -> str:
    """The first 16 hex digits of the sha256 of the source of the geometry functions compiled in."""
    return hashlib.sha256("".join(inspect.getsource(fn) for fn in _GEOMETRY).encode()).hexdigest()[:16]


def compiled_visual_filters():
    """:func:`visual_filters` compiled by Numba (once a process; cached on disk while the
    geometry's digest is :data:`GEOMETRY_DIGEST`), or None without Numba."""
    if not _COMPILED:
        try:
            import numba
            from numba.extending import register_jitable
        except ImportError:
            _COMPILED.append(None)
        else:
            for fn in _GEOMETRY:
                register_jitable(fn)         # the plain functions, callable from compiled code
            cache = geometry_digest() == GEOMETRY_DIGEST
            _COMPILED.append(numba.njit(cache=cache, error_model="numpy")(visual_filters))
    return _COMPILED[0]


def plan_batches(instances, min_instances: int):
    """VisualFilter.batch_tick: instances that watch the same poses array with the same
    number of targets and places, the same obstacles, robots_occlude and body_radius form
    one batch (fov, range, rows and heading may differ) if they are at least
    ``min_instances``; the others tick on their own.  One function for all; None without
    Numba."""
    kernel = compiled_visual_filters()
    if kernel is None:
        return None
    return batch_groups(instances, _key, lambda group: VisualFilterBatch(group, kernel).tick, min_instances)


def _key(m):
    """Filters with the same key can share a batch (plan_batches)."""
    places = None if m.places is None else m.places.shape
    return (m.poses.__array_interface__["data"][0], m.poses.shape, len(m._rows), tuple(m._rects),
            bool(m.robots_occlude), float(m.body_radius), places)


class VisualFilterBatch:
    """The blocks of K instances x m targets (and p places) that :func:`visual_filters` reads
    and writes; what may change between ticks (headings, places, fov, which is live, the
    ``_seen`` lists and the positions kept from the last sighting) is gathered every tick."""

    def __init__(self, instances, kernel=None):
        self.kernel = kernel if kernel is not None else visual_filters
        self.instances = instances
        first = instances[0]
        K, m = len(instances), len(first._rows)
        self.flat_poses = first.poses.reshape(-1)                   # a view: [x0, y0, th0, x1, ...]
        self.self_rows = np.array([i.self_index for i in instances], np.int64)
        self.targets = np.array([i._rows for i in instances], np.int64).reshape(K, m)
        self.reach = np.array([float(i.range) for i in instances])
        self.has_rects = bool(first._rects)
        # one dummy rectangle keeps the compiled signature when there are none (has_rects False)
        self.rects = tuple(first._rects) if first._rects else ((0.0, 0.0, 0.0, 0.0),)
        self.radius, self.occlude = float(first.body_radius), bool(first.robots_occlude)
        self.has_heading = np.array([i.heading is not None for i in instances])
        self.has_places = first.places is not None
        p = first.places.shape[0] if self.has_places else 0
        self.heading, self.half = np.zeros(K), np.zeros(K)
        self.places = np.zeros((K, p, 2))
        self.seen, self.seen_before = np.zeros((K, m), bool), np.zeros((K, m), bool)
        self.positions, self.certainties = np.zeros((K, m, 2)), np.zeros((K, m))
        self.line_of_sight, self.field, self.observable = np.zeros((K, m)), np.zeros((K, 3, 2)), np.zeros((K, p))
        self.scratch = np.zeros(first.poses.shape[0], np.int64)
        gather = [(self.positions[k], i.positions) for k, i in enumerate(instances)]
        gather += [(self.heading[k:k + 1], i.heading) for k, i in enumerate(instances) if i.heading is not None]
        if self.has_places:
            gather += [(self.places[k], i.places) for k, i in enumerate(instances)]
        self.in_views, self.in_arrays = byte_copies(gather)
        out = [(i.positions, self.positions[k]) for k, i in enumerate(instances)]
        out += [(i.certainties, self.certainties[k]) for k, i in enumerate(instances)]
        out += [(i.line_of_sight, self.line_of_sight[k]) for k, i in enumerate(instances)]
        out += [(i.field, self.field[k]) for k, i in enumerate(instances)]
        if self.has_places:
            out += [(i.observable, self.observable[k]) for k, i in enumerate(instances)]
        self.out_views, self.out_arrays = byte_copies(out)

    def tick(self):
        for dst, src in self.in_views:
            dst[:] = src
        for dst, src in self.in_arrays:
            np.copyto(dst, src)
        instances = self.instances
        self.half[:] = [i._half for i in instances]
        self.seen.reshape(-1)[:] = [s for i in instances for s in i._seen]
        first_sightings = not self.seen.all()         # possible this tick
        if first_sightings:
            np.copyto(self.seen_before, self.seen)
        self.kernel(self.flat_poses, self.self_rows, self.targets, self.heading, self.has_heading, self.half,
                    self.reach, self.rects, self.has_rects, self.radius, self.occlude, self.places,
                    self.has_places, self.seen, self.positions, self.certainties, self.line_of_sight, self.field,
                    self.observable, self.scratch)
        for dst, src in self.out_views:
            dst[:] = src
        for dst, src in self.out_arrays:
            np.copyto(dst, src)
        if first_sightings:                     # a first sighting: the instance's _seen list (its State)
            for k in np.flatnonzero((self.seen != self.seen_before).any(axis=1)).tolist():
                instances[k]._seen[:] = self.seen[k].tolist()


def visual_filters(poses, self_rows, targets, heading_in, has_heading, half, reach, rects, has_rects, radius,
                   occlude, places, has_places, seen, positions, certainties, line_of_sight, field, observable,
                   scratch):
    """One tick of K VisualFilters (``VisualFilter.tick``, ``_write_outputs``, ``judge_places``);
    compiled by Numba, runs as Python too.

    ``poses`` flat [x, y, theta] * n (world m, rad); per instance k: ``self_rows[k]``, its
    target rows ``targets[k]``, ``heading_in[k]`` (rad) where ``has_heading[k]`` (else the body
    heading), ``half[k]`` (half the field angle, rad), ``reach[k]`` (m), ``places[k]`` (p, 2)
    where ``has_places``; shared: ``rects`` (xmin, ymin, xmax, ymax) tuples where ``has_rects``,
    ``radius`` (m) and ``occlude``.  ``seen`` (K, m) and ``positions`` (K, m, 2) hold the
    instances' current values and are updated; ``certainties``, ``line_of_sight``, ``field``
    and ``observable`` are written; ``scratch`` holds n row indices."""
    K, m = targets.shape
    n = poses.shape[0] // 3
    r2 = radius * radius
    for k in range(K):
        me = self_rows[k]
        ox, oy = poses[3 * me], poses[3 * me + 1]
        heading = heading_in[k] if has_heading[k] else poses[3 * me + 2]
        for i in range(m):                                  # VisualFilter.tick
            row = targets[k, i]
            x, y = poses[3 * row], poses[3 * row + 1]
            blocked = has_rects and sight_blocked(ox, oy, x, y, rects)
            if not blocked and occlude:
                c = 0
                for j in range(n):
                    if j != me and j != row:
                        scratch[c] = j
                        c += 1
                blocked = c > 0 and sight_blocked_by_bodies(ox, oy, x, y, poses, scratch[:c], radius)
            clear = not blocked
            visible = clear and in_visual_field_scalar(ox, oy, heading, x, y, half[k], reach[k])
            line_of_sight[k, i] = 1.0 if clear else 0.0      # _write_outputs
            if visible:
                certainties[k, i] = 1.0
                positions[k, i, 0], positions[k, i, 1] = x, y
                seen[k, i] = True
            else:
                certainties[k, i] = 0.0
                if not seen[k, i]:
                    positions[k, i, 0], positions[k, i, 1] = ox, oy
        field[k, 0, 0], field[k, 0, 1] = ox, oy
        a = heading + half[k]
        field[k, 1, 0], field[k, 1, 1] = ox + reach[k] * math.cos(a), oy + reach[k] * math.sin(a)
        a = heading - half[k]
        field[k, 2, 0], field[k, 2, 1] = ox + reach[k] * math.cos(a), oy + reach[k] * math.sin(a)
        if not has_places:
            continue
        for q in range(places.shape[1]):                    # judge_places
            x, y = places[k, q, 0], places[k, q, 1]
            ok = (math.isfinite(x) and math.isfinite(y) and in_visual_field_scalar(ox, oy, heading, x, y, half[k],
                                                                                    reach[k])
                  and not (has_rects and sight_blocked(ox, oy, x, y, rects)))
            if ok and occlude and n > 1:                    # a robot on the place is what would be seen there
                c = 0
                for j in range(n):
                    if j != me and (poses[3 * j] - x) ** 2 + (poses[3 * j + 1] - y) ** 2 > r2:
                        scratch[c] = j
                        c += 1
                ok = not sight_blocked_by_bodies(ox, oy, x, y, poses, scratch[:c], radius)
            observable[k, q] = 1.0 if ok else 0.0
