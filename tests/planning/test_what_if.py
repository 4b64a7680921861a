"""What-if replans (ETA, speed bounds) through the console's Replanner: route kept, tables reused."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from mute_console.acoustics.tl_field import field_by_name
from mute_console.console.replan import Replanner, WhatIf, scenario_with
from mute_console.data.environment import load_environment
from mute_console.paths import SCENARIOS_DIR
from mute_console.planning.plan import (
    SUBSTEPS,
    WHALE_CLOCK_MARGIN_H,
    PlanCancelled,
    forget_recent_problems,
    plan_scenario,
    prepare_what_ifs,
    speeds_only_change,
)
from mute_console.planning.speed import speed_problem_for_scenario
from mute_console.scenario import load_scenario, parse_scenario
from mute_console.sim.state import TwinState


def _plan(replanner: Replanner, state: TwinState, scenario: object) -> object:
    assert replanner.start(scenario)  # type: ignore[arg-type]
    assert replanner.wait(900.0)
    assert state.replan.state == "done", state.replan.message
    return state.plan


def test_what_if_round_trip_keeps_the_route_and_reuses_the_tables() -> None:
    doc = load_scenario(SCENARIOS_DIR / "C1M1-fixed-route.yaml").model_dump(mode="json")
    doc["voyage"]["n_legs"] = 20  # 200 exposure samples: small tables, a fast test
    doc["optimizer"]["speed_optimizer"] = "dp"
    base = parse_scenario(doc, source="what-if test")
    env = load_environment()
    field = field_by_name("auto", base.environment.source_depth_m)
    state = TwinState()
    replanner = Replanner(state, env, field)
    first = _plan(replanner, state, base)

    tighter = scenario_with(base, WhatIf(speed_max_kn=base.ship.speed_max_kn - 1.0))
    second = _plan(replanner, state, tighter)
    assert second.route is first.route and second.whales is first.whales
    assert second.speed.info["tables_reused"] and second.speed.info["tables_interpolated"] == 0.0  # sliced
    assert second.optimal.speeds_kn.max() <= tighter.ship.speed_max_kn + 1e-9
    # the sliced tables are the numbers a fresh build gives
    fresh = speed_problem_for_scenario(
        tighter, env, field, route_xy_m=second.route.waypoints_xy_m, whales=second.whales, substeps=SUBSTEPS
    )
    assert not fresh.tables_reused
    np.testing.assert_allclose(
        fresh.objective(second.speed.speeds_kn), [second.speed.j_s_db], rtol=0, atol=1e-9
    )

    later = scenario_with(base, WhatIf(eta_h=base.voyage.eta_h + 0.5))
    assert speeds_only_change(base, later) and not speeds_only_change(
        base, scenario_with(base, WhatIf(whale_motion="linear"))
    )
    third = _plan(replanner, state, later)
    assert third is not second and third.route is first.route  # kept, not planned again
    assert third.optimal.eta_h == pytest.approx(later.voyage.eta_h)
    assert "J_s" in state.replan.message and np.isfinite(third.optimal_exposure.j_s_db)
    # the same whales, their tracks extended past the old end
    n = first.whales.times_s.size
    assert third.clock.times_s[-1] >= third.whales.times_s[-1]
    np.testing.assert_allclose(third.clock.xy_m[:, :n], first.whales.xy_m, rtol=0, atol=1e-6)
    # tables resampled in time from the first plan's, cells beyond them computed
    assert third.speed.info["route_kept"] and third.speed.info["tables_reused"]
    assert 0.5 < third.speed.info["tables_interpolated"] < 1.0
    exact = speed_problem_for_scenario(
        later, env, field, route_xy_m=third.route.waypoints_xy_m, whales=third.clock, substeps=SUBSTEPS
    )
    assert abs(float(exact.objective(third.speed.speeds_kn)[0]) - third.speed.j_s_db) < 0.05

    earlier = scenario_with(base, WhatIf(eta_h=base.voyage.eta_h - 0.25))
    fourth = _plan(replanner, state, earlier)
    assert fourth.clock is third.clock  # within the tracks: nothing simulated
    assert fourth.speed.info["tables_reused"] and fourth.speed.info["tables_interpolated"] > 0.5


def test_a_plan_from_the_cache_prepared_for_what_ifs_answers_as_one_planned_here() -> None:
    """A plan loaded from the plan cache has no speed tables in this process; ``prepare_what_ifs``
    computes the ones planning it here would have kept, so its what-if resamples them and gives the
    same answer, bit for bit."""
    doc = load_scenario(SCENARIOS_DIR / "C1M1-fixed-route.yaml").model_dump(mode="json")
    doc["voyage"]["n_legs"] = 20
    doc["optimizer"]["speed_optimizer"] = "dp"
    base = parse_scenario(doc, source="what-if test")
    env = load_environment()
    field = field_by_name("auto", base.environment.source_depth_m)
    later = scenario_with(base, WhatIf(eta_h=base.voyage.eta_h + 0.5))

    forget_recent_problems()
    plan = plan_scenario(base, env, field)
    assert plan.clock.times_s[-1] >= plan.whales.times_s[-1] + 3600.0 * WHALE_CLOCK_MARGIN_H - 1e-6
    here = plan_scenario(later, env, field, reuse=plan)
    assert here.speed.info["tables_interpolated"] > 0.5

    forget_recent_problems()  # as after loading ``plan`` from the cache in a new process
    cached = pickle.loads(pickle.dumps(plan))
    assert prepare_what_ifs(cached, env, field)
    assert not prepare_what_ifs(cached, env, field)  # already kept
    again = plan_scenario(later, env, field, reuse=cached)
    assert again.speed.info["tables_interpolated"] == here.speed.info["tables_interpolated"]
    assert again.speed.j_s_db == here.speed.j_s_db
    np.testing.assert_array_equal(again.optimal.speeds_kn, here.optimal.speeds_kn)

    forget_recent_problems()
    with pytest.raises(PlanCancelled):
        prepare_what_ifs(cached, env, field, cancelled=lambda: True)
    forget_recent_problems()
