"""The ECHO program's voluntary seasonal slowdown in Haro Strait and Boundary Pass, for synthetic baselines.

The Vancouver Fraser Port Authority's ECHO (Enhancing Cetacean Habitat and
Observation) program asks large commercial ships to slow down through Haro
Strait and Boundary Pass while the Southern Resident killer whales are there.
Real deep-sea traffic in the paper's study area sails this way, so a synthetic
baseline can too: inside the slowdown zones the ship is capped at its class's
target speed (kn, speed through water; our voyages have no currents, so it is
applied to speed over ground) and makes up the time elsewhere to keep its ETA.

Published seasons and targets (:data:`PUBLISHED_SEASONS`; only what we could
find and cite; years not listed were not found):

====  =======================  ====================  ============================  ===========================
year  season                   zone                  target, container/vehicle      target, bulker/tanker/
                                                     carrier/cruise                 general cargo/government
====  =======================  ====================  ============================  ===========================
2017  Aug 7 - Oct 6 (trial)    Haro Strait, 16 NM    11 kn (all piloted ships)      11 kn
2018  Jul 12 - Sep 15 (a)      Haro Strait           15 kn                          12.5 kn (also WA ferries)
2020  Jul 1 - Oct 1 (a)        Haro St. + Bdy Pass   14.5 kn                        11.5 kn (also ferries)
2021  Jun 1 - Nov 30 (b)       Haro St. + Bdy Pass   14.5 kn                        11 kn
2023  Jun 1 - Nov 30           Haro St. + Bdy Pass   14.5 kn                        11 kn
2025  Jun 1 - Nov 30 (b)       Haro St. + Bdy Pass   14.5 kn                        11 kn (c)
====  =======================  ====================  ============================  ===========================

(a) may be extended to Oct 31 while whales remain; (b) the window: the slowdown
starts once the whales are confirmed in the area; (c) the 2025 notices give "11
or 14.5 knots based on vessel type"; the class split is taken as in 2021-2023.
2019, 2022 and 2024 seasons and targets were not found; give ``season`` and
``target_speeds_kn`` to use them.

Sources: Joy et al. (2019), "Potential benefits of vessel slowdowns on endangered
Southern Resident killer whales", Front. Mar. Sci. 6:344 (2017 trial); Green
Marine news "ECHO Program's 2018 slowdown initiative" (2018); Chamber of
Shipping (shippingmatters.ca) and Green Marine, May-July 2020 (2020); Green
Marine "ECHO Program relaunches vessel slowdown ..." (2021); Canadian Coast
Guard NAVWARN NW-P-0694-23 and the port authority's "2023 Haro Strait and
Boundary Pass voluntary ship slowdown" page (2023); the port authority's 2025
ECHO initiatives page and Green Marine "The ECHO Program launches its ninth
season" (2025).

Zones (:data:`DEFAULT_ZONES`). NW-P-0694-23 puts the slowdown "between the
vessel traffic separation scheme at the south end of Haro Strait, and the
vessel traffic separation scheme at the north end of Boundary Pass", with speed
transition zones at both approaches (south: from buoy VH at the Victoria pilot
station to Sea Bird Point, Discovery Island; north: from north of Boat Pass,
Saturna Island, to Rosenfeld Rock). Its south boundary points are 48 deg 24.999' N
123 deg 12.703' W and 48 deg 24.974' N 123 deg 09.718' W; the rest of its polygon was
not in the text we found. Our two polygons therefore run from that south line to
Turn Point (Haro Strait) and from Turn Point to the south edge of the Strait of
Georgia precautionary area "GS" (33 CFR 167.1332(a), the north end of the
Boundary Pass scheme) (Boundary Pass). Ships enter them through a
``transition_nm`` speed ramp on either side.

Participation: ``participation`` p in [0, 1] is the share of ships that take
part. The zone speed is the fleet mean p * target + (1 - p) * v_free, where
v_free is the cruise speed the ship would sail without the slowdown: the mean
speed of the fleet, not its mean exposure. p = 1 (default): this ship takes part.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, date, datetime
from typing import Annotated, Literal

import numpy as np
import shapely
from numpy.typing import NDArray
from pydantic import AwareDatetime, BaseModel, ConfigDict, Field, field_validator, model_validator

from mute_console.data.geo import lonlat_to_utm
from mute_console.voyage import NM_M

DepartureUtc = Annotated[
    AwareDatetime, Field(description="departure time, ISO 8601 with a UTC offset, e.g. 2023-07-15T08:00:00Z")
]
"""Scenario field ``voyage.departure_utc``: when the voyage starts (decides the ECHO season)."""

FAST_CLASSES: tuple[str, ...] = ("container", "vehicle_carrier", "cruise")
"""JE classes ECHO asks for the higher target ("vehicle carriers, cruise ships and container vessels")."""
SLOW_CLASSES: tuple[str, ...] = ("bulker", "tanker", "government", "other")
"""JE classes ECHO asks for the lower target: bulkers, tankers, government vessels, and general cargo,
which the JE classes have no id for; the paper's ships (JE "other") are general cargo ships."""


@dataclass(frozen=True)
class PublishedSeason:
    """One year's published slowdown: season (dates, inclusive), zones and target speeds per JE class."""

    year: int
    start: tuple[int, int]
    """(month, day) the slowdown started or could start."""
    end: tuple[int, int]
    """(month, day) the slowdown ended or was announced to end."""
    targets_kn: dict[str, float]
    """Target speed through water (kn) by JE class; classes not listed have no target."""
    zones: tuple[str, ...]
    """Names of the :data:`DEFAULT_ZONES` in force."""
    source: str
    note: str = ""

    def in_season(self, day: date) -> bool:
        """True when ``day`` falls within this season (its year, start and end inclusive)."""
        return day.year == self.year and self.start <= (day.month, day.day) <= self.end


def _targets(fast: float, slow: float, *extra_slow: str) -> dict[str, float]:
    out = dict.fromkeys(FAST_CLASSES, fast)
    out.update(dict.fromkeys((*SLOW_CLASSES, *extra_slow), slow))
    return out


BOTH_ZONES = ("Haro Strait", "Boundary Pass")

PUBLISHED_SEASONS: dict[int, PublishedSeason] = {
    s.year: s
    for s in (
        PublishedSeason(
            2017, (8, 7), (10, 6), _targets(11.0, 11.0), ("Haro Strait",),
            "Joy et al. 2019, Front. Mar. Sci. 6:344",
            "trial: piloted ships asked for 11 kn through 16 NM of Haro Strait lanes",
        ),
        PublishedSeason(
            2018, (7, 12), (9, 15), _targets(15.0, 12.5, "passenger"), ("Haro Strait",),
            "Green Marine, ECHO Program's 2018 slowdown initiative",
            "Haro Strait only; could be extended to Oct 31; 12.5 kn also for Washington State ferries",
        ),
        PublishedSeason(
            2020, (7, 1), (10, 1), _targets(14.5, 11.5, "passenger"), BOTH_ZONES,
            "Chamber of Shipping, ECHO Program voluntary slowdown ... now in effect (2020)",
            "started on SRKW presence July 1; could be extended to Oct 31; 11.5 kn also for ferries",
        ),
        PublishedSeason(
            2021, (6, 1), (11, 30), _targets(14.5, 11.0), BOTH_ZONES,
            "Green Marine, ECHO Program relaunches vessel slowdown (2021)",
            "window: 'as early as June 1' to 'up to November 30'",
        ),
        PublishedSeason(
            2023, (6, 1), (11, 30), _targets(14.5, 11.0), BOTH_ZONES,
            "CCG NAVWARN NW-P-0694-23; port authority, 2023 Haro Strait and Boundary Pass slowdown",
        ),
        PublishedSeason(
            2025, (6, 1), (11, 30), _targets(14.5, 11.0), BOTH_ZONES,
            "port authority, ECHO Program's 2025 voluntary slowdowns; Green Marine, ninth season",
            "window; notices give '11 or 14.5 knots based on vessel type' (class split as 2021-2023)",
        ),
    )
}  # fmt: skip
"""The seasons we found published, by year (see the module docstring for the sources)."""

DEFAULT_YEAR = 2023
"""Targets used when a scenario gives neither ``year`` nor a departure date: the latest season
whose per-class targets we found stated in full."""


class SlowdownZone(BaseModel):
    """One slowdown polygon (WGS84 degrees, lon negative west)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: Annotated[str, Field(min_length=1, max_length=100)]
    polygon: list[tuple[float, float]] = Field(description="[[lat, lon], ...] corners (deg), at least 3")

    @field_validator("polygon")
    @classmethod
    def _valid_polygon(cls, value: list[tuple[float, float]]) -> list[tuple[float, float]]:
        if len(value) < 3:
            raise ValueError("needs at least 3 [lat, lon] corners")
        for lat, lon in value:
            if not (-90 <= lat <= 90 and -180 <= lon <= 180):
                raise ValueError(f"corner [{lat}, {lon}] is not a [lat, lon] in degrees")
        if not shapely.Polygon([(lon, lat) for lat, lon in value]).is_valid:
            raise ValueError("corners do not make a simple polygon (edges cross)")
        return value

    def polygon_xy(self) -> shapely.Polygon:
        """The polygon in UTM 10N (m)."""
        lat = np.array([p[0] for p in self.polygon])
        lon = np.array([p[1] for p in self.polygon])
        x, y = lonlat_to_utm(lon, lat)
        return shapely.Polygon(np.column_stack([x, y]))


_SOUTH_LINE = ((48.41665, -123.30), (48.41665, -123.21172), (48.41623, -123.16197), (48.4160, -123.05))
"""Haro Strait south limit: NW-P-0694-23's Pt 1 (48 deg 24.999' N 123 deg 12.703' W) and Pt 2
(48 deg 24.974' N 123 deg 09.718' W), extended across the strait."""
_TURN_POINT_LINE = ((48.6440, -123.1190), (48.6885, -123.2370), (48.7330, -123.3550))
"""Haro Strait / Boundary Pass split: a line through Turn Point light, Stuart Island (48.6885 N
123.2370 W), across the bisector of the lane's turn there (bearing 120/300 deg)."""
_GS_SOUTH_EDGE = ((48.7850, -122.9300), (48.79633, -122.98533), (48.80317, -123.01400), (48.8250, -123.0650))
"""North limit: the south edge of precautionary area GS, 33 CFR 167.1332(a) (48 deg 47.78' N
122 deg 59.12' W, 48 deg 48.19' N 123 deg 00.84' W), extended across Boundary Pass."""

DEFAULT_ZONES: tuple[SlowdownZone, ...] = (
    SlowdownZone(name="Haro Strait", polygon=[*_SOUTH_LINE, *_TURN_POINT_LINE]),
    SlowdownZone(name="Boundary Pass", polygon=[*_TURN_POINT_LINE[::-1], *_GS_SOUTH_EDGE]),
)
"""The slowdown zones as described above (corners in [lat, lon] deg)."""


class EchoSlowdown(BaseModel):
    """Scenario option ``baseline.echo_slowdown``: the ECHO slowdown on a synthetic baseline.

    ``mode``: ``auto`` (default) applies it when ``voyage.departure_utc`` falls in the season;
    ``on`` always; ``off`` never. ``year`` picks the published targets (default: the departure
    year, else :data:`DEFAULT_YEAR`); ``season`` (["MM-DD", "MM-DD"]), ``target_speeds_kn``
    (JE class -> kn) and ``zones`` replace the year's values.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    mode: Literal["auto", "on", "off"] = "auto"
    year: Annotated[int | None, Field(ge=2017, le=2100, description="season whose targets apply")] = None
    participation: Annotated[float, Field(ge=0, le=1, description="share of ships taking part (-)")] = 1.0
    season: tuple[str, str] | None = Field(None, description='["MM-DD", "MM-DD"], inclusive')
    target_speeds_kn: dict[str, Annotated[float, Field(gt=0, lt=40)]] | None = Field(
        None, description="target speed through water (kn) by JE class"
    )
    zones: list[SlowdownZone] | None = Field(None, description="slowdown polygons (default: DEFAULT_ZONES)")
    transition_nm: Annotated[float, Field(ge=0, le=20, description="speed ramp either side (NM)")] = 2.0

    @field_validator("mode", mode="before")
    @classmethod
    def _yaml_booleans(cls, value: object) -> object:
        """YAML 1.1 reads a bare ``on``/``off`` as a boolean: take it as the mode it spells."""
        if isinstance(value, bool):
            return "on" if value else "off"
        return value

    @field_validator("season")
    @classmethod
    def _valid_season(cls, value: tuple[str, str] | None) -> tuple[str, str] | None:
        if value is None:
            return value
        start, end = (_month_day(v) for v in value)
        if start > end:
            raise ValueError(f"season start {value[0]} is after its end {value[1]}")
        return value

    @field_validator("target_speeds_kn")
    @classmethod
    def _known_classes(cls, value: dict[str, float] | None) -> dict[str, float] | None:
        if value is None:
            return value
        from mute_console.acoustics.source_levels import JE_CLASS_NAMES

        unknown = [k for k in value if k not in JE_CLASS_NAMES]
        if unknown:
            raise ValueError(f"unknown ship class {unknown[0]!r}; choose from {', '.join(JE_CLASS_NAMES)}")
        return value

    @model_validator(mode="after")
    def _zones_named_once(self) -> EchoSlowdown:
        names = [z.name for z in self.zones or ()]
        if len(set(names)) != len(names):
            raise ValueError("zones: each zone needs its own name")
        return self


def _month_day(text: str) -> tuple[int, int]:
    try:
        month, day = (int(p) for p in str(text).split("-"))
        date(2024, month, day)  # a leap year: 02-29 is a valid season bound
    except ValueError:
        raise ValueError(f"season bound {text!r} is not a MM-DD date") from None
    return month, day


@dataclass(frozen=True)
class SlowdownDecision:
    """Whether the slowdown applies to one voyage, what it asks of the ship, and why."""

    applied: bool
    reason: str
    """One line saying why it is (not) applied."""
    year: int | None = None
    target_kn: float | None = None
    """Target speed for the ship's class (kn); None when the class has none."""
    zones: tuple[SlowdownZone, ...] = ()
    participation: float = 1.0
    transition_nm: float = 2.0
    source: str = ""

    def to_json(self) -> dict[str, object]:
        return {
            "applied": self.applied,
            "reason": self.reason,
            "year": self.year,
            "target_kn": self.target_kn,
            "zones": [z.name for z in self.zones],
            "participation": self.participation,
            "source": self.source,
        }


def decide(
    settings: EchoSlowdown, je_class: str, departure_utc: datetime | None, synthetic: bool = True
) -> SlowdownDecision:
    """Whether and how the slowdown applies to a ship of ``je_class`` leaving at ``departure_utc``."""
    if settings.mode == "off":
        return SlowdownDecision(False, "off (baseline.echo_slowdown.mode: off)")
    if not synthetic:
        return SlowdownDecision(False, "not applied: an AIS baseline is the voyage the ship sailed")
    if settings.participation == 0:
        return SlowdownDecision(False, "not applied: baseline.echo_slowdown.participation is 0")
    day = departure_utc.astimezone(UTC).date() if departure_utc is not None else None
    year = settings.year or (day.year if day is not None else DEFAULT_YEAR)
    published = PUBLISHED_SEASONS.get(year)
    targets = settings.target_speeds_kn or (published.targets_kn if published else None)
    if targets is None:
        known = ", ".join(map(str, PUBLISHED_SEASONS))
        return SlowdownDecision(
            False,
            f"not applied: no published {year} targets (known: {known}); give "
            "baseline.echo_slowdown.target_speeds_kn and season",
            year,
        )
    if settings.mode == "auto":
        if day is None:
            return SlowdownDecision(False, "not applied: voyage.departure_utc not given (mode auto)", year)
        if settings.season is not None:
            lo, hi = (_month_day(v) for v in settings.season)
            in_season, span = (
                lo <= (day.month, day.day) <= hi,
                f"{settings.season[0]} to {settings.season[1]}",
            )
        elif published is not None:
            in_season = published.in_season(day)
            (m0, d0), (m1, d1) = published.start, published.end
            span = f"{m0:02d}-{d0:02d} to {m1:02d}-{d1:02d}"
        else:
            return SlowdownDecision(
                False, f"not applied: no published {year} season; give baseline.echo_slowdown.season", year
            )
        if not in_season:
            return SlowdownDecision(
                False, f"not applied: {day.isoformat()} is outside the {year} season ({span})", year
            )
    target = targets.get(je_class)
    if target is None:
        return SlowdownDecision(
            False, f"not applied: ECHO {year} sets no target for class {je_class!r}", year
        )
    if settings.zones is not None:
        zones = tuple(settings.zones)
    else:
        wanted = published.zones if published else BOTH_ZONES
        zones = tuple(z for z in DEFAULT_ZONES if z.name in wanted)
    how = "on (mode on)" if settings.mode == "on" else f"on: {day} is in the {year} season"
    return SlowdownDecision(
        True,
        f"{how}; {target:g} kn for class {je_class} in {' + '.join(z.name for z in zones)}, "
        f"participation {settings.participation:.0%}",
        year,
        float(target),
        zones,
        float(settings.participation),
        float(settings.transition_nm),
        published.source if published and settings.target_speeds_kn is None else "scenario",
    )


def zone_intervals_nm(
    track_xy_m: NDArray[np.float64], zones: Sequence[SlowdownZone]
) -> list[tuple[str, float, float]]:
    """(zone name, start NM, end NM) of every stretch of the polyline ``track_xy_m`` (m) inside a zone."""
    line = shapely.LineString(track_xy_m)
    out: list[tuple[str, float, float]] = []
    for zone in zones:
        inside = line.intersection(zone.polygon_xy())
        parts = getattr(inside, "geoms", [inside])
        for part in parts:
            if part.is_empty or part.geom_type != "LineString" or part.length <= 0:
                continue
            coords = np.asarray(part.coords)
            ends = np.asarray(shapely.line_locate_point(line, shapely.points(coords[[0, -1]]))) / NM_M
            out.append((zone.name, float(min(ends)), float(max(ends))))
    return sorted(out, key=lambda z: z[1])
