"""Real AIS tracks as baseline voyages: the fixes, cleaning, resampling to fixed legs.

The MUTE-DSS paper compares each optimised voyage with the vessel's AIS-recorded
voyage. This module turns the fixes of an AIS file (read by
:mod:`mute_console.io.ais`, which lists the accepted CSV and NMEA forms) into
that baseline :class:`Voyage`, and holds the types the readers fill in.

Cleaning (:func:`clean_track`, every dropped fix gets one reason)
-----------------------------------------------------------------
``no_time`` (no/unreadable time, or outside 1980-2100), ``not_available``
(lat 91 or lon 181, the AIS default), ``out_of_range`` (outside +-90/+-180 deg, non-numeric, or 0,0),
``duplicate`` (within ``duplicate_window_s`` of the previous kept fix: the same
report heard twice), ``on_land`` (with an environment: no sea within
``land_tolerance_m``), ``speed_outlier`` (implied speed to both neighbours above
``max_speed_kn``: a position jump).

Resampling (:func:`resample_track`): positions are interpolated linearly in
UTM 10N at ``n_legs + 1`` equally spaced times; each leg's speed is the
distance between its end points over its duration. Gaps between fixes longer
than ``gap_s`` are bridged the same way and reported.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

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

AisFormat = Literal["csv", "nmea"]

LAT_NOT_AVAILABLE_DEG = 91.0
LON_NOT_AVAILABLE_DEG = 181.0

DROP_REASONS: tuple[str, ...] = (
    "no_time",
    "not_available",
    "out_of_range",
    "duplicate",
    "on_land",
    "speed_outlier",
)
"""Why :func:`clean_track` drops a fix, in the order the checks run."""

EARLIEST_TIME_S = 315_532_800.0
"""1980-01-01T00:00:00Z (unix s): earlier fix times (e.g. seconds from an unknown start) count as no time."""
LATEST_TIME_S = 4_102_444_800.0
"""2100-01-01T00:00:00Z (unix s): later fix times count as no time."""
DEFAULT_MAX_SPEED_KN = 30.0
DEFAULT_GAP_S = 15 * 60.0
DEFAULT_DUPLICATE_WINDOW_S = 1.0
DEFAULT_LAND_TOLERANCE_M = 200.0
BASELINE_LABEL = "baseline (AIS)"


# --------------------------------------------------------------------------- data
@dataclass(frozen=True)
class AisFixes:
    """AIS position fixes (one array entry per fix), in file order or cleaned (time-sorted)."""

    time_s: NDArray[np.float64]
    """Unix time (s, UTC); NaN when unknown."""
    lat_deg: NDArray[np.float64]
    lon_deg: NDArray[np.float64]
    sog_kn: NDArray[np.float64]
    """Reported speed over ground (kn); NaN when not available."""
    cog_deg: NDArray[np.float64]
    """Reported course over ground (deg true); NaN when not available or absent."""
    mmsi: NDArray[np.int64]
    """Vessel MMSI; 0 when the file has none."""
    line: NDArray[np.int64]
    """1-based line of the file the fix came from (first fragment for NMEA)."""

    def __len__(self) -> int:
        return int(self.time_s.shape[0])

    def take(self, index: NDArray[np.int64] | NDArray[np.bool_]) -> AisFixes:
        """The fixes selected by an index array or boolean mask."""
        return AisFixes(
            self.time_s[index], self.lat_deg[index], self.lon_deg[index], self.sog_kn[index],
            self.cog_deg[index], self.mmsi[index], self.line[index],
        )  # fmt: skip

    @property
    def xy_m(self) -> NDArray[np.float64]:
        """Positions in UTM 10N (m), shape (n, 2)."""
        x, y = lonlat_to_utm(self.lon_deg, self.lat_deg)
        return np.column_stack([np.atleast_1d(x), np.atleast_1d(y)])

    @property
    def duration_s(self) -> float:
        """Time from the first to the last fix (s); meaningful once sorted."""
        return float(self.time_s[-1] - self.time_s[0]) if len(self) else 0.0

    @property
    def length_nm(self) -> float:
        """Length of the polyline through the fixes in their order (NM)."""
        if len(self) < 2:
            return 0.0
        return polyline_length_m(self.xy_m) / METRES_PER_NM

    @staticmethod
    def from_columns(
        time_s: Iterable[float],
        lat_deg: Iterable[float],
        lon_deg: Iterable[float],
        sog_kn: Iterable[float],
        cog_deg: Iterable[float] | None = None,
        mmsi: Iterable[int] | None = None,
        line: Iterable[int] | None = None,
    ) -> AisFixes:
        """Build from plain sequences (missing ``cog``: NaN, ``mmsi``: 0, ``line``: 1..n)."""
        t = np.asarray(list(time_s), dtype=float)
        n = t.shape[0]
        return AisFixes(
            time_s=t,
            lat_deg=np.asarray(list(lat_deg), dtype=float),
            lon_deg=np.asarray(list(lon_deg), dtype=float),
            sog_kn=np.asarray(list(sog_kn), dtype=float),
            cog_deg=np.full(n, np.nan) if cog_deg is None else np.asarray(list(cog_deg), dtype=float),
            mmsi=np.zeros(n, np.int64) if mmsi is None else np.asarray(list(mmsi), dtype=np.int64),
            line=np.arange(1, n + 1, dtype=np.int64) if line is None else np.asarray(list(line), np.int64),
        )


@dataclass(frozen=True)
class AisRead:
    """What :func:`read_ais` found in a file."""

    path: Path
    format: AisFormat
    fixes: AisFixes
    """Position fixes of the selected vessel, in file order, not yet cleaned."""
    skipped: dict[str, int] = field(default_factory=dict)
    """Rows or sentences that did not become fixes, by reason (e.g. ``bad checksum``, ``other mmsi``)."""
    message_types: dict[int, int] = field(default_factory=dict)
    """NMEA only: decoded messages by AIS message type."""
    vessel_names: dict[int, str] = field(default_factory=dict)
    """NMEA only: ship name by MMSI from type 5/19 messages."""

    @property
    def mmsi(self) -> int:
        """The vessel's MMSI (0 if the file has none)."""
        return int(self.fixes.mmsi[0]) if len(self.fixes) else 0


@dataclass(frozen=True)
class Cleaning:
    """Result of :func:`clean_track`."""

    track: AisFixes
    """The kept fixes, sorted by time."""
    reasons: NDArray[np.str_]
    """Per input fix: ``""`` when kept, else one of :data:`DROP_REASONS`."""
    input: AisFixes
    land_checked: bool

    @property
    def dropped(self) -> dict[str, int]:
        """Number of dropped fixes by reason (every reason listed, zeros included)."""
        counts = Counter(str(r) for r in self.reasons if r)
        return {r: counts.get(r, 0) for r in DROP_REASONS}

    @property
    def n_dropped(self) -> int:
        return int(np.count_nonzero(self.reasons != ""))

    def dropped_fixes(self, reason: str | None = None) -> AisFixes:
        """The input fixes dropped (for ``reason``, or for any reason), in input order."""
        mask = self.reasons != "" if reason is None else self.reasons == reason
        return self.input.take(mask)


@dataclass(frozen=True)
class Gap:
    """A stretch between two consecutive cleaned fixes longer than the gap threshold."""

    start_s: float
    """Time of the fix before the gap (s from the first cleaned fix)."""
    end_s: float
    """Time of the fix after the gap (s from the first cleaned fix)."""
    distance_nm: float
    """Straight-line distance bridged (NM)."""

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    @property
    def implied_speed_kn(self) -> float:
        """Mean speed across the gap (kn)."""
        return self.distance_nm * METRES_PER_NM / max(self.duration_s, 1e-9) / KNOT_M_S

    def describe(self) -> str:
        return (
            f"{self.duration_s / 60:.1f} min without fixes from t={self.start_s / 60:.1f} min "
            f"({self.distance_nm:.2f} NM bridged at {self.implied_speed_kn:.1f} kn)"
        )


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
            "start_utc": _iso(self.window_s[0]),
            "end_utc": _iso(self.window_s[1]),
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


# ------------------------------------------------------------ several vessels at once
@dataclass(frozen=True)
class VesselStatic:
    """What AIS says about a vessel besides its positions (type 5, 19, 24 messages or CSV columns)."""

    mmsi: int
    name: str = ""
    ais_type: int | None = None
    """AIS ship type id 0-99; None when not given (or 0, 'not available')."""
    length_m: float | None = None
    """Length overall (m): to_bow + to_stern; None when not given."""


@dataclass(frozen=True)
class AisFleet:
    """Every vessel of an AIS file: all position fixes (not yet cleaned) and the vessels' static data."""

    path: Path
    format: AisFormat
    fixes: AisFixes
    statics: dict[int, VesselStatic]
    skipped: dict[str, int] = field(default_factory=dict)
    message_types: dict[int, int] = field(default_factory=dict)

    @property
    def mmsis(self) -> list[int]:
        """The vessels' MMSIs in order of first appearance (0: rows with no MMSI)."""
        return list(dict.fromkeys(int(m) for m in self.fixes.mmsi))

    def vessel(self, mmsi: int) -> AisFixes:
        """The fixes of one vessel, in file order."""
        return self.fixes.take(self.fixes.mmsi == int(mmsi))


AisReader = Callable[[Path, int | None], AisRead]
"""Reads an AIS file and keeps the vessel ``mmsi`` (None: the file's only one), e.g. ``io.ais.read_ais``."""


# ------------------------------------------------------------------ small helpers
def _iso(unix_s: float) -> str:
    try:
        return datetime.fromtimestamp(unix_s, tz=UTC).isoformat().replace("+00:00", "Z")
    except (ValueError, OverflowError, OSError):
        return f"{unix_s} s"


def ais_file_error(path: Path, problem: str) -> MuteError:
    """The one-line error about the AIS file ``path``."""
    return MuteError(f"AIS file {path}: {problem}")


# ------------------------------------------------------------------------ cleaning
def _on_land(env: Environment, fixes: AisFixes, tolerance_m: float) -> NDArray[np.bool_]:
    """Fixes on the grid with no sea cell within ``tolerance_m`` (m); off-grid fixes are not flagged."""
    xy = fixes.xy_m
    x, y = xy[:, 0], xy[:, 1]
    on_grid = np.isfinite(env.depth_xy(x, y))
    wet = np.asarray(env.is_water_xy(x, y), dtype=bool)
    if tolerance_m > 0:
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)):
            scale = tolerance_m / math.hypot(dx, dy)
            wet |= np.asarray(env.is_water_xy(x + dx * scale, y + dy * scale), dtype=bool)
    return on_grid & ~wet


def _speed_outliers(
    t: NDArray[np.float64], xy: NDArray[np.float64], max_speed_kn: float
) -> NDArray[np.bool_]:
    """Mask of time-sorted fixes whose implied speed to their kept neighbours exceeds ``max_speed_kn``.

    Repeatedly drops the worst *spike* (a fix both reached and left faster than
    the limit; an end fix whose only segment is too fast while the next one is
    fine). A too-fast segment that is no spike (e.g. two jumped fixes in a row)
    loses its later fix, then spike removal resumes.
    """
    n = t.shape[0]
    bad = np.zeros(n, dtype=bool)
    while True:
        idx = np.flatnonzero(~bad)
        if idx.size < 3:
            return bad
        dist = segment_lengths_m(xy[idx])
        v = dist / np.maximum(np.diff(t[idx]), 1e-9) / KNOT_M_S
        fast = v > max_speed_kn
        if not fast.any():
            return bad
        score = np.zeros(idx.size)
        score[1:-1] = np.where(fast[:-1] & fast[1:], np.minimum(v[:-1], v[1:]), 0.0)
        if fast[0] and not fast[1]:
            score[0] = v[0]
        if fast[-1] and not fast[-2]:
            score[-1] = v[-1]
        if score.max() > 0:
            bad[idx[int(np.argmax(score))]] = True
        else:
            bad[idx[int(np.flatnonzero(fast)[0]) + 1]] = True


def clean_track(
    fixes: AisFixes,
    env: Environment | None = None,
    max_speed_kn: float = DEFAULT_MAX_SPEED_KN,
    duplicate_window_s: float = DEFAULT_DUPLICATE_WINDOW_S,
    land_tolerance_m: float = DEFAULT_LAND_TOLERANCE_M,
) -> Cleaning:
    """Sort by time and drop bad fixes, each with one reason (see :data:`DROP_REASONS`).

    ``max_speed_kn`` (kn) is the implied speed above which a position jump is
    an outlier; ``duplicate_window_s`` (s) the time within which a second fix
    is a duplicate of the previous kept one; with ``env``, a fix with no sea
    within ``land_tolerance_m`` (m, one 200 m grid cell by default) is on land.
    """
    n = len(fixes)
    reasons = np.full(n, "", dtype="<U16")
    t, lat, lon = fixes.time_s, fixes.lat_deg, fixes.lon_deg
    with np.errstate(invalid="ignore"):
        reasons[~((t >= EARLIEST_TIME_S) & (t <= LATEST_TIME_S))] = "no_time"
    not_available = (lat == LAT_NOT_AVAILABLE_DEG) | (lon == LON_NOT_AVAILABLE_DEG)
    reasons[not_available & (reasons == "")] = "not_available"
    with np.errstate(invalid="ignore"):
        out = ~np.isfinite(lat) | ~np.isfinite(lon) | (np.abs(lat) > 90) | (np.abs(lon) > 180)
    out |= (lat == 0) & (lon == 0)
    reasons[out & (reasons == "")] = "out_of_range"

    order = np.flatnonzero(reasons == "")
    order = order[np.argsort(t[order], kind="stable")]
    kept: list[int] = []
    last = -np.inf
    for i in order:
        if t[i] - last <= duplicate_window_s:
            reasons[i] = "duplicate"
        else:
            kept.append(int(i))
            last = t[i]
    order = np.asarray(kept, dtype=np.int64)

    if env is not None and order.size:
        land = _on_land(env, fixes.take(order), land_tolerance_m)
        reasons[order[land]] = "on_land"
        order = order[~land]
    if order.size >= 3:
        jumps = _speed_outliers(t[order], fixes.take(order).xy_m, max_speed_kn)
        reasons[order[jumps]] = "speed_outlier"
        order = order[~jumps]
    return Cleaning(track=fixes.take(order), reasons=reasons, input=fixes, land_checked=env is not None)


def find_gaps(track: AisFixes, gap_s: float = DEFAULT_GAP_S) -> tuple[Gap, ...]:
    """Intervals between consecutive (time-sorted) fixes longer than ``gap_s`` (s)."""
    if len(track) < 2:
        return ()
    dt = np.diff(track.time_s)
    dist = segment_lengths_m(track.xy_m)
    t0 = track.time_s[0]
    return tuple(
        Gap(float(track.time_s[k] - t0), float(track.time_s[k + 1] - t0), float(dist[k]) / METRES_PER_NM)
        for k in np.flatnonzero(dt > gap_s)
    )


# ---------------------------------------------------------------------- resampling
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
        raise MuteError(f"AIS window is empty: start {_iso(t0)} is not before end {_iso(t1)}")
    if t0 < t[0] - 1e-6 or t1 > t[-1] + 1e-6:
        raise MuteError(
            f"AIS window {_iso(t0)} -> {_iso(t1)} is outside the track ({_iso(t[0])} -> {_iso(t[-1])})"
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
        notes={"start_utc": _iso(t0), "end_utc": _iso(t1)},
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
