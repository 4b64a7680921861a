"""The received-level overlay: a coloured, semi-transparent image of the noise around the ship.

For the ship at the current time, :class:`~mute_console.console.noise_map.NoiseMap`
gives the received level (dB re 1 uPa) at the chosen receiver depth and band
(or broadband) on a window around the ship; it is drawn as an RGBA image
just above the sea surface. Maps are computed in a worker thread that only
ever works on the newest request, so scrubbing never waits for them. The
colour legend (dB re 1 uPa) is HTML for the GUI panel.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

import matplotlib
import numpy as np
import viser
from numpy.typing import NDArray

from mute_console.console.noise_map import BROADBAND, NoiseMap, NoiseRaster
from mute_console.sim.state import ShipState
from scene.frame import M_PER_UNIT, SceneFrame

log = logging.getLogger(__name__)

LEVEL_CMAP = "inferno"
OVERLAY_Z_KM = 0.01
OVERLAY_ALPHA = 0.6

RangeCallback = Callable[[float, float, str, float], None]


def level_colours(level_db: NDArray[np.float64], vmin_db: float, vmax_db: float) -> NDArray[np.uint8]:
    """RGBA (uint8) of :data:`LEVEL_CMAP` for levels (dB); NaN is fully transparent."""
    level = np.asarray(level_db, dtype=float)
    frac = np.clip((level - vmin_db) / max(vmax_db - vmin_db, 1e-9), 0.0, 1.0)
    rgba = (np.asarray(matplotlib.colormaps[LEVEL_CMAP](np.nan_to_num(frac))) * 255).round()
    rgba[..., 3] = np.where(np.isfinite(level), OVERLAY_ALPHA * 255, 0)
    return rgba.astype(np.uint8)


def raster_image(raster: NoiseRaster, vmin_db: float, vmax_db: float) -> NDArray[np.uint8]:
    """The raster as an RGBA image, north up (row 0 = northernmost cells)."""
    return np.ascontiguousarray(level_colours(raster.level_db, vmin_db, vmax_db)[::-1])


def legend_html(vmin_db: float, vmax_db: float, label: str, depth_m: float) -> str:
    """HTML colour bar for the overlay (dB re 1 uPa)."""
    stops = ", ".join(
        f"rgb({r},{g},{b})"
        for r, g, b, _ in level_colours(np.linspace(vmin_db, vmax_db, 9), vmin_db, vmax_db)
    )
    mid = 0.5 * (vmin_db + vmax_db)
    return (
        '<div style="font-size:0.75em;padding:0 0.6em">'
        f"received level, {label} at {depth_m:g} m (dB re 1 uPa)"
        f'<div style="height:0.7em;background:linear-gradient(to right,{stops})"></div>'
        f'<div style="display:flex;justify-content:space-between"><span>{vmin_db:g}</span>'
        f"<span>{mid:g}</span><span>{vmax_db:g}</span></div></div>"
    )


class NoiseLayer:
    """The overlay node; :meth:`request` queues the ship state, a worker thread draws the newest one."""

    def __init__(self, server: viser.ViserServer, noise_map: NoiseMap, frame: SceneFrame) -> None:
        self.server = server
        self.noise_map = noise_map
        self.frame = frame
        self.depth_m = 10.0
        self.band = BROADBAND
        self.level_range_db: tuple[float, float] | None = None
        self.enabled = True
        self.node: viser.ImageHandle | None = None
        self.last: NoiseRaster | None = None
        self.drawn = 0
        self._pending: ShipState | None = None
        self._latest_ship: ShipState | None = None
        self._cv = threading.Condition()
        self._closed = False
        self._on_range: list[RangeCallback] = []
        self._worker = threading.Thread(target=self._loop, name="mute-noise-overlay", daemon=True)
        self._worker.start()

    # ------------------------------------------------------------ control
    def request(self, ship: ShipState | None) -> None:
        """Draw the overlay for ``ship`` (the newest request wins)."""
        if ship is None:
            return
        with self._cv:
            self._latest_ship = ship
            if self.enabled:
                self._pending = ship
                self._cv.notify()

    def set_options(self, *, depth_m: float | None = None, band: int | None = None) -> None:
        """New receiver depth (m) or band; the colour range is chosen again from the next map."""
        if depth_m is not None:
            self.depth_m = float(depth_m)
        if band is not None:
            self.band = int(band)
        self.level_range_db = None
        self.request(self._latest_ship)

    def set_enabled(self, enabled: bool) -> None:
        self.enabled = bool(enabled)
        if self.node is not None:
            self.node.visible = self.enabled
        if enabled:
            self.request(self._latest_ship)

    def on_range(self, callback: RangeCallback) -> None:
        """``callback(vmin_db, vmax_db, label, depth_m)`` when the colour range is (re)chosen."""
        self._on_range.append(callback)

    def draw_now(self, ship: ShipState) -> NoiseRaster:
        """Compute and draw the overlay for ``ship`` in this thread (the worker uses this too)."""
        from mute_console.console.noise_map import level_range_db

        raster = self.noise_map.received(ship, self.depth_m, self.band)
        if self.level_range_db is None:
            self.level_range_db = level_range_db(raster)
            for cb in list(self._on_range):
                cb(*self.level_range_db, raster.label, raster.depth_m)
        image = raster_image(raster, *self.level_range_db)
        cx, cy = raster.centre_xy_m
        position = tuple(self.frame.xyz(cx, cy, OVERLAY_Z_KM))
        if self.node is None:
            self.node = self.server.scene.add_image(
                "/voyage/noise", image, raster.width_m / M_PER_UNIT, raster.height_m / M_PER_UNIT,
                format="png", position=position, cast_shadow=False, receive_shadow=False,
                visible=self.enabled,
            )  # fmt: skip
        else:
            self.node.image = image
            self.node.position = position
        self.last = raster
        self.drawn += 1
        return raster

    def close(self) -> None:
        with self._cv:
            self._closed = True
            self._cv.notify()

    # ------------------------------------------------------------- worker
    def _loop(self) -> None:
        while True:
            with self._cv:
                while self._pending is None and not self._closed:
                    self._cv.wait()
                if self._closed:
                    return
                ship, self._pending = self._pending, None
            try:
                self.draw_now(ship)
            except Exception:
                log.exception("noise overlay failed")
