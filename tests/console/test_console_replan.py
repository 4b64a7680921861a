"""Headless what-if replanning: new plans, infeasible requests, cancelling, the plan cache."""

from __future__ import annotations

import pytest

from mute_console.console.replan import WhatIf, plan_with_progress, scenario_with
from mute_console.console.session import ConsoleSession
from mute_console.errors import MuteError
from mute_console.io.plan_cache import PlanCache
from mute_console.planning.plan import Plan
from mute_console.sim.state import Notice, ReplanStatus


def _wait_replan(session: ConsoleSession, timeout_s: float = 120.0) -> ReplanStatus:
    assert session.replanner.wait(timeout_s), "replan did not finish"
    return session.state.replan


@pytest.fixture()
def session(env, field, plan: Plan) -> ConsoleSession:
    s = ConsoleSession(env=env, field=field)
    s.open_scenario(plan.scenario, plan=False)
    s.state.set_plan(plan)
    yield s
    s.close()


def test_plan_with_progress_is_plan_scenario_with_progress(scenario, env, field, plan: Plan) -> None:
    seen: list[tuple[float, str]] = []
    mine = plan_with_progress(scenario, env, field, progress=lambda f, m: seen.append((f, m)))
    assert mine.optimal_exposure.j_s_db == pytest.approx(plan.optimal_exposure.j_s_db, abs=1e-9)
    assert mine.baseline_exposure.j_s_db == pytest.approx(plan.baseline_exposure.j_s_db, abs=1e-9)
    fractions = [f for f, _ in seen]
    assert fractions[0] == 0.0 and fractions[-1] == 1.0
    assert fractions == sorted(fractions)


def test_replan_with_a_new_eta_publishes_a_new_plan(session: ConsoleSession, plan: Plan) -> None:
    notices: list[Notice] = []
    plans: list[Plan] = []
    session.state.subscribe("notice", lambda _t, n: notices.append(n))
    session.state.subscribe("plan", lambda _t, p: plans.append(p))
    new_eta = round(plan.optimal.eta_h - 0.6, 2)
    assert session.set_constraints(eta_h=new_eta)
    assert session.replan(reason="test")
    status = _wait_replan(session)
    assert status.state == "done", status.message
    new = session.state.plan
    assert plans[-1] is new and new is not plan
    assert new.optimal.eta_h == pytest.approx(new_eta)
    assert new.optimal_exposure.j_s_db != pytest.approx(plan.optimal_exposure.j_s_db, abs=1e-3)
    assert notices[-1].level == "info" and f"{new.optimal_exposure.j_s_db:.2f}" in notices[-1].message
    # the session now scrubs the new voyage
    assert session.t_end_s == pytest.approx(new_eta * 3600.0)
    assert session.results().j_s.optimal_db == pytest.approx(new.optimal_exposure.j_s_db)


def test_infeasible_eta_keeps_the_previous_plan(session: ConsoleSession, plan: Plan) -> None:
    notices: list[Notice] = []
    session.state.subscribe("notice", lambda _t, n: notices.append(n))
    session.set_constraints(eta_h=2.0)  # valid on its own, but 156.91 NM in 2 h needs 78 kn
    assert not session.replan(reason="test")
    assert session.state.plan is plan
    assert session.state.replan.state == "failed"
    assert notices[-1].level == "error" and "infeasible" in notices[-1].message
    assert "keeping the previous plan" in notices[-1].message


def test_cancel_stops_the_replan_and_keeps_the_plan(session: ConsoleSession, plan: Plan) -> None:
    session.options.optimizer = "ga"
    session.options.time_budget_s = 600.0
    statuses: list[ReplanStatus] = []
    cancelled: list[bool] = []

    def on_status(_t: str, st: ReplanStatus) -> None:
        statuses.append(st)
        if st.state == "running" and st.message.startswith("GA generation") and not cancelled:
            cancelled.append(session.cancel_replan())  # the operator presses Cancel mid-GA

    session.state.subscribe("replan", on_status)
    assert session.replan(reason="test")
    assert not session.replan(reason="again")  # one replan at a time
    status = _wait_replan(session)
    assert cancelled == [True]
    assert status.state == "cancelled"
    assert session.state.plan is plan
    progress = [s.progress for s in statuses if s.state == "running"]
    assert progress == sorted(progress) and 0.45 <= progress[-1] < 1.0


def test_scenario_with_applies_and_validates_changes(scenario, make_scenario) -> None:
    sc = scenario_with(scenario, WhatIf(eta_h=11.0, speed_max_kn=15.0, optimizer="ga", whale_motion="ou",
                                        whale_count=3, whale_seed=9, time_budget_s=5.0))  # fmt: skip
    assert (sc.voyage.eta_h, sc.ship.speed_max_kn, sc.optimizer.speed_optimizer) == (11.0, 15.0, "ga")
    assert (sc.whales.motion, sc.whales.count, sc.whales.seed, sc.optimizer.time_budget_s) == (
        "ou",
        3,
        9,
        5.0,
    )
    with pytest.raises(MuteError, match="speed_min_kn"):
        scenario_with(scenario, WhatIf(speed_min_kn=17.0))
    fixed = make_scenario("C1M1")
    assert scenario_with(fixed, WhatIf(whale_count=4)).whales.n_whales == 1  # fixed whales stay


def test_plan_cache_round_trip(tmp_path, scenario, field, plan: Plan) -> None:
    cache = PlanCache(tmp_path)
    assert cache.get(scenario, field) is None
    cache.put(scenario, field, plan)
    back = cache.get(scenario, field)
    assert back is not None and back.optimal_exposure.j_s_db == plan.optimal_exposure.j_s_db
    other = scenario_with(scenario, WhatIf(eta_h=11.0))
    assert cache.key(other, field) != cache.key(scenario, field)
    assert cache.get(other, field) is None
    cache.path(other, field).write_bytes(b"not a pickle")
    assert cache.get(other, field) is None


def test_cached_plan_is_used_by_the_replanner(tmp_path, env, field, scenario, plan: Plan) -> None:
    cache = PlanCache(tmp_path)
    cache.put(scenario, field, plan)
    s = ConsoleSession(env=env, field=field, plan_cache=cache)
    try:
        s.open_scenario(scenario)
        assert _wait_replan(s).state == "done"
        assert s.state.plan.optimal_exposure.j_s_db == plan.optimal_exposure.j_s_db
        assert s.state.plan.timings_s == plan.timings_s  # the stored plan, not a new one
    finally:
        s.close()


def test_a_what_if_on_a_cached_plan_resamples_the_tables_prepared_in_the_background(
    tmp_path, env, field, scenario, plan: Plan
) -> None:
    """A new console process starts from the plan cache; while the operator reads it the session
    computes its speed tables, so the first what-if resamples them (ETA) instead of computing them."""
    from mute_console.planning.plan import forget_recent_problems

    cache = PlanCache(tmp_path)
    cache.put(scenario, field, plan)
    forget_recent_problems()  # nothing kept from planning in this process
    s = ConsoleSession(env=env, field=field, plan_cache=cache)
    try:
        s.options.optimizer = "dp"
        s.open_scenario(scenario)
        assert _wait_replan(s).state == "done"
        assert s.wait_background(300.0)
        assert s.set_constraints(eta_h=round(plan.optimal.eta_h + 0.25, 2))
        assert s.replan(reason="test")
        assert _wait_replan(s).state == "done"
        new = s.state.plan
        assert new is not plan and new.speed.info["route_kept"]
        assert new.speed.info["tables_reused"] and new.speed.info["tables_interpolated"] > 0.5
    finally:
        s.close()
        forget_recent_problems()


def test_only_one_replan_plans_at_a_time_however_many_were_cancelled(env, field, plan: Plan) -> None:
    """Cancel A (still in its stage), start and cancel B, start C: C waits for A, never plans beside it.

    Plans share prepared GEOS geometries, which are not thread-safe: two at once crashed the console.
    """
    import threading
    import time

    from mute_console.console.replan import Replanner
    from mute_console.sim.state import TwinState

    state = TwinState()
    state.set_scenario(plan.scenario)
    active, most = [0], [0]
    lock, release = threading.Lock(), threading.Event()

    def slow_plan(*_args, **_kwargs) -> Plan:
        with lock:
            active[0] += 1
            most[0] = max(most[0], active[0])
        release.wait(30.0)  # a long stage that does not check for cancel
        time.sleep(0.2)
        with lock:
            active[0] -= 1
        return plan

    replanner = Replanner(state, env, field, plan_fn=slow_plan)
    assert replanner.start(plan.scenario, reason="A")
    time.sleep(0.3)
    assert replanner.cancel()
    assert replanner.start(plan.scenario, reason="B")
    time.sleep(0.3)
    assert replanner.cancel()
    assert replanner.start(plan.scenario, reason="C")
    time.sleep(0.5)
    assert state.replan.message == "waiting for the cancelled replan to stop"
    release.set()
    assert replanner.wait(60.0)
    assert most[0] == 1
    assert state.replan.state == "done" and state.replan.reason == "C" and state.plan is plan


def test_a_replan_waiting_for_the_trade_off_says_so(env, field, plan: Plan) -> None:
    """The status names what holds the planning lock, so the operator knows what the replan waits for."""
    import time

    from mute_console.console.replan import PLANNING, Replanner
    from mute_console.sim.state import TwinState

    state = TwinState()
    state.set_scenario(plan.scenario)
    replanner = Replanner(state, env, field, plan_fn=lambda *_a, **_k: plan)
    assert PLANNING.acquire("the ETA trade-off", timeout=5.0)
    try:
        assert replanner.start(plan.scenario, reason="A")
        time.sleep(0.3)
        assert state.replan.message == "waiting for another plan to finish (the ETA trade-off)"
    finally:
        PLANNING.release()
    assert replanner.wait(30.0)
    assert state.replan.state == "done" and PLANNING.holder == ""


def test_the_trade_off_stops_when_cancelled(env, field, plan: Plan) -> None:
    """Cancel trade-off: the computation stops at its next check, says so and lets go of the planning lock."""
    from mute_console.console.replan import PLANNING, TRADEOFF_HOLDER
    from mute_console.console.session import ConsoleSession
    from mute_console.console.tradeoff_job import TradeoffJob

    session = ConsoleSession(env=env, field=field)
    try:
        session.open_scenario(plan.scenario, plan=False)
        session.state.set_plan(plan)
        job = TradeoffJob(session)
        assert not job.cancel()  # nothing runs yet
        assert job.start(half_range_h=2.0, step_min=15.0)
        assert job.cancel()
        assert job.wait(60.0)
        assert job.status.state == "cancelled" and job.result is None
        # the trade-off holds the lock no more (the session's own background preparation of the
        # what-ifs may: on a loaded machine it is still running when the cancel lands)
        assert PLANNING.holder != TRADEOFF_HOLDER
        assert [e.outcome for e in session.audit.entries() if e.action == "trade-off"] == ["cancelled"]
    finally:
        session.close()


def test_a_replan_for_the_mean_of_whale_draws_says_so(session: ConsoleSession, plan: Plan) -> None:
    """ "Plan for: mean of N whale draws" replans for the expected J_s; the audit and the plan say so."""
    from mute_console.panels.what_if import applied_markdown

    session.set_options(objective="expected", ensemble_draws=3)
    assert session.planning_scenario().optimizer.objective == "expected"
    assert session.replan(reason="test")
    status = _wait_replan(session)
    assert status.state == "done", status.message
    robust = session.state.plan
    assert robust is not plan and robust.scenario.optimizer.objective == "expected"
    assert robust.speed.info["ensemble_draws"] == 3
    text = applied_markdown(robust, session.state.constraints, None, None, "mean of 3 whale draws")
    assert "planned for mean of 3 whale draws" in text and "not applied" not in text
    assert "not applied" in applied_markdown(robust, session.state.constraints, None, None, "these whales")
    session.set_options(objective=None)  # back to the scenario's own, draw count included
    assert session.planning_scenario().optimizer == plan.scenario.optimizer
