"""Received levels from one ship position on a grid of receivers (the console overlay, ``mute tl map``).

:func:`received_level_grid` puts a receiver at one depth (m) at the centre of
every cell of a regular UTM 10N grid and asks a
:class:`~mute_console.acoustics.tl_field.TransmissionLossField` for the band
TL from the ship to all of them in one call; with the ship's band source
levels (dB re 1 uPa m) :meth:`ReceivedGrid.level_db` gives the received level
NL = SL - TL in one band or broadband (power sum over bands), dB re 1 uPa.

Which cells get a receiver, and where:

* land cells of the bathymetry grid and points off it get none;
* shallow water: the receiver stands for a whale, so it follows the whales'
  rule (:func:`~mute_console.whales.depth.depth_over_seabed`, the rule the
  exposure of every planned voyage uses): where the seabed (bilinear water
  depth, m) is less than 1 m below the requested depth, the receiver moves up
  to 1 m above the seabed, never above 1 m unless the requested depth is.
  :attr:`ReceivedGrid.moved` marks those cells;
* where the field knows no propagation path (its ``cap_db``: behind land along
  a table's radials, beyond the table radius) the level is NaN and
  :meth:`ReceivedGrid.no_field` says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.acoustics.bands import BandSet, power_sum_db
from mute_console.acoustics.tl_field import TransmissionLossField, no_field
from mute_console.data.bathymetry import BathymetryGrid
from mute_console.errors import MuteError
from mute_console.whales.depth import depth_over_seabed


@dataclass(frozen=True)
class ReceivedGrid:
    """TL and received level from a ship at receivers on a grid; ``[iy, ix]`` at ``(x_m[ix], y_m[iy])``."""

    x_m: NDArray[np.float64]
    """Cell-centre eastings (m), (nx,)."""
    y_m: NDArray[np.float64]
    """Cell-centre northings (m), (ny,)."""
    depth_m: float
    """Requested receiver depth (m)."""
    seabed_m: NDArray[np.float64]
    """Bilinear water depth (m), (ny, nx); 0 on land, NaN off the grid."""
    water: NDArray[np.bool_]
    """(ny, nx): cells with a receiver (water on the grid, inside the requested area)."""
    receiver_depth_m: NDArray[np.float64]
    """(ny, nx): the depth each receiver is at (m, the shallow-water rule applied); NaN without one."""
    tl_db: NDArray[np.float64]
    """Band TL (dB) at the receivers, (n_receiver, n_band), in row-major order of :attr:`water`."""
    bands: BandSet
    source_band_db: NDArray[np.float64] | None
    """The ship's band source levels (dB re 1 uPa m), (n_band,); None for a TL-only grid."""
    cap_field: TransmissionLossField
    """The field, for its "no path" cap (:func:`~mute_console.acoustics.tl_field.no_field`)."""

    @property
    def moved(self) -> NDArray[np.bool_]:
        """(ny, nx): receivers the shallow-water rule moved above the requested depth."""
        return self.water & (np.nan_to_num(self.receiver_depth_m, nan=self.depth_m) < self.depth_m)

    def to_grid(self, values: ArrayLike) -> NDArray[np.float64]:
        """Per-receiver ``values`` (n_receiver,) on the grid, (ny, nx); NaN without a receiver."""
        out = np.full(self.water.shape, np.nan)
        out[self.water] = values
        return out

    def no_field(self, band: int | None = None) -> NDArray[np.bool_]:
        """(ny, nx): receivers without a propagation path in ``band`` (None: in every band)."""
        out = np.zeros(self.water.shape, dtype=bool)
        out[self.water] = no_field(self.cap_field, self.tl_db, band)
        return out

    def received_db(self, band: int | None = None) -> NDArray[np.float64]:
        """Received level (dB re 1 uPa) at the receivers, (n_receiver,): band ``band`` or broadband (None)."""
        if self.source_band_db is None:
            raise MuteError("a received level needs the ship's source levels")
        if band is None:
            return power_sum_db(self.source_band_db[None, :] - self.tl_db, axis=-1)
        return self.source_band_db[band] - self.tl_db[:, band]

    def level_db(self, band: int | None = None) -> NDArray[np.float64]:
        """(ny, nx) received level (dB re 1 uPa) in ``band`` or broadband (None); NaN without a receiver
        or a propagation path."""
        cut = no_field(self.cap_field, self.tl_db, band)
        return self.to_grid(np.where(cut, np.nan, self.received_db(band)))


def received_level_grid(
    grid: BathymetryGrid,
    field: TransmissionLossField,
    source_xy: ArrayLike,
    x_m: ArrayLike,
    y_m: ArrayLike,
    depth_m: float,
    source_band_db: ArrayLike | None = None,
    *,
    within: NDArray[np.bool_] | None = None,
) -> ReceivedGrid:
    """TL (and, with ``source_band_db``, received level) from a ship at ``source_xy`` (UTM m).

    Receivers at ``depth_m`` (m) at the cell centres ``x_m`` (nx,) x ``y_m`` (ny,) (UTM m)
    that are water on ``grid`` and inside ``within`` ((ny, nx), default everywhere),
    moved up in shallow water by the whales' rule (module docstring). One
    ``field.tl_db`` call. ``source_band_db``: the ship's band source levels
    (dB re 1 uPa m) in ``field.bands``.
    """
    xs, ys = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
    X, Y = np.meshgrid(xs, ys)
    seabed = grid.depth_xy(X, Y)
    water = grid.is_water_xy(X, Y) & np.isfinite(seabed)
    if within is not None:
        water &= np.asarray(within, dtype=bool)
    z = np.full(X.shape, np.nan)
    z[water] = depth_over_seabed(np.full(int(water.sum()), float(depth_m)), seabed[water])
    rcv = np.column_stack([X[water], Y[water]])
    n_band = len(field.bands)
    tl = np.empty((0, n_band))
    if rcv.shape[0]:
        ship = np.asarray(source_xy, dtype=float).reshape(2)
        tl = np.asarray(field.tl_db(ship, rcv, z[water]), dtype=float).reshape(rcv.shape[0], n_band)
    source = None
    if source_band_db is not None:
        source = np.asarray(source_band_db, dtype=float)
        if source.shape != (n_band,):
            raise MuteError(f"ship source levels have {source.size} bands, the TL field {n_band}")
    return ReceivedGrid(
        x_m=xs, y_m=ys, depth_m=float(depth_m), seabed_m=seabed, water=water, receiver_depth_m=z,
        tl_db=tl, bands=field.bands, source_band_db=source, cap_field=field,
    )  # fmt: skip
