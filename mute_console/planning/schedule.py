"""The planned voyage as a bridge schedule: one row per waypoint with position, leg, speed and ETA.

Waypoints are the route's vertices (where the course changes) and the points
where the planned speed changes (speed orders), in order along the route, so
the speed is constant between consecutive waypoints. Row ``i`` describes the
waypoint and the leg that ends at it (the convention of ECDIS route tables and
of RTZ ``leg`` elements): the leg's geodesic distance (NM, WGS84), its initial
true course (deg), the speed on it (kn) and the ETA at the waypoint (UTC). The
first row is the departure (no leg).

Cumulative exposure share: the share of the whales' sound exposure the voyage
has given them by the time the ship passes the waypoint, the mean over whales
of each whale's cumulative energy over its total (so each whale counts as in
J_s; whales that never hear the ship are left out). 0 at departure, 1 at
arrival.

Departure time: ``voyage.departure_utc`` of the scenario when given, else the
time the schedule is made (UTC, to the minute); ``departure_source`` says which.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import asdict, dataclass
from datetime import UTC, datetime, timedelta
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from pyproj import Geod

from mute_console.data.geo import utm_to_latlon
from mute_console.voyage import KN_M_S, NM_M

if TYPE_CHECKING:
    from mute_console.planning.exposure import Exposure
    from mute_console.planning.plan import Plan
    from mute_console.scenario import Scenario
    from mute_console.voyage import Voyage

MERGE_M = 1.0
"""A speed change within this distance (m) of a route vertex is the same waypoint."""
SIMPLIFY_M = 25.0
"""Route vertices that move the track by less than this (m) are dropped (Douglas-Peucker), so a
densely sampled lane centreline becomes a few turning points; speed orders are always kept."""
COLUMNS: tuple[str, ...] = (
    "waypoint",
    "name",
    "kind",
    "lat",
    "lon",
    "leg_distance_nm",
    "course_deg",
    "speed_kn",
    "eta_utc",
    "elapsed_h",
    "cumulative_exposure_share",
)
_GEOD = Geod(ellps="WGS84")


@dataclass(frozen=True)
class ScheduleRow:
    """One waypoint and the leg that ends at it."""

    waypoint: int
    """0 = departure."""
    name: str
    kind: str
    """``departure``, ``turn`` (route vertex), ``speed`` (speed order), ``turn+speed`` or ``arrival``."""
    lat: float
    """deg N (WGS84)."""
    lon: float
    """deg E (negative west)."""
    leg_distance_nm: float
    """Geodesic length of the leg ending here (NM); 0 at departure."""
    course_deg: float | None
    """Initial true course of that leg (deg); None at departure."""
    speed_kn: float | None
    """Planned speed on that leg (kn); None at departure."""
    eta_utc: str
    """ISO 8601, UTC, to the second."""
    elapsed_h: float
    """Time since departure (h)."""
    cumulative_exposure_share: float
    """Share of the whales' exposure given by this waypoint (0-1), see the module doc."""


@dataclass(frozen=True)
class Schedule:
    """The per-waypoint schedule of one planned voyage."""

    scenario: str
    departure_utc: datetime
    departure_source: str
    """``scenario`` (``voyage.departure_utc``) or ``now`` (the time the schedule was made)."""
    rows: tuple[ScheduleRow, ...]
    label: str = "optimal"

    @property
    def arrival_utc(self) -> datetime:
        return self.departure_utc + timedelta(hours=self.rows[-1].elapsed_h)

    def times_utc(self) -> list[datetime]:
        """ETA of each waypoint (UTC, aware), full precision."""
        return [self.departure_utc + timedelta(hours=r.elapsed_h) for r in self.rows]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: departure, arrival and the rows."""
        return {
            "scenario": self.scenario,
            "voyage": self.label,
            "departure_utc": _iso(self.departure_utc),
            "departure_source": self.departure_source,
            "arrival_utc": _iso(self.arrival_utc),
            "columns": list(COLUMNS),
            "units": {
                "lat": "deg N",
                "lon": "deg E",
                "leg_distance_nm": "NM",
                "course_deg": "deg true",
                "speed_kn": "kn",
                "eta_utc": "UTC",
                "elapsed_h": "h",
                "cumulative_exposure_share": "0-1",
            },
            "rows": [asdict(r) for r in self.rows],
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2) + "\n"

    def to_csv(self) -> str:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(COLUMNS), lineterminator="\n")
        writer.writeheader()
        for r in self.rows:
            row = asdict(r)
            writer.writerow({k: "" if row[k] is None else row[k] for k in COLUMNS})
        return buf.getvalue()

    def markdown(self, max_rows: int = 60) -> str:
        """A compact table for the console (every row when there are at most ``max_rows``)."""
        head = "| WP | lat | lon | NM | crs | kn | UTC | exp. |\n|---|---|---|---|---|---|---|---|"
        rows = self.rows if len(self.rows) <= max_rows else (*self.rows[: max_rows - 1], self.rows[-1])
        lines = [head]
        for r in rows:
            course = "" if r.course_deg is None else f"{r.course_deg:03.0f}"
            speed = "" if r.speed_kn is None else f"{r.speed_kn:.1f}"
            lines.append(
                f"| {r.name} | {_dm(r.lat, 'NS')} | {_dm(r.lon, 'EW')} | {r.leg_distance_nm:.2f} | {course} "
                f"| {speed} | {r.eta_utc[11:16]} "
                f"| {r.cumulative_exposure_share * 100:.0f} % |"
            )
        if len(rows) < len(self.rows):
            lines.insert(-1, f"| ... {len(self.rows) - len(rows)} more ... |||||||| ")
        return "\n".join(lines)


def _iso(t: datetime) -> str:
    return t.astimezone(UTC).isoformat(timespec="seconds").replace("+00:00", "Z")


def _dm(value: float, hemispheres: str) -> str:
    h = hemispheres[0] if value >= 0 else hemispheres[1]
    a = abs(value)
    d = int(a)
    return f"{d}°{(a - d) * 60:05.2f}′{h}"


def departure_time(scenario: Scenario, now: datetime | None = None) -> tuple[datetime, str]:
    """The voyage's departure (UTC) and where it came from: the scenario, else now (to the minute)."""
    given = scenario.voyage.departure_utc
    if given is not None:
        return given.astimezone(UTC), "scenario"
    t = (now or datetime.now(UTC)).astimezone(UTC)
    return t.replace(second=0, microsecond=0), "now"


def _exposure_share(
    exposure: Exposure | None, t_s: NDArray[np.float64], t_end_s: float
) -> NDArray[np.float64]:
    """Mean over whales of cumulative energy / total at times ``t_s`` (s from departure), (k,)."""
    if exposure is None or exposure.cumulative_sel_db.size == 0:
        return np.zeros_like(t_s)
    energy = 10.0 ** (np.asarray(exposure.cumulative_sel_db, float) / 10.0)  # (W, m), uPa^2 h
    energy = np.where(np.isfinite(energy), energy, 0.0)
    total = energy[:, -1]
    heard = total > 0
    if not heard.any():
        return np.zeros_like(t_s)
    times = np.r_[0.0, np.asarray(exposure.times_s, float), t_end_s]
    shares = []
    for e, tot in zip(energy[heard], total[heard], strict=True):
        curve = np.r_[0.0, e / tot, 1.0]
        shares.append(np.interp(t_s, times, np.maximum.accumulate(curve)))
    return np.clip(np.mean(shares, axis=0), 0.0, 1.0)


def build_schedule(
    voyage: Voyage,
    route_xy_m: NDArray[np.float64],
    departure_utc: datetime,
    *,
    exposure: Exposure | None = None,
    scenario_name: str = "",
    departure_source: str = "scenario",
    label: str = "optimal",
    speed_tol_kn: float = 1e-6,
    simplify_m: float = SIMPLIFY_M,
) -> Schedule:
    """The schedule of ``voyage`` (legs along the polyline ``route_xy_m``, UTM m) leaving at
    ``departure_utc`` (see the module doc)."""
    from mute_console.planning.speed.problem import Route

    route = Route.from_xy(route_xy_m)
    v = np.asarray(voyage.speeds_kn, float)
    dt = np.diff(voyage.times_s)
    s_leg = np.r_[0.0, np.cumsum(v * KN_M_S * dt)]  # along-route distance at leg boundaries (m)
    length = min(route.length_m, float(s_leg[-1]))
    turns = route.cumulative_m[_kept_vertices(route.xy_m, simplify_m)][1:-1]
    changes = s_leg[1:-1][np.abs(np.diff(v)) > speed_tol_kn]
    points: list[tuple[float, str]] = [(0.0, "departure")]
    merged = sorted([(float(s), "turn") for s in turns] + [(float(s), "speed") for s in changes])
    for s_m, kind in merged:
        if s_m <= MERGE_M or s_m >= length - MERGE_M:
            continue
        if abs(s_m - points[-1][0]) <= MERGE_M and points[-1][1] != "departure":
            if kind not in points[-1][1]:
                points[-1] = (points[-1][0], "turn+speed")
            continue
        points.append((s_m, kind))
    points.append((length, "arrival"))
    s = np.array([p[0] for p in points])
    t = np.interp(s, s_leg, voyage.times_s - voyage.times_s[0])  # constant speed per leg: time is linear
    xy = route.point_at(s)
    lat, lon = utm_to_latlon(xy[:, 0], xy[:, 1])
    share = _exposure_share(exposure, t, float(voyage.times_s[-1] - voyage.times_s[0]))
    rows: list[ScheduleRow] = []
    for i, (_, kind) in enumerate(points):
        if i == 0:
            course, dist, speed = None, 0.0, None
        else:
            az, _, d = _GEOD.inv(lon[i - 1], lat[i - 1], lon[i], lat[i])
            course, dist = float(az) % 360.0, float(d) / NM_M
            mid = 0.5 * (s[i - 1] + s[i])
            leg = int(np.clip(np.searchsorted(s_leg, mid, side="right") - 1, 0, v.size - 1))
            speed = round(float(v[leg]), 6)
        name = "DEP" if i == 0 else ("ARR" if kind == "arrival" else f"WP{i:02d}")
        rows.append(
            ScheduleRow(
                waypoint=i,
                name=name,
                kind=kind,
                lat=round(float(lat[i]), 7),
                lon=round(float(lon[i]), 7),
                leg_distance_nm=round(dist, 4),
                course_deg=None if course is None else round(course, 2),
                speed_kn=speed,
                eta_utc=_iso(departure_utc + timedelta(seconds=float(t[i]))),
                elapsed_h=float(t[i]) / 3600.0,
                cumulative_exposure_share=round(float(share[i]), 6),
            )
        )
    return Schedule(scenario_name, departure_utc.astimezone(UTC), departure_source, tuple(rows), label)


def _kept_vertices(xy: NDArray[np.float64], tolerance_m: float) -> NDArray[np.intp]:
    """Indices of the vertices of polyline ``xy`` (m) that Douglas-Peucker keeps at ``tolerance_m``."""
    if tolerance_m <= 0 or xy.shape[0] <= 2:
        return np.arange(xy.shape[0])
    keep = np.zeros(xy.shape[0], dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, xy.shape[0] - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        p, q = xy[a], xy[b]
        d = q - p
        n = float(np.hypot(*d))
        pts = xy[a + 1 : b] - p
        dist = np.abs(pts[:, 0] * d[1] - pts[:, 1] * d[0]) / n if n > 0 else np.hypot(pts[:, 0], pts[:, 1])
        k = int(np.argmax(dist))
        if dist[k] > tolerance_m:
            keep[a + 1 + k] = True
            stack += [(a, a + 1 + k), (a + 1 + k, b)]
    return np.flatnonzero(keep)


def schedule_for_plan(plan: Plan, now: datetime | None = None) -> Schedule:
    """The optimal voyage of ``plan`` as a schedule (departure: the scenario's, else now)."""
    departure, source = departure_time(plan.scenario, now)
    return build_schedule(
        plan.optimal,
        plan.route.waypoints_xy_m,
        departure,
        exposure=plan.optimal_exposure,
        scenario_name=plan.scenario.name,
        departure_source=source,
    )
