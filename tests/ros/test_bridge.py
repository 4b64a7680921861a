"""The bridge over a bare TwinState (no simulation): state changes out, parameters/service/inputs in.

The client is a separate rclpy context and node in this process, talking to the
bridge over Fast DDS on a private domain.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator

import numpy as np
import pytest

from mute_console.errors import MuteError
from mute_console.ros.bridge import RosBridge
from mute_console.ros.client import TwinClient
from mute_console.scenario import load_scenario
from mute_console.sim import messages as m
from mute_console.sim.state import Constraints, ShipFix, ShipState, TwinState, WhaleDetection

pytestmark = pytest.mark.ros
DISCOVERY_S = 30.0
"""Upper bound for DDS discovery / delivery (wall s) before a test fails."""


@pytest.fixture
def twin(ros_env: dict[str, str]) -> Iterator[tuple[TwinState, RosBridge, TwinClient]]:
    state = TwinState()
    state.set_scenario(load_scenario("scenarios/C1M2.yaml"))
    domain = int(ros_env["ROS_DOMAIN_ID"])
    bridge = RosBridge(state, domain_id=domain).start()
    client = TwinClient(domain, topics=("/clock", "/ship/fix", "/ship/pose", "/planner/constraints"))
    try:
        yield state, bridge, client
    finally:
        client.close()
        bridge.close()


def _ship(t_s: float, state: TwinState) -> ShipState:
    o = m.enu_origin(state.scenario)
    return ShipState(t_s, o[0] + 100.0 * t_s, o[1], 49.29, -123.09, 90.0, 10.0, np.full(30, 160.0), 175.0)


def _until(condition: object, timeout_s: float = DISCOVERY_S) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():  # type: ignore[operator]
            return True
        time.sleep(0.02)
    return False


def test_state_changes_are_published_with_stamps_and_frames(
    twin: tuple[TwinState, RosBridge, TwinClient],
) -> None:
    state, bridge, client = twin
    # latched: the constraints published at start reach a late joiner
    c = client.wait_for("/planner/constraints", timeout_s=DISCOVERY_S)
    assert '"eta_h": 12.36' in c.data
    # stream until the client has matched, then every step arrives
    t = 0.0
    while not client.received("/ship/pose") and t < 2000.0:
        t += 1.0
        state.set_clock(t)
        state.set_ship(_ship(t, state))
        time.sleep(0.01)
    assert client.received("/ship/pose"), "no /ship/pose within the discovery window"
    for k in range(1, 6):
        state.set_clock(t + k)
        state.set_ship(_ship(t + k, state))
    pose = client.wait_for("/ship/pose", lambda p: m.stamp_to_s(p.header.stamp) == t + 5)
    assert pose.header.frame_id == "enu"
    assert pose.pose.position.x == pytest.approx(100.0 * (t + 5))
    assert m.heading_from_quaternion(pose.pose.orientation) == pytest.approx(90.0)
    fix = client.wait_for("/ship/fix", lambda f: m.stamp_to_s(f.header.stamp) == t + 5)
    assert (fix.header.frame_id, fix.latitude) == ("ship", 49.29)
    client.wait_for("/clock", lambda c: m.stamp_to_s(c.clock) == t + 5)
    assert bridge.domain == int(os.environ["ROS_DOMAIN_ID"])
    counts = bridge.published_counts()
    assert counts["/ship/pose"] >= 6
    assert counts["/ship/speed_kn"] == 0  # nobody subscribes to it: not even converted
    assert counts["/planner/constraints"] == 1  # latched topics go out regardless
    # the nodes run on simulation time
    assert _until(lambda: bridge.nodes["ship"].get_clock().now().nanoseconds == int((t + 5) * 1e9))


def test_constraint_parameters_are_validated_by_the_state(
    twin: tuple[TwinState, RosBridge, TwinClient],
) -> None:
    state, _bridge, client = twin
    (ok,) = client.set_parameters(eta_h=13.5)
    assert ok.successful, ok.reason
    assert state.constraints == Constraints(13.5, 8.0, 16.0)
    (bad,) = client.set_parameters(eta_h=-1.0)
    assert not bad.successful and "eta_h must be in (0, 100) h" in bad.reason
    (bad,) = client.set_parameters(speed_min_kn=20.0)
    assert not bad.successful and "must be above speed_min_kn (20)" in bad.reason
    (bad,) = client.set_parameters(speed_max_kn="fast")
    assert not bad.successful and "speed_max_kn must be a number" in bad.reason
    assert state.constraints == Constraints(13.5, 8.0, 16.0)  # nothing changed by the rejected ones
    assert client.get_parameters("eta_h", "speed_min_kn", "speed_max_kn") == {
        "eta_h": 13.5, "speed_min_kn": 8.0, "speed_max_kn": 16.0,
    }  # fmt: skip
    (ok,) = client.set_parameters(speed_max_kn=14)  # an integer is a number too
    assert ok.successful and state.constraints.speed_max_kn == 14.0
    # a change made elsewhere (the console) shows in the parameters
    state.set_constraints(eta_h=12.0)
    assert client.get_parameters("eta_h")["eta_h"] == 12.0
    assert not state.take_replan_requests()  # the planner agent replans on the changed constraints itself


def test_replan_service_queues_a_request(twin: tuple[TwinState, RosBridge, TwinClient]) -> None:
    state, _bridge, client = twin
    response = client.request_replan()
    assert response.success and response.message == "replan requested"
    assert state.take_replan_requests() == ["service"]


def test_external_fix_and_detections_reach_the_state(twin: tuple[TwinState, RosBridge, TwinClient]) -> None:
    state, bridge, client = twin
    fix = ShipFix(lat=49.2, lon=-123.3)
    client.publish("/ship/external_fix", m.external_fix_message(fix, t_s=42.0))
    assert _until(lambda: client.subscriber_count("/ship/external_fix") > 0)
    no_fix = m.external_fix_message(ShipFix(lat=10.0, lon=10.0), t_s=43.0)
    no_fix["status"]["status"] = -1  # STATUS_NO_FIX: dropped
    client.publish("/ship/external_fix", no_fix)
    client.publish("/ship/external_fix", m.external_fix_message(fix, t_s=44.0))
    client.publish(
        "/whales/detections", m.detection_message(WhaleDetection("PAM1", 48.9, -123.4, 12.0), t_s=45.0)
    )
    nameless = m.detection_message(WhaleDetection("x", 48.9, -123.4), t_s=46.0)
    nameless["header"]["frame_id"] = ""  # no whale id: dropped
    client.publish("/whales/detections", nameless)
    assert _until(
        lambda: bridge.nodes["ship"].fixes_received >= 1 and bridge.nodes["whales"].detections_received
    )
    time.sleep(0.3)
    fixes = state.take_ship_fixes()
    assert fixes[-1] == ShipFix(lat=49.2, lon=-123.3, t_s=44.0)
    assert all(f.lat == 49.2 for f in fixes)  # the NO_FIX one never arrived
    assert state.take_detections() == [WhaleDetection("PAM1", 48.9, -123.4, 12.0, 45.0)]


def test_bad_domain_is_a_one_line_error() -> None:
    with pytest.raises(MuteError, match="domain id must be in 0-232"):
        RosBridge(TwinState(), domain_id=400)
