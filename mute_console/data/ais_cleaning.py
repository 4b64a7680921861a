"""Cleaning an AIS track: drop bad fixes, each with one reason, and find the gaps between fixes.

Cleaning (:func:`clean_track`, every dropped fix gets one reason)
-----------------------------------------------------------------
``no_time`` (no/unreadable time, or outside 1980-2100), ``not_available``
(lat 91 or lon 181, the AIS default), ``out_of_range`` (outside +-90/+-180 deg, non-numeric, or 0,0),
``duplicate`` (within ``duplicate_window_s`` of the previous kept fix: the same
report heard twice), ``on_land`` (with an environment: no sea within
``land_tolerance_m``), ``speed_outlier`` (implied speed to both neighbours above
``max_speed_kn``: a position jump).

Gaps (:func:`find_gaps`): stretches between consecutive cleaned fixes longer
than ``gap_s`` (s).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from mute_console.data.ais_fixes import AisFixes
from mute_console.data.geo import KNOT_M_S, METRES_PER_NM, segment_lengths_m

if TYPE_CHECKING:
    from mute_console.data.environment import Environment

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
