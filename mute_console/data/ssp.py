"""Sound-speed profiles from the three DFO IOS CTD casts, and their average.

Sound speed per cast comes from ``ssp/ssp_profiles.csv`` (TEOS-10
``gsw.sound_speed`` of the casts' temperature and practical salinity); the cast
metadata (station, time, position, water depth) is parsed from the IOS header
of each ``ssp/<cast>.ctd``.

The *average profile* (what the paper used) is built on a common depth grid
(``dz_m``, from 0 m):

* above a cast's shallowest sample its shallowest value is held (mixed layer);
* below a cast's deepest sample it follows the mean *shape* of the casts that
  go deeper (its last value plus the change of their mean), so casts that stop
  early do not make the average jump;
* the arithmetic mean of the extended casts is taken at every depth;
* below the deepest sample of any cast (251 m) down to the requested maximum
  (the grid's deepest cell) the average continues with the gradient fitted to
  its deepest 20 m, clipped to [0, 0.017] 1/s (0.017 m/s per m is about the
  pressure term of isothermal, isohaline sea water).
"""

from __future__ import annotations

import csv
import logging
import re
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.errors import MuteError
from mute_console.paths import data_file

log = logging.getLogger(__name__)

SSP_CSV = "ssp/ssp_profiles.csv"
CAST_FILES: tuple[str, ...] = ("2023-025-0046.ctd", "2015-018-0008.ctd", "2017-64-0027.ctd")
"""The three casts: Boundary Pass 2023, Juan de Fuca mouth 2015, eastern Juan de Fuca 2017."""

MAX_DEEP_GRADIENT_S = 0.017
"""Upper clip (1/s = m/s per m) of the gradient used below the deepest sample."""
DEEP_FIT_SPAN_M = 20.0
"""Depth span (m) at the bottom of the averaged data used to fit that gradient."""


@dataclass(frozen=True)
class SoundSpeedProfile:
    """Sound speed (m/s) against depth (m, positive down, ascending)."""

    name: str
    depth_m: NDArray[np.float64]
    speed_m_s: NDArray[np.float64]
    lat: float = float("nan")
    lon: float = float("nan")
    time_utc: datetime | None = None
    station: str = ""
    water_depth_m: float = float("nan")
    extra: dict[str, str] = field(default_factory=dict)

    def at(self, depth_m: ArrayLike) -> NDArray[np.float64]:
        """Sound speed (m/s) at depth(s) (m), linear; end values held outside the sampled range."""
        return np.interp(np.asarray(depth_m, dtype=float), self.depth_m, self.speed_m_s)

    @property
    def max_depth_m(self) -> float:
        """Deepest sample (m)."""
        return float(self.depth_m[-1])

    @property
    def min_depth_m(self) -> float:
        """Shallowest sample (m)."""
        return float(self.depth_m[0])

    def as_table(self) -> NDArray[np.float64]:
        """(n, 2) array of [depth m, speed m/s] rows (the form acoustic models take)."""
        return np.column_stack([self.depth_m, self.speed_m_s])


@dataclass(frozen=True)
class SoundSpeedData:
    """The per-cast profiles and the average profile."""

    casts: tuple[SoundSpeedProfile, ...]
    average: SoundSpeedProfile

    def summary(self) -> dict[str, object]:
        """Min/max speed (m/s), depth ranges (m) and cast names, for ``mute env info``."""
        allc = np.concatenate([c.speed_m_s for c in self.casts])
        return {
            "casts": [
                {
                    "name": c.name,
                    "station": c.station,
                    "lat": c.lat,
                    "lon": c.lon,
                    "time_utc": c.time_utc.isoformat() if c.time_utc else None,
                    "depth_range_m": [c.min_depth_m, c.max_depth_m],
                    "speed_range_m_s": [float(c.speed_m_s.min()), float(c.speed_m_s.max())],
                }
                for c in self.casts
            ],
            "cast_speed_range_m_s": [float(allc.min()), float(allc.max())],
            "average_depth_range_m": [self.average.min_depth_m, self.average.max_depth_m],
            "average_speed_range_m_s": [
                float(self.average.speed_m_s.min()),
                float(self.average.speed_m_s.max()),
            ],
            "data_max_depth_m": max(c.max_depth_m for c in self.casts),
        }


# ----------------------------------------------------------------- parsing
_DM = re.compile(r"^\s*(\d+)\s+([\d.]+)\s*([NSEW])")


def _dm(text: str) -> float:
    m = _DM.match(text)
    if not m:
        raise ValueError(f"bad deg-min value {text!r}")
    v = float(m.group(1)) + float(m.group(2)) / 60.0
    return -v if m.group(3) in "SW" else v


def parse_ios_header(path: Path) -> dict[str, str]:
    """Key/value pairs of an IOS-format header (``*SECTION`` blocks of ``KEY : value`` lines)."""
    out: dict[str, str] = {}
    section = ""
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError as exc:
        raise MuteError(f"cannot read CTD file {path}: {exc}") from exc
    for line in lines:
        if line.startswith("*END OF HEADER"):
            break
        if line.startswith("*"):
            section = line[1:].strip()
            continue
        if ":" in line and not line.lstrip().startswith(("!", "$")):
            key, _, value = line.partition(":")
            value = value.split("!")[0].strip()
            out[f"{section}/{key.strip()}"] = value
    return out


def _cast_metadata(path: Path) -> dict[str, object]:
    h = parse_ios_header(path)
    meta: dict[str, object] = {"extra": {k: v for k, v in h.items() if k.startswith(("LOCATION/", "ADMIN"))}}
    try:
        meta["lat"] = _dm(h["LOCATION/LATITUDE"])
        meta["lon"] = _dm(h["LOCATION/LONGITUDE"])
    except (KeyError, ValueError) as exc:
        raise MuteError(f"CTD file {path.name}: no usable LATITUDE/LONGITUDE in the IOS header") from exc
    meta["station"] = h.get("LOCATION/STATION", "")
    try:
        meta["water_depth_m"] = float(h.get("LOCATION/WATER DEPTH", "nan"))
    except ValueError:
        meta["water_depth_m"] = float("nan")
    t = h.get("FILE/START TIME", "")
    m = re.search(r"(\d{4}/\d{2}/\d{2})\s+(\d{2}:\d{2}:\d{2})", t)
    meta["time_utc"] = (
        datetime.strptime(" ".join(m.groups()), "%Y/%m/%d %H:%M:%S").replace(tzinfo=UTC) if m else None
    )
    return meta


def _read_csv(path: Path) -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]:
    rows: dict[str, list[tuple[float, float]]] = {}
    try:
        with path.open(newline="") as fh:
            for r in csv.DictReader(fh):
                try:
                    depth, speed = float(r["depth_m"]), float(r["sound_speed_m_s"])
                except (KeyError, TypeError, ValueError):
                    continue
                if np.isfinite(depth) and np.isfinite(speed) and depth >= 0 and 1300.0 < speed < 1700.0:
                    rows.setdefault(r["cast"], []).append((depth, speed))
    except OSError as exc:
        raise MuteError(f"cannot read sound-speed file {path}: {exc}") from exc
    out = {}
    for name, pairs in rows.items():
        a = np.asarray(pairs)
        z, inv = np.unique(a[:, 0], return_inverse=True)  # sorted; duplicate depths averaged
        c = np.bincount(inv, weights=a[:, 1]) / np.bincount(inv)
        out[name] = (z, c)
    return out


def load_casts() -> tuple[SoundSpeedProfile, ...]:
    """The three casts as profiles (sound speed from the CSV, metadata from the IOS headers)."""
    table = _read_csv(data_file(SSP_CSV, "sound-speed profiles of the CTD casts"))
    casts = []
    for name in CAST_FILES:
        meta = _cast_metadata(data_file(f"ssp/{name}", "DFO IOS CTD cast (sound-speed profile metadata)"))
        if name not in table or table[name][0].size < 2:
            raise MuteError(f"{SSP_CSV} has no profile for cast {name}")
        z, c = table[name]
        casts.append(SoundSpeedProfile(name=name, depth_m=z, speed_m_s=c, **meta))  # type: ignore[arg-type]
    return tuple(casts)


# ----------------------------------------------------------------- average
def average_profile(
    casts: tuple[SoundSpeedProfile, ...] | list[SoundSpeedProfile],
    max_depth_m: float | None = None,
    dz_m: float = 1.0,
) -> SoundSpeedProfile:
    """Average of the casts on a common depth grid from 0 m, extended to ``max_depth_m`` (see module doc)."""
    if not casts:
        raise MuteError("no sound-speed casts to average")
    data_max = max(c.max_depth_m for c in casts)
    top = max(float(max_depth_m or 0.0), data_max)
    z = np.arange(0.0, np.ceil(top / dz_m) * dz_m + 0.5 * dz_m, dz_m)
    zd = z[z <= data_max]
    raw = np.full((len(casts), zd.size), np.nan)
    for k, c in enumerate(casts):
        inside = zd <= c.max_depth_m
        raw[k, inside] = c.at(zd[inside])  # np.interp holds the top value above the first sample
    ext = raw.copy()
    # Extend short casts with the mean change of the (already extended) casts that go deeper.
    order = sorted(range(len(casts)), key=lambda k: casts[k].max_depth_m, reverse=True)
    for k in order:
        i_last = int(np.flatnonzero(np.isfinite(raw[k]))[-1])
        deeper = [j for j in range(len(casts)) if casts[j].max_depth_m > casts[k].max_depth_m]
        if not deeper or i_last == zd.size - 1:
            continue
        ref = np.nanmean(ext[deeper][:, i_last:], axis=0)
        ext[k, i_last:] = ext[k, i_last] + (ref - ref[0])
    mean = np.nanmean(ext, axis=0)
    if z.size > zd.size:
        fit = zd >= data_max - DEEP_FIT_SPAN_M
        grad = float(np.polyfit(zd[fit], mean[fit], 1)[0]) if fit.sum() >= 2 else 0.0
        grad = float(np.clip(grad, 0.0, MAX_DEEP_GRADIENT_S))
        tail = mean[-1] + grad * (z[zd.size :] - zd[-1])
        speed = np.concatenate([mean, tail])
    else:
        speed = mean
    return SoundSpeedProfile(
        name="average",
        depth_m=z,
        speed_m_s=speed,
        lat=float(np.mean([c.lat for c in casts])),
        lon=float(np.mean([c.lon for c in casts])),
        station="average of " + ", ".join(c.name for c in casts),
    )


def load_sound_speed(max_depth_m: float | None = None, dz_m: float = 1.0) -> SoundSpeedData:
    """Casts and their average, extended to ``max_depth_m`` (m; e.g. the grid's deepest cell)."""
    casts = load_casts()
    return SoundSpeedData(casts=casts, average=average_profile(casts, max_depth_m, dz_m))
