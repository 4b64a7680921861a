"""The route cost raster: whale exposure per metre of track, precomputed once per planning request.

Cost of a route ``P`` (what BIT* minimises)::

    J(P) = integral over P of [ lambda + r(x) ] ds            (m, "metres at the reference level")

* ``r(x)`` (dimensionless, >= 0) is the **exposure density**: the received
  broadband intensity at the whales from a ship at ``x``, relative to a
  reference received level ``RL_ref`` (default 120 dB re 1 uPa), averaged
  over the whales and over time samples of the voyage window (the whales
  move, and a route planner does not yet know when the ship passes ``x``)::

      r(x) = mean_{w, t} sum_b 10^((SL_b(v_nom) + W_b - TL_b(x -> whale_w(t))) / 10) / 10^(RL_ref / 10)

  with ``SL_b`` the ship's band source level at the nominal speed ``v_nom``
  (kn; a speed-separable source-level model, JOMOPANS-ECHO by default),
  ``W_b`` the optional auditory weighting (dB) and ``TL_b`` the band TL of a
  :class:`TransmissionLossField`. Intensities, not dB, so ``r >= 0`` as BIT*
  requires, and a path 2 km from a whale costs about twice one 4 km away
  (cylindrical spreading), which is what exposure does.
* ``lambda`` (``length_weight``, dimensionless, > 0) makes every metre cost
  at least ``lambda``: the path stays efficient, and ``lambda * distance`` is
  an admissible heuristic.

The paper (MUTE-DSS) scored waypoints by the negative mean TL to the whales;
that is negative and in dB, unusable as a BIT* cost, hence this intensity
form. ``r`` is tabulated on a regular UTM raster (cell centres, ``cell_m``
apart, default 400 m) over the lane corridor, and interpolated bilinearly;
:meth:`CostRaster.segment_integral` integrates the bilinear interpolant along
a straight segment *exactly* (Simpson's rule between grid-line crossings,
where the interpolant is a quadratic in the arc length).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry.base import BaseGeometry

from mute_console.acoustics.source_levels import DEFAULT_MODEL, ship_source_levels
from mute_console.acoustics.tl_field import TransmissionLossField, received_power
from mute_console.acoustics.weighting import weighting_db
from mute_console.data.geo import polyline_length_m
from mute_console.errors import MuteError

DEFAULT_CELL_M = 400.0
"""Cost raster cell size (m)."""
DEFAULT_REFERENCE_DB = 120.0
"""Reference received level RL_ref (dB re 1 uPa) of the exposure density r = 1."""
DEFAULT_MAX_TIMES = 24
"""Whale positions per whale used for the time average (evenly spread over the track times)."""


@dataclass(frozen=True)
class CostRaster:
    """Exposure density ``r`` (dimensionless, >= 0) at cell centres of a regular UTM grid (m).

    ``values[iy, ix]`` is ``r`` at ``(x0_m + ix * cell_m, y0_m + iy * cell_m)``;
    between centres ``r`` is bilinear, beyond the outermost centres it is held
    constant (clamped).
    """

    x0_m: float
    """Easting of the first cell centre (UTM m)."""
    y0_m: float
    """Northing of the first cell centre (UTM m)."""
    cell_m: float
    """Cell size (m)."""
    values: NDArray[np.float64]
    """r at the cell centres, (ny, nx), finite and >= 0."""
    info: dict[str, Any] = field(default_factory=dict)
    computed: NDArray[np.bool_] | None = None
    """Cells where r was evaluated (others hold a fill value), (ny, nx); None = all."""

    def __post_init__(self) -> None:
        v = np.asarray(self.values, dtype=float)
        if v.ndim != 2 or min(v.shape) < 2:
            raise ValueError(f"cost raster values must be 2-D with at least 2x2 cells; got {v.shape}")
        if not np.all(np.isfinite(v)) or v.min() < 0:
            raise ValueError("cost raster values must be finite and >= 0")
        if not self.cell_m > 0:
            raise ValueError("cell_m must be > 0 m")
        object.__setattr__(self, "values", v)

    @property
    def shape(self) -> tuple[int, int]:
        """(ny, nx)."""
        return (int(self.values.shape[0]), int(self.values.shape[1]))

    @property
    def x(self) -> NDArray[np.float64]:
        """Cell-centre eastings (m), (nx,)."""
        return self.x0_m + self.cell_m * np.arange(self.shape[1], dtype=np.float64)

    @property
    def y(self) -> NDArray[np.float64]:
        """Cell-centre northings (m), (ny,)."""
        return self.y0_m + self.cell_m * np.arange(self.shape[0], dtype=np.float64)

    def sample(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Bilinear r at UTM point(s) (m), clamped to the raster's edge values outside it."""
        fx = (np.asarray(x, dtype=float) - self.x0_m) / self.cell_m
        fy = (np.asarray(y, dtype=float) - self.y0_m) / self.cell_m
        return self._sample_index(fx, fy, clamp=True)

    def _sample_index(
        self, fx: NDArray[np.float64], fy: NDArray[np.float64], clamp: bool
    ) -> NDArray[np.float64]:
        """Bilinear r at fractional cell indices; ``clamp=False`` only when all lie inside the raster."""
        ny, nx = self.values.shape
        if clamp:
            fx = np.minimum(np.maximum(fx, 0.0), nx - 1.0)
            fy = np.minimum(np.maximum(fy, 0.0), ny - 1.0)
        i0 = np.minimum(fx.astype(np.intp), nx - 2)
        j0 = np.minimum(fy.astype(np.intp), ny - 2)
        tx = fx - i0
        ty = fy - j0
        k = j0 * nx + i0
        v = self.values.ravel()
        low = v[k] + tx * (v[k + 1] - v[k])
        high = v[k + nx] + tx * (v[k + nx + 1] - v[k + nx])
        return low + ty * (high - low)

    def segment_integral(self, x1: float, y1: float, x2: float, y2: float) -> float:
        """Exact integral of the bilinear r along the segment (x1, y1) -> (x2, y2) (m; r is dimensionless).

        Between the crossings of the grid lines through the cell centres the
        interpolant is a quadratic in the arc length, so Simpson's rule on
        each piece is exact.
        """
        length = math.hypot(x2 - x1, y2 - y1)
        if length == 0.0:
            return 0.0
        ny, nx = self.values.shape
        h = self.cell_m
        ax, bx = (x1 - self.x0_m) / h, (x2 - self.x0_m) / h
        ay, by = (y1 - self.y0_m) / h, (y2 - self.y0_m) / h
        parts = [np.zeros(1)]
        for a, b, n in ((ax, bx, nx), (ay, by, ny)):
            lo, hi = (a, b) if a < b else (b, a)
            k0, k1 = max(math.floor(lo) + 1, 0), min(math.ceil(hi) - 1, n - 1)
            if k1 >= k0:
                parts.append((np.arange(k0, k1 + 1) - a) / (b - a))
        parts.append(np.ones(1))
        t = np.concatenate(parts)
        t.sort()
        allt = np.concatenate((t, 0.5 * (t[:-1] + t[1:])))
        inside = min(ax, bx) >= 0 and max(ax, bx) <= nx - 1 and min(ay, by) >= 0 and max(ay, by) <= ny - 1
        f = self._sample_index(ax + allt * (bx - ax), ay + allt * (by - ay), clamp=not inside)
        m = t.size
        # Simpson on each piece (zero-width pieces from coincident crossings add nothing).
        return float(np.dot(t[1:] - t[:-1], f[: m - 1] + 4.0 * f[m:] + f[1:m])) / 6.0 * length

    def path_integral(self, xy_m: ArrayLike) -> float:
        """Sum of :meth:`segment_integral` over a polyline (n, 2) (m)."""
        p = np.asarray(xy_m, dtype=float)
        return float(sum(self.segment_integral(*p[i], *p[i + 1]) for i in range(p.shape[0] - 1)))

    def path_cost(self, xy_m: ArrayLike, length_weight: float) -> float:
        """Route cost J = lambda * length + integral of r along the polyline (m)."""
        p = np.asarray(xy_m, dtype=float)
        return length_weight * polyline_length_m(p) + self.path_integral(p)


def _time_indices(n_times: int, max_times: int) -> NDArray[np.intp]:
    if n_times <= max_times:
        return np.arange(n_times)
    return np.unique(np.round(np.linspace(0, n_times - 1, max_times)).astype(np.intp))


def exposure_cost_raster(
    region: BaseGeometry,
    field: TransmissionLossField,
    whale_xy_m: ArrayLike,
    whale_depth_m: ArrayLike,
    ship_class: str,
    length_m: float,
    speed_kn: float,
    *,
    cell_m: float = DEFAULT_CELL_M,
    reference_db: float = DEFAULT_REFERENCE_DB,
    weighting: str = "none",
    max_times: int = DEFAULT_MAX_TIMES,
    chunk_pairs: int = 200_000,
    source_model: str = DEFAULT_MODEL,
) -> CostRaster:
    """The exposure density raster r (see the module docstring) over ``region`` (UTM m polygon).

    ``whale_xy_m`` (n_whale, n_time, 2) and ``whale_depth_m`` (n_whale, n_time)
    are the whale tracks (UTM m, m below the surface); at most ``max_times``
    evenly spread times are averaged. ``r`` is computed at every cell centre
    within 1.5 cells of ``region`` (so any point in the region interpolates
    from computed cells); other cells get the largest computed value.
    """
    wxy = np.asarray(whale_xy_m, dtype=float)
    wz = np.asarray(whale_depth_m, dtype=float)
    if wxy.ndim != 3 or wxy.shape[-1] != 2 or wz.shape != wxy.shape[:2] or wxy.shape[0] == 0:
        raise MuteError(
            f"whale tracks must be (n_whale, n_time, 2) and (n_whale, n_time) with n_whale >= 1; "
            f"got {wxy.shape} and {wz.shape}"
        )
    if not cell_m > 0:
        raise MuteError(f"cost raster cell size must be > 0 m; got {cell_m}")
    t0 = time.perf_counter()
    idx = _time_indices(wxy.shape[1], max(int(max_times), 1))
    rxy = wxy[:, idx, :].reshape(-1, 2)  # (n_pair_w,) receivers
    rz = wz[:, idx].reshape(-1)
    n_rcv = rz.size

    bx0, by0, bx1, by1 = region.bounds
    pad = 2.0 * cell_m
    nx = int(np.ceil((bx1 - bx0 + 2 * pad) / cell_m)) + 1
    ny = int(np.ceil((by1 - by0 + 2 * pad) / cell_m)) + 1
    x0, y0 = bx0 - pad, by0 - pad
    X, Y = np.meshgrid(x0 + cell_m * np.arange(nx), y0 + cell_m * np.arange(ny))
    near = shapely.buffer(region, 1.5 * cell_m)
    shapely.prepare(near)
    need = np.asarray(shapely.intersects_xy(near, X, Y))
    cx, cy = X[need], Y[need]

    levels = ship_source_levels(ship_class, float(length_m), field.bands, source_model)
    source = levels.band_levels_db(float(speed_kn))
    source = source + weighting_db(weighting, field.bands.centre_hz)  # (n_band,)
    band_power = 10.0 ** ((source - reference_db) / 10.0)  # relative to RL_ref
    values = np.empty(cx.size)
    step = max(1, int(chunk_pairs) // n_rcv)
    for a in range(0, cx.size, step):
        src = np.column_stack([cx[a : a + step], cy[a : a + step]])  # (c, 2)
        # receivers outermost, so consecutive pairs are neighbouring cells seen by one whale
        p = received_power(field, src[None, :, :], rxy[:, None, :], rz[:, None], band_power)  # (n_rcv, c)
        values[a : a + step] = p.mean(axis=0)
    if not np.all(np.isfinite(values)):
        raise MuteError(f"TL field {field.name!r} returned non-finite TL inside the corridor")
    fill = float(values.max()) if values.size else 0.0
    grid = np.full((ny, nx), fill)
    grid[need] = values
    info = {
        "reference_db": float(reference_db),
        "speed_kn": float(speed_kn),
        "ship_class": ship_class,
        "length_m": float(length_m),
        "weighting": weighting,
        "field": field.name,
        "n_whales": int(wxy.shape[0]),
        "n_times": int(idx.size),
        "cells_computed": int(cx.size),
        "fill_value": fill,
        "build_s": time.perf_counter() - t0,
    }
    return CostRaster(x0, y0, float(cell_m), grid, info, computed=need)
