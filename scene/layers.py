"""All scene layers of the console, wired to the shared state.

Static layers (seabed, land, lanes) are sent once. The ship, whales and
noise overlay follow the state's ``ship`` and ``whales`` topics with light
updates; routes are redrawn when the session's voyage changes (a new plan or
a recording).
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import viser
from numpy.typing import NDArray

from mute_console.console.noise_map import NoiseMap
from mute_console.console.session import ConsoleSession
from mute_console.sim.state import ShipState, WhalesState
from scene.bathymetry import BathymetryLayer
from scene.camera import CameraControl
from scene.frame import SceneFrame
from scene.lanes import LanesLayer
from scene.noise import NoiseLayer
from scene.routes import RoutesLayer
from scene.ship import ShipLayer
from scene.whales import WhalesLayer

TRAIL_SPAN_S = 3600.0
LIVE_TRAIL_SAMPLES = 60


class SceneLayers:
    """The console's 3D scene for one session (see the module doc)."""

    def __init__(
        self,
        server: viser.ViserServer,
        session: ConsoleSession,
        *,
        exaggeration: float = 10.0,
        bathymetry_stride: int = 5,
        noise_half_width_m: float = 40_000.0,
        noise_cell_m: float = 1_000.0,
    ) -> None:
        env = session.env
        self.server = server
        self.session = session
        self.frame = SceneFrame.for_grid(env.grid)
        server.scene.set_up_direction("+z")
        server.scene.configure_fog(0.0, 1.0, enabled=False)  # the map is 200 km across: no depth fog
        server.scene.configure_default_lights(enabled=True, cast_shadow=False)
        # Image-based lighting costs ~100x more per frame than the default lights on software WebGL.
        server.scene.configure_environment_map(None)
        self.bathymetry = BathymetryLayer(
            server, env.grid, env.coastline, self.frame, exaggeration=exaggeration, stride=bathymetry_stride
        )
        self.lanes = LanesLayer(server, env.lanes, self.frame)
        self.routes = RoutesLayer(server, self.frame)
        self.ship = ShipLayer(server, self.frame)
        self.whales = WhalesLayer(server, self.frame)
        self.whales.exaggeration = exaggeration
        self.noise = NoiseLayer(
            server,
            NoiseMap(env.grid, session.field, half_width_m=noise_half_width_m, cell_m=noise_cell_m),
            self.frame,
        )
        self.noise.on_range(self._level_range)
        self.camera = CameraControl(server, self.frame)
        self._history: list[WhalesState] = []
        self._lock = threading.Lock()
        self.updates = 0
        session.state.subscribe("ship", self._on_ship)
        session.state.subscribe("whales", self._on_whales)
        session.on_voyage_changed(lambda _s: self._voyage_changed())
        self.show_routes()
        if session.state.ship is not None:
            self._on_ship("ship", session.state.ship)
        if session.state.whales is not None:
            self._on_whales("whales", session.state.whales)

    # -------------------------------------------------------------- updates
    def _on_ship(self, _topic: str, ship: ShipState | None) -> None:
        self.ship.update(ship)
        if ship is not None:
            self.noise.request(ship)
            self.camera.ship_moved(self.ship.position_km)
        self.updates += 1

    def _on_whales(self, _topic: str, whales: WhalesState | None) -> None:
        trails = self._trails(whales)
        self.whales.update(whales, trails)

    def _trails(self, whales: WhalesState | None) -> NDArray[np.float64] | None:
        if whales is None:
            return None
        trails = self.session.whale_trails(whales.t_s, TRAIL_SPAN_S)
        if trails is not None:
            return trails
        with self._lock:  # live: our own history of what the state showed
            self._history = [w for w in self._history if whales.t_s - TRAIL_SPAN_S <= w.t_s < whales.t_s]
            self._history.append(whales)
            self._history = self._history[-LIVE_TRAIL_SAMPLES:]
            history = list(self._history)
        out = np.full((whales.n, len(history), 2), np.nan)
        for k, w in enumerate(history):
            index = {wid: i for i, wid in enumerate(w.ids)}
            for r, wid in enumerate(whales.ids):
                if wid in index:
                    out[r, k] = w.xy_m[index[wid]]
        return out

    def _level_range(self, vmin: float, vmax: float, *_: Any) -> None:
        self.whales.level_range_db = (vmin, vmax)

    def speed_bounds_kn(self) -> tuple[float, float]:
        """Colour range of the routes (kn): the shown plan's speed bounds, else the constraints'."""
        plan = self.session.state.plan
        if plan is not None and self.session.mode != "replay":
            return float(plan.scenario.ship.speed_min_kn), float(plan.scenario.ship.speed_max_kn)
        c = self.session.state.constraints
        if c is not None:
            return c.speed_min_kn, c.speed_max_kn
        return 0.0, 20.0

    def _voyage_changed(self) -> None:
        self.show_routes()
        self.noise.level_range_db = None  # a new voyage: choose the overlay's colour range again

    def show_routes(self) -> None:
        self.routes.show(self.session.route_lines(), *self.speed_bounds_kn())

    def set_exaggeration(self, exaggeration: float) -> None:
        """Vertical exaggeration of depths (seabed and whales)."""
        self.bathymetry.set_exaggeration(exaggeration)
        self.whales.set_exaggeration(exaggeration)

    def close(self) -> None:
        self.noise.close()
