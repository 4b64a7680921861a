"""``mute simulate --ros`` seen from another process: its topics, its planner parameters, its inputs.

One paced run of a small C1M2 variant (fixed route, 20 legs, one static whale
from the density model, DP, analytic TL) serves the whole module; the tests
run in order against it, from this process's own rclpy node
(:class:`~mute_console.ros.client.TwinClient`). Wall-time limits below only
stop a hung test; nothing asserts on wall time.
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from mute_console.data.geo import utm_to_latlon
from mute_console.ros.client import TwinClient
from mute_console.scenario import load_scenario
from mute_console.sim import messages as m
from mute_console.sim.state import ShipFix, WhaleDetection

pytestmark = [pytest.mark.ros, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]
REAL_TIME_FACTOR = 200.0
"""Simulated s per wall s: the 12.4 h voyage lasts about 4 min, far longer than the tests."""
STEP_S = 60.0
START_TIMEOUT_S = 300.0
"""Planning before the first step takes 15-60 s depending on machine load."""
TOPICS = (
    "/clock", "/ship/fix", "/ship/pose", "/planner/route", "/planner/status", "/whales/poses",
    "/whales/markers", "/whales/cumulative_sel", "/twin/notice",
)  # fmt: skip


def _interruptible() -> None:
    """Ctrl-C (SIGINT) reaches the child even when pytest runs in a background job (which ignores it)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@dataclass
class LiveTwin:
    process: subprocess.Popen[str]
    client: TwinClient
    origin: tuple[float, float]
    log: Path

    def wait(self, topic: str, predicate: Callable[[Any], bool] | None = None, *, timeout_s: float = 120.0,
             after: float | None = None) -> Any:  # fmt: skip
        """The first message on ``topic`` matching ``predicate``; fails if the run dies first."""
        deadline = time.monotonic() + timeout_s
        while True:
            if self.process.poll() is not None:
                pytest.fail(
                    f"mute simulate exited ({self.process.returncode}): {self.log.read_text()[-3000:]}"
                )
            try:
                return self.client.wait_for(topic, predicate, timeout_s=1.0, after=after)
            except TimeoutError:
                if time.monotonic() > deadline:
                    raise

    def latest(self, topic: str) -> Any:
        items = self.client.received(topic)
        assert items, f"nothing received on {topic}"
        return items[-1].message


def _small_scenario(folder: Path) -> Path:
    doc = yaml.safe_load((ROOT / "scenarios" / "C1M2.yaml").read_text())
    doc["name"] = "C1M2-ros-test"
    doc["voyage"].update(route="fixed", n_legs=20)
    doc["whales"].update(count=1, motion="static")  # a moving whale's forecast doubles each replan's cost
    path = folder / "C1M2-ros-test.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.fixture(scope="module")
def live(ros_env_module: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveTwin]:
    folder = tmp_path_factory.mktemp("ros_live")
    scenario = _small_scenario(folder)
    log = folder / "simulate.stderr"
    cmd = [
        sys.executable, "-m", "mute_console.cli.main", "simulate", "--scenario", str(scenario), "--ros",
        "--tl", "analytic", "--optimizer", "dp", "--real-time-factor", str(REAL_TIME_FACTOR),
        "--step-s", str(STEP_S), "--no-progress", "--json",
    ]  # fmt: skip
    with open(log, "w") as stderr:
        process = subprocess.Popen(
            cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=stderr, text=True,
            preexec_fn=_interruptible,
        )  # fmt: skip
    client = TwinClient(int(ros_env_module["ROS_DOMAIN_ID"]), TOPICS)
    twin = LiveTwin(process, client, m.enu_origin(load_scenario(scenario)), log)
    try:
        twin.wait("/ship/fix", timeout_s=START_TIMEOUT_S)
        yield twin
    finally:
        client.close()
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def _eta_s(route: Any) -> float:
    return m.stamp_to_s(route.poses[-1].header.stamp)


def _enu(pose: Any) -> np.ndarray:
    return np.array([pose.position.x, pose.position.y])


def test_another_process_receives_ship_route_and_whales(live: LiveTwin) -> None:
    fix = live.wait("/ship/fix")
    assert fix.header.frame_id == "ship" and 48.0 < fix.latitude < 50.0 and -126.0 < fix.longitude < -122.5
    route = live.wait("/planner/route")  # latched: there even though it was published before we joined
    assert route.header.frame_id == "enu" and len(route.poses) == 21  # 20 legs
    assert _eta_s(route) == pytest.approx(12.36 * 3600.0, abs=1.0)
    whales = live.wait("/whales/poses")
    assert whales.header.frame_id == "enu" and len(whales.poses) == 1 and whales.poses[0].position.z <= 0.0
    markers = live.wait("/whales/markers")
    assert "W1" in {mk.text for mk in markers.markers if mk.ns == m.WHALE_MARKER_NS}
    sel = live.wait("/whales/cumulative_sel")
    assert [d.label for d in sel.layout.dim] == ["whale"] and math.isfinite(sel.data[0])
    # stamps are simulation time and advance: the clock is ahead of where the first fix was
    clock = live.wait("/clock", lambda c: m.stamp_to_s(c.clock) > m.stamp_to_s(fix.header.stamp))
    assert m.stamp_to_s(clock.clock) < 12.36 * 3600.0


def test_invalid_parameter_is_rejected_with_the_reason(live: LiveTwin) -> None:
    (bad,) = live.client.set_parameters(eta_h=0.0)
    assert not bad.successful and "eta_h must be in (0, 100) h, got 0" in bad.reason
    (bad,) = live.client.set_parameters(speed_min_kn=17.0)
    assert not bad.successful and "speed_max_kn (16) must be above speed_min_kn (17)" in bad.reason
    assert live.client.get_parameters("eta_h", "speed_min_kn") == {"eta_h": 12.36, "speed_min_kn": 8.0}


def test_detection_adds_a_whale(live: LiveTwin) -> None:
    route = live.latest("/planner/route")
    middle = route.poses[len(route.poses) // 2]  # mid-strait, deep water
    x, y = m.from_enu(_enu(middle.pose), live.origin)
    lat, lon = utm_to_latlon(x, y)
    detection = m.detection_message(WhaleDetection("PAM1", float(lat), float(lon), depth_m=12.0))
    live.client.publish("/whales/detections", detection)
    deadline = time.monotonic() + 30.0
    while live.client.subscriber_count("/whales/detections") == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    sent = time.time()
    live.client.publish("/whales/detections", detection)
    poses = live.wait("/whales/poses", lambda p: len(p.poses) == 2, after=sent, timeout_s=60.0)
    assert poses.poses[1].position.z == pytest.approx(-12.0)
    markers = live.wait("/whales/markers", lambda a: len(a.markers) == 5, after=sent)  # DELETEALL + 2 x 2
    assert {mk.text for mk in markers.markers if mk.ns == m.WHALE_MARKER_NS} == {"W1", "PAM1"}


def test_eta_parameter_yields_a_route_with_the_new_eta(live: LiveTwin) -> None:
    sent = time.time()
    (ok,) = live.client.set_parameters(eta_h=13.0)
    assert ok.successful, ok.reason
    route = live.wait("/planner/route", lambda r: abs(_eta_s(r) - 13.0 * 3600.0) < 1.0, after=sent)
    assert len(route.poses) > 2
    status = live.wait(
        "/planner/status", lambda s: json.loads(s.data)["state"] == "done", after=sent, timeout_s=30.0
    )
    assert "eta_h changed" in json.loads(status.data)["reason"]
    assert live.client.get_parameters("eta_h") == {"eta_h": 13.0}


def test_external_fix_moves_the_simulated_ship(live: LiveTwin) -> None:
    route = live.latest("/planner/route")
    now = m.stamp_to_s(live.latest("/clock").clock)
    # a point of the route the plan reaches no sooner than 1.5 h from now: water, and far ahead
    ahead = next(p for p in route.poses if m.stamp_to_s(p.header.stamp) > now + 1.5 * 3600.0)
    due_s = m.stamp_to_s(ahead.header.stamp)
    target = _enu(ahead.pose)
    ship_now = _enu(live.latest("/ship/pose").pose)
    assert np.linalg.norm(target - ship_now) > 10_000.0
    x, y = m.from_enu(target, live.origin)
    lat, lon = utm_to_latlon(x, y)
    live.client.publish("/ship/external_fix", m.external_fix_message(ShipFix(float(lat), float(lon))))
    deadline = time.monotonic() + 30.0
    while live.client.subscriber_count("/ship/external_fix") == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    sent = time.time()
    live.client.publish("/ship/external_fix", m.external_fix_message(ShipFix(float(lat), float(lon))))
    pose = live.wait(
        "/ship/pose", lambda p: np.linalg.norm(_enu(p.pose) - target) < 1500.0, after=sent, timeout_s=60.0
    )
    # it got there by the fix, not by sailing: well before the plan would have brought it
    assert m.stamp_to_s(pose.header.stamp) < due_s - 3600.0


def test_replan_service_replans(live: LiveTwin) -> None:
    sent = time.time()
    response = live.client.request_replan()
    assert response.success and response.message == "replan requested"
    status = live.wait(
        "/planner/status",
        lambda s: (
            "service" in json.loads(s.data)["reason"] and json.loads(s.data)["state"] in ("done", "failed")
        ),
        after=sent,
    )
    assert json.loads(status.data)["state"] == "done", status.data


def test_interrupt_stops_the_run_and_the_bridge_cleanly(live: LiveTwin) -> None:
    live.process.send_signal(signal.SIGINT)
    assert live.process.wait(timeout=60) == 130
    stderr = live.log.read_text()
    assert "interrupted" in stderr
    assert "Traceback" not in stderr and "terminate called" not in stderr, stderr[-3000:]
