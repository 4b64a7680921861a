"""Received-level maps around the ship: what the noise overlay of the console shows.

For the ship at one instant (its position and band source levels, dB re
1 uPa m), :class:`NoiseMap` evaluates the received level at every cell of a
square window centred on the ship, at one receiver depth (m), in one band or
broadband: NL = SL - TL with the TL from any
:class:`~mute_console.acoustics.tl_field.TransmissionLossField`, through
:func:`~mute_console.planning.received_grid.received_level_grid` (the same
numbers as ``mute tl map``). In water shallower than the receiver depth the
receiver moves up as a whale would (to 1 m above the seabed). Cells on land,
off the grid or where the field knows no propagation path (a table's radials
stop at land: the island shadows of the Nx2D model) are NaN;
:attr:`NoiseRaster.no_field` marks the last. The window snaps to whole cells,
so consecutive maps line up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mute_console.acoustics.tl_field import TransmissionLossField
from mute_console.console.levels import fit_scale_db
from mute_console.data.bathymetry import BathymetryGrid
from mute_console.errors import MuteError
from mute_console.planning.received_grid import received_level_grid
from mute_console.sim.state import ShipState

BROADBAND = -1
"""Band index meaning the broadband (power sum over bands) level."""


@dataclass(frozen=True)
class NoiseRaster:
    """Received level (dB re 1 uPa) on a regular window, ``level_db[iy, ix]`` at ``(x_m[ix], y_m[iy])``."""

    x_m: NDArray[np.float64]
    """Cell-centre eastings (m), ascending, (nx,)."""
    y_m: NDArray[np.float64]
    """Cell-centre northings (m), ascending, (ny,)."""
    level_db: NDArray[np.float64]
    """(ny, nx); NaN where there is no receiver (land, off grid) or no field."""
    cell_m: float
    depth_m: float
    band: int
    """Band index into the field's bands, or :data:`BROADBAND`."""
    label: str
    """``"broadband"`` or ``"630 Hz"``."""
    t_s: float
    no_field: NDArray[np.bool_] | None = None
    """(ny, nx); True on water cells where the field has no propagation path (None: no such cell)."""

    @property
    def centre_xy_m(self) -> tuple[float, float]:
        return float(0.5 * (self.x_m[0] + self.x_m[-1])), float(0.5 * (self.y_m[0] + self.y_m[-1]))

    @property
    def width_m(self) -> float:
        return float(self.x_m.size * self.cell_m)

    @property
    def height_m(self) -> float:
        return float(self.y_m.size * self.cell_m)


class NoiseMap:
    """Received-level windows of ``half_width_m`` around the ship, ``cell_m`` cells (m)."""

    def __init__(
        self,
        grid: BathymetryGrid,
        field: TransmissionLossField,
        *,
        half_width_m: float = 40_000.0,
        cell_m: float = 1_000.0,
    ) -> None:
        if not (cell_m > 0 and half_width_m >= cell_m):
            raise MuteError("noise map needs cell_m > 0 and half_width_m >= cell_m")
        self.grid = grid
        self.field = field
        self.cell_m = float(cell_m)
        self.n_half = math.ceil(half_width_m / cell_m)
        k = np.arange(-self.n_half, self.n_half + 1, dtype=float) * self.cell_m
        self._offsets = k

    @property
    def band_labels(self) -> list[str]:
        """``"broadband"`` then one label per band of the field (nominal centre, Hz)."""
        nominal = self.field.bands.nominal_hz
        return ["broadband", *[f"{f:g} Hz" for f in nominal]]

    def band_index(self, label: str) -> int:
        """Band index of a label from :attr:`band_labels` (:data:`BROADBAND` for broadband)."""
        labels = self.band_labels
        if label not in labels:
            raise MuteError(f"unknown band {label!r}; choose broadband or one of the field's bands")
        return labels.index(label) - 1

    def received(self, ship: ShipState, depth_m: float = 10.0, band: int = BROADBAND) -> NoiseRaster:
        """The received-level window for ``ship`` at receiver ``depth_m`` (m), in ``band``."""
        n_band = len(self.field.bands)
        if band != BROADBAND and not 0 <= band < n_band:
            raise MuteError(f"band index {band} out of range 0..{n_band - 1}")
        source = np.asarray(ship.source_band_db, dtype=float)
        if source.shape != (n_band,):
            raise MuteError(f"ship source levels have {source.size} bands, the TL field {n_band}")
        cx = round(ship.x_m / self.cell_m) * self.cell_m
        cy = round(ship.y_m / self.cell_m) * self.cell_m
        xs, ys = cx + self._offsets, cy + self._offsets
        rg = received_level_grid(self.grid, self.field, (ship.x_m, ship.y_m), xs, ys, depth_m, source)
        which = None if band == BROADBAND else band
        level = rg.level_db(which)
        cut = rg.no_field(which)
        silent = cut if cut.any() else None
        return NoiseRaster(
            x_m=xs, y_m=ys, level_db=level, cell_m=self.cell_m, depth_m=float(depth_m), band=int(band),
            label=self.band_labels[band + 1], t_s=float(ship.t_s), no_field=silent,
        )  # fmt: skip


def level_range_db(
    raster: NoiseRaster, min_span_db: float = 20.0, step_db: float = 5.0
) -> tuple[float, float]:
    """A colour range fitted to ``raster`` (dB): :func:`~mute_console.console.levels.fit_scale_db`."""
    return fit_scale_db(raster.level_db, min_span_db, step_db)
