"""Live AIS in the console, in a real browser: a UDP sender's own-ship fixes move the twin's ship and
another vessel appears in the scene and in the Live / replay panel's traffic list."""

from __future__ import annotations

import socket
import threading
from pathlib import Path
from typing import Any

import pytest
from pyais import encode_dict
from test_console_browser import open_page, screenshot, start_app, wait_for

from mute_console.console.live import LiveTwin
from mute_console.console.session import ConsoleSession
from mute_console.data.geo import utm_to_latlon
from mute_console.io.ais_udp import AisUdpReceiver, send_nmea, twin_feed
from mute_console.planning.plan import Plan

pytestmark = pytest.mark.slow

OWN_MMSI = 123456789
OTHER_MMSI = 316000001


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def feed_lines(plan: Plan) -> list[tuple[None, str]]:
    """The own ship 2 km off its planned position at leg 3, and a tanker 4 km east of it."""
    x, y = plan.optimal.xy_m[3]
    own_lat, own_lon = (float(v) for v in utm_to_latlon(x, y + 2000.0))
    lat, lon = (float(v) for v in utm_to_latlon(x + 4000.0, y))
    own = encode_dict({"type": 1, "mmsi": OWN_MMSI, "lat": own_lat, "lon": own_lon, "speed": 11.0,
                       "course": 250.0}, sentence_type="VDO")  # fmt: skip
    static = encode_dict({"type": 5, "mmsi": OTHER_MMSI, "shipname": "TEST TANKER", "ship_type": 80,
                          "to_bow": 150, "to_stern": 50}, sentence_type="VDM", seq_id=4)  # fmt: skip
    other = encode_dict({"type": 1, "mmsi": OTHER_MMSI, "lat": lat, "lon": lon, "speed": 12.0,
                         "course": 160.0}, sentence_type="VDM")  # fmt: skip
    return [(None, line) for line in (*own, *static, *other)]


def test_udp_ais_drives_the_ship_and_shows_the_vessel(
    browser: Any, env, field, plan: Plan, artifacts: Path
) -> None:
    session = ConsoleSession(env=env, field=field)
    session.open_scenario(plan.scenario, plan=False)
    live = LiveTwin(session, session.state.scenario, plan, real_time_factor=60.0)
    port = free_udp_port()
    receiver = AisUdpReceiver(port, lambda _r: None)
    receiver.on_report, counts = twin_feed(session.state, OWN_MMSI)
    live.ais = receiver.start()
    app = start_app(session)
    app.live = live
    live.start()
    session.refresh()
    stop = threading.Event()

    def keep_sending() -> None:  # a bridge system repeats its reports; the twin's feed must not time out
        lines = feed_lines(plan)
        while not stop.is_set():
            send_nmea(lines, port, speed=1e6)
            stop.wait(0.5)

    sender = threading.Thread(target=keep_sending, daemon=True)
    sender.start()
    page = None
    try:
        ship = wait_for(
            lambda: (s := session.state.ship) is not None and s.external and s, what="external fix"
        )
        x, y = plan.optimal.xy_m[3]
        own_lat = float(utm_to_latlon(x, y + 2000.0)[0])
        assert abs(ship.lat - own_lat) < 0.01 and counts.own_fixes >= 1
        wait_for(lambda: OTHER_MMSI in app.scene.traffic.vessels, what="the tanker in the scene")
        page = open_page(browser, app)
        page.get_by_text("external fix").first.wait_for()
        page.get_by_text("Live / replay", exact=True).first.click()
        page.get_by_text("TEST TANKER (316000001)").first.wait_for()
        page.get_by_text("Traffic (AIS)").first.wait_for()
        traffic = session.state.traffic
        assert traffic is not None and traffic.vessels[0].je_class == "tanker"
        assert app.scene.traffic.vessels[OTHER_MMSI].text.startswith(
            "TEST TANKER (316000001) 12.0 kn, tanker"
        )
        assert "AIS from udp://127.0.0.1" in live.description
        page.get_by_text("Traffic (AIS)").first.scroll_into_view_if_needed()
        screenshot(page, artifacts / "console_live_ais.png")
    finally:
        stop.set()
        sender.join(5.0)
        if page is not None:
            page.close()
        app.close()  # closes the live twin and its AIS receiver
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as again:  # the port is free again
        again.bind(("127.0.0.1", port))
