"""The planner node: the route and replan status out, the voyage constraints and replans in.

* Parameters ``eta_h`` (h), ``speed_min_kn`` and ``speed_max_kn`` (kn) mirror
  the state's :class:`~mute_console.sim.state.Constraints`. Setting them
  through the ROS parameter API validates the new values with
  :meth:`TwinState.set_constraints` (an invalid value is rejected, the reason in
  ``SetParametersResult.reason``, and nothing changes) and the simulation's
  planner agent replans on the changed constraints. A change made elsewhere (the
  console) is reflected in the parameters.
* Service ``/planner/replan`` (``std_srvs/srv/Trigger``) asks for a replan now.
* Topics ``/planner/route`` (``nav_msgs/Path``; pose stamps = planned times, the
  last one the ETA), ``/planner/status`` and ``/planner/constraints`` (JSON in
  ``std_msgs/String``), all latched.
"""

from __future__ import annotations

import math
import threading
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.context import Context
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from mute_console.errors import MuteError
from mute_console.ros.topics import TopicPublishers
from mute_console.ros.twin_node import TwinNode
from mute_console.sim import messages as m
from mute_console.sim.state import Constraints, ReplanStatus, TwinState

ROUTE_TOPIC = "/planner/route"
STATUS_TOPIC = "/planner/status"
CONSTRAINTS_TOPIC = "/planner/constraints"
REPLAN_SERVICE = "/planner/replan"
CONSTRAINT_PARAMETERS: dict[str, str] = {
    "eta_h": "voyage duration, departure to arrival (h)",
    "speed_min_kn": "lowest allowed speed over ground (kn)",
    "speed_max_kn": "highest allowed speed over ground (kn)",
}
"""The planner's parameters: one per field of :class:`Constraints`, with its description."""
_NUMERIC = (Parameter.Type.DOUBLE, Parameter.Type.INTEGER)


class PlannerNode(TwinNode):
    """Node ``planner``: constraint parameters, the replan service, route/status/constraints topics."""

    def __init__(self, state: TwinState, *, context: Context) -> None:
        super().__init__("planner", state, context=context)
        self.out = TopicPublishers(self, (ROUTE_TOPIC, STATUS_TOPIC, CONSTRAINTS_TOPIC))
        self._lock = threading.RLock()
        self._applying = False
        c = state.constraints
        for name, description in CONSTRAINT_PARAMETERS.items():
            # dynamic typing so that ``ros2 param set /planner eta_h 13`` (an integer) is accepted too;
            # the on-set callback checks the type itself.
            self.declare_parameter(
                name,
                float(getattr(c, name)) if c is not None else math.nan,
                ParameterDescriptor(name=name, type=ParameterType.PARAMETER_DOUBLE, description=description,
                                    dynamic_typing=True),
            )  # fmt: skip
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._service = self.create_service(Trigger, REPLAN_SERVICE, self._on_replan_service)
        self.watch("constraints", self._on_constraints)
        self.watch("plan", self._on_plan)
        self.watch("replan", self._on_replan)
        self.watch("scenario", lambda _t, _v: self.scenario_changed())

    def publish_current(self) -> None:
        """Publish what the state holds now (on start)."""
        if self.state.constraints is not None:
            self._on_constraints("constraints", self.state.constraints)
        if self.state.plan is not None:
            self._on_plan("plan", self.state.plan)
        self._on_replan("replan", self.state.replan)

    # ------------------------------------------------------------ parameters in
    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        changes: dict[str, float] = {}
        for p in parameters:
            if p.name not in CONSTRAINT_PARAMETERS:
                continue
            if p.type_ not in _NUMERIC:
                return SetParametersResult(
                    successful=False, reason=f"{p.name} must be a number, got {p.type_.name.lower()}"
                )
            changes[p.name] = float(p.value)
        if not changes:
            return SetParametersResult(successful=True)
        with self._lock:
            current = self.state.constraints
            if current is not None and all(getattr(current, k) == v for k, v in changes.items()):
                return SetParametersResult(successful=True)  # already the state's (e.g. our own sync)
            self._applying = True
            try:
                new = self.state.set_constraints(None, **changes)
            except MuteError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            finally:
                self._applying = False
        self.get_logger().info(f"constraints changed by parameter: {_describe(new)}")
        return SetParametersResult(successful=True)

    def _on_constraints(self, _topic: str, constraints: Constraints) -> None:
        self.out.publish(CONSTRAINTS_TOPIC, m.constraints_message(constraints))
        with self._lock:
            if self._applying:
                return  # the change came from our own parameters
            stale = [
                Parameter(name, Parameter.Type.DOUBLE, float(getattr(constraints, name)))
                for name in CONSTRAINT_PARAMETERS
                if self.get_parameter(name).value != getattr(constraints, name)
            ]
            if stale:
                self.set_parameters(stale)

    # ------------------------------------------------------------ replan service
    def _on_replan_service(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self.state.scenario is None:
            response.success, response.message = False, "no scenario loaded: nothing to replan"
            return response
        self.state.request_replan("service")
        response.success, response.message = True, "replan requested"
        return response

    # ------------------------------------------------------------ topics out
    def _on_plan(self, _topic: str, plan: Any) -> None:
        voyage = m.route_voyage(plan) if plan is not None else None
        if voyage is not None:
            t_s = float(self.state.clock)
            self.out.publish(ROUTE_TOPIC, m.voyage_route_message(voyage, self.origin, t_s))

    def _on_replan(self, _topic: str, status: ReplanStatus) -> None:
        self.out.publish(STATUS_TOPIC, m.replan_message(status))


def _describe(c: Constraints) -> str:
    return f"eta_h={c.eta_h:g} h, speed {c.speed_min_kn:g}-{c.speed_max_kn:g} kn"
