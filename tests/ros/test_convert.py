"""Live topics carry what the recording carries: one conversion of messages.py dicts to rclpy messages."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from mute_console.io.mcap_writer import cdr_encoder
from mute_console.ros.convert import message_class, to_dict, to_message
from mute_console.scenario import load_scenario
from mute_console.sim import messages as m
from mute_console.sim.state import Constraints, Notice, ReplanStatus, ShipState, WhalesState

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def every_output_message() -> dict[str, m.Message]:
    """One message dict per output topic of the table, built from state snapshots by messages.py."""
    scenario = load_scenario("scenarios/C1M2.yaml")
    o = m.enu_origin(scenario)
    bands = np.linspace(150.0, 175.0, 30)
    ship = ShipState(1234.5, o[0] + 1500.0, o[1] - 800.0, 49.28, -123.11, 251.5, 12.7, bands, 191.97)
    xy = np.array([[o[0] + 5e3, o[1] - 2e4], [o[0] + 1e4, o[1] - 3e4], [o[0] + 2e4, o[1] - 4e4]])
    whales = WhalesState(
        1234.5, ("W1", "W2", "PAM7"), xy, np.array([49.1, 49.0, 48.9]), np.array([-123.2, -123.3, -123.4]),
        np.array([5.0, 20.0, 1.0]), np.array([120.5, 110.25, float("nan")]), np.full((3, 30), 90.0),
        np.array([100.0, 95.0, 80.0]), (False, False, True),
    )  # fmt: skip
    out = {"/clock": m.clock_message(1234.5)} | m.ship_messages(ship, o) | m.whales_messages(whales, o)
    out["/planner/route"] = m.route_message([0.0, 600.0, 1200.0], xy, o, stamp_t_s=30.0)
    out["/planner/status"] = m.replan_message(ReplanStatus("running", 0.5, "optimising", "eta_h changed"))
    out["/planner/constraints"] = m.constraints_message(Constraints(13.0, 8.0, 16.0))
    out["/twin/notice"] = m.notice_message(Notice("warning", "external ship fix ignored"))
    assert set(out) == {t.name for t in m.OUTPUT_TOPICS}
    return out


@pytest.mark.parametrize("topic", [t.name for t in m.OUTPUT_TOPICS])
def test_live_message_equals_the_recorded_one(topic: str, every_output_message: dict[str, m.Message]) -> None:
    """A subscriber of the live topic gets exactly what rclpy reads back from the recorder's CDR bytes."""
    ros_type = m.topic_spec(topic).ros_type
    cls = message_class(ros_type)
    live = deserialize_message(serialize_message(to_message(ros_type, every_output_message[topic])), cls)
    recorded = deserialize_message(cdr_encoder(ros_type)(every_output_message[topic]), cls)
    assert _equal(recorded, live)  # (the raw bytes may differ in CDR padding only)


def _equal(a: object, b: object) -> bool:
    """Message equality where NaN == NaN (received levels can be NaN for a whale out of range)."""
    return _normalise(to_dict(a)) == _normalise(to_dict(b))


def _normalise(value: object) -> object:
    if isinstance(value, dict):
        return {k: _normalise(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_normalise(v) for v in value]
    if isinstance(value, float) and value != value:
        return "nan"
    return value


def test_fields_land_where_the_ros_type_puts_them(every_output_message: dict[str, m.Message]) -> None:
    fix = to_message("sensor_msgs/msg/NavSatFix", every_output_message["/ship/fix"])
    assert (fix.header.frame_id, fix.latitude, fix.longitude) == ("ship", 49.28, -123.11)
    assert fix.header.stamp.sec == 1234 and fix.header.stamp.nanosec == 500_000_000
    band = to_message("std_msgs/msg/Float64MultiArray", every_output_message["/whales/received_band_level"])
    assert [(d.label, d.size, d.stride) for d in band.layout.dim] == [("whale", 3, 90), ("band_hz", 30, 30)]
    assert m.multi_array_values(band).shape == (3, 30)
    route = to_message("nav_msgs/msg/Path", every_output_message["/planner/route"])
    assert [m.stamp_to_s(p.header.stamp) for p in route.poses] == [0.0, 600.0, 1200.0]
    markers = to_message("visualization_msgs/msg/MarkerArray", every_output_message["/whales/markers"])
    assert {mk.text for mk in markers.markers if mk.ns == m.WHALE_MARKER_NS} == {"W1", "W2", "PAM7"}


def test_a_field_the_type_does_not_have_is_an_error() -> None:
    with pytest.raises(KeyError, match="lattitude"):
        to_message("sensor_msgs/msg/NavSatFix", {"lattitude": 49.0})
    with pytest.raises(ValueError, match="not a ROS 2 type"):
        message_class("NavSatFix")
