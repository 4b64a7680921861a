"""Headless console state: scrubbing a plan, following baseline/optimal, results, trails, timeline."""

from __future__ import annotations

import time

import numpy as np
import pytest

from mute_console.console.session import ConsoleSession
from mute_console.console.timeline import Timeline
from mute_console.errors import MuteError
from mute_console.planning.plan import Plan


@pytest.fixture()
def session(env, field, plan: Plan) -> ConsoleSession:
    s = ConsoleSession(env=env, field=field)
    s.open_scenario(plan.scenario, plan=False)
    s.state.set_plan(plan)
    yield s
    s.close()


def test_scrub_puts_the_planned_ship_and_whales_into_the_state(session: ConsoleSession, plan: Plan) -> None:
    v = plan.optimal
    seen: list[float] = []
    session.state.subscribe("ship", lambda _t, ship: seen.append(ship.t_s))
    for k in (0, 7, v.n_legs):
        ship, whales = session.scrub(float(v.times_s[k]))
        assert session.state.clock == pytest.approx(v.times_s[k])
        assert (ship.x_m, ship.y_m) == pytest.approx(tuple(v.xy_m[k]), abs=1e-6)
        assert session.state.ship is ship and session.state.whales is whales
        assert whales.ids == ("W1", "W2")
    assert seen[-3:] == pytest.approx([v.times_s[0], v.times_s[7], v.times_s[-1]])
    # between leg boundaries the ship is on the leg, at the leg's speed
    t = 0.5 * (v.times_s[3] + v.times_s[4])
    ship, _ = session.scrub(t)
    assert (ship.x_m, ship.y_m) == pytest.approx(tuple(0.5 * (v.xy_m[3] + v.xy_m[4])), abs=1e-6)
    assert ship.speed_kn == pytest.approx(v.speeds_kn[3])


def test_scrub_clamps_to_the_voyage_and_rejects_nan(session: ConsoleSession, plan: Plan) -> None:
    ship, _ = session.scrub(1e9)
    assert ship.t_s == pytest.approx(plan.optimal.times_s[-1])
    assert session.t_s == pytest.approx(session.t_end_s)
    with pytest.raises(MuteError):
        session.scrub(float("nan"))


def test_cumulative_sel_at_the_end_is_the_plans(session: ConsoleSession, plan: Plan) -> None:
    _, whales = session.scrub(session.t_end_s)
    assert whales.cumulative_sel_db == pytest.approx(plan.optimal_exposure.sel_db, abs=1e-6)


def test_follow_baseline_moves_the_ship_onto_the_baseline(session: ConsoleSession, plan: Plan) -> None:
    t = float(plan.baseline.times_s[5])
    session.scrub(t)
    session.set_which("baseline")
    ship = session.state.ship
    assert (ship.x_m, ship.y_m) == pytest.approx(tuple(plan.baseline.xy_m[5]), abs=1e-6)
    assert session.results().followed == "baseline"
    with pytest.raises(MuteError):
        session.set_which("fastest")  # type: ignore[arg-type]


def test_results_and_routes_come_from_the_plan(session: ConsoleSession, plan: Plan) -> None:
    r = session.results()
    assert r is not None and r.j_s is not None
    assert r.j_s.baseline_db == pytest.approx(plan.baseline_exposure.j_s_db)
    assert r.j_s.optimal_db == pytest.approx(plan.optimal_exposure.j_s_db)
    assert r.j_s.delta_db == pytest.approx(plan.delta_j_s_db)
    assert f"{plan.optimal_exposure.j_s_db:.2f}" in r.table_markdown()
    assert r.received_db.shape == (2, plan.optimal_exposure.times_s.size)
    assert set(r.speed_kn) == {"baseline", "optimal"}
    assert r.speed_kn["optimal"].max() == pytest.approx(plan.optimal.speeds_kn.max())
    names = [line.name for line in session.route_lines()]
    assert names == ["baseline", "optimal"]


def test_whale_trails_end_at_the_whales(session: ConsoleSession) -> None:
    t = 0.5 * session.t_end_s
    _, whales = session.scrub(t)
    trails = session.whale_trails(t, span_s=1800.0, n=7)
    assert trails is not None and trails.shape == (2, 7, 2)
    assert trails[:, -1] == pytest.approx(whales.xy_m)


def test_timeline_plays_to_the_end_and_stops(session: ConsoleSession) -> None:
    session.scrub(0.0)
    timeline = Timeline(session, rate=200_000.0, tick_s=0.02)
    try:
        changes: list[bool] = []
        timeline.on_change(lambda tl: changes.append(tl.playing))
        timeline.play()
        deadline = time.monotonic() + 30.0
        while timeline.playing and time.monotonic() < deadline:
            time.sleep(0.02)
        assert not timeline.playing
        assert session.t_s == pytest.approx(session.t_end_s)
        assert changes[0] is True and changes[-1] is False
        with pytest.raises(MuteError):
            timeline.set_rate(-1.0)
    finally:
        timeline.close()


def test_timeline_pause_holds_the_time(session: ConsoleSession) -> None:
    session.scrub(0.0)
    timeline = Timeline(session, rate=600.0, tick_s=0.02)
    try:
        timeline.play()
        deadline = time.monotonic() + 30.0
        while session.t_s == 0.0 and time.monotonic() < deadline:
            time.sleep(0.02)
        timeline.pause()
        time.sleep(0.1)
        held = session.t_s
        time.sleep(0.2)
        assert 0.0 < held < session.t_end_s
        assert session.t_s == held
    finally:
        timeline.close()


def test_constraint_changes_are_validated(session: ConsoleSession) -> None:
    notices = []
    session.state.subscribe("notice", lambda _t, n: notices.append(n))
    assert session.set_constraints(eta_h=11.5)
    assert session.state.constraints.eta_h == 11.5
    assert not session.set_constraints(speed_max_kn=2.0)  # below the minimum
    assert session.state.constraints.speed_max_kn == plan_speed_max(session)
    assert notices and notices[-1].level == "error" and "speed_max_kn" in notices[-1].message


def plan_speed_max(session: ConsoleSession) -> float:
    return float(session.state.scenario.ship.speed_max_kn)


def test_noise_map_follows_the_ship(session: ConsoleSession, env, field) -> None:
    from mute_console.console.noise_map import BROADBAND, NoiseMap, level_range_db

    nm = NoiseMap(env.grid, field, half_width_m=10_000.0, cell_m=1_000.0)
    ship, _ = session.scrub(0.4 * session.t_end_s)
    r = nm.received(ship, depth_m=10.0)
    assert r.level_db.shape == (21, 21)
    assert r.centre_xy_m == pytest.approx((round(ship.x_m, -3), round(ship.y_m, -3)))
    X, Y = np.meshgrid(r.x_m, r.y_m)
    seabed = env.grid.depth_xy(X, Y)
    water = env.grid.is_water_xy(X, Y) & np.isfinite(seabed)
    assert np.isfinite(r.level_db[water]).all() and np.isnan(r.level_db[~water]).all()
    assert np.isfinite(r.level_db[water & (seabed < 10.0)]).any()  # shallow water: receivers moved up
    d = np.hypot(X - ship.x_m, Y - ship.y_m)
    ok = np.isfinite(r.level_db)
    # louder near the ship than far from it, never above the source level
    assert np.corrcoef(d[ok], r.level_db[ok])[0, 1] < -0.9
    assert np.nanmax(r.level_db) < ship.source_level_db
    band = nm.received(ship, depth_m=10.0, band=nm.band_index("1000 Hz"))
    assert np.all(band.level_db[ok] < r.level_db[ok])
    assert band.label == "1000 Hz" and r.band == BROADBAND
    lo, hi = level_range_db(r)
    assert hi - lo >= 20.0 and lo <= np.nanpercentile(r.level_db, 2) <= hi
    with pytest.raises(MuteError):
        nm.band_index("3 Hz")
