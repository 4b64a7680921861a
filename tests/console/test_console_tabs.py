"""Per-tab inputs under pressure (``panels/per_client.py``): throttled events, the flood guard.

Headless tabs over viser's websocket protocol (``ws_client.WsTab``) on a real console.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from mute_console.console.session import ConsoleSession

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ws_client import WsTab

pytestmark = pytest.mark.slow


@pytest.fixture()
def app(env, field, plan) -> Iterator[Any]:
    from scene.app import ConsoleApp

    session = ConsoleSession(env=env, field=field)
    session.open_scenario(plan.scenario, plan=False)
    session.state.set_plan(plan)
    session.scrub(0.0)
    console = ConsoleApp(session, port=0, bathymetry_stride=20)
    yield console
    console.close()


def test_typing_fast_is_applied_once_with_the_last_value(app: Any) -> None:
    state = app.session.state
    tab = WsTab(app.url)
    try:
        eta0 = state.constraints.eta_h
        target = f"{eta0 + 0.37:.2f}"
        for _ in range(5):  # five bursts of keystrokes, as fast as the socket takes them
            for k in range(1, len(target) + 1):
                tab.update("ETA (h)", target[:k])
        deadline = time.monotonic() + 30.0
        while state.constraints.eta_h != float(target) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert state.constraints.eta_h == float(target)
        applied = [e for e in app.session.audit.entries() if e.action == "what-if" and e.outcome == "applied"]
        assert len(applied) == 1 and tab.error is None  # one settled change, and no flood cut-off
    finally:
        tab.close()


def test_a_flooding_tab_is_disconnected_and_the_others_keep_their_updates(app: Any) -> None:
    session, state = app.session, app.session.state
    watcher, flooder = WsTab(app.url), WsTab(app.url)
    try:
        eta = flooder.find("ETA (h)")
        watcher.find("Time (h)")
        sent = 0
        t0 = time.monotonic()
        while flooder.error is None and time.monotonic() - t0 < 60.0 and sent < 20_000:
            try:
                flooder.send("GuiUpdateMessage", uuid=eta.uuid, updates={"value": f"12.{sent % 100:02d}"})
            except Exception:  # the server closed the connection
                break
            sent += 1
        flooder.wait(lambda: flooder.error is not None, timeout_s=60.0, what="the flooder's disconnection")
        assert "1008" in str(flooder.error) or "too many" in str(flooder.error)
        deadline = time.monotonic() + 30.0
        while not any(e.action == "flood" for e in session.audit.entries()) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert any(e.action == "flood" and e.outcome == "disconnected" for e in session.audit.entries())
        # the watcher is still served: a scrub shows in its ship line
        t_h = round(0.5 * session.t_end_s / 3600.0, 2)
        session.scrub(t_h * 3600.0)
        watcher.wait(
            lambda: any(
                str(e.props.get("_markdown", "")).startswith(f"**t = {t_h:.2f} h")
                for e in watcher.elements.values()
            ),
            timeout_s=60.0,
            what="the watcher's ship line",
        )
        assert watcher.error is None and state.plan is not None
    finally:
        watcher.close()
        flooder.close()
