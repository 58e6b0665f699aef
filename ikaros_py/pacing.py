"""Real-time pacing: keep ticks on the wall clock, and say honestly when they are not.

Tick k (counted from the start of the run) is due to end at ``t0 + (k + 1) * period``,
``period = tick_duration / speed`` seconds of wall-clock time.  A tick never starts
before the previous one was due, so the run is never ahead of the wall clock; when it
falls behind it runs the next ticks back to back until it has caught up (the schedule
is absolute, as a camera's frames are).  The lag of a tick is how long after its due
time it ended; a tick is *late* when its lag exceeds ``tolerance`` (sleep wake-up
jitter is not falling behind).  The first late tick is reported once on stderr (as a
warning); the largest lag and the number of late ticks go into the recording's
``meta.json`` under ``realtime``.
"""
from __future__ import annotations

import math
import time
import warnings

from .errors import GraphError


def check_speed(speed) -> float:
    """``speed`` as a positive finite float, else a GraphError located at ``--speed``."""
    try:
        value = float(speed)
    except (TypeError, ValueError):
        value = math.nan
    if isinstance(speed, bool) or not math.isfinite(value) or value <= 0:
        raise GraphError(f"speed must be a positive number (times real time), got {speed!r}", "--speed")
    return value


MAX_PERIOD = 86400.0        # wall-clock seconds per tick that pacing accepts (a day)


def check_pacing(tick_duration, speed, where: str = "--speed") -> float:
    """``speed`` checked (:func:`check_speed`) and with it the wall-clock period of a tick,
    ``tick_duration / speed``: it must be finite and at most ``MAX_PERIOD`` seconds (a
    sleep beyond that is no pacing, and beyond ~10^9 s Python cannot even sleep it).
    Returns ``speed``; a GraphError located at ``where`` otherwise."""
    value = check_speed(speed)
    try:
        period = float(tick_duration) / value
    except (TypeError, ValueError, OverflowError, ZeroDivisionError):
        period = math.inf
    if not math.isfinite(period) or period > MAX_PERIOD:
        raise GraphError(f"cannot pace {float(tick_duration):g} s ticks at {value:g}x real time: a tick would take "
                         f"{period:g} s of wall-clock time (tick_duration / speed); at most {MAX_PERIOD:g} s",
                         where)
    return value


class Pacer:
    """Sleeps between ticks so that ``speed`` × real time is kept; measures the lag.

    ``tick_duration`` is seconds of simulated time per tick; ``speed`` 2 runs twice as
    fast as real time.  Call :meth:`start` before the first tick and :meth:`after_tick`
    after each tick with the number of ticks run so far in this run.
    """

    def __init__(self, tick_duration: float, speed: float = 1.0, start_tick: int = 0, where: str = "--speed"):
        self.speed = check_pacing(tick_duration, speed, where)
        self.tick_duration = float(tick_duration)
        self.period = self.tick_duration / self.speed       # wall-clock seconds per tick
        # Behind by more than this (seconds) counts as late: a tenth of a tick, at least
        # 2 ms, because an idle sleep on a loaded machine wakes up a little late.
        self.tolerance = max(0.1 * self.period, 0.002)
        self.start_tick = start_tick
        self.lag = 0.0               # seconds behind after the last tick (0 when on time)
        self.max_lag = 0.0
        self.late_ticks = 0
        self.first_late_tick = None  # the run's tick index of the first late tick
        self._t0 = None

    def start(self) -> None:
        self._t0 = time.perf_counter()

    def after_tick(self, ran: int) -> None:
        """``ran`` ticks of this run are complete: record the lag, sleep until the next is due."""
        due = self._t0 + ran * self.period
        now = time.perf_counter()
        lag = now - due
        if lag > 0:
            self.lag = lag
            if lag > self.max_lag:
                self.max_lag = lag
            if lag > self.tolerance:
                self.late_ticks += 1
                if self.first_late_tick is None:
                    self.first_late_tick = self.start_tick + ran - 1
                    self._warn(lag)
        else:
            self.lag = 0.0
            time.sleep(-lag)

    @property
    def behind(self) -> bool:
        """Whether the last tick ended late."""
        return self.lag > self.tolerance

    def status(self) -> str:
        """For the progress line: 'lag 0.312 s' while behind, else 'on time'."""
        return f"lag {self.lag:.3f} s" if self.behind else "on time"

    def _warn(self, lag):
        warnings.warn(f"realtime: the run cannot keep up with {self.speed:g}x real time "
                      f"({self.tick_duration:g} s per tick): {lag:.3f} s behind the wall clock since tick "
                      f"{self.first_late_tick}",
                      RuntimeWarning, stacklevel=3)

    def report(self) -> dict:
        """The numbers for ``meta.json`` (seconds; ticks)."""
        return {"speed": self.speed, "tick_duration": self.tick_duration,
                "max_lag_seconds": round(self.max_lag, 6), "late_ticks": self.late_ticks,
                "first_late_tick": self.first_late_tick, "tolerance_seconds": round(self.tolerance, 6)}

    def summary(self) -> str:
        """One phrase for the end-of-run line ('' when every tick was on time)."""
        if not self.late_ticks:
            return ""
        return (f"behind real time on {self.late_ticks} ticks from tick {self.first_late_tick}, "
                f"at most {self.max_lag:.3f} s")
