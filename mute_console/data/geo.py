"""Coordinate reference systems, distance constants and polyline lengths.

All planar work (grids, lanes, distances) is done in UTM zone 10N (EPSG:32610,
WGS84 datum), in metres. Geographic positions are WGS84 degrees, longitude
negative west. The 33 CFR 167 coordinates are NAD83; NAD83 and WGS84 differ by
about 1 m here, which is ignored.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pyproj import Transformer

WGS84_EPSG = 4326
UTM10N_EPSG = 32610
UTM10N_CRS = "EPSG:32610"
"""The planar CRS of every grid and geometry in metres: WGS84 / UTM zone 10N."""

METRES_PER_NM = 1852.0
"""One international nautical mile (m)."""

KNOT_M_S = METRES_PER_NM / 3600.0
"""One knot (m/s)."""


def segment_lengths_m(xy_m: ArrayLike) -> NDArray[np.float64]:
    """Lengths (m) of the segments of a polyline ``xy_m`` (n, 2) (UTM m), shape (n - 1,)."""
    d = np.diff(np.asarray(xy_m, dtype=float), axis=0)
    return np.hypot(d[:, 0], d[:, 1])


def polyline_length_m(xy_m: ArrayLike) -> float:
    """Length (m) of a polyline ``xy_m`` (n, 2) (UTM m): the sum of its segment lengths."""
    return float(np.sum(segment_lengths_m(xy_m)))


def cumulative_length_m(xy_m: ArrayLike) -> NDArray[np.float64]:
    """Along-line distance (m) of every vertex of a polyline ``xy_m`` (n, 2) (UTM m), from 0, shape (n,)."""
    return np.concatenate([[0.0], np.cumsum(segment_lengths_m(xy_m))])


def nm_to_m(nm: ArrayLike) -> NDArray[np.float64] | float:
    """Nautical miles to metres."""
    out = np.asarray(nm, dtype=float) * METRES_PER_NM
    return float(out) if out.ndim == 0 else out


def m_to_nm(m: ArrayLike) -> NDArray[np.float64] | float:
    """Metres to nautical miles."""
    out = np.asarray(m, dtype=float) / METRES_PER_NM
    return float(out) if out.ndim == 0 else out


@lru_cache(maxsize=1)
def _to_utm() -> Transformer:
    return Transformer.from_crs(WGS84_EPSG, UTM10N_EPSG, always_xy=True)


@lru_cache(maxsize=1)
def _to_ll() -> Transformer:
    return Transformer.from_crs(UTM10N_EPSG, WGS84_EPSG, always_xy=True)


def lonlat_to_utm(lon: ArrayLike, lat: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """WGS84 longitude/latitude (deg, east positive) to UTM 10N easting/northing (m); vectorised."""
    lon_a = np.asarray(lon, dtype=float)
    lat_a = np.asarray(lat, dtype=float)
    x, y = _to_utm().transform(lon_a, lat_a)
    return np.asarray(x, dtype=float), np.asarray(y, dtype=float)


def utm_to_lonlat(x: ArrayLike, y: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """UTM 10N easting/northing (m) to WGS84 longitude/latitude (deg); vectorised."""
    x_a = np.asarray(x, dtype=float)
    y_a = np.asarray(y, dtype=float)
    lon, lat = _to_ll().transform(x_a, y_a)
    return np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)


def latlon_to_utm(lat: ArrayLike, lon: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Same as :func:`lonlat_to_utm` with latitude first (deg N, deg E) -> (x, y) in m."""
    return lonlat_to_utm(lon, lat)


def utm_to_latlon(x: ArrayLike, y: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """UTM 10N (m) to (lat, lon) in deg, latitude first."""
    lon, lat = utm_to_lonlat(x, y)
    return lat, lon


def dm_to_deg(deg: float, minutes: float, hemisphere: str) -> float:
    """Degrees + decimal minutes to signed decimal degrees (``hemisphere`` one of N, S, E, W)."""
    value = abs(deg) + minutes / 60.0
    return -value if hemisphere.upper() in ("S", "W") else value
