"""The console in a real browser: headless Debian Chromium driven by Playwright.

Each test drives the page the way an operator does (typing, clicking, the
slider) and checks both what the page shows and what the server's shared
state and scene hold. Screenshots go to ``test-artifacts/``.
"""

from __future__ import annotations

import socket
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from mute_console.console.session import ConsoleSession
from mute_console.planning.plan import Plan
from mute_console.sim.replay import load_recording

pytestmark = pytest.mark.slow

TIMEOUT_MS = 120_000
"""Software WebGL on a loaded 2-core machine is slow: generous waits, never asserted on."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_for(predicate: Callable[[], Any], timeout_s: float = 120.0, what: str = "condition") -> Any:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def start_app(session: ConsoleSession) -> Any:
    from scene.app import ConsoleApp

    return ConsoleApp(session, port=free_port(), bathymetry_stride=10)


@pytest.fixture(scope="module")
def plan_app(env, field, plan: Plan) -> Iterator[Any]:
    session = ConsoleSession(env=env, field=field)
    session.open_scenario(plan.scenario, plan=False)
    session.state.set_plan(plan)
    session.scrub(0.0)
    app = start_app(session)
    yield app
    app.close()


@pytest.fixture(scope="module")
def plan_page(browser: Any, plan_app: Any) -> Iterator[Any]:
    """One tab on the console for the whole module (loading the viewer is the slow part)."""
    page = open_page(browser, plan_app)
    yield page
    page.close()


def open_page(browser: Any, app: Any) -> Any:
    page = browser.new_page(viewport={"width": 1000, "height": 700})
    page.set_default_timeout(TIMEOUT_MS)
    page.goto(app.url)
    page.get_by_text("MUTE console").first.wait_for()
    wait_for(lambda: len(app.server.get_clients()) > 0, what="the page to connect")
    return page


def input_of(page: Any, label: str) -> Any:
    """The <input> on the GUI row labelled ``label``."""
    row = f"xpath=//*[normalize-space(text())='{label}']/ancestor::div[.//input][1]"
    return page.locator(f"{row}//input").first


def slider_of(page: Any, label: str) -> Any:
    return page.locator(
        f"xpath=//*[normalize-space(text())='{label}']/ancestor::div[.//*[@role='slider']][1]"
        "//*[contains(@class,'mantine-Slider-root')]"
    ).first


def screenshot(page: Any, path: Path) -> None:
    """Nudge the 3D view (the viewer renders on demand) and save a screenshot."""
    page.mouse.move(300, 350)
    page.mouse.wheel(0, -1)
    page.wait_for_timeout(1500)
    page.screenshot(path=str(path), timeout=TIMEOUT_MS)


def test_page_connects_and_shows_the_plan(plan_page: Any, plan_app: Any, plan: Plan, artifacts: Path) -> None:
    page = plan_page
    for folder in ("Scenario", "What-if", "Timeline", "View", "Results"):
        page.get_by_text(folder, exact=True).first.wait_for()
    page.get_by_text(f"{plan.optimal_exposure.j_s_db:.2f}").first.wait_for()
    page.get_by_text("speed profile").first.wait_for()
    assert plan_app.scene.ship.node.visible
    screenshot(page, artifacts / "console_connected.png")


def test_moving_the_time_slider_moves_the_ship(plan_page: Any, plan_app: Any, artifacts: Path) -> None:
    page, session = plan_page, plan_app.session
    session.scrub(0.0)
    page.get_by_text("t = 0.00 h").first.wait_for()
    before = plan_app.scene.ship.node.position.copy()
    ship0 = session.state.ship
    box = slider_of(page, "Time (h)").bounding_box()
    page.mouse.click(box["x"] + 0.6 * box["width"], box["y"] + box["height"] / 2)
    ship = wait_for(lambda: session.state.ship if session.state.ship.t_s > 0 else None, what="a scrub")
    assert ship.t_s == pytest.approx(0.6 * session.t_end_s, rel=0.1)
    assert (ship.x_m, ship.y_m) != (ship0.x_m, ship0.y_m)
    page.get_by_text(f"t = {ship.t_s / 3600.0:.2f} h").first.wait_for()
    page.get_by_text(f"{abs(ship.lat):.4f}°").first.wait_for()
    after = plan_app.scene.ship.node.position
    assert abs(after - before).max() > 1.0  # moved more than 1 km in the scene
    screenshot(page, artifacts / "console_scrubbed.png")


def test_two_tabs_share_one_state(browser: Any, plan_page: Any, plan_app: Any) -> None:
    """A second tab sees the time and an ETA set in the first (GUI state belongs to the server)."""
    state = plan_app.session.state
    other = open_page(browser, plan_app)
    try:
        eta0 = state.constraints.eta_h
        wait_for(lambda: len(plan_app.server.get_clients()) >= 2, what="two tabs")
        t_h = state.clock / 3600.0
        other.get_by_text(f"t = {t_h:.2f} h").first.wait_for()
        input_of(plan_page, "ETA (h)").fill(f"{eta0 + 0.25:.2f}")
        wait_for(lambda: state.constraints.eta_h == round(eta0 + 0.25, 2), what="the ETA in the state")
        wait_for(lambda: input_of(other, "ETA (h)").input_value() == f"{eta0 + 0.25:.2f}", what="tab 2")
    finally:
        other.close()
        input_of(plan_page, "ETA (h)").fill(f"{eta0:g}")
        wait_for(lambda: state.constraints.eta_h == eta0, what="the ETA back")


def test_changing_eta_and_replanning_shows_the_new_js(plan_page: Any, plan_app: Any, plan: Plan,
                                                      artifacts: Path) -> None:  # fmt: skip
    page, state = plan_page, plan_app.session.state
    new_eta = round(plan.optimal.eta_h - 0.5, 2)
    try:
        input_of(page, "ETA (h)").fill(f"{new_eta}")
        wait_for(lambda: state.constraints.eta_h == new_eta, what="the ETA to reach the shared state")
        page.get_by_role("button", name="Replan").dispatch_event("click")
        new = wait_for(
            lambda: state.plan if state.plan is not plan and state.replan.state == "done" else None,
            what="the new plan",
        )
        assert new.optimal.eta_h == pytest.approx(new_eta)
        text = f"{new.optimal_exposure.j_s_db:.2f}"
        assert text != f"{plan.optimal_exposure.j_s_db:.2f}"
        results = page.locator("xpath=//*[normalize-space(text())='Results']/ancestor::div[.//table][1]")
        results.get_by_text(text).first.wait_for()
        screenshot(page, artifacts / "console_replanned.png")
    finally:
        state.set_plan(plan)


def test_replay_shows_the_recorded_ship_positions(plan_page: Any, plan_app: Any, recording: Path,
                                                  artifacts: Path) -> None:  # fmt: skip
    """Open a recording from the Live / replay panel (A2's shipped ones, else the test's) and scrub it."""
    page, session = plan_page, plan_app.session
    panel = plan_app.panels["live"]
    if panel.open is not None:  # the shipped recordings in scenarios/recordings/
        path = Path(plan_app.recordings_dir) / panel.recording.value
        page.get_by_text("Live / replay", exact=True).first.click()
        page.get_by_role("button", name="Open recording").dispatch_event("click")
    else:
        path = recording
        session.open_recording(path)
    rec = load_recording(path)
    wait_for(lambda: session.mode == "replay", what="replay mode")
    page.get_by_text(f"replay of {path.name}", exact=False).first.wait_for()
    start = session.state.ship
    page.get_by_text(f"{abs(rec.ship_lat[0]):.4f}°").first.wait_for()
    thumb = slider_of(page, "Time (h)").get_by_role("slider")
    thumb.focus()
    page.keyboard.press("End")
    ship = wait_for(
        lambda: session.state.ship if session.state.ship.t_s > start.t_s else None, what="a scrub"
    )
    i = int(abs(rec.ship_times_s - ship.t_s).argmin())
    assert ship.t_s == pytest.approx(rec.ship_times_s[-1], abs=40.0)
    assert (ship.lat, ship.lon) == pytest.approx((rec.ship_lat[i], rec.ship_lon[i]), abs=1e-3)
    page.get_by_text(f"{abs(ship.lat):.4f}° N {abs(ship.lon):.4f}° W").first.wait_for()
    screenshot(page, artifacts / "console_replay.png")
