"""The scheduler node: publishes the simulation clock on ``/clock`` and operator notices on ``/twin/notice``.

The simulation core is the scheduler that steps every agent; this node makes its
clock the ROS time of the graph: every node of the bridge (and any client
started with ``use_sim_time``) runs on it.
"""

from __future__ import annotations

from typing import Any

from rclpy.context import Context

from mute_console.ros.topics import TopicPublishers
from mute_console.ros.twin_node import TwinNode
from mute_console.sim import messages as m
from mute_console.sim.state import TwinState

CLOCK_TOPIC = "/clock"
NOTICE_TOPIC = "/twin/notice"


class SchedulerNode(TwinNode):
    """Node ``scheduler``: ``/clock`` at every simulation step, ``/twin/notice`` for each notice."""

    def __init__(self, state: TwinState, *, context: Context) -> None:
        super().__init__("scheduler", state, context=context)
        self.out = TopicPublishers(self, (CLOCK_TOPIC, NOTICE_TOPIC))
        self.watch("clock", self._on_clock)
        self.watch("notice", self._on_notice)

    def publish_current(self) -> None:
        """Publish what the state holds now (on start)."""
        self._on_clock("clock", self.state.clock)

    def _on_clock(self, _topic: str, t_s: float) -> None:
        self.out.publish(CLOCK_TOPIC, m.clock_message(t_s))

    def _on_notice(self, _topic: str, notice: Any) -> None:
        if notice is not None:
            self.out.publish(NOTICE_TOPIC, m.notice_message(notice))
