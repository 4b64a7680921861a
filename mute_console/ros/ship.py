"""The ship node: publishes the ship's ``/ship/*`` topics and takes an external fix on ``/ship/external_fix``.

Input: ``sensor_msgs/NavSatFix`` from a real bridge system's GNSS. Its
latitude/longitude move the simulated ship (the ship agent dead-reckons between
fixes); ``header.stamp`` is simulation time (a zero stamp means "now"). A fix
with ``status.status`` = STATUS_NO_FIX (-1), or a non-finite or out-of-range
position, is dropped with a warning.
"""

from __future__ import annotations

import math
from typing import Any

from rclpy.context import Context

from mute_console.errors import MuteError
from mute_console.ros.topics import TopicPublishers, subscribe_input
from mute_console.ros.twin_node import TwinNode
from mute_console.sim import messages as m
from mute_console.sim.state import ShipState, TwinState

EXTERNAL_FIX_TOPIC = "/ship/external_fix"
NAVSAT_STATUS_NO_FIX = -1


class ShipNode(TwinNode):
    """Node ``ship``: ship fix, ENU pose, speed (kn), heading (deg), source level (dB re 1 uPa m)."""

    def __init__(self, state: TwinState, *, context: Context) -> None:
        super().__init__("ship", state, context=context)
        self.out = TopicPublishers(self, [t.name for t in m.topics_from("ship")])
        self.fixes_received = 0
        """External fixes accepted and handed to the ship agent."""
        self._fix_sub = subscribe_input(self, EXTERNAL_FIX_TOPIC, self._on_external_fix)
        self.watch("ship", self._on_ship)
        self.watch("scenario", lambda _t, _v: self.scenario_changed())

    def publish_current(self) -> None:
        """Publish what the state holds now (on start)."""
        if self.state.ship is not None:
            self._on_ship("ship", self.state.ship)

    def _on_ship(self, _topic: str, ship: ShipState) -> None:
        if self.out.any_wanted():
            self.out.publish_all(m.ship_messages(ship, self.origin))

    def _on_external_fix(self, msg: Any) -> None:
        if msg.status.status == NAVSAT_STATUS_NO_FIX:
            self.get_logger().warning("external fix dropped: status NO_FIX")
            return
        lat, lon = float(msg.latitude), float(msg.longitude)
        if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90.0 and abs(lon) <= 180.0):
            self.get_logger().warning(f"external fix dropped: bad position {lat!r}, {lon!r}")
            return
        try:
            fix = m.ship_fix_from_message(msg)
        except MuteError as exc:
            self.get_logger().warning(f"external fix dropped: {exc}")
            return
        self.state.submit_ship_fix(fix)
        self.fixes_received += 1
