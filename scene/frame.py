"""The scene's coordinate frame: UTM 10N metres to scene kilometres, with vertical exaggeration.

x east, y north, z up, in km from an origin at the centre of the bathymetry
grid (rounded to 1 km). Depths are drawn ``exaggeration`` times deeper than
they are, so a 300 m deep strait is visible next to a 200 km wide map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.data.bathymetry import BathymetryGrid

M_PER_UNIT = 1000.0
"""Metres per scene unit (km)."""


@dataclass(frozen=True)
class SceneFrame:
    """Maps UTM (m) and depth (m) to scene coordinates (km)."""

    origin_x_m: float
    origin_y_m: float

    @classmethod
    def for_grid(cls, grid: BathymetryGrid) -> SceneFrame:
        x0, x1, y0, y1 = grid.extent_xy
        return cls(round(0.5 * (x0 + x1), -3), round(0.5 * (y0 + y1), -3))

    def xy(self, x_m: ArrayLike, y_m: ArrayLike) -> NDArray[np.float64]:
        """Scene (x, y) in km, shape ``(..., 2)``."""
        x = (np.asarray(x_m, dtype=float) - self.origin_x_m) / M_PER_UNIT
        y = (np.asarray(y_m, dtype=float) - self.origin_y_m) / M_PER_UNIT
        return np.stack([x, y], axis=-1)

    def xyz(self, x_m: ArrayLike, y_m: ArrayLike, z_km: ArrayLike = 0.0) -> NDArray[np.float64]:
        """Scene (x, y, z) in km with ``z_km`` already in scene units, shape ``(..., 3)``."""
        xy = self.xy(x_m, y_m)
        z = np.broadcast_to(np.asarray(z_km, dtype=float), xy.shape[:-1])
        return np.concatenate([xy, z[..., None]], axis=-1)

    def to_utm(self, sx: ArrayLike, sy: ArrayLike) -> NDArray[np.float64]:
        """UTM (x, y) in m of scene points (km)."""
        return np.stack(
            [
                np.asarray(sx, float) * M_PER_UNIT + self.origin_x_m,
                np.asarray(sy, float) * M_PER_UNIT + self.origin_y_m,
            ],
            axis=-1,
        )


def depth_z(depth_m: ArrayLike, exaggeration: float) -> NDArray[np.float64]:
    """Scene z (km) of a point ``depth_m`` below the surface, drawn ``exaggeration`` times deeper."""
    return -np.asarray(depth_m, dtype=float) * exaggeration / M_PER_UNIT


def heading_wxyz(heading_deg: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) turning a north-pointing (+y) model to ``heading_deg`` (clockwise from N)."""
    theta = -math.radians(heading_deg)
    return (math.cos(theta / 2.0), 0.0, 0.0, math.sin(theta / 2.0))
