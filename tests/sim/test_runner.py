"""The headless twin on a real 30 NM case: SEL equals the plan's, replans, external inputs, pacing."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import sim_twin_case as case

from mute_console.data.geo import KNOT_M_S, latlon_to_utm, utm_to_latlon
from mute_console.planning.plan import SUBSTEPS
from mute_console.sim.clock import SimClock
from mute_console.sim.playback import Playback
from mute_console.sim.runner import Simulation
from mute_console.sim.state import Notice, ShipFix, TwinState, WhaleDetection


def _sim(state: TwinState | None = None, **kwargs: object) -> tuple[TwinState, Simulation]:
    state = state or TwinState()
    sim = Simulation(
        state, case.scenario(), env=case.env(), field=case.field(), plan=case.plan(), grid_step_m=100.0,
        **kwargs,  # type: ignore[arg-type]
    )  # fmt: skip
    return state, sim


def _notices(state: TwinState) -> list[Notice]:
    seen: list[Notice] = []
    state.subscribe("notice", lambda _t, n: seen.append(n))
    return seen


def test_logged_sel_equals_the_plans_prediction() -> None:
    plan = case.plan()
    state, sim = _sim()
    clocks: list[float] = []
    state.subscribe("clock", lambda _t, v: clocks.append(v))
    summary = sim.run()
    assert summary["finished"] and not sim.step()
    exp = plan.optimal_exposure
    log = sim.logger
    # one step per exposure sample of the plan, at the same times, standing for the same durations
    assert log.n_steps == plan.optimal.n_legs * SUBSTEPS
    np.testing.assert_allclose(log.times_s, exp.times_s, atol=1e-6)
    np.testing.assert_allclose(clocks, exp.times_s, atol=1e-6)
    np.testing.assert_allclose(log.dt_s, np.diff(plan.optimal.times_s).repeat(SUBSTEPS) / SUBSTEPS, rtol=1e-9)
    # the criterion is 0.1 dB; the same models and samples give the same numbers
    sel = np.array(list(log.final_sel_db().values()))
    assert np.max(np.abs(sel - exp.sel_db)) < 0.1
    np.testing.assert_allclose(sel, exp.sel_db, atol=1e-9)
    assert summary["j_s_db"] == pytest.approx(exp.j_s_db, abs=1e-9)
    np.testing.assert_allclose(log.whale_array("cumulative_sel_db"), exp.cumulative_sel_db, atol=1e-9)
    np.testing.assert_allclose(log.whale_array("received_db"), exp.received_db, atol=1e-9)
    np.testing.assert_allclose(log.whale_array("received_band_db"), exp.received_band_db, atol=1e-9)
    # whales advanced by the motion model step by step follow the plan's tracks (coastline avoidance too)
    np.testing.assert_allclose(log.whale_array("x_m"), plan.whales.xy_m[..., 0], atol=1e-6)
    np.testing.assert_allclose(log.whale_array("depth_m"), plan.whales.depth_m, atol=1e-9)
    # the state holds the last step
    ship, whales = state.ship, state.whales
    assert ship is not None and whales is not None
    assert whales.ids == ("W1", "W2") and not any(whales.detected)
    np.testing.assert_allclose(whales.cumulative_sel_db, exp.sel_db, atol=1e-9)
    assert ship.t_s == pytest.approx(exp.times_s[-1]) and not ship.external
    assert ship.speed_kn == pytest.approx(plan.optimal.speeds_kn[-1])
    assert ship.source_band_db.shape == (len(case.field().bands.centre_hz),)
    lat, lon = utm_to_latlon(ship.x_m, ship.y_m)
    assert (ship.lat, ship.lon) == pytest.approx((float(lat), float(lon)))
    # logger columns per step
    assert log.ship_array("source_band_db").shape == (log.n_steps, ship.source_band_db.size)
    assert np.all(log.ship_array("external") == 0)


def test_replan_on_eta_change_gives_a_plan_with_the_new_eta() -> None:
    old = case.plan()
    state, sim = _sim()
    plans: list[object] = []
    statuses: list[str] = []
    state.subscribe("plan", lambda _t, p: plans.append(p))
    state.subscribe("replan", lambda _t, r: statuses.append(r.state))
    for _ in range(55):
        assert sim.step()
    t_replan = sim.t_s
    new_eta_h = case.scenario().voyage.eta_h + 0.3
    state.set_constraints(eta_h=new_eta_h)
    assert sim.step()
    assert sim.planner.replans == 1 and len(plans) == 1
    assert "running" in statuses and statuses[-1] == "done"
    assert state.replan.reason == "eta_h changed" and state.replan.progress == 1.0
    plan = state.plan
    assert plan is sim.plan and plan is not old
    assert plan.optimal.times_s[-1] == pytest.approx(new_eta_h * 3600.0)
    assert plan.optimal.eta_h == pytest.approx(new_eta_h)
    assert plan.scenario.voyage.eta_h == pytest.approx(new_eta_h)
    # the remaining speeds respect the bounds and cover the rest of the route exactly
    rest = plan.speed
    assert rest.start_time_s == pytest.approx(t_replan)
    assert np.all(rest.speeds_kn >= 8.0 - 1e-9) and np.all(rest.speeds_kn <= 16.0 + 1e-9)
    assert abs(rest.distance_error_m) <= case.scenario().voyage.distance_tolerance_m
    # the legs sailed before the replan are kept
    kept = plan.optimal.times_s <= t_replan - 1e-6
    np.testing.assert_allclose(plan.optimal.times_s[kept], old.optimal.times_s[: kept.sum()])
    np.testing.assert_allclose(plan.optimal.xy_m[kept], old.optimal.xy_m[: kept.sum()], atol=1e-6)
    # the ship follows the new plan to its new ETA, and the later whale SELs are logged
    summary = sim.run()
    assert summary["finished"] and summary["eta_h"] == pytest.approx(new_eta_h)
    assert summary["simulated_h"] == pytest.approx(new_eta_h)
    assert (
        sim.logger.times_s[-1] < new_eta_h * 3600
        and sim.logger.times_s[-1] > case.scenario().voyage.eta_h * 3600
    )
    assert state.ship is not None and state.ship.speed_kn == pytest.approx(plan.optimal.speeds_kn[-1])
    # the new plan's exposure is the planner's model over the whole voyage (logged whales, then forecast)
    assert plan.optimal_exposure.sel_db.shape == (2,)
    assert plan.summary()["optimal"]["eta_h"] == pytest.approx(new_eta_h)
    # and the console can scrub it
    pb = Playback.from_plan(plan)
    assert pb.end_s == pytest.approx(new_eta_h * 3600.0)
    np.testing.assert_allclose(pb.at(pb.end_s)[1].cumulative_sel_db, plan.optimal_exposure.sel_db, atol=1e-9)


def test_infeasible_constraint_keeps_the_old_plan_and_notifies() -> None:
    old = case.plan()
    state, sim = _sim()
    notices = _notices(state)
    for _ in range(40):
        sim.step()
    before = state.constraints
    # 1 h left for about 20 NM: needs about 20 kn, above the 16 kn maximum
    state.set_constraints(eta_h=sim.t_s / 3600.0 + 1.0)
    assert sim.step()
    assert state.plan is old and sim.plan is old
    assert state.replan.state == "failed" and "infeasible" in state.replan.message
    errors = [n for n in notices if n.level == "error"]
    assert (
        len(errors) == 1
        and "infeasible" in errors[0].message
        and "keeping the previous plan" in errors[0].message
    )
    assert state.constraints == before  # set back to the constraints of the active plan
    assert sim.planner.failures == 1 and sim.planner.replans == 0
    # no retry on the next step, and the voyage still ends at the old ETA
    assert sim.step() and sim.planner.failures == 1
    assert sim.run()["eta_h"] == pytest.approx(old.optimal.eta_h)


def test_replan_on_request_and_interval() -> None:
    state, sim = _sim(replan_interval_s=5000.0)
    state.request_replan("service")
    assert sim.step()
    assert sim.planner.replans == 1 and state.replan.reason == "service"
    sim.run()
    # the interval (from the last replan, at 0 s) replans once more at 5000 s; the voyage ends at 9818 s
    assert sim.planner.replans == 2 and state.replan.reason == "interval"
    assert sim.plan.optimal.eta_h == pytest.approx(case.scenario().voyage.eta_h)
    assert sim.logger.n_steps > 0 and sim.finished


def test_external_fix_moves_the_ship_and_a_lost_feed_replans_from_there() -> None:
    state, sim = _sim(fix_timeout_s=200.0)
    for _ in range(30):
        sim.step()
    planned = sim.ship.pose_at(sim.t_s)
    # a real bridge reports the ship 1 km north of the plan, heading 270 deg at 12 kn
    lat, lon = utm_to_latlon(planned.x_m, planned.y_m + 1000.0)
    state.submit_ship_fix(ShipFix(lat=float(lat), lon=float(lon), heading_deg=270.0, speed_kn=12.0))
    t_fix = sim.t_s
    assert sim.step()
    ship = state.ship
    assert ship is not None and ship.external
    assert ship.speed_kn == 12.0 and ship.heading_deg == 270.0
    # dead-reckoned half a step west of the fix
    fx, fy = latlon_to_utm(float(lat), float(lon))
    moved = 12.0 * KNOT_M_S * (ship.t_s - t_fix)
    assert ship.x_m == pytest.approx(float(fx) - moved, abs=30.0)
    assert ship.y_m == pytest.approx(float(fy), abs=30.0)
    assert sim.logger.records[-1].ship.external
    # the whales' exposure comes from where the ship really is
    meter_check = sim.meter.measure(
        ship.t_s,
        1.0,
        (planned.x_m, planned.y_m),
        12.0,
        ("probe",),
        state.whales.xy_m[:1],
        state.whales.depth_m[:1],
    )
    assert state.whales.received_db[0] != pytest.approx(meter_check.received_db[0], abs=1e-3)
    # no further fixes: after the timeout the feed has ended and the planner replans from the ship's position
    while sim.planner.replans == 0 and sim.step():
        pass
    assert sim.planner.replans == 1 and state.replan.reason == "external fix feed ended"
    start = state.plan.speed.voyage.xy_m[0]
    pose = sim.ship.pose_at(state.plan.speed.start_time_s)
    assert np.hypot(*(start - np.array([pose.x_m, pose.y_m]))) < 1.0
    assert sim.step() and not state.ship.external  # back on a plan, from where the feed left the ship
    assert sim.ship.voyage is state.plan.optimal
    sim.run()
    assert sim.finished and not any(r.ship.external for r in sim.logger.records[-10:])


def test_bad_ship_fix_is_ignored_with_a_warning() -> None:
    state, sim = _sim()
    notices = _notices(state)
    state.submit_ship_fix(ShipFix(lat=10.0, lon=-150.0))
    assert sim.step()
    assert state.ship is not None and not state.ship.external
    assert any(n.level == "warning" and "outside the bathymetry grid" in n.message for n in notices)


def test_detection_adds_and_updates_whales() -> None:
    state, sim = _sim()
    notices = _notices(state)
    for _ in range(10):
        sim.step()
    ship = state.ship
    assert ship is not None
    # a passive acoustic monitoring system reports a new whale 700 m south of whale W1 (open water)
    w1 = state.whales.xy_m[0]
    lat, lon = utm_to_latlon(w1[0], w1[1] - 700.0)
    state.submit_detection(WhaleDetection("PAM-1", float(lat), float(lon), depth_m=8.0))
    t_first = sim.t_s  # a detection without a stamp counts at the next step's start
    assert sim.step()
    whales = state.whales
    assert whales is not None
    assert whales.ids == ("W1", "W2", "PAM-1") and whales.detected == (False, False, True)
    assert whales.depth_m[2] == pytest.approx(8.0)
    assert np.isfinite(whales.cumulative_sel_db[2]) and whales.received_band_db.shape[0] == 3
    assert any(n.level == "info" and "PAM-1" in n.message for n in notices)
    first = whales.cumulative_sel_db[2]
    # a second report about 300 s later, 300 m east: the whale now moves east at the estimated speed
    while sim.t_s < t_first + 300.0:
        sim.step()
    t_second = sim.t_s
    lat2, lon2 = utm_to_latlon(whales.xy_m[2, 0] + 300.0, whales.xy_m[2, 1])
    state.submit_detection(WhaleDetection("PAM-1", float(lat2), float(lon2), depth_m=8.0, t_s=t_second))
    sim.step()
    x_after = state.whales.xy_m[2, 0]
    sim.step()
    speed = 300.0 / (t_second - t_first)
    assert state.whales.xy_m[2, 0] - x_after == pytest.approx(speed * sim.logger.dt_s[-1], rel=1e-3)
    assert state.whales.cumulative_sel_db[2] > first
    # a detection of a model whale moves it and flags it
    wlat, wlon = utm_to_latlon(state.whales.xy_m[0, 0] + 500.0, state.whales.xy_m[0, 1])
    state.submit_detection(WhaleDetection("W1", float(wlat), float(wlon), depth_m=12.0))
    sim.step()
    assert state.whales.detected[0]
    # a detection on land is ignored with a warning
    state.submit_detection(WhaleDetection("PAM-2", 49.25, -123.10))  # Vancouver, on land
    sim.step()
    assert "PAM-2" not in state.whales.ids
    assert any(n.level == "warning" and "PAM-2" in n.message for n in notices)
    # replanning takes the detected whale into account
    state.request_replan("gui")
    sim.step()
    assert sim.plan.whales.n_whales == 3 and sim.plan.optimal_exposure.sel_db.shape == (3,)


class FakeWall:
    """A wall clock that only moves when the simulation sleeps (or when told to)."""

    def __init__(self) -> None:
        self.now = 1000.0
        self.sleeps: list[float] = []

    def monotonic(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        self.now += seconds


def test_real_time_pacing_requests_the_right_sleeps() -> None:
    wall = FakeWall()
    clock = SimClock(60.0, monotonic=wall.monotonic, sleep=wall.sleep)
    _, sim = _sim(clock=clock)
    for _ in range(20):
        sim.step()
    simulated = sim.logger.times_s[-1]  # the first step's instant is due at wall time 0 + t/60
    assert len(wall.sleeps) == 20
    assert sum(wall.sleeps) == pytest.approx(simulated / 60.0, rel=1e-9)
    assert clock.slept_s == pytest.approx(sum(wall.sleeps))
    # computing time counts: when each step itself takes 0.5 wall s the sleeps shrink accordingly
    wall2 = FakeWall()
    slow = SimClock(60.0, monotonic=wall2.monotonic, sleep=wall2.sleep)
    _, sim2 = _sim(clock=slow)
    sim2.add_step_hook(lambda _r: setattr(wall2, "now", wall2.now + 0.5))
    for _ in range(20):
        sim2.step()
    step_wall = sim2.logger.dt_s[0] / 60.0
    assert all(s == pytest.approx(step_wall - 0.5, abs=1e-9) for s in wall2.sleeps[1:])
    # unpaced runs never sleep
    wall3 = FakeWall()
    _, sim3 = _sim(clock=SimClock(None, monotonic=wall3.monotonic, sleep=wall3.sleep))
    for _ in range(20):
        sim3.step()
    assert wall3.sleeps == []


def test_step_hooks_and_stop() -> None:
    _, sim = _sim()
    seen: list[int] = []
    remove = sim.add_step_hook(lambda r: seen.append(r.index))
    sim.add_step_hook(lambda r: sim.stop() if r.index == 4 else None)
    summary = sim.run()
    assert seen == [0, 1, 2, 3, 4] and summary["steps"] == 5 and not summary["finished"]
    remove()
    assert sim.step() and seen == [0, 1, 2, 3, 4]


def test_a_replan_counts_the_speed_orders_already_given() -> None:
    """With at most 3 orders 30 min apart, a replan after the plan's first orders may give only the rest,
    from the speed sailed, and not within 30 min of the last one: checked on the whole voyage."""
    from mute_console.planning.plan import plan_scenario
    from mute_console.planning.speed.constraints import speed_orders
    from mute_console.scenario import parse_scenario

    limits = {"max_change_kn_per_min": 0.2, "min_interval_min": 30.0, "max_orders": 3}
    scenario = parse_scenario(case.scenario_doc(speed_orders=limits), source="T30 with speed orders")
    first = plan_scenario(scenario, case.env(), case.field(), optimizer="dp")
    v0, t0 = first.optimal.speeds_kn, first.optimal.times_s
    orders0 = speed_orders(v0, float(np.median(first.optimal.leg_duration_s)), scenario.speed_constraints())
    assert orders0, "the case needs a plan that gives an order"
    state = TwinState()
    sim = Simulation(
        state, scenario, env=case.env(), field=case.field(), plan=first, grid_step_m=100.0, optimizer="dp"
    )
    settled_at = float(t0[orders0[0].settled_leg])
    while sim.t_s < settled_at + 60.0:  # just after the first order settled
        assert sim.step()
    t_replan = sim.t_s
    state.request_replan("test")
    assert sim.step() and sim.planner.replans == 1, state.replan.message
    full = sim.plan.optimal
    v, t = full.speeds_kn, full.times_s
    k = int(np.sum(t[1:] <= t_replan + 1e-6))  # the legs sailed (the last one cut at the replan)
    np.testing.assert_allclose(v[:k], v0[:k])
    orders = speed_orders(v, 1.0, scenario.speed_constraints())
    assert len(orders) <= 3, [(o.first_leg, o.from_kn, o.to_kn) for o in orders]
    for a, b in itertools.pairwise(orders):
        gap_min = (t[b.first_leg] - t[a.settled_leg]) / 60.0
        assert gap_min >= 30.0 - 1e-6, (a, b, gap_min)
    steps = np.abs(np.diff(v))
    allowed = 0.2 * np.diff(t)[1:] / 60.0  # kn per leg boundary, at the later leg's duration
    assert np.all(steps <= np.maximum(allowed, 0.2 * np.diff(t)[:-1] / 60.0) + 1e-6), steps
