"""Real AIS tracks as baseline voyages: a cleaned track resampled to fixed legs.

The MUTE-DSS paper compares each optimised voyage with the vessel's AIS-recorded
voyage. This module turns the fixes of an AIS file (read by
:mod:`mute_console.io.ais`, which lists the accepted CSV and NMEA forms, and
cleaned by :mod:`mute_console.data.ais_cleaning`) into that baseline :class:`Voyage`.

Resampling (:func:`resample_track`): positions are interpolated linearly in
UTM 10N at ``n_legs + 1`` equally spaced times; each leg's speed is the
distance between its end points over its duration. Gaps between fixes longer
than ``gap_s`` are bridged the same way and reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from mute_console.data.ais_cleaning import (
    DEFAULT_GAP_S,
    DEFAULT_LAND_TOLERANCE_M,
    DEFAULT_MAX_SPEED_KN,
    Cleaning,
    Gap,
    clean_track,
    find_gaps,
)
from mute_console.data.ais_fixes import AisFixes, AisRead, AisReader, ais_file_error, iso_utc
from mute_console.data.geo import (
    KNOT_M_S,
    METRES_PER_NM,
    lonlat_to_utm,
    polyline_length_m,
    segment_lengths_m,
    utm_to_latlon,
)
from mute_console.errors import MuteError
from mute_console.voyage import Voyage

if TYPE_CHECKING:
    from mute_console.data.environment import Environment
    from mute_console.scenario import Scenario

BASELINE_LABEL = "baseline (AIS)"


@dataclass(frozen=True)
class AisBaseline:
    """An AIS file turned into a baseline voyage, with everything found on the way."""

    read: AisRead
    cleaning: Cleaning
    gaps: tuple[Gap, ...]
    voyage: Voyage
    """The resampled voyage: label ``baseline (AIS)``, ``synthetic=False``."""
    window_s: tuple[float, float]
    """Unix times (s) of departure and arrival."""

    @property
    def track(self) -> AisFixes:
        """The cleaned fixes."""
        return self.cleaning.track

    @property
    def route_xy_m(self) -> NDArray[np.float64]:
        """Route polyline (UTM 10N m): cleaned fixes inside the window, with the window's end points."""
        t = self.track.time_s
        t0, t1 = self.window_s
        inner = self.track.xy_m[(t > t0) & (t < t1)]
        return np.vstack([self.voyage.xy_m[:1], inner, self.voyage.xy_m[-1:]])

    @property
    def speed_profile(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(leg mid-times in s from departure, leg speeds in kn) of the resampled voyage."""
        t = self.voyage.times_s
        return 0.5 * (t[:-1] + t[1:]), self.voyage.speeds_kn

    @property
    def tdt_nm(self) -> float:
        """Total distance travelled by the resampled voyage (NM)."""
        return self.voyage.tdt_nm

    @property
    def eta_h(self) -> float:
        """Voyage duration (h)."""
        return self.voyage.eta_h

    @property
    def track_length_nm(self) -> float:
        """Length of the route polyline through the cleaned fixes (NM)."""
        return polyline_length_m(self.route_xy_m) / METRES_PER_NM

    @property
    def departure_latlon(self) -> tuple[float, float]:
        lat, lon = utm_to_latlon(*self.voyage.xy_m[0])
        return float(lat), float(lon)

    @property
    def destination_latlon(self) -> tuple[float, float]:
        lat, lon = utm_to_latlon(*self.voyage.xy_m[-1])
        return float(lat), float(lon)

    def summary(self) -> dict[str, object]:
        """A JSON-friendly report of the import, cleaning and resampling."""
        dep, dst = self.departure_latlon, self.destination_latlon
        return {
            "file": str(self.read.path),
            "format": self.read.format,
            "mmsi": self.read.mmsi,
            "vessel_name": self.read.vessel_names.get(self.read.mmsi, ""),
            "fixes_read": len(self.read.fixes),
            "fixes_kept": len(self.track),
            "skipped": dict(self.read.skipped),
            "dropped": self.cleaning.dropped,
            "land_checked": self.cleaning.land_checked,
            "gaps": [
                {
                    "start_s": g.start_s,
                    "end_s": g.end_s,
                    "duration_s": g.duration_s,
                    "distance_nm": g.distance_nm,
                }
                for g in self.gaps
            ],
            "start_utc": iso_utc(self.window_s[0]),
            "end_utc": iso_utc(self.window_s[1]),
            "departure": {"lat": dep[0], "lon": dep[1]},
            "destination": {"lat": dst[0], "lon": dst[1]},
            "eta_h": self.eta_h,
            "tdt_nm": self.tdt_nm,
            "track_length_nm": self.track_length_nm,
            "n_legs": self.voyage.n_legs,
            "speed_kn": {
                "min": float(self.voyage.speeds_kn.min()),
                "max": float(self.voyage.speeds_kn.max()),
            },
        }


def resample_track(
    track: AisFixes,
    n_legs: int,
    start_s: float | None = None,
    end_s: float | None = None,
    label: str = BASELINE_LABEL,
) -> Voyage:
    """The cleaned track as ``n_legs`` fixed-duration legs from ``start_s`` to ``end_s`` (unix s).

    The window defaults to the first and last fix. Positions are interpolated
    linearly in UTM 10N (m); leg speeds are leg length / leg duration (kn).
    """
    if n_legs < 1:
        raise MuteError(f"n_legs must be at least 1, got {n_legs}")
    if len(track) < 2:
        raise MuteError(f"an AIS track needs at least 2 fixes to resample, got {len(track)}")
    t = track.time_s
    t0 = float(t[0]) if start_s is None else float(start_s)
    t1 = float(t[-1]) if end_s is None else float(end_s)
    if not t0 < t1:
        raise MuteError(f"AIS window is empty: start {iso_utc(t0)} is not before end {iso_utc(t1)}")
    if t0 < t[0] - 1e-6 or t1 > t[-1] + 1e-6:
        raise MuteError(
            f"AIS window {iso_utc(t0)} -> {iso_utc(t1)} is outside the track "
            f"({iso_utc(t[0])} -> {iso_utc(t[-1])})"
        )
    times = np.linspace(t0, t1, n_legs + 1)
    xy = track.xy_m
    pos = np.column_stack([np.interp(times, t, xy[:, 0]), np.interp(times, t, xy[:, 1])])
    dt = np.diff(times)
    speeds = segment_lengths_m(pos) / dt / KNOT_M_S
    return Voyage(
        times_s=times - t0,
        xy_m=pos,
        speeds_kn=speeds,
        label=label,
        synthetic=False,
        notes={"start_utc": iso_utc(t0), "end_utc": iso_utc(t1)},
    )


MAX_DRY_FRACTION = 0.05
"""Share of a resampled AIS voyage's samples that may fall on land cells (coarse grid at the berths)."""


def _dry_samples(voyage: Voyage, env: Environment, per_leg: int = 4) -> tuple[int, int]:
    """(on land, total) of ``per_leg`` evenly spaced points on each leg of ``voyage``."""
    f = (np.arange(per_leg) + 0.5) / per_leg
    a, b = voyage.xy_m[:-1, None, :], voyage.xy_m[1:, None, :]
    pts = (a + (b - a) * f[None, :, None]).reshape(-1, 2)
    wet = np.asarray(env.is_water_xy(pts[:, 0], pts[:, 1]), dtype=bool)
    return int((~wet).sum()), int(wet.size)


def ais_baseline(
    read: AisRead,
    n_legs: int,
    env: Environment | None = None,
    window: tuple[float | None, float | None] | None = None,
    max_speed_kn: float = DEFAULT_MAX_SPEED_KN,
    gap_s: float = DEFAULT_GAP_S,
    land_tolerance_m: float = DEFAULT_LAND_TOLERANCE_M,
) -> AisBaseline:
    """Clean and resample the fixes of one vessel into ``n_legs`` legs (see the module docstring).

    ``window`` = (start, end) in unix s (either may be ``None``) limits the
    voyage; by default it runs from the first to the last cleaned fix. ``env``
    enables the on-land check.
    """
    path = read.path
    cleaning = clean_track(read.fixes, env, max_speed_kn=max_speed_kn, land_tolerance_m=land_tolerance_m)
    if len(cleaning.track) < 2:
        counts = ", ".join(f"{v} {k}" for k, v in cleaning.dropped.items() if v) or "none"
        raise ais_file_error(
            path,
            f"{len(cleaning.track)} valid fix(es) left of {len(read.fixes)} after cleaning "
            f"(dropped: {counts})",
        )
    lo, hi = window or (None, None)
    t_first, t_last = float(cleaning.track.time_s[0]), float(cleaning.track.time_s[-1])
    lo = t_first if lo is None else float(lo)
    hi = t_last if hi is None else float(hi)
    try:
        voyage = resample_track(cleaning.track, n_legs, lo, hi)
    except MuteError as exc:
        raise ais_file_error(path, str(exc)) from None
    if env is not None:
        dry, total = _dry_samples(voyage, env)
        if dry > MAX_DRY_FRACTION * total:
            raise ais_file_error(
                path,
                f"the track between its {len(cleaning.track)} valid fix(es) crosses land ({dry} of {total} "
                "samples of the resampled voyage): the fixes are too far apart to follow the ship",
            )
    gaps = tuple(
        g for g in find_gaps(cleaning.track, gap_s) if g.end_s + t_first > lo and g.start_s + t_first < hi
    )
    dropped = ", ".join(f"{k} {v}" for k, v in cleaning.dropped.items() if v) or "none"
    notes = {
        **voyage.notes,
        "source": str(path),
        "format": read.format,
        "mmsi": str(read.mmsi),
        "fixes": f"{len(cleaning.track)} kept of {len(read.fixes)}",
        "dropped": dropped,
        "gaps": "; ".join(g.describe() for g in gaps) or "none",
    }
    voyage = Voyage(voyage.times_s, voyage.xy_m, voyage.speeds_kn, voyage.label, False, notes)
    return AisBaseline(read, cleaning, gaps, voyage, (lo, hi))


ENDPOINT_TOLERANCE_NM = 0.5
"""How far (NM) a scenario's departure/destination may lie from the AIS track's first/last fix."""


def ais_baseline_voyage(scenario: Scenario, env: Environment, read_ais: AisReader) -> Voyage:
    """The scenario's AIS baseline: ``baseline.ais_file`` cleaned and resampled to ``voyage.n_legs`` legs.

    The scenario must describe the recorded voyage: ``voyage.eta_h`` equal to
    the track's duration (within half a leg or 60 s) and departure/destination
    within :data:`ENDPOINT_TOLERANCE_NM` of the first/last fix; otherwise a
    :class:`MuteError` says which values to use. ``read_ais`` reads the file.
    """
    if not scenario.baseline.ais_file:
        raise MuteError("baseline.ais_file: required for baseline kind 'ais'")
    path = scenario.resolve(scenario.baseline.ais_file)
    result = ais_baseline(read_ais(path, scenario.baseline.mmsi), scenario.voyage.n_legs, env=env)
    eta_h = scenario.voyage.eta_h
    tolerance_s = max(60.0, 0.5 * eta_h * 3600.0 / scenario.voyage.n_legs)
    if abs(result.eta_h - eta_h) * 3600.0 > tolerance_s:
        raise ais_file_error(
            path,
            f"track lasts {result.eta_h:.4f} h but voyage.eta_h is {eta_h} h; set voyage.eta_h to "
            f"{result.eta_h:.4f}",
        )
    for name, point, xy in (
        ("departure", scenario.voyage.departure, result.voyage.xy_m[0]),
        ("destination", scenario.voyage.destination, result.voyage.xy_m[-1]),
    ):
        px, py = lonlat_to_utm(point.lon, point.lat)
        off_nm = math.hypot(float(px) - xy[0], float(py) - xy[1]) / METRES_PER_NM
        if off_nm > ENDPOINT_TOLERANCE_NM:
            lat, lon = utm_to_latlon(*xy)
            which = "first" if name == "departure" else "last"
            raise ais_file_error(
                path,
                f"voyage.{name} is {off_nm:.2f} NM from the track's {which} fix "
                f"({float(lat):.6f} N, {float(lon):.6f} E)",
            )
    return result.voyage
