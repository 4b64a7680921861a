"""Play, pause and speed of the console's time: a ticker that scrubs the session forward.

While playing, every ``tick_s`` of wall time the session is scrubbed by
``rate`` x the elapsed wall time (``rate`` = simulated s per wall s); at the
end of the voyage it stops. Listeners hear about play/pause/rate changes (the
GUI's button label follows). In live mode the simulation owns time and the
timeline does nothing.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from mute_console.console.session import ConsoleSession
from mute_console.errors import MuteError

log = logging.getLogger(__name__)

RATES: tuple[float, ...] = (60.0, 300.0, 900.0, 1800.0, 3600.0)
"""Playback speeds offered (simulated s per wall s): 1 min/s to 1 h/s."""


class Timeline:
    """The play/pause ticker of one session (see the module doc)."""

    def __init__(self, session: ConsoleSession, *, rate: float = 900.0, tick_s: float = 0.1) -> None:
        self.session = session
        self.tick_s = float(tick_s)
        self._rate = self._check_rate(rate)
        self._playing = threading.Event()
        self._closed = threading.Event()
        self._listeners: list[Callable[[Timeline], None]] = []
        self._thread = threading.Thread(target=self._loop, name="mute-timeline", daemon=True)
        self._thread.start()

    @staticmethod
    def _check_rate(rate: float) -> float:
        if not (isinstance(rate, int | float) and 0.0 < rate <= 1e6):
            raise MuteError(f"playback rate must be in (0, 1e6] simulated s per s, got {rate!r}")
        return float(rate)

    @property
    def playing(self) -> bool:
        return self._playing.is_set()

    @property
    def rate(self) -> float:
        return self._rate

    def on_change(self, callback: Callable[[Timeline], None]) -> None:
        self._listeners.append(callback)

    def _changed(self) -> None:
        for cb in list(self._listeners):
            try:
                cb(self)
            except Exception:
                log.exception("timeline listener failed")

    def play(self) -> None:
        """Start playing (from the start if at the end of the voyage)."""
        s = self.session
        if not s.has_voyage or s.mode == "live":
            return
        if s.t_s >= s.t_end_s - 1e-6:
            s.scrub(s.t_start_s)
        self._playing.set()
        self._changed()

    def pause(self) -> None:
        if self._playing.is_set():
            self._playing.clear()
            self._changed()

    def toggle(self) -> None:
        self.pause() if self.playing else self.play()

    def set_rate(self, rate: float) -> None:
        self._rate = self._check_rate(rate)
        self._changed()

    def close(self) -> None:
        self._closed.set()
        self._playing.set()  # wake the loop
        self._thread.join(2.0)

    def _loop(self) -> None:
        last = time.perf_counter()
        was_playing = False
        while not self._closed.is_set():
            if not self._playing.wait(0.5):
                was_playing = False
                continue
            if self._closed.is_set():
                return
            if not was_playing:
                last, was_playing = time.perf_counter(), True
            time.sleep(self.tick_s)
            now = time.perf_counter()
            dt, last = now - last, now
            s = self.session
            if not self._playing.is_set():
                was_playing = False
                continue
            if not s.has_voyage or s.mode == "live":
                self.pause()
                continue
            t = min(s.t_s + self._rate * dt, s.t_end_s)
            try:
                s.scrub(t)
            except Exception:
                log.exception("timeline scrub failed")
                self.pause()
                continue
            if t >= s.t_end_s - 1e-6:
                self.pause()
