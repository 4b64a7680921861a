"""TL and received-level maps around one ship position: the figure of ``mute tl map``.

Like the TL contour figure of the MUTE-DSS paper: a ship (the source) at one
position, receivers on a regular UTM 10N grid around it at one depth, and
filled contours of one of

* ``band TL`` (dB): the transmission loss of one decidecade band;
* ``band RL`` (dB re 1 uPa): the band source level of the ship (dB re 1 uPa m;
  a speed-separable source-level model, JOMOPANS-ECHO by default) minus the band TL;
* ``broadband RL`` (dB re 1 uPa): band source level minus band TL,
  power-summed over every band of the TL field (the paper's received level);
* ``broadband TL`` (dB): broadband source level minus broadband RL, i.e. the
  TL weighted by the ship's spectrum.

:func:`compute_tl_map` does the numbers (one vectorised ``field.tl_db`` call
for every receiver cell), :func:`render_tl_map` draws them. Each receiver
cell (``resolution_m`` apart, centred on the ship, inside the disc of
``radius_m``) gets one status (:data:`STATUS_NAMES`):

* ``outside``: beyond the radius or off the bathymetry grid; not drawn.
* ``land``: the bathymetry grid's cell is land (:meth:`Environment.is_water_xy`); drawn
  grey, with the GSHHG coastline on top.
* ``shallow``: water where the shallow-water rule moves the receiver up, only with
  ``below_seabed="mask"``; drawn pale blue. With the default ``below_seabed="seabed"`` the
  receiver stands where a whale would (the whales' rule,
  :func:`~mute_console.whales.depth.depth_over_seabed`: 1 m above the seabed where that is
  shallower than the map depth; :mod:`~mute_console.planning.received_grid`) and the cell is
  ``valid``, so the map shows what the console overlay and the exposure computation use.
  The map-depth isobath is drawn so the reader sees where this applies.
* ``no_field``: the field answers its cap (the table surrogate's ``cap_db``: behind land
  along the table's radials, or beyond the table radius), i.e. no propagation path is
  known; drawn hatched, never contoured.
* ``valid``: contoured.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mute_console.acoustics.bands import power_sum_db
from mute_console.acoustics.source_levels import DEFAULT_MODEL, Ship, get_model, source_levels_of
from mute_console.acoustics.tl_field import TransmissionLossField
from mute_console.data.environment import Environment
from mute_console.data.geo import latlon_to_utm, utm_to_lonlat
from mute_console.errors import MuteError
from mute_console.outputs import save_figure
from mute_console.planning.received_grid import received_level_grid

QUANTITIES: tuple[str, ...] = ("tl", "rl")
"""``tl``: transmission loss (dB); ``rl``: received level (dB re 1 uPa)."""

BELOW_SEABED_CHOICES: tuple[str, ...] = ("seabed", "mask")
"""Shallow-water receivers: moved up to 1 m above the ``seabed`` (the whales' rule), or ``mask``-ed."""

STATUS_VALID, STATUS_OUTSIDE, STATUS_LAND, STATUS_SHALLOW, STATUS_NO_FIELD = range(5)
STATUS_NAMES: dict[int, str] = {
    STATUS_VALID: "valid",
    STATUS_OUTSIDE: "outside",
    STATUS_LAND: "land",
    STATUS_SHALLOW: "shallow",
    STATUS_NO_FIELD: "no_field",
}
"""Cell status codes of :attr:`TLMap.status` (see the module docstring)."""

MAX_CELLS = 1_500_000
"""Largest receiver grid (cells, square bounding the disc) :func:`compute_tl_map` accepts."""

DEFAULT_MAX_SHIP_OFFSET_M = 10_000.0
"""A table field refuses a ship farther than this (m) from every table source (as ``mute tl query``)."""

PERCENTILES: tuple[int, ...] = (5, 25, 50, 75, 95)
"""Percentiles of the mapped quantity reported by :meth:`TLMap.summary`."""

_BAND_RTOL = 0.02  # a requested band matches a nominal centre within 2 %


@dataclass(frozen=True)
class TLMap:
    """One computed map: receiver grid, mapped values and what went into them.

    Arrays are ``(ny, nx)`` on the cell centres ``x_m`` (nx,), ``y_m`` (ny,) (UTM 10N, m).
    """

    source_lat: float
    """Ship latitude (deg N)."""
    source_lon: float
    """Ship longitude (deg E)."""
    source_xy: NDArray[np.float64]
    """Ship position (2,), UTM 10N (m)."""
    depth_m: float
    """Map (receiver) depth (m)."""
    band_hz: float | None
    """Nominal band centre (Hz), or None for broadband."""
    quantity: str
    """``tl`` or ``rl`` (:data:`QUANTITIES`)."""
    x_m: NDArray[np.float64]
    y_m: NDArray[np.float64]
    lon: NDArray[np.float64]
    """Cell-centre longitude (deg E), (ny, nx)."""
    lat: NDArray[np.float64]
    """Cell-centre latitude (deg N), (ny, nx)."""
    value_db: NDArray[np.float64]
    """The mapped quantity (dB or dB re 1 uPa); NaN where the cell is not ``valid``."""
    status: NDArray[np.int8]
    """Cell status (:data:`STATUS_NAMES`)."""
    seabed_depth_m: NDArray[np.float64]
    """Water depth at the cell centre (m, bilinear; 0 on land, NaN off the grid)."""
    receiver_depth_m: NDArray[np.float64]
    """Depth the receiver was computed at (m; NaN where not computed)."""
    radius_m: float
    resolution_m: float
    below_seabed: str
    field_name: str
    """TL model label for the title and summary (e.g. ``bellhop-gridded (tl_table.nc)``)."""
    bands_hz: NDArray[np.float64]
    """Nominal centres (Hz) of the bands used: the one band, or every band of the field (broadband)."""
    source_level_db: float | None
    """Ship source level (dB re 1 uPa m) of the band / broadband; None for a band TL map."""
    ship: Ship | None
    """The ship of a received-level or broadband map (None for a band TL map)."""
    moved_receivers: int
    """Valid receivers the shallow-water rule moved up (to 1 m above the seabed)."""
    table_source_xy: NDArray[np.float64] | None = None
    """UTM positions (n, 2) of the TL table's sources, for a table field."""
    notes: tuple[str, ...] = ()
    """One-line caveats (map depth beyond the table's depths, radius beyond the table radius)."""
    source_model: str = DEFAULT_MODEL
    """The source-level model of the ship's levels."""

    # ------------------------------------------------------------- labels
    @property
    def units(self) -> str:
        """``dB`` for TL, ``dB re 1 uPa`` for received level."""
        return "dB" if self.quantity == "tl" else "dB re 1 uPa"

    @property
    def band_label(self) -> str:
        """``1000 Hz band`` or ``broadband 12.5 Hz-10 kHz``."""
        if self.band_hz is not None:
            return f"{self.band_hz:g} Hz band"
        lo, hi = float(self.bands_hz[0]), float(self.bands_hz[-1])
        return f"broadband {_hz(lo)}-{_hz(hi)}"

    @property
    def quantity_label(self) -> str:
        """e.g. ``broadband received level`` or ``1000 Hz band TL``."""
        what = "TL" if self.quantity == "tl" else "received level"
        if self.band_hz is None:
            return f"broadband {what}"
        return f"{self.band_hz:g} Hz band {what}"

    # ------------------------------------------------------------- summary
    def counts(self) -> dict[str, int]:
        """Number of cells of each status."""
        return {name: int(np.count_nonzero(self.status == code)) for code, name in STATUS_NAMES.items()}

    def stats(self) -> dict[str, float | None]:
        """Min, max and :data:`PERCENTILES` of the valid cells (dB; None when there is none)."""
        v = self.value_db[self.status == STATUS_VALID]
        keys = ["min", "max", *(f"p{p}" for p in PERCENTILES)]
        if v.size == 0:
            return dict.fromkeys(keys, None)
        pct = np.percentile(v, PERCENTILES)
        out: dict[str, float | None] = {"min": round(float(v.min()), 2), "max": round(float(v.max()), 2)}
        out.update({f"p{p}": round(float(q), 2) for p, q in zip(PERCENTILES, pct, strict=True)})
        return out

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary: source, depth, band, grid, statistics (no arrays)."""
        ny, nx = self.status.shape
        return {
            "source": {
                "lat": self.source_lat,
                "lon": self.source_lon,
                "x_m": float(self.source_xy[0]),
                "y_m": float(self.source_xy[1]),
            },
            "depth_m": self.depth_m,
            "band": "broadband" if self.band_hz is None else self.band_hz,
            "quantity": self.quantity,
            "label": self.quantity_label,
            "units": self.units,
            "tl_model": self.field_name,
            "bands_hz": [float(f) for f in self.bands_hz],
            "ship": None
            if self.ship is None
            else {
                "ship_class": self.ship.ship_class,
                "speed_kn": self.ship.speed_kn,
                "length_ft": round(self.ship.length_ft, 2),
                "source_model": self.source_model,
            },
            "source_level_db": None if self.source_level_db is None else round(self.source_level_db, 2),
            "grid": {
                "nx": nx,
                "ny": ny,
                "resolution_m": self.resolution_m,
                "radius_km": self.radius_m / 1000.0,
                "cells": self.counts(),
                "below_seabed": self.below_seabed,
                "receivers_moved_up": self.moved_receivers,
            },
            "stats_db": self.stats(),
            "notes": list(self.notes),
        }


def _hz(f: float) -> str:
    return f"{f / 1000:g} kHz" if f >= 1000 else f"{f:g} Hz"


def band_position(field: TransmissionLossField, band_hz: float) -> int:
    """Position of the band of ``field`` whose nominal centre is ``band_hz`` (Hz, within 2 %).

    A frequency that is no band centre of the field is a one-line :class:`MuteError`.
    """
    nominal = np.asarray(field.bands.nominal_hz, float)
    if not (math.isfinite(band_hz) and band_hz > 0):
        raise MuteError(f"band must be a positive frequency in Hz or 'broadband', got {band_hz:g}")
    hit = np.flatnonzero(np.abs(nominal / band_hz - 1.0) <= _BAND_RTOL)
    if hit.size == 0:
        raise MuteError(
            f"no {band_hz:g} Hz band in the {field.name} TL field; its nominal band centres are "
            + ", ".join(f"{f:g}" for f in nominal)
            + " Hz (or use 'broadband')"
        )
    return int(hit[0])


def compute_tl_map(
    env: Environment,
    field: TransmissionLossField,
    source_lat: float,
    source_lon: float,
    depth_m: float,
    *,
    band_hz: float | None = None,
    quantity: str | None = None,
    ship: Ship | None = None,
    radius_m: float = 30_000.0,
    resolution_m: float = 200.0,
    below_seabed: str = "seabed",
    field_label: str | None = None,
    max_ship_offset_m: float | None = DEFAULT_MAX_SHIP_OFFSET_M,
    source_model: str = DEFAULT_MODEL,
) -> TLMap:
    """The TL / received-level map around a ship at (``source_lat``, ``source_lon``) (deg).

    ``depth_m``: receiver depth (m, >= 0). ``band_hz``: nominal band centre (Hz), or None for
    the broadband level over every band of ``field``. ``quantity``: ``tl`` (dB) or ``rl``
    (dB re 1 uPa; needs ``ship``, as does every broadband map); default ``rl`` for broadband,
    ``tl`` for a band. ``radius_m``: map radius (m);
    ``resolution_m``: receiver spacing (m). ``below_seabed``: ``seabed`` or ``mask``
    (module docstring). ``max_ship_offset_m``: for a table field (one with
    ``nearest_sources``), the farthest the ship may be from every table source (m; None: no
    check). Bad input (ship on land or off the table, unknown band, ...) is a one-line
    :class:`MuteError`. One ``field.tl_db`` call computes every receiver.
    """
    if quantity is None:
        quantity = "rl" if band_hz is None else "tl"
    if quantity not in QUANTITIES:
        raise MuteError(f"unknown quantity {quantity!r}; choose one of {', '.join(QUANTITIES)}")
    if below_seabed not in BELOW_SEABED_CHOICES:
        raise MuteError(
            f"below_seabed must be one of {', '.join(BELOW_SEABED_CHOICES)}, got {below_seabed!r}"
        )
    if not (math.isfinite(depth_m) and depth_m >= 0):
        raise MuteError(f"depth must be >= 0 m, got {depth_m:g}")
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise MuteError(f"radius must be > 0 km, got {radius_m / 1000:g} km")
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise MuteError(f"resolution must be > 0 m, got {resolution_m:g} m")
    n_half = math.floor(radius_m / resolution_m + 1e-9)
    if (2 * n_half + 1) ** 2 > MAX_CELLS:
        raise MuteError(
            f"map of {2 * n_half + 1}x{2 * n_half + 1} cells is too large (at most {MAX_CELLS}); "
            "use a coarser --resolution-m or a smaller --radius-km"
        )
    if n_half < 1:
        raise MuteError(f"resolution {resolution_m:g} m is coarser than the {radius_m:g} m radius")
    position = None if band_hz is None else band_position(field, band_hz)
    need_ship = quantity == "rl" or band_hz is None
    if need_ship and ship is None:
        raise MuteError("a received-level or broadband map needs a ship")

    sx, sy = (float(v) for v in latlon_to_utm(source_lat, source_lon))
    if not bool(np.asarray(env.is_water_xy(sx, sy))):
        raise MuteError(f"ship at {source_lat:.5f}, {source_lon:.5f} is on land (or off the bathymetry grid)")
    source_xy = np.array([sx, sy])
    notes: list[str] = []
    table_xy: NDArray[np.float64] | None = None
    nearest = getattr(field, "nearest_sources", None)
    if callable(nearest):
        near = nearest(source_xy)
        d0 = float(np.asarray(near.distance_m).reshape(-1)[0])
        if max_ship_offset_m is not None and d0 > max_ship_offset_m:
            raise MuteError(
                f"ship at {source_lat:.5f}, {source_lon:.5f} is off the TL table: {d0 / 1000:.1f} km from "
                f"the nearest table source (at most {max_ship_offset_m / 1000:g} km)"
            )
        table_xy = np.asarray(getattr(field, "source_xy", np.empty((0, 2))), float).reshape(-1, 2)
        ranges = getattr(field, "ranges_m", None)
        if ranges is not None and radius_m > float(np.max(ranges)) + resolution_m:
            notes.append(
                f"map radius {radius_m / 1000:g} km exceeds the TL table radius "
                f"{float(np.max(ranges)) / 1000:g} km: farther cells have no field"
            )
    table_depths = getattr(field, "depths_m", None)
    if table_depths is not None and np.size(table_depths):
        zmin, zmax = float(np.min(table_depths)), float(np.max(table_depths))
        if not zmin <= depth_m <= zmax:
            edge = zmin if depth_m < zmin else zmax
            notes.append(
                f"map depth {depth_m:g} m is outside the TL table's receiver depths "
                f"({zmin:g}-{zmax:g} m): the table answers its {edge:g} m TL"
            )

    # ------------------------------------------------------------ receivers and the field
    offsets = np.arange(-n_half, n_half + 1, dtype=np.float64) * float(resolution_m)
    x_m, y_m = sx + offsets, sy + offsets
    X, Y = np.meshgrid(x_m, y_m)
    g = env.grid
    _, _, on_grid = g.cell_index(X, Y)
    inside = on_grid & (np.hypot(X - sx, Y - sy) <= radius_m + 1e-6)
    nominal = np.asarray(field.bands.nominal_hz, float)
    source_level: float | None = None
    sl = np.zeros(nominal.size)
    if ship is not None and need_ship:
        levels = source_levels_of(ship, field.bands, source_model)
        sl = np.asarray(levels.band_levels_db(ship.speed_kn), float)
    rg = received_level_grid(g, field, source_xy, x_m, y_m, depth_m, sl if need_ship else None, within=inside)
    seabed = rg.seabed_m
    status = np.full(X.shape, STATUS_OUTSIDE, np.int8)
    status[inside & ~np.asarray(g.is_water_xy(X, Y))] = STATUS_LAND
    moved = rg.moved
    shown = rg.water & ~moved if below_seabed == "mask" else rg.water
    status[moved & ~shown] = STATUS_SHALLOW
    z = np.where(shown, rg.receiver_depth_m, np.nan)

    if position is not None:
        if quantity == "tl":
            values = rg.tl_db[:, position]
        else:
            source_level = float(sl[position])
            values = rg.received_db(position)
        bands_used = nominal[position : position + 1]
    else:
        rl = rg.received_db(None)
        source_level = float(power_sum_db(sl))
        values = rl if quantity == "rl" else source_level - rl
        bands_used = nominal
    value = rg.to_grid(values)
    ok = shown & ~rg.no_field(position) & np.isfinite(value)
    value[~ok] = np.nan
    status[ok] = STATUS_VALID
    status[shown & ~ok] = STATUS_NO_FIELD
    lon, lat = utm_to_lonlat(X, Y)
    n_moved = int(np.count_nonzero((status == STATUS_VALID) & moved))
    return TLMap(
        source_lat=float(source_lat),
        source_lon=float(source_lon),
        source_xy=source_xy,
        depth_m=float(depth_m),
        band_hz=None if position is None else float(nominal[position]),
        quantity=quantity,
        x_m=x_m,
        y_m=y_m,
        lon=np.asarray(lon, float),
        lat=np.asarray(lat, float),
        value_db=value,
        status=status,
        seabed_depth_m=seabed,
        receiver_depth_m=z,
        radius_m=float(radius_m),
        resolution_m=float(resolution_m),
        below_seabed=below_seabed,
        field_name=field_label or field.name,
        bands_hz=bands_used,
        source_level_db=source_level,
        ship=ship if need_ship else None,
        moved_receivers=n_moved,
        table_source_xy=table_xy,
        notes=tuple(notes),
        source_model=source_model,
    )


# ---------------------------------------------------------------- rendering
def contour_levels(values: NDArray[np.float64], step_db: float, max_levels: int = 40) -> NDArray[np.float64]:
    """Filled-contour levels (dB) every ``step_db`` spanning the 1st-99th percentile of ``values``.

    The step is doubled until there are at most ``max_levels`` levels; at least two levels.
    """
    if not (math.isfinite(step_db) and step_db > 0):
        raise MuteError(f"contour step must be > 0 dB, got {step_db:g}")
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return np.array([0.0, step_db])
    lo, hi = (float(q) for q in np.percentile(v, [1, 99]))
    step = float(step_db)
    while True:
        a, b = math.floor(lo / step) * step, math.ceil(hi / step) * step
        if b <= a:
            b = a + step
        levels = np.arange(a, b + 0.5 * step, step)
        if levels.size <= max_levels:
            return levels
        step *= 2


def _nice_step(x: float) -> float:
    """1, 2 or 5 x 10^k not above ``x`` (> 0)."""
    k = math.floor(math.log10(x))
    for m in (5, 2, 1):
        if m * 10**k <= x:
            return float(m * 10**k)
    return float(10**k)


def render_tl_map(
    env: Environment, tl_map: TLMap, out: str | Path, *, step_db: float = 5.0, dpi: int = 150
) -> Path:
    """Draw ``tl_map`` to ``out`` (PNG or any matplotlib format) and return the path.

    Filled contours every ``step_db`` (dB) with labelled lines every ``2 * step_db``, a
    colour bar with units, land (grid cells and GSHHG coastline) in grey, cells with no
    field hatched, the lane corridor outline and centreline, the ship, range rings, and
    the map-depth isobath (where receivers sit on the seabed).
    """
    import cmocean
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from mute_console.data.coastline import utm_geometry_to_ll
    from mute_console.data.mapfig import _polys, frame_lonlat

    m = tl_map
    levels = contour_levels(m.value_db, step_db)
    step = float(levels[1] - levels[0])
    cmap = cmocean.cm.thermal if m.quantity == "rl" else cmocean.cm.thermal_r
    lon, lat = m.lon, m.lat
    inside = m.status != STATUS_OUTSIDE
    lon0, lon1 = float(lon[inside].min()), float(lon[inside].max())
    lat0, lat1 = float(lat[inside].min()), float(lat[inside].max())
    pad_lon, pad_lat = 0.02 * (lon1 - lon0), 0.02 * (lat1 - lat0)
    xlim, ylim = (lon0 - pad_lon, lon1 + pad_lon), (lat0 - pad_lat, lat1 + pad_lat)

    fig, ax = plt.subplots(figsize=(9.5, 8.6))
    valid = np.ma.masked_invalid(np.where(m.status == STATUS_VALID, m.value_db, np.nan))
    filled = ax.contourf(lon, lat, valid, levels=levels, cmap=cmap, extend="both", zorder=1)
    # The same bands cell by cell underneath: contourf only fills between valid cell centres, this
    # fills the outer half cell next to land / masked cells with the right colour.
    norm = BoundaryNorm(levels, ncolors=filled.cmap.N, extend="both")
    ax.pcolormesh(
        lon, lat, valid, cmap=filled.cmap, norm=norm, shading="nearest", rasterized=True, zorder=0.9
    )
    labelled = levels[
        np.isclose(np.mod(levels, 2 * step), 0) | np.isclose(np.mod(levels, 2 * step), 2 * step)
    ]
    if labelled.size == 0:
        labelled = levels
    lines = ax.contour(lon, lat, valid, levels=labelled, colors="k", linewidths=0.5, alpha=0.7, zorder=4)
    ax.clabel(lines, fmt="%g", fontsize=7, inline=True, inline_spacing=2)

    def cells(code: int, colour: str, z: int) -> bool:
        sel = m.status == code
        if not sel.any():
            return False
        ax.pcolormesh(
            lon, lat, np.ma.masked_where(~sel, np.ones(sel.shape)), cmap=ListedColormap([colour]),
            shading="nearest", rasterized=True, zorder=z,
        )  # fmt: skip
        return True

    has_no_field = cells(STATUS_NO_FIELD, "#f1efe9", 2)
    if has_no_field:
        import matplotlib as mpl

        with mpl.rc_context({"hatch.color": "#9a958c", "hatch.linewidth": 0.5}):
            hatch = ax.contourf(
                lon, lat, (m.status == STATUS_NO_FIELD).astype(float), levels=[0.5, 1.5],
                colors="none", hatches=["////"], zorder=2,
            )  # fmt: skip
            hatch.set_edgecolor("#9a958c")
    has_shallow = cells(STATUS_SHALLOW, "#cfe0ea", 2)
    cells(STATUS_LAND, "#bdbdbd", 3)
    # GSHHG coastline over the grid's land cells (only polygons that touch the map)
    land = [p for p in _polys(env.coastline.land_ll) if _touches(p.bounds, xlim, ylim)]
    ax.add_collection(
        PolyCollection(
            [np.asarray(p.exterior.coords) for p in land], facecolors="#bdbdbd", edgecolors="#4d4d4d",
            linewidths=0.4, zorder=3,
        ),
        autolim=False,
    )  # fmt: skip
    lakes = [p for p in _polys(env.coastline.lakes_ll) if _touches(p.bounds, xlim, ylim)]
    if lakes:
        ax.add_collection(
            PolyCollection(
                [np.asarray(p.exterior.coords) for p in lakes], facecolors="#dbe6ee", edgecolors="#4d4d4d",
                linewidths=0.3, zorder=3,
            ),
            autolim=False,
        )  # fmt: skip
    # map-depth isobath: shallower water puts the receiver on the seabed (or masks it)
    has_isobath = False
    seabed = np.ma.masked_invalid(np.where(inside, m.seabed_depth_m, np.nan))
    if m.depth_m > 0 and np.nanmin(seabed.filled(np.nan)) < m.depth_m < np.nanmax(seabed.filled(np.nan)):
        ax.contour(lon, lat, seabed, levels=[m.depth_m], colors="#1f4e79", linewidths=0.7,
                   linestyles="--", zorder=4)  # fmt: skip
        has_isobath = True
    # lane corridor outline and centreline
    for poly in _polys(utm_geometry_to_ll(env.corridor)):
        for ring in [poly.exterior, *poly.interiors]:
            xy = np.asarray(ring.coords)
            ax.plot(xy[:, 0], xy[:, 1], color="#00c8ff", lw=1.0, zorder=5)
    clat, clon = env.centreline.to_latlon()
    ax.plot(clon, clat, color="#222222", lw=2.0, zorder=5)
    ax.plot(clon, clat, color="white", lw=0.9, ls=(0, (6, 3)), zorder=5)
    # range rings every nice step (km), labelled at 45 deg
    ring_km = _nice_step(m.radius_m / 1000 / 3)
    t = np.linspace(0, 2 * np.pi, 361)
    for r_km in np.arange(ring_km, m.radius_m / 1000 + 1e-9, ring_km):
        rx = m.source_xy[0] + r_km * 1000 * np.sin(t)
        ry = m.source_xy[1] + r_km * 1000 * np.cos(t)
        rlon, rlat = utm_to_lonlat(rx, ry)
        ax.plot(rlon, rlat, color="#333333", lw=0.6, ls=":", zorder=5)
        ax.annotate(
            f"{r_km:g} km", (float(rlon[45]), float(rlat[45])), fontsize=7, color="#222222", zorder=7,
            ha="left", va="bottom", xytext=(2, 2), textcoords="offset points",
            bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.6},
        )  # fmt: skip
    # table sources and the ship
    has_table = False
    if m.table_source_xy is not None and m.table_source_xy.size:
        tlon, tlat = utm_to_lonlat(m.table_source_xy[:, 0], m.table_source_xy[:, 1])
        keep = (tlon >= xlim[0]) & (tlon <= xlim[1]) & (tlat >= ylim[0]) & (tlat <= ylim[1])
        if keep.any():
            ax.scatter(tlon[keep], tlat[keep], s=9, c="black", edgecolors="white", linewidths=0.4, zorder=6)
            has_table = True
    ax.scatter([m.source_lon], [m.source_lat], marker="^", s=120, c="white", edgecolors="black",
               linewidths=1.0, zorder=8)  # fmt: skip
    ax.annotate("ship", (m.source_lon, m.source_lat), xytext=(7, -12), textcoords="offset points",
                fontsize=8, zorder=9,
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.8})  # fmt: skip

    frame_lonlat(ax, xlim, ylim, aspect_lat=m.source_lat)
    ax.set_title(_title(m, step), fontsize=9.5)
    cb = fig.colorbar(filled, ax=ax, shrink=0.8, pad=0.02)
    cb.set_label(f"{m.quantity_label} ({m.units.replace('uPa', 'µPa')})")
    entries: list[tuple[Any, str]] = [(Patch(fc="#bdbdbd", ec="#4d4d4d", lw=0.4), "land")]
    if has_no_field:
        entries.append(
            (Patch(fc="#f1efe9", ec="#9a958c", hatch="////", lw=0.4),
             "no field (TL table: behind land or beyond its radius)")
        )  # fmt: skip
    if has_shallow:
        entries.append((Patch(fc="#cfe0ea", ec="none"), f"water shallower than {m.depth_m:g} m (masked)"))
    if has_isobath:
        what = (
            "shallower: receiver 1 m above the seabed" if m.below_seabed == "seabed" else "shallower: masked"
        )
        entries.append(
            (Line2D([], [], color="#1f4e79", lw=0.8, ls="--"), f"{m.depth_m:g} m isobath ({what})")
        )
    entries += [
        (Line2D([], [], color="#00c8ff", lw=1.0), "lane corridor"),
        (
            (Line2D([], [], color="#222222", lw=2.0), Line2D([], [], color="white", lw=0.9, ls=(0, (6, 3)))),
            "outbound centreline",
        ),
    ]
    if has_table:
        entries.append(
            (Line2D([], [], ls="", marker="o", ms=3.5, mfc="black", mec="white"), "TL table sources")
        )
    entries.append((Line2D([], [], ls="", marker="^", ms=9, mfc="white", mec="black"), "ship (source)"))
    ax.legend(
        [h for h, _ in entries], [label for _, label in entries], loc="lower left", fontsize=7, framealpha=0.9
    )
    fig.tight_layout()
    return save_figure(fig, out, "map", dpi=dpi)


def _touches(
    bounds: tuple[float, float, float, float], xlim: tuple[float, float], ylim: tuple[float, float]
) -> bool:
    x0, y0, x1, y1 = bounds
    return not (x1 < xlim[0] or x0 > xlim[1] or y1 < ylim[0] or y0 > ylim[1])


def _title(m: TLMap, step_db: float) -> str:
    ns = "N" if m.source_lat >= 0 else "S"
    ew = "E" if m.source_lon >= 0 else "W"
    where = f"{abs(m.source_lat):.4f}°{ns} {abs(m.source_lon):.4f}°{ew}"
    line1 = f"{m.quantity_label[0].upper()}{m.quantity_label[1:]} at {m.depth_m:g} m depth"
    if m.band_hz is None:
        line1 += f" ({m.band_label.removeprefix('broadband ')}, {m.bands_hz.size} bands)"
    if m.ship is not None:
        s = m.ship
        model = get_model(m.source_model).title
        ship = f"ship: {s.ship_class}, {s.speed_kn:g} kn, {s.length_m:.0f} m ({model})"
        if m.source_level_db is not None:
            ship += f", SL {m.source_level_db:.1f} dB re 1 µPa m"
    else:
        ship = "source"
    line2 = f"{ship} at {where}"
    line3 = (
        f"TL model: {m.field_name}; {m.resolution_m:g} m cells, {m.radius_m / 1000:g} km radius; "
        f"filled contours every {step_db:g} dB, lines every {2 * step_db:g} dB"
    )
    return "\n".join([line1, line2, line3])
