"""The simulation clock: simulated time and optional real-time pacing.

The twin runs as fast as it can by default. With a real-time factor ``X``
the clock paces the run so that ``X`` simulated seconds pass per wall-clock
second (``X = 60``: one simulated minute per second), for live demos and ROS
clients. Pacing sleeps until the wall time at which a simulated instant is
due; it never tries to catch up after a pause (a replan, a debugger): call
:meth:`SimClock.resync` and pacing restarts from there.

The wall clock and the sleep function are injectable, so tests can check the
requested sleeps without waiting.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from mute_console.errors import MuteError


def check_real_time_factor(value: float | None) -> float | None:
    """``None`` (as fast as possible) or a finite factor > 0 (simulated s per wall s)."""
    if value is None:
        return None
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise MuteError(
            f"real-time factor must be a finite number > 0 (simulated s per wall s), got {value!r}"
        )
    return v


class SimClock:
    """Simulated time (s from departure) with pacing at ``real_time_factor`` (None: unpaced)."""

    def __init__(
        self,
        real_time_factor: float | None = None,
        *,
        monotonic: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        t_s: float = 0.0,
    ) -> None:
        self._factor = check_real_time_factor(real_time_factor)
        self._monotonic = monotonic
        self._sleep = sleep
        self._t_s = float(t_s)
        self._anchor_wall = monotonic()
        self._anchor_sim = self._t_s
        self.slept_s = 0.0
        """Total sleep requested so far (wall s)."""
        self.sleeps = 0
        """Number of sleeps requested so far."""

    @property
    def t_s(self) -> float:
        """Current simulated time (s from departure)."""
        return self._t_s

    @property
    def real_time_factor(self) -> float | None:
        return self._factor

    @real_time_factor.setter
    def real_time_factor(self, value: float | None) -> None:
        self._factor = check_real_time_factor(value)
        self.resync()

    def advance_to(self, t_s: float) -> None:
        """Set the simulated time (s); it never runs backwards."""
        if t_s < self._t_s - 1e-9:
            raise MuteError(f"simulation time cannot run backwards ({t_s:.3f} s < {self._t_s:.3f} s)")
        self._t_s = float(t_s)

    def resync(self) -> None:
        """Restart pacing from now: the current simulated time is due at the current wall time."""
        self._anchor_wall = self._monotonic()
        self._anchor_sim = self._t_s

    def wait_until(self, t_s: float) -> float:
        """Sleep until simulated time ``t_s`` (s) is due in wall time; returns the sleep requested (s)."""
        if self._factor is None:
            return 0.0
        due = self._anchor_wall + (float(t_s) - self._anchor_sim) / self._factor
        delay = due - self._monotonic()
        if delay <= 0.0:
            return 0.0
        self._sleep(delay)
        self.slept_s += delay
        self.sleeps += 1
        return delay
