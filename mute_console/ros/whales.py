"""The whales node: publishes the ``/whales/*`` topics and takes detections on ``/whales/detections``.

Input (a passive acoustic monitoring system): one ``sensor_msgs/NavSatFix``
per detected whale; ``header.frame_id`` is the whale id (an existing id such as
``W2`` updates that whale, a new id adds one), latitude/longitude its position
(deg), ``altitude`` = -depth (m; NaN or >= 0 means the default depth), and
``header.stamp`` simulation time (zero = "now"). Messages without an id, or
with a non-finite or out-of-range position, are dropped with a warning.
"""

from __future__ import annotations

import math
from typing import Any

from rclpy.context import Context

from mute_console.errors import MuteError
from mute_console.ros.topics import TopicPublishers, subscribe_input
from mute_console.ros.twin_node import TwinNode
from mute_console.sim import messages as m
from mute_console.sim.state import TwinState, WhalesState

DETECTIONS_TOPIC = "/whales/detections"


class WhalesNode(TwinNode):
    """Node ``whales``: poses (ENU, z = -depth), markers, received levels, band levels, cumulative SEL."""

    def __init__(self, state: TwinState, *, context: Context) -> None:
        super().__init__("whales", state, context=context)
        self.out = TopicPublishers(self, [t.name for t in m.topics_from("whales")])
        self.detections_received = 0
        """Detections accepted and handed to the whale agent."""
        self._detection_sub = subscribe_input(self, DETECTIONS_TOPIC, self._on_detection)
        self.watch("whales", self._on_whales)
        self.watch("scenario", lambda _t, _v: self.scenario_changed())

    def publish_current(self) -> None:
        """Publish what the state holds now (on start)."""
        if self.state.whales is not None:
            self._on_whales("whales", self.state.whales)

    def _on_whales(self, _topic: str, whales: WhalesState) -> None:
        if self.out.any_wanted():
            self.out.publish_all(m.whales_messages(whales, self.origin))

    def _on_detection(self, msg: Any) -> None:
        lat, lon = float(msg.latitude), float(msg.longitude)
        if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90.0 and abs(lon) <= 180.0):
            self.get_logger().warning(f"whale detection dropped: bad position {lat!r}, {lon!r}")
            return
        try:
            detection = m.detection_from_message(msg)
        except MuteError as exc:
            self.get_logger().warning(f"whale detection dropped: {exc}")
            return
        self.state.submit_detection(detection)
        self.detections_received += 1
