"""Publishers and subscriptions for the twin's topic table (:data:`mute_console.sim.messages.TOPIC_TABLE`).

The ROS 2 type of every topic comes from the table, and every message is
filled from the same dict the MCAP recorder writes (:func:`~mute_console.ros.convert.to_message`).

QoS: reliable, keep last 10; the topics that change rarely and that a late
joiner needs at once (``/planner/route``, ``/planner/status``,
``/planner/constraints``) are latched (transient local, keep last 1):
subscribe to them with ``DurabilityPolicy.TRANSIENT_LOCAL`` to get the last
message on joining.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from mute_console.ros.convert import message_class, to_message
from mute_console.sim import messages as m

LATCHED_TOPICS: frozenset[str] = frozenset({"/planner/route", "/planner/status", "/planner/constraints"})
"""Published transient local: a subscriber joining later still gets the last message."""

STREAM_DEPTH = 10
"""History depth of the streaming topics (messages)."""


def qos_for(topic: str) -> QoSProfile:
    """The QoS the twin publishes ``topic`` with (and a subscriber should match)."""
    if topic in LATCHED_TOPICS:
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=STREAM_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


class TopicPublishers:
    """One publisher per output topic of a node, publishing message dicts.

    A streaming topic nobody subscribes to is not converted nor published
    (DDS would drop it anyway); latched topics are always published, for the
    subscribers that join later.
    """

    def __init__(self, node: Node, topics: Iterable[str]) -> None:
        self._publishers: dict[str, tuple[str, Any]] = {}
        for name in topics:
            spec = m.topic_spec(name)
            if spec.direction != "out":
                raise ValueError(f"{name} is an input topic, not published by the twin")
            cls = message_class(spec.ros_type)
            self._publishers[name] = (spec.ros_type, node.create_publisher(cls, name, qos_for(name)))
        self.counts: dict[str, int] = dict.fromkeys(self._publishers, 0)
        """Messages published per topic."""

    @property
    def topics(self) -> tuple[str, ...]:
        return tuple(self._publishers)

    def wanted(self, topic: str) -> bool:
        """True if a message on ``topic`` would reach someone (latched, or a subscriber is matched)."""
        return topic in LATCHED_TOPICS or self._publishers[topic][1].get_subscription_count() > 0

    def any_wanted(self) -> bool:
        """True if any of this node's topics is :meth:`wanted` (else skip building the messages)."""
        return any(self.wanted(t) for t in self._publishers)

    def publish(self, topic: str, message: m.Message) -> None:
        """Publish the dict ``message`` (ROS 2 field layout of ``topic``'s type) on ``topic``, if wanted."""
        if not self.wanted(topic):
            return
        ros_type, publisher = self._publishers[topic]
        publisher.publish(to_message(ros_type, message))
        self.counts[topic] += 1

    def publish_all(self, messages: dict[str, m.Message]) -> None:
        """Publish ``{topic: message}`` (the output of a :mod:`~mute_console.sim.messages` builder)."""
        for topic, message in messages.items():
            self.publish(topic, message)


def subscribe_input(node: Node, topic: str, callback: Callable[[Any], None]) -> Any:
    """Subscribe ``node`` to the input ``topic`` of the table (reliable, keep last 10)."""
    spec = m.topic_spec(topic)
    if spec.direction != "in":
        raise ValueError(f"{topic} is an output topic of the twin")
    return node.create_subscription(message_class(spec.ros_type), topic, callback, qos_for(topic))
