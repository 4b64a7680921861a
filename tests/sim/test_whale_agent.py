"""Whale agents: the step-by-step motion model reproduces ``simulate_tracks``; forecasts continue it."""

from __future__ import annotations

import numpy as np
import pytest
import sim_twin_case as case

from mute_console.paths import SCENARIOS_DIR
from mute_console.scenario import load_scenario
from mute_console.sim.whale_agent import MotionStepper, WhaleAgent, initial_whales
from mute_console.whales import whales_for_scenario
from mute_console.whales.motion import LinearMotion, OUMotion, simulate_tracks
from mute_console.whales.placement import habitat_for


@pytest.mark.parametrize("model", [LinearMotion(), OUMotion(tau_s=300.0, drift_fraction=0.5)])
def test_stepper_reproduces_simulate_tracks_with_coastline_avoidance(model: LinearMotion | OUMotion) -> None:
    env = case.env()
    habitat = habitat_for(env)
    initial = initial_whales(case.scenario(), env)
    times = np.cumsum(np.r_[30.0, np.full(399, 60.0)])  # 6.6 h, uneven start
    truth = simulate_tracks(initial, times, model, habitat, seed=11)
    stepper = MotionStepper(initial, model, habitat, seed=11)
    xy, depth = [], []
    for t in times:
        stepper.advance_to(t)
        xy.append(stepper.xy_m.copy())
        depth.append(stepper.depth_m())
    np.testing.assert_array_equal(np.stack(xy, axis=1), truth.xy_m)
    np.testing.assert_array_equal(np.stack(depth, axis=1), truth.depth_m)
    np.testing.assert_array_equal(stepper.avoidance_events, truth.avoidance_events)
    assert truth.avoidance_events.sum() > 0  # the coast was met: the avoidance path is exercised


def test_kde_whales_start_where_the_planner_puts_them() -> None:
    scenario = load_scenario(SCENARIOS_DIR / "C1M2.yaml")
    env = case.env()
    start = initial_whales(scenario, env)
    tracks = whales_for_scenario(scenario, env, np.array([22.0, 66.0]))
    np.testing.assert_array_equal(start.xy_m, tracks.xy_m[:, 0])
    agent = WhaleAgent(scenario, env)
    assert agent.ids == ("W1", "W2", "W3", "W4", "W5")
    agent.advance_to(22.0)
    agent.advance_to(66.0)
    xy, depth = agent.positions()
    np.testing.assert_array_equal(xy, tracks.xy_m[:, 1])
    np.testing.assert_array_equal(depth, tracks.depth_m[:, 1])


def test_forecast_continues_the_model_without_moving_the_whales() -> None:
    env = case.env()
    agent = WhaleAgent(case.scenario(), env)
    times = np.arange(1, 201) * 50.0
    for t in times[:100]:
        agent.advance_to(t)
    now_xy, _ = agent.positions()
    f_xy, f_z = agent.forecast(times[100:])
    np.testing.assert_array_equal(agent.positions()[0], now_xy)  # forecasting does not advance the agent
    for k, t in enumerate(times[100:]):
        agent.advance_to(t)
        xy, z = agent.positions()
        np.testing.assert_array_equal(f_xy[:, k], xy)  # the linear model continued from the exact state
        np.testing.assert_array_equal(f_z[:, k], z)
