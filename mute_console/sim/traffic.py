"""Other vessels seen on AIS and their noise at the whales: the twin's "traffic" received-level term.

:class:`TrafficAgent` keeps the last report of every other vessel
(:class:`~mute_console.sim.state.VesselReport`, from a live AIS feed) and
dead-reckons each one along its course over ground at its speed over ground
between reports. A vessel with no position report for ``stale_s`` (s of
simulated time) leaves the scene; what its static messages said (name, type,
length: sent every few minutes only) is kept for when it comes back.

Source levels come from the source-level model interface
(:func:`~mute_console.acoustics.source_levels.get_model`, JOMOPANS-ECHO by
default) at the vessel's speed over ground, with the JE class from its AIS ship
type through the paper's appendix table (cargo types 70 and 75-79 split by the
speed over ground, standing in for the service speed; passenger 60-69 by
length) and the length from the static message's bow + stern. Without a ship
type the class is "other", without a length the JE reference length (91.44 m);
``notes`` says so. Vessels slower than :data:`MIN_UNDERWAY_KN` have no level.

:class:`TrafficMeter` sums every vessel's received power at each whale (band
SL - TL through the twin's TL field, plus the scenario's weighting) and
accumulates each whale's traffic SEL. Whether the whales' levels and J_s include
it is the simulation's choice (``traffic_in_objective``, off by default): the
planner never forecasts other ships, so the objective is the own ship's noise.

Units: positions UTM 10N m, lat/lon deg, times s, speeds kn, levels dB re 1 uPa
(source dB re 1 uPa m), SEL dB re 1 uPa^2 h.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from pyproj import Geod

from mute_console.acoustics.bands import BandSet, power_sum_db
from mute_console.acoustics.source_levels import DEFAULT_MODEL, M_PER_FT, Ship, get_model
from mute_console.acoustics.source_levels.ais_classes import je_class_for_ais_type
from mute_console.acoustics.source_levels.jomopans_echo import REFERENCE_LENGTH_FT
from mute_console.acoustics.tl_field import TransmissionLossField
from mute_console.acoustics.weighting import weighting_db
from mute_console.data.geo import KNOT_M_S, latlon_to_utm
from mute_console.errors import MuteError
from mute_console.sim.meter import energy_to_sel_db
from mute_console.sim.state import TrafficVessel, VesselReport

STALE_S = 600.0
"""A vessel with no position report for this long (simulated s) leaves the scene."""
MIN_UNDERWAY_KN = 1.0
"""Vessels slower than this (kn) have no source level (the model is for ships underway)."""
DEFAULT_LENGTH_M = REFERENCE_LENGTH_FT * M_PER_FT
"""Length (m) when AIS gives none: the JE reference length (length term 0 dB)."""
MAX_VESSELS = 500
"""Most vessels kept at once; the stalest are dropped beyond it."""


@lru_cache(maxsize=1)
def _geod() -> Geod:
    return Geod(ellps="WGS84")


@dataclass(frozen=True)
class _Track:
    """What AIS said last about one vessel."""

    mmsi: int
    name: str = ""
    ais_type: int | None = None
    length_m: float | None = None
    t_s: float | None = None
    lat: float = math.nan
    lon: float = math.nan
    sog_kn: float = 0.0
    cog_deg: float = 0.0


def vessel_class(
    ais_type: int | None, length_m: float | None, sog_kn: float
) -> tuple[str, float, tuple[str, ...]]:
    """(JE class, length m, notes) of a vessel from its AIS type, length (m) and speed (kn)."""
    notes: list[str] = []
    length = length_m if length_m is not None and length_m > 0 else DEFAULT_LENGTH_M
    if length_m is None:
        notes.append(f"no length on AIS: {DEFAULT_LENGTH_M:.2f} m (the JE reference length)")
    if ais_type is None:
        notes.append("no AIS ship type: JE class 'other'")
        return "other", float(length), tuple(notes)
    try:
        je = je_class_for_ais_type(ais_type, length_m=length, speed_kn=sog_kn)
    except MuteError as exc:
        notes.append(f"{exc}: JE class 'other'")
        je = "other"
    return je, float(length), tuple(notes)


class TrafficAgent:
    """Every other vessel of the AIS feed (see the module doc); band levels in ``bands``."""

    def __init__(
        self, bands: BandSet, *, source_model: str = DEFAULT_MODEL, stale_s: float = STALE_S
    ) -> None:
        if not stale_s > 0:
            raise MuteError("stale_s must be > 0 s")
        self.bands = bands
        self.model = get_model(source_model)
        self.stale_s = float(stale_s)
        self._tracks: dict[int, _Track] = {}
        self.reports = 0
        """Reports taken (position and static)."""
        self.seen: set[int] = set()
        """MMSIs that ever had a position."""
        self._levels: dict[tuple[str, float, float], NDArray[np.float64]] = {}

    def apply(self, report: VesselReport, now_s: float) -> None:
        """Take one AIS report at simulation time ``now_s`` (s; ``report.t_s`` if set and earlier)."""
        mmsi = int(report.mmsi)
        old = self._tracks.get(mmsi, _Track(mmsi))
        changes: dict[str, object] = {}
        if report.name:
            changes["name"] = report.name
        if report.ais_type is not None:
            changes["ais_type"] = int(report.ais_type)
        if report.length_m is not None and report.length_m > 0:
            changes["length_m"] = float(report.length_m)
        if report.has_position:
            lat, lon = float(report.lat), float(report.lon)  # type: ignore[arg-type]
            if not (math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 180):
                raise MuteError(f"AIS position of {mmsi} must be finite degrees, got ({lat!r}, {lon!r})")
            t = now_s if report.t_s is None else min(float(report.t_s), now_s)
            sog = report.sog_kn if report.sog_kn is not None else 0.0
            cog = report.cog_deg if report.cog_deg is not None else report.heading_deg
            changes.update(t_s=t, lat=lat, lon=lon, sog_kn=max(float(sog), 0.0),
                           cog_deg=float(cog if cog is not None else old.cog_deg) % 360.0)  # fmt: skip
            self.seen.add(mmsi)
        self._tracks[mmsi] = replace(old, **changes)  # type: ignore[arg-type]
        self.reports += 1
        if len(self._tracks) > MAX_VESSELS:
            stalest = min(self._tracks.values(), key=lambda k: -math.inf if k.t_s is None else k.t_s)
            del self._tracks[stalest.mmsi]

    def source_band_db(self, je: str, length_m: float, sog_kn: float) -> NDArray[np.float64]:
        """Band source levels (dB re 1 uPa m) of a vessel; NaN below :data:`MIN_UNDERWAY_KN`."""
        if sog_kn < MIN_UNDERWAY_KN:
            return np.full(len(self.bands), np.nan)
        key = (je, round(length_m, 1), round(sog_kn, 1))
        hit = self._levels.get(key)
        if hit is None:
            ship = Ship.validated(ship_class=je, speed_kn=key[2], length_m=key[1])
            hit = np.asarray(self.model.band_levels_db(ship, self.bands), dtype=float)
            hit.setflags(write=False)
            if len(self._levels) > 4096:
                self._levels.clear()
            self._levels[key] = hit
        return hit

    def vessels(self, t_s: float) -> tuple[TrafficVessel, ...]:
        """Every vessel with a position at most ``stale_s`` old, dead-reckoned to ``t_s`` (s)."""
        for mmsi in [m for m, k in self._tracks.items() if k.t_s is not None and t_s - k.t_s > self.stale_s]:
            self._tracks[mmsi] = replace(self._tracks[mmsi], t_s=None)  # static data kept
        out: list[TrafficVessel] = []
        for k in self._tracks.values():
            if k.t_s is None:
                continue
            dist = k.sog_kn * KNOT_M_S * max(t_s - k.t_s, 0.0)
            lat, lon = k.lat, k.lon
            if dist > 0.0:
                lon, lat, _ = _geod().fwd(k.lon, k.lat, k.cog_deg, dist)
            x, y = latlon_to_utm(lat, lon)
            je, length, notes = vessel_class(k.ais_type, k.length_m, k.sog_kn)
            band = self.source_band_db(je, length, k.sog_kn)
            level = float(power_sum_db(band, axis=-1)) if np.isfinite(band).all() else math.nan
            out.append(TrafficVessel(
                mmsi=k.mmsi, name=k.name, ais_type=k.ais_type, length_m=length, je_class=je, t_s=float(t_s),
                x_m=float(x), y_m=float(y), lat=float(lat), lon=float(lon), sog_kn=k.sog_kn,
                cog_deg=k.cog_deg, source_level_db=level, last_report_s=float(k.t_s), notes=notes,
            ))  # fmt: skip
        return tuple(out)


@dataclass(frozen=True)
class TrafficExposure:
    """What the whales receive from all other vessels during one step."""

    received_band_db: NDArray[np.float64]
    """(n_whale, n_band) (dB re 1 uPa); -inf with no vessel underway."""
    received_db: NDArray[np.float64]
    """(n_whale,) (dB re 1 uPa)."""
    energy: NDArray[np.float64]
    """This step's traffic sound exposure (n_whale,) (uPa^2 s)."""
    cumulative_sel_db: NDArray[np.float64]
    """Traffic SEL since departure (n_whale,) (dB re 1 uPa^2 h)."""


class TrafficMeter:
    """Per-whale traffic exposure through ``field`` (whales tracked by id)."""

    def __init__(self, agent: TrafficAgent, field: TransmissionLossField, weighting: str = "none") -> None:
        self.agent = agent
        self.field = field
        self.weighting_band_db = weighting_db(weighting, field.bands.centre_hz)
        self._energy: dict[str, float] = {}

    def measure(
        self,
        dt_s: float,
        vessels: Sequence[TrafficVessel],
        ids: Sequence[str],
        whale_xy_m: NDArray[np.float64],
        whale_depth_m: NDArray[np.float64],
    ) -> TrafficExposure:
        """One step standing for ``dt_s`` (s) with ``vessels`` where they are now."""
        n_w, n_b = len(ids), len(self.field.bands)
        band = np.full((n_w, n_b), -np.inf)
        loud = [v for v in vessels if math.isfinite(v.source_level_db)]
        if loud and n_w:
            sl = np.stack([self.agent.source_band_db(v.je_class, v.length_m, v.sog_kn) for v in loud])
            src = np.array([[v.x_m, v.y_m] for v in loud], dtype=float)  # (n_v, 2)
            wxy = np.asarray(whale_xy_m, dtype=float).reshape(-1, 1, 2)
            wz = np.asarray(whale_depth_m, dtype=float).reshape(-1, 1)
            tl = self.field.tl_db(src[None, :, :], wxy, wz)  # (n_w, n_v, n_b)
            nl = sl[None, :, :] - tl + self.weighting_band_db
            band = power_sum_db(nl, axis=1)
        broadband = power_sum_db(band, axis=-1) if n_w else np.zeros(0)
        with np.errstate(over="ignore"):
            energy = 10.0 ** (np.asarray(broadband, dtype=float) / 10.0) * float(dt_s)
        total = np.empty(n_w)
        for i, wid in enumerate(ids):
            self._energy[wid] = self._energy.get(wid, 0.0) + float(energy[i])
            total[i] = self._energy[wid]
        return TrafficExposure(band, np.asarray(broadband, float), energy, energy_to_sel_db(total))

    def energy(self, whale_id: str) -> float:
        """Traffic sound exposure of ``whale_id`` so far (uPa^2 s)."""
        return self._energy.get(whale_id, 0.0)

    def sel_db(self) -> dict[str, float]:
        """Traffic SEL so far per whale id (dB re 1 uPa^2 h)."""
        return {k: float(energy_to_sel_db(np.array(v))) for k, v in self._energy.items()}
