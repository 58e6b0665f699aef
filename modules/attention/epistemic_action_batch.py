"""EpistemicActionBatch: EpistemicAction's fast path for many scouts, a class beside the plain one.

``EpistemicAction.batch_tick`` (declared in the class body; the contract is
``Module.batch_tick``, ikaros_py/module.py, and the executor ikaros_py/batched.py) hands its
instances to :func:`plan_batches` here.  One call of a compiled function,
:func:`epistemic_actions`, does every instance's tick: ``EpistemicAction.tick`` and the
methods it calls, statement for statement, on blocks of (instances, ...) rows.  The
instances' arrays (``_vis``, ``_was_vis``, ``_hidden``, ``_lost_place``, ``_prev``) are views
of the block's rows; their scalar state (the sweeps' phases, the target left, ...) is read
into a (instances, 16) block before the call and written back after it, with its Python types.
It calls the plain geometry functions (``wrap_angle_scalar``, ``triangle_sweep`` and
``field_angle``, modules/geometry.py), compiled from the same source
(``register_jitable``); Numba's disk cache is used only while their source digest is
:data:`SOURCE_DIGEST`.

Numba comes with the optional extra ``fast``; without it there is no batch.  The compiled
arithmetic is Python's (no fast-math; libm's ``atan2``); ``math.hypot`` is libm's, which may
differ from CPython's by an ulp, and is only compared with ``min_distance``.  ``ikaros-py
check`` compares the two paths on generated inputs.

Frame: the world frame, metres; directions in radians, counter-clockwise from +x, wrapped to
(-pi, pi]; times in ticks.
"""
from __future__ import annotations

import hashlib
import inspect
import math
from operator import attrgetter

import numpy as np

from ikaros_py.batched import batch_groups
from ikaros_py.executor import byte_copies

from ..geometry import field_angle, triangle_sweep, wrap_angle_scalar

__all__ = ["batch_loaded", "EpistemicActionBatch", "plan_batches", "epistemic_actions", "compiled_epistemic_actions"]

# the scalar state of an instance, in the block's columns: (attribute, owner, type)
_SCALARS = (("_since_visible", None, "count"), ("_explore_start", None, float), ("_explore_k", None, int),
            ("_exploring", None, bool), ("_search_u", None, float), ("_search_k", None, int),
            ("_searching", None, bool), ("_vanished", None, int), ("_home", None, float),
            ("target", "_left", int), ("due", "_left", int), ("ticks", "_left", int),
            ("x", "_left", float), ("y", "_left", float), ("vx", "_left", float), ("vy", "_left", float))

_COMPILED = []


def batch_loaded() -> bool:
    """Whether the compiled function is loaded in this process (compiled for, or loaded from the
    cache for, at least one signature): then batching costs nothing more to start."""
    return bool(_COMPILED) and _COMPILED[0] is not None and bool(getattr(_COMPILED[0], "signatures", ()))


def _sources():
    return (wrap_angle_scalar, triangle_sweep, field_angle)


SOURCE_DIGEST = "8d1fff3a49cf699b"


def source_digest() -> str:
    """The first 16 hex digits of the sha256 of the source of the functions from other files
    that the compiled code calls (a change there must change :data:`SOURCE_DIGEST`)."""
    return hashlib.sha256("".join(inspect.getsource(fn) for fn in _sources()).encode()).hexdigest()[:16]


def compiled_epistemic_actions():
    """:func:`epistemic_actions` compiled by Numba (once a process; cached on disk while the
    digest matches), or None without Numba."""
    if not _COMPILED:
        try:
            import numba
            from numba.extending import register_jitable
        except ImportError:
            _COMPILED.append(None)
        else:
            for fn in _sources() + _HELPERS:   # plain functions, callable from the compiled one
                register_jitable(fn)
            cache = source_digest() == SOURCE_DIGEST
            _COMPILED.append(numba.njit(cache=cache, error_model="numpy")(epistemic_actions))
    return _COMPILED[0]


def _key(m):
    """Instances with the same key can share a batch: the same poses array and targets, the
    same optional inputs connected."""
    return (m.poses.__array_interface__["data"][0], m.poses.shape, m._n, m.prediction is not None,
            m.field is not None, m.head is not None)


def plan_batches(instances, min_instances: int):
    """EpistemicAction.batch_tick: instances with equal :func:`_key` form one batch if they are
    at least ``min_instances``; the others tick on their own.  None without Numba."""
    kernel = compiled_epistemic_actions()
    if kernel is None:
        return None
    return batch_groups(instances, _key, lambda group: EpistemicActionBatch(group, kernel).tick, min_instances)


class EpistemicActionBatch:
    """The blocks of K instances x n targets that :func:`epistemic_actions` reads and writes."""

    def __init__(self, instances, kernel=None):
        self.kernel = kernel if kernel is not None else epistemic_actions
        self.instances = instances
        first = instances[0]
        K, n = len(instances), first._n
        self.n = n
        self.flat_poses = first.poses.reshape(-1)
        self.cols = first.poses.shape[1]
        self.has_prediction, self.has_field, self.has_head = (first.prediction is not None, first.field is not None,
                                                              first.head is not None)
        # the instances' arrays become views of the block's rows
        names = ("_vis", "_was_vis", "_hidden", "_lost_place", "_prev")
        self.block = {name: np.stack([getattr(m, name) for m in instances]) for name in names}
        for k, m in enumerate(instances):
            m.share({name: block[k] for name, block in self.block.items()})
        per = lambda get, dtype=np.float64: np.array([get(m) for m in instances], dtype)   # noqa: E731
        self.self_rows = per(lambda m: m.self_index, np.int64)
        self.params = np.stack([
            per(lambda m: float(m.lead)), per(lambda m: float(m.linger)), per(lambda m: float(m.scan_speed)),
            per(lambda m: m._half), per(lambda m: float(m._full_turn)), per(lambda m: float(m.home is None)),
            per(lambda m: m._lean_margin), per(lambda m: float(m.leave)), per(lambda m: float(m.return_ticks)),
            per(lambda m: float(m.search)), per(lambda m: float(m.min_distance)),
            per(lambda m: float(m.certainty_threshold)), per(lambda m: float(m.linger_unassociated)),
            per(lambda m: float(m.lean))], axis=1)
        self.dt = float(first.dt)
        self.scalars = np.zeros((K, len(_SCALARS)))
        self.before, self.changed = np.zeros((K, len(_SCALARS))), np.zeros((K, len(_SCALARS)), bool)
        self.attention, self.visible, self.certainty = np.zeros((K, 2)), np.zeros((K, n)), np.zeros((K, n))
        self.expected, self.tta = np.zeros((K, n, 2)), np.zeros((K, n))
        self.prediction, self.field, self.head = np.zeros((K, n, 2)), np.zeros((K, 3, 2)), np.zeros(K)
        self.direction, self.mode = np.zeros(K), np.zeros(K)
        self.candidates = np.zeros(n, np.int64)
        gather = []
        for k, m in enumerate(instances):
            gather += [(self.attention[k], m.attention), (self.visible[k], m.visible),
                       (self.certainty[k], m.certainty_in), (self.expected[k], m.expected_appearance),
                       (self.tta[k], m.time_to_appearance), (self.direction[k:k + 1], m.target_direction),
                       (self.mode[k:k + 1], m.mode)]
            if self.has_prediction:
                gather.append((self.prediction[k], m.prediction))
            if self.has_field:
                gather.append((self.field[k], m.field))
            if self.has_head:
                gather.append((self.head[k:k + 1], m.head))
        self.in_views, self.in_arrays = byte_copies(gather)
        out = [(m.target_direction, self.direction[k:k + 1]) for k, m in enumerate(instances)]
        out += [(m.mode, self.mode[k:k + 1]) for k, m in enumerate(instances)]
        self.out_views, self.out_arrays = byte_copies(out)
        self._own = attrgetter(*(name for name, owner, _ in _SCALARS if owner is None))
        self._left = attrgetter(*(name for name, owner, _ in _SCALARS if owner == "_left"))

    def tick(self):
        for dst, src in self.in_views:
            dst[:] = src
        for dst, src in self.in_arrays:
            np.copyto(dst, src)
        instances, st = self.instances, self.scalars
        own, left = self._own, self._left
        st[...] = [own(m) + left(m._left) for m in instances]
        np.copyto(self.before, st)
        b = self.block
        self.kernel(instances[0].tick_index, self.dt, self.flat_poses, self.cols, self.self_rows, self.params,
                    self.has_prediction, self.has_field, self.has_head,
                    self.attention, self.visible, self.certainty, self.expected, self.tta, self.prediction,
                    self.field, self.head, b["_vis"], b["_was_vis"], b["_hidden"], b["_lost_place"], b["_prev"],
                    st, self.direction, self.mode, self.candidates)
        for dst, src in self.out_views:
            dst[:] = src
        for dst, src in self.out_arrays:
            np.copyto(dst, src)
        rows, columns = np.nonzero(np.not_equal(st, self.before, out=self.changed))   # a few a tracker
        for k, c, v in zip(rows.tolist(), columns.tolist(), st[rows, columns].tolist()):
            name, owner, kind = _SCALARS[c]
            if kind == "count":                      # ticks since visible: an int, inf before the first
                v = v if v == math.inf else int(v)
            else:
                v = kind(v)
            setattr(instances[k] if owner is None else instances[k]._left, name, v)


# -- the compiled tick: EpistemicAction's methods on row k of the blocks ---------------------------------
# The scalar state's columns (as _SCALARS)
_SINCE, _XSTART, _XK, _EXPLORING, _SU, _SK, _SEARCHING, _VANISHED, _HOME = range(9)
_LT, _LDUE, _LTICKS, _LX, _LY, _LVX, _LVY = range(9, 16)
# the parameters' columns (as EpistemicActionBatch.params)
_LEAD, _LINGER, _SPEED, _HALF, _FULL, _HOME_NONE, _MARGIN, _LEAVE, _RETURN, _SEARCH, _MIN_D, _THRESHOLD, \
    _UNASSOCIATED, _LEAN = range(14)
_TRACK, _ANTICIPATE, _LINGER_MODE, _EXPLORE, _SEARCH_MODE, _RETURN_MODE = 0.0, 1.0, 2.0, 3.0, 4.0, 5.0


def _direction(ox, oy, x, y, min_distance):
    """EpistemicAction._direction: rad from (ox, oy) to (x, y); NaN when too close or not finite."""
    dx, dy = x - ox, y - oy
    d = math.hypot(dx, dy)
    if d >= min_distance and d > 0.0 and math.isfinite(d):
        return math.atan2(dy, dx)
    return math.nan


def _left_place(st, k, vis, return_ticks):
    """LeftTarget.place: (found, x, y); forgets the target when it is visible or too long ago."""
    j = int(st[k, _LT])
    if j < 0:
        return False, 0.0, 0.0
    if vis[k, j] or st[k, _LTICKS] > return_ticks:
        st[k, _LT] = st[k, _LDUE] = -1.0
        return False, 0.0, 0.0
    return True, st[k, _LX] + st[k, _LVX] * st[k, _LTICKS], st[k, _LY] + st[k, _LVY] * st[k, _LTICKS]


def _expected_hidden(k, n, tta, hidden, candidates):
    """EpistemicAction._expected_hidden: (the soonest, the number of candidates in ``candidates``)."""
    best, best_t, count = 0, math.inf, 0
    for i in range(n):
        if tta[k, i] >= 0.0 and hidden[k, i]:
            candidates[count] = i
            count += 1
            if tta[k, i] < best_t:
                best, best_t = i, tta[k, i]
    return (best if count else -1), count


def _set(st, k, direction, mode, which, ox, oy, x, y, min_d):
    """EpistemicAction._set (and _look_at)."""
    st[k, _EXPLORING] = 0.0
    st[k, _SEARCHING] = 0.0
    a = _direction(ox, oy, x, y, min_d)
    if math.isfinite(a):
        direction[k] = wrap_angle_scalar(a)
    mode[k] = which


def _anticipated(k, n, p, tta, certainty, hidden):
    """EpistemicAction._anticipated."""
    lead, threshold = p[_LEAD], p[_THRESHOLD]
    soonest, any_cand = math.inf, False
    for i in range(n):
        if tta[k, i] >= 0.0 and hidden[k, i] and (tta[k, i] <= lead or certainty[k, i] >= threshold):
            if not any_cand or tta[k, i] < soonest:
                soonest = tta[k, i]
            any_cand = True
    if not any_cand:
        return -1
    best, best_c = -1, -math.inf
    for i in range(n):
        if tta[k, i] >= 0.0 and hidden[k, i] and (tta[k, i] <= lead or certainty[k, i] >= threshold):
            if tta[k, i] == soonest:
                c = certainty[k, i]
                c = -1.0 if c != c else c
                if c > best_c or best < 0:
                    best, best_c = i, c
    return best


def _farthest(k, n, prediction, attention, hidden):
    """epistemic_action._farthest on row k."""
    ax, ay = attention[k, 0], attention[k, 1]
    best, best_d = 0, -math.inf
    for i in range(n):
        if hidden[k, i]:
            d = -1.0
        else:
            dx, dy = prediction[k, i, 0] - ax, prediction[k, i, 1] - ay
            d = dx * dx + dy * dy
            if d != d:
                return i
        if d > best_d:
            best, best_d = i, d
    return best


def _leave_tracked(k, n, p, due, attention, prediction, has_prediction, vis, was_vis, prev, st):
    """EpistemicAction._leave_tracked."""
    if not has_prediction or p[_RETURN] <= 0 or st[k, _LT] >= 0:
        return
    ax, ay = attention[k, 0], attention[k, 1]
    j, best = -1, math.inf
    for i in range(n):
        if vis[k, i]:
            d = (prediction[k, i, 0] - ax) ** 2 + (prediction[k, i, 1] - ay) ** 2
            if d < best:
                j, best = i, d
    if j < 0:
        return
    x, y = prediction[k, j, 0], prediction[k, j, 1]
    vx, vy = x - prev[k, j, 0], y - prev[k, j, 1]
    if not (was_vis[k, j] and math.isfinite(vx + vy)):
        vx = vy = 0.0
    st[k, _LT], st[k, _LDUE], st[k, _LTICKS] = j, due, 0.0
    st[k, _LX], st[k, _LY], st[k, _LVX], st[k, _LVY] = x, y, vx, vy


def _lean(k, n, p, half, ox, oy, attention, tta, expected, prediction, has_prediction, vis, was_vis, hidden, prev,
          st, direction, mode, candidates):
    """EpistemicAction._lean (and _lean_point)."""
    if not math.isfinite(half):
        return
    j, _ = _expected_hidden(k, n, tta, hidden, candidates)      # _lean_point
    due = -1
    if j >= 0 and tta[k, j] <= p[_LEAD]:
        px, py, due = expected[k, j, 0], expected[k, j, 1], j
    else:
        if not has_prediction:
            return
        found, px, py = _left_place(st, k, vis, p[_RETURN])
        if not found:
            visible_count = 0
            for i in range(n):
                visible_count += 1 if vis[k, i] else 0
            if visible_count > 1:
                f = _farthest(k, n, prediction, attention, hidden)
                px, py = prediction[k, f, 0], prediction[k, f, 1]
            elif j >= 0:
                px, py = prediction[k, j, 0], prediction[k, j, 1]
            else:
                return
    track = _direction(ox, oy, attention[k, 0], attention[k, 1], p[_MIN_D])
    want = _direction(ox, oy, px, py, p[_MIN_D])
    if not (math.isfinite(track) and math.isfinite(want)):
        return
    room = max(half - p[_MARGIN], 0.0)
    d = wrap_angle_scalar(want - track)
    if due >= 0 and p[_LEAVE] and abs(d) > 2.0 * room:
        direction[k] = wrap_angle_scalar(want - math.copysign(room, d))
        mode[k] = _ANTICIPATE
        _leave_tracked(k, n, p, due, attention, prediction, has_prediction, vis, was_vis, prev, st)
        return
    direction[k] = wrap_angle_scalar(track + min(max(d, -room), room))


def _search(k, n, p, half, dt, ox, oy, tta, prediction, has_prediction, hidden, st, direction, mode, candidates):
    """EpistemicAction._search."""
    if not has_prediction:
        return False
    j, count = _expected_hidden(k, n, tta, hidden, candidates)
    if j < 0 or not math.isfinite(half) or half >= math.pi:
        return False
    if st[k, _SEARCHING] and st[k, _SU] - half >= 4.0 * half:
        st[k, _SU] = half
        st[k, _SK] += 1.0
    if st[k, _SEARCHING] and count > 1:
        j = candidates[int(st[k, _SK]) % count]
    centre = _direction(ox, oy, prediction[k, j, 0], prediction[k, j, 1], p[_MIN_D])
    if not math.isfinite(centre):
        return False
    if not st[k, _SEARCHING]:
        st[k, _SEARCHING] = 1.0
        st[k, _SU] = half
        st[k, _SK] = 0.0
    st[k, _SU] += abs(p[_SPEED]) * dt
    offset = triangle_sweep(st[k, _SU], half)
    if p[_SPEED] < 0:
        offset = -offset
    direction[k] = wrap_angle_scalar(centre + offset)
    st[k, _EXPLORING] = 0.0
    mode[k] = _SEARCH_MODE
    return True


def _explore(k, p, dt, tick_index, has_head, head, st, direction):
    """EpistemicAction._explore (and _start_direction)."""
    if not st[k, _EXPLORING]:
        st[k, _EXPLORING] = 1.0
        start = direction[k]
        if has_head and tick_index > 0 and math.isfinite(head[k]):
            start = head[k]
        st[k, _XK] = 0.0
        if not p[_FULL]:
            a = wrap_angle_scalar(start - st[k, _HOME])
            a = min(max(a, -p[_HALF]), p[_HALF])
            start = a + p[_HALF]
        st[k, _XSTART] = start
    st[k, _XK] += 1.0
    step = p[_SPEED] * dt * st[k, _XK]
    if p[_FULL]:
        direction[k] = wrap_angle_scalar(st[k, _XSTART] + step)
    elif p[_HALF] <= 0.0:
        direction[k] = st[k, _HOME]
    else:
        direction[k] = wrap_angle_scalar(st[k, _HOME] + triangle_sweep(st[k, _XSTART] + step, p[_HALF]))


def _field_half(field, k):
    """EpistemicAction._half_field on row k of the field block."""
    return 0.5 * field_angle(field[k, 0, 0], field[k, 0, 1], field[k, 1, 0], field[k, 1, 1], field[k, 2, 0],
                             field[k, 2, 1])


_HELPERS = (_direction, _left_place, _expected_hidden, _set, _anticipated, _farthest, _leave_tracked, _lean,
            _search, _explore, _field_half)


def epistemic_actions(tick_index, dt, poses, cols, self_rows, params, has_prediction, has_field, has_head,
                      attention, visible, certainty, expected, tta, prediction, field, head,
                      vis, was_vis, hidden, lost_place, prev, st, direction, mode, candidates):
    """One tick of K EpistemicActions (``EpistemicAction.tick``); compiled by Numba, runs as
    Python too.  ``poses`` flat (N * cols); per instance k: ``self_rows[k]``, ``params[k]`` (the
    columns above), its inputs' rows (attention (K, 2), visible, certainty, tta (K, n), expected,
    prediction (K, n, 2), field (K, 3, 2), head (K,)), its arrays' rows, its scalar state ``st[k]``
    and its outputs ``direction[k]`` and ``mode[k]`` (holding last tick's values on the way in)."""
    K, n = visible.shape
    for k in range(K):
        p = params[k]
        me = self_rows[k] * cols
        ox, oy = poses[me], poses[me + 1]
        min_d = p[_MIN_D]
        if tick_index == 0 and p[_HOME_NONE] and cols >= 3:
            h = poses[me + 2]
            if math.isfinite(h):
                st[k, _HOME] = wrap_angle_scalar(h)
                direction[k] = st[k, _HOME]
        vanished, any_visible = -1, False
        for i in range(n):
            was = vis[k, i]
            was_vis[k, i] = was
            v = visible[k, i] > 0.5
            vis[k, i] = v
            hidden[k, i] = not v
            any_visible = any_visible or v
            if vanished < 0 and was and not v:
                vanished = i
        if vanished >= 0:
            st[k, _VANISHED] = vanished
        if st[k, _LT] >= 0:                                   # LeftTarget.age
            st[k, _LTICKS] += 1.0
        half = _field_half(field, k) if has_field else math.nan            # _half_field
        if any_visible:
            st[k, _SINCE] = 0.0
            lost_place[k, 0], lost_place[k, 1] = attention[k, 0], attention[k, 1]
            due = int(st[k, _LDUE])
            found = False
            bx = by = 0.0
            if due >= 0 and vis[k, due]:
                found, bx, by = _left_place(st, k, vis, p[_RETURN])
            if found:
                _set(st, k, direction, mode, _RETURN_MODE, ox, oy, bx, by, min_d)
            else:
                _set(st, k, direction, mode, _TRACK, ox, oy, attention[k, 0], attention[k, 1], min_d)
                if p[_LEAN]:
                    _lean(k, n, p, half, ox, oy, attention, tta, expected, prediction, has_prediction, vis, was_vis,
                          hidden, prev, st, direction, mode, candidates)
            if p[_LEAVE] and has_prediction:                 # _keep_prediction
                for i in range(n):
                    prev[k, i, 0], prev[k, i, 1] = prediction[k, i, 0], prediction[k, i, 1]
            continue
        st[k, _SINCE] += 1.0
        j = _anticipated(k, n, p, tta, certainty, hidden)
        found = False
        bx = by = 0.0
        if j < 0:
            found, bx, by = _left_place(st, k, vis, p[_RETURN])
        vanished = int(st[k, _VANISHED])
        if j >= 0:
            _set(st, k, direction, mode, _ANTICIPATE, ox, oy, expected[k, j, 0], expected[k, j, 1], min_d)
        elif found:
            _set(st, k, direction, mode, _RETURN_MODE, ox, oy, bx, by, min_d)
        elif st[k, _SINCE] <= p[_LINGER] and not (p[_UNASSOCIATED] and vanished >= 0 and tta[k, vanished] >= 0.0):
            _set(st, k, direction, mode, _LINGER_MODE, ox, oy, lost_place[k, 0], lost_place[k, 1], min_d)
        elif not (p[_SEARCH] and _search(k, n, p, half, dt, ox, oy, tta, prediction, has_prediction, hidden, st,
                                         direction, mode, candidates)):
            st[k, _SEARCHING] = 0.0
            _explore(k, p, dt, tick_index, has_head, head, st, direction)
            mode[k] = _EXPLORE
        if p[_LEAVE] and has_prediction:                     # _keep_prediction
            for i in range(n):
                prev[k, i, 0], prev[k, i, 1] = prediction[k, i, 0], prediction[k, i, 1]

