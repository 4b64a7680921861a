"""A ROS 2 client of a running twin: subscribes to its topics, sets planner parameters, sends inputs.

What an external tool (a bridge system, a PAM detector, a dashboard) does with
the twin, in one class; the tests and ``bench/bench_ros.py`` use it from a
separate process. Received messages are kept per topic with their wall-clock
receipt time (``time.time()``, s). Run ``python -m mute_console.ros.client
--duration 10`` to print every received message as one JSON line
``{"topic", "stamp_s", "received_s"}`` on stdout (after a ``{"ready": true}`` line).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from mute_console.ros.bridge import DEFAULT_RMW
from mute_console.sim import messages as m

DEFAULT_TOPICS: tuple[str, ...] = tuple(t.name for t in m.OUTPUT_TOPICS)


@dataclass(frozen=True)
class Received:
    """One received message and when it arrived (wall clock, s since the epoch)."""

    topic: str
    message: Any
    received_s: float

    @property
    def stamp_s(self) -> float | None:
        """The header stamp (simulation s; a MarkerArray's first marker's), ``/clock``'s time, else None."""
        msg = self.message
        if hasattr(msg, "header"):
            return m.stamp_to_s(msg.header.stamp)
        if hasattr(msg, "clock"):
            return m.stamp_to_s(msg.clock)
        if getattr(msg, "markers", None):
            return m.stamp_to_s(msg.markers[0].header.stamp)
        return None


class TwinClient:
    """A node ``mute_client_<pid>`` on ``domain_id`` subscribed to ``topics``, spinning in a thread."""

    def __init__(self, domain_id: int | None = None, topics: Iterable[str] = DEFAULT_TOPICS) -> None:
        os.environ.setdefault("RMW_IMPLEMENTATION", DEFAULT_RMW)
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from mute_console.ros.convert import message_class
        from mute_console.ros.topics import qos_for

        self._context = rclpy.Context()
        rclpy.init(context=self._context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f"mute_client_{os.getpid()}", context=self._context)
        self._cond = threading.Condition()
        self._received: dict[str, list[Received]] = {}
        self._publishers: dict[str, Any] = {}
        for name in topics:
            spec = m.topic_spec(name)
            self._received[name] = []
            self.node.create_subscription(
                message_class(spec.ros_type), name, self._receiver(name), qos_for(name)
            )
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, name="twin-client", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        try:
            self._executor.spin()
        except ExternalShutdownException:
            return

    def _receiver(self, topic: str) -> Callable[[Any], None]:
        def receive(msg: Any) -> None:
            item = Received(topic, msg, time.time())
            with self._cond:
                self._received[topic].append(item)
                self._cond.notify_all()

        return receive

    # ------------------------------------------------------------ reading
    def received(self, topic: str) -> list[Received]:
        """Everything received on ``topic`` so far, oldest first."""
        with self._cond:
            return list(self._received[topic])

    def wait_for(
        self, topic: str, predicate: Callable[[Any], bool] | None = None, *, timeout_s: float = 30.0,
        after: float | None = None,
    ) -> Any:  # fmt: skip
        """The first message on ``topic`` (received after wall time ``after``) that ``predicate`` accepts.

        Raises TimeoutError after ``timeout_s`` (wall s).
        """
        deadline = time.monotonic() + timeout_s
        seen = 0
        with self._cond:
            while True:
                items = self._received[topic]
                for item in items[seen:]:
                    if (after is None or item.received_s >= after) and (
                        predicate is None or predicate(item.message)
                    ):
                        return item.message
                seen = len(items)
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(
                        f"no matching message on {topic} within {timeout_s:g} s ({seen} received)"
                    )
                self._cond.wait(left)

    # ------------------------------------------------------------ planner control
    def _call(self, srv_type: type, name: str, request: Any, timeout_s: float) -> Any:
        client = self.node.create_client(srv_type, name)
        try:
            if not client.wait_for_service(timeout_sec=timeout_s):
                raise TimeoutError(f"service {name} not available within {timeout_s:g} s")
            future = client.call_async(request)
            done = threading.Event()
            future.add_done_callback(lambda _f: done.set())
            if not done.wait(timeout_s):
                raise TimeoutError(f"service {name} did not answer within {timeout_s:g} s")
            return future.result()
        finally:
            self.node.destroy_client(client)

    def set_parameters(self, node: str = "planner", *, timeout_s: float = 30.0, **values: Any) -> list[Any]:
        """Set parameters of a twin node through the ROS parameter API; one ``SetParametersResult`` each."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        request = SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg() for name, value in values.items()]
        )
        return list(self._call(SetParameters, f"/{node}/set_parameters", request, timeout_s).results)

    def get_parameters(self, *names: str, node: str = "planner", timeout_s: float = 30.0) -> dict[str, Any]:
        """Current values of parameters of a twin node."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python

        request = GetParameters.Request(names=list(names))
        response = self._call(GetParameters, f"/{node}/get_parameters", request, timeout_s)
        return {n: parameter_value_to_python(v) for n, v in zip(names, response.values, strict=True)}

    def request_replan(self, *, timeout_s: float = 30.0) -> Any:
        """Call the ``/planner/replan`` Trigger service; its response (``success``, ``message``)."""
        from std_srvs.srv import Trigger

        return self._call(Trigger, "/planner/replan", Trigger.Request(), timeout_s)

    # ------------------------------------------------------------ inputs
    def publish(self, topic: str, message: m.Message) -> None:
        """Publish a message dict on an input topic (``/ship/external_fix``, ``/whales/detections``)."""
        from mute_console.ros.convert import message_class, to_message
        from mute_console.ros.topics import qos_for

        spec = m.topic_spec(topic)
        if topic not in self._publishers:
            self._publishers[topic] = self.node.create_publisher(
                message_class(spec.ros_type), topic, qos_for(topic)
            )
        self._publishers[topic].publish(to_message(spec.ros_type, message))

    def subscriber_count(self, topic: str) -> int:
        """How many subscribers (the twin's nodes) this client's publisher on ``topic`` has matched."""
        publisher = self._publishers.get(topic)
        return 0 if publisher is None else int(publisher.get_subscription_count())

    def close(self) -> None:
        """Stop spinning and shut the client's context down."""
        self._executor.shutdown(timeout_sec=2.0)
        self._thread.join(timeout=5.0)
        self.node.destroy_node()
        self._context.try_shutdown()

    def __enter__(self) -> TwinClient:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


def main(argv: Sequence[str] | None = None) -> int:
    """Print every message received on the twin's topics as JSON lines for ``--duration`` wall seconds."""
    parser = argparse.ArgumentParser(prog="python -m mute_console.ros.client", description=main.__doc__)
    parser.add_argument(
        "--domain-id", type=int, default=None, help="ROS domain (default: ROS_DOMAIN_ID or 0)"
    )
    parser.add_argument("--duration", type=float, default=10.0, help="how long to listen (wall s)")
    parser.add_argument(
        "--idle-exit", type=float, default=None, metavar="S",
        help="stop once nothing arrived for S wall s (after the first message)",
    )  # fmt: skip
    parser.add_argument("--topics", nargs="+", default=list(DEFAULT_TOPICS), help="topics to listen to")
    args = parser.parse_args(argv)
    unknown = [t for t in args.topics if t not in DEFAULT_TOPICS]
    if unknown:
        print(f"error: {unknown[0]} is not an output topic of the twin", file=sys.stderr)
        return 2
    client = TwinClient(args.domain_id, args.topics)
    print(json.dumps({"ready": True}), flush=True)
    seen = dict.fromkeys(args.topics, 0)
    end = time.monotonic() + args.duration
    last: float | None = None
    try:
        while time.monotonic() < end:
            time.sleep(0.05)
            for topic in args.topics:
                items = client.received(topic)
                for item in items[seen[topic] :]:
                    line = {"topic": topic, "stamp_s": item.stamp_s, "received_s": item.received_s}
                    sys.stdout.write(json.dumps(line) + "\n")
                    last = time.monotonic()
                seen[topic] = len(items)
            if args.idle_exit is not None and last is not None and time.monotonic() - last > args.idle_exit:
                break
        sys.stdout.flush()
    finally:
        client.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
