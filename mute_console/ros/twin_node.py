"""What every node of the bridge shares: sim time, the shared state, the ENU origin, clean unsubscribe."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from mute_console.sim import messages as m
from mute_console.sim.state import TwinState


class TwinNode(Node):
    """An rclpy node adapting one part of a :class:`TwinState`; runs on simulation time (``use_sim_time``)."""

    def __init__(self, name: str, state: TwinState, *, context: Context) -> None:
        super().__init__(
            name,
            context=context,
            parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)],
        )
        self.state = state
        self._unsubscribe: list[Callable[[], None]] = []
        self._origin: tuple[float, float] | None = None

    def watch(self, topic: str, callback: Callable[[str, Any], None]) -> None:
        """Subscribe to a state topic for the node's lifetime (the callback runs in the writer's thread)."""
        self._unsubscribe.append(self.state.subscribe(topic, callback))

    @property
    def origin(self) -> tuple[float, float]:
        """UTM 10N (m) of frame ``enu``: the scenario's departure point."""
        scenario = self.state.scenario
        if self._origin is None and scenario is not None:
            self._origin = m.enu_origin(scenario)
        return self._origin if self._origin is not None else (0.0, 0.0)

    def scenario_changed(self) -> None:
        """Forget the cached ENU origin (a new scenario departs elsewhere)."""
        self._origin = None

    def stop_watching(self) -> None:
        """Unsubscribe from the state (before the node is destroyed)."""
        for unsubscribe in self._unsubscribe:
            unsubscribe()
        self._unsubscribe.clear()
