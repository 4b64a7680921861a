"""The simulation clock: validation of the real-time factor, monotonic time, resync."""

from __future__ import annotations

import math

import pytest

from mute_console.errors import MuteError
from mute_console.sim.clock import SimClock, check_real_time_factor


@pytest.mark.parametrize("bad", [0.0, -5.0, math.nan, math.inf])
def test_bad_real_time_factors_are_rejected(bad: float) -> None:
    with pytest.raises(MuteError, match="real-time factor"):
        check_real_time_factor(bad)
    assert check_real_time_factor(None) is None and check_real_time_factor(60) == 60.0


def test_clock_never_runs_backwards_and_resync_restarts_pacing() -> None:
    wall = [0.0]
    slept: list[float] = []

    def sleep(s: float) -> None:
        slept.append(s)
        wall[0] += s

    clock = SimClock(10.0, monotonic=lambda: wall[0], sleep=sleep)
    clock.advance_to(100.0)
    assert clock.wait_until(100.0) == pytest.approx(10.0)
    with pytest.raises(MuteError, match="backwards"):
        clock.advance_to(50.0)
    wall[0] += 60.0  # a long pause (a replan): pacing does not try to catch up after a resync
    clock.resync()
    clock.advance_to(110.0)
    assert clock.wait_until(110.0) == pytest.approx(1.0)
    clock.real_time_factor = None
    clock.advance_to(1000.0)
    assert clock.wait_until(1000.0) == 0.0 and slept == pytest.approx([10.0, 1.0])
