"""The real environment in one object: bathymetry, coastline, lanes, sound speed, SRKW sightings.

:func:`load_environment` builds (first run, ~10 s) or reads from the cache
(well under a second) everything once per process and returns the same
:class:`Environment` for the same settings, data and cache folders.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Polygon

from mute_console.data.bathymetry import (
    DEFAULT_GRID,
    BathymetryGrid,
    GridSettings,
    grid_cache_key,
    load_grid,
)
from mute_console.data.coastline import Coastline, load_coastline
from mute_console.data.geo import METRES_PER_NM, UTM10N_CRS, lonlat_to_utm
from mute_console.data.lanes import DEFAULT_LANES, Centreline, LaneSettings, ShippingLanes, load_lanes
from mute_console.data.sightings import Sightings, load_sightings
from mute_console.data.ssp import SoundSpeedData, SoundSpeedProfile, load_sound_speed
from mute_console.errors import MuteError
from mute_console.paths import cache_dir, data_dir

log = logging.getLogger(__name__)

PAPER_WHALE_M1: tuple[float, float] = (48.646343, -123.313054)
"""(lat, lon) in deg of the single fixed whale of the paper's M1 cases (Haro Strait, off Sidney)."""


@dataclass(frozen=True)
class EnvironmentSettings:
    """Settings of the derived products (grid, lane completion)."""

    grid: GridSettings = DEFAULT_GRID
    lanes: LaneSettings = DEFAULT_LANES


DEFAULT_ENVIRONMENT = EnvironmentSettings()


@dataclass
class Environment:
    """Everything the planners and acoustic models need about the real Salish Sea."""

    grid: BathymetryGrid
    coastline: Coastline
    lanes: ShippingLanes
    sound_speed: SoundSpeedData
    sightings: Sightings
    settings: EnvironmentSettings
    grid_key: str
    timings_s: dict[str, float] = field(default_factory=dict)

    # ---------------------------------------------------------- shortcuts
    @property
    def centreline(self) -> Centreline:
        """Outbound lane centreline (UTM m), Port of Vancouver -> western end of the JdF scheme."""
        return self.lanes.centreline

    @property
    def corridor(self) -> Polygon:
        """Lane corridor polygon (UTM m)."""
        return self.lanes.corridor

    @property
    def route_corridor(self) -> Polygon:
        """Where an outbound ship may be routed (UTM m): corridor minus separation zones, inbound lanes."""
        return self.lanes.outbound_corridor

    @property
    def ssp(self) -> SoundSpeedProfile:
        """The average sound-speed profile (the paper's choice), 0 m to the grid's deepest cell."""
        return self.sound_speed.average

    def ssp_named(self, name: str) -> SoundSpeedProfile:
        """``"average"`` or one cast by file name (as in a scenario's ``environment.ssp``)."""
        if name == "average":
            return self.sound_speed.average
        for cast in self.sound_speed.casts:
            if name in (cast.name, cast.name.removesuffix(".ctd")):
                return cast
        names = ", ".join(["average", *(c.name for c in self.sound_speed.casts)])
        raise MuteError(f"unknown sound-speed profile {name!r}; choose one of {names}")

    def depth_ll(self, lat: ArrayLike, lon: ArrayLike) -> NDArray[np.float64]:
        """Bilinear depth (m) at point(s) in deg N / deg E (0 on land, NaN off-grid)."""
        return self.grid.depth_ll(lat, lon)

    def depth_xy(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Bilinear depth (m) at UTM 10N point(s) (m)."""
        return self.grid.depth_xy(x, y)

    def is_water_ll(self, lat: ArrayLike, lon: ArrayLike) -> NDArray[np.bool_]:
        """Sea (not land, not lake) at point(s) in deg N / deg E."""
        return self.grid.is_water_ll(lat, lon)

    def is_water_xy(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.bool_]:
        """Sea at UTM 10N point(s) (m)."""
        return self.grid.is_water_xy(x, y)

    def navigable_ll(
        self, lat: ArrayLike, lon: ArrayLike, draft_m: float, under_keel_clearance_m: float = 0.0
    ) -> NDArray[np.bool_]:
        """Sea and depth >= draft + clearance (m) at point(s) in deg N / deg E."""
        return self.grid.navigable_ll(lat, lon, draft_m, under_keel_clearance_m)

    def navigable_xy(
        self, x: ArrayLike, y: ArrayLike, draft_m: float, under_keel_clearance_m: float = 0.0
    ) -> NDArray[np.bool_]:
        """Sea and depth >= draft + clearance (m) at UTM 10N point(s) (m)."""
        return self.grid.navigable_xy(x, y, draft_m, under_keel_clearance_m)

    # --------------------------------------------------------------- info
    def info(self) -> dict[str, Any]:
        """Summary for ``mute env info`` (extent, spacing, CRS, depths, lanes, sightings, SSP)."""
        g = self.grid
        lon0, lon1, lat0, lat1 = g.extent_ll
        x0, x1, y0, y1 = g.extent_xy
        cl = self.centreline
        slat, slon = cl.latlon_at(0.0)
        elat, elon = cl.latlon_at(cl.length_m)
        return {
            "data_dir": str(data_dir()),
            "grid": {
                "crs": UTM10N_CRS,
                "shape_ny_nx": list(g.shape),
                "spacing_m": g.spacing_m,
                "extent_utm_m": {"xmin": x0, "xmax": x1, "ymin": y0, "ymax": y1},
                "extent_lonlat_deg": {"lon_min": lon0, "lon_max": lon1, "lat_min": lat0, "lat_max": lat1},
                "requested_box_deg": {
                    "lat_min": g.settings.lat_min,
                    "lat_max": g.settings.lat_max,
                    "lon_min": g.settings.lon_min,
                    "lon_max": g.settings.lon_max,
                },
                "depth_range_m": [g.min_depth_m, g.max_depth_m],
                "sea_fraction": float((~g.land).mean()),
                "depth_source_fractions": g.source_fractions(),
                "cache_file": str(g.cache_path) if g.cache_path else None,
                "loaded_from_cache": g.loaded_from_cache,
                "build_seconds": g.build_seconds,
            },
            "lanes": {
                "centreline_length_nm": cl.length_nm,
                "start": {"lat": float(slat), "lon": float(slon), "name": self.lanes.settings.berth_name},
                "end": {"lat": float(elat), "lon": float(elon)},
                "corridor_area_km2": self.corridor.area / 1e6,
                "corridor_parts": len(getattr(self.corridor, "geoms", [self.corridor])),
                "completed_fraction": self.lanes.completed_fraction,
                "legs": [
                    {
                        "name": leg.name,
                        "start_nm": leg.start_m / METRES_PER_NM,
                        "end_nm": leg.end_m / METRES_PER_NM,
                        "completed": leg.completed,
                    }
                    for leg in self.lanes.legs
                ],
                "n_pieces": len(self.lanes.pieces),
            },
            "sightings": {
                "points_kept": self.sightings.n_points,
                "encounters_kept": self.sightings.n_encounters,
                "counts": self.sightings.counts,
            },
            "ssp": self.sound_speed.summary(),
            "timings_s": self.timings_s,
        }


_CACHE: dict[tuple[EnvironmentSettings, str, str], Environment] = {}


def clear_environment_cache() -> None:
    """Forget the in-process environments (the files in the cache folder stay)."""
    _CACHE.clear()


def load_environment(
    settings: EnvironmentSettings = DEFAULT_ENVIRONMENT, rebuild: bool = False
) -> Environment:
    """The environment for ``settings``: built or read from the cache, once per process."""
    key = (settings, str(data_dir()), str(Path(cache_dir()).resolve()))
    if not rebuild and key in _CACHE:
        return _CACHE[key]
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    coast = load_coastline()
    timings["coastline"] = time.perf_counter() - t0
    t = time.perf_counter()
    gkey = grid_cache_key(settings.grid)
    grid = load_grid(settings.grid, rebuild=rebuild)
    timings["grid"] = time.perf_counter() - t
    t = time.perf_counter()
    lanes = load_lanes(grid, coast, gkey, settings.lanes, rebuild=rebuild)
    timings["lanes"] = time.perf_counter() - t
    t = time.perf_counter()
    ssp = load_sound_speed(max_depth_m=grid.max_depth_m)
    timings["ssp"] = time.perf_counter() - t
    t = time.perf_counter()
    sightings = load_sightings(grid)
    timings["sightings"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    log.info("environment ready in %.2f s", timings["total"])
    env = Environment(grid, coast, lanes, ssp, sightings, settings, gkey, timings)
    _CACHE[key] = env
    return env


def point_xy(lat: float, lon: float) -> tuple[float, float]:
    """UTM 10N (x, y) in m of one point given in deg N / deg E."""
    x, y = lonlat_to_utm(lon, lat)
    return float(x), float(y)
