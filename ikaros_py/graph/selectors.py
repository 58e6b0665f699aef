"""Ikaros's connection selectors and delay ranges, and how a connection resolves.

A selector follows a port name: ``OUTPUT[2][1:3]``, ``INPUT[0:4]``, ``OUTPUT[0:5:2]``,
``INPUT[]``.  Each bracket is one dimension: ``[n]`` one index, ``[a:b]`` indices a..b-1,
``[a:b:s]`` every s-th, ``[]`` a placeholder filled from the other side.  As in Ikaros
(Source/Kernel/range.cc), a negative step gives the *same* indices as the positive one
in reverse order (``[0:16:-7]`` is 14, 7, 0), and bounds are always written low:high.

A delay is ``n`` or a range ``a:b[:s]`` (``delay="10:20"``: the input is the stack of
the values of delays 10..19, the first row delay 10).

:func:`resolve` is Ikaros's ``Connection::Resolve``: the source selector is padded to
the output's rank with whole dimensions and checked against its bounds; dimensions of
one element are dropped and the rest shifted to 0 (``strip().trim()``); that is where
the values land in the input unless the target selector says otherwise (its ``[]``
placeholders take the source's dimensions in order, a trailing ``[]`` the rest
flattened).  A delay range adds a leading dimension.  Sizes must agree.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

_INT = re.compile(r"\s*[-+]?\d+\s*\Z")
MAX_INDEX = 2**31 - 1


class SelectorError(ValueError):
    """A malformed or unresolvable selector or delay (the message says which)."""


@dataclass(frozen=True)
class Dim:
    """One dimension of a range: indices start, start+|step|, ... < stop (reversed if step < 0)."""

    start: int
    stop: int
    step: int
    placeholder: bool = False

    @property
    def size(self) -> int:
        if self.placeholder or self.step == 0 or self.stop <= self.start:
            return 0
        return len(range(self.start, self.stop, abs(self.step)))

    def indices(self) -> list[int]:
        idx = list(range(self.start, self.stop, abs(self.step))) if self.step else []
        return idx[::-1] if self.step < 0 else idx

    def text(self) -> str:
        if self.placeholder:
            return "[]"
        if self.step == 1 and self.stop == self.start + 1:
            return f"[{self.start}]"
        return f"[{self.start}:{self.stop}" + ("" if self.step == 1 else f":{self.step}") + "]"


PLACEHOLDER = Dim(0, 0, 0, True)


def _int(text: str, what: str) -> int:
    if not _INT.match(text):
        raise SelectorError(f"malformed {what}: '{text}' is not an integer")
    v = int(text)
    if abs(v) > MAX_INDEX:
        raise SelectorError(f"{what}: {v} is too large")
    return v


def parse_range(text: str, what: str = "selector") -> tuple[Dim, ...]:
    """``"[2][1:3]"`` -> (Dim(2, 3, 1), Dim(1, 3, 1)); ``""`` -> () (no selector)."""
    if text == "":
        return ()
    if not (text.startswith("[") and text.endswith("]")):
        raise SelectorError(f"malformed {what} '{text}': expected [..][..]")
    dims = []
    for part in text[1:-1].split("]["):
        if "[" in part or "]" in part:
            raise SelectorError(f"malformed {what} '{text}'")
        fields = part.split(":")
        if len(fields) == 1:
            if fields[0].strip() == "":
                dims.append(PLACEHOLDER)
            else:
                n = _int(fields[0], f"{what} '{text}'")
                dims.append(Dim(n, n + 1, 1))
        elif len(fields) in (2, 3):
            a = _int(fields[0], f"{what} '{text}'") if fields[0].strip() else 0
            b = _int(fields[1], f"{what} '{text}'") if fields[1].strip() else 0
            s = 1 if len(fields) == 2 or not fields[2].strip() else _int(fields[2], f"{what} '{text}'")
            if len(fields) == 3 and a == 0 and b == 0 and s == 0:
                raise SelectorError(f"malformed {what} '{text}': [0:0:0] cannot stand for the [] placeholder")
            dims.append(Dim(a, b, s))
        else:
            raise SelectorError(f"malformed {what} '{text}': at most start:stop:step in one dimension")
    return tuple(dims)


def split_port(text: str) -> tuple[str, str]:
    """``"A.OUTPUT[0:2]"`` -> ("A.OUTPUT", "[0:2]")."""
    i = text.find("[")
    return (text, "") if i < 0 else (text[:i], text[i:])


def parse_delay(value, limit: int | None = None) -> tuple[int, ...]:
    """A connection's delay (an int, ``"3"``, ``"10:20"``, ``"[0:5:2]"``) as the delays in
    order, checked in Ikaros's order with its wording (kernel_setup.cc); ``limit``: the
    largest delay allowed (Ikaros: 100)."""
    if isinstance(value, int) and not isinstance(value, bool):
        dims = (Dim(value, value + 1, 1),)
    else:
        text = str(value).strip()
        if not text.startswith("["):
            text = f"[{text}]"
        try:
            dims = parse_range(text, "delay range")
        except SelectorError as exc:
            raise SelectorError(f"malformed delay range '{value}' ({exc})") from None
    if len(dims) != 1:
        raise SelectorError(f"delay '{value}': delay range must be one-dimensional")
    d = dims[0]
    if d.start == d.stop:
        raise SelectorError(f"delay '{value}': delay range must not be empty")
    if d.step <= 0:
        raise SelectorError(f"delay '{value}': delay range must have a positive increment")
    if d.start < 0:
        raise SelectorError(f"delay '{value}': delay range must be non-negative")
    if d.stop <= d.start:
        raise SelectorError(f"delay '{value}': delay range must be an ascending, non-empty range (low:high)")
    delays = tuple(d.indices())
    if limit is not None and delays[-1] > limit:
        raise SelectorError(f"delay '{value}': delay range must not exceed {limit} ticks (Ikaros's limit)")
    return delays


def text_of(dims) -> str:
    return "".join(d.text() for d in dims)


@dataclass
class Resolved:
    """Where one connection's values go: ``source`` (the output's range, padded and filled)
    and ``target`` (the input's range; with a leading delay dimension for a delay range)."""

    source: tuple
    target: tuple


def _validate(dims, side):
    for d in dims:
        if d.placeholder:
            continue
        if d.step == 0:
            raise SelectorError(f"Connection {side} selector must not have a zero increment")
        if d.start < 0 or d.stop < d.start:
            raise SelectorError(f"Connection {side} selector must have non-negative, ordered bounds (low:high; "
                                "a negative step reverses)")


def resolve(source_sel, target_sel, shape, ndelays: int) -> Resolved:
    """Ikaros's Connection::Resolve for an output of ``shape`` (see the module docstring)."""
    _validate(source_sel, "source")
    _validate(target_sel, "target")
    rank = len(shape)
    if len(source_sel) > rank:
        raise SelectorError(f"rank mismatch: the source selector {text_of(source_sel)} has {len(source_sel)} "
                            f"dimensions but the output has {rank} (shape {tuple(shape)}): Cannot fill a "
                            f"rank-{len(source_sel)} range from a rank-{rank} range")
    src = list(source_sel) + [PLACEHOLDER] * (rank - len(source_sel))
    src = [Dim(0, n, 1) if d.placeholder else d for d, n in zip(src, shape)]
    for d, n in zip(src, shape):
        if d.start < 0 or d.stop > n:
            raise SelectorError(f"Connection source selector is outside its output bounds: "
                                f"{text_of(source_sel)} on shape {tuple(shape)}")
    reduced = [Dim(0, d.stop - d.start, d.step) for d in src if d.size != 1]
    if not reduced and src:
        reduced = [Dim(0, 1, 1)]
    if not target_sel:
        target = list(reduced)
    else:
        target = list(target_sel)
        used = [False] * len(reduced)
        j = 0
        for i in range(len(target) - 1):
            if target[i].placeholder and j < len(reduced):
                target[i] = reduced[j]
                used[j] = True
                j += 1
        s = 1
        for k, d in enumerate(reduced):
            if not used[k]:
                s *= d.size if d.size > 0 else 1
        if target[-1].placeholder and j < len(reduced):
            target[-1] = Dim(0, s, 1)
    if ndelays > 1:
        target = [Dim(0, ndelays, 1)] + target
    src_size = int(np.prod([d.size for d in src])) if src else 1
    tgt_size = int(np.prod([d.size for d in target])) if target else 1
    if ndelays * src_size != tgt_size:
        raise SelectorError(f"Connection could not be resolved: {ndelays * src_size} values from "
                            f"{text_of(src)} do not fit the target {text_of(target)} ({tgt_size} values)")
    return Resolved(tuple(src), tuple(target))


def flat_indices(dims, shape) -> np.ndarray:
    """Flat (C-order) indices into an array of ``shape`` of every element of the range, in
    the range's iteration order (last dimension fastest)."""
    if not dims:
        return np.zeros(1, dtype=np.intp)
    axes = [np.asarray(d.indices(), dtype=np.intp) for d in dims]
    grids = np.meshgrid(*axes, indexing="ij") if axes else []
    return np.ravel_multi_index([g.ravel() for g in grids], tuple(shape)) if grids else np.zeros(0, np.intp)
