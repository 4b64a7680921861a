"""The outbound lane centreline: a route line in UTM 10N with along-track helpers (m, NM, deg)."""

from __future__ import annotations

from functools import cached_property

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import LineString

from mute_console.data.geo import METRES_PER_NM, cumulative_length_m, utm_to_lonlat


class Centreline:
    """A route line in UTM 10N metres with along-track helpers (distances in m or NM)."""

    def __init__(self, coords: ArrayLike) -> None:
        xy = np.asarray(coords, dtype=float)
        keep = np.concatenate([[True], np.any(np.abs(np.diff(xy, axis=0)) > 1e-6, axis=1)])
        self.xy: NDArray[np.float64] = xy[keep]
        self.s: NDArray[np.float64] = cumulative_length_m(self.xy)
        """Cumulative along-track distance (m) of each vertex."""

    @cached_property
    def line(self) -> LineString:
        """The centreline as a shapely LineString (UTM m)."""
        return LineString(self.xy)

    @property
    def length_m(self) -> float:
        """Total length (m)."""
        return float(self.s[-1])

    @property
    def length_nm(self) -> float:
        """Total length (NM)."""
        return self.length_m / METRES_PER_NM

    @property
    def start_xy(self) -> tuple[float, float]:
        """First point (m)."""
        return (float(self.xy[0, 0]), float(self.xy[0, 1]))

    @property
    def end_xy(self) -> tuple[float, float]:
        """Last point (m)."""
        return (float(self.xy[-1, 0]), float(self.xy[-1, 1]))

    def point_at(self, distance_m: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """UTM (x, y) (m) at along-track distance(s) (m), clipped to [0, length]."""
        d = np.clip(np.asarray(distance_m, dtype=float), 0.0, self.length_m)
        return np.interp(d, self.s, self.xy[:, 0]), np.interp(d, self.s, self.xy[:, 1])

    def point_at_nm(self, distance_nm: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """UTM (x, y) (m) at along-track distance(s) in NM."""
        return self.point_at(np.asarray(distance_nm, dtype=float) * METRES_PER_NM)

    def latlon_at(self, distance_m: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lat, lon) (deg) at along-track distance(s) (m)."""
        x, y = self.point_at(distance_m)
        lon, lat = utm_to_lonlat(x, y)
        return lat, lon

    def heading_at(self, distance_m: ArrayLike) -> NDArray[np.float64]:
        """Course over ground (deg true, clockwise from grid north) at along-track distance(s) (m)."""
        d = np.clip(np.asarray(distance_m, dtype=float), 0.0, self.length_m)
        k = np.clip(np.searchsorted(self.s, d, side="right") - 1, 0, len(self.s) - 2)
        dx, dy = np.diff(self.xy, axis=0)[k].T
        return np.mod(np.degrees(np.arctan2(dx, dy)), 360.0)

    def distance_along(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Along-track distance (m) of the closest centreline point to UTM point(s) (m)."""
        pts = shapely.points(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return np.asarray(shapely.line_locate_point(self.line, pts), dtype=float)

    def distance_along_nm(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Along-track distance (NM) of the closest centreline point to UTM point(s) (m)."""
        return self.distance_along(x, y) / METRES_PER_NM

    def cross_track_m(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Unsigned distance (m) from UTM point(s) to the centreline."""
        pts = shapely.points(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return np.asarray(shapely.distance(self.line, pts), dtype=float)

    def sample(self, step_m: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Points every ``step_m`` (m) including both ends: (x, y, along-track s) in m."""
        n = max(int(np.ceil(self.length_m / step_m)), 1)
        s = np.linspace(0.0, self.length_m, n + 1)
        x, y = self.point_at(s)
        return x, y, s

    def to_latlon(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Vertex latitudes and longitudes (deg)."""
        lon, lat = utm_to_lonlat(self.xy[:, 0], self.xy[:, 1])
        return lat, lon
