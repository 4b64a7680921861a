"""Where a whale may be and how it may move: sea on the grid, outside every GSHHG land polygon.

A position is *valid* when the bathymetry grid says sea there, the bilinear
seabed depth is at least ``min_seabed_m`` and the point lies outside every
GSHHG land polygon (the polygons also catch islets smaller than a grid cell).
A *move* (straight segment between two positions) is valid when both ends are
valid, intermediate points every ``check_spacing_m`` are sea on the grid and
deep enough, and the segment touches no land polygon. Tracks built only from
valid moves never cross land.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage
from shapely.geometry import MultiPolygon

from mute_console.data.bathymetry import BathymetryGrid
from mute_console.data.environment import Environment

DEFAULT_MIN_SEABED_M = 5.0
"""Shallowest seabed (m) a whale swims over; shallower water counts as coast (grid sea cells are >= 4 m)."""

MAX_CHECK_POINTS = 64
"""Cap on intermediate grid checks per move (longer moves are checked more coarsely)."""


@dataclass
class Habitat:
    """Validity of whale positions and moves (UTM 10N m) on the grid and against the land polygons."""

    grid: BathymetryGrid
    land: MultiPolygon
    """Land polygons in UTM m (prepared for fast predicates)."""
    min_seabed_m: float = DEFAULT_MIN_SEABED_M
    check_spacing_m: float = 50.0
    """Spacing (m) of the intermediate grid checks along a move."""
    _normal: tuple[NDArray[np.float64], NDArray[np.float64]] | None = field(
        default=None, init=False, repr=False
    )

    @classmethod
    def from_environment(cls, env: Environment, min_seabed_m: float = DEFAULT_MIN_SEABED_M) -> Habitat:
        """Habitat of the real environment (its grid and GSHHG land)."""
        land = env.coastline.land_utm
        if not shapely.is_prepared(land):
            shapely.prepare(land)
        return cls(grid=env.grid, land=land, min_seabed_m=float(min_seabed_m))

    # ----------------------------------------------------------------- points
    def _grid_ok(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.bool_]:
        return self.grid.sea_at_least(x, y, self.min_seabed_m)

    def valid_points(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.bool_]:
        """True where UTM point(s) (m) are sea, at least ``min_seabed_m`` deep and off every land polygon."""
        xa = np.asarray(x, dtype=float)
        ya = np.asarray(y, dtype=float)
        ok = self._grid_ok(xa, ya)
        if ok.any():
            ok[ok] = ~shapely.contains_xy(self.land, xa[ok], ya[ok])
        return ok

    def seabed_m(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Bilinear seabed depth (m) at UTM point(s) (m); NaN off the grid."""
        return self.grid.depth_xy(x, y)

    # ------------------------------------------------------------------ moves
    def valid_moves(
        self, x0: ArrayLike, y0: ArrayLike, x1: ArrayLike, y1: ArrayLike, group: ArrayLike | None = None
    ) -> NDArray[np.bool_]:
        """True for every straight move (x0, y0) -> (x1, y1) (m) that stays in valid water.

        The start points are assumed valid (every track starts at a valid point
        and only ever makes valid moves); a zero-length move is valid. The number of
        intermediate checks is set by the longest move of the call, or with ``group``
        (an integer per move) by the longest move of each group: groups checked together
        get what each would get alone (an ensemble of whale draws moved in one pass).
        """
        ax0, ay0 = np.asarray(x0, float).ravel(), np.asarray(y0, float).ravel()
        ax1, ay1 = np.asarray(x1, float).ravel(), np.asarray(y1, float).ravel()
        dx, dy = ax1 - ax0, ay1 - ay0
        length = np.hypot(dx, dy)
        moving = length > 0.0
        ok = np.ones(ax0.shape, dtype=bool)
        if not moving.any():
            return ok
        idx = np.flatnonzero(moving)
        good = self._grid_ok(ax1[idx], ay1[idx])
        step = self.check_spacing_m
        if group is None:
            n_mid = np.full(idx.size, int(min(MAX_CHECK_POINTS, np.ceil(length[idx].max() / step))))
        else:
            gid = np.asarray(group).ravel()[idx]
            n_mid = np.empty(idx.size, dtype=int)
            for g_ in np.unique(gid):
                sel = gid == g_
                n_mid[sel] = int(min(MAX_CHECK_POINTS, np.ceil(length[idx[sel]].max() / step)))
        for n in np.unique(n_mid[good]) if good.any() else ():
            if n <= 1:
                continue
            frac = np.arange(1, n) / n
            sub = good & (n_mid == n)
            g = idx[sub]
            mx = ax0[g, None] + dx[g, None] * frac[None, :]
            my = ay0[g, None] + dy[g, None] * frac[None, :]
            good[sub] = self._grid_ok(mx, my).all(axis=1)
        if good.any():
            g = idx[good]
            coords = np.stack([np.column_stack([ax0[g], ay0[g]]), np.column_stack([ax1[g], ay1[g]])], axis=1)
            good[good] = ~shapely.intersects(self.land, shapely.linestrings(coords))
        ok[idx] = good
        return ok

    # ---------------------------------------------------------------- normals
    def _normal_field(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        if self._normal is None:
            # distance to the nearest land cell or grid edge (edges count as coast)
            blocked = np.pad(self.grid.land, 1, constant_values=True)
            dist = ndimage.distance_transform_edt(~blocked)[1:-1, 1:-1]
            gy, gx = np.gradient(dist)
            norm = np.hypot(gx, gy)
            with np.errstate(invalid="ignore", divide="ignore"):
                nx = np.where(norm > 0, gx / norm, 0.0)
                ny = np.where(norm > 0, gy / norm, 0.0)
            self._normal = (nx, ny)
        return self._normal

    def outward_normal(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Unit vector(s) pointing away from the nearest coast or grid edge at UTM point(s) (m), (n, 2).

        From the gradient of the grid's distance-to-land field; (0, 0) where it is flat.
        """
        nx, ny = self._normal_field()
        iy, ix, _ = self.grid.cell_index(x, y)
        return np.column_stack([np.atleast_1d(nx[iy, ix]), np.atleast_1d(ny[iy, ix])])
