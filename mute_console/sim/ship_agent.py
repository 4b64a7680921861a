"""The ship agent: sails the active plan's voyage, or follows an external position feed.

Plan following: the ship is where the plan's :class:`~mute_console.voyage.Voyage`
puts it at time ``t`` (linear between leg boundaries, exactly as
:func:`~mute_console.planning.exposure.sample_voyage` samples it) at the leg's
speed (kn) and course (deg true).

External feed (hardware in the loop): each :class:`~mute_console.sim.state.ShipFix`
(a real bridge system's GNSS) moves the ship to the fix. Between fixes the ship
is dead-reckoned from the last fix along its course at its speed (the fix's,
else estimated from the last two fixes, else the plan's). When no fix has
arrived for ``fix_timeout_s`` (s of simulated time) the feed counts as ended:
:meth:`ShipAgent.feed_ended` reports it once, and the simulation replans from
where the ship is, so that it rejoins a plan.

The source level is the speed-separable ``source_model``'s (JOMOPANS-ECHO by
default) at the ship's speed; speeds below :data:`MIN_SOURCE_SPEED_KN` use that
speed (the speed term is undefined at 0 kn).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from pyproj import Geod

from mute_console.acoustics.bands import BandSet, power_sum_db
from mute_console.acoustics.source_levels import DEFAULT_MODEL, ship_source_levels
from mute_console.data.geo import KNOT_M_S, latlon_to_utm, utm_to_latlon
from mute_console.errors import MuteError
from mute_console.scenario import Scenario
from mute_console.sim.state import ShipFix, ShipState
from mute_console.voyage import Voyage

MIN_SOURCE_SPEED_KN = 0.1
"""Lowest speed the source level is evaluated at (kn)."""
FIX_TIMEOUT_S = 120.0
"""An external feed with no fix for this long (simulated s) has ended."""


@lru_cache(maxsize=1)
def _geod() -> Geod:
    return Geod(ellps="WGS84")


def true_courses_deg(voyage: Voyage) -> NDArray[np.float64]:
    """Course of each leg (deg clockwise from true north; geodesic azimuth), (n_legs,)."""
    lat, lon = utm_to_latlon(voyage.xy_m[:, 0], voyage.xy_m[:, 1])
    az, _, dist = _geod().inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
    az = np.asarray(az, dtype=float) % 360.0
    grid = voyage.headings_deg()
    return np.where(np.asarray(dist) > 1e-6, az, grid)


@dataclass(frozen=True)
class _Fix:
    """An accepted external fix: time (s), position (UTM m, deg), course (deg true), speed (kn)."""

    t_s: float
    x_m: float
    y_m: float
    lat: float
    lon: float
    heading_deg: float
    speed_kn: float


@dataclass(frozen=True)
class ShipPose:
    """Where the ship is at one instant, before its source level is attached."""

    t_s: float
    x_m: float
    y_m: float
    heading_deg: float
    speed_kn: float
    external: bool


class ShipAgent:
    """The simulated ship of ``scenario`` on ``voyage``; source levels in the field's ``bands``."""

    def __init__(
        self,
        scenario: Scenario,
        voyage: Voyage,
        bands: BandSet,
        *,
        fix_timeout_s: float = FIX_TIMEOUT_S,
        source_model: str = DEFAULT_MODEL,
    ) -> None:
        if not fix_timeout_s > 0:
            raise MuteError("fix_timeout_s must be > 0 s")
        self.ship_class = scenario.ship.je_class
        self.length_m = scenario.ship.length_m
        self.bands = bands
        self.levels = ship_source_levels(self.ship_class, self.length_m, bands, source_model)
        """The ship's band source levels at any speed."""
        self.fix_timeout_s = float(fix_timeout_s)
        self._fix: _Fix | None = None
        self._feed_active = False
        self._source_cache: dict[float, tuple[NDArray[np.float64], float]] = {}
        self.follow(voyage)

    # ------------------------------------------------------------ the plan
    def follow(self, voyage: Voyage) -> None:
        """Sail ``voyage`` from now on (a new plan)."""
        self.voyage = voyage
        self._courses = true_courses_deg(voyage)

    @property
    def end_time_s(self) -> float:
        """When the active voyage ends (s from departure)."""
        return float(self.voyage.times_s[-1])

    def leg_at(self, t_s: float) -> int:
        """Index of the active voyage's leg that contains ``t_s`` (s), clamped to the legs."""
        i = int(np.searchsorted(self.voyage.times_s, t_s, side="right")) - 1
        return min(max(i, 0), self.voyage.n_legs - 1)

    def leg_duration_at(self, t_s: float) -> float:
        """Duration of the leg at ``t_s`` (s)."""
        i = self.leg_at(t_s)
        return float(self.voyage.times_s[i + 1] - self.voyage.times_s[i])

    def _planned(self, t_s: float) -> ShipPose:
        v = self.voyage
        i = self.leg_at(t_s)
        x = float(np.interp(t_s, v.times_s, v.xy_m[:, 0]))
        y = float(np.interp(t_s, v.times_s, v.xy_m[:, 1]))
        return ShipPose(t_s, x, y, float(self._courses[i]), float(v.speeds_kn[i]), False)

    # ------------------------------------------------------- external feed
    def apply_fix(self, fix: ShipFix, now_s: float) -> None:
        """Take an external fix (``fix.t_s`` None: at ``now_s``, s); the ship jumps to it."""
        if not (np.isfinite(fix.lat) and np.isfinite(fix.lon) and -90 <= fix.lat <= 90):
            raise MuteError(f"ship fix position must be finite degrees, got ({fix.lat!r}, {fix.lon!r})")
        t = now_s if fix.t_s is None else min(float(fix.t_s), now_s)
        x, y = (float(c) for c in latlon_to_utm(fix.lat, fix.lon))
        prev = self._fix
        heading, speed = fix.heading_deg, fix.speed_kn
        if prev is not None and (heading is None or speed is None):
            az, _, dist = _geod().inv(prev.lon, prev.lat, fix.lon, fix.lat)
            dt = t - prev.t_s
            if heading is None:
                heading = float(az) % 360.0 if dist > 1.0 else prev.heading_deg
            if speed is None:
                speed = float(dist) / dt / KNOT_M_S if dt > 1e-6 else prev.speed_kn
        planned = self._planned(t)
        heading = planned.heading_deg if heading is None else float(heading) % 360.0
        speed = planned.speed_kn if speed is None else max(float(speed), 0.0)
        self._fix = _Fix(t, x, y, float(fix.lat), float(fix.lon), heading, speed)
        self._feed_active = True

    def is_external(self, t_s: float) -> bool:
        """True while an external feed drives the ship (last fix at most ``fix_timeout_s`` old)."""
        return self._fix is not None and t_s - self._fix.t_s <= self.fix_timeout_s

    def feed_ended(self, t_s: float) -> bool:
        """True once, at the first call after the external feed timed out."""
        if self._feed_active and not self.is_external(t_s):
            self._feed_active = False
            return True
        return False

    def _dead_reckoned(self, t_s: float) -> ShipPose:
        f = self._fix
        assert f is not None
        dist = f.speed_kn * KNOT_M_S * max(t_s - f.t_s, 0.0)
        if dist <= 0.0:
            return ShipPose(t_s, f.x_m, f.y_m, f.heading_deg, f.speed_kn, True)
        lon, lat, _ = _geod().fwd(f.lon, f.lat, f.heading_deg, dist)
        x, y = latlon_to_utm(lat, lon)
        return ShipPose(t_s, float(x), float(y), f.heading_deg, f.speed_kn, True)

    # ------------------------------------------------------------ queries
    def pose_at(self, t_s: float) -> ShipPose:
        """Position (UTM m), course (deg true) and speed (kn) at ``t_s`` (s)."""
        if self.is_external(t_s):
            return self._dead_reckoned(t_s)
        return self._planned(t_s)

    def state_at(self, t_s: float) -> ShipState:
        """The full :class:`ShipState` at ``t_s`` (s), with band and broadband source levels."""
        p = self.pose_at(t_s)
        return self.state_from_pose(p)

    def source_levels(self, speed_kn: float) -> tuple[NDArray[np.float64], float]:
        """Band (dB re 1 uPa m, read-only array) and broadband source level at ``speed_kn`` (kn)."""
        speed = max(float(speed_kn), MIN_SOURCE_SPEED_KN)
        hit = self._source_cache.get(speed)
        if hit is None:
            band = self.levels.band_levels_db(speed)
            band.setflags(write=False)
            hit = (band, float(power_sum_db(band, axis=-1)))
            if len(self._source_cache) > 4096:
                self._source_cache.clear()
            self._source_cache[speed] = hit
        return hit

    def state_from_pose(self, p: ShipPose) -> ShipState:
        """Attach lat/lon and source levels (dB re 1 uPa m) to a pose."""
        lat, lon = utm_to_latlon(p.x_m, p.y_m)
        band, broadband = self.source_levels(p.speed_kn)
        return ShipState(
            t_s=p.t_s,
            x_m=p.x_m,
            y_m=p.y_m,
            lat=float(lat),
            lon=float(lon),
            heading_deg=p.heading_deg,
            speed_kn=p.speed_kn,
            source_band_db=band,
            source_level_db=broadband,
            external=p.external,
        )
