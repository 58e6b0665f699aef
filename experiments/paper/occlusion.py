"""Measures of tracking through occlusion, computed from recorded signals (no Module here).

All positions are in the frame the recording used (pixels, image frame, for the car
graphs); times are in ticks.  An *episode* is one maximal run of ticks during which the
ground truth says the target is hidden (``occluded`` = 1).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass
class Episode:
    start: int            # first hidden tick
    end: int              # first visible tick after it (exclusive end)
    lap: int              # completed laps when it started (0 = the first lap)
    entry: tuple          # true position at the last visible tick before the episode
    exit: tuple           # true position at the first visible tick after it

    @property
    def ticks(self) -> slice:
        return slice(self.start, self.end)

    def as_dict(self) -> dict:
        return asdict(self)


def episodes(occluded: np.ndarray, true_position: np.ndarray, lap: np.ndarray | None = None) -> list[Episode]:
    """Hidden episodes that both start and end inside the recording."""
    hidden = np.asarray(occluded).reshape(len(occluded), -1)[:, 0] > 0.5
    laps = np.zeros(len(hidden)) if lap is None else np.asarray(lap).reshape(len(lap), -1)[:, 0]
    edges = np.flatnonzero(np.diff(hidden.astype(np.int8)))
    out = []
    for i in edges:
        if not hidden[i] and hidden[i + 1]:
            start = i + 1
            rest = np.flatnonzero(~hidden[start:])
            if not len(rest):
                break
            end = start + rest[0]
            out.append(Episode(start, end, int(laps[start]), tuple(map(float, true_position[start - 1])),
                               tuple(map(float, true_position[end]))))
    return out


def hindsight_interpolation(ep: Episode) -> np.ndarray:
    """The limit no causal tracker beats: straight-line interpolation, at constant
    speed, between the true exit of view and the true re-entry (known in hindsight)."""
    n = ep.end - ep.start
    s = (np.arange(1, n + 1) / (n + 1))[:, None]
    return (1 - s) * np.asarray(ep.entry) + s * np.asarray(ep.exit)


def hidden_error(prediction: np.ndarray, true_position: np.ndarray, ep: Episode) -> float:
    """Mean Euclidean distance between prediction and truth over the hidden ticks."""
    p = np.asarray(prediction).reshape(len(prediction), -1)[ep.ticks, :2]
    return float(np.linalg.norm(p - true_position[ep.ticks], axis=1).mean())
